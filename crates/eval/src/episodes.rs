//! The episode list of a scene set: every task of every scene, each repeated from a different
//! sampled start pose.

use anyhow::{anyhow, Context as _};
use bibo_tasks::{InteractionType, TaskKind};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One episode to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// The scene's name (its directory's name).
    pub scene: String,
    /// The scene's directory.
    pub scene_dir: PathBuf,
    /// The task's id in the scene's `tasks.json`.
    pub task: String,
    /// The task's instruction.
    pub prompt: String,
    /// The task's difficulty.
    pub kind: TaskKind,
    /// For single tasks: the interaction type.
    pub interaction: Option<InteractionType>,
    /// Which repeat this is, from 0.
    pub repeat: u32,
    /// The start-pose seed (`sim_bridge` parameter `start_seed`).
    pub seed: u64,
    /// The room's floor area, m².
    pub floor_area: f32,
}

impl EpisodeSpec {
    /// The episode's unique key, `scene/task/rN`: what the result store resumes by.
    pub fn key(&self) -> String {
        format!("{}/{}/r{}", self.scene, self.task, self.repeat)
    }
}

/// The start-pose seed of one repeat: a hash of scene, task and repeat, so the seed of an
/// episode does not change when scenes or tasks are added.
pub fn start_seed(scene: &str, task: &str, repeat: u32) -> u64 {
    // FNV-1a over the key, then a SplitMix64 round to spread it.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in format!("{scene}/{task}/{repeat}").bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    bibo_core::rng::Rng::new(h).next_u64()
}

/// Shoelace area of a floor polygon.
pub fn floor_area(floor: &[[f32; 2]]) -> f32 {
    let n = floor.len();
    let twice: f32 = (0..n)
        .map(|i| {
            let (a, b) = (floor[i], floor[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    twice.abs() / 2.0
}

/// Every episode of the scenes under `dir` (each subdirectory with `scene.json` and
/// `tasks.json`), sorted by scene and task, `repeats` per task.
pub fn episode_list(dir: &Path, repeats: u32) -> anyhow::Result<Vec<EpisodeSpec>> {
    let mut scene_dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("--scenes {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("scene.json").is_file())
        .collect();
    scene_dirs.sort();
    if scene_dirs.is_empty() {
        return Err(anyhow!(
            "--scenes {}: no scene directories (with scene.json) in it",
            dir.display()
        ));
    }
    let mut list = Vec::new();
    for scene_dir in scene_dirs {
        let scene = bibo_scene::load_scene(&scene_dir)
            .map_err(|e| anyhow!("{}: {e}", scene_dir.display()))?;
        let tasks_path = scene_dir.join("tasks.json");
        let tasks = bibo_tasks::load_task_file(&tasks_path)
            .map_err(|e| anyhow!("{}: {e}", tasks_path.display()))?;
        let name = scene_dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let area = floor_area(&scene.floor);
        for entry in &tasks.tasks {
            let interaction = match entry.kind {
                TaskKind::Single => entry
                    .task
                    .mission
                    .first()
                    .and_then(|s| s.first())
                    .map(|i| i.kind),
                _ => None,
            };
            for repeat in 0..repeats {
                list.push(EpisodeSpec {
                    scene: name.clone(),
                    scene_dir: scene_dir.clone(),
                    task: entry.id.clone(),
                    prompt: entry.task.prompt.clone(),
                    kind: entry.kind,
                    interaction,
                    repeat,
                    seed: start_seed(&name, &entry.id, repeat),
                    floor_area: area,
                });
            }
        }
    }
    Ok(list)
}

/// One of `count` disjoint parts of an episode list (`bibo eval --shard K/N`), so that an
/// evaluation can be spread over machines by a batch scheduler and merged afterwards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, from 0 (a Kubernetes `JOB_COMPLETION_INDEX`, a Slurm array task id).
    pub index: u32,
    /// How many parts.
    pub count: u32,
}

impl Shard {
    /// The episodes of this part: every `count`-th of the sorted list, from the `index`-th.
    /// Taking turns, rather than cutting the list in blocks, gives every part a share of
    /// every scene and task type, so the parts take about as long as each other.
    pub fn select(self, episodes: &[EpisodeSpec]) -> Vec<EpisodeSpec> {
        episodes
            .iter()
            .enumerate()
            .filter(|(i, _)| *i as u64 % u64::from(self.count) == u64::from(self.index))
            .map(|(_, e)| e.clone())
            .collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with `0 <= K < N`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("'{s}' is not K/N (for example 0/4)"))?;
        let number = |v: &str, what: &str| {
            v.trim()
                .parse::<u32>()
                .map_err(|e| format!("'{s}': {what} '{v}' is not a whole number ({e})"))
        };
        let (index, count) = (number(k, "K")?, number(n, "N")?);
        if count == 0 || index >= count {
            return Err(format!(
                "'{s}': K must be at least 0 and less than N (N at least 1)"
            ));
        }
        Ok(Shard { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn specs(n: u32) -> Vec<EpisodeSpec> {
        (0..n)
            .map(|i| EpisodeSpec {
                scene: format!("room_{:04}", i / 4),
                scene_dir: PathBuf::from("scenes"),
                task: format!("sit-{}", i % 4),
                prompt: String::new(),
                kind: TaskKind::Single,
                interaction: Some(InteractionType::Sit),
                repeat: 0,
                seed: u64::from(i),
                floor_area: 10.0,
            })
            .collect()
    }

    #[test]
    fn the_shards_of_a_list_hold_each_episode_exactly_once_and_take_equal_shares() {
        let all = specs(23);
        for count in [1u32, 2, 3, 5, 23, 30] {
            let parts: Vec<Vec<EpisodeSpec>> = (0..count)
                .map(|index| Shard { index, count }.select(&all))
                .collect();
            let mut keys: Vec<String> = parts.iter().flatten().map(EpisodeSpec::key).collect();
            keys.sort();
            let mut want: Vec<String> = all.iter().map(EpisodeSpec::key).collect();
            want.sort();
            assert_eq!(keys, want, "{count} shards");
            let sizes: Vec<usize> = parts.iter().map(Vec::len).collect();
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "{count} shards: {sizes:?}");
        }
        // The same shard is the same episodes every time.
        let s = Shard { index: 1, count: 3 };
        assert_eq!(s.select(&all), s.select(&all));
    }

    #[test]
    fn a_shard_is_written_k_slash_n_and_a_bad_one_is_refused_with_the_reason() {
        assert_eq!("2/5".parse::<Shard>(), Ok(Shard { index: 2, count: 5 }));
        assert_eq!(Shard { index: 2, count: 5 }.to_string(), "2/5");
        for (bad, why) in [
            ("3", "not K/N"),
            ("5/5", "less than N"),
            ("0/0", "less than N"),
            ("-1/4", "not a whole number"),
            ("a/4", "not a whole number"),
            ("1/x", "not a whole number"),
        ] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains(why) && e.contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn repeats_get_different_seeds_and_the_same_seed_every_time() {
        let a: Vec<u64> = (0..3)
            .map(|r| start_seed("livingroom_0000", "sit-1", r))
            .collect();
        assert_ne!(a[0], a[1]);
        assert_ne!(a[1], a[2]);
        assert_eq!(a[0], start_seed("livingroom_0000", "sit-1", 0));
        assert_ne!(a[0], start_seed("livingroom_0001", "sit-1", 0));
    }

    #[test]
    fn floor_area_of_a_rectangle_either_way_round() {
        let ccw = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]];
        assert!((floor_area(&ccw) - 12.0).abs() < 1e-5);
        let mut cw = ccw;
        cw.reverse();
        assert!((floor_area(&cw) - 12.0).abs() < 1e-5);
    }
}
