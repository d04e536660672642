//! Reference poses the simulator itself needs: the standing pose it spawns the humanoid in.

use bibo_core::skeleton::{Joint, NUM_JOINTS};
use rapier3d::math::{Rot3, Vec3};

use crate::body::{rest_position, standing_pelvis_height};
use crate::retarget::JointPositions;

/// How far the arms hang down from the T-pose when standing, radians.
const ARM_DROP: f32 = 1.35;

/// The standing pose (arms hanging) on the simulator's skeleton, pelvis above `position`,
/// facing `yaw` (0 faces world +X), feet on the floor.
pub fn standing_frame(position: [f32; 2], yaw: f32) -> JointPositions {
    let mut local: [Vec3; NUM_JOINTS] = Joint::ALL.map(|j| Vec3::from_array(rest_position(j)));
    for (shoulder, sign) in [(Joint::LeftShoulder, -1.0), (Joint::RightShoulder, 1.0)] {
        let pivot = local[shoulder as usize];
        // Rotating about +X swings the left arm (+Y) down with a negative angle.
        let drop = Rot3::from_rotation_x(sign * ARM_DROP);
        for j in arm_below(shoulder) {
            local[j as usize] = pivot + drop * (local[j as usize] - pivot);
        }
    }
    let turn = Rot3::from_rotation_z(yaw);
    let base = Vec3::new(position[0], position[1], standing_pelvis_height());
    local.map(|p| (base + turn * p).to_array())
}

fn arm_below(shoulder: Joint) -> [Joint; 2] {
    match shoulder {
        Joint::LeftShoulder => [Joint::LeftElbow, Joint::LeftWrist],
        _ => [Joint::RightElbow, Joint::RightWrist],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standing_frame_puts_the_soles_on_the_floor_and_the_hands_low() {
        let f = standing_frame([1.0, -2.0], 0.5);
        let ankle = f[Joint::LeftAnkle as usize][2];
        assert!((ankle - crate::body::ANKLE_HEIGHT).abs() < 1e-5);
        assert!(f[Joint::LeftWrist as usize][2] < f[Joint::Pelvis as usize][2]);
        assert!(f[Joint::RightWrist as usize][2] < f[Joint::Pelvis as usize][2]);
        // Left stays on the left (+Y of the facing direction).
        let left = Vec3::from_array(f[Joint::LeftWrist as usize])
            - Vec3::from_array(f[Joint::RightWrist as usize]);
        let side = Rot3::from_rotation_z(0.5) * Vec3::Y;
        assert!(left.dot(side) > 0.2);
    }
}
