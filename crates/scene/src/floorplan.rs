//! Floor-plan images: walkable floor light, furniture dark, small objects darker, walls black,
//! every object labelled with its name (8×8 bitmap font, so no font file is needed).

use crate::error::{Result, SceneError};
use crate::floor::{floor_polygon, footprint_polygon};
use bibo_core::scene::{bounds, Scene};
use font8x8::legacy::BASIC_LEGACY;
use geo::{Contains, Coord, Polygon};
use image::{Rgb, RgbImage};
use std::path::Path;

/// Pixels per metre of the floor plan.
pub const PIXELS_PER_METRE: f32 = 60.0;
/// Blank border around the room, pixels.
const MARGIN: u32 = 20;
const OUTSIDE: Rgb<u8> = Rgb([255, 255, 255]);
const FLOOR: Rgb<u8> = Rgb([215, 215, 215]);
const FURNITURE: Rgb<u8> = Rgb([110, 110, 110]);
const SMALL: Rgb<u8> = Rgb([60, 60, 60]);
const WALL: Rgb<u8> = Rgb([0, 0, 0]);
const LABEL: Rgb<u8> = Rgb([200, 20, 20]);

/// Maps world metres to pixel coordinates and back.
struct Frame {
    min: [f32; 2],
    height: u32,
}

impl Frame {
    fn to_pixel(&self, p: [f32; 2]) -> [f32; 2] {
        [
            (p[0] - self.min[0]) * PIXELS_PER_METRE + MARGIN as f32,
            self.height as f32 - ((p[1] - self.min[1]) * PIXELS_PER_METRE + MARGIN as f32),
        ]
    }

    fn to_world(&self, x: u32, y: u32) -> Coord<f64> {
        let px = x as f32 + 0.5 - MARGIN as f32;
        let py = self.height as f32 - (y as f32 + 0.5) - MARGIN as f32;
        Coord {
            x: (self.min[0] + px / PIXELS_PER_METRE) as f64,
            y: (self.min[1] + py / PIXELS_PER_METRE) as f64,
        }
    }
}

fn fill(img: &mut RgbImage, frame: &Frame, poly: &Polygon<f64>, color: Rgb<u8>) {
    // Only the pixels under the polygon's bounding box can be inside it.
    let corners = poly
        .exterior()
        .coords()
        .map(|c| frame.to_pixel([c.x as f32, c.y as f32]));
    let Some((lo, hi)) = bounds(corners) else {
        return;
    };
    let (x0, y0) = (lo[0].floor().max(0.0) as u32, lo[1].floor().max(0.0) as u32);
    let x1 = (hi[0].ceil().max(0.0) as u32).min(img.width());
    let y1 = (hi[1].ceil().max(0.0) as u32).min(img.height());
    for y in y0..y1 {
        for x in x0..x1 {
            if poly.contains(&frame.to_world(x, y)) {
                img.put_pixel(x, y, color);
            }
        }
    }
}

fn line(img: &mut RgbImage, a: [f32; 2], b: [f32; 2], width: i32, color: Rgb<u8>) {
    let steps = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as i32).max(1);
    for i in 0..=steps {
        let t = i as f32 / steps as f32;
        let (cx, cy) = (
            (a[0] + (b[0] - a[0]) * t) as i32,
            (a[1] + (b[1] - a[1]) * t) as i32,
        );
        for dx in -width / 2..=width / 2 {
            for dy in -width / 2..=width / 2 {
                put(img, cx + dx, cy + dy, color);
            }
        }
    }
}

fn put(img: &mut RgbImage, x: i32, y: i32, color: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, color);
    }
}

/// Height of a label box, pixels (8-pixel glyphs plus a border).
const LABEL_HEIGHT: i32 = 10;

/// Picks where a label's box goes: centred on `at`, inside the image, moved up or down in
/// steps until it no longer covers a label placed before, if such a spot is near.
fn place_label(img: &RgbImage, taken: &[[i32; 4]], at: [f32; 2], text: &str) -> [i32; 4] {
    let w = 8 * text.chars().count() as i32 + 2;
    let max_x = (img.width() as i32 - w).max(0);
    let max_y = (img.height() as i32 - LABEL_HEIGHT).max(0);
    let x0 = (at[0] as i32 - w / 2).clamp(0, max_x);
    let y_centre = at[1] as i32 - LABEL_HEIGHT / 2;
    let boxes = [0, -1, 1, -2, 2, -3, 3].map(|k| {
        let y0 = (y_centre + k * LABEL_HEIGHT).clamp(0, max_y);
        [x0, y0, x0 + w, y0 + LABEL_HEIGHT]
    });
    let free = |b: &[i32; 4]| {
        taken
            .iter()
            .all(|t| b[2] <= t[0] || t[2] <= b[0] || b[3] <= t[1] || t[3] <= b[1])
    };
    boxes.iter().copied().find(free).unwrap_or(boxes[0])
}

/// Draws `text` in the box `at` on white, so it reads over dark objects.
fn label(img: &mut RgbImage, at: [i32; 4], text: &str) {
    for y in at[1]..at[3] {
        for x in at[0]..at[2] {
            put(img, x, y, OUTSIDE);
        }
    }
    for (i, ch) in text.chars().enumerate() {
        let glyph = BASIC_LEGACY
            .get(ch as usize)
            .copied()
            .unwrap_or(BASIC_LEGACY[b'?' as usize]);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    put(
                        img,
                        at[0] + 1 + 8 * i as i32 + col,
                        at[1] + 1 + row as i32,
                        LABEL,
                    );
                }
            }
        }
    }
}

/// Renders the floor plan of `scene`.
pub fn render_floorplan(scene: &Scene) -> RgbImage {
    let (lo, hi) = scene.floor_bounds().unwrap_or(([0.0; 2], [0.0; 2]));
    let w = ((hi[0] - lo[0]) * PIXELS_PER_METRE).ceil() as u32 + 2 * MARGIN;
    let h = ((hi[1] - lo[1]) * PIXELS_PER_METRE).ceil() as u32 + 2 * MARGIN;
    let frame = Frame { min: lo, height: h };
    let mut img = RgbImage::from_pixel(w, h, OUTSIDE);
    fill(&mut img, &frame, &floor_polygon(&scene.floor), FLOOR);
    // Lower objects first, so things standing on furniture stay visible.
    let mut order: Vec<_> = scene.objects.iter().collect();
    order.sort_by(|a, b| {
        a.placement.position[2]
            .total_cmp(&b.placement.position[2])
            .then(a.id.cmp(&b.id))
    });
    for o in &order {
        let color = if o.dynamic { SMALL } else { FURNITURE };
        fill(&mut img, &frame, &footprint_polygon(o), color);
    }
    for i in 0..scene.floor.len() {
        let (a, b) = (scene.floor[i], scene.floor[(i + 1) % scene.floor.len()]);
        line(&mut img, frame.to_pixel(a), frame.to_pixel(b), 3, WALL);
    }
    let mut taken = Vec::new();
    for o in &order {
        let c = o.center();
        let spot = place_label(&img, &taken, frame.to_pixel([c[0], c[1]]), &o.name);
        label(&mut img, spot, &o.name);
        taken.push(spot);
    }
    img
}

/// Renders and saves the floor plan of `scene` as a PNG.
pub fn write_floorplan(scene: &Scene, path: &Path) -> Result<()> {
    render_floorplan(scene)
        .save(path)
        .map_err(|source| SceneError::Image {
            path: path.to_path_buf(),
            source,
        })
}
