//! Runs a launch file's nodes: as child processes with prefixed logs and respawn, or as
//! threads of this process (`--in-process`).

use super::cpu::process_cpu_time;
use super::file::{LaunchFile, NodeDecl};
use crate::nodes;
use bibo_runtime::{BiboNode, Shutdown};
use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long children get to stop after SIGTERM before they are killed.
const STOP_GRACE: Duration = Duration::from_secs(5);

/// The environment variable through which a supervised node learns its launcher's pid, to
/// stop when the launcher is gone (`bibo node` watches it; see [`watch_parent`]).
pub const PARENT_PID_ENV: &str = "BIBO_PARENT_PID";

/// How long a node whose launcher died gets to stop by itself before it exits.
pub const ORPHAN_GRACE: Duration = Duration::from_secs(3);

/// Makes `cmd`'s process die with this one: on Linux the kernel sends it SIGTERM when the
/// thread that started it ends (`PR_SET_PDEATHSIG`), so a SIGKILLed `bibo run` or `bibo
/// launch` leaves no node running on the domain. A launcher that died before the child set
/// this up is noticed at once (the parent pid is no longer ours) and the child exits. The
/// launcher's pid also goes to [`PARENT_PID_ENV`] for the nodes' own watch.
fn die_with_parent(cmd: &mut Command) {
    let parent = std::process::id();
    cmd.env(PARENT_PID_ENV, parent.to_string());
    #[cfg(target_os = "linux")]
    // SAFETY: only async-signal-safe calls (prctl, getppid, _exit) between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(
                libc::PR_SET_PDEATHSIG,
                libc::SIGTERM as libc::c_ulong,
                0,
                0,
                0,
            ) != 0
            {
                return Err(std::io::Error::last_os_error());
            }
            if libc::getppid() as u32 != parent {
                libc::_exit(1);
            }
            Ok(())
        });
    }
}

/// The fallback of [`die_with_parent`] inside a node (`bibo node`): when the process named
/// by [`PARENT_PID_ENV`] is no longer this one's parent, asks `shutdown` for a stop and, if
/// the node has not ended [`ORPHAN_GRACE`] later, exits. Nothing happens without the
/// variable (a node started by hand).
pub fn watch_parent(shutdown: Shutdown, exec: &'static str) {
    let Some(parent) = std::env::var(PARENT_PID_ENV)
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    else {
        return;
    };
    std::thread::spawn(move || {
        // SAFETY: getppid has no preconditions.
        while unsafe { libc::getppid() } as u32 == parent {
            std::thread::sleep(Duration::from_millis(250));
        }
        eprintln!("bibo node {exec}: its launcher (pid {parent}) is gone; stopping");
        shutdown.request();
        std::thread::sleep(ORPHAN_GRACE);
        eprintln!(
            "bibo node {exec}: still running {:.0} s after its launcher died; exiting now",
            ORPHAN_GRACE.as_secs_f64()
        );
        std::process::exit(1);
    });
}

/// Where node output and the launcher's own lines go.
#[derive(Clone)]
pub enum LogSink {
    /// This process's stdout/stderr, each line prefixed `[node]`.
    Terminal,
    /// One file for every line (launcher lines are also shown on stderr).
    File(Arc<Mutex<std::fs::File>>),
}

impl LogSink {
    fn line(&self, label: &str, line: &str, to_stderr: bool) {
        match self {
            LogSink::Terminal if to_stderr => eprintln!("[{label}] {line}"),
            LogSink::Terminal => println!("[{label}] {line}"),
            LogSink::File(f) => {
                if let Ok(mut f) = f.lock() {
                    let _ = writeln!(f, "[{label}] {line}");
                }
            }
        }
    }

    /// A line of the launcher itself.
    fn launcher(&self, line: &str) {
        if let LogSink::File(_) = self {
            eprintln!("[launch] {line}");
        }
        self.line("launch", line, true);
    }
}

/// One supervised node process.
struct Supervised {
    decl: NodeDecl,
    child: Option<Child>,
    restart_at: Option<Instant>,
    starts: u32,
    /// CPU time of the processes that already ended.
    cpu_ended: Duration,
    /// The last CPU time read of the running process.
    cpu_now: Duration,
}

/// What one node of a supervised graph has done so far.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeReport {
    /// The node's label (its name).
    pub label: String,
    /// Its executable.
    pub exec: String,
    /// How many times it was started (1 + restarts).
    pub starts: u32,
    /// CPU time (user + system) over all its processes, as last sampled.
    pub cpu: Duration,
    /// The running process, if any.
    pub pid: Option<u32>,
}

/// The command line that starts a node: bibo's own nodes run as `bibo node EXEC`, anything
/// else is looked up on PATH.
fn command_for(decl: &NodeDecl) -> anyhow::Result<Command> {
    let mut cmd = if nodes::find(&decl.exec).is_some() {
        let mut c = Command::new(std::env::current_exe()?);
        c.arg("node").arg(&decl.exec);
        c
    } else {
        Command::new(&decl.exec)
    };
    cmd.args(decl.args.to_command_line());
    Ok(cmd)
}

/// Forwards a child's output line by line with a `[name]` prefix.
fn forward(sink: LogSink, label: String, stream: impl std::io::Read + Send + 'static, err: bool) {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines().map_while(Result::ok) {
            sink.line(&label, &line, err);
        }
    });
}

/// A graph of node processes, restarted when they ask for respawn.
pub struct Supervisor {
    procs: Vec<Supervised>,
    sink: LogSink,
    failures: u32,
    working_dir: Option<PathBuf>,
}

impl Supervisor {
    /// Starts every node of `launch` in this process's working directory.
    pub fn start(launch: &LaunchFile, sink: LogSink) -> anyhow::Result<Supervisor> {
        Supervisor::start_in(launch, sink, None)
    }

    /// Starts every node of `launch`, in `working_dir` when given (with `BIBO_HOME` set to
    /// it): `bibo run` starts its nodes in the share directory, so the relative paths of the
    /// params files (`config/navigator.yaml`, `models/executor/...`) resolve against it.
    pub fn start_in(
        launch: &LaunchFile,
        sink: LogSink,
        working_dir: Option<&Path>,
    ) -> anyhow::Result<Supervisor> {
        let mut s = Supervisor {
            procs: launch
                .nodes
                .iter()
                .map(|d| Supervised {
                    decl: d.clone(),
                    child: None,
                    restart_at: None,
                    starts: 0,
                    cpu_ended: Duration::ZERO,
                    cpu_now: Duration::ZERO,
                })
                .collect(),
            sink,
            failures: 0,
            working_dir: working_dir.map(Path::to_path_buf),
        };
        for i in 0..s.procs.len() {
            if let Err(e) = s.spawn(i) {
                s.stop();
                return Err(e);
            }
        }
        Ok(s)
    }

    fn spawn(&mut self, i: usize) -> anyhow::Result<()> {
        let s = &mut self.procs[i];
        let label = s.decl.label();
        let mut cmd = command_for(&s.decl)?;
        if let Some(dir) = &self.working_dir {
            cmd.current_dir(dir).env(crate::share::ENV, dir);
        }
        die_with_parent(&mut cmd);
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| anyhow::anyhow!("cannot start node '{label}' ({}): {e}", s.decl.exec))?;
        if let Some(out) = child.stdout.take() {
            forward(self.sink.clone(), label.clone(), out, false);
        }
        if let Some(err) = child.stderr.take() {
            forward(self.sink.clone(), label.clone(), err, true);
        }
        s.starts += 1;
        s.cpu_now = Duration::ZERO;
        self.sink.launcher(&format!(
            "started {label} (pid {}, start #{})",
            child.id(),
            s.starts
        ));
        s.child = Some(child);
        Ok(())
    }

    /// Notes exits, restarts nodes whose respawn delay has passed and samples CPU time;
    /// returns how many nodes are running or waiting to restart.
    pub fn poll(&mut self) -> anyhow::Result<usize> {
        let mut alive = 0;
        for i in 0..self.procs.len() {
            let p = &mut self.procs[i];
            if let Some(child) = &mut p.child {
                // Sample before reaping: /proc/<pid> goes away with the wait.
                if let Some(cpu) = process_cpu_time(child.id()) {
                    p.cpu_now = cpu;
                }
                match child.try_wait()? {
                    None => alive += 1,
                    Some(status) => {
                        let label = p.decl.label();
                        if !status.success() {
                            self.failures += 1;
                        }
                        p.child = None;
                        p.cpu_ended += p.cpu_now;
                        p.cpu_now = Duration::ZERO;
                        if p.decl.respawn {
                            p.restart_at = Some(
                                Instant::now() + Duration::from_secs_f64(p.decl.respawn_delay),
                            );
                        }
                        self.sink.launcher(&format!("{label} exited ({status})"));
                    }
                }
            }
            let p = &mut self.procs[i];
            if p.restart_at.is_some_and(|t| Instant::now() >= t) {
                p.restart_at = None;
                self.sink
                    .launcher(&format!("respawning {}", p.decl.label()));
                self.spawn(i)?;
                alive += 1;
            } else if p.restart_at.is_some() {
                alive += 1;
            }
        }
        Ok(alive)
    }

    /// How many node processes ended with a failure status.
    pub fn failures(&self) -> u32 {
        self.failures
    }

    /// Per node: starts, CPU time and the running pid.
    pub fn report(&self) -> Vec<NodeReport> {
        self.procs
            .iter()
            .map(|p| NodeReport {
                label: p.decl.label(),
                exec: p.decl.exec.clone(),
                starts: p.starts,
                cpu: p.cpu_ended + p.cpu_now,
                pid: p.child.as_ref().map(Child::id),
            })
            .collect()
    }

    /// SIGTERM to every child, then SIGKILL to those still running after the grace period.
    pub fn stop(&mut self) {
        for p in self.procs.iter_mut() {
            p.restart_at = None;
            if let Some(child) = &p.child {
                if let Some(cpu) = process_cpu_time(child.id()) {
                    p.cpu_now = cpu;
                }
                // SAFETY: kill(2) on a pid we own; no memory is touched.
                unsafe {
                    libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
                }
            }
        }
        let deadline = Instant::now() + STOP_GRACE;
        for p in self.procs.iter_mut() {
            if let Some(child) = &mut p.child {
                while Instant::now() < deadline {
                    if let Ok(Some(_)) = child.try_wait() {
                        break;
                    }
                    if let Some(cpu) = process_cpu_time(child.id()) {
                        p.cpu_now = cpu;
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
                if let Ok(None) = child.try_wait() {
                    self.sink.launcher(&format!(
                        "{} did not stop in {:?}; killing it",
                        p.decl.label(),
                        STOP_GRACE
                    ));
                    let _ = child.kill();
                }
                let _ = child.wait();
                p.child = None;
                p.cpu_ended += p.cpu_now;
                p.cpu_now = Duration::ZERO;
            }
        }
    }
}

impl Drop for Supervisor {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Runs every node as a child process until Ctrl-C, or until all have exited for good.
/// Returns how many node processes ended with a failure status.
pub fn run_processes(launch: &LaunchFile, shutdown: &Shutdown) -> anyhow::Result<u32> {
    let mut graph = Supervisor::start(launch, LogSink::Terminal)?;
    while !shutdown.requested() {
        if graph.poll()? == 0 {
            eprintln!("[launch] all nodes exited");
            return Ok(graph.failures());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    graph.stop();
    Ok(graph.failures())
}

/// Runs every node as a thread of this process until Ctrl-C; a node that returns or fails
/// is restarted when it asks for respawn. Only bibo's own nodes can run in-process.
pub fn run_in_process(launch: &LaunchFile, shutdown: &Shutdown) -> anyhow::Result<()> {
    let mut handles = Vec::new();
    for decl in &launch.nodes {
        let entry = nodes::find(&decl.exec).ok_or_else(|| {
            anyhow::anyhow!(
                "node '{}' is not a bibo node, so it cannot run in-process",
                decl.exec
            )
        })?;
        let decl = decl.clone();
        let shutdown = shutdown.clone();
        handles.push(
            std::thread::Builder::new()
                .name(decl.label())
                .spawn(move || loop {
                    let result = BiboNode::new(entry.default_name, &decl.args, shutdown.clone())
                        .map_err(anyhow::Error::from)
                        .and_then(entry.run);
                    match &result {
                        Ok(()) => tracing::info!("[{}] stopped", decl.label()),
                        Err(e) => tracing::error!("[{}] failed: {e:#}", decl.label()),
                    }
                    if shutdown.requested() || !decl.respawn {
                        return result;
                    }
                    std::thread::sleep(Duration::from_secs_f64(decl.respawn_delay));
                    tracing::info!("[{}] respawning", decl.label());
                })?,
        );
    }
    let mut first_error = None;
    for h in handles {
        if let Ok(Err(e)) = h.join() {
            first_error.get_or_insert(e);
        }
    }
    first_error.map_or(Ok(()), Err)
}
