//! A* on a 512×512 map of the test living room, and the same query through pyastar2d.
//!
//! `cargo bench -p bibo_navigator --bench astar`. The pyastar2d comparison runs when
//! `.venv/bin/python` at the workspace root (or `$BIBO_PYTHON`) has pyastar2d and numpy.

#[path = "../tests/scenes/mod.rs"]
mod scenes;

use std::path::{Path as FsPath, PathBuf};
use std::process::Command;
use std::time::Instant;

use bibo_navigator::astar::{CostGrid, SearchGrid};
use bibo_navigator::simplify::simplify_path;
use bibo_navigator::{Navigator, NavigatorParams};
use criterion::{criterion_group, criterion_main, Criterion};

const START: [f32; 2] = [-2.6, -1.9];
const GOAL: [f32; 2] = [2.6, 2.1];

fn navigator() -> Navigator {
    Navigator::new(&scenes::living_room(), &NavigatorParams::default()).expect("test room maps")
}

/// Algorithm 1's costs divided by α: the smallest weight is 1, as pyastar2d requires.
fn weights_grid(nav: &Navigator) -> CostGrid {
    let alpha = nav.params().repulsion_ratio;
    CostGrid {
        side: nav.cost_grid().side,
        cost: nav.cost_grid().cost.iter().map(|c| c / alpha).collect(),
    }
}

fn query_cells(nav: &Navigator) -> (usize, usize) {
    let frame = nav.map().frame();
    (frame.cell_at(START).unwrap(), frame.cell_at(GOAL).unwrap())
}

/// 40 pairs of free cells drawn uniformly over the room (fixed seed), to show the search on
/// queries other than the corner-to-corner one, which suits the landmarks best.
fn random_queries(nav: &Navigator) -> Vec<(usize, usize)> {
    let mut seed = 12345u64;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 40) as f32 / (1u64 << 24) as f32
    };
    let frame = nav.map().frame();
    let mut pairs = Vec::new();
    while pairs.len() < 40 {
        let p = [uniform() * 5.8 - 2.9, uniform() * 4.8 - 2.4];
        let q = [uniform() * 5.8 - 2.9, uniform() * 4.8 - 2.4];
        if let (Some(a), Some(b)) = (frame.cell_at(p), frame.cell_at(q)) {
            if nav.map().is_free_at(p) && nav.map().is_free_at(q) {
                pairs.push((a, b));
            }
        }
    }
    pairs
}

fn benches(c: &mut Criterion) {
    let room = scenes::living_room();
    let params = NavigatorParams::default();
    c.bench_function("map_build_512", |b| {
        b.iter(|| Navigator::new(&room, &params).unwrap())
    });
    let nav = navigator();
    c.bench_function("search_grid_build_512", |b| {
        b.iter(|| SearchGrid::new(nav.cost_grid()))
    });
    c.bench_function("search_grid_landmarks_build_512", |b| {
        b.iter(|| SearchGrid::with_landmarks(nav.cost_grid()))
    });
    let (start, goal) = query_cells(&nav);
    let alpha = params.repulsion_ratio;
    let octile_only = SearchGrid::new(nav.cost_grid());
    c.bench_function("astar_algorithm1_costs_octile_512", |b| {
        b.iter(|| octile_only.astar(start, goal, alpha).unwrap())
    });
    c.bench_function("astar_algorithm1_costs_512", |b| {
        b.iter(|| nav.search_grid().astar(start, goal, alpha).unwrap())
    });
    let pairs = random_queries(&nav);
    for (name, grid) in [
        ("astar_random40_octile_512", &octile_only),
        ("astar_random40_512", nav.search_grid()),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                for &(a, z) in &pairs {
                    grid.astar(a, z, alpha);
                }
            })
        });
    }
    let weights = weights_grid(&nav);
    let weights_octile = SearchGrid::new(&weights);
    let weights_landmarks = SearchGrid::with_landmarks(&weights);
    c.bench_function("astar_weights_grid_octile_512", |b| {
        b.iter(|| weights_octile.astar(start, goal, 1.0).unwrap())
    });
    c.bench_function("astar_weights_grid_512", |b| {
        b.iter(|| weights_landmarks.astar(start, goal, 1.0).unwrap())
    });
    let cells = nav.search_grid().astar(start, goal, alpha).unwrap();
    let frame = nav.map().frame();
    let tolerance = params.simplify_tolerance as f64 / frame.cell_size;
    c.bench_function("simplify_512", |b| {
        b.iter(|| {
            simplify_path(
                &cells,
                nav.map(),
                nav.cost_grid(),
                tolerance,
                params.shortcut_clearance,
            )
        })
    });
    c.bench_function("plan_full_512", |b| {
        b.iter(|| nav.plan(START, GOAL, None).unwrap())
    });
    compare_with_pyastar2d(
        &weights,
        &[
            ("octile heuristic", &weights_octile),
            ("landmark heuristic", &weights_landmarks),
        ],
        start,
        goal,
    );
}

/// Runs the same weights-grid query in Rust, in pyastar2d, and in Rust again, one after the
/// other, so that a change of load during the run shows as a gap between the Rust halves.
/// Rust searches grids prepared once (`SearchGrid`, as `Navigator::new` does per scene: with
/// and without the landmark heuristic); pyastar2d gets the numpy array, as its callers
/// would hold it.
fn compare_with_pyastar2d(
    weights: &CostGrid,
    prepared: &[(&str, &SearchGrid)],
    start: usize,
    goal: usize,
) {
    let root = FsPath::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let python = std::env::var_os("BIBO_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join(".venv/bin/python"));
    if !python.exists() {
        println!("pyastar2d comparison skipped: no {}", python.display());
        return;
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench-astar");
    std::fs::create_dir_all(&dir).expect("bench dir");
    let bytes: Vec<u8> = weights.cost.iter().flat_map(|w| w.to_le_bytes()).collect();
    std::fs::write(dir.join("weights.f32"), bytes).expect("write weights");
    let side = weights.side;
    let repeats = 50;
    let query = format!(
        "{side} {} {} {} {} {repeats}",
        start / side,
        start % side,
        goal / side,
        goal % side
    );
    std::fs::write(dir.join("query.txt"), query).expect("write query");

    // Median seconds and path cells of each prepared grid.
    let time_rust = || {
        prepared
            .iter()
            .map(|(_, grid)| {
                let mut times: Vec<f64> = Vec::with_capacity(repeats);
                let mut cells = 0;
                for _ in 0..repeats {
                    let t0 = Instant::now();
                    cells = grid.astar(start, goal, 1.0).map_or(0, |p| p.len());
                    times.push(t0.elapsed().as_secs_f64());
                }
                times.sort_by(f64::total_cmp);
                (times[repeats / 2], cells)
            })
            .collect::<Vec<_>>()
    };
    let before = time_rust();
    let script = FsPath::new(env!("CARGO_MANIFEST_DIR")).join("benches/pyastar2d_bench.py");
    let out = Command::new(&python).arg(&script).arg(&dir).output();
    let after = time_rust();
    match out {
        Ok(out) if out.status.success() => {
            let line = String::from_utf8_lossy(&out.stdout);
            println!("pyastar2d: {}", line.trim());
            let py_median = line
                .split("\"median_s\": ")
                .nth(1)
                .and_then(|s| s.split(',').next())
                .and_then(|s| s.trim().parse::<f64>().ok());
            for (((name, _), (t_before, cells)), (t_after, _)) in
                prepared.iter().zip(&before).zip(&after)
            {
                let rust = (t_before + t_after) / 2.0;
                println!(
                    "rust astar (weights grid, {name}): median {:.3} ms over {repeats} before \
                     pyastar2d, {:.3} ms over {repeats} after, path {cells} cells",
                    t_before * 1e3,
                    t_after * 1e3
                );
                if let Some(py) = py_median {
                    println!(
                        "ratio pyastar2d / rust ({name}) = {:.2} (pyastar2d median {:.3} ms, \
                         rust mean of the two medians {:.3} ms)",
                        py / rust,
                        py * 1e3,
                        rust * 1e3
                    );
                }
            }
        }
        Ok(out) => println!(
            "pyastar2d comparison failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(e) => println!(
            "pyastar2d comparison failed to start {}: {e}",
            python.display()
        ),
    }
}

criterion_group!(astar_benches, benches);
criterion_main!(astar_benches);
