//! The nodes bibo can start by name: `bibo node EXEC`, and `exec:` in launch files.

use bibo_runtime::BiboNode;

/// A node compiled into bibo.
#[derive(Debug, Clone, Copy)]
pub struct NodeEntry {
    /// Executable name used in launch files.
    pub exec: &'static str,
    /// Node name unless remapped.
    pub default_name: &'static str,
    /// One line on what it does.
    pub about: &'static str,
    /// The node's main loop.
    pub run: fn(BiboNode) -> anyhow::Result<()>,
    /// Run as a process (`bibo node EXEC`), a node whose loop has not returned this long
    /// after SIGINT/SIGTERM exits at once: the compiler may be blocked in a VLM request or
    /// its backoff wait, which its loop cannot check the flag in. `None`: wait for the loop.
    pub stop_grace: Option<std::time::Duration>,
}

/// The compiler's [`NodeEntry::stop_grace`]: well inside the 2 s a node has to exit on SIGTERM.
pub const COMPILER_STOP_GRACE: std::time::Duration = std::time::Duration::from_millis(1500);

/// Every node bibo can run.
pub const NODES: &[NodeEntry] = &[
    NodeEntry {
        exec: "relay",
        default_name: "relay",
        about: "demo: acknowledges each /instruction on /agent_status and /status_text",
        run: crate::demo::run_relay,
        stop_grace: None,
    },
    NodeEntry {
        exec: "ik",
        default_name: "ik",
        about: "FABRIK arm refinement: /motion/raw -> /motion/reference",
        run: bibo_ik::node::run,
        stop_grace: None,
    },
    NodeEntry {
        exec: "sim_bridge",
        default_name: "sim_bridge",
        about: "rapier simulator: /motion/reference -> /feedback, /clock, /scene, /markers",
        run: bibo_sim::node::run,
        stop_grace: None,
    },
    NodeEntry {
        exec: "state_machine",
        default_name: "state_machine",
        about: "agent state machine: /action_command + /feedback -> /executor_command, /agent_status",
        run: bibo_state_machine::node::run_state_machine,
        stop_grace: None,
    },
    NodeEntry {
        exec: "navigator",
        default_name: "navigator",
        about: "A* navigator service on /plan_path for the scene in scene_dir",
        run: bibo_state_machine::service::run_navigator,
        stop_grace: None,
    },
    NodeEntry {
        exec: "gt_planner",
        default_name: "gt_planner",
        about: "ground-truth planner: a task's mission as /action_command, step by step on /agent_status",
        run: bibo_state_machine::gt_node::run_gt_planner,
        stop_grace: None,
    },
    NodeEntry {
        exec: "compiler",
        default_name: "compiler",
        about: "instruction compiler: /instruction + /agent_status -> /action_command (offline planner or VLM)",
        run: bibo_compiler::node::run_compiler,
        stop_grace: Some(COMPILER_STOP_GRACE),
    },
    NodeEntry {
        exec: "executor",
        default_name: "executor",
        about: "motion diffusion executor: /executor_command + /feedback -> /motion/raw",
        run: bibo_executor::node::run,
        stop_grace: None,
    },
];

/// Looks a node up by its executable name.
pub fn find(exec: &str) -> Option<NodeEntry> {
    NODES.iter().copied().find(|n| n.exec == exec)
}
