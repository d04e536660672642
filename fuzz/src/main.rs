//! The stable fuzzer: `bibo_fuzz <target>|all [--seconds N] [--seed S] [--max-len BYTES]
//! [--hang-ms MS] [--mem-mb MB]`.
//!
//! A deterministic seeded loop mutates the target's corpus (`corpus/<target>/` and
//! `regressions/<target>/`) and feeds each input to the target. Findings are saved under
//! `artifacts/<target>/`:
//! - a panic (caught with `catch_unwind`; one file per panic location, minimised);
//! - a slow input (over `--hang-ms`, default 2000) and a hang (over 10 times that: the
//!   run stops);
//! - a memory blow-up: the heap over `--mem-mb` (default 1024; the allocation is refused
//!   and the run stops) or the process's peak RSS (VmHWM) over it;
//! - an abort (stack overflow, a refused allocation): a signal handler saves the input.
//!
//! `all` runs each target in its own process, one after the other, and prints a table.

use bibo_fuzz::mutate::{mutate, Rng};
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The system allocator, counting live heap bytes and refusing to go over a limit.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static LIMIT: AtomicUsize = AtomicUsize::new(usize::MAX);
static REFUSED: AtomicUsize = AtomicUsize::new(0);

fn reserve(size: usize) -> bool {
    let now = LIVE.fetch_add(size, Relaxed) + size;
    if now > LIMIT.load(Relaxed) {
        LIVE.fetch_sub(size, Relaxed);
        REFUSED.store(size, Relaxed);
        return false;
    }
    PEAK.fetch_max(now, Relaxed);
    true
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !reserve(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc(layout);
        if p.is_null() {
            LIVE.fetch_sub(layout.size(), Relaxed);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !reserve(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc_zeroed(layout);
        if p.is_null() {
            LIVE.fetch_sub(layout.size(), Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        LIVE.fetch_sub(layout.size(), Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() && !reserve(new_size - layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.realloc(ptr, layout, new_size);
        if p.is_null() {
            if new_size > layout.size() {
                LIVE.fetch_sub(new_size - layout.size(), Relaxed);
            }
        } else if new_size < layout.size() {
            LIVE.fetch_sub(layout.size() - new_size, Relaxed);
        }
        p
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

// The input being run, for the abort handler (which may not allocate).
static CUR_PTR: AtomicPtr<u8> = AtomicPtr::new(std::ptr::null_mut());
static CUR_LEN: AtomicUsize = AtomicUsize::new(0);
static ABORT_PATH: AtomicPtr<libc::c_char> = AtomicPtr::new(std::ptr::null_mut());

extern "C" fn on_abort(_: libc::c_int) {
    // Async-signal-safe only: open, write, close, _exit.
    let path = ABORT_PATH.load(Relaxed);
    let (ptr, len) = (CUR_PTR.load(Relaxed), CUR_LEN.load(Relaxed));
    unsafe {
        if !path.is_null() && !ptr.is_null() {
            let fd = libc::open(path, libc::O_WRONLY | libc::O_CREAT | libc::O_TRUNC, 0o644);
            if fd >= 0 {
                libc::write(fd, ptr as *const libc::c_void, len);
                libc::close(fd);
            }
            let msg = b"\nbibo_fuzz: FINDING abort (stack overflow or refused allocation); input saved under artifacts/\n";
            libc::write(2, msg.as_ptr() as *const libc::c_void, msg.len());
        }
        libc::_exit(4);
    }
}

struct Options {
    seconds: f64,
    seed: u64,
    max_len: usize,
    hang_ms: u64,
    mem_mb: usize,
}

fn usage() -> ! {
    let names: Vec<&str> = bibo_fuzz::TARGETS.iter().map(|t| t.0).collect();
    eprintln!(
        "usage: bibo_fuzz <target>|all [--seconds N] [--seed S] [--max-len BYTES] [--hang-ms MS] [--mem-mb MB]\n       bibo_fuzz <target> --replay FILE\ntargets: {}",
        names.join(", ")
    );
    std::process::exit(2)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(which) = args.next() else { usage() };
    let mut opts = Options {
        seconds: 60.0,
        seed: 1,
        max_len: 1 << 20,
        hang_ms: 2000,
        mem_mb: 1024,
    };
    let mut passthrough = Vec::new();
    while let Some(flag) = args.next() {
        let value = args.next().unwrap_or_else(|| usage());
        if flag == "--replay" {
            // Runs the target once on a file, with the default panic message and backtrace.
            let (target, _) = bibo_fuzz::target(&which).unwrap_or_else(|| usage());
            let data = std::fs::read(&value).expect("cannot read the input");
            LIMIT.store(LIVE.load(Relaxed) + (opts.mem_mb << 20), Relaxed);
            target(&data);
            println!("{which}: {value}: no panic");
            bibo_fuzz::remove_scratch();
            return;
        }
        passthrough.push(flag.clone());
        passthrough.push(value.clone());
        let bad = || -> ! {
            eprintln!("bibo_fuzz: bad value '{value}' for {flag}");
            std::process::exit(2)
        };
        match flag.as_str() {
            "--seconds" => opts.seconds = value.parse().unwrap_or_else(|_| bad()),
            "--seed" => opts.seed = value.parse().unwrap_or_else(|_| bad()),
            "--max-len" => opts.max_len = value.parse().unwrap_or_else(|_| bad()),
            "--hang-ms" => opts.hang_ms = value.parse().unwrap_or_else(|_| bad()),
            "--mem-mb" => opts.mem_mb = value.parse().unwrap_or_else(|_| bad()),
            _ => usage(),
        }
    }
    if which == "seed-cdr" {
        // Writes the CDR seeds (real messages) into corpus/cdr/.
        let dir = bibo_fuzz::crate_dir().join("corpus/cdr");
        std::fs::create_dir_all(&dir).expect("cannot create corpus/cdr");
        for (name, data) in bibo_fuzz::cdr_seeds() {
            std::fs::write(dir.join(format!("{name}.cdr")), data).expect("cannot write a seed");
        }
        return;
    }
    if which == "all" {
        run_all(&passthrough);
        return;
    }
    let Some((target, text)) = bibo_fuzz::target(&which) else {
        usage()
    };
    // Run on a thread with the default 2 MiB stack, as the nodes and tests do.
    let code = std::thread::Builder::new()
        .name(which.clone())
        .stack_size(2 << 20)
        .spawn(move || fuzz(&which, target, text, &opts))
        .expect("cannot start the fuzz thread")
        .join()
        .unwrap_or(1);
    bibo_fuzz::remove_scratch();
    std::process::exit(code)
}

fn run_all(passthrough: &[String]) {
    let exe = std::env::current_exe().expect("own path");
    let mut rows = Vec::new();
    for (name, _, _) in bibo_fuzz::TARGETS {
        eprintln!("=== {name}");
        let out = std::process::Command::new(&exe)
            .arg(name)
            .args(passthrough)
            .stderr(std::process::Stdio::inherit())
            .output()
            .expect("cannot run the fuzzer on a target");
        let stdout = String::from_utf8_lossy(&out.stdout);
        print!("{stdout}");
        let summary = stdout
            .lines()
            .rev()
            .find(|l| l.starts_with("SUMMARY"))
            .map(str::to_string)
            .unwrap_or_else(|| format!("SUMMARY target={name} exit={:?}", out.status.code()));
        rows.push(summary);
    }
    println!("\n{}", rows.join("\n"));
}

fn hash(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

fn vm_hwm_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

fn save(dir: &Path, kind: &str, data: &[u8]) -> PathBuf {
    std::fs::create_dir_all(dir).expect("cannot create the artifacts directory");
    let path = dir.join(format!("{kind}-{:016x}", hash(data)));
    std::fs::write(&path, data).expect("cannot save a finding");
    path
}

thread_local! {
    static LAST_PANIC: std::cell::RefCell<Option<(String, String)>> = const { std::cell::RefCell::new(None) };
}

/// Runs the target on `data`; the panic's (location, message) when it panics.
fn run_one(target: bibo_fuzz::Target, data: &[u8]) -> Option<(String, String)> {
    match std::panic::catch_unwind(AssertUnwindSafe(|| target(data))) {
        Ok(()) => None,
        Err(_) => Some(
            LAST_PANIC
                .with(|p| p.borrow_mut().take())
                .unwrap_or_else(|| ("?".into(), "?".into())),
        ),
    }
}

/// The smallest input found (greedy chunk removal) that still panics at `location`.
fn minimise(target: bibo_fuzz::Target, data: &[u8], location: &str) -> Vec<u8> {
    let mut best = data.to_vec();
    let started = Instant::now();
    let mut chunk = best.len() / 2;
    while chunk >= 1 && started.elapsed() < Duration::from_secs(20) {
        let mut i = 0;
        while i + chunk <= best.len() && started.elapsed() < Duration::from_secs(20) {
            let mut candidate = best.clone();
            candidate.drain(i..i + chunk);
            match run_one(target, &candidate) {
                Some((loc, _)) if loc == location => best = candidate,
                _ => i += chunk,
            }
        }
        chunk /= 2;
    }
    best
}

struct Shared {
    current: Mutex<Vec<u8>>,
    started_ns: AtomicU64,
    exec: AtomicU64,
    done: AtomicBool,
}

fn fuzz(name: &str, target: bibo_fuzz::Target, text: bool, opts: &Options) -> i32 {
    let root = bibo_fuzz::crate_dir();
    let artifacts = root.join("artifacts").join(name);
    let mut corpus: Vec<Vec<u8>> = Vec::new();
    for dir in ["corpus", "regressions"] {
        for f in bibo_fuzz::files_in(&root.join(dir).join(name)) {
            corpus.push(std::fs::read(&f).expect("cannot read a corpus file"));
        }
    }
    if corpus.is_empty() {
        eprintln!(
            "bibo_fuzz: no corpus under {}",
            root.join("corpus").join(name).display()
        );
        return 2;
    }
    std::fs::create_dir_all(&artifacts).expect("cannot create the artifacts directory");
    let abort_path = std::ffi::CString::new(
        artifacts
            .join(format!("abort-{}", std::process::id()))
            .display()
            .to_string(),
    )
    .expect("no NUL in the path");
    ABORT_PATH.store(abort_path.into_raw(), Relaxed);
    unsafe {
        libc::signal(
            libc::SIGABRT,
            on_abort as extern "C" fn(libc::c_int) as libc::sighandler_t,
        );
    }
    std::panic::set_hook(Box::new(|info| {
        let location = info
            .location()
            .map(|l| format!("{}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        LAST_PANIC.with(|p| *p.borrow_mut() = Some((location, message)));
    }));

    // The seeds first: every one must pass before mutating.
    let mut findings: BTreeMap<String, String> = BTreeMap::new();
    let mut execs: u64 = 0;
    for seed in &corpus {
        if let Some((loc, msg)) = run_one(target, seed) {
            let path = save(&artifacts, "crash", seed);
            println!(
                "FINDING panic (a corpus seed) at {loc}: {msg} -> {}",
                path.display()
            );
            findings.insert(loc, msg);
        }
        execs += 1;
    }
    let heap_after_seeds = LIVE.load(Relaxed);
    LIMIT.store(heap_after_seeds + (opts.mem_mb << 20), Relaxed);

    let shared = Arc::new(Shared {
        current: Mutex::new(Vec::new()),
        started_ns: AtomicU64::new(0),
        exec: AtomicU64::new(0),
        done: AtomicBool::new(false),
    });
    let clock = Instant::now();
    let watchdog = {
        let shared = shared.clone();
        let artifacts = artifacts.clone();
        let hang_ms = opts.hang_ms;
        let mem_kib = (opts.mem_mb as u64) << 10;
        std::thread::spawn(move || {
            let mut reported_slow = u64::MAX;
            let mut hwm_reported = false;
            let mut slow = Vec::new();
            let mut tick = 0u64;
            while !shared.done.load(Relaxed) {
                std::thread::sleep(Duration::from_millis(50));
                tick += 1;
                let start = shared.started_ns.load(Relaxed);
                let exec = shared.exec.load(Relaxed);
                if start != 0 {
                    let ms = (clock.elapsed().as_nanos() as u64).saturating_sub(start) / 1_000_000;
                    if ms > hang_ms && reported_slow != exec {
                        reported_slow = exec;
                        let data = shared.current.lock().unwrap().clone();
                        let path = save(&artifacts, "slow", &data);
                        println!(
                            "FINDING slow input (over {hang_ms} ms) -> {}",
                            path.display()
                        );
                        slow.push(path);
                    }
                    if ms > 10 * hang_ms {
                        let data = shared.current.lock().unwrap().clone();
                        let path = save(&artifacts, "hang", &data);
                        println!(
                            "FINDING hang (over {} ms, stopping) -> {}",
                            10 * hang_ms,
                            path.display()
                        );
                        println!(
                            "SUMMARY target={} stopped=hang",
                            artifacts.file_name().unwrap().to_string_lossy()
                        );
                        std::process::exit(3);
                    }
                }
                if tick % 20 == 0 && !hwm_reported && vm_hwm_kib() > mem_kib {
                    hwm_reported = true;
                    let data = shared.current.lock().unwrap().clone();
                    let path = save(&artifacts, "rss", &data);
                    println!(
                        "FINDING peak RSS {} MiB over the limit -> {} (the input running then)",
                        vm_hwm_kib() >> 10,
                        path.display()
                    );
                }
            }
            slow.len()
        })
    };

    let mut rng = Rng::new(opts.seed);
    let deadline = Duration::from_secs_f64(opts.seconds);
    let mut last_report = Instant::now();
    let mut slowest = Duration::ZERO;
    let mut total_bytes: u64 = 0;
    println!(
        "bibo_fuzz: {name}: {} seeds, {:.0} s, seed {}",
        corpus.len(),
        opts.seconds,
        opts.seed
    );
    while clock.elapsed() < deadline {
        let input = mutate(&mut rng, &corpus, text, opts.max_len);
        total_bytes += input.len() as u64;
        {
            let mut cur = shared.current.lock().unwrap();
            cur.clone_from(&input);
            CUR_PTR.store(cur.as_mut_ptr(), Relaxed);
            CUR_LEN.store(cur.len(), Relaxed);
        }
        shared.exec.store(execs, Relaxed);
        let t0 = Instant::now();
        shared
            .started_ns
            .store((clock.elapsed().as_nanos() as u64).max(1), Relaxed);
        let outcome = run_one(target, &input);
        shared.started_ns.store(0, Relaxed);
        slowest = slowest.max(t0.elapsed());
        execs += 1;
        if let Some((loc, msg)) = outcome {
            if !findings.contains_key(&loc) {
                let small = minimise(target, &input, &loc);
                let path = save(&artifacts, "crash", &small);
                println!(
                    "FINDING panic at {loc}: {msg} -> {} ({} bytes, from {})",
                    path.display(),
                    small.len(),
                    input.len()
                );
                findings.insert(loc, msg);
            }
        }
        if last_report.elapsed() > Duration::from_secs(30) {
            last_report = Instant::now();
            let s = clock.elapsed().as_secs_f64();
            println!(
                "#{execs} {:.0} s {:.0} exec/s heap peak {} MiB rss peak {} MiB panics {}",
                s,
                execs as f64 / s,
                PEAK.load(Relaxed) >> 20,
                vm_hwm_kib() >> 10,
                findings.len()
            );
        }
    }
    shared.done.store(true, Relaxed);
    let slow = watchdog.join().unwrap_or(0);
    let secs = clock.elapsed().as_secs_f64();
    println!(
        "SUMMARY target={name} seconds={secs:.0} execs={execs} execs_per_s={:.0} mean_input_bytes={} slowest_ms={} heap_peak_mib={} rss_peak_mib={} panics={} slow={slow} refused_alloc={}",
        execs as f64 / secs,
        total_bytes / execs.max(1),
        slowest.as_millis(),
        PEAK.load(Relaxed) >> 20,
        vm_hwm_kib() >> 10,
        findings.len(),
        REFUSED.load(Relaxed),
    );
    for (loc, msg) in &findings {
        println!("  panic at {loc}: {msg}");
    }
    i32::from(!findings.is_empty() || slow > 0)
}
