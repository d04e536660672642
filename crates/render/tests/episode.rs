//! Episode videos from synthetic frames: the skeleton, path and caption land where they
//! should, the GIF decodes frame by frame, PNG frames are written, drawing is deterministic.

use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_core::skeleton::NUM_JOINTS;
use bibo_render::episode::*;
use image::AnimationDecoder;

fn scene() -> Scene {
    let size = [0.9, 2.0, 0.8];
    Scene {
        name: "episode".into(),
        room_type: RoomType::LivingRoom,
        floor: vec![[-3.0, -2.5], [3.0, -2.5], [3.0, 2.5], [-3.0, 2.5]],
        wall_height: 2.8,
        objects: vec![
            SceneObject {
                id: 0,
                name: "sofa1".into(),
                category: "sofa".into(),
                placement: Placement {
                    position: [2.2, 0.0, 0.0],
                    yaw: std::f32::consts::PI,
                },
                size,
                parts: vec![BoxPart {
                    name: "seat".into(),
                    center: [0.0, 0.0, 0.4],
                    size,
                }],
                dynamic: false,
                parent: None,
            },
            SceneObject {
                id: 1,
                name: "storage box1".into(),
                category: "storage box".into(),
                placement: Placement {
                    position: [-2.0, 1.5, 0.0],
                    yaw: 0.0,
                },
                size: [0.4, 0.4, 0.4],
                parts: vec![BoxPart {
                    name: "body".into(),
                    center: [0.0, 0.0, 0.2],
                    size: [0.4, 0.4, 0.4],
                }],
                dynamic: true,
                parent: None,
            },
        ],
    }
}

/// A standing figure at `xy` facing +X: joints offset from the feet, world Z up.
fn standing(xy: [f32; 2]) -> Skeleton {
    // (forward, left, up) per joint in HumanML3D order.
    let local: [[f32; 3]; NUM_JOINTS] = [
        [0.0, 0.0, 0.95],
        [0.0, 0.1, 0.9],
        [0.0, -0.1, 0.9],
        [0.0, 0.0, 1.05],
        [0.0, 0.1, 0.5],
        [0.0, -0.1, 0.5],
        [0.0, 0.0, 1.2],
        [0.0, 0.1, 0.08],
        [0.0, -0.1, 0.08],
        [0.0, 0.0, 1.3],
        [0.12, 0.1, 0.02],
        [0.12, -0.1, 0.02],
        [0.0, 0.0, 1.5],
        [0.0, 0.08, 1.42],
        [0.0, -0.08, 1.42],
        [0.02, 0.0, 1.65],
        [0.0, 0.18, 1.42],
        [0.0, -0.18, 1.42],
        [0.0, 0.2, 1.15],
        [0.0, -0.2, 1.15],
        [0.0, 0.2, 0.9],
        [0.0, -0.2, 0.9],
    ];
    local.map(|p| [xy[0] + p[0], xy[1] + p[1], p[2]])
}

fn frames(n: usize) -> Vec<EpisodeFrame> {
    let path = vec![[-2.0, -1.0], [0.0, -1.0], [1.2, 0.0]];
    (0..n)
        .map(|k| {
            let t = k as f32 / n.max(2) as f32;
            EpisodeFrame {
                frame: k as u32,
                time: k as f64 * 0.05,
                joints: Some(standing([-2.0 + 2.0 * t, -1.0])),
                object_poses: vec![(
                    "storage box1".into(),
                    Placement {
                        position: [-2.0, 1.5 - 0.5 * t, 0.0],
                        yaw: 0.0,
                    },
                )],
                path: path.clone(),
                targets: vec![[1.2, 0.0, 0.0]],
                caption: "A person is walking.".into(),
                status: "navigating to sofa1".into(),
            }
        })
        .collect()
}

#[test]
fn the_skeleton_and_caption_are_drawn_where_they_belong() {
    let scene = scene();
    let fr = frames(4);
    let opts = EpisodeOptions {
        layout: EpisodeLayout::Corner,
        height: 240,
    };
    let r = EpisodeRenderer::new(&scene, &fr, &opts).unwrap();
    let img = r.draw(&fr[0]);
    assert_eq!((img.width(), img.height() > 240), (320, true));
    // The spine between pelvis and neck is drawn dark where the camera sees it.
    let cam = r.camera();
    let j = fr[0].joints.unwrap();
    let mid = [
        (j[3][0] + j[6][0]) as f64 / 2.0,
        (j[3][1] + j[6][1]) as f64 / 2.0,
        (j[3][2] + j[6][2]) as f64 / 2.0,
    ];
    let (x, y, _) = cam.project(mid).unwrap();
    assert!(cam.in_image(x, y), "pelvis off screen");
    let near_dark = (-2i32..=2)
        .flat_map(|dy| (-2i32..=2).map(move |dx| (dx, dy)))
        .any(|(dx, dy)| {
            img.get_pixel((x as i32 + dx) as u32, (y as i32 + dy) as u32)
                .0
                == [25, 25, 25]
        });
    assert!(near_dark, "no spine at {x},{y}");
    // Caption bar: black with white text below the picture.
    let bar: Vec<_> = (240..img.height())
        .flat_map(|y| (0..img.width()).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .collect();
    assert!(
        bar.contains(&[255, 255, 255])
            && bar.iter().filter(|p| **p == [0, 0, 0]).count() > bar.len() / 2
    );
}

#[test]
fn the_top_view_shows_the_path_and_target() {
    let scene = scene();
    let fr = frames(2);
    let opts = EpisodeOptions {
        layout: EpisodeLayout::Top,
        height: 200,
    };
    let r = EpisodeRenderer::new(&scene, &fr, &opts).unwrap();
    let with = r.draw(&fr[0]);
    let mut bare = fr[0].clone();
    bare.path.clear();
    bare.targets.clear();
    bare.joints = None;
    let without = r.draw(&bare);
    let green = |img: &image::RgbImage| img.pixels().filter(|p| p.0 == [20, 150, 60]).count();
    let red = |img: &image::RgbImage| img.pixels().filter(|p| p.0 == [215, 30, 30]).count();
    assert!(green(&with) > 50 && green(&without) == 0);
    assert!(red(&with) > 10 && red(&without) == 0);
    assert_eq!(r.draw(&fr[0]), with, "deterministic");
}

#[test]
fn a_gif_holds_every_frame_and_png_frames_decode() {
    let scene = scene();
    let fr = frames(6);
    let opts = EpisodeOptions {
        layout: EpisodeLayout::Both,
        height: 120,
    };
    let r = EpisodeRenderer::new(&scene, &fr, &opts).unwrap();
    let dir = std::env::temp_dir().join(format!("bibo_render_episode_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let gif = dir.join("episode.gif");
    let stride = stride_for(fr.len(), 3);
    assert_eq!(stride, 2);
    let drawn: Vec<_> = fr.iter().step_by(stride).map(|f| r.draw(f)).collect();
    assert_eq!(write_gif(drawn.clone(), 100, &gif).unwrap(), 3);
    let dec = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    let decoded = dec.into_frames().collect_frames().unwrap();
    assert_eq!(decoded.len(), 3);
    for (d, src) in decoded.iter().zip(&drawn) {
        assert_eq!(d.buffer().dimensions(), src.dimensions());
        assert_eq!(d.delay().numer_denom_ms(), (100, 1));
        // The palette quantisation keeps the picture: few colours, small error.
        let err: u64 = d
            .buffer()
            .pixels()
            .zip(src.pixels())
            .map(|(a, b)| (0..3).map(|k| a.0[k].abs_diff(b.0[k]) as u64).sum::<u64>())
            .sum();
        let mean = err as f64 / (3 * src.width() * src.height()) as f64;
        assert!(mean < 4.0, "mean colour error {mean}");
    }
    let pngs = write_png_frames(drawn.clone(), &dir.join("frames")).unwrap();
    assert_eq!(pngs.len(), 3);
    assert_eq!(image::open(&pngs[1]).unwrap().to_rgb8(), drawn[1]);
    let bad = write_gif(drawn, 100, &dir.join("missing").join("x.gif")).unwrap_err();
    assert!(bad.to_string().contains("missing"), "{bad}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_moved_object_is_redrawn_where_it_went() {
    let scene = scene();
    let fr = frames(2);
    let opts = EpisodeOptions {
        layout: EpisodeLayout::Corner,
        height: 240,
    };
    let r = EpisodeRenderer::new(&scene, &fr, &opts).unwrap();
    let mut a = fr[0].clone();
    a.joints = None;
    a.object_poses = vec![("storage box1".into(), scene.objects[1].placement)];
    let mut b = a.clone();
    b.object_poses = vec![(
        "storage box1".into(),
        Placement {
            position: [0.0, 1.5, 0.0],
            yaw: 0.0,
        },
    )];
    assert_ne!(r.draw(&a), r.draw(&b));
    // Unknown names are ignored, not fatal.
    let mut c = a.clone();
    c.object_poses.push((
        "ghost".into(),
        Placement {
            position: [0.0; 3],
            yaw: 0.0,
        },
    ));
    assert_eq!(r.draw(&a), r.draw(&c));
}
