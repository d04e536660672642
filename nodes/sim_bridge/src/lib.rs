//! The `sim_bridge` node's library: a rapier world built from a [`bibo_core::scene::Scene`]
//! with a physics humanoid on the 22-joint HumanML3D skeleton that tracks reference motion.
//!
//! Usage: [`World::from_scene`] builds the world, then [`World::step_frame`] advances one
//! 20 fps reference frame (six 120 Hz physics steps) and returns a [`Feedback`]. Stepping is
//! lockstep and deterministic: the world only advances when given a reference frame.
//!
//! **The tracking controller is a PD tracker with a root assist, not a learned policy.**
//! Reference joint positions are retargeted to link rotations ([`retarget`]), each spherical
//! joint follows its target with an implicit-spring PD, and a virtual spring on the pelvis
//! (the root assist) pulls it to the reference root position and orientation to keep balance.
//! See `docs/simulator.md` for the details and measured figures.
//!
//! The ROS 2 node is [`node::run`] (`bibo node sim_bridge`, or the `sim_bridge` binary): it
//! feeds numbered reference frames through a [`bridge::Bridge`] and maps the results to
//! `bibo_msgs` with [`convert`] and [`markers`].

#![warn(missing_docs)]

pub mod body;
pub mod bridge;
pub mod config;
pub mod convert;
pub mod error;
pub mod evaluation;
pub mod feedback;
pub mod grasp;
mod humanoid;
pub mod markers;
pub mod node;
pub mod poses;
pub mod retarget;
mod scene_build;
pub mod start_pose;
pub mod testing;
mod world;

pub use config::{Gains, SimConfig, StartPose};
pub use error::SimError;
pub use feedback::{BodyPose, Contact, Feedback, ObjectPose};
pub use retarget::JointPositions;
pub use scene_build::validate_scene;
pub use start_pose::sample_start_pose;
pub use world::World;
