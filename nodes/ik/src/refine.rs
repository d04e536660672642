//! IK refinement of a motion chunk: only arms with an active wrist target, and only when
//! the command asks for IK, are changed; each arm blends in and out over a few frames so
//! switching IK on or off never makes the hand jump. A pelvis target moves the whole chunk
//! on the floor first, and keeps its upper body from rising above a low target ([`crate::root`]).
//! Without one, a wrist target below the shoulder's reach bends and crouches the body until
//! the arm reaches it ([`crate::reach`]). The point each arm is solved towards approaches
//! its target at a limited speed ([`crate::approach`]); a target the hand presses on is for
//! the hand, not the wrist.

use crate::approach::HandSpeed;
use crate::fabrik::{self, ArmChain, FabrikParams};
use crate::joint;
use crate::lie::lie_towards;
use crate::reach::{reach_down, tuck_point, ReachLimits};
use crate::root::{refine_root, RootLimits};
use crate::swivel::swivel_towards;
use bibo_core::skeleton::{Joint, JOINT_NAMES};
use bibo_msgs::MotionChunk;
use std::collections::BTreeMap;

/// The two arms and their chains in the 22-joint skeleton.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arm {
    /// Left shoulder, elbow, wrist.
    Left = 0,
    /// Right shoulder, elbow, wrist.
    Right = 1,
}

impl Arm {
    const BOTH: [Arm; 2] = [Arm::Left, Arm::Right];

    /// The other arm.
    pub fn other(self) -> Arm {
        match self {
            Arm::Left => Arm::Right,
            Arm::Right => Arm::Left,
        }
    }

    /// Shoulder, elbow and wrist joint indices.
    pub fn joints(self) -> [usize; 3] {
        match self {
            Arm::Left => [
                Joint::LeftShoulder as usize,
                Joint::LeftElbow as usize,
                Joint::LeftWrist as usize,
            ],
            Arm::Right => [
                Joint::RightShoulder as usize,
                Joint::RightElbow as usize,
                Joint::RightWrist as usize,
            ],
        }
    }
}

/// Refinement settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// The solver's settings.
    pub fabrik: FabrikParams,
    /// Frames over which IK blends in or out (at 20 fps, 6 frames = 0.3 s).
    pub blend_frames: u32,
    /// Largest floor offset that moves a chunk's pelvis onto its target, metres; 0: off.
    pub pelvis_max_shift: f32,
    /// Metres a chunk's pelvis may end above a lower pelvis target (a seat) before its upper
    /// body is lowered onto it.
    pub pelvis_max_rise: f32,
    /// How far a standing body bends and crouches towards a wrist target below the
    /// shoulder's reach; zeros: the arm alone (the paper).
    pub reach: ReachLimits,
    /// Frames over which a body with a pelvis and a head target on one object (lying on a
    /// bed) is carried from the executor's motion to lying on its back ([`crate::lie`]);
    /// 0: off (the paper).
    pub lie_frames: u32,
    /// Frames over which a seated body with knee targets turns on its seat to face them
    /// ([`crate::swivel`]); 0: off (the paper).
    pub swivel_frames: u32,
    /// How fast the point an arm whose hand presses on its target (`exert_force`) is solved
    /// towards may approach it; [`HandSpeed::OFF`]: onto it at once (the paper).
    pub hand_speed: HandSpeed,
    /// Whether a target the hand presses on (`exert_force`) is for the hand, `hand_offset`
    /// past the wrist, rather than the wrist (the paper). The state machine and the touch
    /// criterion measure the hand; solved for the wrist, the fingertips went 0.16 m into
    /// what they touched.
    pub force_targets_hand: bool,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            fabrik: FabrikParams::default(),
            blend_frames: 6,
            pelvis_max_shift: 0.6,
            pelvis_max_rise: 0.0,
            reach: ReachLimits {
                max_bend: 40f32.to_radians(),
                max_crouch: 0.3,
            },
            lie_frames: 60,
            swivel_frames: 40,
            hand_speed: HandSpeed {
                max: 1.0,
                contact: 0.2,
                contact_distance: 0.15,
            },
            force_targets_hand: true,
        }
    }
}

/// A chunk that cannot be refined.
#[derive(Debug, thiserror::Error)]
pub enum RefineError {
    /// The chunk itself is malformed.
    #[error("motion chunk {0}")]
    Chunk(String),
    /// A joint target is unusable.
    #[error("joint_targets[{index}]: {why}")]
    Target {
        /// Index in `joint_targets`.
        index: usize,
        /// What is wrong.
        why: String,
    },
}

/// An arm's target as the chunk sent it.
#[derive(Debug, Clone, Copy)]
struct ArmTarget {
    position: [f32; 3],
    /// The hand presses on it (`exert_force`).
    presses: bool,
}

/// One arm in one refined frame.
#[derive(Debug, Clone, Copy, Default)]
struct ArmFrame {
    /// How far IK is blended in, 0–1.
    weight: f32,
    /// The point the arm was solved towards, while IK held it.
    followed: Option<[f32; 3]>,
}

/// Refines chunk after chunk, remembering each arm's blend weight and solved-for point per frame so that
/// overlapping chunks (which replace a not-yet-executed tail) continue the same blend.
#[derive(Debug, Default)]
pub struct Refiner {
    params: RefineParams,
    /// Each arm's blend weight and solved-for point per frame.
    arms: BTreeMap<u32, [ArmFrame; 2]>,
    /// The refined pelvis per frame of chunks with a pelvis target.
    pelvis: BTreeMap<u32, [f32; 3]>,
    last_target: [Option<ArmTarget>; 2],
    /// The first frame of the lying-down under way, if one is.
    lying_from: Option<u32>,
    /// The first seated frame of the swivel under way, if one is.
    swivel_from: Option<u32>,
}

/// How far above its seat target a pelvis counts as seated, for the swivel to begin, metres:
/// turned any higher, the legs swing through the chair.
const SEATED_MARGIN: f32 = 0.1;

impl Refiner {
    /// A refiner with no history.
    pub fn new(params: RefineParams) -> Refiner {
        Refiner {
            params,
            ..Default::default()
        }
    }

    /// How fast `arm` may approach its target: only a hand that presses on something is
    /// slowed. A two-hand lift's hands, slowed as well, trailed their rising targets by the
    /// contact zone and left 5 of 27 plant containers and boxes 0.10–0.24 m up, under the
    /// criterion's 0.25 m.
    fn speed(&self, arm: Arm) -> HandSpeed {
        if self.last_target[arm as usize].is_some_and(|t| t.presses) {
            self.params.hand_speed
        } else {
            HandSpeed::OFF
        }
    }

    /// The chunk with its arms refined towards the targets it carries.
    pub fn refine(&mut self, chunk: &MotionChunk) -> Result<MotionChunk, RefineError> {
        chunk.validate().map_err(RefineError::Chunk)?;
        // An answer carries no motion; taken for a chunk, it would drop the refined pelvis
        // of the frames queued after the frame it answers.
        if chunk.is_answer() {
            return Ok(chunk.clone());
        }
        if chunk.joint_names.iter().map(String::as_str).ne(JOINT_NAMES) {
            return Err(RefineError::Chunk(
                "joint_names must be the 22 HumanML3D joints in order".into(),
            ));
        }
        let mut targets: [Option<ArmTarget>; 2] = [None, None];
        let mut pelvis = None;
        let mut head = None;
        let mut knees = Vec::new();
        let mut pelvis_object = "";
        // A pelvis target on an object (a seat, a bed) owns the body's posture; one on no
        // object only holds the body over a spot of floor (turning, closing in, a hand at
        // work), and the body may still bend and crouch under it for a low hand target.
        let mut seat = false;
        for (index, t) in chunk.joint_targets.iter().enumerate() {
            /// What a target is for.
            enum Key {
                Arm(Arm),
                Pelvis,
                Head,
                Knee,
            }
            let key = match t.joint as usize {
                j if j == Joint::Pelvis as usize => Key::Pelvis,
                j if j == Joint::LeftWrist as usize => Key::Arm(Arm::Left),
                j if j == Joint::RightWrist as usize => Key::Arm(Arm::Right),
                j if j == Joint::Head as usize && !t.object.is_empty() => Key::Head,
                j if j == Joint::LeftKnee as usize || j == Joint::RightKnee as usize => Key::Knee,
                _ => continue,
            };
            let p = t.position.to_f32();
            if !p.iter().all(|v| v.is_finite()) {
                return Err(RefineError::Target {
                    index,
                    why: format!("position {p:?} is not finite"),
                });
            }
            match key {
                Key::Arm(arm) => {
                    targets[arm as usize] = Some(ArmTarget {
                        position: p,
                        presses: t.exert_force,
                    })
                }
                Key::Pelvis => {
                    pelvis = Some(p);
                    seat = !t.object.is_empty();
                    pelvis_object = t.object.as_str();
                }
                Key::Head => head = Some((p, t.object.as_str())),
                Key::Knee => knees.push(p),
            }
        }
        for arm in Arm::BOTH {
            if let Some(t) = targets[arm as usize] {
                self.last_target[arm as usize] = Some(t);
            }
        }
        let step = 1.0 / self.params.blend_frames.max(1) as f32;
        let dt = 1.0 / chunk.fps;
        let mut out = chunk.clone();
        // Values per frame of `positions`.
        let stride = JOINT_NAMES.len() * 3;
        // A new chunk replaces the queued tail from its first frame on.
        self.pelvis.split_off(&chunk.start_frame);
        if let Some(p) = pelvis {
            let limits = RootLimits {
                max_shift: self.params.pelvis_max_shift,
                // A floor hold puts no ceiling on the pelvis (its height is just where the
                // body was when it was sent); MAX, not infinity, keeps the ceiling's easing
                // finite.
                max_rise: if seat {
                    self.params.pelvis_max_rise
                } else {
                    f32::MAX
                },
            };
            let before = chunk
                .start_frame
                .checked_sub(1)
                .and_then(|f| self.pelvis.get(&f).copied());
            let frames = chunk.num_frames as usize;
            refine_root(&mut out.positions, frames, p, limits, before);
            for i in 0..frames {
                let frame = chunk.start_frame + i as u32;
                self.pelvis.insert(
                    frame,
                    joint(&out.positions[i * stride..], Joint::Pelvis as usize),
                );
            }
        }
        // Lying down: a pelvis and a head target on the same object.
        let lying = match (head, pelvis) {
            (Some((h, object)), Some(p))
                if object == pelvis_object && self.params.lie_frames > 0 =>
            {
                Some((h, p[2], h[2] - p[2]))
            }
            _ => None,
        };
        match lying {
            Some((head, height, rise)) => {
                let from = self
                    .lying_from
                    .map_or(chunk.start_frame, |f| f.min(chunk.start_frame));
                self.lying_from = Some(from);
                for i in 0..chunk.num_frames as usize {
                    let frame = chunk.start_frame + i as u32;
                    let progress = (frame - from) as f32 / self.params.lie_frames as f32;
                    lie_towards(
                        &mut out.positions[i * stride..(i + 1) * stride],
                        head,
                        height,
                        rise,
                        progress.min(1.0),
                    );
                }
            }
            None => self.lying_from = None,
        }
        // Turning on the seat: a pelvis target on a seat and the knees' targets.
        match pelvis.filter(|_| seat && !knees.is_empty() && self.params.swivel_frames > 0) {
            Some(p) => {
                let n = knees.len() as f32;
                let aim = std::array::from_fn(|k| knees.iter().map(|q| q[k]).sum::<f32>() / n);
                // A chunk replacing frames from before the swivel began seeks its start again.
                if self.swivel_from.is_some_and(|f| f >= chunk.start_frame) {
                    self.swivel_from = None;
                }
                for i in 0..chunk.num_frames as usize {
                    let frame = chunk.start_frame + i as u32;
                    let pose = &mut out.positions[i * stride..(i + 1) * stride];
                    if self.swivel_from.is_none()
                        && joint(pose, Joint::Pelvis as usize)[2] <= p[2] + SEATED_MARGIN
                    {
                        self.swivel_from = Some(frame);
                    }
                    if let Some(from) = self.swivel_from {
                        let progress = (frame - from) as f32 / self.params.swivel_frames as f32;
                        swivel_towards(pose, aim, progress.min(1.0));
                    }
                }
            }
            None => self.swivel_from = None,
        }
        for i in 0..chunk.num_frames as usize {
            let frame = chunk.start_frame + i as u32;
            let before = frame
                .checked_sub(1)
                .and_then(|f| self.arms.get(&f).copied())
                .unwrap_or_default();
            let mut now = [0.0; 2];
            for arm in Arm::BOTH {
                let a = arm as usize;
                let active = chunk.use_ik && targets[a].is_some();
                // A speed-limited approach starts at the executor's own hand, so there is
                // no jump to blend: blended in as well, it ran ahead of its limit.
                let fresh = before[a].followed.is_none() && self.speed(arm).max.is_finite();
                now[a] = if active && fresh {
                    1.0
                } else if active {
                    (before[a].weight + step).min(1.0)
                } else {
                    (before[a].weight - step).max(0.0)
                };
            }
            let pose = &mut out.positions[i * stride..(i + 1) * stride];
            // Each arm's point for this frame, on its speed-limited way to the target: the
            // body bends and crouches for that point, not the target, so it goes down with
            // the hand instead of ahead of it.
            let mut followed = [None; 2];
            let goals = Arm::BOTH.map(|arm| {
                let a = arm as usize;
                let target = self.last_target[a].filter(|_| now[a] > 0.0)?;
                let hand = target.presses && self.params.force_targets_hand;
                let from = before[a]
                    .followed
                    .unwrap_or_else(|| end_point(pose, arm, hand, &self.params.fabrik));
                let goal = self.speed(arm).step(from, target.position, dt);
                followed[a] = Some(goal);
                Some((arm, goal, now[a], hand))
            });
            // A seat owns the body's posture; only a standing body reaches down, once, for
            // the lower of its points.
            if !seat {
                let lowest = goals
                    .iter()
                    .flatten()
                    .min_by(|a, b| a.1[2].total_cmp(&b.1[2]));
                if let Some(&(arm, goal, weight, _)) = lowest {
                    let free = arm.other();
                    if reach_down(pose, arm, goal, weight, &self.params.reach)
                        && goals[free as usize].is_none()
                    {
                        let tuck = tuck_point(pose, free);
                        blend_arm(pose, free, tuck, weight, false, &self.params.fabrik);
                    }
                }
            }
            for (arm, goal, weight, hand) in goals.into_iter().flatten() {
                blend_arm(pose, arm, goal, weight, hand, &self.params.fabrik);
            }
            self.arms.insert(
                frame,
                std::array::from_fn(|a| ArmFrame {
                    weight: now[a],
                    followed: followed[a],
                }),
            );
        }
        // History older than a few chunks can no longer be overlapped.
        let keep_from = chunk.start_frame.saturating_sub(400);
        self.arms = self.arms.split_off(&keep_from);
        self.pelvis = self.pelvis.split_off(&keep_from);
        Ok(out)
    }
}

fn chain(frame: &[f32], arm: Arm) -> ArmChain {
    let [s, e, w] = arm.joints();
    ArmChain {
        shoulder: joint(frame, s),
        elbow: joint(frame, e),
        wrist: joint(frame, w),
    }
}

/// Where the arm's end is in one frame: its hand (`hand_offset` past the wrist along the
/// forearm) or its wrist.
fn end_point(frame: &[f32], arm: Arm, hand: bool, p: &FabrikParams) -> [f32; 3] {
    let c = chain(frame, arm);
    if hand {
        fabrik::hand_point(c, p)
    } else {
        c.wrist
    }
}

/// Moves one arm of one frame `weight` of the way to its IK solution, for its hand or its
/// wrist.
fn blend_arm(
    frame: &mut [f32],
    arm: Arm,
    target: [f32; 3],
    weight: f32,
    hand: bool,
    p: &FabrikParams,
) {
    let [_, e, w] = arm.joints();
    let c = chain(frame, arm);
    let solved = if hand {
        fabrik::solve_hand(c, target, p)
    } else {
        fabrik::solve(c, target, p)
    }
    .chain;
    for (j, to) in [(e, solved.elbow), (w, solved.wrist)] {
        for k in 0..3 {
            let from = frame[j * 3 + k];
            frame[j * 3 + k] = from + (to[k] - from) * weight;
        }
    }
}
