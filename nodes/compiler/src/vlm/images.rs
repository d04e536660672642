//! The rendered images each stage shows the VLM (paper C.2), as PNG attachments.

use crate::backend::StageError;
use bibo_core::labels::DirectionLabel;
use bibo_core::scene::{Scene, SceneObject};
use bibo_render::{
    anchor_views, birds_eye, grid_view_with, multi_views, to_png, BirdsEyeMap, BirdsEyeOptions,
    GridOptions, GridView,
};
use bibo_vlm::PngImage;

fn png(name: String, bytes: Vec<u8>) -> Result<PngImage, StageError> {
    PngImage::new(name, bytes).map_err(StageError::Backend)
}

fn render_error(what: &str, e: impl std::fmt::Display) -> StageError {
    StageError::Backend(format!("rendering the {what}: {e}"))
}

/// The scene object called `name`.
pub fn object<'a>(scene: &'a Scene, name: &str) -> Result<&'a SceneObject, StageError> {
    scene
        .object(name)
        .ok_or_else(|| StageError::Refused(format!("the scene has no object '{name}'")))
}

/// The labelled views from the room's corners (refinement, next action).
pub fn scene_views(scene: &Scene) -> Result<Vec<PngImage>, StageError> {
    multi_views(scene)
        .iter()
        .enumerate()
        .map(|(k, v)| png(format!("scene_view_{}", k + 1), to_png(&v.image)))
        .collect()
}

/// The anchor seen from its unoccluded directions, with the direction markers.
pub fn anchor_images(scene: &Scene, anchor: &SceneObject) -> Result<Vec<PngImage>, StageError> {
    let views = anchor_views(scene, anchor.id).map_err(|e| render_error("anchor views", e))?;
    if views.is_empty() {
        return Err(StageError::Backend(format!(
            "every view of {} is occluded",
            anchor.name
        )));
    }
    views
        .iter()
        .map(|v| png(format!("anchor_view_{}", v.direction), to_png(&v.image)))
        .collect()
}

/// The bird's-eye map with stand points along `direction` from the anchor, and each drawn
/// point's (label, distance from the anchor's footprint in m).
pub fn distance_map(
    scene: &Scene,
    anchor: &SceneObject,
    target: &SceneObject,
    direction: DirectionLabel,
) -> Result<(PngImage, Vec<(u32, f32)>), StageError> {
    let opts = BirdsEyeOptions {
        target: Some(target.id),
        anchor: Some(anchor.id),
        direction: Some(u32::from(direction.number())),
        ..BirdsEyeOptions::default()
    };
    let map = birds_eye(scene, &opts).map_err(|e| render_error("bird's-eye map", e))?;
    let labels = map
        .distance_labels
        .iter()
        .map(|d| (d.label, d.distance as f32))
        .collect();
    Ok((
        png("birds_eye_distance".into(), to_png(&map.image))?,
        labels,
    ))
}

/// The bird's-eye map with facing arrows at `stand`; arrow 1 faces `faced` (drawn red).
pub fn facing_map(
    scene: &Scene,
    faced: &SceneObject,
    stand: [f32; 2],
) -> Result<PngImage, StageError> {
    let opts = BirdsEyeOptions {
        target: Some(faced.id),
        anchor: Some(faced.id),
        standing: Some([f64::from(stand[0]), f64::from(stand[1])]),
        ..BirdsEyeOptions::default()
    };
    let map = birds_eye(scene, &opts).map_err(|e| render_error("bird's-eye map", e))?;
    png("birds_eye_facing".into(), to_png(&map.image))
}

/// The side of `object` that `stand` is on (its direction label).
pub fn side_of(object: &SceneObject, stand: [f32; 2]) -> DirectionLabel {
    let local = object
        .placement
        .to_local([stand[0], stand[1], object.placement.position[2]]);
    DirectionLabel::nearest([local[0], local[1]])
}

/// The view of `object` from the side the agent stands on, with its 8×8 grid when `grid`
/// (without: the same picture bare, for points asked as pixels).
pub fn grid_image(
    scene: &Scene,
    object: &SceneObject,
    stand: [f32; 2],
    grid: bool,
) -> Result<(PngImage, GridView), StageError> {
    let side = side_of(object, stand);
    let view = grid_view_with(
        scene,
        object.id,
        &GridOptions {
            direction: u32::from(side.number()),
        },
    )
    .map_err(|e| render_error("grid view", e))?;
    let (name, picture) = if grid {
        ("grid", &view.image)
    } else {
        ("view", &view.view.image)
    };
    Ok((
        png(format!("{name}_{}", side.side()), to_png(picture))?,
        view,
    ))
}

/// The surface point of the grid view's object at pixel `(x, y)`; `None` off the object.
pub fn pixel_point(view: &GridView, x: f64, y: f64) -> Option<[f64; 3]> {
    let (px, py) = (x as u32, y as u32);
    (view.view.object_at(px, py) == Some(view.object_id))
        .then(|| view.view.world_at(px, py))
        .flatten()
}

/// The bird's-eye map with the anchor and the faced object marked and no stand or facing
/// markers (stand pose without image labels), and the map for pixel ↔ world.
pub fn plain_map(
    scene: &Scene,
    anchor: &SceneObject,
    faced: &SceneObject,
) -> Result<(PngImage, BirdsEyeMap), StageError> {
    let opts = BirdsEyeOptions {
        target: Some(faced.id),
        anchor: Some(anchor.id),
        ..BirdsEyeOptions::default()
    };
    let map = birds_eye(scene, &opts).map_err(|e| render_error("bird's-eye map", e))?;
    Ok((png("birds_eye_plain".into(), to_png(&map.image))?, map))
}
