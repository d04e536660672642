//! Renders the test rooms' obstacle maps with a planned path to PNGs.
//!
//! `cargo run -p bibo_navigator --example render_map -- docs`

#[path = "../tests/scenes/mod.rs"]
mod scenes;

use std::path::PathBuf;

use bibo_core::scene::Scene;
use bibo_navigator::render::write_png;
use bibo_navigator::{Navigator, NavigatorParams};

/// Plans one query and writes the map with the path to `file`.
fn render(
    room: &Scene,
    start: [f32; 2],
    goal: [f32; 2],
    stand: Option<[f32; 2]>,
    file: PathBuf,
) -> Result<(), Box<dyn std::error::Error>> {
    let nav = Navigator::new(room, &NavigatorParams::default())?;
    let path = nav.plan(start, goal, stand)?;
    println!(
        "{}: {} waypoints, {:.2} m, start cleared: {}, goal moved: {}",
        room.name,
        path.waypoints.len(),
        path.length(),
        path.start_cleared,
        path.goal_moved
    );
    for w in &path.waypoints {
        println!("  [{:.3}, {:.3}]", w[0], w[1]);
    }
    write_png(nav.map(), nav.cost_grid(), Some(&path), &file)?;
    println!("wrote {}", file.display());
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| ".".into());
    // From the sofa seat (start in an obstacle) to the west side of the armchair.
    render(
        &scenes::living_room(),
        [0.8, -2.0],
        [2.2, 0.3],
        Some([-1.0, 0.0]),
        dir.join("navigator-living-room.png"),
    )?;
    // Round the inner corner of the L to the foot of the bed.
    render(
        &scenes::l_shaped_room(),
        [5.5, 0.5],
        [1.0, 4.5],
        Some([1.0, 0.0]),
        dir.join("navigator-l-room.png"),
    )?;
    Ok(())
}
