//! The `sim_bridge` ROS 2 node: loads a scene directory, publishes `/scene`, executes the
//! reference frames of `/motion/reference` and publishes `/feedback`, `/sim/root_assist`,
//! `/clock` and `/markers`. The stepping itself lives in [`crate::bridge`]; this is the wiring.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use bibo_core::scene::Scene;
use bibo_msgs::rosgraph_msgs::Clock;
use bibo_msgs::std_msgs::String as StringMsg;
use bibo_msgs::visualization_msgs::MarkerArray;
use bibo_msgs::{topics, MotionChunk, RootAssist, RosMessage, SceneDescription, SimFeedback};
use bibo_runtime::pacing::{FrameGate, LateReaders};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use ros2_client::{Publisher, Subscription};
use serde::Deserialize;

use crate::bridge::Bridge;
use crate::convert::{frame_time, root_assist, scene_description, sim_feedback};
use crate::feedback::Feedback;
use crate::markers::{scene_markers, skeleton_marker};
use crate::{sample_start_pose, SimConfig};

/// How simulated time advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Only as far as reference frames have arrived: deterministic, faster than real time.
    Lockstep,
    /// 20 frames per wall-clock second, holding the last reference pose when none is queued.
    Realtime,
}

/// The node's parameters (`config/sim_bridge.yaml`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimBridgeParams {
    /// The scene directory to load (holding `scene.json` and its URDFs).
    pub scene_dir: String,
    /// Seed of the start pose on the walkable floor.
    pub start_seed: u64,
    /// Clearance of the start point from walls and objects, metres.
    pub start_padding: f32,
    /// `lockstep` or `realtime`.
    pub mode: Mode,
    /// Physics substeps per 20 fps frame.
    pub substeps: usize,
    /// Solver iterations per substep.
    pub solver_iterations: usize,
    /// Friction coefficient of every collider.
    pub friction: f32,
    /// Density of dynamic objects, kg/m³.
    pub dynamic_density: f32,
    /// Two-hand grasp constraint on (see `SimConfig::grasp`).
    pub grasp: bool,
    /// Scale of the root assist's gains: 1 as tuned, 0 off.
    pub root_assist: f32,
    /// The most the root assist may push sideways or down, body weights
    /// (`SimConfig::root_assist_push_limit`; 0.5 by default; `.inf` in YAML: no limit).
    pub root_assist_push_limit: f32,
    /// Fall flag: pelvis this far below the reference's, metres.
    pub fall_height_drop: f32,
    /// Fall flag: torso tilted this much more than the reference's, radians.
    pub fall_extra_tilt: f32,
    /// Lockstep: seconds to wait for the executor's answer to a frame before stepping on.
    pub answer_timeout: f64,
}

/// Body weights the node's root assist may push the pelvis sideways or down by default.
const DEFAULT_PUSH_LIMIT: f32 = 0.5;

impl Default for SimBridgeParams {
    fn default() -> Self {
        let sim = SimConfig::default();
        SimBridgeParams {
            scene_dir: String::new(),
            start_seed: 0,
            start_padding: 0.3,
            mode: Mode::Lockstep,
            substeps: sim.substeps,
            solver_iterations: sim.solver_iterations,
            friction: sim.friction,
            dynamic_density: sim.dynamic_density,
            grasp: sim.grasp,
            root_assist: 1.0,
            // The graph's default since chairs are sat on from beside (docs/results.md,
            // "Chairs from beside and the push limit on"); the library's `SimConfig` keeps
            // no limit for the scripted-motion tests.
            root_assist_push_limit: DEFAULT_PUSH_LIMIT,
            fall_height_drop: sim.fall_height_drop,
            fall_extra_tilt: sim.fall_extra_tilt,
            answer_timeout: 5.0,
        }
    }
}

impl SimBridgeParams {
    /// Loads the scene, samples the start pose and builds the world with frame 0 executed.
    pub fn build(&self) -> anyhow::Result<(Scene, Bridge)> {
        if !(self.answer_timeout.is_finite() && (0.0..=86_400.0).contains(&self.answer_timeout)) {
            anyhow::bail!(
                "parameter answer_timeout: {} is not a number of seconds in [0, 86400]",
                self.answer_timeout
            );
        }
        if self.scene_dir.is_empty() {
            anyhow::bail!(
                "parameter scene_dir is not set (e.g. -p scene_dir:=scenes/livingroom_0000)"
            );
        }
        let dir = PathBuf::from(&self.scene_dir);
        // The error names the file; its Display already holds the cause.
        let scene = bibo_scene::load_scene(&dir)
            .map_err(|e| anyhow::anyhow!("parameter scene_dir: {e}"))?;
        let start = sample_start_pose(&scene, self.start_seed, self.start_padding)?;
        if !(self.root_assist.is_finite() && self.root_assist >= 0.0) {
            anyhow::bail!(
                "parameter root_assist: {} is not a non-negative scale (1: as tuned, 0: off)",
                self.root_assist
            );
        }
        let tuned = SimConfig::default();
        let config = SimConfig {
            root_linear_assist: tuned.root_linear_assist.scaled(self.root_assist),
            root_angular_assist: tuned.root_angular_assist.scaled(self.root_assist),
            root_assist_push_limit: self.root_assist_push_limit,
            substeps: self.substeps,
            solver_iterations: self.solver_iterations,
            friction: self.friction,
            dynamic_density: self.dynamic_density,
            grasp: self.grasp,
            fall_height_drop: self.fall_height_drop,
            fall_extra_tilt: self.fall_extra_tilt,
            start,
            ..tuned
        };
        let bridge = Bridge::new(&scene, &config)?;
        Ok((scene, bridge))
    }
}

/// How often the scene boxes are re-sent on `/markers` (best effort, so a viewer that joins
/// late or drops one gets them again).
const SCENE_MARKER_PERIOD: Duration = Duration::from_secs(1);

/// The node's publishers.
struct Outputs {
    scene: Publisher<SceneDescription>,
    feedback: Publisher<SimFeedback>,
    root_assist: Publisher<RootAssist>,
    clock: Publisher<Clock>,
    markers: Publisher<MarkerArray>,
    status_text: Publisher<StringMsg>,
}

fn publish<T: RosMessage>(p: &Publisher<T>, msg: T) -> anyhow::Result<()> {
    p.publish(msg)
        .map_err(|e| anyhow::anyhow!("publishing {}: {e:?}", T::type_name()))
}

impl Outputs {
    fn new(node: &mut BiboNode) -> anyhow::Result<Outputs> {
        Ok(Outputs {
            scene: node.publisher(&topics::SCENE)?,
            feedback: node.publisher(&topics::FEEDBACK)?,
            root_assist: node.publisher(&topics::ROOT_ASSIST)?,
            clock: node.publisher(&topics::CLOCK)?,
            markers: node.publisher(&topics::MARKERS)?,
            status_text: node.publisher(&topics::STATUS_TEXT)?,
        })
    }

    /// Publishes one executed frame: the root assist, feedback, the clock at the frame's
    /// time, the skeleton. The assist goes first, so a reader of a frame's feedback has it.
    fn frame(&self, fb: &Feedback, fps: f32) -> anyhow::Result<()> {
        let stamp = frame_time(fb.frame, fps);
        publish(&self.root_assist, root_assist(fb, stamp.clone()))?;
        publish(&self.feedback, sim_feedback(fb, stamp.clone()))?;
        publish(
            &self.clock,
            Clock {
                clock: stamp.clone(),
            },
        )?;
        publish(&self.markers, skeleton_marker(&fb.joints, stamp))
    }
}

/// Queues every chunk waiting on `/motion/reference`, logging the ones refused (and saying
/// so on `/status_text`, which `bibo run` shows), and notes the executor's answers. A sample
/// that does not even decode is logged and skipped too, so a broken publisher cannot stop
/// the simulator.
fn take_chunks(
    motion: &Subscription<MotionChunk>,
    bridge: &mut Bridge,
    gate: &mut FrameGate,
    status_text: &Publisher<StringMsg>,
) {
    loop {
        let chunk = match motion.take() {
            Ok(Some((chunk, _))) => chunk,
            Ok(None) => return,
            Err(e) => {
                tracing::error!("unreadable {} sample: {e:?}", topics::MOTION_REFERENCE.name);
                return;
            }
        };
        if let Some(frame) = chunk.answered_frame() {
            gate.report(frame as u64);
            continue;
        }
        match bridge.accept(&chunk) {
            Ok(a) => tracing::debug!(
                "chunk of command {} from frame {}: {} queued, {} stale, {} replaced",
                chunk.command_id,
                chunk.start_frame,
                a.queued,
                a.stale,
                a.replaced
            ),
            Err(e) => {
                let data = format!(
                    "sim_bridge: rejected {} chunk (command {}, start_frame {}): {e}",
                    topics::MOTION_REFERENCE.name,
                    chunk.command_id,
                    chunk.start_frame
                );
                tracing::error!("{}", &data["sim_bridge: ".len()..]);
                // Best effort: the log has it in any case.
                let _ = status_text.publish(StringMsg { data });
            }
        }
    }
}

/// Runs the node until shutdown.
pub fn run(mut node: BiboNode) -> anyhow::Result<()> {
    let params: SimBridgeParams = node.params()?;
    let (scene, mut bridge) = params.build()?;
    let fps = bridge.config().motion_fps;
    let out = Outputs::new(&mut node)?;
    let mut motion = node.subscription::<MotionChunk>(&topics::MOTION_REFERENCE)?;
    let mut waits = WaitSet::new()?;
    waits.add(&mut motion)?;

    publish(&out.scene, scene_description(&scene, frame_time(0, fps)))?;
    out.frame(bridge.initial_feedback(), fps)?;
    tracing::info!(
        "{} ready: scene {} ({} objects), {:?} mode, start at {:?}",
        node.fqn(),
        scene.name,
        scene.objects.len(),
        params.mode,
        bridge.config().start
    );

    let frame_period = Duration::from_secs_f64(1.0 / fps as f64);
    let mut next_tick = Instant::now() + frame_period;
    let mut next_scene_markers = Instant::now();
    let mut latest = bridge.initial_feedback().clone();
    let mut feedback_readers = LateReaders::default();
    let mut gate = FrameGate::new(
        "the executor",
        Duration::from_secs_f64(params.answer_timeout),
    );
    while !node.shutdown().requested() {
        let timeout = match params.mode {
            Mode::Lockstep => Duration::from_millis(100),
            Mode::Realtime => next_tick.saturating_duration_since(Instant::now()),
        };
        waits.wait(timeout.min(Duration::from_millis(100)))?;
        take_chunks(&motion, &mut bridge, &mut gate, &out.status_text);
        match params.mode {
            Mode::Lockstep => {
                while bridge.pending() > 0 && gate.may_go(bridge.next_frame() - 1, Instant::now()) {
                    let Some(fb) = bridge.step_queued() else {
                        break;
                    };
                    latest = fb?;
                    out.frame(&latest, fps)?;
                    // The answer to this frame may be on its way already.
                    take_chunks(&motion, &mut bridge, &mut gate, &out.status_text);
                }
            }
            Mode::Realtime => {
                let now = Instant::now();
                if now >= next_tick {
                    out.frame(&bridge.step_or_hold()?, fps)?;
                    // Keep the 20 fps grid; after a stall, start again from now.
                    next_tick += frame_period;
                    if next_tick < now {
                        next_tick = now + frame_period;
                    }
                }
            }
        }
        // A new /feedback reader (an executor started late, or restarted mid-run) would
        // wait forever for the frame lockstep is holding: it gets that frame again.
        if feedback_readers.joined(&out.feedback, &node) && params.mode == Mode::Lockstep {
            out.frame(&latest, fps)?;
        }
        if Instant::now() >= next_scene_markers {
            let stamp = frame_time(bridge.next_frame() - 1, fps);
            publish(&out.markers, scene_markers(&scene, stamp))?;
            next_scene_markers += SCENE_MARKER_PERIOD;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_params_file_matches_the_defaults() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/sim_bridge.yaml");
        let text = std::fs::read_to_string(path).unwrap();
        let file: serde_yaml::Value = serde_yaml::from_str(&text).unwrap();
        let section = file["sim_bridge"]["ros__parameters"].clone();
        let params: SimBridgeParams = serde_yaml::from_value(section).unwrap();
        assert_eq!(params, SimBridgeParams::default());
    }

    #[test]
    fn a_missing_or_unset_scene_dir_is_an_error_naming_the_parameter() {
        let unset = SimBridgeParams::default()
            .build()
            .err()
            .unwrap()
            .to_string();
        assert!(unset.contains("scene_dir is not set"), "{unset}");
        let missing = SimBridgeParams {
            scene_dir: "/no/such/scene".into(),
            ..SimBridgeParams::default()
        };
        let err = format!("{:#}", missing.build().err().unwrap());
        assert!(
            err.starts_with("parameter scene_dir: /no/such/scene/scene.json"),
            "{err}"
        );
    }

    #[test]
    fn a_negative_or_endless_answer_timeout_is_an_error_naming_it() {
        for bad in [-1.0, f64::NAN, 1e30] {
            let p = SimBridgeParams {
                answer_timeout: bad,
                ..SimBridgeParams::default()
            };
            let err = p.build().err().unwrap().to_string();
            assert!(err.starts_with("parameter answer_timeout"), "{err}");
        }
    }

    #[test]
    fn mode_is_lockstep_or_realtime() {
        let mode: Mode = serde_yaml::from_str("realtime").unwrap();
        assert_eq!(mode, Mode::Realtime);
        assert!(serde_yaml::from_str::<Mode>("fast").is_err());
    }
}
