//! `scene.json`: the scene file the simulator and planners load, next to one URDF per object.
//! Geometry lives in the URDFs; the scene file holds poses, names, categories, fronts,
//! parents and the floor. [`load_scene`] checks everything and names the file and field at
//! fault.

use crate::catalog::{Category, DYNAMIC_DENSITY};
use crate::error::{io, Result, SceneError};
use crate::floor::floor_area;
use crate::urdf::{check_walls, object_urdf, read_parts, walls_urdf};
use bibo_core::scene::{parts_bounds, Placement, RoomType, Scene, SceneObject};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Version of the scene file layout.
pub const FORMAT_VERSION: u32 = 1;

/// The whole of `scene.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneFile {
    /// Layout version, [`FORMAT_VERSION`].
    pub version: u32,
    /// Scene name.
    pub name: String,
    /// Room type.
    pub room_type: RoomType,
    /// Floor polygon, counter-clockwise, metres.
    pub floor: Vec<[f32; 2]>,
    /// Floor area, m² (informational).
    pub floor_area: f32,
    /// Wall height, m.
    pub wall_height: f32,
    /// The walls' URDF, relative to the scene directory, in the world frame.
    pub walls_urdf: String,
    /// The objects.
    pub objects: Vec<ObjectEntry>,
}

/// One object of `scene.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectEntry {
    /// Unique id.
    pub id: u32,
    /// Unique name, category plus index.
    pub name: String,
    /// Category.
    pub category: String,
    /// Its URDF, relative to the scene directory, in the object's frame.
    pub urdf: String,
    /// Position of the object origin (bottom centre of its bounding box).
    pub position: [f32; 3],
    /// Yaw about +Z, radians.
    pub yaw: f32,
    /// Unit vector of the object's front (+X of its frame) on the floor.
    pub front: [f32; 2],
    /// Bounding box full extents in the object frame.
    pub size: [f32; 3],
    /// Whether physics moves it.
    pub dynamic: bool,
    /// Mass in kg for dynamic objects (density 50 kg/m³), `null` for static ones.
    pub mass: Option<f32>,
    /// Name of the object it stands on or in.
    pub parent: Option<String>,
}

fn urdf_file_name(object_name: &str) -> String {
    format!("urdf/{}.urdf", object_name.replace(' ', "_"))
}

/// Writes `scene.json`, `urdf/<object>.urdf` and `urdf/walls.urdf` into `dir`.
pub fn write_scene(scene: &Scene, dir: &Path) -> Result<()> {
    let urdf_dir = dir.join("urdf");
    std::fs::create_dir_all(&urdf_dir).map_err(io(&urdf_dir))?;
    let write = |rel: &str, text: String| -> Result<()> {
        let path = dir.join(rel);
        std::fs::write(&path, text).map_err(io(path))
    };
    let walls = "urdf/walls.urdf".to_string();
    write(
        &walls,
        walls_urdf(&scene.floor, scene.wall_height).map_err(|message| SceneError::Urdf {
            path: dir.join(&walls),
            message,
        })?,
    )?;
    let mut objects = Vec::new();
    for o in &scene.objects {
        let rel = urdf_file_name(&o.name);
        write(
            &rel,
            object_urdf(o).map_err(|message| SceneError::Urdf {
                path: dir.join(&rel),
                message,
            })?,
        )?;
        let volume: f32 = o
            .parts
            .iter()
            .map(|p| p.size[0] * p.size[1] * p.size[2])
            .sum();
        objects.push(ObjectEntry {
            id: o.id,
            name: o.name.clone(),
            category: o.category.clone(),
            urdf: rel,
            position: o.placement.position,
            yaw: o.placement.yaw,
            front: o.placement.front(),
            size: o.size,
            dynamic: o.dynamic,
            mass: o.dynamic.then_some(DYNAMIC_DENSITY * volume),
            parent: o
                .parent
                .and_then(|p| scene.object_by_id(p))
                .map(|p| p.name.clone()),
        });
    }
    let file = SceneFile {
        version: FORMAT_VERSION,
        name: scene.name.clone(),
        room_type: scene.room_type,
        floor: scene.floor.clone(),
        floor_area: floor_area(&scene.floor),
        wall_height: scene.wall_height,
        walls_urdf: walls,
        objects,
    };
    let path = dir.join("scene.json");
    let text = serde_json::to_string_pretty(&file).map_err(|source| SceneError::Json {
        path: path.clone(),
        source,
    })?;
    std::fs::write(&path, text + "\n").map_err(io(path))
}

/// Reads and parses `dir/scene.json` without checking it.
pub fn read_scene_file(dir: &Path) -> Result<SceneFile> {
    let path = dir.join("scene.json");
    let text = std::fs::read_to_string(&path).map_err(io(&path))?;
    serde_json::from_str(&text).map_err(|source| SceneError::Json { path, source })
}

/// Loads and validates a scene directory written by [`write_scene`]: known categories,
/// unique ids and names, readable URDFs whose boxes fit the stated size, fronts that agree
/// with the yaw, parents that exist, a floor polygon with an area.
pub fn load_scene(dir: &Path) -> Result<Scene> {
    let file = read_scene_file(dir)?;
    let path = dir.join("scene.json");
    let field = |field: String, message: String| SceneError::Field {
        path: path.clone(),
        field,
        message,
    };
    if file.version != FORMAT_VERSION {
        return Err(field(
            "version".into(),
            format!(
                "unsupported version {} (this build reads {FORMAT_VERSION})",
                file.version
            ),
        ));
    }
    if file.floor.len() < 3 || floor_area(&file.floor) <= 0.0 {
        return Err(field(
            "floor".into(),
            "needs at least three corners enclosing an area".into(),
        ));
    }
    let walls = dir.join(&file.walls_urdf);
    let wall_count = check_walls(&walls)
        .map_err(|m| field("walls_urdf".into(), format!("{}: {m}", walls.display())))?;
    if wall_count != file.floor.len() {
        return Err(field(
            "walls_urdf".into(),
            format!(
                "{} walls for a floor of {} edges",
                wall_count,
                file.floor.len()
            ),
        ));
    }
    let (mut ids, mut names) = (BTreeSet::new(), BTreeSet::new());
    let mut objects = Vec::new();
    for (i, e) in file.objects.iter().enumerate() {
        let at = |f: &str| format!("objects[{i}].{f}");
        if !ids.insert(e.id) {
            return Err(field(
                at("id"),
                format!("id {} is used by more than one object", e.id),
            ));
        }
        if !names.insert(e.name.as_str()) {
            return Err(field(
                at("name"),
                format!("name `{}` is used by more than one object", e.name),
            ));
        }
        if Category::from_name(&e.category).is_none() {
            return Err(field(
                at("category"),
                format!("unknown category `{}`", e.category),
            ));
        }
        if !e.name.starts_with(&e.category) {
            return Err(field(
                at("name"),
                format!(
                    "`{}` does not start with its category `{}`",
                    e.name, e.category
                ),
            ));
        }
        let yaw_front = Placement {
            position: e.position,
            yaw: e.yaw,
        }
        .front();
        if (yaw_front[0] - e.front[0]).abs() > 1e-3 || (yaw_front[1] - e.front[1]).abs() > 1e-3 {
            return Err(field(
                at("front"),
                format!(
                    "{:?} disagrees with yaw {} (expected {yaw_front:?})",
                    e.front, e.yaw
                ),
            ));
        }
        let parts = check_urdf(dir, &e.urdf).map_err(|m| field(at("urdf"), m))?;
        check_parts_fit(&parts, e.size).map_err(|m| field(at("size"), m))?;
        objects.push(SceneObject {
            id: e.id,
            name: e.name.clone(),
            category: e.category.clone(),
            placement: Placement {
                position: e.position,
                yaw: e.yaw,
            },
            size: e.size,
            parts,
            dynamic: e.dynamic,
            parent: None,
        });
    }
    for (i, e) in file.objects.iter().enumerate() {
        if let Some(p) = &e.parent {
            let parent = file.objects.iter().find(|o| &o.name == p).ok_or_else(|| {
                field(
                    format!("objects[{i}].parent"),
                    format!("no object is named `{p}`"),
                )
            })?;
            if parent.id == e.id {
                return Err(field(
                    format!("objects[{i}].parent"),
                    "an object cannot be its own parent".into(),
                ));
            }
            objects[i].parent = Some(parent.id);
        }
    }
    Ok(Scene {
        name: file.name,
        room_type: file.room_type,
        floor: file.floor,
        wall_height: file.wall_height,
        objects,
    })
}

fn check_urdf(dir: &Path, rel: &str) -> Result<Vec<bibo_core::scene::BoxPart>, String> {
    let path: PathBuf = dir.join(rel);
    if !path.is_file() {
        return Err(format!("URDF file {} does not exist", path.display()));
    }
    read_parts(&path).map_err(|m| format!("{}: {m}", path.display()))
}

/// The parts' bounding box must be the stated size, bottom-centred on the origin.
fn check_parts_fit(parts: &[bibo_core::scene::BoxPart], size: [f32; 3]) -> Result<(), String> {
    let (lo, hi) = parts_bounds(parts).ok_or("the URDF has no boxes")?;
    let expect_lo = [-size[0] / 2.0, -size[1] / 2.0, 0.0];
    let expect_hi = [size[0] / 2.0, size[1] / 2.0, size[2]];
    for k in 0..3 {
        if (lo[k] - expect_lo[k]).abs() > 1e-3 || (hi[k] - expect_hi[k]).abs() > 1e-3 {
            return Err(format!(
                "{size:?} does not match the URDF boxes, which span {lo:?} to {hi:?}"
            ));
        }
    }
    Ok(())
}
