//! The bridge to the success evaluator: [`Feedback`] → `bibo_tasks::success::FrameState`
//! (the contract in `docs/scenes-and-tasks.md`: joints world Z up, a contact's `body` is the
//! joint index of the touched segment with hands = wrists, force on the humanoid from the
//! object, `None` for floor and walls).

use bibo_core::skeleton::Joint;
use bibo_tasks::success::{Contact as EvalContact, FrameState, ObjectState};

use crate::body::LINKS;
use crate::feedback::{Contact, Feedback};

/// The joint whose body segment a collider's body-part name stands for, e.g. `left_thigh`
/// → `left_hip`; the hands (boxes on the forearm links) are their wrists, as the evaluator
/// expects. `None` for a name that is no part of the humanoid.
pub fn joint_of_part(part: &str) -> Option<Joint> {
    match part {
        "left_hand" => Some(Joint::LeftWrist),
        "right_hand" => Some(Joint::RightWrist),
        // The neck and head capsules share the head link, which sits on the neck joint.
        "head" => Some(Joint::Head),
        _ => LINKS
            .iter()
            .find(|l| l.shapes.iter().any(|s| s.part == part))
            .map(|l| l.joint),
    }
}

/// The scene object a contact names, or `None` for the floor and the walls.
fn object_of(contact: &Contact) -> Option<String> {
    match contact.object.as_str() {
        "floor" | "wall" => None,
        name => Some(name.to_string()),
    }
}

impl Feedback {
    /// This frame as the evaluator's snapshot: contacts keep their simulated points and
    /// forces. Dynamic objects carry their simulated poses; static ones are left out (they
    /// stand at their placement).
    pub fn to_frame_state(&self) -> FrameState {
        let contacts = self
            .contacts
            .iter()
            .map(|c| {
                let joint = joint_of_part(c.part)
                    .unwrap_or_else(|| panic!("collider part `{}` has no joint", c.part));
                EvalContact {
                    body: joint as usize,
                    object: object_of(c),
                    // Both sides use "force on the humanoid, world frame".
                    force: c.force,
                    point: c.point,
                }
            })
            .collect();
        let objects = self
            .objects
            .iter()
            .map(|o| ObjectState {
                name: o.name.clone(),
                position: o.pose.position,
                orientation: o.pose.orientation,
            })
            .collect();
        FrameState {
            frame: self.frame,
            joints: self.joints,
            contacts,
            objects,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feedback::{BodyPose, ObjectPose};

    fn feedback_with(contacts: Vec<Contact>, objects: Vec<ObjectPose>) -> Feedback {
        let joints = std::array::from_fn(|i| [i as f32, 0.5, 1.0]);
        Feedback {
            frame: 7,
            time: 0.4,
            joints,
            root: BodyPose {
                position: [0.0; 3],
                orientation: [0.0, 0.0, 0.0, 1.0],
            },
            contacts,
            objects,
            held: Vec::new(),
            grasped: None,
            assist_force: [0.0; 3],
            assist_torque: [0.0; 3],
            body_weight: 690.0,
            pelvis_height: 1.0,
            torso_tilt: 0.0,
            fallen: false,
        }
    }

    fn contact(part: &'static str, object: &str, force: [f32; 3]) -> Contact {
        Contact {
            part,
            object: object.into(),
            point: [0.5, 0.25, force[2] / 1000.0],
            force,
        }
    }

    #[test]
    fn every_collider_part_maps_to_a_joint() {
        for link in LINKS {
            for shape in link.shapes {
                assert!(joint_of_part(shape.part).is_some(), "{}", shape.part);
            }
        }
        assert_eq!(joint_of_part("tail"), None);
    }

    #[test]
    fn contact_bodies_follow_the_evaluator_convention() {
        let cases = [
            ("pelvis", 0),
            ("left_thigh", 1),
            ("right_thigh", 2),
            ("abdomen", 3),
            ("left_shin", 4),
            ("left_foot", 7),
            ("right_foot", 8),
            ("neck", 12),
            ("head", 15),
            ("left_forearm", 18),
            ("left_hand", 20),
            ("right_hand", 21),
        ];
        for (part, body) in cases {
            assert_eq!(
                joint_of_part(part).map(|j| j as usize),
                Some(body),
                "{part}"
            );
        }
    }

    #[test]
    fn forces_keep_their_direction_and_floor_and_walls_name_no_object() {
        let fb = feedback_with(
            vec![
                contact("pelvis", "sofa1", [0.0, 0.0, 300.0]),
                contact("left_foot", "floor", [1.0, 0.0, 340.0]),
                contact("right_hand", "wall", [-5.0, 0.0, 0.0]),
            ],
            Vec::new(),
        );
        let state = fb.to_frame_state();
        assert_eq!(state.frame, 7);
        assert_eq!(state.joints, fb.joints);
        let seat = &state.contacts[0];
        assert_eq!((seat.body, seat.object.as_deref()), (0, Some("sofa1")));
        assert_eq!(seat.force, [0.0, 0.0, 300.0], "the seat pushes the hips up");
        assert_eq!(state.contacts[1].object, None);
        assert_eq!(state.contacts[2].object, None);
        assert_eq!(state.contacts[2].body, 21);
        assert_eq!(state.contacts[2].point, fb.contacts[2].point);
    }

    #[test]
    fn object_poses_carry_over_by_name() {
        let pose = BodyPose {
            position: [1.0, 2.0, 0.3],
            orientation: [0.0, 0.0, 0.38268343, 0.9238795],
        };
        let fb = feedback_with(
            Vec::new(),
            vec![ObjectPose {
                name: "storage box1".into(),
                pose,
            }],
        );
        let state = fb.to_frame_state();
        let o = state.object("storage box1").expect("object kept");
        assert_eq!(o.position, pose.position);
        assert_eq!(o.orientation, pose.orientation);
    }
}
