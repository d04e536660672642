//! Renders the test living room's obstacle map with a planned path to a PNG.
//!
//! `cargo run -p bibo_navigator --example render_map -- docs/navigator-living-room.png`

#[path = "../tests/scenes.rs"]
mod scenes;

use std::path::PathBuf;

use bibo_navigator::render::write_png;
use bibo_navigator::{Navigator, NavigatorParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| "navigator-living-room.png".into());
    let room = scenes::living_room();
    let nav = Navigator::new(&room, &NavigatorParams::default())?;
    // From the sofa seat (start in an obstacle) to the north side of the armchair.
    let path = nav.plan([0.8, -2.0], [2.2, 0.3], Some([-1.0, 0.0]))?;
    println!(
        "{} waypoints, {:.2} m, start cleared: {}, goal moved: {}",
        path.waypoints.len(),
        path.length(),
        path.start_cleared,
        path.goal_moved
    );
    for w in &path.waypoints {
        println!("  [{:.3}, {:.3}]", w[0], w[1]);
    }
    write_png(nav.map(), nav.cost_grid(), Some(&path), &out)?;
    println!("wrote {}", out.display());
    Ok(())
}
