//! Runs a launch file's nodes: as child processes with prefixed logs and respawn, or as
//! threads of this process (`--in-process`).

use super::cpu::process_cpu_time;
use super::file::{LaunchFile, NodeDecl};
use crate::nodes;
use bibo_runtime::{BiboNode, Shutdown};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long children get to stop after SIGTERM before they are killed.
const STOP_GRACE: Duration = Duration::from_secs(5);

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
