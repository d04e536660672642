//! The sim_bridge's stepping logic without DDS: a [`World`] fed by numbered reference
//! frames. Frame 0 is the standing start; a chunk's frames are numbered from its
//! `start_frame`, and a chunk overlapping frames not yet executed replaces them from its
//! start on (the executor re-plans the tail).

use std::collections::VecDeque;

use bibo_core::scene::Scene;
use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::MotionChunk;

use crate::body::rest_offset;
use crate::convert::{chunk_frames, ChunkError};
use crate::error::SimError;
use crate::feedback::Feedback;
use crate::poses::standing_frame;
use crate::retarget::{retarget_grounded, JointPositions};
use crate::{SimConfig, World};

/// What a chunk did to the queue of reference frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Accepted {
    /// Frames queued from the chunk.
    pub queued: usize,
    /// Frames of the chunk dropped because they were executed already.
    pub stale: usize,
    /// Queued frames the chunk replaced.
    pub replaced: usize,
}

/// How far outside the floor polygon's bounds (and above the walls) a reference joint may
/// be, metres: a hand reaching over a wall top or a foot over the edge is still motion.
pub const SCENE_MARGIN_M: f32 = 1.0;
/// Lowest a reference joint may be, metres below the floor.
pub const BELOW_FLOOR_M: f32 = 0.5;
/// A reference bone may be this many times its rest length, plus [`BONE_SLACK_M`]; no
/// longer. Generous on purpose: the retargeter uses bone directions only, and generated
/// motion stretches bones by up to 2.9× (a 0.33 m pelvis → hip, an IK'd 0.51 m upper arm),
/// which at 1.5× + 0.1 m were refused and left the lockstep simulator waiting until the
/// run's stall watch ended it (5 of 69 touches of the reduced set, 24 Dec).
pub const BONE_STRETCH: f32 = 3.0;
/// See [`BONE_STRETCH`], metres.
pub const BONE_SLACK_M: f32 = 0.5;
/// Farthest a reference joint may move from one frame of a chunk to the next, metres at 20
/// fps (20 m/s, beyond any human joint's speed); scaled to other frame rates.
pub const MAX_JOINT_STEP_M: f32 = 1.0;

/// The box reference joints must stay in: the floor's bounds and the walls' height, with
/// margins; and the skeleton's rest bone lengths.
#[derive(Debug, Clone)]
struct Plausible {
    lo: [f32; 3],
    hi: [f32; 3],
    bones: [Option<(usize, f32)>; NUM_JOINTS],
    max_step: f32,
}

impl Plausible {
    fn new(scene: &Scene, fps: f32) -> Plausible {
        let (lo, hi) = scene
            .floor_bounds()
            .unwrap_or(([-50.0, -50.0], [50.0, 50.0]));
        let top = if scene.wall_height.is_finite() && scene.wall_height > 0.0 {
            scene.wall_height
        } else {
            3.0
        };
        let bones = std::array::from_fn(|j| {
            let joint = Joint::ALL[j];
            joint.parent().map(|p| {
                let o = rest_offset(joint, p);
                (p as usize, (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt())
            })
        });
        Plausible {
            lo: [
                lo[0] - SCENE_MARGIN_M,
                lo[1] - SCENE_MARGIN_M,
                -BELOW_FLOOR_M,
            ],
            hi: [
                hi[0] + SCENE_MARGIN_M,
                hi[1] + SCENE_MARGIN_M,
                top + SCENE_MARGIN_M,
            ],
            bones,
            max_step: MAX_JOINT_STEP_M * 20.0 / fps.max(1.0),
        }
    }

    /// Why the frames cannot be a human's motion in this scene, naming the field: a joint
    /// outside the scene, a bone far longer than the skeleton's, or a joint jumping between
    /// frames.
    fn check(&self, frames: &[JointPositions]) -> Result<(), ChunkError> {
        const AXES: [&str; 3] = ["x", "y", "z"];
        let field = |i: usize, j: usize| format!("positions (frame {i}, joint {})", JOINT_NAMES[j]);
        for (i, frame) in frames.iter().enumerate() {
            for (j, p) in frame.iter().enumerate() {
                for k in 0..3 {
                    if p[k] < self.lo[k] || p[k] > self.hi[k] {
                        return Err(ChunkError::new(
                            field(i, j),
                            format!(
                                "{} = {} m is outside the scene ({:.2} to {:.2} m, margins \
                                 included): not plausible motion",
                                AXES[k], p[k], self.lo[k], self.hi[k]
                            ),
                        ));
                    }
                }
                if let Some((parent, rest)) = self.bones[j] {
                    let q = frame[parent];
                    let len =
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                            .sqrt();
                    let most = rest * BONE_STRETCH + BONE_SLACK_M;
                    if len > most {
                        return Err(ChunkError::new(
                            field(i, j),
                            format!(
                                "bone {} -> {} is {len:.3} m long, the skeleton's is {rest:.3} m \
                                 (at most {most:.3} m accepted)",
                                JOINT_NAMES[parent], JOINT_NAMES[j]
                            ),
                        ));
                    }
                }
            }
            if let Some(prev) = i.checked_sub(1).map(|h| &frames[h]) {
                for j in 0..NUM_JOINTS {
                    let (p, q) = (frame[j], prev[j]);
                    let step =
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                            .sqrt();
                    if step > self.max_step {
                        return Err(ChunkError::new(
                            field(i, j),
                            format!(
                                "moves {step:.3} m from frame {} (at most {:.3} m a frame \
                                 accepted)",
                                i - 1,
                                self.max_step
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The object a chunk asks both hands onto, pushing neither (a lift): its left and right
/// wrist targets name the same object. The request holds from the chunk's acceptance,
/// a few frames before its first frame runs.
fn grasp_request(chunk: &MotionChunk) -> Option<String> {
    let on = |joint: Joint| {
        chunk
            .joint_targets
            .iter()
            .find(|t| t.joint as usize == joint as usize && !t.exert_force)
            .map(|t| t.object.as_str())
            .filter(|o| !o.is_empty())
    };
    match (on(Joint::LeftWrist), on(Joint::RightWrist)) {
        (Some(l), Some(r)) if l == r => Some(l.to_string()),
        _ => None,
    }
}

/// A world plus the reference frames waiting to be executed.
pub struct Bridge {
    world: World,
    /// Index of the next frame to execute.
    next_frame: u64,
    /// Reference frames `next_frame`, `next_frame + 1`, ... not yet executed.
    pending: VecDeque<JointPositions>,
    /// The reference of the last executed frame: held when no motion arrives in real time.
    last_reference: JointPositions,
    initial: Feedback,
    plausible: Plausible,
}

impl Bridge {
    /// Builds the world and executes frame 0, the standing start pose.
    pub fn new(scene: &Scene, config: &SimConfig) -> Result<Bridge, SimError> {
        let mut world = World::from_scene(scene, config)?;
        let stand = standing_frame(config.start.position, config.start.yaw);
        let initial = world.step_frame(&stand)?;
        let plausible = Plausible::new(scene, config.motion_fps);
        Ok(Bridge {
            plausible,
            world,
            next_frame: 1,
            pending: VecDeque::new(),
            last_reference: stand,
            initial,
        })
    }

    /// The feedback of frame 0 (standing at the start pose).
    pub fn initial_feedback(&self) -> &Feedback {
        &self.initial
    }

    /// The simulator configuration in use.
    pub fn config(&self) -> &SimConfig {
        self.world.config()
    }

    /// Index of the next frame to execute.
    pub fn next_frame(&self) -> u64 {
        self.next_frame
    }

    /// Number of reference frames waiting.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    /// Checks a chunk and queues its frames that are not executed yet. Nothing is queued
    /// when any frame is malformed or implausible (a joint outside the scene and its
    /// margins, a bone far longer than the skeleton's, a joint jumping more than
    /// [`MAX_JOINT_STEP_M`] between frames: finite but absurd motion sent the pelvis to
    /// 1e9 m and froze the simulator) or when the chunk would leave a gap after the queue.
    /// A chunk without frames (an executor's answer) changes nothing.
    pub fn accept(&mut self, chunk: &MotionChunk) -> Result<Accepted, ChunkError> {
        let frames = chunk_frames(chunk, self.world.config().motion_fps)?;
        if frames.is_empty() {
            return Ok(Accepted {
                queued: 0,
                stale: 0,
                replaced: 0,
            });
        }
        for (i, frame) in frames.iter().enumerate() {
            retarget_grounded(frame)
                .map_err(|e| ChunkError::new(format!("positions (frame {i})"), e.to_string()))?;
        }
        self.plausible.check(&frames)?;
        let start = chunk.start_frame as u64;
        let queue_end = self.next_frame + self.pending.len() as u64;
        if start > queue_end {
            return Err(ChunkError::new(
                "start_frame",
                format!(
                    "{start} leaves a gap: frames up to {} are executed or queued",
                    queue_end - 1
                ),
            ));
        }
        self.world.request_grasp(grasp_request(chunk).as_deref());
        let stale = (self.next_frame.saturating_sub(start) as usize).min(frames.len());
        let keep = start.saturating_sub(self.next_frame) as usize;
        let replaced = self.pending.len() - keep.min(self.pending.len());
        self.pending.truncate(keep);
        self.pending.extend(frames[stale..].iter().copied());
        Ok(Accepted {
            queued: frames.len() - stale,
            stale,
            replaced,
        })
    }

    /// Executes the next queued frame; `None` when nothing is queued (lockstep waits).
    pub fn step_queued(&mut self) -> Option<Result<Feedback, SimError>> {
        let reference = self.pending.pop_front()?;
        Some(self.step(reference))
    }

    /// Executes the next queued frame, or holds the last reference pose when none is
    /// queued (real time: the clock does not wait for motion).
    pub fn step_or_hold(&mut self) -> Result<Feedback, SimError> {
        let reference = self.pending.pop_front().unwrap_or(self.last_reference);
        self.step(reference)
    }

    fn step(&mut self, reference: JointPositions) -> Result<Feedback, SimError> {
        let feedback = self.world.step_frame(&reference)?;
        debug_assert_eq!(feedback.frame, self.next_frame);
        self.last_reference = reference;
        self.next_frame += 1;
        Ok(feedback)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convert::motion_chunk;
    use crate::testing::{empty_room, stand};
    use bibo_core::skeleton::Joint;

    fn bridge() -> Bridge {
        Bridge::new(&empty_room(6.0, 5.0), &SimConfig::default()).unwrap()
    }

    fn frames(n: usize, x: f32) -> Vec<JointPositions> {
        stand([x, 0.0], 0.0, n)
    }

    #[test]
    fn frame_zero_stands_and_queued_frames_follow_in_order() {
        let mut b = bridge();
        assert_eq!(b.initial_feedback().frame, 0);
        assert!(
            b.step_queued().is_none(),
            "lockstep must not advance without motion"
        );
        let got = b.accept(&motion_chunk(1, 20.0, &frames(3, 0.0))).unwrap();
        assert_eq!(
            got,
            Accepted {
                queued: 3,
                stale: 0,
                replaced: 0
            }
        );
        let numbers: Vec<u64> = std::iter::from_fn(|| b.step_queued())
            .map(|r| r.unwrap().frame)
            .collect();
        assert_eq!(numbers, [1, 2, 3]);
        assert_eq!(b.next_frame(), 4);
    }

    #[test]
    fn foot_contact_points_lie_on_the_floor_under_the_feet() {
        let b = bridge();
        let fb = b.initial_feedback();
        for (part, ankle) in [
            ("left_foot", Joint::LeftAnkle),
            ("right_foot", Joint::RightAnkle),
        ] {
            let c = fb
                .contacts
                .iter()
                .find(|c| c.part == part && c.object == "floor")
                .unwrap_or_else(|| panic!("{part} does not touch the floor: {:?}", fb.contacts));
            let a = fb.joints[ankle as usize];
            assert!(c.point[2].abs() < 0.02, "{part}: {:?}", c.point);
            let dx = (c.point[0] - a[0]).hypot(c.point[1] - a[1]);
            assert!(dx < 0.15, "{part}: point {:?}, ankle {a:?}", c.point);
        }
    }

    #[test]
    fn an_overlapping_chunk_replaces_the_unexecuted_tail() {
        let mut b = bridge();
        b.accept(&motion_chunk(1, 20.0, &frames(6, 0.0))).unwrap();
        b.step_queued().unwrap().unwrap(); // frame 1
        b.step_queued().unwrap().unwrap(); // frame 2
                                           // Frames 2..5 of the new chunk: 2 is executed already, 3..5 replace the old 3..6.
        let got = b.accept(&motion_chunk(2, 20.0, &frames(4, 0.05))).unwrap();
        assert_eq!(
            got,
            Accepted {
                queued: 3,
                stale: 1,
                replaced: 4
            }
        );
        assert_eq!(b.pending(), 3);
        let fb = std::iter::from_fn(|| b.step_queued())
            .last()
            .unwrap()
            .unwrap();
        assert_eq!(fb.frame, 5);
    }

    #[test]
    fn an_executor_answer_without_frames_keeps_the_queued_motion() {
        let mut b = bridge();
        b.accept(&motion_chunk(1, 20.0, &frames(4, 0.0))).unwrap();
        b.step_queued().unwrap().unwrap(); // frame 1
        let answer = MotionChunk::answer(1, 7, 20.0, Default::default());
        let got = b.accept(&answer).unwrap();
        assert_eq!(got.queued + got.stale + got.replaced, 0);
        assert_eq!(b.pending(), 3);
    }

    #[test]
    fn a_chunk_leaving_a_gap_or_holding_a_nan_is_refused_and_queues_nothing() {
        let mut b = bridge();
        let err = b
            .accept(&motion_chunk(3, 20.0, &frames(2, 0.0)))
            .unwrap_err();
        assert_eq!(err.field, "start_frame");
        let mut bad = frames(3, 0.0);
        bad[2][Joint::LeftKnee as usize][1] = f32::NAN;
        let err = b.accept(&motion_chunk(1, 20.0, &bad)).unwrap_err();
        assert_eq!(err.field, "positions");
        assert_eq!(b.pending(), 0);
        // The bridge still takes good motion afterwards.
        b.accept(&motion_chunk(1, 20.0, &frames(1, 0.0))).unwrap();
        assert_eq!(b.step_queued().unwrap().unwrap().frame, 1);
    }

    /// Generated motion stretches bones: bedroom_0004/touch-8 of the reduced set sent a
    /// pelvis → left hip of 0.326 m (rest 0.114) and an IK'd upper arm of 0.513 m (rest
    /// 0.26); refused, they left the lockstep simulator waiting until the run failed "stuck".
    #[test]
    fn regression_generated_motion_with_stretched_bones_was_refused_and_stalled_the_run() {
        let mut b = bridge();
        let mut f = frames(2, 0.0);
        for frame in f.iter_mut() {
            let pelvis = frame[Joint::Pelvis as usize];
            let hip = &mut frame[Joint::LeftHip as usize];
            let d: [f32; 3] = std::array::from_fn(|k| hip[k] - pelvis[k]);
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            *hip = std::array::from_fn(|k| pelvis[k] + d[k] * 0.326 / n);
        }
        b.accept(&motion_chunk(1, 20.0, &f)).unwrap();
        assert_eq!(b.pending(), 2);
    }

    /// #30 point 3: a real chunk scaled by 1e6 (finite) was accepted, sent the pelvis to
    /// ~1e9 m and froze the simulator. Joints outside the scene, stretched bones and joints
    /// jumping between frames are refused now, naming the field, and queue nothing.
    #[test]
    fn regression_a_finite_but_absurd_chunk_is_refused_naming_the_field() {
        let mut b = bridge();
        let good = frames(3, 0.0);
        let scaled: Vec<JointPositions> =
            good.iter().map(|f| f.map(|p| p.map(|v| v * 1e6))).collect();
        let err = b.accept(&motion_chunk(1, 20.0, &scaled)).unwrap_err();
        assert!(err.field.starts_with("positions (frame 0, joint "), "{err}");
        assert!(err.message.contains("outside the scene"), "{err}");

        let mut stretched = good.clone();
        stretched[0][Joint::LeftWrist as usize][1] += 1.5;
        let err = b.accept(&motion_chunk(1, 20.0, &stretched)).unwrap_err();
        assert_eq!(err.field, "positions (frame 0, joint left_wrist)", "{err}");
        assert!(
            err.message.contains("bone left_elbow -> left_wrist"),
            "{err}"
        );

        let mut jump = good.clone();
        for p in jump[2].iter_mut() {
            p[0] += 1.5;
        }
        let err = b.accept(&motion_chunk(1, 20.0, &jump)).unwrap_err();
        assert!(err.field.starts_with("positions (frame 2, joint "), "{err}");
        assert!(err.message.contains("from frame 1"), "{err}");
        assert_eq!(b.pending(), 0);
        // Plausible motion still goes through.
        assert_eq!(b.accept(&motion_chunk(1, 20.0, &good)).unwrap().queued, 3);
    }

    #[test]
    fn real_time_holds_the_last_reference_when_no_motion_arrives() {
        let mut b = bridge();
        b.accept(&motion_chunk(1, 20.0, &stand([0.1, 0.0], 0.0, 1)))
            .unwrap();
        let mut last = None;
        for _ in 0..20 {
            last = Some(b.step_or_hold().unwrap());
        }
        let fb = last.unwrap();
        assert_eq!(fb.frame, 20);
        assert!(!fb.fallen);
        // Held at the last reference (x = 0.1), not pulled back to the start.
        let pelvis = fb.joints[Joint::Pelvis as usize];
        assert!((pelvis[0] - 0.1).abs() < 0.03, "{pelvis:?}");
    }

    #[test]
    fn only_a_chunk_with_both_wrists_sent_onto_one_object_without_pushing_asks_for_a_grasp() {
        use bibo_msgs::JointTarget;
        let target = |joint: Joint, object: &str, exert_force: bool| JointTarget {
            joint: joint as u8,
            object: object.into(),
            exert_force,
            ..Default::default()
        };
        let chunk = |targets: Vec<JointTarget>| MotionChunk {
            joint_targets: targets,
            ..Default::default()
        };
        let lift = chunk(vec![
            target(Joint::LeftWrist, "box1", false),
            target(Joint::RightWrist, "box1", false),
            target(Joint::Pelvis, "", false),
        ]);
        assert_eq!(grasp_request(&lift).as_deref(), Some("box1"));
        let touch = chunk(vec![target(Joint::RightWrist, "box1", true)]);
        assert_eq!(grasp_request(&touch), None);
        let apart = chunk(vec![
            target(Joint::LeftWrist, "box1", false),
            target(Joint::RightWrist, "box2", false),
        ]);
        assert_eq!(grasp_request(&apart), None);
        let pushing = chunk(vec![
            target(Joint::LeftWrist, "box1", true),
            target(Joint::RightWrist, "box1", true),
        ]);
        assert_eq!(grasp_request(&pushing), None);
    }
}
