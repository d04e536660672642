//! Before a run: the output directory, the scene (given, or the default living room generated
//! once), the task for the ground-truth planner, and the launch graph with the run's settings.

use super::{RunOptions, VlmEndpoint};
use crate::launch::{LaunchFile, NodeDecl};
use bibo_runtime::NodeArgs;
use bibo_state_machine::gt_node::{find_task, read_tasks};
use serde_yaml::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Where the default scene is generated (once) and which one it is.
pub const DEFAULT_SCENE_CACHE: &str = "runs/scenes";
/// Seed of the default scene's dataset.
pub const DEFAULT_SCENE_SEED: u64 = 0;
/// The graph `bibo run` starts, in the share directory.
pub const DEFAULT_LAUNCH: &str = "launch_yaml/bibo.launch.yaml";
/// The planner node the launch file names; `--task` puts the ground-truth planner there.
pub const COMPILER_EXEC: &str = "compiler";

/// Everything a run needs, resolved.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The share directory the launch file, configs and models come from; the nodes run in
    /// it.
    pub share: crate::share::Share,
    /// The run's output directory.
    pub out: PathBuf,
    /// The scene directory.
    pub scene_dir: PathBuf,
    /// The scene it holds.
    pub scene: bibo_core::scene::Scene,
    /// `offline`, `vlm (MODEL at URL)` or `ground truth (TASK)`.
    pub planner: String,
    /// The text to publish on `/instruction`, if any.
    pub instruction: Option<String>,
    /// The task, when the ground-truth planner runs one.
    pub task: Option<(String, bibo_tasks::Task)>,
    /// The graph to start.
    pub launch: LaunchFile,
}

/// `runs/<UTC date-time>`, e.g. `runs/20261213-142501`.
pub fn default_out_dir(now: SystemTime) -> PathBuf {
    let secs = now.duration_since(UNIX_EPOCH).unwrap_or_default().as_secs();
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    PathBuf::from(format!(
        "runs/{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    ))
}

/// The default scene: the first living room of the seed-0 dataset, generated on first use.
pub fn default_scene(cache: &Path) -> anyhow::Result<PathBuf> {
    let opts = bibo_scene::GenOptions {
        count: 1,
        seed: DEFAULT_SCENE_SEED,
        living_room_share: 1.0,
    };
    let dir = cache.join(bibo_scene::build_scene(&opts, 0).name);
    if !dir.join("scene.json").exists() {
        eprintln!(
            "bibo run: generating the default scene into {}",
            dir.display()
        );
        bibo_scene::generate_scenes(&opts, cache)
            .map_err(|e| anyhow::anyhow!("generating the default scene: {e}"))?;
    }
    Ok(dir)
}

/// The scene of a `--task` (or `--judge`) file given without `--scene`: the directory the
/// file is in, when that is a scene directory (a scene's own `tasks.json`). Otherwise the
/// run falls back to the default living room.
fn task_scene(opts: &RunOptions) -> Option<PathBuf> {
    let file = opts.task.as_ref().or(opts.judge.as_ref())?;
    let dir = file.parent()?;
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    dir.join("scene.json").is_file().then(|| dir.to_path_buf())
}

/// The task a `--task` file and the instruction name.
fn choose_task(
    file: &Path,
    instruction: Option<&str>,
) -> anyhow::Result<(String, bibo_tasks::Task)> {
    let tasks = read_tasks(file)?;
    match instruction {
        Some(text) => find_task(&tasks, text).cloned().ok_or_else(|| {
            anyhow::anyhow!(
                "--task {}: no task has the id or prompt {text:?} (ids: {})",
                file.display(),
                ids(&tasks)
            )
        }),
        None if tasks.len() == 1 => Ok(tasks[0].clone()),
        None => anyhow::bail!(
            "--task {}: holds {} tasks; name one by id or prompt (ids: {})",
            file.display(),
            tasks.len(),
            ids(&tasks)
        ),
    }
}

fn ids(tasks: &[(String, bibo_tasks::Task)]) -> String {
    let mut names: Vec<&str> = tasks.iter().map(|(id, _)| id.as_str()).take(8).collect();
    if tasks.len() > 8 {
        names.push("...");
    }
    names.join(", ")
}

fn text(s: &str) -> Value {
    Value::String(s.to_string())
}

/// The ground-truth planner in the compiler's place, running `task_file`.
fn gt_planner_decl(
    compiler: &NodeDecl,
    config_dir: &Path,
    scene_dir: &Path,
    task_file: &Path,
) -> NodeDecl {
    NodeDecl {
        pkg: compiler.pkg.clone(),
        exec: "gt_planner".into(),
        args: NodeArgs {
            name: Some("gt_planner".into()),
            namespace: compiler.args.namespace.clone(),
            remaps: compiler.args.remaps.clone(),
            params_files: vec![config_dir.join("gt_planner.yaml")],
            overrides: vec![
                ("scene_dir".into(), text(&scene_dir.display().to_string())),
                ("task_file".into(), text(&task_file.display().to_string())),
            ],
        },
        respawn: compiler.respawn,
        respawn_delay: compiler.respawn_delay,
    }
}

/// Points the compiler at a VLM endpoint: `config/vlm.yaml` (client settings and the name of
/// the key's environment variable) plus the given URL and model. The key itself stays in the
/// environment.
fn use_vlm(compiler: &mut NodeDecl, config_dir: &Path, vlm: &VlmEndpoint) {
    let file = config_dir.join("vlm.yaml");
    if file.exists() {
        compiler.args.params_files.push(file);
    }
    compiler.args.overrides.extend([
        ("backend".to_string(), text("vlm")),
        ("vlm.base_url".to_string(), text(&vlm.url)),
        ("vlm.model".to_string(), text(&vlm.model)),
    ]);
}

/// Room left in a run's time limit after the VLM's planning budget: the graph's start-up
/// before the instruction, and reporting "planner failed" (the settle window, stopping).
pub const VLM_REPORT_ROOM: Duration = Duration::from_secs(30);

/// The planning budget a VLM compiler may have in a run of `time_limit`: `budget_s` when
/// it fits with [`VLM_REPORT_ROOM`] to spare, else as much as does (`Ok(Some)`), or an
/// error when too little is left for any.
pub fn fitted_vlm_budget(budget_s: f64, time_limit: Duration) -> Result<Option<f64>, String> {
    let room = time_limit.saturating_sub(VLM_REPORT_ROOM).as_secs_f64();
    if budget_s <= room {
        return Ok(None);
    }
    if room < 5.0 {
        return Err(format!(
            "--time-limit {} s leaves no room for the VLM planner: its planning budget and \
             {} s to report a planner failure need more (planning_budget_s is {budget_s} s)",
            time_limit.as_secs_f64(),
            VLM_REPORT_ROOM.as_secs()
        ));
    }
    Ok(Some(room.floor()))
}

/// Fits the VLM compiler's planning budget (`config/vlm.yaml`, or a `--param
/// compiler:vlm.planning_budget_s=…`) into the run's time limit: a budget that does not fit
/// is cut, with a note on the terminal, so that a VLM which never answers ends the run as a
/// planner failure rather than at the time limit. The offline planner has none.
fn fit_vlm_budget(
    launch: &mut LaunchFile,
    config_dir: &Path,
    time_limit: Duration,
) -> anyhow::Result<()> {
    const KEY: &str = "vlm.planning_budget_s";
    let Some(compiler) = launch.nodes.iter_mut().find(|n| n.exec == COMPILER_EXEC) else {
        return Ok(());
    };
    let backend = compiler
        .args
        .overrides
        .iter()
        .rev()
        .find(|(k, _)| k == "backend")
        .and_then(|(_, v)| v.as_str().map(str::to_string));
    if backend.as_deref() != Some("vlm") {
        return Ok(());
    }
    let file = config_dir.join("vlm.yaml");
    let configured = compiler
        .args
        .overrides
        .iter()
        .rev()
        .find(|(k, _)| k == KEY)
        .and_then(|(_, v)| v.as_f64());
    let (budget, from) = match configured {
        Some(b) => (b, format!("--param compiler:{KEY}")),
        None if file.exists() => (
            bibo_compiler::vlm::config_file_budget(&file)?,
            format!("planning_budget_s in {}", file.display()),
        ),
        None => (
            bibo_compiler::vlm::default_budget_s(),
            "the default planning_budget_s".to_string(),
        ),
    };
    match fitted_vlm_budget(budget, time_limit).map_err(anyhow::Error::msg)? {
        None => {}
        Some(fitted) => {
            eprintln!(
                "bibo run: note: the VLM planning budget of {budget} s ({from}) does not fit \
                 --time-limit {} s with {} s to report a planner failure; using {fitted} s",
                time_limit.as_secs_f64(),
                VLM_REPORT_ROOM.as_secs()
            );
            compiler
                .args
                .overrides
                .push((KEY.to_string(), Value::from(fitted)));
        }
    }
    Ok(())
}

/// Applies one `--param NODE:NAME=VALUE` to the launch node named NODE (its name or exec).
fn apply_param(launch: &mut LaunchFile, spec: &str) -> anyhow::Result<()> {
    let bad = || anyhow::anyhow!("--param {spec:?}: expected NODE:NAME=VALUE");
    let (node, rest) = spec.split_once(':').ok_or_else(bad)?;
    let (name, value) = rest.split_once('=').ok_or_else(bad)?;
    if node.is_empty() || name.is_empty() {
        return Err(bad());
    }
    let value: Value = serde_yaml::from_str(value)
        .map_err(|e| anyhow::anyhow!("--param {spec:?}: value is not YAML: {e}"))?;
    let decl = launch
        .nodes
        .iter_mut()
        .find(|n| n.args.name.as_deref() == Some(node) || n.exec == node)
        .ok_or_else(|| anyhow::anyhow!("--param {spec:?}: the graph has no node '{node}'"))?;
    decl.args.overrides.push((name.to_string(), value));
    Ok(())
}

/// Resolves the scene, task, output directory and graph of a run.
pub fn prepare(opts: &RunOptions) -> anyhow::Result<Plan> {
    if opts.instruction.is_none() && opts.task.is_none() && !opts.live {
        anyhow::bail!(
            "give an instruction (e.g. bibo run \"have a rest\"), a --task file, or --live"
        );
    }
    if opts.task.is_some() && opts.vlm.is_some() {
        anyhow::bail!("--task runs the ground-truth planner; it cannot be combined with --vlm-url");
    }
    // Before anything prints the planner: a URL with credentials must not reach the
    // terminal, the node's parameters or summary.json.
    if let Some(vlm) = &opts.vlm {
        bibo_compiler::vlm::check_base_url(&vlm.url)
            .map_err(|e| anyhow::anyhow!("--vlm-url: {e}"))?;
    }
    if let Some(text) = &opts.instruction {
        if text.trim().is_empty() {
            anyhow::bail!("the instruction is empty");
        }
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| default_out_dir(SystemTime::now()));
    if out.join("summary.json").exists() {
        anyhow::bail!(
            "{} already holds a run; choose another --out",
            out.display()
        );
    }
    let share = crate::share::find()?;
    let scene_dir = match (&opts.scene, task_scene(opts)) {
        (Some(dir), _) => dir.clone(),
        (None, Some(dir)) => dir,
        (None, None) => default_scene(Path::new(DEFAULT_SCENE_CACHE))?,
    };
    let scene = bibo_scene::load_scene(&scene_dir)
        .map_err(|e| anyhow::anyhow!("--scene {}: {e}", scene_dir.display()))?;
    // Live without an instruction: the planner waits for one naming a task of the file.
    let task = match (&opts.task, &opts.instruction) {
        (Some(_), None) if opts.live => None,
        (Some(f), text) => Some(choose_task(f, text.as_deref())?),
        (None, text) => match &opts.judge {
            Some(f) => Some(choose_task(f, text.as_deref())?),
            None => None,
        },
    };
    if let Some((_, t)) = &task {
        let criteria = bibo_tasks::success::Criteria::default();
        bibo_tasks::success::MissionEvaluator::new(t, &scene, criteria).map_err(|e| {
            anyhow::anyhow!(
                "--task {} does not fit scene {}: {e}",
                opts.task.as_deref().unwrap_or(Path::new("")).display(),
                scene_dir.display()
            )
        })?;
    }

    // The nodes run in the share directory: every path this run hands them is made absolute
    // first (the user's relative paths are relative to where bibo was started).
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let launch_file = match &opts.launch_file {
        Some(f) => abs(f),
        None => share.join(DEFAULT_LAUNCH),
    };
    let settings = BTreeMap::from([
        (
            "scene_dir".to_string(),
            abs(&scene_dir).display().to_string(),
        ),
        (
            "mode".to_string(),
            if opts.realtime {
                "realtime"
            } else {
                "lockstep"
            }
            .to_string(),
        ),
        ("out_dir".to_string(), abs(&out).display().to_string()),
    ]);
    let mut launch = LaunchFile::load(&launch_file, &settings)?;
    let compiler = launch
        .nodes
        .iter_mut()
        .find(|n| n.exec == COMPILER_EXEC)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no '{COMPILER_EXEC}' node to plan with",
                launch_file.display()
            )
        })?;
    // The compiler's params file sits in config/, next to the planner's and the VLM's.
    let config_dir = compiler
        .args
        .params_files
        .first()
        .and_then(|f| f.parent())
        .map_or_else(|| share.join("config"), abs);
    let planner = match (&opts.task, &opts.vlm) {
        (Some(file), _) => {
            *compiler = gt_planner_decl(compiler, &config_dir, &abs(&scene_dir), &abs(file));
            format!("ground truth ({})", file.display())
        }
        (None, Some(vlm)) => {
            use_vlm(compiler, &config_dir, vlm);
            format!(
                "vlm ({} at {})",
                vlm.model,
                bibo_compiler::vlm::redact_url(&vlm.url)
            )
        }
        (None, None) => "offline".to_string(),
    };
    for spec in &opts.params {
        apply_param(&mut launch, spec)?;
    }
    if opts.task.is_none() {
        fit_vlm_budget(&mut launch, &config_dir, opts.time_limit)?;
    }
    if let Some(missing) = launch
        .nodes
        .iter()
        .find(|n| crate::nodes::find(&n.exec).is_none())
    {
        anyhow::bail!(
            "{}: node '{}' is not built into this bibo (see `bibo node --list`)",
            launch_file.display(),
            missing.exec
        );
    }
    // With a task, the instruction names it: publish its id, which the planner matches exactly.
    let instruction = match (&opts.task, &task) {
        (Some(_), Some((id, _))) => Some(id.clone()),
        _ => opts.instruction.clone(),
    };
    Ok(Plan {
        share,
        out,
        scene_dir,
        scene,
        planner,
        instruction,
        task,
        launch,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_dirs_are_named_by_utc_time() {
        let t = UNIX_EPOCH + std::time::Duration::from_secs(1_765_636_000);
        assert_eq!(default_out_dir(t), PathBuf::from("runs/20251213-142640"));
        assert_eq!(
            default_out_dir(UNIX_EPOCH),
            PathBuf::from("runs/19700101-000000")
        );
        let leap = UNIX_EPOCH + std::time::Duration::from_secs(951_782_400);
        assert_eq!(default_out_dir(leap), PathBuf::from("runs/20000229-000000"));
    }

    #[test]
    fn param_overrides_reach_the_named_node_and_bad_ones_are_errors_naming_the_flag() {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch_yaml/bibo.launch.yaml");
        let settings = BTreeMap::from([("scene_dir".to_string(), "/tmp/scene".to_string())]);
        let mut launch = LaunchFile::load(&file, &settings).unwrap();
        apply_param(&mut launch, "sim_bridge:start_seed=42").unwrap();
        let sim = launch
            .nodes
            .iter()
            .find(|n| n.exec == "sim_bridge")
            .unwrap();
        assert_eq!(
            sim.args.overrides.last(),
            Some(&("start_seed".to_string(), Value::from(42)))
        );
        for (spec, needle) in [
            ("start_seed=1", "expected NODE:NAME=VALUE"),
            ("sim_bridge:start_seed", "expected NODE:NAME=VALUE"),
            ("nobody:x=1", "the graph has no node 'nobody'"),
            ("ik:x=[1,", "value is not YAML"),
        ] {
            let err = apply_param(&mut launch, spec).unwrap_err().to_string();
            assert!(err.starts_with(&format!("--param {spec:?}")), "{err}");
            assert!(err.contains(needle), "{err}");
        }
    }

    #[test]
    fn the_shipped_launch_file_starts_the_whole_graph_with_respawn() {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch_yaml/bibo.launch.yaml");
        let settings = BTreeMap::from([("scene_dir".to_string(), "/tmp/scene".to_string())]);
        let launch = LaunchFile::load(&file, &settings).unwrap();
        let mut execs: Vec<&str> = launch.nodes.iter().map(|n| n.exec.as_str()).collect();
        execs.sort();
        assert_eq!(
            execs,
            [
                "compiler",
                "executor",
                "ik",
                "navigator",
                "sim_bridge",
                "state_machine"
            ]
        );
        assert!(
            launch.nodes.iter().all(|n| n.respawn),
            "every node restarts"
        );
        let sim = launch
            .nodes
            .iter()
            .find(|n| n.exec == "sim_bridge")
            .unwrap();
        assert!(sim
            .args
            .overrides
            .contains(&("mode".into(), text("lockstep"))));
    }

    #[test]
    fn regression_credentials_in_vlm_url_are_refused_before_anything_shows_them() {
        let opts = RunOptions {
            instruction: Some("have a rest".into()),
            vlm: Some(VlmEndpoint {
                url: "http://user:s3cret@127.0.0.1:9/v1".into(),
                model: "m".into(),
            }),
            out: Some(std::env::temp_dir().join("bibo-no-such-run-userinfo")),
            ..RunOptions::default()
        };
        let e = prepare(&opts).unwrap_err().to_string();
        assert!(
            e.starts_with("--vlm-url:") && e.contains("credentials"),
            "{e}"
        );
        assert!(e.contains("http://***@127.0.0.1:9/v1"), "{e}");
        assert!(!e.contains("s3cret") && !e.contains("//user"), "{e}");
    }

    #[test]
    fn the_vlm_planning_budget_is_cut_to_fit_the_time_limit_with_room_to_report() {
        let secs = Duration::from_secs;
        assert_eq!(fitted_vlm_budget(240.0, secs(600)), Ok(None));
        assert_eq!(fitted_vlm_budget(240.0, secs(270)), Ok(None));
        assert_eq!(fitted_vlm_budget(240.0, secs(100)), Ok(Some(70.0)));
        assert_eq!(fitted_vlm_budget(240.0, secs(45)), Ok(Some(15.0)));
        let e = fitted_vlm_budget(240.0, secs(20)).unwrap_err();
        assert!(e.starts_with("--time-limit 20 s leaves no room"), "{e}");
    }

    #[test]
    fn a_run_without_instruction_task_or_live_is_refused() {
        let e = prepare(&RunOptions::default()).unwrap_err().to_string();
        assert!(e.contains("give an instruction"), "{e}");
        let empty = RunOptions {
            instruction: Some("  ".into()),
            ..RunOptions::default()
        };
        assert!(prepare(&empty).unwrap_err().to_string().contains("empty"));
    }
}
