//! The paper's success criteria on a run: the simulator's `/feedback` frames, as the
//! evaluator's snapshots, fed to `bibo_tasks`' mission evaluator (and `/sim/root_assist`
//! as the force ledger's samples).

use bibo_core::scene::Scene;
use bibo_core::skeleton::{JOINT_NAMES, NUM_JOINTS};
use bibo_eval::forces::AssistSample;
use bibo_msgs::{RootAssist, SimFeedback};
use bibo_tasks::success::{Contact, Criteria, FrameState, MissionJudge, ObjectState};
use bibo_tasks::Task;

/// One feedback message as the evaluator's snapshot; an error names what is malformed.
pub fn frame_state(fb: &SimFeedback) -> Result<FrameState, String> {
    if fb
        .joint_names
        .iter()
        .map(String::as_str)
        .ne(JOINT_NAMES.iter().copied())
    {
        return Err(format!(
            "feedback frame {}: joints are not the 22 HumanML3D joints in order",
            fb.frame
        ));
    }
    if fb.joint_positions.len() != NUM_JOINTS * 3 {
        return Err(format!(
            "feedback frame {}: {} joint coordinates, expected {}",
            fb.frame,
            fb.joint_positions.len(),
            NUM_JOINTS * 3
        ));
    }
    let joints = std::array::from_fn(|j| {
        let p = &fb.joint_positions[3 * j..3 * j + 3];
        [p[0], p[1], p[2]]
    });
    let contacts = fb
        .contacts
        .iter()
        .filter(|c| (c.body as usize) < NUM_JOINTS)
        .map(|c| Contact {
            body: c.body as usize,
            // The room is not a scene object: the evaluator wants `None` for it.
            object: match c.object.as_str() {
                "floor" | "wall" | "" => None,
                name => Some(name.to_string()),
            },
            force: c.force.to_f32(),
            point: c.point.to_f32(),
        })
        .collect();
    let objects = fb
        .objects
        .iter()
        .map(|o| {
            let q = &o.pose.orientation;
            ObjectState {
                name: o.name.clone(),
                position: o.pose.position.to_f32(),
                orientation: [q.x as f32, q.y as f32, q.z as f32, q.w as f32],
            }
        })
        .collect();
    Ok(FrameState {
        frame: u64::from(fb.frame),
        joints,
        contacts,
        objects,
    })
}

/// One `/sim/root_assist` message as the force ledger's sample.
pub fn assist_sample(a: &RootAssist) -> AssistSample {
    AssistSample {
        frame: u64::from(a.frame),
        force: a.force.to_f32(),
        body_weight: a.body_weight,
    }
}

/// Follows a task's success criteria (and the Reach column's) over the run's feedback.
pub struct TaskJudge<'s> {
    judge: MissionJudge<'s>,
    /// The first frame at which the whole mission was complete.
    pub success_frame: Option<u32>,
    /// The last frame judged, for saying what was unmet.
    last: Option<FrameState>,
}

impl<'s> TaskJudge<'s> {
    /// A judge of `task` in `scene` with the paper's criteria.
    pub fn new(task: &Task, scene: &'s Scene) -> anyhow::Result<TaskJudge<'s>> {
        Ok(TaskJudge {
            judge: MissionJudge::new(task, scene, Criteria::default())?,
            success_frame: None,
            last: None,
        })
    }

    /// Reads one frame.
    pub fn on_frame(&mut self, state: &FrameState) {
        if self.judge.update(state) && self.success_frame.is_none() {
            self.success_frame = Some(state.frame as u32);
        }
        self.last = Some(state.clone());
    }

    /// Whether a criterion is being held but not yet for long enough.
    pub fn is_holding(&self) -> bool {
        self.judge.mission().is_holding()
    }

    /// Whether the mission was complete.
    pub fn succeeded(&self) -> bool {
        self.judge.mission().is_complete()
    }

    /// Whether every target of the mission was reached, in order.
    pub fn reached(&self) -> bool {
        self.judge.reached()
    }

    /// What the mission missed at the last frame judged (`None` once complete or before any
    /// frame).
    pub fn unmet(&self) -> Option<String> {
        self.judge.mission().unmet(self.last.as_ref()?)
    }

    /// Steps of the mission completed so far.
    pub fn completed_steps(&self) -> usize {
        self.judge.mission().completed_steps()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_msgs::geometry_msgs::{Point, Vector3};

    fn feedback() -> SimFeedback {
        SimFeedback {
            frame: 7,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            joint_positions: (0..NUM_JOINTS * 3).map(|i| i as f32).collect(),
            contacts: vec![
                bibo_msgs::Contact {
                    body: 0,
                    object: "sofa1".into(),
                    point: Point::from_f32([1.0, 2.0, 0.4]),
                    force: Vector3::from_f32([0.0, 0.0, 390.0]),
                },
                bibo_msgs::Contact {
                    body: 10,
                    object: "floor".into(),
                    ..Default::default()
                },
            ],
            ..Default::default()
        }
    }

    #[test]
    fn feedback_becomes_the_evaluators_snapshot() {
        let s = frame_state(&feedback()).unwrap();
        assert_eq!(s.frame, 7);
        assert_eq!(s.joints[1], [3.0, 4.0, 5.0]);
        assert_eq!(s.contacts[0].object.as_deref(), Some("sofa1"));
        assert_eq!(s.contacts[0].force, [0.0, 0.0, 390.0]);
        assert_eq!(s.contacts[1].object, None, "the floor is no scene object");
    }

    /// Standing just in front of the default living room's sofa reaches it without sitting.
    #[test]
    fn the_judge_sees_a_target_reached_while_its_interaction_is_not_met() {
        let opts = bibo_scene::GenOptions {
            count: 1,
            seed: 0,
            living_room_share: 1.0,
        };
        let scene = bibo_scene::build_scene(&opts, 0);
        let sofa = scene
            .objects
            .iter()
            .find(|o| o.category == "sofa")
            .expect("a living room has a sofa");
        let task = Task {
            prompt: "sit on the sofa".into(),
            mission: vec![vec![bibo_tasks::Interaction {
                object: sofa.name.clone(),
                kind: bibo_tasks::InteractionType::Sit,
                hand: None,
            }]],
        };
        let front = sofa
            .placement
            .to_world([sofa.size[0] / 2.0 + 0.25, 0.0, 0.0]);
        let body = bibo_tasks::success::synthetic::standing([front[0], front[1], 0.9], 0.0);
        let mut judge = TaskJudge::new(&task, &scene).unwrap();
        for frame in 0..40 {
            let fb = SimFeedback {
                frame,
                joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
                joint_positions: body.iter().flatten().copied().collect(),
                ..Default::default()
            };
            judge.on_frame(&frame_state(&fb).unwrap());
            // The reach criterion holds from frame 0 and must hold 30 frames.
            assert_eq!(judge.reached(), frame >= 29, "frame {frame}");
        }
        assert!(!judge.succeeded(), "standing is no sit");
    }

    #[test]
    fn malformed_feedback_is_an_error_naming_the_frame() {
        let mut short = feedback();
        short.joint_positions.truncate(10);
        assert!(frame_state(&short).unwrap_err().contains("frame 7"));
        let mut renamed = feedback();
        renamed.joint_names[3] = "tail".into();
        assert!(frame_state(&renamed).unwrap_err().contains("HumanML3D"));
    }
}
