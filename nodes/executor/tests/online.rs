//! The online extension with a randomly initialised model of the default config: the
//! world/feature conversions, command → control conversion, trigger policy, frame
//! bookkeeping of the modes, seeding and errors. (Motion quality needs the trained
//! checkpoint: see closed_loop.rs.)

use bibo_core::skeleton::{Joint, KEY_JOINTS};
use bibo_executor::node::text_encoder_dir;
use bibo_executor::online::{
    feature_rows, poses_from_rows, Command, ExtensionMode, OnlineExtender, OnlineParams, RootFrame,
    Trigger, WorldPose,
};
use bibo_executor::text::TextEncoder;
use bibo_executor::{ExecutorConfig, ExecutorModel};
use candle_core::Device;
use std::path::Path;

fn extender(mode: ExtensionMode) -> OnlineExtender {
    let config = ExecutorConfig::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/executor/default.yaml"
    ))
    .unwrap();
    let model = ExecutorModel::new(config, &Device::Cpu).unwrap();
    let dir =
        text_encoder_dir("", Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))).unwrap();
    let text = TextEncoder::load(dir, &Device::Cpu).unwrap();
    let params = OnlineParams {
        mode,
        seed: 5,
        ..OnlineParams::default()
    };
    OnlineExtender::new(model, text, params).unwrap()
}

fn walk_command(id: u32) -> Command {
    Command {
        id,
        caption: "A person is walking.".into(),
        location: Some([2.0, 0.0]),
        ..Command::default()
    }
}

/// The simulator's standing pose walking along its heading at 1 m/s for `frames` frames.
fn sliding(frames: usize, yaw: f32) -> Vec<WorldPose> {
    (0..frames)
        .map(|t| {
            let d = t as f32 / 20.0;
            bibo_sim::poses::standing_frame([1.0 + d * yaw.cos(), -2.0 + d * yaw.sin()], yaw)
        })
        .collect()
}

fn distance(a: [f32; 3], b: [f32; 3]) -> f32 {
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f32>()
        .sqrt()
}

#[test]
fn features_of_world_poses_recover_the_poses_at_their_root_frame() {
    let poses = sliding(12, 2.3);
    let rows = feature_rows(&poses, "test motion").unwrap();
    assert_eq!(rows.len(), 11);
    let back = poses_from_rows(rows.concat(), RootFrame::of(&poses[0]));
    for (t, (a, b)) in back.iter().zip(&poses).enumerate() {
        for j in 0..a.len() {
            assert!(
                distance(a[j], b[j]) < 2e-3,
                "frame {t} joint {j}: {:?} vs {:?}",
                a[j],
                b[j]
            );
        }
    }
}

#[test]
fn root_frame_reads_pelvis_and_heading_of_a_world_pose() {
    let pose = bibo_sim::poses::standing_frame([1.5, -0.5], 2.0);
    let frame = RootFrame::of(&pose);
    assert!((frame.heading - 2.0).abs() < 1e-3, "{}", frame.heading);
    assert!((frame.position[0] - 1.5).abs() < 1e-5 && (frame.position[1] + 0.5).abs() < 1e-5);
}

#[test]
fn commands_become_controls_in_the_heading_frame() {
    // At (1, 1) facing +Y: +Y is forward, −X is left.
    let root = RootFrame {
        position: [1.0, 1.0],
        heading: std::f32::consts::FRAC_PI_2,
    };
    let command = Command {
        location: Some([0.0, 2.0]),
        facing: Some([-3.0, 0.0]),
        speed: Some(0.8),
        joint_targets: vec![
            (Joint::LeftWrist, [1.5, 1.2, 0.9]),
            (Joint::LeftKnee, [0.0; 3]),
        ],
        ..walk_command(1)
    };
    let c = root.control(&command, 2.5);
    let l = c.location.unwrap();
    assert!(
        (l[0] - 1.0).abs() < 1e-6 && (l[1] - 1.0).abs() < 1e-6,
        "{l:?}"
    );
    assert!((c.facing.unwrap() - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    assert_eq!(c.speed, Some(0.8));
    let wrist = KEY_JOINTS
        .iter()
        .position(|j| *j == Joint::LeftWrist)
        .unwrap();
    let w = c.key_joints[wrist].unwrap();
    assert!(
        (w[0] - 0.2).abs() < 1e-6 && (w[1] + 0.5).abs() < 1e-6 && w[2] == 0.9,
        "{w:?}"
    );
    assert_eq!(c.key_joints.iter().filter(|k| k.is_some()).count(), 1);
    // Far targets are pulled in to the reach, keeping the direction.
    let far = Command {
        location: Some([1.0, 11.0]),
        ..walk_command(2)
    };
    let l = root.control(&far, 2.5).location.unwrap();
    assert!((l[0] - 2.5).abs() < 1e-5 && l[1].abs() < 1e-5, "{l:?}");
}

#[test]
fn chunks_start_after_the_stance_append_when_low_and_replan_on_new_commands() {
    let mut ex = extender(ExtensionMode::Full);
    assert_eq!(
        ex.due(),
        None,
        "nothing is due before feedback and a command"
    );
    let start = bibo_sim::poses::standing_frame([0.0, 0.0], 0.0);
    ex.observe(0, start).unwrap();
    assert_eq!(ex.due(), None, "no command yet");
    ex.set_command(walk_command(1)).unwrap();
    let first = ex.step().unwrap().expect("a new command triggers");
    assert_eq!((first.start_frame, first.frames.len()), (1, 40));
    assert_eq!((first.command_id, first.trigger), (1, Trigger::NewCommand));
    assert_eq!(
        ex.step().unwrap(),
        None,
        "40 frames left, more than the low-water mark"
    );

    // Execute up to 10 frames left: the next chunk is appended after the buffer.
    for (k, pose) in first.frames[..30].iter().enumerate() {
        ex.observe(1 + k as i64, *pose).unwrap();
    }
    assert_eq!(ex.frames_left(), 10);
    let second = ex.step().unwrap().expect("the buffer is low");
    assert_eq!(
        (second.start_frame, second.trigger),
        (41, Trigger::BufferLow)
    );

    // A new command replaces the queued frames, right after the last executed frame.
    ex.set_command(walk_command(2)).unwrap();
    for (k, pose) in first.frames[30..].iter().enumerate() {
        ex.observe(31 + k as i64, *pose).unwrap();
    }
    let third = ex.step().unwrap().expect("a new command");
    assert_eq!(
        (third.start_frame, third.command_id, third.trigger),
        (41, 2, Trigger::NewCommand)
    );
    // The same command again is not new.
    ex.set_command(walk_command(2)).unwrap();
    assert_eq!(ex.step().unwrap(), None);
}

#[test]
fn a_new_command_waits_for_the_minimum_interval() {
    let mut ex = extender(ExtensionMode::Full);
    let start = bibo_sim::poses::standing_frame([0.0, 0.0], 0.0);
    ex.observe(0, start).unwrap();
    ex.set_command(walk_command(1)).unwrap();
    let first = ex.step().unwrap().unwrap();
    ex.set_command(walk_command(2)).unwrap();
    for (k, pose) in first.frames[..9].iter().enumerate() {
        ex.observe(1 + k as i64, *pose).unwrap();
        assert_eq!(ex.due(), None, "frame {}", k + 1);
    }
    ex.observe(10, first.frames[9]).unwrap();
    assert_eq!(ex.due(), Some(Trigger::NewCommand));
}

#[test]
fn executed_only_extends_from_the_last_executed_frame() {
    let mut ex = extender(ExtensionMode::ExecutedOnly);
    for (k, pose) in sliding(25, 0.5).into_iter().enumerate() {
        ex.observe(k as i64, pose).unwrap();
    }
    ex.set_command(walk_command(1)).unwrap();
    // The executed rows end at frame 23 (stepping to 24), so the future starts at 24.
    let chunk = ex.step().unwrap().unwrap();
    assert_eq!((chunk.start_frame, chunk.frames.len()), (24, 40));
}

#[test]
fn generation_is_seeded_and_every_mode_gives_finite_frames() {
    let run = |mode| {
        let mut ex = extender(mode);
        for (k, pose) in sliding(21, 1.0).into_iter().enumerate() {
            ex.observe(k as i64, pose).unwrap();
        }
        ex.set_command(walk_command(1)).unwrap();
        ex.step().unwrap().unwrap()
    };
    let a = run(ExtensionMode::Full);
    assert_eq!(a, run(ExtensionMode::Full));
    for mode in ExtensionMode::ALL {
        let chunk = if mode == ExtensionMode::Full {
            a.clone()
        } else {
            run(mode)
        };
        assert!(
            chunk
                .frames
                .iter()
                .flatten()
                .flatten()
                .all(|v| v.is_finite()),
            "{mode:?}"
        );
    }
    assert_ne!(a.frames, run(ExtensionMode::GeneratedOnly).frames);
}

#[test]
fn a_restarted_extender_generates_as_a_fresh_one_with_that_seed() {
    let feed = |ex: &mut OnlineExtender| {
        for (k, pose) in sliding(21, 0.4).into_iter().enumerate() {
            ex.observe(k as i64, pose).unwrap();
        }
        ex.set_command(walk_command(1)).unwrap();
        ex.step().unwrap().unwrap()
    };
    let mut used = extender(ExtensionMode::Full);
    let first = feed(&mut used);
    // More history and a second chunk, then forget it all.
    used.set_command(walk_command(2)).unwrap();
    for (k, pose) in first.frames.iter().enumerate() {
        used.observe(first.start_frame + k as i64, *pose).unwrap();
    }
    used.step().unwrap();
    used.restart(5);
    assert_eq!(used.last_executed(), None);
    assert_eq!(feed(&mut used), feed(&mut extender(ExtensionMode::Full)));
}

#[test]
fn non_finite_commands_and_feedback_are_errors_naming_the_field() {
    let mut ex = extender(ExtensionMode::Full);
    let bad = Command {
        speed: Some(f32::NAN),
        ..walk_command(3)
    };
    let err = ex.set_command(bad).unwrap_err().to_string();
    assert!(err.contains("command 3: speed"), "{err}");
    let bad = Command {
        joint_targets: vec![(Joint::RightWrist, [0.0, f32::INFINITY, 1.0])],
        ..walk_command(4)
    };
    let err = ex.set_command(bad).unwrap_err().to_string();
    assert!(err.contains("joint_targets.right_wrist"), "{err}");
    let mut pose = bibo_sim::poses::standing_frame([0.0, 0.0], 0.0);
    pose[Joint::Head as usize][2] = f32::NAN;
    let err = ex.observe(0, pose).unwrap_err().to_string();
    assert!(
        err.contains("feedback frame 0") && err.contains("head"),
        "{err}"
    );
    assert_eq!(ex.last_executed(), None);
    assert_eq!(
        ExtensionMode::parse("both").unwrap_err().to_string(),
        "invalid input mode: \"both\" is not one of [\"full\", \"executed_only\", \"generated_only\", \"no_joint_decoding\"]"
    );
}
