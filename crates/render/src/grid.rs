//! The key-joint view: the target object framed from one direction with an 8×8 grid of
//! numbered cells over its on-screen bounding box; each label maps back to a point on the
//! object's surface through the depth and id buffers.

use crate::camera::{wide, Camera};
use crate::draw::{badge, badge_box, line};
use crate::palette::{BADGE, WHITE};
use crate::raster::{render, RenderOptions, View};
use crate::views::{framing_camera, visible_share, with_descendants, MIN_VISIBLE_SHARE};
use crate::RenderError;
use bibo_core::scene::Scene;
use image::RgbImage;

/// Cells per side of the grid (the paper's 8×8).
pub const GRID_SIZE: u32 = 8;

/// How to take the grid view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridOptions {
    /// The direction (marker label 1–8, see [`crate::DIRECTION_NAMES`]) to look from;
    /// 1 is the object's front.
    pub direction: u32,
}

impl Default for GridOptions {
    fn default() -> Self {
        Self { direction: 1 }
    }
}

/// One grid cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridCell {
    /// Label 1–64, row-major from the top-left cell.
    pub label: u32,
    /// The cell's pixel rectangle: (x0, y0, x1, y1), x1/y1 exclusive.
    pub rect: (u32, u32, u32, u32),
    /// The object pixel the label stands for: the cell centre when the object is there,
    /// else the object pixel in the middle half of the cell nearest to it; `None` when the
    /// object misses the cell's middle.
    pub pixel: Option<(u32, u32)>,
    /// That pixel's point on the object's surface, world frame.
    pub point: Option<[f64; 3]>,
}

/// The target object's view with its 8×8 grid.
#[derive(Debug, Clone)]
pub struct GridView {
    /// The object the grid covers.
    pub object_id: u32,
    /// The direction it is seen from (1–8).
    pub direction: u32,
    /// The rendered view; `view.image` has no grid.
    pub view: View,
    /// The picture with the grid and the labels of cells that touch the object.
    pub image: RgbImage,
    /// Whether other objects were left out because they hid the target.
    pub isolated: bool,
    /// The 64 cells, label order.
    pub cells: Vec<GridCell>,
}

impl GridView {
    /// The surface point a cell label (1–64) stands for; `None` for an unknown label or a
    /// cell that does not touch the object.
    pub fn cell_point(&self, label: u32) -> Option<[f64; 3]> {
        self.cells.get(label.checked_sub(1)? as usize)?.point
    }
}

/// The grid view of `object_id` from its front (see [`grid_view_with`]).
pub fn grid_view(scene: &Scene, object_id: u32) -> Result<GridView, RenderError> {
    grid_view_with(scene, object_id, &GridOptions::default())
}

/// The grid view of `object_id`: a camera 30° down framing the object from
/// `opts.direction`; when other objects hide most of it, they are left out of the picture.
pub fn grid_view_with(
    scene: &Scene,
    object_id: u32,
    opts: &GridOptions,
) -> Result<GridView, RenderError> {
    let o = scene
        .object_by_id(object_id)
        .ok_or(RenderError::UnknownObject(object_id))?;
    let theta = o.placement.yaw as f64
        + (opts.direction.clamp(1, 8) - 1) as f64 * std::f64::consts::FRAC_PI_4;
    // A box's bounding sphere overstates what it covers on screen; frame it tighter so the
    // grid's cells are large enough to read.
    let radius = 0.75
        * (o.size
            .iter()
            .map(|&s| (s as f64 / 2.0).powi(2))
            .sum::<f64>())
        .sqrt();
    let camera = framing_camera(wide(o.center()), theta, radius);
    let mut view = render(scene, &camera, &RenderOptions::default());
    let isolated = visible_share(scene, &view, &[object_id]) < MIN_VISIBLE_SHARE;
    if isolated {
        let only = Some(with_descendants(scene, object_id));
        view = render(
            scene,
            &camera,
            &RenderOptions {
                only,
                ..Default::default()
            },
        );
    }
    let cells = grid_cells(&view, &camera, object_id).ok_or(RenderError::NotVisible(object_id))?;
    let image = draw_grid(&view.image, &cells);
    Ok(GridView {
        object_id,
        direction: opts.direction.clamp(1, 8),
        view,
        image,
        isolated,
        cells,
    })
}

/// Splits the object's on-screen bounding box into the grid and resolves each cell's pixel.
fn grid_cells(view: &View, camera: &Camera, id: u32) -> Option<Vec<GridCell>> {
    let (w, h) = (camera.width, camera.height);
    let mut lo = (u32::MAX, u32::MAX);
    let mut hi = (0u32, 0u32);
    for y in 0..h {
        for x in 0..w {
            if view.object_at(x, y) == Some(id) {
                lo = (lo.0.min(x), lo.1.min(y));
                hi = (hi.0.max(x + 1), hi.1.max(y + 1));
            }
        }
    }
    if lo.0 >= hi.0 {
        return None;
    }
    let edge = |a: u32, b: u32, k: u32| a + ((b - a) as u64 * k as u64 / GRID_SIZE as u64) as u32;
    let mut cells = Vec::with_capacity((GRID_SIZE * GRID_SIZE) as usize);
    for row in 0..GRID_SIZE {
        for col in 0..GRID_SIZE {
            let rect = (
                edge(lo.0, hi.0, col),
                edge(lo.1, hi.1, row),
                edge(lo.0, hi.0, col + 1),
                edge(lo.1, hi.1, row + 1),
            );
            let pixel = cell_pixel(view, id, rect);
            cells.push(GridCell {
                label: row * GRID_SIZE + col + 1,
                rect,
                pixel,
                point: pixel.and_then(|(x, y)| view.world_at(x, y)),
            });
        }
    }
    Some(cells)
}

/// The object pixel in the middle half of a cell nearest the cell's centre (the centre
/// itself when it is on the object); cells the object only grazes at their edge get none, so
/// every label sits near its cell's centre.
fn cell_pixel(view: &View, id: u32, rect: (u32, u32, u32, u32)) -> Option<(u32, u32)> {
    let (cx, cy) = (
        (rect.0 + rect.2) as f64 / 2.0,
        (rect.1 + rect.3) as f64 / 2.0,
    );
    let (qw, qh) = ((rect.2 - rect.0) / 4, (rect.3 - rect.1) / 4);
    let (x0, x1, y0, y1) = (rect.0 + qw, rect.2 - qw, rect.1 + qh, rect.3 - qh);
    (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| view.object_at(x, y) == Some(id))
        .min_by(|a, b| {
            let da = (a.0 as f64 + 0.5 - cx).powi(2) + (a.1 as f64 + 0.5 - cy).powi(2);
            let db = (b.0 as f64 + 0.5 - cx).powi(2) + (b.1 as f64 + 0.5 - cy).powi(2);
            da.total_cmp(&db)
        })
}

fn draw_grid(base: &RgbImage, cells: &[GridCell]) -> RgbImage {
    let mut img = base.clone();
    for c in cells {
        let (x0, y0, x1, y1) = (
            c.rect.0 as f64,
            c.rect.1 as f64,
            c.rect.2 as f64,
            c.rect.3 as f64,
        );
        for (a, b) in [
            ((x0, y0), (x1, y0)),
            ((x0, y0), (x0, y1)),
            ((x1, y0), (x1, y1)),
            ((x0, y1), (x1, y1)),
        ] {
            line(&mut img, a, b, 1.0, WHITE);
        }
    }
    let scale = cells
        .first()
        .map(|c| {
            let (_, _, bw, bh) = badge_box(0.0, 0.0, "64", 2);
            if c.rect.2 - c.rect.0 > bw && c.rect.3 - c.rect.1 > bh {
                2
            } else {
                1
            }
        })
        .unwrap_or(1);
    for c in cells {
        if let Some((x, y)) = c.pixel {
            badge(
                &mut img,
                x as f64 + 0.5,
                y as f64 + 0.5,
                &c.label.to_string(),
                scale,
                BADGE,
            );
        }
    }
    img
}
