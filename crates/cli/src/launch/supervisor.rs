//! Runs a launch file's nodes: as child processes with prefixed logs and respawn, or as
//! threads of this process (`--in-process`).

use super::file::{LaunchFile, NodeDecl};
use crate::nodes;
use bibo_runtime::{BiboNode, Shutdown};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How long children get to stop after SIGTERM before they are killed.
const STOP_GRACE: Duration = Duration::from_secs(5);

/// One supervised node process.
struct Supervised {
    decl: NodeDecl,
    child: Option<Child>,
    restart_at: Option<Instant>,
    starts: u32,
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
fn forward(label: String, stream: impl std::io::Read + Send + 'static, to_stderr: bool) {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines().map_while(Result::ok) {
            if to_stderr {
                eprintln!("[{label}] {line}");
            } else {
                println!("[{label}] {line}");
            }
        }
    });
}

fn spawn(s: &mut Supervised) -> anyhow::Result<()> {
    let label = s.decl.label();
    let mut child = command_for(&s.decl)?
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| anyhow::anyhow!("cannot start node '{label}' ({}): {e}", s.decl.exec))?;
    if let Some(out) = child.stdout.take() {
        forward(label.clone(), out, false);
    }
    if let Some(err) = child.stderr.take() {
        forward(label.clone(), err, true);
    }
    s.starts += 1;
    eprintln!(
        "[launch] started {label} (pid {}, start #{})",
        child.id(),
        s.starts
    );
    s.child = Some(child);
    Ok(())
}

/// Runs every node as a child process until Ctrl-C, or until all have exited for good.
/// Returns how many node processes ended with a failure status.
pub fn run_processes(launch: &LaunchFile, shutdown: &Shutdown) -> anyhow::Result<u32> {
    let mut procs: Vec<Supervised> = launch
        .nodes
        .iter()
        .map(|d| Supervised {
            decl: d.clone(),
            child: None,
            restart_at: None,
            starts: 0,
        })
        .collect();
    for p in &mut procs {
        spawn(p)?;
    }
    let mut failures = 0;
    while !shutdown.requested() {
        let mut alive = 0;
        for p in &mut procs {
            if let Some(child) = &mut p.child {
                match child.try_wait()? {
                    None => alive += 1,
                    Some(status) => {
                        let label = p.decl.label();
                        eprintln!("[launch] {label} exited ({status})");
                        if !status.success() {
                            failures += 1;
                        }
                        p.child = None;
                        if p.decl.respawn {
                            p.restart_at = Some(
                                Instant::now() + Duration::from_secs_f64(p.decl.respawn_delay),
                            );
                        }
                    }
                }
            }
            if p.restart_at.is_some_and(|t| Instant::now() >= t) {
                p.restart_at = None;
                eprintln!("[launch] respawning {}", p.decl.label());
                spawn(p)?;
                alive += 1;
            } else if p.restart_at.is_some() {
                alive += 1;
            }
        }
        if alive == 0 {
            eprintln!("[launch] all nodes exited");
            return Ok(failures);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    stop_all(&mut procs);
    Ok(failures)
}

/// SIGTERM to every child, then SIGKILL to those still running after the grace period.
fn stop_all(procs: &mut [Supervised]) {
    for p in procs.iter_mut() {
        if let Some(child) = &p.child {
            // SAFETY: kill(2) on a pid we own; no memory is touched.
            unsafe {
                libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
            }
        }
    }
    let deadline = Instant::now() + STOP_GRACE;
    for p in procs.iter_mut() {
        if let Some(child) = &mut p.child {
            while Instant::now() < deadline {
                if let Ok(Some(_)) = child.try_wait() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            if let Ok(None) = child.try_wait() {
                eprintln!(
                    "[launch] {} did not stop in {:?}; killing it",
                    p.decl.label(),
                    STOP_GRACE
                );
                let _ = child.kill();
            }
            let _ = child.wait();
        }
    }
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
