//! Ground-truth plans: a task's mission turned into the action commands the instruction
//! compiler would produce, from the object geometry alone (no VLM).
//!
//! Per interaction type, in the target object's frame (+X its front):
//! - sit: in front of the seat (a bed's mattress; beside it when the front is blocked),
//!   the back to it; hips onto it (from beside, knees to where they are facing the front);
//! - touch: in front (or beside) within reach, facing it; the hand on the near face, pushing;
//! - lift: like touch, both hands on the object's sides (manipulation);
//! - watch: in front at a viewing distance (straight ahead, else up to 55° to a side),
//!   facing it (distal, no key joints);
//! - sleep: beside the bed, facing away from it; pelvis on the mattress, head on the pillow;
//! - reach: in front (or beside) within reach, facing it (non-contact, no key joints).
//!
//! Candidate stand locations are tried in order and the first on free floor of the
//! navigator's obstacle map is used. Wildcard names follow `bibo_tasks`' object_ref rules;
//! among the candidates the one nearest to the agent's previous stand location is chosen.

use bibo_core::scene::{BoxPart, Scene, SceneObject};
use bibo_core::skeleton::Joint;
use bibo_msgs::geometry_msgs::{Point, Vector3};
use bibo_msgs::{ActionCommand, JointTarget};
use bibo_navigator::mapping::ObstacleMap;
use bibo_tasks::object_ref::ObjectRef;
use bibo_tasks::{Hand, Interaction, InteractionType, Task};

use crate::geometry::{
    distance2, distance_to_object, distance_to_segment2, nearest_on_parts, part_box,
    segment_hits_object, xy,
};

/// Why a task could not be turned into commands.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GtPlanError {
    /// An object name does not parse.
    #[error("mission step {step}: object `{object}`: {why}")]
    BadName {
        /// Step index.
        step: usize,
        /// The name.
        object: String,
        /// What is wrong.
        why: String,
    },
    /// No (unvisited) scene object matches the name.
    #[error("mission step {step}: no object of scene '{scene}' matches `{object}`")]
    NoMatch {
        /// Step index.
        step: usize,
        /// The name.
        object: String,
        /// The scene.
        scene: String,
    },
    /// No candidate stand location lies on free floor.
    #[error("mission step {step}: nowhere to stand to {kind} `{object}`")]
    NoStandLocation {
        /// Step index.
        step: usize,
        /// The interaction.
        kind: InteractionType,
        /// The object.
        object: String,
    },
    /// The object lacks the part the interaction needs.
    #[error("mission step {step}: `{object}` has no {part} part to {kind}")]
    MissingPart {
        /// Step index.
        step: usize,
        /// The object.
        object: String,
        /// The part.
        part: &'static str,
        /// The interaction.
        kind: InteractionType,
    },
}

/// Distances tried between the object's face and the stand location for touch, lift, reach.
const REACH_GAPS: [f32; 4] = [0.3, 0.45, 0.6, 0.75];
/// Half the thickness of a forearm, for the furniture an arm must clear on its way in.
const REACH_ARM_RADIUS: f32 = 0.04;
/// A reach's way in is checked up to this far from the hand's target (whose object may sit
/// against a shelf's side panel).
const REACH_STOP_SHORT: f32 = 0.06;
/// Distances tried between a supporting piece of furniture's face and the stand location.
const SUPPORT_GAPS: [f32; 3] = [0.25, 0.35, 0.45];
/// How far past the stand location a hand reaches to the near face of an object (arm
/// 0.51 m, hand 0.08 m, a little lean).
const MAX_REACH: f32 = 0.65;
/// Lateral distance from the pelvis to a shoulder joint (collar 0.08 + shoulder 0.11 m).
const SHOULDER_HALF_WIDTH: f32 = 0.19;
/// Distance a standing body keeps from furniture around its pelvis line (torso half depth
/// and the toes ahead of the pelvis, with a margin).
const BODY_CLEARANCE: f32 = 0.2;
/// Viewing distances tried in front of a watched object.
const WATCH_GAPS: [f32; 4] = [1.5, 2.0, 1.0, 2.5];
/// Directions tried, off the watched object's front normal, degrees: straight ahead first;
/// a sofa under a painting blocks every point straight in front of it.
const WATCH_ANGLES_DEG: [f32; 5] = [0.0, 30.0, -30.0, 55.0, -55.0];
/// Gap between a seat's front edge and the stand location.
const SEAT_GAPS: [f32; 3] = [0.3, 0.4, 0.5];
/// Gaps beside a bed.
const BED_GAPS: [f32; 3] = [0.3, 0.45, 0.6];
/// How far behind a seat's front edge the hips go.
const HIPS_FROM_SEAT_EDGE: f32 = 0.25;
/// Where a seated body's knees are from its pelvis joint: ahead (the simulated humanoid's
/// thigh, 0.40 m, from hip joints 0.06 m ahead of the pelvis, less the thigh's slope) and
/// apart (its hip joints' half width), metres.
const SEATED_KNEES_AHEAD: f32 = 0.42;
const SEATED_KNEES_APART: f32 = 0.1;
/// How far a lying body's pelvis joint is from its head joint, metres: the simulated
/// humanoid's 0.60 m (pelvis 0.96 m, head 1.56 m standing).
const PELVIS_FROM_HEAD: f32 = 0.6;
/// Key joints rest this far above the surface they go onto (body thickness).
const BODY_ABOVE_SURFACE: f32 = 0.1;
/// Height above the floor a touch aims its hand at, where the object spans it: about a
/// standing person's elbow, reached with neither a stretch nor a bend.
const TOUCH_HEIGHT: f32 = 1.0;
/// The free room over a movable object's top for a touch to come down onto it, metres: a
/// hand pushing a cup's near face slid it across its table and off it
/// (livingroom_0009/touch-10), pressed down on its top it stays put. Only open space above
/// counts: come down into a bookshelf's 0.33 m of room, the bent arm pressed a book stack
/// on and off and slid it along its board and off it, where the near face had been met
/// (bedroom_0000/touch-10).
const TOP_TOUCH_HEADROOM: f32 = 0.6;
/// How far behind the near face a lift's hands hold the sides, metres.
const LIFT_GRIP_INSET: f32 = 0.1;

/// How far a shoulder sits beside the pelvis, left positive (the simulated body's collar
/// and shoulder offsets); 0 for joints that are not wrists.
fn shoulder_offset(joint: Joint) -> f32 {
    match joint {
        Joint::LeftWrist => SHOULDER_HALF_WIDTH,
        Joint::RightWrist => -SHOULDER_HALF_WIDTH,
        _ => 0.0,
    }
}

/// The stand location moved `d` metres to the left of its facing (object frame).
fn offset_along_left(stand: &Stand, d: f32) -> [f32; 3] {
    let left = [-stand.facing[1], stand.facing[0]];
    [
        stand.location[0] + d * left[0],
        stand.location[1] + d * left[1],
        stand.location[2],
    ]
}

/// A stand pose in the object's frame.
#[derive(Debug, Clone, Copy)]
struct Stand {
    location: [f32; 3],
    facing: [f32; 3],
}

/// The four vertical faces of the box `lo`..`hi`, front first: each outward normal on the
/// floor and the face's distance from the origin along it.
fn faces(lo: [f32; 3], hi: [f32; 3]) -> [([f32; 2], f32); 4] {
    [
        ([1.0, 0.0], hi[0]),
        ([0.0, 1.0], hi[1]),
        ([0.0, -1.0], -lo[1]),
        ([-1.0, 0.0], -lo[0]),
    ]
}

fn object_box(o: &SceneObject) -> ([f32; 3], [f32; 3]) {
    let [sx, sy, sz] = o.size;
    ([-sx / 2.0, -sy / 2.0, 0.0], [sx / 2.0, sy / 2.0, sz])
}

/// The part a person sits on, as the success criterion: the seat, else the mattress, else
/// the highest part.
pub fn seat_part(object: &SceneObject) -> Option<&BoxPart> {
    object
        .part("seat")
        .or_else(|| object.part("mattress"))
        .or_else(|| {
            object
                .parts
                .iter()
                .max_by(|a, b| part_box(a).1[2].total_cmp(&part_box(b).1[2]))
        })
}

/// The wrist a touch uses: the left when asked for, else the right.
pub fn touch_hand(hand: Option<Hand>) -> Joint {
    match hand {
        Some(Hand::Left) => Joint::LeftWrist,
        _ => Joint::RightWrist,
    }
}

/// A key joint, its target point in the object frame, and whether it pushes on the object.
pub type KeyJointTarget = (Joint, [f32; 3], bool);

/// The free room over `object`'s top: the gap to the lowest box of another static object
/// above its footprint (a shelf board), metres; infinite under the open sky of a table.
pub fn headroom(scene: &Scene, object: &SceneObject) -> f32 {
    let top = object.placement.position[2] + object.size[2];
    let (lo, hi) = world_aabb(object, object_box(object));
    scene
        .objects
        .iter()
        .filter(|o| !o.dynamic && o.id != object.id)
        .flat_map(|o| {
            crate::geometry::local_boxes(o)
                .into_iter()
                .map(move |b| world_aabb(o, b))
        })
        .filter(|(blo, bhi)| blo[0] < hi[0] && bhi[0] > lo[0] && blo[1] < hi[1] && bhi[1] > lo[1])
        .map(|(blo, _)| blo[2] - top)
        .filter(|gap| *gap > -0.01)
        .fold(f32::INFINITY, f32::min)
        .max(0.0)
}

/// The world axis-aligned bounds of a box of `object` given in its frame.
fn world_aabb(object: &SceneObject, (lo, hi): ([f32; 3], [f32; 3])) -> ([f32; 3], [f32; 3]) {
    let mut out = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for corner in 0..8 {
        let p = [
            if corner & 1 == 0 { lo[0] } else { hi[0] },
            if corner & 2 == 0 { lo[1] } else { hi[1] },
            if corner & 4 == 0 { lo[2] } else { hi[2] },
        ];
        let w = object.placement.to_world(p);
        for k in 0..3 {
            out.0[k] = out.0[k].min(w[k]);
            out.1[k] = out.1[k].max(w[k]);
        }
    }
    out
}

/// The key-joint targets of `kind` with `object` for an agent standing at `location` facing
/// `facing` (both in the object's frame): `(joint, point in the object frame, exert force)`.
/// Errs with the name of the part the object lacks.
///
/// - sit: hips near the seat's front edge, just above it; approached from beside (`facing`
///   more than 45° off the seat's front), also the knees where a body facing the front
///   has them;
/// - sleep: head on the pillow on the agent's side, pelvis a body's length from it on the
///   mattress;
/// - touch: the hand on the near face nearest elbow height but not below its middle,
///   pushing; on a movable object
///   with `headroom` (see [`headroom`]) of at least [`TOP_TOUCH_HEADROOM`], on its top;
/// - lift: both hands on the sides left and right of the agent, near the front;
/// - watch, reach: none.
pub fn key_joint_targets(
    kind: InteractionType,
    hand: Option<Hand>,
    object: &SceneObject,
    location: [f32; 3],
    facing: [f32; 3],
    headroom: f32,
) -> Result<Vec<KeyJointTarget>, &'static str> {
    Ok(match kind {
        InteractionType::Sit => {
            let seat = seat_part(object).ok_or("seat")?;
            let (lo, hi) = part_box(seat);
            // Sitting near the front edge (a bed's mattress is deeper than a thigh is long).
            let hips_x = hi[0] - HIPS_FROM_SEAT_EDGE.min((hi[0] - lo[0]) / 2.0);
            let hips = [hips_x, seat.center[1], hi[2] + BODY_ABOVE_SURFACE];
            let mut targets = vec![(Joint::Pelvis, hips, false)];
            // Sat down from beside the seat, the body faces sideways on it; the knees'
            // targets, where a body facing the seat's front has them, turn it on the seat
            // (the IK node's swivel) and hold the action's "done" until it has turned.
            if facing[0] < std::f32::consts::FRAC_1_SQRT_2 {
                for (knee, side) in [(Joint::LeftKnee, 1.0), (Joint::RightKnee, -1.0)] {
                    let at = [
                        hips_x + SEATED_KNEES_AHEAD,
                        seat.center[1] + side * SEATED_KNEES_APART,
                        hi[2] + BODY_ABOVE_SURFACE / 2.0,
                    ];
                    targets.push((knee, at, false));
                }
            }
            targets
        }
        InteractionType::Sleep => {
            let mattress = object.part("mattress").ok_or("mattress")?;
            // The pillow on the agent's side of the bed.
            let pillow = object
                .parts
                .iter()
                .filter(|p| p.name.ends_with("pillow"))
                .min_by(|a, b| {
                    (a.center[1] - location[1])
                        .abs()
                        .total_cmp(&(b.center[1] - location[1]).abs())
                })
                .ok_or("pillow")?;
            let (mlo, mhi) = part_box(mattress);
            let (_, phi) = part_box(pillow);
            // A body's length from the pillow towards the foot end: at the mattress's
            // middle, a 2.14 m bed's pillow lay 0.78 m from the pelvis, beyond the lying
            // body's head, and the action's "done" never came (bedroom_0000/sleep-7).
            let foot = (mattress.center[0] - pillow.center[0]).signum();
            let pelvis = [
                (pillow.center[0] + foot * PELVIS_FROM_HEAD).clamp(mlo[0], mhi[0]),
                pillow.center[1],
                mhi[2] + BODY_ABOVE_SURFACE,
            ];
            let head = [
                pillow.center[0],
                pillow.center[1],
                phi[2] + BODY_ABOVE_SURFACE,
            ];
            vec![(Joint::Pelvis, pelvis, false), (Joint::Head, head, false)]
        }
        InteractionType::Touch | InteractionType::Lift => {
            let (lo, hi) = object_box(object);
            let mid = (lo[2] + hi[2]) / 2.0;
            let half = [hi[0].max(-lo[0]), hi[1].max(-lo[1])];
            if kind == InteractionType::Touch {
                // The point of the near face nearest elbow height. At mid height, a floor
                // lamp's pole lay 0.2 m in under its shade: the body bent in towards it, its
                // head hit the shade and it fell (livingroom_0007/touch-17).
                // Never below the object's middle: at the bottom edge of a book stack on a
                // board at 1.27 m, the hand came in under the board and stuck there for the
                // whole action (bedroom_0002/touch-11).
                let toward = [-facing[0], -facing[1]];
                let height = (TOUCH_HEIGHT - object.placement.position[2]).clamp(mid, hi[2]);
                let point = if object.dynamic && headroom >= TOP_TOUCH_HEADROOM {
                    [0.0, 0.0, hi[2]]
                } else {
                    [toward[0] * half[0], toward[1] * half[1], height]
                };
                vec![(touch_hand(hand), nearest_on_parts(object, point), true)]
            } else {
                // Facing f, the agent's left is f turned +90°; each hand on the face along
                // it, `LIFT_GRIP_INSET` behind the near face. At the sides' middle, the
                // forearms met a large plant container's near face before the palms
                // reached its sides (bedroom_0000/lift-13).
                let left = [-facing[1], facing[0]];
                let toward = [-facing[0], -facing[1]];
                let depth = facing[0].abs() * half[0] + facing[1].abs() * half[1];
                let inset = (depth - LIFT_GRIP_INSET).max(0.0);
                let side = |s: f32| {
                    nearest_on_parts(
                        object,
                        [
                            s * left[0] * half[0] + toward[0] * inset,
                            s * left[1] * half[1] + toward[1] * inset,
                            mid,
                        ],
                    )
                };
                vec![
                    (Joint::LeftWrist, side(1.0), false),
                    (Joint::RightWrist, side(-1.0), false),
                ]
            }
        }
        InteractionType::Watch | InteractionType::Reach => Vec::new(),
    })
}

/// Plans every mission step from the agent's `start`; one list of commands per step.
pub struct GtPlanner<'a> {
    scene: &'a Scene,
    map: &'a ObstacleMap,
}

impl<'a> GtPlanner<'a> {
    /// A planner for `scene`, choosing stand locations free on `map`.
    pub fn new(scene: &'a Scene, map: &'a ObstacleMap) -> Self {
        GtPlanner { scene, map }
    }

    /// The action commands of each mission step, ids `"<step>.<k>-<type>-<object>"`.
    pub fn plan(
        &self,
        task: &Task,
        start: [f32; 2],
    ) -> Result<Vec<Vec<ActionCommand>>, GtPlanError> {
        let mut visited: Vec<u32> = Vec::new();
        let mut here = start;
        let mut steps = Vec::new();
        for (step, interactions) in task.mission.iter().enumerate() {
            let mut commands = Vec::new();
            for (k, interaction) in interactions.iter().enumerate() {
                let (object, command) = self.resolve(step, interaction, &visited, here)?;
                let command = ActionCommand {
                    id: format!("{step}.{k}-{}-{}", interaction.kind, object.name),
                    ..command
                };
                let reference = ObjectRef::parse(&interaction.object).expect("parsed in resolve");
                if !reference.keep {
                    visited.push(object.id);
                }
                if command.has_location {
                    here = xy(object.placement.to_world(command.location.to_f32()));
                }
                commands.push(command);
            }
            steps.push(commands);
        }
        Ok(steps)
    }

    /// The object a name means (nearest to `here` among those with a stand location) and its command.
    fn resolve(
        &self,
        step: usize,
        interaction: &Interaction,
        visited: &[u32],
        here: [f32; 2],
    ) -> Result<(&'a SceneObject, ActionCommand), GtPlanError> {
        let reference =
            ObjectRef::parse(&interaction.object).map_err(|why| GtPlanError::BadName {
                step,
                object: interaction.object.clone(),
                why,
            })?;
        let mut candidates = reference.candidates(self.scene, visited);
        if candidates.is_empty() {
            return Err(GtPlanError::NoMatch {
                step,
                object: interaction.object.clone(),
                scene: self.scene.name.clone(),
            });
        }
        candidates.sort_by(|a, b| {
            distance2(xy(a.center()), here).total_cmp(&distance2(xy(b.center()), here))
        });
        let mut first_error = None;
        for object in candidates {
            match self.command(step, interaction, object) {
                Ok(c) => return Ok((object, c)),
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        Err(first_error.expect("at least one candidate was tried"))
    }

    /// The first stand pose whose location is on free floor.
    fn first_free(
        &self,
        object: &SceneObject,
        stands: impl IntoIterator<Item = Stand>,
    ) -> Option<Stand> {
        stands.into_iter().find(|s| self.is_free(object, s))
    }

    fn is_free(&self, object: &SceneObject, stand: &Stand) -> bool {
        let w = object.placement.to_world(stand.location);
        self.map.is_free_at([w[0], w[1]])
    }

    /// The first stand pose on free floor from which the hands reach their targets with
    /// no furniture in the way: a trinket on a bookshelf faces sideways as often as not,
    /// and from beside the shelf its side panel stops the arm.
    fn first_reachable(
        &self,
        object: &SceneObject,
        kind: InteractionType,
        hand: Option<Hand>,
        stands: impl IntoIterator<Item = Stand>,
    ) -> Option<Stand> {
        // A reach has no key joints; its hand would go where a touch's does.
        let kind = match kind {
            InteractionType::Reach => InteractionType::Touch,
            k => k,
        };
        let room = headroom(self.scene, object);
        stands.into_iter().find(|s| {
            self.is_free(object, s)
                && self.body_is_clear(object, s)
                && key_joint_targets(kind, hand, object, s.location, s.facing, room).is_ok_and(
                    |targets| {
                        targets.iter().all(|(joint, target, _)| {
                            let shoulder = offset_along_left(s, shoulder_offset(*joint));
                            self.reach_is_clear(object, shoulder, *target)
                        })
                    },
                )
        })
    }

    /// The static objects of the scene other than `object`: what a body and an arm must clear.
    fn furniture_besides<'s>(
        &'s self,
        object: &'s SceneObject,
    ) -> impl Iterator<Item = &'a SceneObject> + 's {
        self.scene
            .objects
            .iter()
            .filter(move |o| !o.dynamic && o.id != object.id)
    }

    /// Whether a standing body at the stand keeps [`BODY_CLEARANCE`] from the walls and
    /// from the static parts of other objects at knee, hip and chest height: a stand 0.3 m
    /// from a trinket deep in a shelf put the knees against the shelf, and one 0.13 m from
    /// a wall behind a desk pinned the body between them (bedroom_0002/touch-8).
    fn body_is_clear(&self, object: &SceneObject, stand: &Stand) -> bool {
        let at = xy(object.placement.to_world(stand.location));
        let floor = &self.scene.floor;
        let walls_clear = (0..floor.len()).all(|i| {
            distance_to_segment2(at, floor[i], floor[(i + 1) % floor.len()]) >= BODY_CLEARANCE
        });
        walls_clear
            && [0.3f32, 0.8, 1.3].iter().all(|&z| {
                let p = object
                    .placement
                    .to_world([stand.location[0], stand.location[1], z]);
                self.furniture_besides(object)
                    .all(|o| distance_to_object(o, &o.placement, p) >= BODY_CLEARANCE)
            })
    }

    /// Whether a hand can come in level with `target` from above `shoulder` (both in the
    /// object frame): that segment, stopped short of the object and kept above the surface
    /// the object rests on, passes no static part of another object within an arm's radius.
    fn reach_is_clear(&self, object: &SceneObject, shoulder: [f32; 3], target: [f32; 3]) -> bool {
        let z = target[2].max(REACH_ARM_RADIUS + 0.01);
        let to = object.placement.to_world([target[0], target[1], z]);
        let from = object.placement.to_world([shoulder[0], shoulder[1], z]);
        let d: [f32; 3] = std::array::from_fn(|k| to[k] - from[k]);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if len <= REACH_STOP_SHORT {
            return true;
        }
        let end: [f32; 3] = std::array::from_fn(|k| to[k] - d[k] * REACH_STOP_SHORT / len);
        self.furniture_besides(object)
            .all(|o| !segment_hits_object(o, from, end, REACH_ARM_RADIUS))
    }

    /// The static object `object` rests on or in, if any.
    fn support(&self, object: &SceneObject) -> Option<&'a SceneObject> {
        let parent = self.scene.object_by_id(object.parent?)?;
        (!parent.dynamic).then_some(parent)
    }

    /// Stand poses (in `object`'s frame) square to each face of its `support` (front
    /// first), level with the object along the face, at [`SUPPORT_GAPS`] from the face, and
    /// within [`MAX_REACH`] of the object.
    fn facing_support(object: &SceneObject, support: &SceneObject) -> Vec<Stand> {
        let (lo, hi) = object_box(support);
        let at = support.placement.to_local(object.placement.position);
        let sides = faces(lo, hi);
        let turn = support.placement.yaw - object.placement.yaw;
        let (st, ct) = turn.sin_cos();
        let to_object_frame = |v: [f32; 2]| [ct * v[0] - st * v[1], st * v[0] + ct * v[1], 0.0];
        let (olo, ohi) = object_box(object);
        let half = ohi[0].max(-olo[0]).max(ohi[1]).max(-olo[1]);
        sides
            .iter()
            .flat_map(|&(dir, face)| {
                SUPPORT_GAPS.iter().filter_map(move |g| {
                    // Along the face, level with the object; out from the face by g.
                    let along = [dir[1].abs() * at[0], dir[0].abs() * at[1]];
                    let p = [
                        along[0] + dir[0] * (face + g),
                        along[1] + dir[1] * (face + g),
                    ];
                    let reach = (p[0] - at[0]).hypot(p[1] - at[1]) - half;
                    (reach <= MAX_REACH).then(|| {
                        let w = support.placement.to_world([p[0], p[1], 0.0]);
                        let mut location = object.placement.to_local(w);
                        location[2] = 0.0;
                        Stand {
                            location,
                            facing: to_object_frame([-dir[0], -dir[1]]),
                        }
                    })
                })
            })
            .collect()
    }

    /// Stand poses facing the object from each side (front first) at the given gaps.
    fn around(object: &SceneObject, gaps: &[f32]) -> Vec<Stand> {
        let (lo, hi) = object_box(object);
        let sides = faces(lo, hi);
        sides
            .iter()
            .flat_map(|&(dir, face)| {
                gaps.iter().map(move |g| Stand {
                    location: [dir[0] * (face + g), dir[1] * (face + g), 0.0],
                    facing: [-dir[0], -dir[1], 0.0],
                })
            })
            .collect()
    }

    fn command(
        &self,
        step: usize,
        interaction: &Interaction,
        object: &SceneObject,
    ) -> Result<ActionCommand, GtPlanError> {
        let kind = interaction.kind;
        let no_stand = || GtPlanError::NoStandLocation {
            step,
            kind,
            object: object.name.clone(),
        };
        let missing = |part| GtPlanError::MissingPart {
            step,
            object: object.name.clone(),
            part,
            kind,
        };
        let category = &object.category;
        let (interaction_type, caption, stand) = match kind {
            InteractionType::Sit => {
                let (lo, hi) = part_box(seat_part(object).ok_or_else(|| missing("seat"))?);
                let seat_y = (lo[1] + hi[1]) / 2.0;
                // In front of the seat; when that is blocked (a chair pushed under a desk),
                // beside it. Either way the back is to the seat, so that sitting down moves
                // the hips onto it: facing the seat's front from beside it, the body sat down
                // next to the chair and only the root assist could drag it across
                // (bedroom_0000/sit-5). From beside, the knee targets then turn it to the front.
                let front = SEAT_GAPS.map(|g| Stand {
                    location: [hi[0] + g, seat_y, 0.0],
                    facing: [1.0, 0.0, 0.0],
                });
                let beside = [1.0f32, -1.0].into_iter().flat_map(|side| {
                    SEAT_GAPS.map(move |g| Stand {
                        location: [
                            (lo[0] + hi[0]) / 2.0,
                            side * (object.size[1] / 2.0 + g),
                            0.0,
                        ],
                        facing: [0.0, side, 0.0],
                    })
                });
                let stands = front.into_iter().chain(beside);
                let stand = self.first_free(object, stands).ok_or_else(no_stand)?;
                (
                    ActionCommand::TYPE_CONTACT,
                    format!("A person sits down on the {category}."),
                    stand,
                )
            }
            InteractionType::Sleep => {
                let mattress = object.part("mattress").ok_or_else(|| missing("mattress"))?;
                let stands = [1.0f32, -1.0].into_iter().flat_map(|side| {
                    BED_GAPS.map(|g| Stand {
                        location: [mattress.center[0], side * (object.size[1] / 2.0 + g), 0.0],
                        facing: [0.0, side, 0.0],
                    })
                });
                let stand = self.first_free(object, stands).ok_or_else(no_stand)?;
                let caption = format!("A person lies down on the {category}.");
                (ActionCommand::TYPE_CONTACT, caption, stand)
            }
            InteractionType::Watch => {
                let (_, hi) = object_box(object);
                let stands = WATCH_ANGLES_DEG.iter().flat_map(|a| {
                    let (sin, cos) = a.to_radians().sin_cos();
                    WATCH_GAPS.map(|g| {
                        let location = [hi[0] + g * cos, g * sin, 0.0];
                        let d = location[0].hypot(location[1]);
                        Stand {
                            location,
                            facing: [-location[0] / d, -location[1] / d, 0.0],
                        }
                    })
                });
                let stand = self.first_free(object, stands).ok_or_else(no_stand)?;
                (
                    ActionCommand::TYPE_DISTAL,
                    format!("A person watches the {category}."),
                    stand,
                )
            }
            InteractionType::Touch | InteractionType::Lift | InteractionType::Reach => {
                let around = Self::around(object, &REACH_GAPS);
                // On furniture, first square to the furniture's faces: a book stack lies
                // at any angle on its desk, and its own sides put the stand diagonally off
                // the desk's corner.
                let mut preferred: Vec<Stand> = self
                    .support(object)
                    .map(|support| Self::facing_support(object, support))
                    .unwrap_or_default();
                preferred.extend(around.iter().copied());
                // Where furniture is in the way from every side, the nearest free floor.
                let stand = self
                    .first_reachable(object, kind, interaction.hand, preferred)
                    .or_else(|| self.first_free(object, around))
                    .ok_or_else(no_stand)?;
                let (interaction_type, caption) = match kind {
                    InteractionType::Touch => (
                        ActionCommand::TYPE_CONTACT,
                        format!(
                            "A person touches the {category} with the {} hand.",
                            if touch_hand(interaction.hand) == Joint::LeftWrist {
                                "left"
                            } else {
                                "right"
                            }
                        ),
                    ),
                    InteractionType::Lift => (
                        ActionCommand::TYPE_MANIPULATION,
                        format!("A person picks up the {category} with both hands."),
                    ),
                    _ => (
                        ActionCommand::TYPE_NON_CONTACT,
                        format!("A person walks up to the {category}."),
                    ),
                };
                (interaction_type, caption, stand)
            }
        };
        let targets = key_joint_targets(
            kind,
            interaction.hand,
            object,
            stand.location,
            stand.facing,
            headroom(self.scene, object),
        )
        .map_err(missing)?;
        Ok(ActionCommand {
            op: ActionCommand::OP_START,
            caption,
            interaction_type,
            target_object: object.name.clone(),
            anchor_object: object.name.clone(),
            has_location: true,
            location: Point::from_f32(stand.location),
            has_facing: true,
            facing: Vector3::from_f32(stand.facing),
            joint_targets: targets
                .into_iter()
                .map(|(joint, p, exert_force)| JointTarget {
                    joint: joint as u8,
                    position: Point::from_f32(p),
                    exert_force,
                    object: object.name.clone(),
                })
                .collect(),
            use_ik: matches!(kind, InteractionType::Touch | InteractionType::Lift),
            ..Default::default()
        })
    }
}
