//! BVH retargeting against the real CMU clips in Debian's `assimp-testmodels`
//! (`scripts/install-test-deps.sh` installs it), plus malformed-input errors.

use std::path::{Path, PathBuf};

use bibo_core::skeleton::Joint;
use bibo_motion::bvh::{load_bvh, BvhError, BvhOptions};
use bibo_motion::metrics::measure;
use bibo_motion::Pose;

const CMU_DIR: &str = "/usr/share/assimp/models/BVH";

fn cmu_clip(name: &str) -> Option<PathBuf> {
    let path = Path::new(CMU_DIR).join(name);
    if path.exists() {
        Some(path)
    } else {
        eprintln!(
            "SKIPPED: {} not found; run scripts/install-test-deps.sh (Debian package assimp-testmodels)",
            path.display()
        );
        None
    }
}

fn floor(frames: &[Pose]) -> f32 {
    frames
        .iter()
        .flat_map(|p| p.iter().map(|v| v[1]))
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn cmu_01_01_retargets_to_a_plausible_human() {
    let Some(path) = cmu_clip("01_01.bvh") else {
        return;
    };
    let clip = load_bvh(&path, &BvhOptions::default()).unwrap();
    assert_eq!(clip.rig, "CMU");
    assert!((clip.source_fps - 120.0).abs() < 0.1, "{}", clip.source_fps);
    // 2752 frames at 120 fps is 22.9 s.
    assert_eq!(clip.frames.len(), 459);
    let stats = measure(&[&clip.frames]);
    assert!(
        stats.max_bone_spread < 0.02,
        "bones change length by {}",
        stats.max_bone_spread
    );
    let f = floor(&clip.frames);
    let first = clip.frames[0];
    let height = first[Joint::Head as usize][1] - f;
    assert!(
        (1.4..1.95).contains(&height),
        "head {height} m above the floor"
    );
    assert!(first[Joint::Head as usize][1] > first[Joint::Pelvis as usize][1]);
    assert!(first[Joint::Pelvis as usize][1] > first[Joint::LeftAnkle as usize][1]);
    // Feet on the ground: in most frames a toe is within 5 cm of the floor.
    let grounded = clip
        .frames
        .iter()
        .filter(|p| p[Joint::LeftFoot as usize][1].min(p[Joint::RightFoot as usize][1]) - f < 0.05)
        .count();
    assert!(
        grounded as f32 > 0.7 * clip.frames.len() as f32,
        "{grounded} grounded frames"
    );
    // A playground clip of forward jumps and turns: human locomotion speeds.
    assert!(
        (0.1..2.0).contains(&stats.mean_root_speed),
        "root speed {}",
        stats.mean_root_speed
    );
}

#[test]
fn cmu_01_03_has_rigid_bones_and_human_scale() {
    let Some(path) = cmu_clip("01_03.bvh") else {
        return;
    };
    let clip = load_bvh(&path, &BvhOptions::default()).unwrap();
    let stats = measure(&[&clip.frames]);
    assert!(stats.max_bone_spread < 0.02, "{}", stats.max_bone_spread);
    let p = clip.frames[0];
    let leg = (0..3)
        .map(|c| p[Joint::LeftHip as usize][c] - p[Joint::LeftKnee as usize][c])
        .map(|d| d * d)
        .sum::<f32>()
        .sqrt();
    assert!((0.3..0.55).contains(&leg), "thigh {leg} m");
}

#[test]
fn malformed_bvh_is_an_error_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("bibo_bvh_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("broken.bvh");
    std::fs::write(&bad, "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n").unwrap();
    let err = load_bvh(&bad, &BvhOptions::default()).unwrap_err();
    assert!(matches!(err, BvhError::Parse { .. }), "{err}");
    assert!(err.to_string().contains("broken.bvh"));

    let unknown = dir.join("robot.bvh");
    std::fs::write(
        &unknown,
        "HIERARCHY\nROOT Base\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.05\n0 0 0\n0 1 0\n",
    )
    .unwrap();
    let err = load_bvh(&unknown, &BvhOptions::default()).unwrap_err();
    assert!(matches!(err, BvhError::UnknownRig { .. }), "{err}");
    assert!(err.to_string().contains("robot.bvh"));

    let err = load_bvh(&dir.join("absent.bvh"), &BvhOptions::default()).unwrap_err();
    assert!(err.to_string().contains("absent.bvh"));
    std::fs::remove_dir_all(&dir).unwrap();
}
