//! CPU rendering of what the VLM is shown (paper section 3.2, appendix C.1–C.2): labelled
//! multi-view images from the room's corners, anchor views with 8 direction markers, a
//! bird's-eye map with standing points and facing arrows, and an 8×8 grid over a target
//! object whose labels map back to surface points.
//!
//! Everything is a software rasteriser over the scene's box parts: no GPU, no files, and the
//! same scene and camera always give the same pixels. World frame Z up, metres.

pub mod birds_eye;
pub mod camera;
pub mod draw;
pub mod episode;
pub mod grid;
pub mod labels;
pub mod palette;
pub mod raster;
pub mod views;
pub mod walk;

pub use birds_eye::{
    birds_eye, BirdsEyeMap, BirdsEyeOptions, DistanceLabel, FacingArrow, MapLabel,
};
pub use camera::Camera;
pub use grid::{grid_view, grid_view_with, GridCell, GridOptions, GridView};
pub use labels::{label_positions, object_number, object_with_number, ObjectLabel};
pub use raster::{render, RenderOptions, Surface, View};
pub use views::{
    anchor_camera, anchor_views, corner_cameras, direction_markers, labelled_view, multi_views,
    DirectionMarker, DirectionView, LabelledView, ViewLabel, DIRECTION_NAMES,
};

use image::RgbImage;
use std::path::Path;

/// Why a view could not be made or saved.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The scene has no object with this id.
    #[error("the scene has no object with id {0}")]
    UnknownObject(u32),
    /// The object is not visible from the chosen camera.
    #[error("object {0} is not visible in the view")]
    NotVisible(u32),
    /// The scene's floor polygon is empty.
    #[error("the scene has an empty floor polygon")]
    EmptyFloor,
    /// A direction label outside 1–8.
    #[error("direction label {0} is not one of 1-8")]
    BadDirection(u32),
    /// Encoding or writing an image failed.
    #[error("{path}: {source}")]
    Image {
        /// The file being written, or `<memory>`.
        path: String,
        /// The encoder's error.
        source: image::ImageError,
    },
}

/// Encodes an image as PNG bytes (for base64 data URLs).
pub fn to_png(img: &RgbImage) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    // Encoding an in-memory RGB8 buffer to PNG cannot fail: the buffer's size matches its
    // dimensions by construction and writing to a Vec does not error.
    img.write_to(&mut out, image::ImageFormat::Png)
        .expect("PNG encoding of an RGB8 buffer into memory");
    out.into_inner()
}

/// Writes an image to a PNG file.
pub fn save_png(img: &RgbImage, path: &Path) -> Result<(), RenderError> {
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|source| RenderError::Image {
            path: path.display().to_string(),
            source,
        })
}
