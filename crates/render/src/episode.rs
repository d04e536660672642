//! Episode videos: per frame the scene from a fixed corner camera and/or from above, the
//! humanoid as a 22-joint skeleton, the planned path, target markers and a caption bar,
//! written as an animated GIF or numbered PNG frames.

use crate::camera::{wide, Camera};
use crate::draw::{arrow, disc, line, text};
use crate::palette::{category_colour, BLACK, GREEN, RED, WHITE};
use crate::raster::{render, RenderOptions};
use crate::views::corner_cameras;
use crate::walk::{blocks_walking, footprint_distance, inside_polygon};
use crate::{save_png, RenderError};
use bibo_core::scene::{Placement, Scene};
use bibo_core::skeleton::{KINEMATIC_CHAIN, NUM_JOINTS};
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, Rgb, RgbImage};
use std::path::{Path, PathBuf};

/// Joint positions of one frame, world frame (Z up), HumanML3D joint order.
pub type Skeleton = [[f32; 3]; NUM_JOINTS];

/// What one video frame shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EpisodeFrame {
    /// Simulation frame index.
    pub frame: u32,
    /// Seconds since the episode started.
    pub time: f64,
    /// The executed skeleton, if known at this frame.
    pub joints: Option<Skeleton>,
    /// Objects that moved (dynamic ones): name and placement (tilt is not drawn).
    pub object_poses: Vec<(String, Placement)>,
    /// The planned path on the floor, world frame.
    pub path: Vec<[f32; 2]>,
    /// Target points (the commanded location, key-joint targets), world frame.
    pub targets: Vec<[f32; 3]>,
    /// First caption line, e.g. the current motion caption.
    pub caption: String,
    /// Second caption line, e.g. the agent's status.
    pub status: String,
}

/// Which pictures each video frame holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EpisodeLayout {
    /// The corner camera only.
    Corner,
    /// The top view only.
    Top,
    /// The corner camera with the top view beside it.
    #[default]
    Both,
}

/// How to draw the video.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeOptions {
    /// Which pictures each frame holds.
    pub layout: EpisodeLayout,
    /// Height of every picture (the corner view is 4:3), pixels.
    pub height: u32,
}

impl Default for EpisodeOptions {
    fn default() -> Self {
        Self {
            layout: EpisodeLayout::Both,
            height: 384,
        }
    }
}

/// Draws the frames of one episode in one scene; the cameras stay fixed for the episode.
pub struct EpisodeRenderer {
    scene: Scene,
    camera: Camera,
    top: TopFrame,
    top_background: RgbImage,
    /// The corner view of the scene as loaded, reused while no object has moved.
    corner_background: RgbImage,
    opts: EpisodeOptions,
}

const CAPTION_SCALE: u32 = 1;
const CAPTION_LINES: u32 = 2;

impl EpisodeRenderer {
    /// Prepares the cameras: the corner camera that keeps the agent in view in most frames
    /// (the first corner when no frame has a skeleton) and a top view of the whole floor.
    pub fn new(
        scene: &Scene,
        frames: &[EpisodeFrame],
        opts: &EpisodeOptions,
    ) -> Result<Self, RenderError> {
        let (w, h) = (opts.height * 4 / 3, opts.height);
        let cameras: Vec<Camera> = corner_cameras(scene)
            .into_iter()
            .map(|c| Camera {
                width: w,
                height: h,
                ..c
            })
            .collect();
        let in_view = |c: &Camera| {
            frames
                .iter()
                .filter_map(|f| f.joints)
                .filter(|j| {
                    c.project(wide(j[0]))
                        .is_some_and(|(x, y, d)| d > 1.0 && c.in_image(x, y))
                })
                .count()
        };
        let camera = cameras
            .iter()
            .copied()
            .enumerate()
            .max_by_key(|(k, c)| (in_view(c), std::cmp::Reverse(*k)))
            .map(|(_, c)| c)
            .ok_or(RenderError::EmptyFloor)?;
        let top = TopFrame::new(scene, h)?;
        let top_background = top.background(scene);
        let corner_background = render(scene, &camera, &RenderOptions::default()).image;
        Ok(Self {
            scene: scene.clone(),
            camera,
            top,
            top_background,
            corner_background,
            opts: opts.clone(),
        })
    }

    /// The corner camera used for the whole episode.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Draws one frame.
    pub fn draw(&self, f: &EpisodeFrame) -> RgbImage {
        let mut scene = self.scene.clone();
        let mut moved = false;
        for (name, placement) in &f.object_poses {
            if let Some(o) = scene.objects.iter_mut().find(|o| &o.name == name) {
                moved |= placement_moved(&o.placement, placement);
                o.placement = *placement;
            }
        }
        let mut panels = Vec::new();
        if self.opts.layout != EpisodeLayout::Top {
            panels.push(self.corner_panel(&scene, moved, f));
        }
        if self.opts.layout != EpisodeLayout::Corner {
            panels.push(self.top_panel(&scene, f));
        }
        let width: u32 = panels.iter().map(|p| p.width()).sum();
        let bar = CAPTION_LINES * (8 * CAPTION_SCALE + 4) + 6;
        let mut out = RgbImage::from_pixel(width, self.opts.height + bar, BLACK);
        let mut x = 0;
        for p in &panels {
            image::imageops::replace(&mut out, p, x as i64, 0);
            x += p.width();
        }
        let head = format!("frame {}  t={:.2} s  {}", f.frame, f.time, f.caption);
        let max_chars = (width / (8 * CAPTION_SCALE)).saturating_sub(1) as usize;
        let y0 = self.opts.height as i32 + 4;
        text(
            &mut out,
            4,
            y0,
            &clip(&head, max_chars),
            CAPTION_SCALE,
            WHITE,
        );
        text(
            &mut out,
            4,
            y0 + (8 * CAPTION_SCALE + 4) as i32,
            &clip(&f.status, max_chars),
            CAPTION_SCALE,
            Rgb([200, 200, 200]),
        );
        out
    }

    fn corner_panel(&self, scene: &Scene, moved: bool, f: &EpisodeFrame) -> RgbImage {
        let cam = &self.camera;
        let mut img = if moved {
            render(scene, cam, &RenderOptions::default()).image
        } else {
            self.corner_background.clone()
        };
        let px = |p: [f64; 3]| cam.project(p).map(|(x, y, _)| (x, y));
        for pair in f.path.windows(2) {
            let (a, b) = (
                [pair[0][0] as f64, pair[0][1] as f64, 0.02],
                [pair[1][0] as f64, pair[1][1] as f64, 0.02],
            );
            if let (Some(a), Some(b)) = (px(a), px(b)) {
                line(&mut img, a, b, 3.0, GREEN);
            }
        }
        for t in &f.targets {
            if let Some(c) = px(wide(*t)) {
                cross(&mut img, c, 7.0, RED);
            }
        }
        if let Some(j) = &f.joints {
            draw_skeleton(&mut img, j, |p| px(wide(p)), 3.0);
        }
        img
    }

    fn top_panel(&self, scene: &Scene, f: &EpisodeFrame) -> RgbImage {
        let mut img = self.top_background.clone();
        let t = &self.top;
        for (name, _) in &f.object_poses {
            if let Some(o) = scene.object(name) {
                let fp = o.footprint();
                for i in 0..4 {
                    let (a, b) = (fp[i], fp[(i + 1) % 4]);
                    line(
                        &mut img,
                        t.px([a[0] as f64, a[1] as f64]),
                        t.px([b[0] as f64, b[1] as f64]),
                        2.0,
                        category_colour(&o.category),
                    );
                }
            }
        }
        for pair in f.path.windows(2) {
            line(
                &mut img,
                t.px([pair[0][0] as f64, pair[0][1] as f64]),
                t.px([pair[1][0] as f64, pair[1][1] as f64]),
                2.0,
                GREEN,
            );
        }
        for p in &f.targets {
            cross(&mut img, t.px([p[0] as f64, p[1] as f64]), 6.0, RED);
        }
        if let Some(j) = &f.joints {
            draw_skeleton(&mut img, j, |p| Some(t.px([p[0] as f64, p[1] as f64])), 2.0);
            // Heading: the pelvis's right-to-left hip axis turned a quarter: the body's front.
            let (l, r) = (j[1], j[2]);
            let side = [(l[0] - r[0]) as f64, (l[1] - r[1]) as f64];
            let n = (side[0].hypot(side[1])).max(1e-6);
            let front = [side[1] / n, -side[0] / n];
            let c = t.px([j[0][0] as f64, j[0][1] as f64]);
            let tip = (c.0 + 14.0 * front[0], c.1 - 14.0 * front[1]);
            arrow(&mut img, c, tip, 2.0, 5.0, BLACK);
        }
        img
    }
}

/// Top-down pixel mapping of the episode's top view.
struct TopFrame {
    origin: [f64; 2],
    ppm: f64,
    width: u32,
    height: u32,
}

impl TopFrame {
    fn new(scene: &Scene, height: u32) -> Result<Self, RenderError> {
        let (lo, hi) = scene.floor_bounds().ok_or(RenderError::EmptyFloor)?;
        let margin = 12.0;
        let (dx, dy) = ((hi[0] - lo[0]) as f64, (hi[1] - lo[1]) as f64);
        let ppm = ((height as f64 - 2.0 * margin) / dy.max(1e-3))
            .min((1.5 * height as f64 - 2.0 * margin) / dx.max(1e-3));
        let width = (dx * ppm + 2.0 * margin).ceil() as u32;
        Ok(Self {
            origin: [
                lo[0] as f64 - margin / ppm,
                lo[1] as f64 - (height as f64 - dy * ppm) / 2.0 / ppm,
            ],
            ppm,
            width,
            height,
        })
    }

    fn px(&self, p: [f64; 2]) -> (f64, f64) {
        (
            (p[0] - self.origin[0]) * self.ppm,
            self.height as f64 - (p[1] - self.origin[1]) * self.ppm,
        )
    }

    /// Floor, furniture in category colours, walls; dynamic objects are drawn per frame.
    fn background(&self, scene: &Scene) -> RgbImage {
        let mut img = RgbImage::from_pixel(self.width, self.height, WHITE);
        let fixed: Vec<_> = scene
            .objects
            .iter()
            .filter(|o| !o.dynamic && blocks_walking(o))
            .collect();
        for y in 0..self.height {
            for x in 0..self.width {
                let p = [
                    self.origin[0] + (x as f64 + 0.5) / self.ppm,
                    self.origin[1] + (self.height as f64 - y as f64 - 0.5) / self.ppm,
                ];
                if inside_polygon(&scene.floor, p) {
                    let c = fixed
                        .iter()
                        .rev()
                        .find(|o| footprint_distance(o, p) == 0.0)
                        .map_or(Rgb([226, 222, 210]), |o| category_colour(&o.category));
                    img.put_pixel(x, y, c);
                }
            }
        }
        let n = scene.floor.len();
        for i in 0..n {
            let (a, b) = (scene.floor[i], scene.floor[(i + 1) % n]);
            line(
                &mut img,
                self.px([a[0] as f64, a[1] as f64]),
                self.px([b[0] as f64, b[1] as f64]),
                3.0,
                BLACK,
            );
        }
        img
    }
}

/// Draws the skeleton's bones through `to_px`: left limbs blue, right limbs red, spine and
/// head dark, head as a disc.
fn draw_skeleton(
    img: &mut RgbImage,
    j: &Skeleton,
    to_px: impl Fn([f32; 3]) -> Option<(f64, f64)>,
    width: f64,
) {
    for (ci, chain) in KINEMATIC_CHAIN.iter().enumerate() {
        let colour = match ci {
            0 | 3 => Rgb([220, 40, 40]),
            1 | 4 => Rgb([40, 80, 230]),
            _ => Rgb([25, 25, 25]),
        };
        for pair in chain.windows(2) {
            if let (Some(a), Some(b)) = (to_px(j[pair[0]]), to_px(j[pair[1]])) {
                line(img, a, b, width, colour);
            }
        }
    }
    if let Some(h) = to_px(j[15]) {
        disc(
            img,
            h.0,
            h.1,
            width * 1.8,
            Rgb([25, 25, 25]),
            Rgb([25, 25, 25]),
        );
    }
}

/// Whether a placement differs from another by more than a millimetre or a milliradian.
fn placement_moved(a: &Placement, b: &Placement) -> bool {
    (0..3).any(|k| (a.position[k] - b.position[k]).abs() > 1e-3) || (a.yaw - b.yaw).abs() > 1e-3
}

fn cross(img: &mut RgbImage, c: (f64, f64), r: f64, colour: Rgb<u8>) {
    line(img, (c.0 - r, c.1 - r), (c.0 + r, c.1 + r), 2.0, colour);
    line(img, (c.0 - r, c.1 + r), (c.0 + r, c.1 - r), 2.0, colour);
}

fn clip(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(max.saturating_sub(3)).collect();
        t.push_str("...");
        t
    }
}

/// Picks every `stride`-th frame so that at most `max_frames` remain; returns the stride.
pub fn stride_for(frames: usize, max_frames: usize) -> usize {
    frames.div_ceil(max_frames.max(1)).max(1)
}

/// Writes frames as an animated GIF, `delay_ms` per frame, looping forever.
pub fn write_gif(
    frames: impl IntoIterator<Item = RgbImage>,
    delay_ms: u32,
    path: &Path,
) -> Result<usize, RenderError> {
    let err = |source| RenderError::Image {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::create(path).map_err(|e| err(image::ImageError::IoError(e)))?;
    let mut enc = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 20);
    enc.set_repeat(Repeat::Infinite).map_err(err)?;
    let mut n = 0;
    for img in frames {
        let rgba = image::DynamicImage::ImageRgb8(img).into_rgba8();
        enc.encode_frame(Frame::from_parts(
            rgba,
            0,
            0,
            Delay::from_numer_denom_ms(delay_ms, 1),
        ))
        .map_err(err)?;
        n += 1;
    }
    Ok(n)
}

/// Writes frames as `frame_00000.png`, ... into `dir` (created if missing).
pub fn write_png_frames(
    frames: impl IntoIterator<Item = RgbImage>,
    dir: &Path,
) -> Result<Vec<PathBuf>, RenderError> {
    std::fs::create_dir_all(dir).map_err(|e| RenderError::Image {
        path: dir.display().to_string(),
        source: image::ImageError::IoError(e),
    })?;
    frames
        .into_iter()
        .enumerate()
        .map(|(k, img)| {
            let p = dir.join(format!("frame_{k:05}.png"));
            save_png(&img, &p).map(|_| p)
        })
        .collect()
}
