//! Whole-directory check for a scene: the scene loads and every task in its `tasks.json`
//! validates against it.

use crate::error::Result;
use crate::generate::ScenePaths;
use crate::scene_file::load_scene;
use bibo_tasks::{load_task_file, validate_task, TaskError};
use std::path::Path;

/// Loads the scene in `dir` and validates each of its tasks; returns how many tasks passed.
/// Errors name the file, the task and the field.
pub fn check_scene_dir(dir: &Path) -> Result<usize> {
    let paths = ScenePaths::in_dir(dir);
    let scene = load_scene(dir)?;
    let file = load_task_file(&paths.tasks_json)?;
    if file.scene != scene.name {
        return Err(TaskError::Invalid {
            path: Some(paths.tasks_json.clone()),
            task: "-".into(),
            prompt: String::new(),
            field: "scene".into(),
            message: format!(
                "names scene `{}`, but the directory holds `{}`",
                file.scene, scene.name
            ),
        }
        .into());
    }
    for t in &file.tasks {
        validate_task(t, &scene).map_err(|e| e.in_file(&paths.tasks_json))?;
    }
    Ok(file.tasks.len())
}
