//! Produces the figures of `docs/motion-corpus.md`: plausibility statistics of the
//! procedural corpus against the retargeted CMU clips, per-kind counts, and stick-figure
//! PNGs. Run from the repository root:
//! `cargo run -p bibo_motion --example corpus_report -- docs/img 600`
use std::collections::BTreeMap;
use std::path::Path;

use bibo_motion::bvh::{load_bvh, BvhOptions};
use bibo_motion::corpus::{generate_clip, GeneratedClip, Kind};
use bibo_motion::metrics::{measure, posture, MotionStats, PostureStats};
use bibo_motion::render::write_filmstrip;
use bibo_motion::Pose;

fn row(name: &str, s: &MotionStats) {
    println!(
        "| {name} | {} | {:.3} | {:.3} | {:.2} | {:.2} | {:.1} | {:.1} | {:.4} | {:.2} |",
        s.frames,
        s.skate_ratio,
        s.grounded_toe_speed,
        s.mean_joint_speed,
        s.p95_joint_speed,
        s.mean_joint_accel,
        s.p95_joint_accel,
        s.max_bone_spread,
        s.mean_root_speed
    );
}

fn posture_row(name: &str, s: &PostureStats) {
    println!(
        "| {name} | {} | {:.3} | {:.3} | {:.0} | {:.0} | {} |",
        s.grounded_frames,
        s.mean_com_outside,
        s.p95_com_outside,
        s.max_knee_flexion,
        s.max_elbow_flexion,
        s.backward_knee_frames
    );
}

fn picks(n: usize, k: usize) -> Vec<usize> {
    (0..k).map(|i| i * (n - 1) / (k - 1)).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let img_dir = Path::new(&args[0]);
    let n: u64 = args[1].parse().unwrap();
    std::fs::create_dir_all(img_dir).unwrap();
    let clips: Vec<GeneratedClip> = (0..n).map(|i| generate_clip(0, i, 5)).collect();

    println!("| motion | frames | skate ratio | grounded toe speed (m/s) | mean joint speed (m/s) | p95 joint speed | mean accel (m/s²) | p95 accel | max bone spread | mean root speed (m/s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let all: Vec<&[Pose]> = clips.iter().map(|c| c.joints.as_slice()).collect();
    row(&format!("corpus, all {n} clips"), &measure(&all));
    let loco: Vec<&[Pose]> = clips
        .iter()
        .filter(|c| matches!(c.kind, Kind::Walk | Kind::TurnThenWalk | Kind::WalkThenWave))
        .map(|c| c.joints.as_slice())
        .collect();
    row("corpus, walking clips", &measure(&loco));
    for name in ["01_01.bvh", "01_03.bvh"] {
        let path = Path::new("/usr/share/assimp/models/BVH").join(name);
        match load_bvh(&path, &BvhOptions::default()) {
            Ok(clip) => {
                row(
                    &format!("CMU {name} (retargeted)"),
                    &measure(&[&clip.frames]),
                );
                if name == "01_01.bvh" {
                    let f = &clip.frames[..200.min(clip.frames.len())];
                    write_filmstrip(&img_dir.join("cmu_01_01.png"), f, &picks(f.len(), 8), 0.0)
                        .unwrap();
                }
            }
            Err(e) => eprintln!("{e}"),
        }
    }

    println!("\n| motion | grounded frames | mean COM outside support (m) | p95 | max knee flexion (°) | max elbow flexion (°) | backward-knee frames |");
    println!("|---|---|---|---|---|---|---|");
    let mut by_kind: BTreeMap<Kind, Vec<&[Pose]>> = BTreeMap::new();
    for c in &clips {
        by_kind.entry(c.kind).or_default().push(c.joints.as_slice());
    }
    for (kind, group) in &by_kind {
        posture_row(&format!("{kind:?}"), &posture(group));
    }
    for name in ["01_01.bvh", "01_03.bvh"] {
        if let Ok(clip) = load_bvh(
            &Path::new("/usr/share/assimp/models/BVH").join(name),
            &BvhOptions::default(),
        ) {
            posture_row(&format!("CMU {name}"), &posture(&[&clip.frames]));
        }
    }

    let mut kinds: BTreeMap<Kind, (usize, usize)> = BTreeMap::new();
    for c in &clips {
        let e = kinds.entry(c.kind).or_default();
        e.0 += 1;
        e.1 += c.joints.len() - 1;
    }
    println!("\n| kind | clips | mean frames | example caption |");
    println!("|---|---|---|---|");
    for (kind, (count, frames)) in &kinds {
        let example = clips.iter().find(|c| c.kind == *kind).unwrap();
        println!(
            "| {kind:?} | {count} | {:.0} | {} |",
            *frames as f64 / *count as f64,
            example.captions[0]
        );
    }

    let figures = [
        (Kind::Walk, 0.0, "walk"),
        (Kind::WalkThenSit, 0.0, "walk_then_sit"),
        (Kind::LieDownThenGetUp, 1.2, "lie_down_get_up"),
        (Kind::Reach, 0.0, "reach"),
        (Kind::Carry, 0.0, "carry"),
        (Kind::Run, 0.0, "run"),
        (Kind::Jump, 0.5, "jump"),
        (Kind::Wave, 1.2, "wave"),
    ];
    for (kind, yaw, file) in figures {
        if let Some(c) = clips.iter().find(|c| c.kind == kind) {
            let path = img_dir.join(format!("{file}.png"));
            write_filmstrip(&path, &c.joints, &picks(c.joints.len(), 8), yaw).unwrap();
            println!("\n![{}]({}) — \"{}\"", file, path.display(), c.captions[0]);
        }
    }
}
