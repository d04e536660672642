//! Every target over every corpus seed and every regression input: none may panic, take
//! seconds or allocate a gigabyte. This is what `cargo test --workspace` runs of the fuzzers
//! (the fuzzing itself is `cargo run -p bibo_fuzz --release -- all`, see docs/fuzzing.md).

use std::alloc::{GlobalAlloc, Layout, System};
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::{Duration, Instant};

/// The system allocator, keeping the peak of live heap bytes.
struct Peak;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Peak {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let now = LIVE.fetch_add(layout.size(), Relaxed) + layout.size();
        PEAK.fetch_max(now, Relaxed);
        System.alloc(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Relaxed);
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() {
            let now = LIVE.fetch_add(new_size - layout.size(), Relaxed) + new_size - layout.size();
            PEAK.fetch_max(now, Relaxed);
        } else {
            LIVE.fetch_sub(layout.size() - new_size, Relaxed);
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static ALLOC: Peak = Peak;

/// Most a single input may take; the hangs the fuzzer found took over 6 s.
const SLOW: Duration = Duration::from_secs(5);
/// Most heap a single input may add; the blow-ups the fuzzer found reserved 1.9 GB or more.
const HEAP: usize = 512 << 20;

#[test]
fn every_target_survives_its_corpus_and_regressions() {
    let root = bibo_fuzz::crate_dir();
    let mut failures = Vec::new();
    let mut count = 0;
    for (name, target, _) in bibo_fuzz::TARGETS {
        let seeds = bibo_fuzz::files_in(&root.join("corpus").join(name));
        assert!(
            !seeds.is_empty(),
            "target {name} has no corpus under fuzz/corpus/{name}"
        );
        let regressions = bibo_fuzz::files_in(&root.join("regressions").join(name));
        for file in seeds.iter().chain(&regressions) {
            let data = std::fs::read(file).unwrap();
            count += 1;
            let before = LIVE.load(Relaxed);
            PEAK.store(before, Relaxed);
            let started = Instant::now();
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| target(&data)));
            let took = started.elapsed();
            let heap = PEAK.load(Relaxed).saturating_sub(before);
            if outcome.is_err() {
                failures.push(format!("{name}: {}: panicked", file.display()));
            } else if took > SLOW {
                failures.push(format!("{name}: {}: took {took:?}", file.display()));
            } else if heap > HEAP {
                failures.push(format!(
                    "{name}: {}: {} MiB of heap",
                    file.display(),
                    heap >> 20
                ));
            }
        }
    }
    bibo_fuzz::remove_scratch();
    assert!(
        failures.is_empty(),
        "targets failed on:\n{}",
        failures.join("\n")
    );
    assert!(count > 0);
}

/// The checks added for the fuzzers' findings refuse no real input: the repository's bags
/// read whole, its launch and params files pass the nesting check.
#[test]
fn the_repositorys_own_files_still_read() {
    let repo = bibo_fuzz::crate_dir().join("..");
    for entry in std::fs::read_dir(repo.join("bags")).unwrap() {
        let dir = entry.unwrap().path();
        let bag = bibo::bag::BagReader::open(&dir).unwrap();
        let messages = bag.messages().unwrap();
        assert!(!messages.is_empty(), "{}", dir.display());
        assert_eq!(messages.len() as u64, bag.info().message_count);
    }
    let launch = bibo_fuzz::files_in(&repo.join("launch_yaml"));
    for file in launch
        .iter()
        .chain(&bibo_fuzz::files_in(&repo.join("config")))
    {
        let text = std::fs::read_to_string(&file).unwrap();
        bibo_runtime::params::check_nesting(&text).unwrap();
    }
}
