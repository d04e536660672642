//! Training windows (prefix + future, stance prefix, moving windows) and the control table
//! on a small procedural corpus.

use std::path::Path;

use bibo_executor::control_table::{
    control_table, to_heading_frame, window_targets, wrap_angle, CONTROL_COMBINATIONS,
};
use bibo_executor::data::HumanMl3dDir;
use bibo_executor::dataset::{
    window_poses, window_rows, MotionCorpus, WindowCounts, WindowOptions, WindowPoses,
    WindowSampler,
};
use bibo_executor::rng::SeededRng;
use bibo_motion::features::{layout, Pose};
use bibo_motion::FEATURE_DIM;

fn corpus(dir: &Path) -> MotionCorpus {
    let opts = bibo_motion::CorpusOptions {
        clips: 16,
        seed: 3,
        threads: 1,
        captions_per_clip: 2,
    };
    bibo_motion::generate_corpus(&opts, dir).unwrap();
    MotionCorpus::load(&HumanMl3dDir::open(dir).unwrap(), None, 40).unwrap()
}

#[test]
fn windows_are_prefix_then_future_rows_and_stance_prefixes_stand_still() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path());
    let options = WindowOptions {
        stance_fraction: 0.3,
        ..WindowOptions::new(20, 40)
    };
    let sampler = WindowSampler::new(&corpus, options).unwrap();
    let mut rng = SeededRng::new(1);
    let draws: Vec<_> = (0..2000).map(|_| sampler.sample(&mut rng)).collect();
    let stance = draws.iter().filter(|w| w.stance).count() as f64 / draws.len() as f64;
    assert!((stance - 0.3).abs() < 0.04, "stance fraction {stance}");
    for w in draws.iter().take(200) {
        let clip = &corpus.clips[w.clip];
        let rows = window_rows(&corpus, w, 20, 40);
        assert_eq!(rows.len(), 60 * FEATURE_DIM);
        let future = &rows[20 * FEATURE_DIM..];
        assert_eq!(
            future,
            &clip.features[w.start * FEATURE_DIM..(w.start + 40) * FEATURE_DIM]
        );
        if w.stance {
            assert_eq!(w.start, 0);
            let still = clip.stance_row();
            for r in 0..20 {
                let row = &rows[r * FEATURE_DIM..(r + 1) * FEATURE_DIM];
                assert_eq!(row, &still[..]);
                assert!(row[layout::LOCAL_VEL].iter().all(|&v| v == 0.0));
                assert_eq!(row[layout::ROOT_HEIGHT], clip.row(0)[layout::ROOT_HEIGHT]);
            }
        } else {
            assert!(w.start >= 20);
            assert_eq!(
                &rows[..20 * FEATURE_DIM],
                &clip.features[(w.start - 20) * FEATURE_DIM..w.start * FEATURE_DIM]
            );
        }
    }
}

#[test]
fn moving_windows_travel_and_are_drawn_as_often_as_asked() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path());
    let options = WindowOptions {
        stance_fraction: 0.0,
        moving_fraction: 1.0,
        arriving_fraction: 0.0,
        ..WindowOptions::new(20, 40)
    };
    let sampler = WindowSampler::new(&corpus, options).unwrap();
    let WindowCounts {
        regular, moving, ..
    } = sampler.counts();
    assert!(moving > 0 && moving < regular, "{moving} of {regular}");
    let mut rng = SeededRng::new(2);
    for _ in 0..300 {
        let w = sampler.sample(&mut rng);
        let t = window_targets(&window_poses(&corpus, &w, 40));
        let travel = (t.location[0].powi(2) + t.location[1].powi(2)).sqrt();
        assert!(travel >= 0.5, "window {w:?} travels {travel} m");
    }
}

#[test]
fn arriving_windows_walk_in_and_end_standing_still() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path());
    let options = WindowOptions {
        stance_fraction: 0.0,
        arriving_fraction: 1.0,
        ..WindowOptions::new(20, 40)
    };
    let sampler = WindowSampler::new(&corpus, options).unwrap();
    let n = sampler.counts();
    assert!(n.arriving > 0 && n.arriving < n.regular, "{n:?}");
    let mut rng = SeededRng::new(3);
    for _ in 0..300 {
        let w = sampler.sample(&mut rng);
        let joints = &corpus.clips[w.clip].joints;
        let (before, at) = (joints[w.start - 20][0], joints[w.start - 1][0]);
        let prefix_travel = (at[0] - before[0]).hypot(at[2] - before[2]);
        assert!(
            prefix_travel >= 0.5,
            "window {w:?}: prefix travels {prefix_travel} m"
        );
        let (a, b) = (joints[w.start + 30][0], joints[w.start + 39][0]);
        let end_travel = (b[0] - a[0]).hypot(b[2] - a[2]);
        assert!(
            end_travel < 0.05,
            "window {w:?}: still moves {end_travel} m at the end"
        );
    }
}

#[test]
fn the_control_table_has_sixty_distinct_combinations_covering_every_signal() {
    let table = control_table();
    assert_eq!(table.len(), CONTROL_COMBINATIONS);
    let distinct: std::collections::HashSet<_> = table.iter().collect();
    assert_eq!(distinct.len(), 60);
    assert!(table.iter().all(|c| !(c.location && c.key_joints[0])));
    assert!(table.iter().any(|c| c.location && !c.facing && !c.speed));
    for j in 0..6 {
        assert!(
            table.iter().any(|c| c.key_joints[j]),
            "joint {j} never given"
        );
    }
    let with_location = table.iter().filter(|c| c.location).count();
    assert_eq!(with_location, 28);
}

/// A stick pose with its pelvis at (x, 0.9, z) facing yaw `yaw` (0 = +Z, π/2 = +X).
fn pose_at(x: f32, z: f32, yaw: f32) -> Pose {
    let mut p = [[x, 0.9, z]; 22];
    let (lx, lz) = (yaw.cos(), -yaw.sin());
    for (j, w) in [(1usize, 0.1f32), (2, -0.1), (16, 0.18), (17, -0.18)] {
        p[j] = [x + lx * w, 1.0, z + lz * w];
    }
    p[15] = [x + yaw.sin() * 0.1, 1.6, z + yaw.cos() * 0.1]; // head, a little forward
    p
}

#[test]
fn targets_are_the_future_relative_to_the_root_at_the_end_of_the_prefix() {
    // Start at (1, 2) facing 30° left of +Z; walk 2 m straight ahead in 2 s while turning
    // 45° further left.
    let (x0, z0, yaw0) = (1.0f32, 2.0f32, 30f32.to_radians());
    let reference = pose_at(x0, z0, yaw0);
    let future: Vec<Pose> = (1..=40)
        .map(|i| {
            let d = 2.0 * i as f32 / 40.0;
            let yaw = yaw0 + 45f32.to_radians() * i as f32 / 40.0;
            pose_at(x0 + d * yaw0.sin(), z0 + d * yaw0.cos(), yaw)
        })
        .collect();
    let t = window_targets(&WindowPoses {
        reference: &reference,
        future: &future,
    });
    assert!(
        (t.location[0] - 2.0).abs() < 1e-4 && t.location[1].abs() < 1e-4,
        "{:?}",
        t.location
    );
    assert!((t.facing - 45f32.to_radians()).abs() < 1e-4, "{}", t.facing);
    assert!((t.speed - 1.0).abs() < 1e-4, "{}", t.speed);
    // Head: 0.1 m ahead of the final pelvis along the final facing (45° left of forward).
    let head = t.key_joints[1];
    let a = 45f32.to_radians();
    assert!((head[0] - (2.0 + 0.1 * a.cos())).abs() < 1e-4, "{head:?}");
    assert!((head[1] - 0.1 * a.sin()).abs() < 1e-4, "{head:?}");
    assert!((head[2] - 1.6).abs() < 1e-6);
    // A point to the reference's left (+X in HumanML3D at yaw 0) is +Y.
    let left = to_heading_frame(&pose_at(0.0, 0.0, 0.0), [1.0, 0.0, 0.0]);
    assert!((left[1] - 1.0).abs() < 1e-6 && left[0].abs() < 1e-6);
    assert!((wrap_angle(3.5 * std::f32::consts::PI) + 0.5 * std::f32::consts::PI).abs() < 1e-5);
}

#[test]
fn a_combination_passes_exactly_its_signals() {
    let reference = pose_at(0.0, 0.0, 0.0);
    let future = vec![pose_at(0.0, 1.0, 0.2); 40];
    let t = window_targets(&WindowPoses {
        reference: &reference,
        future: &future,
    });
    for combo in control_table() {
        let c = combo.apply(&t);
        assert_eq!(c.location.is_some(), combo.location);
        assert_eq!(c.facing, combo.facing.then_some(t.facing));
        assert_eq!(c.speed.is_some(), combo.speed);
        for j in 0..6 {
            assert_eq!(
                c.key_joints[j],
                combo.key_joints[j].then_some(t.key_joints[j])
            );
        }
    }
}

#[test]
fn a_mixture_draws_each_source_by_its_weight_and_one_source_samples_as_before() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path());
    let n = corpus.clips.len();
    let half = n / 2;
    let options = WindowOptions::new(20, 40);
    // One source, weighted or not, draws exactly what the plain sampler draws.
    let plain = WindowSampler::new(&corpus, options.clone()).unwrap();
    let one = WindowSampler::mixture(&corpus, options.clone(), &[(0..n, Some(5.0))]).unwrap();
    let (mut a, mut b) = (SeededRng::new(4), SeededRng::new(4));
    for _ in 0..500 {
        assert_eq!(plain.sample(&mut a), one.sample(&mut b));
    }
    // Two halves at 3:1: three quarters of the windows come from the first.
    let mixed = WindowSampler::mixture(
        &corpus,
        options.clone(),
        &[(0..half, Some(3.0)), (half..n, Some(1.0))],
    )
    .unwrap();
    assert_eq!(
        mixed.counts(),
        plain.counts(),
        "the pools cover the same windows"
    );
    let mut rng = SeededRng::new(9);
    let draws = 8000;
    let first = (0..draws)
        .filter(|_| mixed.sample(&mut rng).clip < half)
        .count() as f64
        / draws as f64;
    assert!((first - 0.75).abs() < 0.02, "first source's share {first}");
    // Unweighted sources share in proportion to their windows, as one corpus does.
    let left = WindowSampler::mixture(&corpus, options.clone(), &[(0..half, None)]).unwrap();
    let expected = {
        let c = left.counts();
        let all = plain.counts();
        (c.regular + c.stance) as f64 / (all.regular + all.stance) as f64
    };
    let natural = WindowSampler::mixture(
        &corpus,
        options.clone(),
        &[(0..half, None), (half..n, None)],
    )
    .unwrap();
    let first = (0..draws)
        .filter(|_| natural.sample(&mut rng).clip < half)
        .count() as f64
        / draws as f64;
    assert!(
        (first - expected).abs() < 0.02,
        "first source's share {first}, its windows' {expected}"
    );
    // A weight that is not a positive number, or a source without windows, is named.
    for bad in [0.0, -1.0, f64::NAN] {
        let err = WindowSampler::mixture(
            &corpus,
            options.clone(),
            &[(0..half, Some(1.0)), (half..n, Some(bad))],
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("source 2") && err.contains("weight"), "{err}");
    }
    let err = WindowSampler::mixture(&corpus, options, &[(0..n, None), (n..n, None)])
        .unwrap_err()
        .to_string();
    assert!(err.contains("source 2") && err.contains("rows"), "{err}");
}
