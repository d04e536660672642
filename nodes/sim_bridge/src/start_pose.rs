//! Where the agent starts: a walkable floor point from `bibo_scene`'s walk map (the one
//! sampler of the project) plus a facing, reproducibly from a seed.

use bibo_core::rng::Rng;
use bibo_core::scene::Scene;

use crate::config::StartPose;
use crate::error::SimError;

/// Samples a start pose from `seed`: a point of the largest walkable floor region at least
/// `padding` metres from the walls and every object's footprint (`bibo_scene::sample_start`),
/// with a uniformly random facing.
pub fn sample_start_pose(scene: &Scene, seed: u64, padding: f32) -> Result<StartPose, SimError> {
    crate::scene_build::validate_scene(scene)?;
    let position = bibo_scene::sample_start(scene, padding, seed).ok_or_else(|| {
        SimError::NoFreeStartPose {
            scene: scene.name.clone(),
            padding,
        }
    })?;
    // A stream of its own, so the facing does not repeat the position's draw.
    let yaw = Rng::derive(seed, 1).range(-std::f32::consts::PI, std::f32::consts::PI);
    Ok(StartPose { position, yaw })
}
