//! Checks a task against its scene, as the paper's pipeline does: every target exists, every
//! type is known (the parser already insists), and simultaneous targets lie within 1 m of each
//! other. Wildcards are resolved in order, so a category named twice without `*` needs two
//! objects.

use crate::difficulty::{step_count, structural_kind};
use crate::error::TaskError;
use crate::geometry::object_gap;
use crate::model::{Task, TaskEntry, TaskKind};
use crate::object_ref::ObjectRef;
use bibo_core::scene::{Scene, SceneObject};

/// Simultaneous targets must lie within this distance of each other, m.
pub const SIMULTANEOUS_RANGE: f32 = 1.0;
/// Assignments tried per step before giving up on finding targets close enough.
const MAX_ASSIGNMENTS: usize = 100_000;

/// One possible resolution of a task's targets: object ids per step and interaction.
pub type Resolution = Vec<Vec<u32>>;

/// Validates a task; on success returns one way its names resolve to objects. Besides the
/// targets, the declared difficulty may not be below what the structure implies (it may be
/// above: inferring intent makes a task medium whatever its shape).
pub fn validate_task(entry: &TaskEntry, scene: &Scene) -> Result<Resolution, TaskError> {
    let invalid = |field: String, message: String| TaskError::Invalid {
        path: None,
        task: entry.id.clone(),
        prompt: entry.task.prompt.clone(),
        field,
        message,
    };
    let resolution = resolve(&entry.task, scene).map_err(|(f, m)| invalid(f, m))?;
    let implied = structural_kind(&entry.task);
    if entry.kind < implied {
        return Err(invalid(
            "kind".into(),
            format!(
                "declared {} but {} steps{} make it {}",
                entry.kind.name(),
                step_count(&entry.task),
                if implied == TaskKind::Hard {
                    " or simultaneous targets"
                } else {
                    ""
                },
                implied.name()
            ),
        ));
    }
    Ok(resolution)
}

/// Resolves a mission's names to objects, or says which field fails and why.
pub fn resolve(task: &Task, scene: &Scene) -> Result<Resolution, (String, String)> {
    if task.mission.is_empty() {
        return Err(("mission".into(), "has no steps".into()));
    }
    let mut visited: Vec<u32> = Vec::new();
    let mut out = Vec::new();
    for (s, step) in task.mission.iter().enumerate() {
        if step.is_empty() {
            return Err((format!("mission[{s}]"), "has no interactions".into()));
        }
        let mut refs = Vec::new();
        let mut candidates: Vec<Vec<&SceneObject>> = Vec::new();
        for (k, i) in step.iter().enumerate() {
            let field = format!("mission[{s}][{k}].object");
            let r = ObjectRef::parse(&i.object).map_err(|m| (field.clone(), m))?;
            let c = r.candidates(scene, &visited);
            if c.is_empty() {
                let why = if r.names_any(scene) {
                    "every matching object is already visited"
                } else {
                    "no object matches it"
                };
                return Err((
                    field,
                    format!("`{}` in scene `{}`: {why}", i.object, scene.name),
                ));
            }
            refs.push(r);
            candidates.push(c);
        }
        let bare: Vec<bool> = refs.iter().map(|r| r.index.is_none()).collect();
        let pick = close_assignment(&candidates, &bare).ok_or_else(|| {
            (
                format!("mission[{s}]"),
                format!(
                    "no choice of distinct targets lies within {SIMULTANEOUS_RANGE} m of each other"
                ),
            )
        })?;
        for (r, id) in refs.iter().zip(&pick) {
            if !r.keep {
                visited.push(*id);
            }
        }
        out.push(pick);
    }
    Ok(out)
}

/// The first choice of one candidate per interaction with all pairs within range, bare
/// (wildcard) names taking different objects from each other, as the evaluator requires.
fn close_assignment(candidates: &[Vec<&SceneObject>], bare: &[bool]) -> Option<Vec<u32>> {
    let mut index = vec![0usize; candidates.len()];
    for _ in 0..MAX_ASSIGNMENTS {
        let chosen: Vec<&SceneObject> = index.iter().zip(candidates).map(|(&i, c)| c[i]).collect();
        let close = chosen.iter().enumerate().all(|(a, x)| {
            chosen[a + 1..].iter().enumerate().all(|(d, y)| {
                let b = a + 1 + d;
                if x.id == y.id {
                    !(bare[a] && bare[b])
                } else {
                    object_gap(x, y) <= SIMULTANEOUS_RANGE
                }
            })
        });
        if close {
            return Some(chosen.iter().map(|o| o.id).collect());
        }
        // Next combination, odometer style.
        let mut k = 0;
        loop {
            if k == index.len() {
                return None;
            }
            index[k] += 1;
            if index[k] < candidates[k].len() {
                break;
            }
            index[k] = 0;
            k += 1;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Interaction, InteractionType};
    use bibo_core::scene::{Placement, RoomType};

    fn obj(id: u32, name: &str, category: &str, x: f32) -> SceneObject {
        SceneObject {
            id,
            name: name.into(),
            category: category.into(),
            placement: Placement {
                position: [x, 0.0, 0.0],
                yaw: 0.0,
            },
            size: [0.5, 0.5, 0.5],
            parts: vec![],
            dynamic: false,
            parent: None,
        }
    }

    fn scene() -> Scene {
        Scene {
            name: "test".into(),
            room_type: RoomType::LivingRoom,
            floor: vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],
            wall_height: 2.8,
            objects: vec![
                obj(0, "sofa1", "sofa", 0.0),
                obj(1, "floor lamp1", "floor lamp", 0.9),
                obj(2, "floor lamp2", "floor lamp", 4.0),
                obj(3, "cup1", "cup", 3.0),
            ],
        }
    }

    fn entry(steps: &[&[(&str, InteractionType)]]) -> TaskEntry {
        TaskEntry {
            id: "t".into(),
            kind: TaskKind::Hard,
            task: Task {
                prompt: "p".into(),
                mission: steps
                    .iter()
                    .map(|s| {
                        s.iter()
                            .map(|(o, k)| Interaction {
                                object: o.to_string(),
                                kind: *k,
                                hand: None,
                            })
                            .collect()
                    })
                    .collect(),
            },
        }
    }

    #[test]
    fn accepts_existing_targets_and_close_simultaneous_ones() {
        use InteractionType::*;
        let r = validate_task(
            &entry(&[&[("sofa1", Sit), ("floor lamp", Touch)]]),
            &scene(),
        )
        .unwrap();
        assert_eq!(r, vec![vec![0, 1]]);
    }

    #[test]
    fn rejects_missing_targets_far_simultaneous_ones_and_revisits() {
        use InteractionType::*;
        let e = validate_task(&entry(&[&[("bed1", Sleep)]]), &scene())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("mission[0][0].object") && e.contains("bed1"),
            "{e}"
        );
        let e = validate_task(
            &entry(&[&[("sofa1", Sit), ("floor lamp2", Touch)]]),
            &scene(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("mission[0]:") && e.contains("1 m"), "{e}");
        // One cup: a second bare `cup` has nothing left, unless the first kept it with `*`.
        let e = validate_task(&entry(&[&[("cup", Touch)], &[("cup", Touch)]]), &scene())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("mission[1][0].object") && e.contains("already visited"),
            "{e}"
        );
        assert!(validate_task(&entry(&[&[("cup*", Touch)], &[("cup", Touch)]]), &scene()).is_ok());
        assert!(validate_task(&entry(&[]), &scene()).is_err());
        // Two bare `cup`s at once need two cups; the scene has one.
        let e = validate_task(&entry(&[&[("cup", Touch), ("cup", Touch)]]), &scene()).unwrap_err();
        assert!(e.to_string().contains("distinct"), "{e}");
    }

    #[test]
    fn declared_difficulty_may_not_be_below_the_structure() {
        use InteractionType::*;
        let mut e = entry(&[&[("sofa1", Sit), ("floor lamp1", Touch)]]);
        e.kind = TaskKind::Simple;
        let msg = validate_task(&e, &scene()).unwrap_err().to_string();
        assert!(msg.contains("kind") && msg.contains("hard"), "{msg}");
        let mut intent = entry(&[&[("floor lamp1", Touch)]]);
        intent.kind = TaskKind::Medium;
        assert!(
            validate_task(&intent, &scene()).is_ok(),
            "a single interaction may be medium for its intent"
        );
    }
}
