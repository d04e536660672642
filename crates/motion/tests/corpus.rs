//! The procedural corpus: plausibility of every motion kind, determinism, output format.

use std::collections::BTreeSet;
use std::fs;

use bibo_motion::corpus::{generate_clip, generate_corpus, CorpusOptions, Kind};
use bibo_motion::humanml3d::{HumanMl3d, Split, MAX_CLIP_FRAMES, MIN_CLIP_FRAMES};
use bibo_motion::metrics::{measure, posture};

/// The first clip of every kind for seed 3.
fn one_of_each() -> Vec<bibo_motion::corpus::GeneratedClip> {
    let mut seen = BTreeSet::new();
    let mut clips = Vec::new();
    for i in 0..600 {
        let clip = generate_clip(3, i, 5);
        if seen.insert(clip.kind) {
            clips.push(clip);
        }
    }
    assert_eq!(seen.len(), Kind::WEIGHTED.len(), "every kind is sampled");
    clips
}

#[test]
fn every_kind_is_plausible_human_motion() {
    for clip in one_of_each() {
        let stats = measure(&[&clip.joints]);
        let kind = clip.kind;
        let rows = clip.joints.len() - 1;
        assert!(
            (MIN_CLIP_FRAMES..=MAX_CLIP_FRAMES).contains(&rows),
            "{kind:?}: {rows} rows"
        );
        assert!(
            stats.max_bone_spread < 1e-4,
            "{kind:?}: bones stretch by {}",
            stats.max_bone_spread
        );
        assert!(
            stats.skate_ratio < 0.05,
            "{kind:?}: skate ratio {}",
            stats.skate_ratio
        );
        // Running feet accelerate from rest to about twice the body speed within a tenth of
        // a second; everything else stays well below.
        let accel_limit = if kind == Kind::Run { 100.0 } else { 40.0 };
        assert!(
            stats.p95_joint_accel < accel_limit,
            "{kind:?}: p95 acceleration {}",
            stats.p95_joint_accel
        );
        // Feet stay on the ground level: nothing sinks below the planted toes.
        let floor = clip
            .joints
            .iter()
            .flat_map(|p| p.iter().map(|v| v[1]))
            .fold(f32::INFINITY, f32::min);
        assert!(floor > -0.01 && floor < 0.05, "{kind:?}: floor at {floor}");
        assert!(clip.captions.len() >= 5, "{kind:?}: {:?}", clip.captions);
        let post = posture(&[&clip.joints]);
        assert_eq!(
            post.backward_knee_frames, 0,
            "{kind:?}: a knee bends backwards"
        );
        assert!(
            post.max_knee_flexion < 150.0,
            "{kind:?}: knee flexed {}°",
            post.max_knee_flexion
        );
        assert!(
            post.max_elbow_flexion < 150.0,
            "{kind:?}: elbow flexed {}°",
            post.max_elbow_flexion
        );
        // Standing in place, the centre of mass stays over the feet (seated and moving
        // kinds are supported by the seat or balance dynamically).
        let standing = [
            Kind::Idle,
            Kind::Reach,
            Kind::PickUp,
            Kind::Wave,
            Kind::Point,
            Kind::RaiseHands,
            Kind::Squat,
            Kind::Jump,
            Kind::Kick,
            Kind::Punch,
        ];
        if standing.contains(&kind) {
            assert!(
                post.p95_com_outside < 0.08,
                "{kind:?}: COM {} m off the support",
                post.p95_com_outside
            );
        }
        // Every clip starts from a standing prefix: the first 10 frames barely move.
        let still = measure(&[&clip.joints[..10]]);
        assert!(
            still.mean_joint_speed < 0.05,
            "{kind:?}: prefix moves at {}",
            still.mean_joint_speed
        );
    }
}

#[test]
fn walking_moves_at_its_speed_with_planted_feet() {
    let walks: Vec<_> = (0..300)
        .map(|i| generate_clip(11, i, 5))
        .filter(|c| c.kind == Kind::Walk)
        .take(5)
        .collect();
    for clip in &walks {
        let stats = measure(&[&clip.joints]);
        assert!(
            stats.mean_root_speed > 0.1 && stats.mean_root_speed < 1.7,
            "{}",
            stats.mean_root_speed
        );
        assert!(
            stats.grounded_toe_speed < 0.1,
            "grounded toes slide at {}",
            stats.grounded_toe_speed
        );
    }
}

#[test]
fn corpus_is_byte_identical_per_seed_and_loads_back() {
    let base = std::env::temp_dir().join(format!("bibo_corpus_{}", std::process::id()));
    let (a, b, c) = (base.join("a"), base.join("b"), base.join("c"));
    let opts = |seed, threads| CorpusOptions {
        clips: 12,
        seed,
        threads,
        captions_per_clip: 5,
    };
    let report = generate_corpus(&opts(5, 2), &a).unwrap();
    generate_corpus(&opts(5, 1), &b).unwrap();
    generate_corpus(&opts(6, 2), &c).unwrap();
    assert_eq!(report.clips, 12);
    assert_eq!(report.splits.iter().sum::<usize>(), 12);
    let files = |root: &std::path::Path| {
        let mut out = Vec::new();
        for sub in ["new_joints", "new_joint_vecs", "texts", "controls"] {
            let mut names: Vec<_> = fs::read_dir(root.join(sub))
                .unwrap()
                .map(|e| e.unwrap().path())
                .collect();
            names.sort();
            out.extend(names);
        }
        for f in ["Mean.npy", "Std.npy", "train.txt", "val.txt", "test.txt"] {
            out.push(root.join(f));
        }
        out
    };
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(fa.len(), 12 * 4 + 5);
    for (x, y) in fa.iter().zip(&fb) {
        assert_eq!(
            fs::read(x).unwrap(),
            fs::read(y).unwrap(),
            "{} differs",
            x.display()
        );
    }
    let other = fs::read(c.join("new_joints/000000.npy")).unwrap();
    assert_ne!(
        other,
        fs::read(a.join("new_joints/000000.npy")).unwrap(),
        "seeds differ"
    );

    let ds = HumanMl3d::open(&a).unwrap();
    let mut loaded = 0;
    for split in [Split::Train, Split::Val, Split::Test] {
        for clip in ds.load_split(split).unwrap() {
            assert!(clip.captions.len() >= 5);
            assert_eq!(clip.joints.len(), clip.features.rows());
            assert_eq!(clip.controls.frames, clip.joints.len());
            let last = clip.joints.last().unwrap()[0];
            assert_eq!(clip.controls.final_root, last);
            loaded += 1;
        }
    }
    assert_eq!(loaded, 12);
    fs::remove_dir_all(&base).unwrap();
}

#[test]
fn captions_name_the_direction_the_motion_went() {
    use bibo_motion::controls::control_labels;
    let mut checked = 0;
    for i in 0..400 {
        let clip = generate_clip(21, i, 5);
        let labels = control_labels(&clip.joints, &[]).unwrap();
        let text = clip.captions.join(" ");
        let (left, right) = (text.contains("left"), text.contains("right"));
        // Left is +X in the HumanML3D frame of a body starting to face +Z.
        match clip.kind {
            Kind::TurnInPlace => {
                assert!(left != right, "{text}");
                assert_eq!(
                    labels.final_facing[0] > 0.0,
                    left,
                    "{text}: facing {:?}",
                    labels.final_facing
                );
            }
            Kind::WalkSideways => {
                assert_eq!(
                    labels.final_root[0] > 0.2,
                    left,
                    "{text}: ends at {:?}",
                    labels.final_root
                );
                assert_eq!(
                    labels.final_root[0] < -0.2,
                    right,
                    "{text}: ends at {:?}",
                    labels.final_root
                );
            }
            Kind::WalkBackward => assert!(
                labels.final_root[2] < -0.3,
                "{text}: {:?}",
                labels.final_root
            ),
            Kind::Run => assert!(
                labels.final_root[2] > 2.0,
                "{text}: {:?}",
                labels.final_root
            ),
            Kind::Walk => {
                let [x, _, z] = labels.final_root;
                if left || right {
                    // Curves stay under a full circle, so they end on their side.
                    assert_eq!(x > 0.0, left, "{text}: ends at {:?}", labels.final_root);
                } else {
                    assert!(
                        z > 0.5 && x.abs() < 0.2 * z,
                        "{text}: ends at {:?}",
                        labels.final_root
                    );
                }
            }
            _ => continue,
        }
        checked += 1;
    }
    assert!(checked > 30, "only {checked} clips checked");
}

#[test]
fn tiny_corpora_write_statistics_and_an_empty_one_is_an_error() {
    let base = std::env::temp_dir().join(format!("bibo_corpus_tiny_{}", std::process::id()));
    for clips in 1..=3 {
        let out = base.join(clips.to_string());
        let opts = CorpusOptions {
            clips,
            seed: 1,
            threads: 2,
            captions_per_clip: 5,
        };
        let report = generate_corpus(&opts, &out).unwrap();
        assert_eq!(report.clips, clips);
        assert!(
            HumanMl3d::open(&out).is_ok(),
            "{clips} clips: Mean/Std readable"
        );
    }
    let empty = CorpusOptions {
        clips: 0,
        seed: 1,
        threads: 1,
        captions_per_clip: 5,
    };
    let err = generate_corpus(&empty, &base.join("0"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("zero feature rows"), "{err}");
    fs::remove_dir_all(&base).unwrap();
}
