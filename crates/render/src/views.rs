//! The labelled views of the paper's compiler (section 3.2, appendix C.2): multi-view images
//! from the room's corners with object labels, and anchor views with the 8 direction markers.

use crate::camera::{wide, Camera};
use crate::draw::numbered_disc;
use crate::labels::{draw_labels, label_positions, object_number};
use crate::palette::RED;
use crate::raster::{render, RenderOptions, View};
use crate::walk::is_free;
use crate::RenderError;
use bibo_core::scene::{Scene, SceneObject};
use image::RgbImage;

/// Image width of every labelled view, pixels.
pub const VIEW_WIDTH: u32 = 512;
/// Image height of every labelled view, pixels.
pub const VIEW_HEIGHT: u32 = 384;
/// Vertical field of view of every labelled view, degrees (the paper's 75°).
pub const FOV_DEG: f64 = 75.0;
/// Camera depression of corner and anchor views, radians (the paper's 30°).
pub const DEPRESSION: f64 = std::f64::consts::PI / 6.0;
/// Height of the corner cameras, m.
pub const CORNER_CAMERA_HEIGHT: f64 = 2.0;
/// How far direction markers stand beyond the anchor's footprint, m (the paper's 0.4 m).
pub const MARKER_DISTANCE: f64 = 0.4;
/// Clearance a marker needs from walls and furniture to count as a standing spot, m.
pub const MARKER_CLEARANCE: f64 = 0.1;
/// How far in front of a marker's floor point the depth buffer may be before the marker
/// counts as hidden, m.
const MARKER_DEPTH_TOLERANCE: f64 = 0.05;
/// Anchor views showing less than this share of the anchor are dropped as occluded.
pub const MIN_VISIBLE_SHARE: f64 = 0.5;

/// Names of the 8 directions, label 1 first. Labels go counter-clockwise seen from above,
/// starting in front of the object (its +X): 1 front, 2 front-left, 3 left, 4 back-left,
/// 5 back, 6 back-right, 7 right, 8 front-right, where left is the object's own left (+Y of
/// its frame).
pub const DIRECTION_NAMES: [&str; 8] = [
    "front",
    "front-left",
    "left",
    "back-left",
    "back",
    "back-right",
    "right",
    "front-right",
];

/// One object label drawn in a view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewLabel {
    /// The number drawn (see [`object_number`]).
    pub number: u32,
    /// The labelled object's id.
    pub object_id: u32,
    /// Where the badge is drawn, pixels.
    pub pixel: (f64, f64),
}

/// A view with its visible objects labelled.
#[derive(Debug, Clone)]
pub struct LabelledView {
    /// The rendered view; `view.image` is the picture without labels.
    pub view: View,
    /// The picture with labels, the one to show.
    pub image: RgbImage,
    /// The labels drawn, number → object id.
    pub labels: Vec<ViewLabel>,
}

impl LabelledView {
    /// The object id a label number stands for in this view.
    pub fn object_for(&self, number: u32) -> Option<u32> {
        self.labels
            .iter()
            .find(|l| l.number == number)
            .map(|l| l.object_id)
    }
}

/// Renders `camera`'s view and labels every visible object with its scene number.
pub fn labelled_view(scene: &Scene, camera: &Camera) -> LabelledView {
    let view = render(scene, camera, &RenderOptions::default());
    let mut image = view.image.clone();
    let positions = label_positions(&view);
    let wanted: Vec<(u32, (u32, u32), u32)> = positions
        .iter()
        .filter_map(|l| Some((object_number(scene, l.object_id)?, l.pixel, l.clearance)))
        .collect();
    let drawn = draw_labels(&mut image, &wanted, 2);
    let labels = positions
        .iter()
        .zip(drawn)
        .map(|(l, (number, pixel))| ViewLabel {
            number,
            object_id: l.object_id,
            pixel,
        })
        .collect();
    LabelledView {
        view,
        image,
        labels,
    }
}

/// The corner cameras: at every convex corner of the floor, 0.15 m into the room along the
/// corner's bisector, 2 m high, looking along the bisector 30° down.
pub fn corner_cameras(scene: &Scene) -> Vec<Camera> {
    let f = &scene.floor;
    let n = f.len();
    let area2: f64 = (0..n)
        .map(|i| {
            f[i][0] as f64 * f[(i + 1) % n][1] as f64 - f[(i + 1) % n][0] as f64 * f[i][1] as f64
        })
        .sum();
    let orient = area2.signum();
    (0..n)
        .filter_map(|i| {
            let p = [f[i][0] as f64, f[i][1] as f64];
            let prev = [f[(i + n - 1) % n][0] as f64, f[(i + n - 1) % n][1] as f64];
            let next = [f[(i + 1) % n][0] as f64, f[(i + 1) % n][1] as f64];
            let d_in = unit2([p[0] - prev[0], p[1] - prev[1]]);
            let d_out = unit2([next[0] - p[0], next[1] - p[1]]);
            let turn = d_in[0] * d_out[1] - d_in[1] * d_out[0];
            // A reflex corner looks at the room's elbow, not across it.
            if turn * orient <= 1e-9 {
                return None;
            }
            // Inward normals (left of each edge for a counter-clockwise floor).
            let n_in = [-d_in[1] * orient, d_in[0] * orient];
            let n_out = [-d_out[1] * orient, d_out[0] * orient];
            let b = unit2([n_in[0] + n_out[0], n_in[1] + n_out[1]]);
            let eye = [p[0] + 0.15 * b[0], p[1] + 0.15 * b[1], CORNER_CAMERA_HEIGHT];
            Some(Camera::from_angles(
                eye,
                b[1].atan2(b[0]),
                DEPRESSION,
                FOV_DEG,
                VIEW_WIDTH,
                VIEW_HEIGHT,
            ))
        })
        .collect()
}

/// One labelled view from each convex wall corner of the room (see [`corner_cameras`]).
pub fn multi_views(scene: &Scene) -> Vec<LabelledView> {
    corner_cameras(scene)
        .iter()
        .map(|c| labelled_view(scene, c))
        .collect()
}

/// One of the 8 direction markers around an anchor object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionMarker {
    /// Label 1–8 (see [`DIRECTION_NAMES`]).
    pub label: u32,
    /// `front`, `front-left`, ...
    pub name: &'static str,
    /// The marker on the floor, world frame (z = 0).
    pub world: [f64; 3],
    /// Unit direction from the anchor outwards, world frame.
    pub outward: [f64; 2],
    /// Whether a person could stand there (inside the room, clear of furniture); markers
    /// that are not are not drawn.
    pub traversable: bool,
}

/// The 8 direction markers of `anchor`, each [`MARKER_DISTANCE`] from its footprint: in
/// front of the middle of a face for the 4 sides, diagonally off a corner for the others.
pub fn direction_markers(scene: &Scene, anchor: &SceneObject) -> Vec<DirectionMarker> {
    let (hx, hy) = (anchor.size[0] as f64 / 2.0, anchor.size[1] as f64 / 2.0);
    let yaw = anchor.placement.yaw as f64;
    (0..8)
        .map(|k| {
            let theta = k as f64 * std::f64::consts::FRAC_PI_4;
            let (s, c) = theta.sin_cos();
            let base = if k % 2 == 0 {
                [hx * c.round(), hy * s.round()]
            } else {
                [hx * c.signum(), hy * s.signum()]
            };
            let local = [base[0] + MARKER_DISTANCE * c, base[1] + MARKER_DISTANCE * s];
            let w = wide(
                anchor
                    .placement
                    .to_world([local[0] as f32, local[1] as f32, 0.0]),
            );
            let outward = [(yaw + theta).cos(), (yaw + theta).sin()];
            DirectionMarker {
                label: k as u32 + 1,
                name: DIRECTION_NAMES[k],
                world: [w[0], w[1], 0.0],
                outward,
                traversable: is_free(scene, [w[0], w[1]], MARKER_CLEARANCE),
            }
        })
        .collect()
}

/// The camera looking at `anchor` from direction `label` (1–8): 30° down, at a distance
/// that frames the anchor and its marker ring in the 75° field of view.
pub fn anchor_camera(anchor: &SceneObject, label: u32) -> Camera {
    let theta =
        anchor.placement.yaw as f64 + (label.clamp(1, 8) - 1) as f64 * std::f64::consts::FRAC_PI_4;
    let (hx, hy) = (anchor.size[0] as f64 / 2.0, anchor.size[1] as f64 / 2.0);
    let radius = ((hx + MARKER_DISTANCE).powi(2)
        + (hy + MARKER_DISTANCE).powi(2)
        + (anchor.size[2] as f64 / 2.0).powi(2))
    .sqrt();
    framing_camera(wide(anchor.center()), theta, radius)
}

/// A camera 30° down looking at `centre` from horizontal direction `theta`, at the distance
/// where a sphere of `radius` just fits the vertical field of view.
pub(crate) fn framing_camera(centre: [f64; 3], theta: f64, radius: f64) -> Camera {
    let half = (FOV_DEG / 2.0).to_radians();
    let dist = (radius / half.sin()).max(0.3);
    let (s, c) = theta.sin_cos();
    let (sd, cd) = DEPRESSION.sin_cos();
    let eye = [
        centre[0] + dist * cd * c,
        centre[1] + dist * cd * s,
        centre[2] + dist * sd,
    ];
    Camera::look_at(eye, centre, FOV_DEG, VIEW_WIDTH, VIEW_HEIGHT)
}

/// A view of the anchor from one direction, with the direction markers drawn on it.
#[derive(Debug, Clone)]
pub struct DirectionView {
    /// The direction (marker label 1–8) the camera looks from.
    pub direction: u32,
    /// The rendered view; `view.image` has no markers.
    pub view: View,
    /// The picture with markers, the one to show.
    pub image: RgbImage,
    /// Share of the anchor (with what stands on it) visible, 0–1.
    pub visible_share: f64,
    /// All 8 markers (label → world point), the same in every view of the anchor.
    pub markers: Vec<DirectionMarker>,
    /// Where each drawn marker is in this image: (label, pixel).
    pub marker_pixels: Vec<(u32, (f64, f64))>,
}

/// The anchor seen from each of the 8 directions, with the traversable markers that are in
/// sight drawn as red numbered discs; views where less than [`MIN_VISIBLE_SHARE`] of the anchor is visible
/// (measured from the id buffer against a render of the anchor alone) are dropped.
pub fn anchor_views(scene: &Scene, anchor_id: u32) -> Result<Vec<DirectionView>, RenderError> {
    let anchor = scene
        .object_by_id(anchor_id)
        .ok_or(RenderError::UnknownObject(anchor_id))?;
    let markers = direction_markers(scene, anchor);
    let group = with_descendants(scene, anchor_id);
    let mut views = Vec::new();
    for label in 1..=8 {
        let camera = anchor_camera(anchor, label);
        let view = render(scene, &camera, &RenderOptions::default());
        let visible_share = visible_share(scene, &view, &group);
        if visible_share < MIN_VISIBLE_SHARE {
            continue;
        }
        let mut image = view.image.clone();
        let mut marker_pixels = Vec::new();
        for m in markers.iter().filter(|m| m.traversable) {
            let Some((x, y, depth)) = camera.project(m.world) else {
                continue;
            };
            // A marker hidden behind furniture would seem to sit on it: leave it out.
            let hidden = camera.in_image(x, y)
                && view
                    .depth_at(x as u32, y as u32)
                    .is_some_and(|d| d < depth - MARKER_DEPTH_TOLERANCE);
            if camera.in_image(x, y) && !hidden {
                numbered_disc(&mut image, x, y, 11.0, &m.label.to_string(), 2, RED);
                marker_pixels.push((m.label, (x, y)));
            }
        }
        views.push(DirectionView {
            direction: label,
            view,
            image,
            visible_share,
            markers: markers.clone(),
            marker_pixels,
        });
    }
    Ok(views)
}

/// The share of `group`'s pixels in `view` that remain when the whole scene is drawn,
/// against a render of the group alone through the same camera.
pub(crate) fn visible_share(scene: &Scene, view: &View, group: &[u32]) -> f64 {
    let alone = render(
        scene,
        &view.camera,
        &RenderOptions {
            floor: false,
            walls: false,
            only: Some(group.to_vec()),
            outlines: false,
            ..Default::default()
        },
    );
    let total: usize = group.iter().map(|&id| alone.pixel_count(id)).sum();
    let seen: usize = group.iter().map(|&id| view.pixel_count(id)).sum();
    if total == 0 {
        0.0
    } else {
        seen as f64 / total as f64
    }
}

/// `id` and every object standing on or in it, directly or through others.
pub fn with_descendants(scene: &Scene, id: u32) -> Vec<u32> {
    let mut out = vec![id];
    let mut k = 0;
    while k < out.len() {
        let parent = out[k];
        out.extend(
            scene
                .objects
                .iter()
                .filter(|o| o.parent == Some(parent) && !out.contains(&o.id))
                .map(|o| o.id)
                .collect::<Vec<_>>(),
        );
        k += 1;
    }
    out
}

fn unit2(v: [f64; 2]) -> [f64; 2] {
    let n = (v[0] * v[0] + v[1] * v[1]).sqrt().max(1e-12);
    [v[0] / n, v[1] / n]
}
