//! BVH retargeting against the real CMU clips in Debian's `assimp-testmodels`
//! (`scripts/install-test-deps.sh` installs it), plus malformed-input errors.

mod common;
use common::*;

use bibo_core::skeleton::Joint;
use bibo_motion::bvh::{load_bvh, BvhError, BvhOptions};
use bibo_motion::metrics::measure;
use bibo_motion::Pose;

fn floor(frames: &[Pose]) -> f32 {
    frames
        .iter()
        .flat_map(|p| p.iter().map(|v| v[1]))
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn cmu_01_01_retargets_to_a_plausible_human() {
    let path = cmu_clip("01_01.bvh");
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
    let path = cmu_clip("01_03.bvh");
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

#[test]
fn biovision_clip_with_an_off_by_one_frame_count_loads_in_centimetres() {
    // Boxing_Toes.bvh declares 3069 frames and holds 3070; its unit is the centimetre.
    let path = cmu_clip("Boxing_Toes.bvh");
    let clip = load_bvh(&path, &BvhOptions::default()).unwrap();
    assert_eq!(clip.rig, "Biovision");
    assert!((clip.source_fps - 100.0).abs() < 0.1);
    assert_eq!(clip.frames.len(), 614, "3070 frames at 100 fps is 30.69 s");
    let f = floor(&clip.frames);
    let head = clip.frames[0][Joint::Head as usize][1] - f;
    assert!((1.4..1.95).contains(&head), "head {head} m above the floor");
    assert!(measure(&[&clip.frames]).max_bone_spread < 0.02);
}

/// A Mixamo-style rig (prefixed names, centimetres), standing still, written Z-up.
fn mixamo_bvh() -> String {
    // (name, parent, offset in cm, Y-up)
    let joints: [(&str, Option<usize>, [f32; 3]); 22] = [
        ("Hips", None, [0.0, 95.0, 0.0]),
        ("Spine", Some(0), [0.0, 10.0, 0.0]),
        ("Spine1", Some(1), [0.0, 12.0, 0.0]),
        ("Spine2", Some(2), [0.0, 12.0, 0.0]),
        ("Neck", Some(3), [0.0, 15.0, 0.0]),
        ("Head", Some(4), [0.0, 10.0, 2.0]),
        ("LeftShoulder", Some(3), [6.0, 10.0, 0.0]),
        ("LeftArm", Some(6), [11.0, 0.0, 0.0]),
        ("LeftForeArm", Some(7), [0.0, -27.0, 0.0]),
        ("LeftHand", Some(8), [0.0, -25.0, 0.0]),
        ("RightShoulder", Some(3), [-6.0, 10.0, 0.0]),
        ("RightArm", Some(10), [-11.0, 0.0, 0.0]),
        ("RightForeArm", Some(11), [0.0, -27.0, 0.0]),
        ("RightHand", Some(12), [0.0, -25.0, 0.0]),
        ("LeftUpLeg", Some(0), [9.0, -7.0, 0.0]),
        ("LeftLeg", Some(14), [0.0, -41.0, 0.0]),
        ("LeftFoot", Some(15), [0.0, -40.0, 0.0]),
        ("LeftToeBase", Some(16), [0.0, -6.0, 13.0]),
        ("RightUpLeg", Some(0), [-9.0, -7.0, 0.0]),
        ("RightLeg", Some(18), [0.0, -41.0, 0.0]),
        ("RightFoot", Some(19), [0.0, -40.0, 0.0]),
        ("RightToeBase", Some(20), [0.0, -6.0, 13.0]),
    ];
    fn write(out: &mut String, joints: &[(&str, Option<usize>, [f32; 3])], i: usize, depth: usize) {
        let pad = "\t".repeat(depth);
        let (name, parent, o) = joints[i];
        // Z-up file: Y-up (x, y, z) is stored as (x, -z, y).
        let kind = if parent.is_none() { "ROOT" } else { "JOINT" };
        out.push_str(&format!(
            "{pad}{kind} mixamorig:{name}\n{pad}{{\n{pad}\tOFFSET {} {} {}\n",
            o[0], -o[2], o[1]
        ));
        let channels = if parent.is_none() {
            "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        } else {
            "3 Zrotation Xrotation Yrotation"
        };
        out.push_str(&format!("{pad}\tCHANNELS {channels}\n"));
        let children: Vec<usize> = (0..joints.len())
            .filter(|&c| joints[c].1 == Some(i))
            .collect();
        if children.is_empty() {
            out.push_str(&format!(
                "{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET 0 0 1\n{pad}\t}}\n"
            ));
        }
        for c in children {
            write(out, joints, c, depth + 1);
        }
        out.push_str(&format!("{pad}}}\n"));
    }
    let mut text = String::from("HIERARCHY\n");
    write(&mut text, &joints, 0, 0);
    let values = 6 + 3 * 21;
    text.push_str("MOTION\nFrames: 5\nFrame Time: 0.0333333\n");
    for _ in 0..5 {
        text.push_str(&vec!["0"; values].join(" "));
        text.push('\n');
    }
    text
}

#[test]
fn mixamo_rig_in_z_up_centimetres_is_recognised_and_converted() {
    use bibo_motion::bvh::UpAxis;
    let dir = std::env::temp_dir().join(format!("bibo_bvh_mixamo_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mixamo.bvh");
    std::fs::write(&path, mixamo_bvh()).unwrap();
    let opts = BvhOptions {
        up: UpAxis::Z,
        ..BvhOptions::default()
    };
    let clip = load_bvh(&path, &opts).unwrap();
    assert_eq!(clip.rig, "Mixamo");
    // 4 frame times of 1/30 s resample to 0.133 s at 20 fps: frames 0, 0.05, 0.10.
    assert_eq!(clip.frames.len(), 3);
    let p = clip.frames[0];
    assert!(
        (p[Joint::Pelvis as usize][1] - 0.95).abs() < 1e-4,
        "pelvis at {:?}",
        p[0]
    );
    assert!(
        (p[Joint::Head as usize][1] - 1.54).abs() < 1e-4,
        "head at {:?}",
        p[15]
    );
    // Facing +Z with the left side at +X, as in HumanML3D.
    assert!((p[Joint::LeftHip as usize][0] - 0.09).abs() < 1e-4);
    assert!(p[Joint::LeftFoot as usize][2] > p[Joint::LeftAnkle as usize][2]);
    std::fs::remove_dir_all(&dir).unwrap();
}
