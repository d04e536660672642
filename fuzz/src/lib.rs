//! Fuzz targets: one function per input format, each feeding raw bytes to the entry point a
//! user's file or a peer's message reaches (see `docs/fuzzing.md`). A target passes an input
//! when it returns, whatever the parser said; a panic, a hang or a memory blow-up is a
//! finding. Parsers that only read from a path get the bytes through a file in a per-thread
//! scratch directory.

pub mod mutate;

use bibo_core::scene::Scene;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A fuzz target: bytes in, nothing out.
pub type Target = fn(&[u8]);

/// Every target, by name, with whether its input is text (the mutator then also works on
/// lines and tokens).
pub const TARGETS: &[(&str, Target, bool)] = &[
    ("vlm_answer", vlm_answer, true),
    ("instruction", instruction, true),
    ("task_json", task_json, true),
    ("scene_json", scene_json, true),
    ("urdf", urdf, true),
    ("launch_yaml", launch_yaml, true),
    ("params_yaml", params_yaml, true),
    ("bvh", bvh, true),
    ("cdr", cdr, false),
    ("mcap", mcap, false),
];

/// The target of this name.
pub fn target(name: &str) -> Option<(Target, bool)> {
    TARGETS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|&(_, t, text)| (t, text))
}

/// This crate's directory (corpus, regressions, fixtures, artifacts live under it).
pub fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The files of `dir`, sorted by name (none when it does not exist).
pub fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

thread_local! {
    static SCRATCH: Scratch = {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("bibo-fuzz-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("cannot create the fuzz scratch directory");
        Scratch(dir)
    };
}

/// This thread's scratch directory (removed when the thread ends).
pub fn scratch() -> PathBuf {
    SCRATCH.with(|s| s.0.clone())
}

/// Removes this thread's scratch directory now (the main thread's is not dropped at exit).
pub fn remove_scratch() {
    let _ = std::fs::remove_dir_all(scratch());
}

fn write(rel: &str, data: &[u8]) -> PathBuf {
    let path = scratch().join(rel);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).expect("cannot create a scratch directory");
    }
    std::fs::write(&path, data).expect("cannot write a scratch file");
    path
}

/// The scene of `fixtures/scene` (a generated bedroom), for targets that need one.
fn fixture_scene() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| {
        bibo_scene::load_scene(&crate_dir().join("fixtures/scene")).expect("fixtures/scene loads")
    })
}

/// VLM answers: every stage's strict answer reader, on the same text (`bibo_vlm::answer`
/// and `bibo_compiler::vlm::answers`, what the compiler's VLM backend calls on a reply).
pub fn vlm_answer(data: &[u8]) {
    use bibo_compiler::vlm::answers;
    let text = String::from_utf8_lossy(data);
    let _ = bibo_vlm::answer::marker(&text, &[1, 2, 3, 4, 5, 12]);
    let _ = bibo_vlm::answer::Fields::parse(&text);
    let _ = answers::plan_answer(&text);
    let _ = answers::roles(
        &text,
        &[
            "sofa1",
            "chair1",
            "washing machine1",
            "book stack1",
            "floor lamp1",
        ],
    );
    let _ = answers::details(&text);
    let _ = answers::full_target(&text, None);
    let _ = answers::full_target(&text, Some((640, 480)));
    let _ = answers::surface_target(&text, None);
    let _ = answers::surface_target(&text, Some((640, 480)));
    let _ = answers::stand_pixel(&text, (512, 512));
}

/// Instructions: the offline planner's reader (`parse_instruction`, `parse_clear`) against
/// the fixture scene.
pub fn instruction(data: &[u8]) {
    use bibo_compiler::offline::parse;
    let text = String::from_utf8_lossy(data);
    let scene = fixture_scene();
    let _ = parse::parse_instruction(&text, scene, [0.0, 0.0]);
    let _ = parse::parse_clear(&text, scene);
}

/// Task JSON: `load_task_file` (a scene's `tasks.json`), each task validated against the
/// fixture scene as `bibo scene check` does, and `parse_task` on the same text.
pub fn task_json(data: &[u8]) {
    let path = write("tasks.json", data);
    if let Ok(file) = bibo_tasks::load_task_file(&path) {
        for entry in &file.tasks {
            let _ = bibo_tasks::validate_task(entry, fixture_scene());
        }
    }
    let _ = bibo_tasks::parse_task(&String::from_utf8_lossy(data));
}

/// Scene JSON: `load_scene` on a directory whose `scene.json` is the input and whose
/// `urdf/` is the fixture scene's.
pub fn scene_json(data: &[u8]) {
    let dir = scratch().join("scene");
    let urdf = dir.join("urdf");
    if !urdf.exists() {
        std::fs::create_dir_all(&dir).expect("cannot create the scratch scene");
        std::os::unix::fs::symlink(crate_dir().join("fixtures/scene/urdf"), &urdf)
            .expect("cannot link the fixture URDFs");
    }
    std::fs::write(dir.join("scene.json"), data).expect("cannot write a scratch file");
    let _ = bibo_scene::load_scene(&dir);
}

/// URDF: the scene loader's readers, `read_parts` (an object) and `check_walls` (walls).
pub fn urdf(data: &[u8]) {
    let path = write("object.urdf", data);
    let _ = bibo_scene::urdf::read_parts(&path);
    let _ = bibo_scene::urdf::check_walls(&path);
}

/// Launch YAML: `LaunchFile::load`, as `bibo launch` reads a file, without and with a
/// `name:=value` argument.
pub fn launch_yaml(data: &[u8]) {
    use bibo::launch::LaunchFile;
    let path = write("launch/test.launch.yaml", data);
    let _ = LaunchFile::load(&path, &BTreeMap::new());
    let args = BTreeMap::from([("rate".to_string(), "2.0".to_string())]);
    let _ = LaunchFile::load(&path, &args);
}

/// Params YAML: `--params-file` read by `Params::load` for each node, then into that node's
/// parameter struct as the node does at start.
pub fn params_yaml(data: &[u8]) {
    use bibo_runtime::params::Params;
    let path = write("params.yaml", data);
    let Ok(args) = bibo_runtime::NodeArgs::parse([
        "--ros-args".to_string(),
        "--params-file".to_string(),
        path.display().to_string(),
    ]) else {
        return;
    };
    fn into<T: serde::de::DeserializeOwned>(node: &str, args: &bibo_runtime::NodeArgs) {
        if let Ok(p) = Params::load(node, &format!("/{node}"), args) {
            let _ = p.use_sim_time();
            let _ = p.get::<T>();
            let _ = p.get::<serde_yaml::Value>();
        }
    }
    into::<bibo_compiler::node::CompilerNodeParams>("compiler", &args);
    into::<bibo_executor::node::ExecutorNodeParams>("executor", &args);
    into::<bibo_sim::node::SimBridgeParams>("sim_bridge", &args);
    into::<bibo_state_machine::node::StateMachineNodeParams>("state_machine", &args);
    into::<bibo_state_machine::gt_node::GtNodeParams>("gt_planner", &args);
    into::<bibo_state_machine::service::NavigatorNodeParams>("navigator", &args);
    into::<serde_yaml::Value>("relay", &args);
}

/// BVH: `load_bvh` (parse, unit detection, retargeting) as `bibo motion import` reads a
/// file, and the bare parser on the same text.
pub fn bvh(data: &[u8]) {
    let path = write("clip.bvh", data);
    let _ = bibo_motion::load_bvh(&path, &bibo_motion::BvhOptions::default());
    let z_up = bibo_motion::BvhOptions {
        up: bibo_motion::bvh::UpAxis::Z,
        ..bibo_motion::BvhOptions::default()
    };
    let _ = bibo_motion::load_bvh(&path, &z_up);
    let _ = bibo_motion::bvh_parse::parse(&String::from_utf8_lossy(data));
}

/// CDR: the first byte picks a registered message type, the rest is its CDR payload, decoded
/// by `registry::cdr_to_yaml` (what `bibo topic echo` and `bibo bag play` call); a motion
/// chunk is also decoded and checked as the nodes do.
pub fn cdr(data: &[u8]) {
    use bibo_msgs::registry::{cdr_to_yaml, TYPE_NAMES};
    let Some((&pick, bytes)) = data.split_first() else {
        return;
    };
    let name = TYPE_NAMES[pick as usize % TYPE_NAMES.len()];
    let _ = cdr_to_yaml(name, bytes);
    if let Ok(chunk) = bibo_msgs::cdr::decode::<bibo_msgs::bibo::MotionChunk>(bytes) {
        if chunk.validate().is_ok() {
            for i in 0..chunk.num_frames.min(1000) as usize {
                let _ = chunk.frame(i);
            }
        }
        let _ = chunk.answered_frame();
    }
}

/// The CDR seeds: one sample of every top-level message (`bibo_msgs::samples::all`), each
/// prefixed with its type's index in the registry as the `cdr` target reads it.
pub fn cdr_seeds() -> Vec<(String, Vec<u8>)> {
    use bibo_msgs::registry::TYPE_NAMES;
    bibo_msgs::samples::all()
        .into_iter()
        .filter_map(|(name, bytes, _)| {
            let index = TYPE_NAMES.iter().position(|n| *n == name)?;
            let mut data = vec![index as u8];
            data.extend_from_slice(&bytes);
            Some((name.replace('/', "_"), data))
        })
        .collect()
}

/// MCAP: the input as the data file of a bag directory read by `BagReader` (what `bibo bag
/// info` and `bibo bag play` open): once with the fixture `metadata.yaml` (a closed bag,
/// every CRC checked) and once with the CRCs zeroed and no metadata (a recorder that was
/// killed: read up to the last whole record), each message decoded by its type.
pub fn mcap(data: &[u8]) {
    use bibo::bag::BagReader;
    let closed = scratch().join("bag_closed");
    let meta = closed.join("metadata.yaml");
    if !meta.exists() {
        std::fs::create_dir_all(&closed).expect("cannot create the scratch bag");
        std::fs::copy(crate_dir().join("fixtures/metadata.yaml"), &meta)
            .expect("cannot copy the fixture metadata");
    }
    std::fs::write(closed.join("ik_reach_0.mcap"), data).expect("cannot write a scratch file");
    let open = scratch().join("bag_open");
    std::fs::create_dir_all(&open).expect("cannot create the scratch bag");
    std::fs::write(open.join("bag_0.mcap"), mutate::zero_mcap_crcs(data))
        .expect("cannot write a scratch file");
    for dir in [&closed, &open] {
        if let Ok(bag) = BagReader::open(dir) {
            let _ = bag.info();
            if let Ok(messages) = bag.messages() {
                for m in messages.iter().take(64) {
                    let _ = bibo_msgs::registry::cdr_to_yaml(&m.type_name, &m.data);
                }
            }
            let _ = bag.counts();
        }
    }
}
