//! `/markers` for RViz and Foxglove: the scene as boxes (every object part and wall) and the
//! executed humanoid as a line-list skeleton.

use bibo_core::scene::Scene;
use bibo_core::skeleton::PARENTS;
use bibo_msgs::builtin_interfaces::Time;
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::std_msgs::{ColorRGBA, Header};
use bibo_msgs::visualization_msgs::{Marker, MarkerArray};

use crate::retarget::JointPositions;

/// Marker namespace of the scene boxes.
pub const SCENE_NS: &str = "scene";
/// Marker namespace of the humanoid skeleton.
pub const HUMANOID_NS: &str = "humanoid";

const STATIC_COLOR: ColorRGBA = ColorRGBA {
    r: 0.6,
    g: 0.5,
    b: 0.4,
    a: 0.9,
};
const DYNAMIC_COLOR: ColorRGBA = ColorRGBA {
    r: 0.2,
    g: 0.6,
    b: 0.9,
    a: 1.0,
};
const WALL_COLOR: ColorRGBA = ColorRGBA {
    r: 0.8,
    g: 0.8,
    b: 0.8,
    a: 0.3,
};
const SKELETON_COLOR: ColorRGBA = ColorRGBA {
    r: 1.0,
    g: 0.3,
    b: 0.2,
    a: 1.0,
};

fn cube(
    id: i32,
    stamp: &Time,
    center: [f32; 3],
    yaw: f32,
    size: [f32; 3],
    color: &ColorRGBA,
) -> Marker {
    Marker {
        header: Header::world(stamp.clone()),
        ns: SCENE_NS.into(),
        id,
        type_: Marker::CUBE,
        action: Marker::ADD,
        pose: Pose {
            position: Point::from_f32(center),
            orientation: Quaternion::from_yaw(yaw as f64),
        },
        scale: Vector3::from_f32(size),
        color: color.clone(),
        ..Marker::default()
    }
}

/// One cube per object part (an object without parts: its bounding box) and per wall, at
/// their static placements. Dynamic objects are drawn where the scene file puts them.
pub fn scene_markers(scene: &Scene, stamp: Time) -> MarkerArray {
    let mut markers = Vec::new();
    for o in &scene.objects {
        let color = if o.dynamic {
            &DYNAMIC_COLOR
        } else {
            &STATIC_COLOR
        };
        let whole = [bibo_core::scene::BoxPart {
            name: o.name.clone(),
            center: [0.0, 0.0, o.size[2] / 2.0],
            size: o.size,
        }];
        let parts = if o.parts.is_empty() {
            &whole[..]
        } else {
            &o.parts[..]
        };
        for p in parts {
            let id = markers.len() as i32;
            let center = o.placement.to_world(p.center);
            markers.push(cube(id, &stamp, center, o.placement.yaw, p.size, color));
        }
    }
    for w in bibo_scene::floor::wall_boxes(&scene.floor, scene.wall_height) {
        let id = markers.len() as i32;
        markers.push(cube(id, &stamp, w.center, w.yaw, w.size, &WALL_COLOR));
    }
    MarkerArray { markers }
}

/// The 21 bones of the executed pose as one LINE_LIST marker (parent → child pairs).
pub fn skeleton_marker(joints: &JointPositions, stamp: Time) -> MarkerArray {
    let points = PARENTS
        .iter()
        .enumerate()
        .filter_map(|(j, parent)| parent.map(|p| (p, j)))
        .flat_map(|(p, j)| [Point::from_f32(joints[p]), Point::from_f32(joints[j])])
        .collect();
    MarkerArray {
        markers: vec![Marker {
            header: Header::world(stamp),
            ns: HUMANOID_NS.into(),
            id: 0,
            type_: Marker::LINE_LIST,
            action: Marker::ADD,
            pose: Pose {
                orientation: Quaternion::IDENTITY,
                ..Pose::default()
            },
            // LINE_LIST uses scale.x as the line width.
            scale: Vector3 {
                x: 0.03,
                ..Vector3::default()
            },
            color: SKELETON_COLOR,
            points,
            ..Marker::default()
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::poses::standing_frame;
    use crate::testing::{box_object, empty_room};

    #[test]
    fn the_skeleton_has_one_segment_per_bone_ending_at_each_child() {
        let joints = standing_frame([1.0, 0.0], 0.0);
        let m = &skeleton_marker(&joints, Time::default()).markers[0];
        assert_eq!(m.type_, Marker::LINE_LIST);
        assert_eq!(m.points.len(), 2 * 21);
        // The first bone is pelvis → left hip.
        assert_eq!(m.points[0].to_f32(), joints[0]);
        assert_eq!(m.points[1].to_f32(), joints[1]);
    }

    #[test]
    fn scene_markers_hold_a_cube_per_part_and_per_wall_at_the_placement() {
        let mut scene = empty_room(4.0, 3.0);
        scene.objects.push(box_object(
            1,
            "box1",
            [1.0, 0.5, 0.0],
            0.0,
            [0.4, 0.4, 0.2],
            true,
        ));
        let markers = scene_markers(&scene, Time::default()).markers;
        let parts = scene.objects[0].parts.len().max(1);
        assert_eq!(markers.len(), parts + 4);
        let c = markers[0].pose.position.to_f32();
        let expected = [1.0, 0.5, 0.1];
        assert!(
            c.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-6),
            "{c:?}"
        );
        assert!(markers.iter().all(|m| m.type_ == Marker::CUBE));
        let ids: Vec<i32> = markers.iter().map(|m| m.id).collect();
        assert_eq!(ids, (0..markers.len() as i32).collect::<Vec<_>>());
    }
}
