//! `bibo render`: an episode bag with real simulator feedback drawn to a GIF and to PNG
//! frames, the labelled views of a generated scene, and bags it cannot draw.

mod common;

use bibo::bag::metadata::QosDict;
use bibo::bag::BagWriter;
use bibo::render::{episode_from_bag, scene_from_description};
use bibo_msgs::builtin_interfaces::Time;
use bibo_msgs::cdr::encode;
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::std_msgs::{ColorRGBA, Header, String as StringMsg};
use bibo_msgs::topics::{TopicSpec, EXECUTOR_COMMAND, FEEDBACK, MARKERS, SCENE, STATUS_TEXT};
use bibo_msgs::visualization_msgs::{Marker, MarkerArray};
use bibo_msgs::ExecutorCommand;
use bibo_sim::convert::{scene_description, sim_feedback};
use bibo_sim::testing::{box_object, empty_room, sofa, stand, walk};
use bibo_sim::{SimConfig, StartPose, World};
use common::{run, text};
use image::AnimationDecoder;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let dir =
            std::env::temp_dir().join(format!("bibo_render_cli_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn bibo_render(args: &[&str]) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bibo"));
    c.arg("render").args(args);
    run(c, Duration::from_secs(120))
}

fn room() -> bibo_core::scene::Scene {
    let mut scene = empty_room(6.0, 5.0);
    scene
        .objects
        .push(sofa(0, "sofa1", [2.3, 0.0, 0.0], std::f32::consts::PI));
    scene.objects.push(box_object(
        1,
        "storage box1",
        [-1.5, 1.5, 0.0],
        0.0,
        [0.3, 0.3, 0.3],
        true,
    ));
    scene
}

fn stamp(frame: usize) -> Time {
    Time::from_nanos(frame as i64 * 50_000_000)
}

fn add(w: &mut BagWriter, t: TopicSpec) {
    w.add_topic(t.name, t.type_name, QosDict::from_kind(t.qos))
        .unwrap();
}

/// Writes a bag the way a run records one: the scene, a path marker, a command and status,
/// then the simulator's feedback while the humanoid walks towards the sofa.
fn record_walk(dir: &Path, with_scene: bool) -> usize {
    let scene = room();
    let config = SimConfig {
        start: StartPose {
            position: [-2.0, -1.0],
            yaw: 0.0,
        },
        ..SimConfig::default()
    };
    let mut world = World::from_scene(&scene, &config).unwrap();
    let mut motion = stand([-2.0, -1.0], 0.0, 3);
    motion.extend(walk([-2.0, -1.0], [0.5, -1.0], 1.0));
    let mut w = BagWriter::create(dir).unwrap();
    for t in [SCENE, MARKERS, EXECUTOR_COMMAND, STATUS_TEXT, FEEDBACK] {
        add(&mut w, t);
    }
    if with_scene {
        w.write(SCENE.name, 0, &encode(&scene_description(&scene, stamp(0))))
            .unwrap();
    }
    let path = Marker {
        header: Header::world(stamp(0)),
        ns: "path".into(),
        type_: Marker::LINE_STRIP,
        action: Marker::ADD,
        pose: Pose {
            position: Point::from_f32([0.0; 3]),
            orientation: Quaternion::from_yaw(0.0),
        },
        scale: Vector3::from_f32([0.05, 0.0, 0.0]),
        color: ColorRGBA {
            r: 0.0,
            g: 1.0,
            b: 0.0,
            a: 1.0,
        },
        points: [[-2.0, -1.0, 0.0], [0.5, -1.0, 0.0], [1.5, 0.0, 0.0]]
            .iter()
            .map(|p| Point::from_f32(*p))
            .collect(),
        ..Marker::default()
    };
    w.write(
        MARKERS.name,
        1,
        &encode(&MarkerArray {
            markers: vec![path],
        }),
    )
    .unwrap();
    let cmd = ExecutorCommand {
        caption: "A person is walking.".into(),
        has_location: true,
        location: Point::from_f32([0.5, -1.0, 0.0]),
        ..ExecutorCommand::default()
    };
    w.write(EXECUTOR_COMMAND.name, 2, &encode(&cmd)).unwrap();
    w.write(
        STATUS_TEXT.name,
        3,
        &encode(&StringMsg {
            data: "navigating to sofa1".into(),
        }),
    )
    .unwrap();
    let mut n = 0;
    for (k, f) in motion.iter().enumerate() {
        let fb = world.step_frame(f).unwrap();
        w.write(
            FEEDBACK.name,
            10 + k as u64 * 50_000_000,
            &encode(&sim_feedback(&fb, stamp(k))),
        )
        .unwrap();
        n += 1;
    }
    w.finish().unwrap();
    n
}

#[test]
fn an_episode_bag_becomes_a_gif_and_png_frames() {
    let tmp = TempDir::new("episode");
    let bag = tmp.0.join("walk");
    let frames = record_walk(&bag, true);
    assert!(frames > 40, "{frames} feedback frames");

    let episode = episode_from_bag(&bag, None).unwrap();
    assert_eq!(episode.frames.len(), frames);
    assert!((episode.frame_period - 0.05).abs() < 1e-9);
    let last = episode.frames.last().unwrap();
    assert_eq!(last.caption, "A person is walking.");
    assert_eq!(last.status, "navigating to sofa1");
    assert_eq!(last.path.len(), 3);
    assert_eq!(last.targets, vec![[0.5, -1.0, 0.0]]);
    // The executed pelvis moved forward along the walk.
    let (p0, p1) = (
        episode.frames[0].joints.unwrap()[0],
        last.joints.unwrap()[0],
    );
    assert!(p1[0] - p0[0] > 1.0, "pelvis {p0:?} -> {p1:?}");
    assert!(last.object_poses.iter().any(|(n, _)| n == "storage box1"));

    let gif = tmp.0.join("walk.gif");
    let r = bibo_render(&[
        "episode",
        "--bag",
        bag.to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
        "--height",
        "120",
        "--max-frames",
        "20",
    ]);
    assert!(r.status.success(), "{}", text(&r));
    let stride = frames.div_ceil(20);
    let expect = frames.div_ceil(stride);
    assert!(
        text(&r).contains(&format!("wrote {expect} frames ({frames} feedback frames")),
        "{}",
        text(&r)
    );
    let dec = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    let decoded = dec.into_frames().collect_frames().unwrap();
    assert_eq!(decoded.len(), expect);
    assert_eq!(
        decoded[0].delay().numer_denom_ms(),
        ((50 * stride) as u32, 1)
    );
    // Corner view (4:3) beside the top view, caption bar below.
    let (w, h) = decoded[0].buffer().dimensions();
    assert!(w > 160 && h > 120, "{w}x{h}");
    assert_ne!(
        decoded[0].buffer(),
        decoded[expect - 1].buffer(),
        "the figure moves"
    );

    let pngs = tmp.0.join("frames");
    let r = bibo_render(&[
        "episode",
        "--bag",
        bag.to_str().unwrap(),
        "--out",
        pngs.to_str().unwrap(),
        "--layout",
        "top",
        "--height",
        "100",
        "--max-frames",
        "5",
    ]);
    assert!(r.status.success(), "{}", text(&r));
    let files: Vec<_> = std::fs::read_dir(&pngs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), frames.div_ceil(frames.div_ceil(5)));
    for f in files {
        image::open(&f).unwrap();
    }
}

#[test]
fn a_bag_without_a_scene_needs_one_given() {
    let tmp = TempDir::new("noscene");
    let bag = tmp.0.join("walk");
    record_walk(&bag, false);
    let gif = tmp.0.join("x.gif");
    let r = bibo_render(&[
        "episode",
        "--bag",
        bag.to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
    ]);
    assert!(!r.status.success());
    assert!(
        text(&r).contains("has no /scene message; pass --scene DIR"),
        "{}",
        text(&r)
    );
    // With the scene directory it draws.
    let scene_dir = tmp.0.join("scene");
    bibo_scene::write_scene(&room(), &scene_dir).unwrap();
    let r = bibo_render(&[
        "episode",
        "--bag",
        bag.to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
        "--scene",
        scene_dir.to_str().unwrap(),
        "--height",
        "80",
        "--max-frames",
        "3",
    ]);
    assert!(r.status.success(), "{}", text(&r));
    assert!(gif.is_file());
}

#[test]
fn malformed_feedback_is_named_by_topic() {
    let tmp = TempDir::new("malformed");
    let bag = tmp.0.join("bad");
    let mut w = BagWriter::create(&bag).unwrap();
    add(&mut w, SCENE);
    add(&mut w, FEEDBACK);
    w.write(
        SCENE.name,
        0,
        &encode(&scene_description(&room(), stamp(0))),
    )
    .unwrap();
    w.write(FEEDBACK.name, 7, &[0, 1, 0, 0, 9, 9]).unwrap();
    w.finish().unwrap();
    let e = format!("{:#}", episode_from_bag(&bag, None).unwrap_err());
    assert!(
        e.contains("/feedback message at 7 ns: malformed CDR"),
        "{e}"
    );
    let r = bibo_render(&[
        "episode",
        "--bag",
        bag.to_str().unwrap(),
        "--out",
        tmp.0.join("x.gif").to_str().unwrap(),
    ]);
    assert!(
        !r.status.success() && text(&r).contains("/feedback"),
        "{}",
        text(&r)
    );
}

#[test]
fn the_scene_message_round_trips_to_the_scene() {
    let scene = bibo_scene::build_scene(&bibo_scene::GenOptions::default(), 4);
    let back = scene_from_description(&scene_description(&scene, stamp(0))).unwrap();
    assert_eq!(
        (back.name.as_str(), back.room_type, back.floor.len()),
        (scene.name.as_str(), scene.room_type, scene.floor.len())
    );
    assert_eq!(back.objects.len(), scene.objects.len());
    for (a, b) in scene.objects.iter().zip(&back.objects) {
        assert_eq!(
            (a.id, &a.name, &a.category, a.parent, a.dynamic),
            (b.id, &b.name, &b.category, b.parent, b.dynamic)
        );
        assert_eq!(a.parts, b.parts);
        let dyaw = (a.placement.yaw - b.placement.yaw).rem_euclid(std::f32::consts::TAU);
        assert!(
            dyaw.min(std::f32::consts::TAU - dyaw) < 1e-5,
            "{}: {} vs {}",
            a.name,
            a.placement.yaw,
            b.placement.yaw
        );
    }
}

#[test]
fn a_broken_scene_message_names_its_field() {
    let mut d = scene_description(&room(), stamp(0));
    d.floor.truncate(2);
    assert_eq!(
        scene_from_description(&d).unwrap_err(),
        "floor has 2 points, needs at least 3"
    );
    let mut d = scene_description(&room(), stamp(0));
    d.objects[1].pose.position.x = f64::NAN;
    let e = scene_from_description(&d).unwrap_err();
    assert!(e.starts_with("objects[1] (storage box1): position"), "{e}");
    let mut d = scene_description(&room(), stamp(0));
    d.room_type = 7;
    assert_eq!(
        scene_from_description(&d).unwrap_err(),
        "room_type 7 is not a known room"
    );
}

#[test]
fn views_of_a_generated_scene_are_written() {
    let tmp = TempDir::new("views");
    let scenes = tmp.0.join("scenes");
    let paths = bibo_scene::generate_scenes(
        &bibo_scene::GenOptions {
            count: 1,
            ..Default::default()
        },
        &scenes,
    )
    .unwrap();
    let out = tmp.0.join("views");
    let r = bibo_render(&[
        "views",
        "--scene",
        paths[0].dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", text(&r));
    for f in [
        "corner1.png",
        "anchor_front.png",
        "birds_eye_distance.png",
        "birds_eye_facing.png",
        "grid.png",
    ] {
        image::open(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}\n{}", text(&r)));
    }
    assert!(text(&r).contains("marker 1 front"), "{}", text(&r));
    let r = bibo_render(&[
        "views",
        "--scene",
        paths[0].dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--anchor",
        "unicorn1",
    ]);
    assert!(
        !r.status.success() && text(&r).contains("no object named `unicorn1`"),
        "{}",
        text(&r)
    );
}
