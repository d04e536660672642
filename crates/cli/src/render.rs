//! `bibo render`: the VLM's labelled views of a scene as PNG files, and episode videos from
//! recorded bags, on top of `bibo_render`.

use crate::bag::{BagReader, RecordedMessage};
use anyhow::{bail, Context as _};
use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_core::skeleton::{JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::cdr::decode;
use bibo_msgs::std_msgs::String as StringMsg;
use bibo_msgs::topics::{AGENT_STATUS, EXECUTOR_COMMAND, FEEDBACK, MARKERS, SCENE, STATUS_TEXT};
use bibo_msgs::visualization_msgs::{Marker, MarkerArray};
use bibo_msgs::{AgentStatus, ExecutorCommand, SceneDescription, SimFeedback};
use bibo_render::episode::{
    stride_for, write_gif, write_png_frames, EpisodeFrame, EpisodeLayout, EpisodeOptions,
    EpisodeRenderer, Skeleton,
};
use clap::{Subcommand, ValueEnum};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The `bibo render` subcommands.
#[derive(Debug, Subcommand)]
pub enum RenderCommand {
    /// Draw an episode from a recorded bag (/scene, /feedback, /markers, /executor_command,
    /// /status_text) as an animated GIF, or PNG frames when OUT is not a .gif file.
    Episode {
        /// The rosbag2 directory.
        #[arg(long)]
        bag: PathBuf,
        /// Output: FILE.gif, or a directory for frame_00000.png, ...
        #[arg(long)]
        out: PathBuf,
        /// The scene directory (scene.json), when the bag has no /scene message.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Which pictures each frame holds.
        #[arg(long, value_enum, default_value_t = Layout::Both)]
        layout: Layout,
        /// Picture height, pixels.
        #[arg(long, default_value_t = 384)]
        height: u32,
        /// At most this many frames; feedback frames are skipped evenly to fit.
        #[arg(long, default_value_t = 300)]
        max_frames: usize,
    },
    /// Write the labelled views of a scene: corner views, anchor direction views,
    /// bird's-eye map and grid view of one object.
    Views {
        /// The scene directory (scene.json).
        #[arg(long)]
        scene: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// The anchor object's name (default: the largest object on the floor).
        #[arg(long)]
        anchor: Option<String>,
    },
}

/// `--layout` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Layout {
    /// The corner camera.
    Corner,
    /// The top view.
    Top,
    /// Both side by side.
    Both,
}

/// Runs a `bibo render` subcommand; returns the process exit code.
pub fn run(cmd: RenderCommand) -> anyhow::Result<i32> {
    match cmd {
        RenderCommand::Episode {
            bag,
            out,
            scene,
            layout,
            height,
            max_frames,
        } => {
            if !(64..=2048).contains(&height) {
                bail!("--height {height}: must be 64 to 2048 pixels");
            }
            let scene = scene
                .map(|dir| {
                    bibo_scene::load_scene(&dir)
                        .with_context(|| format!("loading {}", dir.display()))
                })
                .transpose()?;
            let started = Instant::now();
            let episode = episode_from_bag(&bag, scene)?;
            let layout = match layout {
                Layout::Corner => EpisodeLayout::Corner,
                Layout::Top => EpisodeLayout::Top,
                Layout::Both => EpisodeLayout::Both,
            };
            let n = write_episode(
                &episode,
                &EpisodeOptions { layout, height },
                max_frames,
                &out,
            )?;
            println!(
                "wrote {n} frames ({} feedback frames in the bag) to {} in {:.1} s",
                episode.frames.len(),
                out.display(),
                started.elapsed().as_secs_f64()
            );
            Ok(0)
        }
        RenderCommand::Views { scene, out, anchor } => {
            let scene = bibo_scene::load_scene(&scene)
                .with_context(|| format!("loading {}", scene.display()))?;
            write_views(&scene, anchor.as_deref(), &out)?;
            Ok(0)
        }
    }
}

/// An episode read from a bag: the scene and one frame per `/feedback` message.
#[derive(Debug, Clone)]
pub struct Episode {
    /// The scene the episode ran in.
    pub scene: Scene,
    /// The frames, in time order.
    pub frames: Vec<EpisodeFrame>,
    /// Time between feedback messages, seconds (from their stamps; 0.05 if unknown).
    pub frame_period: f64,
}

/// Draws `episode` and writes it to `out` (GIF for `.gif`, else PNG frames into a
/// directory); returns the number of frames written.
pub fn write_episode(
    episode: &Episode,
    opts: &EpisodeOptions,
    max_frames: usize,
    out: &Path,
) -> anyhow::Result<usize> {
    let renderer = EpisodeRenderer::new(&episode.scene, &episode.frames, opts)?;
    let stride = stride_for(episode.frames.len(), max_frames);
    let images = episode
        .frames
        .iter()
        .step_by(stride)
        .map(|f| renderer.draw(f));
    let is_gif = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    Ok(if is_gif {
        let delay_ms = (episode.frame_period * stride as f64 * 1000.0)
            .round()
            .max(10.0) as u32;
        write_gif(images, delay_ms, out)?
    } else {
        write_png_frames(images, out)?.len()
    })
}

/// Reads the episode of a bag: the scene from `/scene` (or `scene` when given), frames from
/// `/feedback`, path and targets from `/markers` and `/executor_command`, caption and
/// status from `/executor_command`, `/status_text` and `/agent_status`.
pub fn episode_from_bag(dir: &Path, scene: Option<Scene>) -> anyhow::Result<Episode> {
    let messages = BagReader::open(dir)?.messages()?;
    let mut scene = scene;
    if scene.is_none() {
        if let Some(m) = messages.iter().find(|m| m.topic == SCENE.name) {
            let desc: SceneDescription = decode_at(m)?;
            scene = Some(scene_from_description(&desc).map_err(|e| {
                anyhow::anyhow!("{}: {} at {}: {e}", dir.display(), m.topic, m.log_time)
            })?);
        }
    }
    let Some(scene) = scene else {
        bail!(
            "{}: the bag has no {} message; pass --scene DIR",
            dir.display(),
            SCENE.name
        );
    };
    let mut state = FrameState::default();
    let mut frames = Vec::new();
    let mut stamps = Vec::new();
    for m in &messages {
        match m.topic.as_str() {
            t if t == FEEDBACK.name => {
                let fb: SimFeedback = decode_at(m)?;
                let joints = skeleton(&fb).map_err(|e| {
                    anyhow::anyhow!("{}: {} at {}: {e}", dir.display(), m.topic, m.log_time)
                })?;
                let stamp = fb.header.stamp.as_nanos() as f64 / 1e9;
                stamps.push(stamp);
                frames.push(EpisodeFrame {
                    frame: fb.frame,
                    time: stamp - stamps[0],
                    joints: Some(joints),
                    object_poses: fb
                        .objects
                        .iter()
                        .map(|o| {
                            let placement = Placement {
                                position: o.pose.position.to_f32(),
                                yaw: o.pose.orientation.yaw() as f32,
                            };
                            (o.name.clone(), placement)
                        })
                        .collect(),
                    path: state.path(),
                    targets: state.targets(),
                    caption: state.caption.clone(),
                    status: state.status(fb.fallen),
                });
            }
            t if t == MARKERS.name => state.markers(decode_at::<MarkerArray>(m)?),
            t if t == EXECUTOR_COMMAND.name => {
                state.command = Some(decode_at::<ExecutorCommand>(m)?)
            }
            t if t == STATUS_TEXT.name => state.status_text = Some(decode_at::<StringMsg>(m)?.data),
            t if t == AGENT_STATUS.name => state.agent = Some(decode_at::<AgentStatus>(m)?),
            _ => {}
        }
        if let Some(c) = &state.command {
            state.caption = c.caption.clone();
        }
    }
    if frames.is_empty() {
        bail!(
            "{}: the bag has no {} messages to draw",
            dir.display(),
            FEEDBACK.name
        );
    }
    let frame_period = stamps
        .windows(2)
        .map(|w| w[1] - w[0])
        .find(|d| *d > 0.0)
        .unwrap_or(0.05);
    Ok(Episode {
        scene,
        frames,
        frame_period,
    })
}

fn decode_at<T: serde::de::DeserializeOwned>(m: &RecordedMessage) -> anyhow::Result<T> {
    decode(&m.data)
        .with_context(|| format!("{} message at {} ns: malformed CDR", m.topic, m.log_time))
}

/// What the bag said so far, carried into each frame.
#[derive(Default)]
struct FrameState {
    /// Live markers of namespaces other than the simulator's scene and humanoid.
    markers: BTreeMap<(String, i32), Marker>,
    command: Option<ExecutorCommand>,
    status_text: Option<String>,
    agent: Option<AgentStatus>,
    caption: String,
}

/// `visualization_msgs/Marker` values that `bibo_msgs` does not name: delete one marker,
/// and the points type.
const MARKER_DELETE: i32 = 2;
const MARKER_POINTS: i32 = 8;

/// Marker namespaces the simulator fills with the scene and the humanoid, drawn from the
/// scene and `/feedback` instead.
const SIM_NAMESPACES: [&str; 2] = ["scene", "humanoid"];

impl FrameState {
    fn markers(&mut self, array: MarkerArray) {
        for m in array.markers {
            if SIM_NAMESPACES.contains(&m.ns.as_str()) {
                continue;
            }
            match m.action {
                Marker::DELETEALL => self.markers.clear(),
                MARKER_DELETE => {
                    self.markers.remove(&(m.ns.clone(), m.id));
                }
                _ => {
                    self.markers.insert((m.ns.clone(), m.id), m);
                }
            }
        }
    }

    /// The latest line-strip marker's points: the planned path.
    fn path(&self) -> Vec<[f32; 2]> {
        self.markers
            .values()
            .filter(|m| m.type_ == Marker::LINE_STRIP)
            .last()
            .map(|m| {
                let o = m.pose.position.to_f32();
                m.points
                    .iter()
                    .map(|p| [p.x as f32 + o[0], p.y as f32 + o[1]])
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Sphere markers, the commanded location and the key-joint targets.
    fn targets(&self) -> Vec<[f32; 3]> {
        let mut out = Vec::new();
        for m in self.markers.values() {
            let o = m.pose.position.to_f32();
            match m.type_ {
                Marker::SPHERE => out.push(o),
                Marker::SPHERE_LIST | MARKER_POINTS => out.extend(
                    m.points
                        .iter()
                        .map(|p| [p.x as f32 + o[0], p.y as f32 + o[1], p.z as f32 + o[2]]),
                ),
                _ => {}
            }
        }
        if let Some(c) = &self.command {
            if c.has_location {
                let l = c.location.to_f32();
                out.push([l[0], l[1], 0.0]);
            }
            out.extend(c.joint_targets.iter().map(|t| t.position.to_f32()));
        }
        out
    }

    fn status(&self, fallen: bool) -> String {
        let mut s = match (&self.status_text, &self.agent) {
            (Some(t), _) => t.clone(),
            (None, Some(a)) => {
                let state = match a.state {
                    AgentStatus::STATE_IDLE => "idle",
                    AgentStatus::STATE_NAVIGATING => "navigating",
                    AgentStatus::STATE_INTERACTING => "interacting",
                    AgentStatus::STATE_FAILED => "failed",
                    _ => "unknown state",
                };
                if a.message.is_empty() {
                    state.to_string()
                } else {
                    format!("{state}: {}", a.message)
                }
            }
            (None, None) => String::new(),
        };
        if fallen {
            s = format!("FALLEN  {s}");
        }
        s
    }
}

/// The executed joints of a feedback message in HumanML3D order.
fn skeleton(fb: &SimFeedback) -> Result<Skeleton, String> {
    if fb.joint_positions.len() != fb.joint_names.len() * 3 {
        return Err(format!(
            "joint_positions has {} values for {} joint names",
            fb.joint_positions.len(),
            fb.joint_names.len()
        ));
    }
    let mut out = [[0.0f32; 3]; NUM_JOINTS];
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        let i = fb
            .joint_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| format!("joint_names lacks `{name}`"))?;
        let p = &fb.joint_positions[3 * i..3 * i + 3];
        if p.iter().any(|v| !v.is_finite()) {
            return Err(format!("joint `{name}` is not finite"));
        }
        out[j] = [p[0], p[1], p[2]];
    }
    Ok(out)
}

/// The scene of a `/scene` message.
pub fn scene_from_description(d: &SceneDescription) -> Result<Scene, String> {
    if d.floor.len() < 3 {
        return Err(format!(
            "floor has {} points, needs at least 3",
            d.floor.len()
        ));
    }
    let room_type = match d.room_type {
        SceneDescription::ROOM_LIVING_ROOM => RoomType::LivingRoom,
        SceneDescription::ROOM_BEDROOM => RoomType::Bedroom,
        other => return Err(format!("room_type {other} is not a known room")),
    };
    let objects = d
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let size = o.size.to_f32();
            if size.iter().any(|s| !s.is_finite() || *s < 0.0) {
                return Err(format!(
                    "objects[{i}] ({}): size {size:?} is not a box",
                    o.name
                ));
            }
            Ok(SceneObject {
                id: o.id,
                name: o.name.clone(),
                category: o.category.clone(),
                placement: Placement {
                    position: o.pose.position.to_f32(),
                    yaw: o.pose.orientation.yaw() as f32,
                },
                size,
                parts: o
                    .parts
                    .iter()
                    .map(|p| BoxPart {
                        name: p.name.clone(),
                        center: p.center.to_f32(),
                        size: p.size.to_f32(),
                    })
                    .collect(),
                dynamic: o.is_dynamic,
                parent: o.has_parent.then_some(o.parent_id),
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok(Scene {
        name: d.name.clone(),
        room_type,
        floor: d.floor.iter().map(|p| [p.x as f32, p.y as f32]).collect(),
        wall_height: d.wall_height,
        objects,
    })
}

/// Writes the labelled views of `scene` into `out` and prints what each label means.
pub fn write_views(scene: &Scene, anchor: Option<&str>, out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let anchor = match anchor {
        Some(name) => scene
            .object(name)
            .with_context(|| format!("scene {} has no object named `{name}`", scene.name))?,
        None => scene
            .objects
            .iter()
            .filter(|o| o.parent.is_none() && o.placement.position[2] < 1.0)
            .max_by(|a, b| (a.size[0] * a.size[1]).total_cmp(&(b.size[0] * b.size[1])))
            .context("the scene has no furniture on the floor to anchor on")?,
    };
    for (k, v) in bibo_render::multi_views(scene).iter().enumerate() {
        let path = out.join(format!("corner{}.png", k + 1));
        bibo_render::save_png(&v.image, &path)?;
        let labels: Vec<String> = v
            .labels
            .iter()
            .map(|l| format!("{}={}", l.number, name_of(scene, l.object_id)))
            .collect();
        println!("{}: {}", path.display(), labels.join(" "));
    }
    let views = bibo_render::anchor_views(scene, anchor.id)?;
    for v in &views {
        let path = out.join(format!(
            "anchor_{}.png",
            bibo_render::DIRECTION_NAMES[(v.direction - 1) as usize]
        ));
        bibo_render::save_png(&v.image, &path)?;
        let drawn: Vec<String> = v.marker_pixels.iter().map(|(l, _)| l.to_string()).collect();
        println!(
            "{}: {:.0}% of {} visible, markers {}",
            path.display(),
            100.0 * v.visible_share,
            anchor.name,
            drawn.join(",")
        );
    }
    for m in bibo_render::direction_markers(scene, anchor) {
        println!(
            "  marker {} {:<11} ({:.2}, {:.2}){}",
            m.label,
            m.name,
            m.world[0],
            m.world[1],
            if m.traversable {
                ""
            } else {
                "  not traversable"
            }
        );
    }
    let front = bibo_render::direction_markers(scene, anchor)[0];
    let distance = bibo_render::birds_eye(
        scene,
        &bibo_render::BirdsEyeOptions {
            target: Some(anchor.id),
            anchor: Some(anchor.id),
            direction: Some(1),
            ..Default::default()
        },
    )?;
    bibo_render::save_png(&distance.image, &out.join("birds_eye_distance.png"))?;
    let facing = bibo_render::birds_eye(
        scene,
        &bibo_render::BirdsEyeOptions {
            target: Some(anchor.id),
            standing: Some([front.world[0], front.world[1]]),
            ..Default::default()
        },
    )?;
    bibo_render::save_png(&facing.image, &out.join("birds_eye_facing.png"))?;
    let grid = bibo_render::grid_view(scene, anchor.id)?;
    bibo_render::save_png(&grid.image, &out.join("grid.png"))?;
    println!(
        "{}: bird's-eye maps (distance labels {}, facing arrows {}) and grid ({} of 64 cells on {})",
        out.display(),
        distance.distance_labels.len(),
        facing.facing_arrows.len(),
        grid.cells.iter().filter(|c| c.point.is_some()).count(),
        anchor.name
    );
    Ok(())
}

fn name_of(scene: &Scene, id: u32) -> &str {
    scene.object_by_id(id).map_or("?", |o| o.name.as_str())
}
