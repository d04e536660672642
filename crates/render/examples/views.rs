//! Writes every labelled view of one generated room to PNG files, for looking at them:
//! `cargo run -p bibo_render --example views -- OUT_DIR [SCENE_INDEX]`.

use bibo_render::{anchor_views, birds_eye, grid_view, multi_views, save_png, BirdsEyeOptions};
use bibo_scene::generate::{build_scene, GenOptions};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().ok_or("usage: views OUT_DIR [SCENE_INDEX]")?);
    let index: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(0);
    std::fs::create_dir_all(&out)?;
    let scene = build_scene(&GenOptions::default(), index);
    for (k, v) in multi_views(&scene).iter().enumerate() {
        save_png(&v.image, &out.join(format!("corner{}.png", k + 1)))?;
    }
    // The largest floor-standing object is the anchor and target.
    let anchor = scene
        .objects
        .iter()
        .filter(|o| o.parent.is_none() && o.placement.position[2] < 1.0)
        .max_by(|a, b| (a.size[0] * a.size[1]).total_cmp(&(b.size[0] * b.size[1])))
        .ok_or("no furniture")?;
    println!(
        "scene {} anchor {} (id {})",
        scene.name, anchor.name, anchor.id
    );
    for v in anchor_views(&scene, anchor.id)? {
        save_png(
            &v.image,
            &out.join(format!("anchor_dir{}.png", v.direction)),
        )?;
    }
    let front = bibo_render::direction_markers(&scene, anchor)[0];
    let map = birds_eye(
        &scene,
        &BirdsEyeOptions {
            target: Some(anchor.id),
            anchor: Some(anchor.id),
            direction: Some(1),
            standing: Some([front.world[0], front.world[1]]),
            ..Default::default()
        },
    )?;
    save_png(&map.image, &out.join("birds_eye.png"))?;
    save_png(&grid_view(&scene, anchor.id)?.image, &out.join("grid.png"))?;
    Ok(())
}
