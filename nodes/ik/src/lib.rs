//! The IK node (paper D.5): generated motion's arms are refined towards the planner's
//! wrist targets with a FABRIK variant on the shoulder–elbow–wrist chain, blended in and
//! out smoothly, before the simulator tracks the motion.
//!
//! - [`fabrik`]: the solver on one chain.
//! - [`approach`]: the speed limit on a hand's way to its target.
//! - [`refine`]: applying it to a motion chunk's frames, arm by arm, with blending.
//! - [`reach`]: bending and crouching a standing body towards a target below its reach.
//! - [`root`]: moving a chunk on the floor so the pelvis ends on its target (sitting,
//!   lying down).
//! - [`lie`]: carrying a seated body to lying on its back towards a head target (a bed).
//! - [`swivel`]: turning a body that sat down from beside a seat to face its front.
//! - [`node`]: the ROS 2 wiring, `/motion/raw` → `/motion/reference`.

pub mod approach;
pub mod fabrik;
pub mod lie;
pub mod node;
pub mod reach;
pub mod refine;
pub mod root;
pub mod swivel;

pub use approach::HandSpeed;
pub use fabrik::{solve, ArmChain, FabrikParams, Solution};
pub use refine::{Arm, RefineError, RefineParams, Refiner};

/// The pelvis height of the executor's standing motion, metres (0.92–0.94 in `/motion/raw`).
pub(crate) const STANDING_PELVIS_HEIGHT: f32 = 0.93;

/// Joint `j` of one frame of a chunk (22 joints, xyz each, flat).
pub(crate) fn joint(frame: &[f32], j: usize) -> [f32; 3] {
    [frame[j * 3], frame[j * 3 + 1], frame[j * 3 + 2]]
}
