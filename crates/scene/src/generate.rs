//! The dataset generator: seeded rooms, furnished and named, written to disk.

use crate::catalog::Category;
use crate::error::{io, Result};
use crate::floor::sample_floor;
use crate::hierarchy::assign_parents;
use crate::layout::furnish;
use crate::walkable::WalkMap;
use bibo_core::rng::Rng;
use bibo_core::scene::{RoomType, Scene, SceneObject};
use bibo_tasks::success::Criteria;
use bibo_tasks::InteractionType;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Wall height of every generated room, m.
pub const WALL_HEIGHT: f32 = 2.8;

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct GenOptions {
    /// Number of scenes.
    pub count: usize,
    /// Seed of the whole dataset; scene `i` depends only on the seed and `i`.
    pub seed: u64,
    /// Share of living rooms, 0–1; the rest are bedrooms, interleaved evenly.
    pub living_room_share: f32,
}

impl Default for GenOptions {
    fn default() -> Self {
        // The paper's dataset: 100 scenes, half living rooms, half bedrooms.
        Self {
            count: 100,
            seed: 0,
            living_room_share: 0.5,
        }
    }
}

/// Where one generated scene's files are.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenePaths {
    /// The scene's directory.
    pub dir: PathBuf,
    /// Its `scene.json`.
    pub scene_json: PathBuf,
    /// Its `tasks.json`.
    pub tasks_json: PathBuf,
    /// Its floor plan `floorplan.png`.
    pub floorplan_png: PathBuf,
}

impl ScenePaths {
    /// The file names inside a scene directory.
    pub fn in_dir(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            scene_json: dir.join("scene.json"),
            tasks_json: dir.join("tasks.json"),
            floorplan_png: dir.join("floorplan.png"),
        }
    }
}

/// The room type of scene `index`: living rooms spread evenly at the requested share.
pub fn room_type(opts: &GenOptions, index: usize) -> RoomType {
    let share = opts.living_room_share.clamp(0.0, 1.0) as f64;
    let before = (index as f64 * share).floor();
    let after = ((index + 1) as f64 * share).floor();
    if after > before {
        RoomType::LivingRoom
    } else {
        RoomType::Bedroom
    }
}

/// Builds scene `index` of the dataset in memory.
pub fn build_scene(opts: &GenOptions, index: usize) -> Scene {
    let room = room_type(opts, index);
    let mut rng = Rng::derive(opts.seed, index as u64);
    let floor = sample_floor(room, &mut rng);
    let placed = furnish(room, &floor, &mut rng);
    let mut counts: BTreeMap<Category, usize> = BTreeMap::new();
    let mut objects: Vec<SceneObject> = placed
        .into_iter()
        .enumerate()
        .map(|(i, p)| {
            let n = counts.entry(p.category).or_insert(0);
            *n += 1;
            SceneObject {
                id: i as u32,
                name: format!("{}{}", p.category.name(), n),
                category: p.category.name().to_string(),
                placement: p.placement,
                size: p.model.size,
                parts: p.model.parts,
                dynamic: p.category.is_dynamic(),
                parent: None,
            }
        })
        .collect();
    assign_parents(&mut objects);
    let prefix = match room {
        RoomType::LivingRoom => "livingroom",
        RoomType::Bedroom => "bedroom",
    };
    Scene {
        name: format!("{prefix}_{index:04}"),
        room_type: room,
        floor,
        wall_height: WALL_HEIGHT,
        objects,
    }
}

/// Radius of the body that must fit between furniture for a target to count as reachable, m.
pub const BODY_RADIUS: f32 = 0.2;
/// Farthest a viewing spot may be from what is watched, m.
pub const VIEW_DISTANCE: f32 = 4.0;

/// The tasks of a scene, using only targets a person can walk up to (within the 0.5 m reach
/// criterion) or, for watching, stand in front of: the automatic stand-in for the paper's
/// manual review of achievability.
pub fn scene_tasks(scene: &Scene, seed: u64) -> bibo_tasks::TaskFile {
    let map = WalkMap::new(scene, BODY_RADIUS);
    let usable = |o: &SceneObject, kind: InteractionType| match (&map, kind) {
        (None, _) => false,
        (Some(m), InteractionType::Watch) => m.can_view(o, VIEW_DISTANCE),
        (Some(m), _) => m.can_reach(o, Criteria::default().reach_distance),
    };
    bibo_tasks::generate::generate_tasks_where(scene, seed, &usable)
}

/// Generates the dataset into `out`: per scene a directory with `scene.json`, one URDF per
/// object and the walls, `tasks.json` and `floorplan.png`.
pub fn generate_scenes(opts: &GenOptions, out: &Path) -> Result<Vec<ScenePaths>> {
    std::fs::create_dir_all(out).map_err(io(out))?;
    (0..opts.count)
        .map(|i| {
            let scene = build_scene(opts, i);
            let paths = ScenePaths::in_dir(&out.join(&scene.name));
            crate::scene_file::write_scene(&scene, &paths.dir)?;
            let tasks = scene_tasks(&scene, opts.seed ^ (i as u64).rotate_left(17));
            bibo_tasks::write_task_file(&tasks, &paths.tasks_json)?;
            crate::floorplan::write_floorplan(&scene, &paths.floorplan_png)?;
            Ok(paths)
        })
        .collect()
}
