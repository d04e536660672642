//! Conversions between the simulator's types and the ROS messages of `bibo_msgs`: the scene
//! out, reference chunks in, feedback out.

use bibo_core::scene::{RoomType, Scene};
use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::builtin_interfaces::Time;
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::std_msgs::Header;
use bibo_msgs::{MotionChunk, RootAssist, SceneDescription, SimFeedback};

use crate::feedback::{BodyPose, Feedback};
use crate::retarget::JointPositions;

/// Why a reference chunk was refused; the text names the message field at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct ChunkError {
    /// The field, e.g. `positions`, `joint_names[3]`, `fps`.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl ChunkError {
    /// An error about `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> ChunkError {
        ChunkError {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// The simulated time of a 20 fps frame: `frame / fps` seconds.
pub fn frame_time(frame: u64, fps: f32) -> Time {
    let nanos = (frame as f64 / fps as f64 * 1e9).round() as u64;
    Time {
        sec: (nanos / 1_000_000_000) as i32,
        nanosec: (nanos % 1_000_000_000) as u32,
    }
}

/// The frames of a chunk in HumanML3D joint order, checked: the buffer length, finite
/// values, `fps` equal to the simulator's, and every one of the 22 joints named once
/// (in any order).
pub fn chunk_frames(chunk: &MotionChunk, fps: f32) -> Result<Vec<JointPositions>, ChunkError> {
    let order = joint_order(&chunk.joint_names)?;
    chunk.validate().map_err(|m| {
        let field = if m.starts_with("fps") {
            "fps"
        } else {
            "positions"
        };
        ChunkError::new(field, m)
    })?;
    if (chunk.fps - fps).abs() > 1e-3 {
        return Err(ChunkError::new(
            "fps",
            format!(
                "{} fps, but the simulator runs reference motion at {fps} fps",
                chunk.fps
            ),
        ));
    }
    let stride = chunk.joint_names.len() * 3;
    Ok(chunk
        .positions
        .chunks_exact(stride)
        .map(|values| {
            let mut frame = [[0.0; 3]; NUM_JOINTS];
            for (slot, &joint) in order.iter().enumerate() {
                frame[joint].copy_from_slice(&values[slot * 3..slot * 3 + 3]);
            }
            frame
        })
        .collect())
}

/// For each entry of `names`, the HumanML3D index of the joint it names.
fn joint_order(names: &[String]) -> Result<Vec<usize>, ChunkError> {
    if names.len() != NUM_JOINTS {
        return Err(ChunkError::new(
            "joint_names",
            format!(
                "{} names, expected the {NUM_JOINTS} HumanML3D joints",
                names.len()
            ),
        ));
    }
    let mut seen = [false; NUM_JOINTS];
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let j = JOINT_NAMES.iter().position(|n| n == name).ok_or_else(|| {
                ChunkError::new(
                    format!("joint_names[{i}]"),
                    format!("unknown joint `{name}`"),
                )
            })?;
            if std::mem::replace(&mut seen[j], true) {
                return Err(ChunkError::new(
                    format!("joint_names[{i}]"),
                    format!("`{name}` is named twice"),
                ));
            }
            Ok(j)
        })
        .collect()
}

/// A reference chunk of `frames` in HumanML3D order, for tools and tests that feed the node.
pub fn motion_chunk(start_frame: u32, fps: f32, frames: &[JointPositions]) -> MotionChunk {
    MotionChunk {
        header: Header::world(frame_time(start_frame as u64, fps)),
        start_frame,
        fps,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        num_frames: frames.len() as u32,
        positions: frames.iter().flatten().flatten().copied().collect(),
        ..MotionChunk::default()
    }
}

/// The scene as the `/scene` message.
pub fn scene_description(scene: &Scene, stamp: Time) -> SceneDescription {
    SceneDescription {
        header: Header::world(stamp),
        name: scene.name.clone(),
        room_type: match scene.room_type {
            RoomType::LivingRoom => SceneDescription::ROOM_LIVING_ROOM,
            RoomType::Bedroom => SceneDescription::ROOM_BEDROOM,
        },
        floor: scene
            .floor
            .iter()
            .map(|p| Point::from_f32([p[0], p[1], 0.0]))
            .collect(),
        wall_height: scene.wall_height,
        objects: scene
            .objects
            .iter()
            .map(|o| {
                let front = o.placement.front();
                bibo_msgs::SceneObject {
                    id: o.id,
                    name: o.name.clone(),
                    category: o.category.clone(),
                    pose: Pose {
                        position: Point::from_f32(o.placement.position),
                        orientation: Quaternion::from_yaw(o.placement.yaw as f64),
                    },
                    size: Vector3::from_f32(o.size),
                    parts: o
                        .parts
                        .iter()
                        .map(|p| bibo_msgs::BoxPart {
                            name: p.name.clone(),
                            center: Point::from_f32(p.center),
                            size: Vector3::from_f32(p.size),
                        })
                        .collect(),
                    is_dynamic: o.dynamic,
                    front: Vector3::from_f32([front[0], front[1], 0.0]),
                    has_parent: o.parent.is_some(),
                    parent_id: o.parent.unwrap_or(0),
                }
            })
            .collect(),
    }
}

/// The HumanML3D joint a contact body part is reported as (`Contact.body`): the joint at
/// the part's proximal end, except hands (the wrist) and feet (the ankle).
pub fn part_joint(part: &str) -> Option<Joint> {
    use Joint::*;
    Some(match part {
        "pelvis" => Pelvis,
        "abdomen" => Spine1,
        "lower_chest" => Spine2,
        "chest" => Spine3,
        "neck" => Neck,
        "head" => Head,
        "left_thigh" => LeftHip,
        "right_thigh" => RightHip,
        "left_shin" => LeftKnee,
        "right_shin" => RightKnee,
        "left_foot" => LeftAnkle,
        "right_foot" => RightAnkle,
        "left_collar" => LeftCollar,
        "right_collar" => RightCollar,
        "left_upper_arm" => LeftShoulder,
        "right_upper_arm" => RightShoulder,
        "left_forearm" => LeftElbow,
        "right_forearm" => RightElbow,
        "left_hand" => LeftWrist,
        "right_hand" => RightWrist,
        _ => return None,
    })
}

fn pose(p: &BodyPose) -> Pose {
    let [x, y, z, w] = p.orientation.map(f64::from);
    Pose {
        position: Point::from_f32(p.position),
        orientation: Quaternion { x, y, z, w },
    }
}

/// One frame's feedback as the `/feedback` message, stamped `stamp`.
pub fn sim_feedback(fb: &Feedback, stamp: Time) -> SimFeedback {
    SimFeedback {
        header: Header::world(stamp),
        frame: fb.frame as u32,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_positions: fb.joints.iter().flatten().copied().collect(),
        root_pose: pose(&fb.root),
        contacts: fb
            .contacts
            .iter()
            .map(|c| bibo_msgs::Contact {
                // Every part the humanoid is built from has a joint (a unit test checks).
                body: part_joint(c.part).map_or(u8::MAX, |j| j as u8),
                object: c.object.clone(),
                point: Point::from_f32(c.point),
                force: Vector3::from_f32(c.force),
            })
            .collect(),
        objects: fb
            .objects
            .iter()
            .map(|o| bibo_msgs::ObjectPose {
                name: o.name.clone(),
                pose: pose(&o.pose),
            })
            .collect(),
        held_objects: fb.held.clone(),
        fallen: fb.fallen,
    }
}

/// One frame's root assist as the `/sim/root_assist` message, stamped `stamp`.
pub fn root_assist(fb: &Feedback, stamp: Time) -> RootAssist {
    RootAssist {
        header: Header::world(stamp),
        frame: fb.frame as u32,
        force: Vector3::from_f32(fb.assist_force),
        torque: Vector3::from_f32(fb.assist_torque),
        body_weight: fb.body_weight,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::poses::standing_frame;

    #[test]
    fn every_body_part_of_the_humanoid_maps_to_a_joint() {
        for link in crate::body::LINKS.iter() {
            for shape in link.shapes {
                assert!(part_joint(shape.part).is_some(), "{}", shape.part);
            }
        }
    }

    #[test]
    fn a_chunk_round_trips_and_joint_names_may_come_in_any_order() {
        let frames = vec![
            standing_frame([1.0, 2.0], 0.3),
            standing_frame([1.1, 2.0], 0.3),
        ];
        let chunk = motion_chunk(5, 20.0, &frames);
        assert_eq!(chunk_frames(&chunk, 20.0).unwrap(), frames);

        // Reverse the joint order, and the buffer with it: the same frames come out.
        let mut reversed = chunk.clone();
        reversed.joint_names.reverse();
        reversed.positions = frames
            .iter()
            .flat_map(|f| f.iter().rev().flatten().copied().collect::<Vec<_>>())
            .collect();
        assert_eq!(chunk_frames(&reversed, 20.0).unwrap(), frames);
    }

    #[test]
    fn malformed_chunks_name_the_field() {
        let chunk = motion_chunk(0, 20.0, &[standing_frame([0.0, 0.0], 0.0)]);
        let field = |c: &MotionChunk| chunk_frames(c, 20.0).unwrap_err().field;

        let mut short = chunk.clone();
        short.positions.pop();
        assert_eq!(field(&short), "positions");

        let mut nan = chunk.clone();
        nan.positions[7] = f32::NAN;
        let err = chunk_frames(&nan, 20.0).unwrap_err();
        assert_eq!(err.field, "positions");
        assert!(err.message.contains("positions[7]"), "{err}");

        let mut unknown = chunk.clone();
        unknown.joint_names[3] = "tail".into();
        assert_eq!(field(&unknown), "joint_names[3]");

        let mut twice = chunk.clone();
        twice.joint_names[4] = twice.joint_names[0].clone();
        assert_eq!(field(&twice), "joint_names[4]");

        let mut few = chunk.clone();
        few.joint_names.pop();
        assert_eq!(field(&few), "joint_names");

        let mut fast = chunk.clone();
        fast.fps = 30.0;
        assert_eq!(field(&fast), "fps");
    }

    #[test]
    fn frame_time_is_frame_over_fps() {
        assert_eq!(frame_time(0, 20.0), Time { sec: 0, nanosec: 0 });
        assert_eq!(
            frame_time(41, 20.0),
            Time {
                sec: 2,
                nanosec: 50_000_000
            }
        );
    }
}
