//! Helpers for tests that drive `bibo` processes over real DDS on loopback.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU16, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// The project's Python with rclpy, rosbags and cyclonedds (scripts/setup-python.sh).
pub fn python() -> PathBuf {
    let py = root().join(".venv/bin/python");
    assert!(
        py.exists(),
        "{} is missing: run scripts/setup-python.sh (the README test command does)",
        py.display()
    );
    py
}

static NEXT: AtomicU16 = AtomicU16::new(0);

/// A DDS domain of its own for one test, so tests running side by side never hear each
/// other. `base` separates test files (each file passes its own).
pub fn domain(base: u16) -> u16 {
    base + NEXT.fetch_add(1, Ordering::SeqCst)
}

/// A `bibo` command on the given domain, loopback only.
pub fn bibo(domain: u16) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bibo"));
    c.current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env_remove("BIBO_DDS_NETWORKS");
    c
}

/// A Python command on the given domain, with DDS kept on loopback.
pub fn python_cmd(domain: u16, script: &str) -> Command {
    let mut c = Command::new(python());
    c.current_dir(root())
        .arg(root().join("tests/python").join(script))
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("PYTHONUNBUFFERED", "1");
    c
}

/// A background process that is stopped (SIGINT, then SIGKILL) when dropped, with its
/// stderr lines collected.
pub struct Proc {
    pub child: Child,
    lines: mpsc::Receiver<String>,
    pub seen: Vec<String>,
}

impl Proc {
    /// Starts `cmd` with stdout and stderr captured (stdout lines are prefixed `out: `).
    pub fn spawn(mut cmd: Command) -> Proc {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (tx, rx) = mpsc::channel();
        let out = child.stdout.take().unwrap();
        let err = child.stderr.take().unwrap();
        let tx2 = tx.clone();
        std::thread::spawn(move || {
            for l in BufReader::new(out).lines().map_while(Result::ok) {
                let _ = tx2.send(format!("out: {l}"));
            }
        });
        std::thread::spawn(move || {
            for l in BufReader::new(err).lines().map_while(Result::ok) {
                let _ = tx.send(l);
            }
        });
        Proc {
            child,
            lines: rx,
            seen: Vec::new(),
        }
    }

    /// Waits for a line containing `needle`; panics with everything seen on timeout.
    pub fn wait_for(&mut self, needle: &str, timeout: Duration) -> String {
        let deadline = Instant::now() + timeout;
        if let Some(l) = self.seen.iter().find(|l| l.contains(needle)) {
            return l.clone();
        }
        while let Some(left) = deadline.checked_duration_since(Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(l) => {
                    self.seen.push(l.clone());
                    if l.contains(needle) {
                        return l;
                    }
                }
                Err(_) => break,
            }
        }
        panic!(
            "no line containing {needle:?} within {timeout:?}; saw:\n{}",
            self.seen.join("\n")
        );
    }

    /// Collects the lines printed within `window` into `seen` (for a failure message).
    pub fn drain(&mut self, window: Duration) {
        let deadline = Instant::now() + window;
        while let Some(left) = deadline.checked_duration_since(Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(l) => self.seen.push(l),
                Err(_) => break,
            }
        }
    }

    /// Waits until `n` lines containing `needle` were seen; returns them in order.
    pub fn wait_for_count(&mut self, needle: &str, n: usize, timeout: Duration) -> Vec<String> {
        let deadline = Instant::now() + timeout;
        loop {
            let found: Vec<String> = self
                .seen
                .iter()
                .filter(|l| l.contains(needle))
                .cloned()
                .collect();
            if found.len() >= n {
                return found;
            }
            let Some(left) = deadline.checked_duration_since(Instant::now()) else {
                break;
            };
            match self.lines.recv_timeout(left) {
                Ok(l) => self.seen.push(l),
                Err(_) => break,
            }
        }
        panic!(
            "fewer than {n} lines containing {needle:?} within {timeout:?}; saw:\n{}",
            self.seen.join("\n")
        );
    }

    /// Sends SIGINT and waits for the exit status.
    pub fn interrupt(&mut self, timeout: Duration) -> std::process::ExitStatus {
        signal(self.child.id(), libc::SIGINT);
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("process {} ignored SIGINT for {timeout:?}", self.child.id());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            signal(self.child.id(), libc::SIGINT);
            std::thread::sleep(Duration::from_millis(300));
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Sends a signal to a process.
pub fn signal(pid: u32, sig: i32) {
    // SAFETY: kill(2) on a pid this test started; no memory is touched.
    unsafe {
        libc::kill(pid as libc::pid_t, sig);
    }
}

/// A fresh, empty temp directory for one test of this process.
pub fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bibo_test_{name}_{}", std::process::id()));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs a command to completion with a time limit.
pub fn run(mut cmd: Command, timeout: Duration) -> Output {
    let child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(timeout) {
        Ok(out) => out.unwrap(),
        Err(_) => {
            signal(pid, libc::SIGKILL);
            panic!("command did not finish within {timeout:?}");
        }
    }
}

/// stdout and stderr of an output, for assertion messages.
pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Publishes an instruction with `bibo topic pub`.
pub fn instruct(domain: u16, text: &str) {
    let mut c = bibo(domain);
    c.args([
        "topic",
        "pub",
        "/instruction",
        "std_msgs/msg/String",
        &format!("{{data: \"{text}\"}}"),
        "--wait-matched",
        "10",
    ]);
    let out = run(c, Duration::from_secs(30));
    assert!(out.status.success(), "pub failed: {}", self::text(&out));
}

/// Starts `bibo topic echo` for `n` JSON messages on `topic`.
pub fn echo(domain: u16, topic: &str, n: u32) -> Proc {
    let mut c = bibo(domain);
    c.args([
        "topic",
        "echo",
        topic,
        "-n",
        &n.to_string(),
        "--format",
        "json",
        "--timeout",
        "40",
    ]);
    Proc::spawn(c)
}

/// Publishes `text` until `listener` (an echo of a reply topic) prints a line containing
/// `expect`: discovery of the reply path can lag behind the first publish.
pub fn instruct_until(domain: u16, text: &str, listener: &mut Proc, expect: &str) -> String {
    for _ in 0..6 {
        instruct(domain, text);
        let deadline = Instant::now() + Duration::from_secs(3);
        while Instant::now() < deadline {
            if let Some(l) = listener
                .seen
                .iter()
                .find(|l| l.starts_with("out: ") && l.contains(expect))
            {
                return l.clone();
            }
            if let Ok(l) = listener.lines.recv_timeout(Duration::from_millis(100)) {
                listener.seen.push(l);
            }
        }
    }
    panic!(
        "no reply containing {expect:?}; listener saw:\n{}",
        listener.seen.join("\n")
    );
}

/// The messages on `topic` of the bag in `dir`, decoded, in recorded order.
pub fn bag_messages<T: bibo_msgs::RosMessage>(dir: &Path, topic: &str) -> Vec<T> {
    bibo::bag::BagReader::open(dir)
        .unwrap()
        .messages()
        .unwrap()
        .into_iter()
        .filter(|m| m.topic == topic)
        .map(|m| bibo_msgs::cdr::decode(&m.data).unwrap())
        .collect()
}

/// The test's own DDS participant named `name` on `domain`, loopback only (not through
/// `ROS_DOMAIN_ID`: tests of one binary run in parallel threads of one process).
pub fn test_node(name: &str, domain: u16) -> bibo_runtime::BiboNode {
    let dds = bibo_runtime::context::DdsConfig {
        domain_id: domain,
        networks: vec![std::net::Ipv4Addr::LOCALHOST],
    };
    let args = bibo_runtime::NodeArgs::default();
    bibo_runtime::BiboNode::on(name, &args, bibo_runtime::Shutdown::new(), &dds).unwrap()
}

/// An HTTP server on 127.0.0.1 that accepts every connection and never answers (a VLM
/// endpoint that hangs); the connections are held until it is dropped.
pub struct HangServer {
    pub port: u16,
    accepted: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl HangServer {
    pub fn start() -> HangServer {
        use std::sync::atomic::{AtomicBool, AtomicUsize};
        use std::sync::Arc;
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        listener.set_nonblocking(true).unwrap();
        let port = listener.local_addr().unwrap().port();
        let accepted = Arc::new(AtomicUsize::new(0));
        let stop = Arc::new(AtomicBool::new(false));
        let (count, stopping) = (accepted.clone(), stop.clone());
        std::thread::spawn(move || {
            let mut held = Vec::new();
            while !stopping.load(Ordering::SeqCst) {
                match listener.accept() {
                    Ok((s, _)) => {
                        held.push(s);
                        count.fetch_add(1, Ordering::SeqCst);
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(5)),
                }
            }
        });
        HangServer {
            port,
            accepted,
            stop,
        }
    }

    /// `http://127.0.0.1:PORT/v1`.
    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/v1", self.port)
    }

    /// Connections accepted so far.
    pub fn accepted(&self) -> usize {
        self.accepted.load(Ordering::SeqCst)
    }
}

impl Drop for HangServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}
