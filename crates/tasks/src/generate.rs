//! Rule-based task generation (paper B.1.3): single interactions for every eligible object,
//! and composite tasks from templates over the scene's objects, each validated against the
//! scene before it is kept.

use crate::difficulty::structural_kind;
use crate::geometry::object_gap;
use crate::model::{Interaction, InteractionType, Task, TaskEntry, TaskFile, TaskKind};
use crate::validate::{resolve, SIMULTANEOUS_RANGE};
use bibo_core::rng::Rng;
use bibo_core::scene::{Scene, SceneObject};

/// Most single-interaction tasks per scene (the paper has 6–18).
pub const MAX_SINGLE: usize = 18;
/// Most composite tasks per scene (the paper has 1–3).
pub const MAX_COMPOSITE: usize = 3;
/// Lifting is judged by height above the ground (> 0.25 m), so only objects standing on the
/// floor make lift tasks.
const FLOOR_LEVEL: f32 = 0.05;

/// The interactions an object affords, by category.
pub fn affordances(o: &SceneObject) -> Vec<InteractionType> {
    use InteractionType::*;
    match o.category.as_str() {
        "tv" | "monitor" | "wall painting" => vec![Watch],
        "sofa" | "armchair" | "chair" => vec![Sit],
        "bed" => vec![Sit, Sleep],
        "trinket" | "desk lamp" | "floor lamp" | "book stack" | "cup" | "small plant container" => {
            vec![Touch]
        }
        "large plant container" | "storage box" if o.placement.position[2] < FLOOR_LEVEL => {
            vec![Lift]
        }
        _ => vec![],
    }
}

/// An instruction phrase for one interaction with `name` (an object name, or "a cup").
fn phrase(kind: InteractionType, category: &str, name: &str, rng: &mut Rng) -> String {
    use InteractionType::*;
    let options: Vec<String> = match (kind, category) {
        (Watch, "tv") => vec![
            format!("watch {name}"),
            format!("watch some television on {name}"),
        ],
        (Watch, "monitor") => vec![
            format!("look at the screen of {name}"),
            format!("watch {name}"),
        ],
        (Watch, _) => vec![format!("look at {name}"), format!("admire {name}")],
        (Sit, "bed") => vec![
            format!("sit on the edge of {name}"),
            format!("sit on {name}"),
        ],
        (Sit, _) => vec![format!("sit on {name}"), format!("take a seat on {name}")],
        (Sleep, _) => vec![
            format!("lie down on {name}"),
            format!("sleep on {name}"),
            format!("have a rest on {name}"),
        ],
        (Touch, "desk lamp" | "floor lamp") => {
            vec![format!("turn on {name}"), format!("switch on {name}")]
        }
        (Touch, "book stack") => vec![format!("grab a book from {name}"), format!("touch {name}")],
        (Touch, _) => vec![format!("touch {name}"), format!("put a hand on {name}")],
        (Lift, _) => vec![format!("lift {name}"), format!("pick up {name}")],
        (Reach, _) => vec![format!("walk to {name}"), format!("go over to {name}")],
    };
    rng.pick(&options).cloned().unwrap_or_default()
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

fn one(object: &str, kind: InteractionType) -> Interaction {
    Interaction {
        object: object.to_string(),
        kind,
        hand: None,
    }
}

/// Generates the tasks of a scene, deterministically from `seed`.
pub fn generate_tasks(scene: &Scene, seed: u64) -> TaskFile {
    generate_tasks_where(scene, seed, &|_, _| true)
}

/// Like [`generate_tasks`], using an object for an interaction only where `usable` allows
/// (e.g. only where a person can walk up to it).
pub fn generate_tasks_where(
    scene: &Scene,
    seed: u64,
    usable: &dyn Fn(&SceneObject, InteractionType) -> bool,
) -> TaskFile {
    let ctx = Ctx { scene, usable };
    let mut rng = Rng::new(seed);
    let mut tasks = single_tasks(&ctx, &mut rng);
    tasks.extend(composite_tasks(&ctx, &mut rng));
    TaskFile {
        scene: scene.name.clone(),
        tasks,
    }
}

/// The scene and which of its objects tasks may use.
struct Ctx<'s> {
    scene: &'s Scene,
    usable: &'s dyn Fn(&SceneObject, InteractionType) -> bool,
}

impl<'s> Ctx<'s> {
    /// Every usable (interaction, object) pair, in scene order.
    fn offers(&self) -> Vec<(InteractionType, &'s SceneObject)> {
        self.scene
            .objects
            .iter()
            .flat_map(|o| affordances(o).into_iter().map(move |k| (k, o)))
            .filter(|(k, o)| (self.usable)(o, *k))
            .collect()
    }

    /// Usable objects affording `kind`.
    fn with(&self, kind: InteractionType) -> Vec<&'s SceneObject> {
        self.offers()
            .into_iter()
            .filter(|(k, _)| *k == kind)
            .map(|(_, o)| o)
            .collect()
    }
}

fn single_tasks(ctx: &Ctx, rng: &mut Rng) -> Vec<TaskEntry> {
    let scene = ctx.scene;
    let mut pool = ctx.offers();
    // Deterministic shuffle, then a cap, so large scenes do not flood one type.
    for i in (1..pool.len()).rev() {
        pool.swap(i, rng.int(0, i));
    }
    pool.truncate(MAX_SINGLE);
    pool.sort_by_key(|(k, o)| (*k, o.id));
    pool.into_iter()
        .enumerate()
        .map(|(n, (kind, o))| {
            // The only object of its category may be asked for by intent, with a bare
            // category name ("have a rest" → any bed), as the paper's prompts sometimes are.
            let unique = scene
                .objects
                .iter()
                .filter(|x| x.category == o.category)
                .count()
                == 1;
            let (prompt, object) = match abstract_phrase(kind, &o.category) {
                Some(options) if unique && rng.chance(0.3) => {
                    (rng.choose(options).to_string(), o.category.clone())
                }
                _ => (
                    capitalise(&phrase(kind, &o.category, &o.name, rng)),
                    o.name.clone(),
                ),
            };
            TaskEntry {
                id: format!("{}-{}", kind.name(), n + 1),
                kind: TaskKind::Single,
                task: Task {
                    prompt,
                    mission: vec![vec![one(&object, kind)]],
                },
            }
        })
        .collect()
}

/// Instructions that name only the wish, for the interactions that have such a phrasing.
fn abstract_phrase(kind: InteractionType, category: &str) -> Option<[&'static str; 2]> {
    use InteractionType::*;
    match (kind, category) {
        (Sleep, "bed") => Some(["Have a rest", "I am sleepy, lie down for a while"]),
        (Sit, "sofa") => Some(["Sit on the couch", "Take a seat on the sofa"]),
        (Watch, "tv") => Some(["Watch some TV", "See what is on television"]),
        (Touch, "floor lamp") => Some(["Turn on the floor lamp", "Switch on the standing lamp"]),
        (Lift, "storage box") => Some(["Pick up the box", "Lift the storage box off the floor"]),
        _ => None,
    }
}

fn composite_tasks(ctx: &Ctx, rng: &mut Rng) -> Vec<TaskEntry> {
    let scene = ctx.scene;
    let wanted = rng.int(1, MAX_COMPOSITE);
    let mut out = Vec::new();
    for attempt in 0..wanted * 6 {
        if out.len() == wanted {
            break;
        }
        let target =
            [TaskKind::Simple, TaskKind::Medium, TaskKind::Hard][(attempt + rng.int(0, 2)) % 3];
        let made = match target {
            TaskKind::Simple => simple(ctx, rng),
            TaskKind::Medium => medium(ctx, rng),
            _ => hard(ctx, rng),
        };
        let Some((task, intent)) = made else { continue };
        if resolve(&task, scene).is_err()
            || out
                .iter()
                .any(|e: &TaskEntry| e.task.mission == task.mission)
        {
            continue;
        }
        // Intent templates are medium at least, whatever their structure.
        let kind = if intent {
            structural_kind(&task).max(TaskKind::Medium)
        } else {
            structural_kind(&task)
        };
        out.push(TaskEntry {
            id: format!("{}-{}", kind.name(), out.len() + 1),
            kind,
            task,
        });
    }
    out
}

/// Two sequential interactions with different objects, no lifting.
fn simple(ctx: &Ctx, rng: &mut Rng) -> Option<(Task, bool)> {
    use InteractionType::*;
    let kinds = [Watch, Sit, Touch, Sleep];
    let a_kind = *rng.pick(&kinds)?;
    let b_kind = *rng.pick(&kinds)?;
    let a = *rng.pick(&ctx.with(a_kind))?;
    let b = *rng.pick(
        &ctx.with(b_kind)
            .into_iter()
            .filter(|o| o.id != a.id)
            .collect::<Vec<_>>(),
    )?;
    if a_kind == Sit && b_kind == Watch && rng.chance(0.5) {
        // Abstract form: the prompt names only the wish.
        let prompt = format!("I want to relax: sit on {} and enjoy {}", a.name, b.name);
        return Some((
            Task {
                prompt,
                mission: vec![vec![one(&a.name, Sit)], vec![one(&b.name, Watch)]],
            },
            false,
        ));
    }
    let prompt = format!(
        "{}, then {}",
        capitalise(&phrase(a_kind, &a.category, &a.name, rng)),
        phrase(b_kind, &b.category, &b.name, rng)
    );
    Some((
        Task {
            prompt,
            mission: vec![vec![one(&a.name, a_kind)], vec![one(&b.name, b_kind)]],
        },
        false,
    ))
}

/// Lifting something and then another interaction, or an intent to infer ("too dark").
fn medium(ctx: &Ctx, rng: &mut Rng) -> Option<(Task, bool)> {
    use InteractionType::*;
    if rng.chance(0.5) {
        let lamps: Vec<&SceneObject> = ctx
            .with(Touch)
            .into_iter()
            .filter(|o| o.category.ends_with("lamp"))
            .collect();
        let lamp = *rng.pick(&lamps)?;
        let seat = *rng.pick(&ctx.with(Sit))?;
        let prompt = format!(
            "It is too dark to read here. Make some light, then sit down on {}",
            seat.name
        );
        return Some((
            Task {
                prompt,
                mission: vec![vec![one(&lamp.name, Touch)], vec![one(&seat.name, Sit)]],
            },
            true,
        ));
    }
    let lifted = *rng.pick(&ctx.with(Lift))?;
    let then_kind = *rng.pick(&[Sit, Watch, Touch])?;
    let then = *rng.pick(
        &ctx.with(then_kind)
            .into_iter()
            .filter(|o| o.id != lifted.id)
            .collect::<Vec<_>>(),
    )?;
    let prompt = format!(
        "{}, then {}",
        capitalise(&phrase(Lift, &lifted.category, &lifted.name, rng)),
        phrase(then_kind, &then.category, &then.name, rng)
    );
    Some((
        Task {
            prompt,
            mission: vec![
                vec![one(&lifted.name, Lift)],
                vec![one(&then.name, then_kind)],
            ],
        },
        false,
    ))
}

/// Sitting while touching something within reach (the paper's book-and-lamp shape), or a long
/// tour of six interactions.
fn hard(ctx: &Ctx, rng: &mut Rng) -> Option<(Task, bool)> {
    use InteractionType::*;
    let pairs: Vec<(&SceneObject, &SceneObject)> = ctx
        .with(Sit)
        .into_iter()
        .flat_map(|s| {
            ctx.with(Touch)
                .into_iter()
                .filter(move |t| object_gap(s, t) <= SIMULTANEOUS_RANGE)
                .map(move |t| (s, t))
        })
        .collect();
    if let (Some(&(seat, near)), true) = (rng.pick(&pairs), rng.chance(0.7)) {
        let books = ctx
            .with(Touch)
            .into_iter()
            .filter(|o| o.category == "book stack" && o.id != near.id)
            .count();
        if books > 0 {
            // A book is fetched, carried while sitting, and put back on any book stack.
            let prompt = format!(
                "Grab a book, then sit on {} while you {}, and finally put the book back on a book stack",
                seat.name,
                phrase(Touch, &near.category, &near.name, rng)
            );
            let mission = vec![
                vec![one("book stack*", Touch)],
                vec![one(&seat.name, Sit), one(&near.name, Touch)],
                vec![one("book stack", Touch)],
            ];
            return Some((Task { prompt, mission }, false));
        }
        let prompt = format!(
            "{} while you {}",
            capitalise(&phrase(Sit, &seat.category, &seat.name, rng)),
            phrase(Touch, &near.category, &near.name, rng)
        );
        return Some((
            Task {
                prompt,
                mission: vec![vec![one(&seat.name, Sit), one(&near.name, Touch)]],
            },
            false,
        ));
    }
    let mut pool = ctx.offers();
    if pool.len() < 6 {
        return None;
    }
    for i in (1..pool.len()).rev() {
        pool.swap(i, rng.int(0, i));
    }
    let tour = &pool[..6];
    let mut phrases: Vec<String> = tour
        .iter()
        .map(|(k, o)| phrase(*k, &o.category, &o.name, rng))
        .collect();
    let last = phrases.pop()?;
    let prompt = format!(
        "{}, and finally {}",
        capitalise(&phrases.join(", then ")),
        last
    );
    let mission = tour.iter().map(|(k, o)| vec![one(&o.name, *k)]).collect();
    Some((Task { prompt, mission }, false))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validate::validate_task;
    use bibo_core::scene::{BoxPart, Placement, RoomType};

    fn obj(id: u32, name: &str, category: &str, at: [f32; 3]) -> SceneObject {
        SceneObject {
            id,
            name: name.into(),
            category: category.into(),
            placement: Placement {
                position: at,
                yaw: 0.0,
            },
            size: [0.4, 0.4, 0.4],
            parts: vec![BoxPart {
                name: "body".into(),
                center: [0.0, 0.0, 0.2],
                size: [0.4, 0.4, 0.4],
            }],
            dynamic: false,
            parent: None,
        }
    }

    fn scene() -> Scene {
        Scene {
            name: "gen".into(),
            room_type: RoomType::LivingRoom,
            floor: vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],
            wall_height: 2.8,
            objects: vec![
                obj(0, "sofa1", "sofa", [0.0, 0.0, 0.0]),
                obj(1, "floor lamp1", "floor lamp", [0.0, 0.8, 0.0]),
                obj(2, "tv1", "tv", [3.0, 0.0, 0.5]),
                obj(3, "storage box1", "storage box", [-3.0, 0.0, 0.0]),
                obj(4, "storage box2", "storage box", [-3.0, 3.0, 0.8]),
                obj(5, "book stack1", "book stack", [-3.0, 3.0, 1.2]),
                obj(6, "book stack2", "book stack", [2.0, 3.0, 0.7]),
                obj(7, "bed1", "bed", [2.0, -3.0, 0.0]),
                obj(8, "coffee table1", "coffee table", [1.0, 0.0, 0.0]),
            ],
        }
    }

    #[test]
    fn single_tasks_follow_the_affordance_rules() {
        let s = scene();
        let file = generate_tasks(&s, 1);
        let singles: Vec<&TaskEntry> = file
            .tasks
            .iter()
            .filter(|t| t.kind == TaskKind::Single)
            .collect();
        // A task means `obj` when its name is the object's or the bare category of a
        // category that has one object.
        let has = |obj: &str, kind: InteractionType| {
            let target = s.object(obj).unwrap();
            singles.iter().any(|t| {
                let i = &t.task.mission[0][0];
                i.kind == kind
                    && crate::object_ref::ObjectRef::parse(&i.object)
                        .unwrap()
                        .names(target)
            })
        };
        assert!(has("sofa1", InteractionType::Sit));
        assert!(has("bed1", InteractionType::Sit) && has("bed1", InteractionType::Sleep));
        assert!(has("tv1", InteractionType::Watch));
        assert!(has("floor lamp1", InteractionType::Touch));
        assert!(has("storage box1", InteractionType::Lift));
        assert!(
            !has("storage box2", InteractionType::Lift),
            "a box on a shelf already stands above 0.25 m"
        );
        assert!(
            !singles
                .iter()
                .any(|t| t.task.mission[0][0].object.starts_with("coffee table")),
            "tables afford nothing"
        );
        assert_eq!(singles.len(), 8);
        for t in &singles {
            let target = &t.task.mission[0][0].object;
            let indexed = crate::object_ref::ObjectRef::parse(target)
                .unwrap()
                .index
                .is_some();
            assert!(!t.task.prompt.is_empty());
            assert!(
                !indexed || t.task.prompt.contains(target.as_str()),
                "{:?}",
                t.task
            );
        }
    }

    #[test]
    fn unique_objects_are_sometimes_asked_for_by_intent() {
        let s = scene();
        let bare: Vec<TaskEntry> = (0..30)
            .flat_map(|seed| generate_tasks(&s, seed).tasks)
            .filter(|t| t.kind == TaskKind::Single && t.task.mission[0][0].object == "bed")
            .collect();
        assert!(!bare.is_empty(), "no intent-only bed task in 30 seeds");
        assert!(bare.iter().all(|t| !t.task.prompt.contains("bed1")));
        // Two book stacks: never a bare `book stack` single task.
        assert!((0..30)
            .flat_map(|seed| generate_tasks(&s, seed).tasks)
            .all(|t| t.kind != TaskKind::Single || t.task.mission[0][0].object != "book stack"));
    }

    #[test]
    fn generation_is_deterministic_and_every_task_validates() {
        let s = scene();
        assert_eq!(generate_tasks(&s, 5), generate_tasks(&s, 5));
        let mut composites = 0;
        for seed in 0..20 {
            let file = generate_tasks(&s, seed);
            for t in &file.tasks {
                validate_task(t, &s).unwrap();
                assert!(t.kind >= structural_kind(&t.task));
            }
            let c = file
                .tasks
                .iter()
                .filter(|t| t.kind != TaskKind::Single)
                .count();
            assert!(
                (1..=MAX_COMPOSITE).contains(&c),
                "seed {seed}: {c} composite tasks"
            );
            composites += c;
        }
        assert!(composites > 20);
    }
}
