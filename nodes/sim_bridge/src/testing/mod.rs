//! Scripted scenes and kinematic reference motion for tests, benchmarks and demos. These are
//! hand-built references made by code, not generated motion.

mod motion;
mod scenes;

pub use motion::{
    bend_over, blend, hand_center_for_tip, lie_down, reach, sit_down, stand, transition, turn,
    two_bone_ik, walk, Side,
};
pub use scenes::{box_object, cluttered_room, empty_room, sofa};
