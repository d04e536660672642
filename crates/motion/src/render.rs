//! Stick-figure rendering of motion to PNG, so a person can look at generated clips.

use std::path::Path;

use bibo_core::skeleton::{KINEMATIC_CHAIN, NUM_JOINTS};
use image::{Rgb, RgbImage};

use crate::features::Pose;

const PANEL_W: u32 = 150;
const PANEL_H: u32 = 230;
const PIXELS_PER_METRE: f32 = 105.0;

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct RenderError {
    /// The PNG being written.
    pub path: String,
    /// The encoder's error.
    pub source: image::ImageError,
}

/// Renders `frames[f]` for each `f` in `picks` as panels side by side, seen from the
/// camera yaw `view_yaw` (radians about +Y; 0 looks along −X, a side view of a body facing
/// +Z). Each panel is centred on that frame's pelvis; a tick on the ground line marks
/// where frame 0's pelvis stood. Left limbs are blue, right limbs red, the spine black.
pub fn filmstrip(frames: &[Pose], picks: &[usize], view_yaw: f32) -> RgbImage {
    let picks: Vec<usize> = picks
        .iter()
        .copied()
        .filter(|&f| f < frames.len())
        .collect();
    let mut img = RgbImage::from_pixel(
        PANEL_W * picks.len().max(1) as u32,
        PANEL_H,
        Rgb([255, 255, 255]),
    );
    let (s, c) = view_yaw.sin_cos();
    // Screen right axis in the HumanML3D frame for this view.
    let right = [-s, 0.0, c];
    let project = |p: [f32; 3]| p[0] * right[0] + p[2] * right[2];
    let ground_y = PANEL_H as f32 - 15.0;
    for (k, &f) in picks.iter().enumerate() {
        let pose = &frames[f];
        let x0 = (k as u32 * PANEL_W) as f32 + PANEL_W as f32 * 0.5
            - project(pose[0]) * PIXELS_PER_METRE;
        let to_px = |p: [f32; 3]| {
            (
                x0 + project(p) * PIXELS_PER_METRE,
                ground_y - p[1] * PIXELS_PER_METRE,
            )
        };
        line(
            &mut img,
            ((k as u32 * PANEL_W) as f32, ground_y),
            (((k as u32 + 1) * PANEL_W) as f32, ground_y),
            Rgb([170, 170, 170]),
            1,
        );
        let start = to_px([frames[0][0][0], 0.0, frames[0][0][2]]);
        line(
            &mut img,
            (start.0, ground_y - 5.0),
            (start.0, ground_y + 5.0),
            Rgb([120, 120, 120]),
            1,
        );
        for (ci, chain) in KINEMATIC_CHAIN.iter().enumerate() {
            let colour = match ci {
                0 | 3 => Rgb([210, 40, 40]),
                1 | 4 => Rgb([40, 80, 220]),
                _ => Rgb([20, 20, 20]),
            };
            for pair in chain.windows(2) {
                line(
                    &mut img,
                    to_px(pose[pair[0]]),
                    to_px(pose[pair[1]]),
                    colour,
                    2,
                );
            }
        }
        let head = to_px(pose[NUM_JOINTS - 7]);
        disc(&mut img, head, 6.0, Rgb([20, 20, 20]));
        divider(&mut img, k as u32 * PANEL_W);
    }
    img
}

/// Writes [`filmstrip`] to a PNG file.
pub fn write_filmstrip(
    path: &Path,
    frames: &[Pose],
    picks: &[usize],
    view_yaw: f32,
) -> Result<(), RenderError> {
    filmstrip(frames, picks, view_yaw)
        .save(path)
        .map_err(|source| RenderError {
            path: path.display().to_string(),
            source,
        })
}

fn divider(img: &mut RgbImage, x: u32) {
    if x > 0 {
        for y in 0..img.height() {
            img.put_pixel(x, y, Rgb([225, 225, 225]));
        }
    }
}

fn plot(img: &mut RgbImage, x: f32, y: f32, colour: Rgb<u8>) {
    if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, colour);
    }
}

fn line(img: &mut RgbImage, a: (f32, f32), b: (f32, f32), colour: Rgb<u8>, width: i32) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as i32).max(1);
    for i in 0..=steps {
        let t = i as f32 / steps as f32;
        let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        for dx in 0..width {
            for dy in 0..width {
                plot(img, x + dx as f32, y + dy as f32, colour);
            }
        }
    }
}

fn disc(img: &mut RgbImage, c: (f32, f32), r: f32, colour: Rgb<u8>) {
    let ri = r.ceil() as i32;
    for dx in -ri..=ri {
        for dy in -ri..=ri {
            if ((dx * dx + dy * dy) as f32) <= r * r {
                plot(img, c.0 + dx as f32, c.1 + dy as f32, colour);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_standing_figure_is_drawn_in_its_panel() {
        let mut pose = [[0.0f32; 3]; NUM_JOINTS];
        for (j, p) in pose.iter_mut().enumerate() {
            // A vertical line of joints from the floor to 1.6 m.
            *p = [0.0, 1.6 * j as f32 / (NUM_JOINTS - 1) as f32, 0.0];
        }
        let img = filmstrip(&[pose, pose], &[0, 1, 7], 0.0);
        assert_eq!((img.width(), img.height()), (2 * PANEL_W, PANEL_H));
        let dark = |x0: u32, x1: u32| {
            (x0..x1)
                .flat_map(|x| (0..PANEL_H).map(move |y| (x, y)))
                .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 100))
                .count()
        };
        // Both panels hold a figure, drawn around the panel centre.
        assert!(dark(PANEL_W / 2 - 10, PANEL_W / 2 + 10) > 100);
        assert!(dark(PANEL_W + PANEL_W / 2 - 10, PANEL_W + PANEL_W / 2 + 10) > 100);
        assert_eq!(dark(0, 20), 0);
    }
}
