//! `bibo scene`: generate the procedural scene dataset, print its statistics and check its
//! files, on top of `bibo_scene`.

use anyhow::Context as _;
use bibo_scene::{check_scene_dir, generate_scenes, scene_stats, GenOptions};
use clap::Subcommand;
use std::path::{Path, PathBuf};

/// The `bibo scene` subcommands.
#[derive(Debug, Subcommand)]
pub enum SceneCommand {
    /// Generate scene directories (scene.json, URDFs, tasks.json, floorplan.png).
    Gen {
        /// Number of scenes.
        #[arg(long, default_value_t = GenOptions::default().count)]
        count: usize,
        /// Seed of the whole dataset (scene i depends only on it and i).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Share of living rooms, 0 to 1; the rest are bedrooms.
        #[arg(long, default_value_t = GenOptions::default().living_room_share)]
        living_room_share: f32,
        /// Output directory; one subdirectory per scene is written into it.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print dataset statistics of a directory of scenes.
    Stats {
        /// A directory holding scene directories.
        dir: PathBuf,
    },
    /// Check that scenes load and their tasks validate; one line per scene.
    Check {
        /// A scene directory, or a directory holding scene directories.
        dir: PathBuf,
    },
}

/// Runs a `bibo scene` subcommand; returns the process exit code.
pub fn run(cmd: SceneCommand) -> anyhow::Result<i32> {
    match cmd {
        SceneCommand::Gen {
            count,
            seed,
            living_room_share,
            out,
        } => {
            if !(0.0..=1.0).contains(&living_room_share) {
                anyhow::bail!(
                    "--living-room-share must be between 0 and 1, got {living_room_share}"
                );
            }
            let opts = GenOptions {
                count,
                seed,
                living_room_share,
            };
            let written = generate_scenes(&opts, &out)
                .map_err(|e| anyhow::anyhow!("generating scenes: {e}"))?;
            println!("wrote {} scene(s) into {}", written.len(), out.display());
            Ok(0)
        }
        SceneCommand::Stats { dir } => {
            // The error names the file; its Display already holds the cause.
            let stats = scene_stats(&dir).map_err(|e| anyhow::anyhow!("{e}"))?;
            if stats.scenes == 0 {
                anyhow::bail!(
                    "{}: holds no scene directory (none with a scene.json)",
                    dir.display()
                );
            }
            print!("{stats}");
            Ok(0)
        }
        SceneCommand::Check { dir } => {
            let scenes = scene_dirs(&dir)?;
            let mut failures = 0;
            for scene in &scenes {
                match check_scene_dir(scene) {
                    Ok(tasks) => println!("ok {}: {tasks} task(s)", scene.display()),
                    Err(e) => {
                        failures += 1;
                        eprintln!("bibo: error: {e}");
                    }
                }
            }
            println!(
                "{} of {} scene(s) passed",
                scenes.len() - failures,
                scenes.len()
            );
            Ok(i32::from(failures > 0))
        }
    }
}

/// `dir` itself when it holds a `scene.json`, else its subdirectories that do, sorted.
fn scene_dirs(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    if dir.join("scene.json").is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot read directory", dir.display()))?;
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("scene.json").is_file())
        .collect();
    if found.is_empty() {
        anyhow::bail!(
            "{}: neither a scene directory nor a directory of them (no scene.json found)",
            dir.display()
        );
    }
    found.sort();
    Ok(found)
}
