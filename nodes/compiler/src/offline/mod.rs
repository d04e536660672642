//! The offline planner: a rule-based [`Backend`] so the compiler runs without a VLM.
//!
//! - refinement: [`parse::parse_instruction`] reads the instruction against a lexicon of
//!   verbs, wishes and nouns ([`lexicon`]) and the scene's object names;
//! - next action: starts the clear instructions in order, a step's simultaneous ones together,
//!   stops a step's actions once all are done, stops a failed one and then gives up, and
//!   follows a reflection note's "stop" fix;
//! - attributes: by interaction (sit, sleep, touch: contact; lift: manipulation; watch:
//!   distal; reach: non-contact) with the ground-truth planner's key joints and captions;
//! - pose: direction labels by preference per interaction (seats from the front, beds from
//!   the side, others nearest the agent), a viewing distance near 1.5 m, facing the anchor
//!   (the way the seat faces to sit, away from the bed to lie down); while other actions go
//!   on, the label nearest the agent's pose;
//! - key joints: the ground-truth planner's target point
//!   ([`bibo_state_machine::gt_planner::key_joint_targets`]), answered as the grid cell whose
//!   back-projected point lies nearest to it; a seat's hips go right behind the stand point
//!   (or towards the step's other objects).

pub mod lexicon;
pub mod parse;

use bibo_core::labels::{DirectionLabel, DistanceLabel, FacingLabel, GridLabel, JointDirection};
use bibo_core::scene::{Scene, SceneObject};
use bibo_state_machine::geometry::part_box;
use bibo_state_machine::gt_planner::{headroom, key_joint_targets, seat_part};
use bibo_tasks::{Hand, InteractionType};

use crate::backend::StageContext;
use crate::backend::{
    AttributeQuery, Attributes, Backend, DirectionQuery, DistanceQuery, FacingQuery,
    InteractionKind, JointAnswer, JointMode, JointQuery, KeyJoint, PlanAnswer, PlanQuery,
    PoseQuery, Progress, RefineAnswer, RefineQuery, Roles, Stage, StageError, StandPoseAnswer,
};
use crate::grid::ObjectGrid;
use crate::pipeline::DISTANCE_LABELS;
use parse::{parse_clear, parse_instruction, Clause};

/// The rule-based backend.
#[derive(Debug, Default, Clone)]
pub struct OfflinePlanner;

/// The interaction type, key joints and IK flag of an interaction.
pub fn interaction_attributes(
    kind: InteractionType,
    hand: Option<Hand>,
) -> (InteractionKind, Vec<KeyJoint>, bool) {
    use InteractionType::*;
    match kind {
        Sit => (InteractionKind::Contact, vec![KeyJoint::Pelvis], false),
        Sleep => (
            InteractionKind::Contact,
            vec![KeyJoint::Pelvis, KeyJoint::Head],
            false,
        ),
        Touch => {
            let hand = match hand {
                Some(Hand::Left) => KeyJoint::LeftHand,
                _ => KeyJoint::RightHand,
            };
            (InteractionKind::Contact, vec![hand], true)
        }
        Lift => (
            InteractionKind::Manipulation,
            vec![KeyJoint::LeftHand, KeyJoint::RightHand],
            true,
        ),
        Watch => (InteractionKind::Distal, vec![], false),
        Reach => (InteractionKind::NonContact, vec![], false),
    }
}

/// The motion caption of an interaction with an object of `category`.
pub fn caption(kind: InteractionType, hand: Option<Hand>, category: &str) -> String {
    use InteractionType::*;
    match kind {
        Sit => format!("A person sits down on the {category}."),
        Sleep => format!("A person lies down on the {category}."),
        Watch => format!("A person watches the {category}."),
        Touch => format!(
            "A person touches the {category} with the {} hand.",
            if hand == Some(Hand::Left) {
                "left"
            } else {
                "right"
            }
        ),
        Lift => format!("A person picks up the {category} with both hands."),
        Reach => format!("A person walks up to the {category}."),
    }
}

fn refused(e: String) -> StageError {
    StageError::Refused(e)
}

/// Refuses a simultaneous step with two actions that both need the pelvis ("sit and lie
/// down at once"): no pose does both, and the conflict rule would only stop the first in
/// favour of the second, so the user is told instead. Other conflicts (two touches with one
/// hand, objects far apart) are the pipeline's to reflect on.
fn check_together(steps: &[Vec<Clause>], scene: &Scene) -> Result<(), StageError> {
    for step in steps {
        let pelvis: Vec<&Clause> = step
            .iter()
            .filter(|c| {
                let (_, joints, _) = interaction_attributes(c.kind, c.hand);
                joints.contains(&KeyJoint::Pelvis)
            })
            .collect();
        if let [a, b, ..] = pelvis.as_slice() {
            return Err(refused(format!(
                "\"{}\" and \"{}\" cannot be done at the same time: both use the pelvis; \
                 join them with \"then\" to do one after the other",
                a.clear_text(scene).trim_end_matches('.'),
                b.clear_text(scene).trim_end_matches('.')
            )));
        }
    }
    Ok(())
}

fn object<'s>(scene: &'s Scene, name: &str) -> Result<&'s SceneObject, StageError> {
    scene
        .object(name)
        .ok_or_else(|| refused(format!("no object `{name}` in scene '{}'", scene.name)))
}

/// The furniture a raised object stands on (its scene parent), where the agent stands to
/// reach it: a book is taken *at* the shelf.
fn support(scene: &Scene, o: &SceneObject) -> Option<String> {
    const RAISED: f32 = 0.05;
    if o.placement.position[2] < RAISED {
        return None;
    }
    o.parent
        .and_then(|id| scene.object_by_id(id))
        .map(|p| p.name.clone())
}

fn world_point(o: &SceneObject, p: [f32; 2]) -> [f32; 2] {
    let w = o.placement.to_world([p[0], p[1], 0.0]);
    [w[0], w[1]]
}

fn distance(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Direction labels in order of preference for an interaction (seats from the front, beds
/// from the side, screens from the front); `None`: nearest to the agent.
fn direction_preference(kind: InteractionType) -> Option<[u8; 8]> {
    match kind {
        InteractionType::Sit | InteractionType::Watch => Some([1, 2, 8, 3, 7, 4, 6, 5]),
        InteractionType::Sleep => Some([3, 7, 2, 4, 6, 8, 1, 5]),
        _ => None,
    }
}

/// The facing arrow at `stand` (arrow 1 towards `towards`) nearest to the direction `want`.
fn nearest_facing(stand: [f32; 2], towards: [f32; 2], want: [f32; 2]) -> FacingLabel {
    FacingLabel::all()
        .max_by(|a, b| {
            let d = |l: FacingLabel| {
                let v = l.facing(stand, towards);
                v[0] * want[0] + v[1] * want[1]
            };
            d(*a).total_cmp(&d(*b))
        })
        .unwrap_or(FacingLabel::TOWARDS)
}

/// How far inside a seat's edges the hips go, metres (as the ground-truth planner's).
const HIPS_FROM_SEAT_EDGE: f32 = 0.25;
/// The hips rest this far above the seat, metres (as the ground-truth planner's).
const BODY_ABOVE_SEAT: f32 = 0.1;

impl OfflinePlanner {
    /// Sitting while doing something else (a lamp beside the sofa): the centre of the other
    /// objects of the same step, in the seat's frame.
    fn partners(ctx: &StageContext, seat: &SceneObject) -> Option<[f32; 2]> {
        let steps = parse_instruction(&ctx.instruction, &ctx.scene, ctx.agent.position).ok()?;
        let step = steps.iter().find(|s| {
            s.iter()
                .any(|c| c.kind == InteractionType::Sit && c.object == seat.name)
        })?;
        let others: Vec<[f32; 3]> = step
            .iter()
            .filter(|c| c.object != seat.name)
            .filter_map(|c| ctx.scene.object(&c.object))
            .map(|o| seat.placement.to_local(o.center()))
            .collect();
        let n = others.len() as f32;
        (n > 0.0).then(|| {
            [
                others.iter().map(|p| p[0]).sum::<f32>() / n,
                others.iter().map(|p| p[1]).sum::<f32>() / n,
            ]
        })
    }

    /// Where the hips go to sit on `seat` from the stand point `stand` (seat frame) near
    /// `partner`: inside the seat edge the agent stands at, along that edge towards the
    /// partner, just above the seat.
    fn hips_near(seat: &SceneObject, stand: [f32; 3], partner: [f32; 2]) -> Option<[f32; 3]> {
        let (lo, hi) = part_box(seat_part(seat)?);
        let inside = |v: f32, k: usize| {
            let (a, b) = (lo[k] + HIPS_FROM_SEAT_EDGE, hi[k] - HIPS_FROM_SEAT_EDGE);
            if a < b {
                v.clamp(a, b)
            } else {
                (lo[k] + hi[k]) / 2.0
            }
        };
        let beside = stand[1] > hi[1] || stand[1] < lo[1];
        let front = stand[0] > hi[0] || stand[0] < lo[0];
        let (x, y) = if beside && !front {
            (inside(partner[0], 0), inside(stand[1], 1))
        } else {
            (inside(stand[0], 0), inside(partner[1], 1))
        };
        Some([x, y, hi[2] + BODY_ABOVE_SEAT])
    }

    /// `candidates` in order of preference for the pose: a seat's partner side when sitting
    /// while doing something else, near the agent while other actions go on, by the
    /// interaction's preferred sides, else nearest the target (or the agent).
    fn ranked_directions(
        query: &PoseQuery,
        candidates: &[DirectionLabel],
    ) -> Result<Vec<DirectionLabel>, StageError> {
        let scene = &query.ctx.scene;
        let anchor = object(scene, &query.anchor)?;
        let kind = Self::clause(scene, &query.action)?.kind;
        let size = [anchor.size[0], anchor.size[1]];
        let agent = query.ctx.agent.position;
        // At a support (a shelf): the side nearest the target on it.
        let target = query
            .target
            .as_deref()
            .and_then(|t| scene.object(t))
            .map(|t| [t.placement.position[0], t.placement.position[1]]);
        // Nearest to the points `to` first (summed distances).
        let by_distance = |to: &[[f32; 2]]| {
            let d = |l: DirectionLabel| {
                let p = world_point(anchor, l.stand_point(size));
                to.iter().map(|&q| distance(p, q)).sum::<f32>()
            };
            let mut ranked = candidates.to_vec();
            ranked.sort_by(|a, b| d(*a).total_cmp(&d(*b)));
            ranked
        };
        // Other actions go on (e.g. seated): stay near the agent, and near the target.
        let ongoing = query.ctx.busy_besides(&query.action);
        // Sitting on a bed while reaching something: the side nearest to it.
        let partner = (kind == InteractionType::Sit && anchor.category == "bed")
            .then(|| Self::partners(&query.ctx, anchor))
            .flatten()
            .map(|p| world_point(anchor, p));
        Ok(match (partner, direction_preference(kind)) {
            (Some(p), _) => by_distance(&[p]),
            _ if ongoing => {
                by_distance(&[agent, target.unwrap_or(world_point(anchor, [0.0, 0.0]))])
            }
            (None, Some(order)) => order
                .iter()
                .filter_map(|&n| DirectionLabel::new(n))
                .filter(|l| candidates.contains(l))
                .collect(),
            (None, None) => by_distance(&[target.unwrap_or(agent)]),
        })
    }

    /// The name of `o`'s part nearest to `point` (object frame), else its category.
    fn part_near(o: &SceneObject, point: [f32; 3]) -> String {
        o.parts
            .iter()
            .min_by(|a, b| {
                let d = |p: &bibo_core::scene::BoxPart| {
                    (0..3)
                        .map(|k| (p.center[k] - point[k]).powi(2))
                        .sum::<f32>()
                };
                d(a).total_cmp(&d(b))
            })
            .map_or_else(|| o.category.clone(), |p| p.name.clone())
    }

    fn clause(scene: &Scene, action: &str) -> Result<Clause, StageError> {
        parse_clear(action, scene).map_err(refused)
    }
}

impl Backend for OfflinePlanner {
    fn name(&self) -> &str {
        "offline"
    }

    fn refine(&mut self, query: &RefineQuery) -> Result<RefineAnswer, StageError> {
        let ctx = &query.ctx;
        let steps =
            parse_instruction(&ctx.instruction, &ctx.scene, ctx.agent.position).map_err(refused)?;
        check_together(&steps, &ctx.scene)?;
        Ok(RefineAnswer {
            instructions: steps
                .iter()
                .flatten()
                .map(|c| c.clear_text(&ctx.scene))
                .collect(),
        })
    }

    fn next_action(&mut self, query: &PlanQuery) -> Result<PlanAnswer, StageError> {
        let ctx = &query.ctx;
        let current = &ctx.agent.actions;
        if query
            .finished
            .iter()
            .any(|a| a.progress == Progress::Failed)
        {
            // Gave up: the pipeline reports the failure.
            return Ok(PlanAnswer::Skip);
        }
        // A reflection's fix that stops a current action.
        if let Some(note) = ctx.notes.last() {
            for fix in &note.fixes {
                if let Some(a) = current
                    .iter()
                    .find(|a| fix == &format!("stop \"{}\"", a.action))
                {
                    return Ok(PlanAnswer::Stop(a.action.clone()));
                }
            }
        }
        if let Some(a) = current.iter().find(|a| a.progress == Progress::Failed) {
            return Ok(PlanAnswer::Stop(a.action.clone()));
        }
        // Which step each clear instruction belongs to, from the instruction's structure.
        let sizes: Vec<usize> = parse_instruction(&ctx.instruction, &ctx.scene, ctx.agent.position)
            .map(|steps| steps.iter().map(Vec::len).collect())
            .unwrap_or_default();
        let step_of: Vec<usize> = if sizes.iter().sum::<usize>() == query.refined.len() {
            sizes
                .iter()
                .enumerate()
                .flat_map(|(s, &n)| std::iter::repeat_n(s, n))
                .collect()
        } else {
            (0..query.refined.len()).collect()
        };
        let started = query
            .history
            .iter()
            .filter(|a| matches!(a, PlanAnswer::Start(_)))
            .count();
        let next = query.refined.get(started);
        if current.is_empty() {
            return Ok(next.map_or(PlanAnswer::Skip, |n| PlanAnswer::Start(n.clone())));
        }
        if let Some(n) = next {
            if started > 0 && step_of[started] == step_of[started - 1] {
                return Ok(PlanAnswer::Start(n.clone()));
            }
        }
        if current.iter().all(|a| a.progress == Progress::Done) {
            return Ok(PlanAnswer::Stop(current[0].action.clone()));
        }
        Ok(PlanAnswer::Skip)
    }

    fn attributes(&mut self, query: &AttributeQuery) -> Vec<Result<Attributes, StageError>> {
        let answer = (|| {
            let scene = &query.ctx.scene;
            let c = Self::clause(scene, &query.action)?;
            let o = object(scene, &c.object)?;
            let (interaction, key_joints, use_ik) = interaction_attributes(c.kind, c.hand);
            Ok(Attributes {
                caption: caption(c.kind, c.hand, &o.category),
                roles: Roles {
                    target: Some(c.object.clone()),
                    by: vec![],
                    at: support(scene, o).into_iter().collect(),
                },
                interaction,
                key_joints,
                use_ik,
            })
        })();
        vec![answer; query.instances.max(1)]
    }

    fn direction(&mut self, query: &DirectionQuery) -> Result<DirectionLabel, StageError> {
        let best = Self::ranked_directions(&query.pose, &query.available)?;
        best.first().copied().ok_or_else(|| {
            refused(format!(
                "nowhere free to stand around {}",
                query.pose.anchor
            ))
        })
    }

    fn distance(&mut self, query: &DistanceQuery) -> Result<DistanceLabel, StageError> {
        // A viewing distance near 1.5 m, the nearer one on a tie.
        query
            .available
            .iter()
            .copied()
            .min_by(|a, b| {
                let d = |l: DistanceLabel| ((l.gap() - 1.5).abs(), l.gap());
                d(*a).partial_cmp(&d(*b)).expect("finite gaps")
            })
            .ok_or_else(|| refused(format!("no free viewing spot along {}", query.direction)))
    }

    fn facing(&mut self, query: &FacingQuery) -> Result<FacingLabel, StageError> {
        let scene = &query.ctx.scene;
        let kind = Self::clause(scene, &query.action)?.kind;
        let faced = query.target.as_deref().unwrap_or(&query.anchor);
        let centre = object(scene, faced)?.center();
        let ongoing = query.ctx.busy_besides(&query.action);
        Ok(if ongoing {
            // Keep facing as the ongoing action (e.g. seated).
            nearest_facing(query.stand, [centre[0], centre[1]], query.ctx.agent.facing)
        } else if kind == InteractionType::Sit {
            // The way the seat faces: from a diagonal stand point, "away" is 45° off it.
            nearest_facing(
                query.stand,
                [centre[0], centre[1]],
                object(scene, faced)?.placement.front(),
            )
        } else if kind == InteractionType::Sleep {
            FacingLabel::AWAY
        } else {
            FacingLabel::TOWARDS
        })
    }

    fn stand_pose(&mut self, query: &PoseQuery) -> Result<StandPoseAnswer, StageError> {
        // Without labels nobody offers the free sides: take the preferred sides in turn, one
        // further along for each stand point of this action the pipeline turned down.
        let rejected = query
            .ctx
            .notes
            .iter()
            .filter(|n| n.stage == Stage::StandPose && n.action == query.action)
            .count();
        let all: Vec<DirectionLabel> = DirectionLabel::all().collect();
        let direction = *Self::ranked_directions(query, &all)?
            .get(rejected)
            .ok_or_else(|| refused(format!("nowhere left to stand around {}", query.anchor)))?;
        let anchor = object(&query.ctx.scene, &query.anchor)?;
        let size = [anchor.size[0], anchor.size[1]];
        let location = if query.interaction == InteractionKind::Distal {
            let d = self.distance(
                &query.distance_query(direction, DistanceLabel::first(DISTANCE_LABELS).collect()),
            )?;
            d.point(direction, size)
        } else {
            direction.stand_point(size)
        };
        let stand = world_point(anchor, location);
        let label = self.facing(&query.facing_query(stand))?;
        let faced = object(
            &query.ctx.scene,
            query.target.as_deref().unwrap_or(&query.anchor),
        )?;
        let c = faced.center();
        let [fx, fy] = label.facing(stand, [c[0], c[1]]);
        Ok(StandPoseAnswer {
            stand,
            yaw: fy.atan2(fx),
        })
    }

    fn key_joint(&mut self, query: &JointQuery) -> Result<JointAnswer, StageError> {
        let scene = &query.ctx.scene;
        let c = Self::clause(scene, &query.action)?;
        let o = object(scene, &query.object)?;
        let local = o.placement.to_local([query.stand[0], query.stand[1], 0.0]);
        // Hands go on the faces seen from the stand point, whichever way the body faces
        // (seated, it may face away from a lamp beside the seat).
        let facing = match (-local[0]).hypot(-local[1]) {
            n if n > 1e-4 => [-local[0] / n, -local[1] / n, 0.0],
            _ => [-1.0, 0.0, 0.0],
        };
        let targets = key_joint_targets(c.kind, c.hand, o, local, facing, headroom(scene, o))
            .map_err(|part| refused(format!("{} has no {part}", o.name)))?;
        let joint = query.joint.joint();
        let (_, mut point, exert_force) = targets
            .into_iter()
            .find(|(j, _, _)| *j == joint)
            .ok_or_else(|| {
                refused(format!(
                    "no {} target to {} {}",
                    query.joint.name(),
                    c.kind,
                    o.name
                ))
            })?;
        if c.kind == InteractionType::Sit {
            // Near the other objects of the step, else right behind the stand point (not
            // the seat's middle, which a diagonal stand point leaves half a metre aside).
            let partner = Self::partners(&query.ctx, o).unwrap_or([local[0], local[1]]);
            if let Some(hips) = Self::hips_near(o, local, partner) {
                point = hips;
            }
        }
        let wanted = o.placement.to_world(point);
        let full = query.mode == JointMode::Full;
        if !query.grid {
            // Asked for the point itself: the target as it is.
            return Ok(JointAnswer {
                target_point: Self::part_near(o, point),
                cell: None,
                direction: full.then_some(JointDirection::SurfaceNormal),
                distance: full.then_some(0.0),
                exert_force,
                surface_point: Some(wanted),
            });
        }
        let grid = ObjectGrid::new(o, query.stand);
        let gap = |l: GridLabel| {
            let p = grid.cell_point(l);
            (0..3).map(|k| (p[k] - wanted[k]).powi(2)).sum::<f32>()
        };
        let cell = (1..=64)
            .filter_map(GridLabel::new)
            .min_by(|a, b| gap(*a).total_cmp(&gap(*b)))
            .expect("the grid has cells");
        Ok(JointAnswer {
            target_point: Self::part_near(o, point),
            cell: Some(cell),
            direction: full.then_some(JointDirection::SurfaceNormal),
            distance: full.then(|| gap(cell).sqrt()),
            exert_force,
            surface_point: None,
        })
    }
}
