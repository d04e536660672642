//! The `ik` node: `/motion/raw` (executor) → IK refinement → `/motion/reference` (simulator).

use crate::approach::HandSpeed;
use crate::fabrik::FabrikParams;
use crate::reach::ReachLimits;
use crate::refine::{RefineParams, Refiner};
use bibo_msgs::{topics, MotionChunk};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use serde::Deserialize;
use std::time::Duration;

/// The node's parameters (`config/ik.yaml`).
#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct IkParams {
    /// false: chunks pass through unrefined (the paper's "w/o IK" ablation).
    enabled: bool,
    max_iterations: usize,
    tolerance: f32,
    hand_offset: f32,
    blend_frames: u32,
    pelvis_max_shift: f32,
    pelvis_max_rise: f32,
    max_bend_deg: f32,
    max_crouch: f32,
    lie_frames: u32,
    swivel_frames: u32,
    hand_speed: f32,
    hand_contact_speed: f32,
    hand_contact_distance: f32,
    force_targets_hand: bool,
}

impl Default for IkParams {
    fn default() -> Self {
        let f = FabrikParams::default();
        IkParams {
            enabled: true,
            max_iterations: f.max_iterations,
            tolerance: f.tolerance,
            hand_offset: f.hand_offset,
            blend_frames: RefineParams::default().blend_frames,
            pelvis_max_shift: RefineParams::default().pelvis_max_shift,
            pelvis_max_rise: RefineParams::default().pelvis_max_rise,
            max_bend_deg: RefineParams::default().reach.max_bend.to_degrees(),
            max_crouch: RefineParams::default().reach.max_crouch,
            lie_frames: RefineParams::default().lie_frames,
            swivel_frames: RefineParams::default().swivel_frames,
            hand_speed: RefineParams::default().hand_speed.max,
            hand_contact_speed: RefineParams::default().hand_speed.contact,
            hand_contact_distance: RefineParams::default().hand_speed.contact_distance,
            force_targets_hand: RefineParams::default().force_targets_hand,
        }
    }
}

/// Refines every incoming chunk and republishes it; a malformed chunk is logged and dropped.
pub fn run(mut node: BiboNode) -> anyhow::Result<()> {
    let p: IkParams = node.params()?;
    for (name, value) in [
        ("pelvis_max_shift", p.pelvis_max_shift),
        ("pelvis_max_rise", p.pelvis_max_rise),
        ("max_crouch", p.max_crouch),
        ("hand_contact_distance", p.hand_contact_distance),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            anyhow::bail!("parameter {name}: {value} is not a distance in metres (finite, >= 0)");
        }
    }
    for (name, value) in [
        ("hand_speed", p.hand_speed),
        ("hand_contact_speed", p.hand_contact_speed),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            anyhow::bail!(
                "parameter {name}: {value} is not a speed in m/s (finite, >= 0; 0: no limit)"
            );
        }
    }
    // 0 is no limit: a speed of 0 would hold the hand where IK took it over.
    let speed = |v: f32| if v > 0.0 { v } else { f32::INFINITY };
    if !(0.0..=90.0).contains(&p.max_bend_deg) {
        anyhow::bail!(
            "parameter max_bend_deg: {} is not an angle from 0 to 90 degrees",
            p.max_bend_deg
        );
    }
    let mut refiner = Refiner::new(RefineParams {
        fabrik: FabrikParams {
            max_iterations: p.max_iterations,
            tolerance: p.tolerance,
            hand_offset: p.hand_offset,
        },
        blend_frames: p.blend_frames,
        pelvis_max_shift: p.pelvis_max_shift,
        pelvis_max_rise: p.pelvis_max_rise,
        reach: ReachLimits {
            max_bend: p.max_bend_deg.to_radians(),
            max_crouch: p.max_crouch,
        },
        lie_frames: p.lie_frames,
        swivel_frames: p.swivel_frames,
        hand_speed: HandSpeed {
            max: speed(p.hand_speed),
            contact: speed(p.hand_contact_speed),
            contact_distance: p.hand_contact_distance,
        },
        force_targets_hand: p.force_targets_hand,
    });
    let mut raw = node.subscription::<MotionChunk>(&topics::MOTION_RAW)?;
    let reference = node.publisher::<MotionChunk>(&topics::MOTION_REFERENCE)?;
    let mut waits = WaitSet::new()?;
    waits.add(&mut raw)?;
    tracing::info!(
        "{} ready: {} -> {}{}",
        node.fqn(),
        topics::MOTION_RAW.name,
        topics::MOTION_REFERENCE.name,
        if p.enabled {
            ""
        } else {
            " (disabled: chunks pass through unrefined)"
        }
    );
    while !node.shutdown().requested() {
        waits.wait(Duration::from_millis(100))?;
        while let Some((chunk, _)) = raw.take().map_err(|e| anyhow::anyhow!("{e:?}"))? {
            let refined = if p.enabled {
                refiner.refine(&chunk)
            } else {
                Ok(chunk.clone())
            };
            match refined {
                Ok(refined) => reference.publish(refined).map_err(|e| {
                    anyhow::anyhow!("publishing {}: {e:?}", topics::MOTION_REFERENCE.name)
                })?,
                Err(e) => tracing::error!(
                    "dropping chunk at frame {} on {}: {e}",
                    chunk.start_frame,
                    topics::MOTION_RAW.name
                ),
            }
        }
    }
    Ok(())
}
