//! Reading and writing `tasks.json`. Types are read as text first so that an unknown type or
//! hand is reported with the task and the field, not only a line number.

use crate::difficulty::structural_kind;
use crate::error::TaskError;
use crate::model::{Hand, Interaction, InteractionType, Task, TaskEntry, TaskFile, TaskKind};
use crate::object_ref::ObjectRef;
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
struct RawFile {
    scene: String,
    tasks: Vec<RawTask>,
}

#[derive(Deserialize)]
struct RawTask {
    #[serde(default)]
    id: Option<String>,
    #[serde(default)]
    kind: Option<String>,
    prompt: String,
    mission: Vec<Vec<RawInteraction>>,
}

#[derive(Deserialize)]
struct RawInteraction {
    // The paper's listing says `object`, its prose and prompt say `target`: take both.
    #[serde(alias = "target")]
    object: String,
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    hand: Option<String>,
}

/// Parses one task given as JSON text in the paper's format (`prompt`, `mission`).
pub fn parse_task(json: &str) -> Result<Task, TaskError> {
    let raw: RawTask = serde_json::from_str(json).map_err(|source| TaskError::Json {
        path: "<task>".into(),
        source,
    })?;
    Ok(convert(raw, 0)?.task)
}

fn invalid(task: &str, prompt: &str, field: String, message: String) -> TaskError {
    TaskError::Invalid {
        path: None,
        task: task.to_string(),
        prompt: prompt.to_string(),
        field,
        message,
    }
}

fn convert(raw: RawTask, position: usize) -> Result<TaskEntry, TaskError> {
    let id = raw.id.unwrap_or_else(|| format!("#{position}"));
    let err = |field: String, message: String| invalid(&id, &raw.prompt, field, message);
    let mut mission = Vec::with_capacity(raw.mission.len());
    for (s, step) in raw.mission.into_iter().enumerate() {
        let mut out = Vec::with_capacity(step.len());
        for (k, i) in step.into_iter().enumerate() {
            let at = |f: &str| format!("mission[{s}][{k}].{f}");
            let kind = InteractionType::from_name(&i.kind).ok_or_else(|| {
                let known: Vec<&str> = InteractionType::ALL.iter().map(|t| t.name()).collect();
                err(
                    at("type"),
                    format!(
                        "unknown interaction type `{}` (known: {})",
                        i.kind,
                        known.join(", ")
                    ),
                )
            })?;
            ObjectRef::parse(&i.object).map_err(|m| err(at("object"), m))?;
            let hand = match i.hand.as_deref() {
                None => None,
                Some("left") => Some(Hand::Left),
                Some("right") => Some(Hand::Right),
                Some(other) => {
                    return Err(err(
                        at("hand"),
                        format!("`{other}` is not `left` or `right`"),
                    ))
                }
            };
            out.push(Interaction {
                object: i.object,
                kind,
                hand,
            });
        }
        mission.push(out);
    }
    let task = Task {
        prompt: raw.prompt.clone(),
        mission,
    };
    let kind = match raw.kind.as_deref() {
        None => structural_kind(&task),
        Some(name) => *TaskKind::ALL
            .iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                err(
                    "kind".into(),
                    format!("`{name}` is not single, simple, medium or hard"),
                )
            })?,
    };
    Ok(TaskEntry { id, kind, task })
}

/// Reads a scene's task file; ids missing from the file become `#<position>` and missing
/// kinds are read off the mission's structure.
pub fn load_task_file(path: &Path) -> Result<TaskFile, TaskError> {
    let text = std::fs::read_to_string(path).map_err(|source| TaskError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let raw: RawFile = serde_json::from_str(&text).map_err(|source| TaskError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    let tasks = raw
        .tasks
        .into_iter()
        .enumerate()
        .map(|(i, t)| convert(t, i).map_err(|e| e.in_file(path)))
        .collect::<Result<_, _>>()?;
    Ok(TaskFile {
        scene: raw.scene,
        tasks,
    })
}

/// Writes a task file as pretty JSON.
pub fn write_task_file(file: &TaskFile, path: &Path) -> Result<(), TaskError> {
    let text = serde_json::to_string_pretty(file).map_err(|source| TaskError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    std::fs::write(path, text + "\n").map_err(|source| TaskError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_papers_example() {
        let t = parse_task(
            r#"{"prompt": "Grab a book, then sit on the couch while turning on the light, and finally place the book somewhere.",
                "mission": [[{"object":"book stack*","type":"touch"}],
                            [{"object":"sofa1","type":"sit"}, {"target":"floor lamp1","type":"touch"}],
                            [{"object":"book stack","type":"touch"}]]}"#,
        )
        .unwrap();
        assert_eq!(t.mission.len(), 3);
        assert_eq!(t.mission[1][1].object, "floor lamp1");
        assert_eq!(t.mission[1][0].kind, InteractionType::Sit);
    }

    #[test]
    fn unknown_type_names_the_task_and_field() {
        let dir = std::env::temp_dir().join(format!("bibo_tasks_bad_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("tasks.json");
        std::fs::write(
            &path,
            r#"{"scene": "s", "tasks": [
                {"id": "ok", "prompt": "sit", "mission": [[{"object": "sofa1", "type": "sit"}]]},
                {"id": "bad", "prompt": "jump on the bed", "mission": [[{"object": "bed1", "type": "sleep"}, {"object": "bed1", "type": "jump"}]]}]}"#,
        )
        .unwrap();
        let msg = load_task_file(&path).unwrap_err().to_string();
        assert!(
            msg.contains("tasks.json")
                && msg.contains("task bad")
                && msg.contains("mission[0][1].type")
                && msg.contains("jump"),
            "{msg}"
        );
        std::fs::write(&path, r#"{"scene": "s", "tasks": [{"prompt": "x"}]}"#).unwrap();
        let msg = load_task_file(&path).unwrap_err().to_string();
        assert!(msg.contains("mission"), "{msg}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
