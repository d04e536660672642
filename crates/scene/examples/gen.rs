//! Generates a dataset and prints its statistics: `cargo run -p bibo_scene --example gen -- OUT COUNT SEED`.

use bibo_scene::{generate_scenes, scene_stats, GenOptions};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "scenes".into()));
    let count = args.next().map(|s| s.parse()).transpose()?.unwrap_or(100);
    let seed = args.next().map(|s| s.parse()).transpose()?.unwrap_or(0);
    let paths = generate_scenes(
        &GenOptions {
            count,
            seed,
            ..GenOptions::default()
        },
        &out,
    )?;
    println!("wrote {} scenes to {}", paths.len(), out.display());
    print!("{}", scene_stats(&out)?);
    Ok(())
}
