//! The paper's difficulty criteria, read off a mission's structure.

use crate::model::{InteractionType, Task, TaskKind};
use crate::object_ref::ObjectRef;

/// Steps of a mission as the paper counts them: every interaction is one, and so is walking
/// between consecutive steps whose targets differ ("sit on sofa1, then on sofa2" is 3).
pub fn step_count(task: &Task) -> usize {
    let interactions: usize = task.mission.iter().map(Vec::len).sum();
    let walks = task
        .mission
        .windows(2)
        .filter(|w| targets(&w[0]) != targets(&w[1]))
        .count();
    interactions + walks
}

/// The distinct objects a step names, as (category, index); unparsable names stand for
/// themselves.
fn targets(step: &[crate::model::Interaction]) -> Vec<(String, Option<u32>)> {
    let mut t: Vec<(String, Option<u32>)> = step
        .iter()
        .map(|i| {
            ObjectRef::parse(&i.object)
                .map(|r| (r.category, r.index))
                .unwrap_or_else(|_| (i.object.clone(), None))
        })
        .collect();
    t.sort();
    t.dedup();
    t
}

/// The difficulty the structure alone implies: single, or hard for more than 10 steps or
/// simultaneous interactions with several objects, medium for 4–10 steps or lifting, else
/// simple. (Inferring user intent also makes a task medium; only its author knows that.)
pub fn structural_kind(task: &Task) -> TaskKind {
    let interactions: usize = task.mission.iter().map(Vec::len).sum();
    if interactions == 1 {
        return TaskKind::Single;
    }
    let steps = step_count(task);
    let simultaneous_objects = task.mission.iter().any(|s| targets(s).len() > 1);
    let lifts = task
        .mission
        .iter()
        .flatten()
        .any(|i| i.kind == InteractionType::Lift);
    if steps > 10 || simultaneous_objects {
        TaskKind::Hard
    } else if steps >= 4 || lifts {
        TaskKind::Medium
    } else {
        TaskKind::Simple
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Interaction;

    fn step(pairs: &[(&str, InteractionType)]) -> Vec<Interaction> {
        pairs
            .iter()
            .map(|(o, k)| Interaction {
                object: o.to_string(),
                kind: *k,
                hand: None,
            })
            .collect()
    }

    #[test]
    fn counts_steps_like_the_paper() {
        use InteractionType::*;
        let t = Task {
            prompt: String::new(),
            mission: vec![step(&[("sofa1", Sit)]), step(&[("sofa2", Sit)])],
        };
        assert_eq!(step_count(&t), 3);
        assert_eq!(structural_kind(&t), TaskKind::Simple);
        let same = Task {
            prompt: String::new(),
            mission: vec![step(&[("bed1", Sit)]), step(&[("bed1", Sleep)])],
        };
        assert_eq!(step_count(&same), 2);
        let lift = Task {
            prompt: String::new(),
            mission: vec![step(&[("storage box1", Lift)]), step(&[("sofa1", Sit)])],
        };
        assert_eq!(structural_kind(&lift), TaskKind::Medium);
        let four = Task {
            prompt: String::new(),
            mission: vec![
                step(&[("sofa1", Sit)]),
                step(&[("tv1", Watch)]),
                step(&[("cup1", Touch)]),
            ],
        };
        assert_eq!(step_count(&four), 5);
        assert_eq!(structural_kind(&four), TaskKind::Medium);
        let together = Task {
            prompt: String::new(),
            mission: vec![step(&[("sofa1", Sit), ("floor lamp1", Touch)])],
        };
        assert_eq!(structural_kind(&together), TaskKind::Hard);
        let long = Task {
            prompt: String::new(),
            mission: (1..=6)
                .map(|i| step(&[(&format!("cup{i}"), Touch)]))
                .collect(),
        };
        assert_eq!(step_count(&long), 11);
        assert_eq!(structural_kind(&long), TaskKind::Hard);
        let single = Task {
            prompt: String::new(),
            mission: vec![step(&[("bed1", Sleep)])],
        };
        assert_eq!(structural_kind(&single), TaskKind::Single);
    }
}
