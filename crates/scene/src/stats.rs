//! Dataset statistics as the paper reports them (B.1.1): rooms, floor areas, object
//! categories and tasks per type and difficulty.

use crate::error::{io, Result};
use crate::floor::floor_area;
use crate::generate::ScenePaths;
use crate::scene_file::load_scene;
use bibo_core::scene::RoomType;
use bibo_tasks::difficulty::step_count;
use bibo_tasks::{load_task_file, InteractionType, TaskKind};
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

/// Statistics of a directory of scenes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Number of scenes.
    pub scenes: usize,
    /// Living rooms among them.
    pub living_rooms: usize,
    /// Bedrooms among them.
    pub bedrooms: usize,
    /// Smallest, mean and largest floor area, m².
    pub floor_area: [f32; 3],
    /// Objects per category.
    pub categories: BTreeMap<String, usize>,
    /// Single-interaction tasks per interaction type; reach counts every single task, since
    /// each one implies reaching its target first.
    pub single_tasks: BTreeMap<InteractionType, usize>,
    /// Tasks per difficulty.
    pub tasks_by_kind: BTreeMap<TaskKind, usize>,
    /// Composite tasks per length in steps (the paper's step counting).
    pub composite_lengths: BTreeMap<usize, usize>,
    /// Fewest, mean and most objects in a scene.
    pub objects_per_scene: [f32; 3],
}

/// Reads every scene directory (one holding `scene.json`) under `dir` and counts.
pub fn scene_stats(dir: &Path) -> Result<Stats> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(io(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("scene.json").is_file())
        .collect();
    entries.sort();
    let mut s = Stats {
        floor_area: [f32::INFINITY, 0.0, 0.0],
        objects_per_scene: [f32::INFINITY, 0.0, 0.0],
        ..Stats::default()
    };
    for scene_dir in entries {
        let paths = ScenePaths::in_dir(&scene_dir);
        let scene = load_scene(&scene_dir)?;
        s.scenes += 1;
        match scene.room_type {
            RoomType::LivingRoom => s.living_rooms += 1,
            RoomType::Bedroom => s.bedrooms += 1,
        }
        let a = floor_area(&scene.floor);
        s.floor_area = [
            s.floor_area[0].min(a),
            s.floor_area[1] + a,
            s.floor_area[2].max(a),
        ];
        let n = scene.objects.len() as f32;
        s.objects_per_scene = [
            s.objects_per_scene[0].min(n),
            s.objects_per_scene[1] + n,
            s.objects_per_scene[2].max(n),
        ];
        for o in &scene.objects {
            *s.categories.entry(o.category.clone()).or_insert(0) += 1;
        }
        if paths.tasks_json.is_file() {
            for t in load_task_file(&paths.tasks_json)?.tasks {
                *s.tasks_by_kind.entry(t.kind).or_insert(0) += 1;
                if t.kind != TaskKind::Single {
                    *s.composite_lengths.entry(step_count(&t.task)).or_insert(0) += 1;
                }
                if t.kind == TaskKind::Single {
                    *s.single_tasks.entry(InteractionType::Reach).or_insert(0) += 1;
                    if let Some(i) = t.task.mission.first().and_then(|step| step.first()) {
                        if i.kind != InteractionType::Reach {
                            *s.single_tasks.entry(i.kind).or_insert(0) += 1;
                        }
                    }
                }
            }
        }
    }
    if s.scenes == 0 {
        s.floor_area = [0.0; 3];
        s.objects_per_scene = [0.0; 3];
    } else {
        s.floor_area[1] /= s.scenes as f32;
        s.objects_per_scene[1] /= s.scenes as f32;
    }
    Ok(s)
}

impl fmt::Display for Stats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "scenes: {} ({} living rooms, {} bedrooms)",
            self.scenes, self.living_rooms, self.bedrooms
        )?;
        let [lo, mean, hi] = self.floor_area;
        writeln!(f, "floor area: {lo:.2} to {hi:.2} m², mean {mean:.2} m²")?;
        let objects: usize = self.categories.values().sum();
        let [fewest, mean_objects, most] = self.objects_per_scene;
        writeln!(
            f,
            "objects: {objects} in {} categories ({fewest} to {most} per scene, mean {mean_objects:.1})",
            self.categories.len()
        )?;
        for (c, n) in &self.categories {
            writeln!(f, "  {c}: {n}")?;
        }
        let single = self
            .tasks_by_kind
            .get(&TaskKind::Single)
            .copied()
            .unwrap_or(0);
        let composite: usize = self
            .tasks_by_kind
            .iter()
            .filter(|(k, _)| **k != TaskKind::Single)
            .map(|(_, n)| n)
            .sum();
        writeln!(
            f,
            "single-interaction tasks: {single} (reach is implied by each)"
        )?;
        for (k, n) in &self.single_tasks {
            writeln!(f, "  {k}: {n}")?;
        }
        writeln!(f, "composite tasks: {composite}")?;
        let lengths: Vec<String> = self
            .composite_lengths
            .iter()
            .map(|(l, n)| format!("{l}: {n}"))
            .collect();
        writeln!(f, "  by length in steps: {}", lengths.join(", "))?;
        for (k, n) in self
            .tasks_by_kind
            .iter()
            .filter(|(k, _)| **k != TaskKind::Single)
        {
            writeln!(f, "  {}: {n}", k.name())?;
        }
        Ok(())
    }
}
