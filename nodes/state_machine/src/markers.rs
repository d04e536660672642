//! `/markers` from the state machine for RViz and Foxglove: the planned path as a line strip
//! and the targets of the current executor command (stand location, key-joint targets) as
//! spheres. The simulator draws the scene and the humanoid on the same topic.

use bibo_msgs::builtin_interfaces::Time;
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::std_msgs::{ColorRGBA, Header};
use bibo_msgs::visualization_msgs::{Marker, MarkerArray};
use bibo_msgs::ExecutorCommand;

/// Marker namespace of the path.
pub const PATH_NS: &str = "path";
/// Marker namespace of the targets.
pub const TARGETS_NS: &str = "targets";

/// Height at which the path is drawn above the floor, m.
const PATH_HEIGHT: f32 = 0.02;

fn marker(ns: &str, type_: i32, stamp: &Time, scale: f32, color: ColorRGBA) -> Marker {
    Marker {
        header: Header::world(stamp.clone()),
        ns: ns.into(),
        id: 0,
        type_,
        action: Marker::ADD,
        pose: Pose {
            orientation: Quaternion::IDENTITY,
            ..Pose::default()
        },
        scale: Vector3::from_f32([scale, scale, scale]),
        color,
        ..Marker::default()
    }
}

/// The path (empty when there is none) and the command's targets, one marker each; an empty
/// marker replaces the last one, so a finished path disappears from the view.
pub fn plan_markers(
    path: Option<&[[f32; 2]]>,
    command: &ExecutorCommand,
    stamp: Time,
) -> MarkerArray {
    let mut line = marker(
        PATH_NS,
        Marker::LINE_STRIP,
        &stamp,
        0.04,
        ColorRGBA {
            r: 0.1,
            g: 0.8,
            b: 0.2,
            a: 1.0,
        },
    );
    line.points = path
        .unwrap_or_default()
        .iter()
        .map(|w| Point::from_f32([w[0], w[1], PATH_HEIGHT]))
        .collect();
    let mut targets = marker(
        TARGETS_NS,
        Marker::SPHERE_LIST,
        &stamp,
        0.1,
        ColorRGBA {
            r: 0.9,
            g: 0.2,
            b: 0.9,
            a: 1.0,
        },
    );
    if command.has_location {
        let l = command.location.to_f32();
        targets
            .points
            .push(Point::from_f32([l[0], l[1], PATH_HEIGHT]));
    }
    targets
        .points
        .extend(command.joint_targets.iter().map(|t| t.position.clone()));
    MarkerArray {
        markers: vec![line, targets],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_msgs::JointTarget;

    #[test]
    fn the_path_and_every_target_are_drawn() {
        let command = ExecutorCommand {
            has_location: true,
            location: Point::from_f32([2.0, 1.0, 0.0]),
            joint_targets: vec![JointTarget {
                joint: 20,
                position: Point::from_f32([2.2, 1.1, 0.9]),
                ..Default::default()
            }],
            ..Default::default()
        };
        let path = [[0.0, 0.0], [1.0, 0.5], [2.0, 1.0]];
        let m = plan_markers(Some(&path), &command, Time::default()).markers;
        assert_eq!(m[0].ns, PATH_NS);
        assert_eq!(m[0].type_, Marker::LINE_STRIP);
        assert_eq!(m[0].points.len(), 3);
        assert_eq!(m[0].points[1].to_f32(), [1.0, 0.5, PATH_HEIGHT]);
        assert_eq!(m[1].type_, Marker::SPHERE_LIST);
        assert_eq!(m[1].points.len(), 2);
        assert_eq!(m[1].points[1].to_f32(), [2.2, 1.1, 0.9]);
        let none = plan_markers(None, &ExecutorCommand::default(), Time::default()).markers;
        assert!(none[0].points.is_empty() && none[1].points.is_empty());
    }
}
