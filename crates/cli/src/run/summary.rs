//! What a run reports at the end: on the terminal and as `summary.json` next to the bag.

use super::episode::{ActionRecord, Episode};
use super::setup::Plan;
use super::Ending;
use crate::launch::supervisor::NodeReport;
use bibo_eval::ForceFigures;
use serde::Serialize;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The simulator's frame rate.
const FPS: f64 = 20.0;

/// One node's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeFigures {
    /// The node's name.
    pub name: String,
    /// How many times it was started.
    pub starts: u32,
    /// CPU seconds over all its processes.
    pub cpu_s: f64,
}

impl From<&NodeReport> for NodeFigures {
    fn from(r: &NodeReport) -> Self {
        NodeFigures {
            name: r.label.clone(),
            starts: r.starts,
            cpu_s: r.cpu.as_secs_f64(),
        }
    }
}

/// The task's success criteria over the episode (runs with `--task`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskResult {
    /// The task's id.
    pub id: String,
    /// Whether every step met its criterion (held 30 frames), in order.
    pub success: bool,
    /// The frame at which the mission was complete.
    pub success_frame: Option<u32>,
    /// Steps completed.
    pub completed_steps: usize,
    /// Steps in the mission.
    pub total_steps: usize,
    /// Whether every step's targets were reached in order (the mission with each
    /// interaction replaced by reach).
    pub reached: bool,
    /// What the mission missed at the last frame, when not met.
    pub unmet: Option<String>,
}

/// Where the outputs are.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outputs {
    /// The run's directory.
    pub dir: PathBuf,
    /// The rosbag2 bag, when recorded.
    pub bag: Option<PathBuf>,
    /// Messages in the bag.
    pub bag_messages: u64,
    /// The episode video (animated GIF), when drawn.
    pub video: Option<PathBuf>,
    /// Node output.
    pub log: PathBuf,
    /// The planner's saved steps (prompts, answers, images), when it wrote any.
    pub planner: Option<PathBuf>,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// The instruction published.
    pub instruction: Option<String>,
    /// The scene directory.
    pub scene: PathBuf,
    /// Which planner ran.
    pub planner: String,
    /// `done`, `failed`, `time_limit` or `interrupted`.
    pub ending: String,
    /// Why it ended.
    pub reason: String,
    /// Each planned action and how it ended.
    pub actions: Vec<ActionRecord>,
    /// Simulator frames in all.
    pub frames: u32,
    /// Frames from the instruction to the end.
    pub episode_frames: u32,
    /// Frames from the instruction until every action had ended: the settle window after
    /// it (in which lockstep keeps simulating) left out; `null` when the run was cut first.
    pub frames_to_outcome: Option<u32>,
    /// Wall seconds from starting the graph to stopping it.
    pub wall_s: f64,
    /// Wall seconds from the instruction to the end.
    pub episode_wall_s: f64,
    /// Simulated time over wall time, from the instruction to the end.
    pub real_time_factor: f64,
    /// The task's success criteria, with `--task`.
    pub task: Option<TaskResult>,
    /// The root assist's and the furniture's forces from the instruction on, body weights
    /// (`bibo_eval::forces`); `null` when no frame came with its `/sim/root_assist` sample.
    pub forces: Option<ForceFigures>,
    /// Per node: starts and CPU time.
    pub nodes: Vec<NodeFigures>,
    /// Where the outputs are.
    pub outputs: Outputs,
}

/// What [`RunSummary::new`] is made from.
pub struct RunFacts<'a> {
    /// The resolved run.
    pub plan: &'a Plan,
    /// How it ended.
    pub ending: Ending,
    /// Why.
    pub reason: String,
    /// The followed episode.
    pub episode: &'a Episode,
    /// Wall time of the whole run.
    pub wall: Duration,
    /// Wall time and frame number since the instruction was published, if it was.
    pub since_instruction: Option<(Duration, u32)>,
    /// The task's success criteria, with `--task`.
    pub task: Option<TaskResult>,
    /// The root assist's and the furniture's forces from the instruction on.
    pub forces: Option<ForceFigures>,
    /// Per-node figures.
    pub nodes: Vec<NodeFigures>,
    /// The bag and its message count, when recorded.
    pub bag: Option<(PathBuf, u64)>,
    /// The episode video, when drawn.
    pub video: Option<PathBuf>,
    /// The node log.
    pub log: PathBuf,
}

fn ending_name(e: Ending) -> &'static str {
    match e {
        Ending::Done => "done",
        Ending::Failed => "failed",
        Ending::TimeLimit => "time_limit",
        Ending::Interrupted => "interrupted",
    }
}

impl RunSummary {
    /// Puts the facts together.
    pub fn new(f: RunFacts<'_>) -> RunSummary {
        let frames = f.episode.frames();
        let (episode_wall, episode_frames, frames_to_outcome) = match f.since_instruction {
            Some((wall, from)) => (
                wall.as_secs_f64(),
                frames.saturating_sub(from),
                f.episode.ended_at().map(|end| end.saturating_sub(from)),
            ),
            None => (0.0, 0, None),
        };
        let rtf = if episode_wall > 0.0 {
            episode_frames as f64 / FPS / episode_wall
        } else {
            0.0
        };
        let planner_dir = f.plan.out.join("planner");
        RunSummary {
            instruction: f.plan.instruction.clone(),
            scene: f.plan.scene_dir.clone(),
            planner: f.plan.planner.clone(),
            ending: ending_name(f.ending).into(),
            reason: f.reason,
            actions: f.episode.actions(),
            frames,
            episode_frames,
            frames_to_outcome,
            wall_s: f.wall.as_secs_f64(),
            episode_wall_s: episode_wall,
            real_time_factor: rtf,
            task: f.task,
            forces: f.forces,
            nodes: f.nodes,
            outputs: Outputs {
                dir: f.plan.out.clone(),
                bag_messages: f.bag.as_ref().map_or(0, |b| b.1),
                bag: f.bag.map(|b| b.0),
                video: f.video,
                log: f.log,
                planner: planner_dir.is_dir().then_some(planner_dir),
            },
        }
    }

    /// Writes the summary as JSON.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let text = serde_json::to_string_pretty(self)?;
        std::fs::write(path, text + "\n")
            .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
    }
}

/// The force figures as the summary's lines (also `bibo bag forces`).
pub struct ForceLines<'a>(pub &'a ForceFigures);

impl fmt::Display for ForceLines<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        writeln!(
            f,
            "forces:     root assist mean {:.2}, peak {:.2} body weights ({:+.2} upward on \
             average) over {} frames",
            x.assist.mean, x.assist.peak, x.assist_up.mean, x.assist.frames
        )?;
        if x.walking_assist.frames > 0 {
            writeln!(
                f,
                "            walking: assist mean {:.2} over {} frames (target at most {})",
                x.walking_assist.mean,
                x.walking_assist.frames,
                bibo_eval::forces::WALKING_ASSIST_LIMIT
            )?;
        }
        if x.resting_support.frames > 0 {
            let range = bibo_eval::forces::SUPPORT_RANGE;
            writeln!(
                f,
                "            resting on furniture: support mean {:.2}, peak {:.2} over {} frames \
                 (target {}-{})",
                x.resting_support.mean,
                x.resting_support.peak,
                x.resting_support.frames,
                range.start(),
                range.end()
            )?;
        }
        Ok(())
    }
}

impl fmt::Display for RunSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let instruction = self.instruction.as_deref().unwrap_or("(none: live)");
        writeln!(f, "== bibo run: {instruction:?}")?;
        // Reasons and captions may quote the instruction or a VLM's answer: escaped.
        let shown = bibo_compiler::node::escape_controls;
        writeln!(f, "ended:      {} ({})", self.ending, shown(&self.reason))?;
        writeln!(f, "planner:    {}", self.planner)?;
        writeln!(f, "actions:    {} planned", self.actions.len())?;
        for a in &self.actions {
            write!(
                f,
                "  {:<24} {:<9} {:>5} frames  {}",
                shown(&a.id),
                a.status,
                a.elapsed_frames,
                shown(&a.caption)
            )?;
            if !a.reason.is_empty() {
                write!(f, "  ({})", shown(&a.reason))?;
            }
            writeln!(f)?;
        }
        writeln!(
            f,
            "frames:     {} in all, {} since the instruction ({:.1} s simulated)",
            self.frames,
            self.episode_frames,
            self.episode_frames as f64 / FPS
        )?;
        if let Some(n) = self.frames_to_outcome {
            writeln!(
                f,
                "            every action had ended {n} frames after the instruction ({:.1} s simulated)",
                n as f64 / FPS
            )?;
        }
        writeln!(
            f,
            "wall time:  {:.1} s in all, {:.1} s since the instruction; real-time factor {:.2}",
            self.wall_s, self.episode_wall_s, self.real_time_factor
        )?;
        if let Some(t) = &self.task {
            writeln!(
                f,
                "task:       {} {} ({} of {} step(s){}); {}",
                t.id,
                if t.success { "succeeded" } else { "not met" },
                t.completed_steps,
                t.total_steps,
                t.success_frame
                    .map(|fr| format!(", complete at frame {fr}"))
                    .unwrap_or_default(),
                if t.reached {
                    "every target reached"
                } else {
                    "not every target reached"
                }
            )?;
            if let Some(unmet) = &t.unmet {
                writeln!(f, "            unmet at the end: {unmet}")?;
            }
        }
        if let Some(forces) = &self.forces {
            write!(f, "{}", ForceLines(forces))?;
        }
        writeln!(f, "node CPU:")?;
        for n in &self.nodes {
            let restarts = n.starts.saturating_sub(1);
            writeln!(
                f,
                "  {:<16} {:>8.1} s{}",
                n.name,
                n.cpu_s,
                if restarts > 0 {
                    format!("  ({restarts} restart(s))")
                } else {
                    String::new()
                }
            )?;
        }
        writeln!(f, "outputs:    {}", self.outputs.dir.display())?;
        if let Some(bag) = &self.outputs.bag {
            writeln!(
                f,
                "  bag:      {} ({} messages; `bibo bag info {}`)",
                bag.display(),
                self.outputs.bag_messages,
                bag.display()
            )?;
        }
        if let Some(v) = &self.outputs.video {
            writeln!(f, "  video:    {}", v.display())?;
        }
        if let Some(p) = &self.outputs.planner {
            writeln!(f, "  planner:  {}", p.display())?;
        }
        writeln!(f, "  log:      {}", self.outputs.log.display())?;
        write!(
            f,
            "  summary:  {}",
            self.outputs.dir.join("summary.json").display()
        )
    }
}
