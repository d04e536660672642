//! Where `bibo` finds its share directory: the tree holding `launch_yaml/`, `config/`,
//! `prompts/` and `models/`, as a ROS 2 package's share directory does. Searched in this
//! order, the first that holds `launch_yaml/bibo.launch.yaml` winning:
//!
//! 1. `--share DIR` (a global flag);
//! 2. the `BIBO_HOME` environment variable;
//! 3. the binary's tree: each directory above `bibo` itself (symlinks resolved), and its
//!    `share/bibo/` (an install prefix), e.g. the repository for `target/release/bibo`;
//! 4. the working directory.
//!
//! A `--share` or `BIBO_HOME` that does not hold the marker is an error, not skipped: a
//! typo must not silently run another tree's files.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The file whose presence marks a share directory.
pub const MARKER: &str = "launch_yaml/bibo.launch.yaml";
/// The environment variable naming the share directory.
pub const ENV: &str = "BIBO_HOME";

/// How the share directory was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// `--share DIR`.
    Flag,
    /// `BIBO_HOME`.
    Env,
    /// Above the `bibo` binary.
    Binary,
    /// The working directory.
    WorkingDir,
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Source::Flag => "--share",
            Source::Env => ENV,
            Source::Binary => "the binary's tree",
            Source::WorkingDir => "the working directory",
        })
    }
}

/// A share directory and how it was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Share {
    /// The directory, absolute.
    pub dir: PathBuf,
    /// How it was found.
    pub source: Source,
}

impl Share {
    /// `rel` inside the share directory (an absolute `rel` is returned as is).
    pub fn join(&self, rel: impl AsRef<Path>) -> PathBuf {
        self.dir.join(rel)
    }
}

static FLAG: OnceLock<PathBuf> = OnceLock::new();

/// Records the global `--share DIR` (called once by `main`).
pub fn set_flag(dir: PathBuf) {
    let _ = FLAG.set(dir);
}

/// The share directory, searched in the documented order from the global `--share`, the
/// environment, the running binary and the working directory.
pub fn find() -> anyhow::Result<Share> {
    search(
        FLAG.get().map(PathBuf::as_path),
        std::env::var_os(ENV)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from),
        std::env::current_exe().ok(),
        std::env::current_dir().ok(),
    )
}

fn holds_marker(dir: &Path) -> bool {
    dir.join(MARKER).is_file()
}

fn absolute(dir: &Path) -> PathBuf {
    dir.canonicalize()
        .or_else(|_| std::path::absolute(dir))
        .unwrap_or_else(|_| dir.to_path_buf())
}

/// The search itself, on explicit inputs (for tests).
pub fn search(
    flag: Option<&Path>,
    env: Option<PathBuf>,
    exe: Option<PathBuf>,
    cwd: Option<PathBuf>,
) -> anyhow::Result<Share> {
    let given = |dir: &Path, source: Source| {
        if holds_marker(dir) {
            Ok(Share {
                dir: absolute(dir),
                source,
            })
        } else {
            Err(anyhow::anyhow!(
                "{source} {}: not a bibo share directory (no {MARKER} in it)",
                dir.display()
            ))
        }
    };
    if let Some(dir) = flag {
        return given(dir, Source::Flag);
    }
    if let Some(dir) = env {
        return given(&dir, Source::Env);
    }
    let exe = exe.map(|e| e.canonicalize().unwrap_or(e));
    if let Some(exe) = &exe {
        for dir in exe.ancestors().skip(1) {
            for candidate in [dir.to_path_buf(), dir.join("share/bibo")] {
                if holds_marker(&candidate) {
                    return Ok(Share {
                        dir: absolute(&candidate),
                        source: Source::Binary,
                    });
                }
            }
        }
    }
    if let Some(cwd) = cwd.filter(|d| holds_marker(d)) {
        return Ok(Share {
            dir: absolute(&cwd),
            source: Source::WorkingDir,
        });
    }
    anyhow::bail!(
        "cannot find bibo's share directory (the folder holding {MARKER}, config/, models/): \
         no --share, {ENV} not set, none above the binary {}, and not the working directory; \
         pass --share DIR or set {ENV}",
        exe.as_deref().unwrap_or(Path::new("?")).display()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("bibo-share-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("launch_yaml")).unwrap();
        std::fs::write(dir.join(MARKER), "launch: []\n").unwrap();
        dir.canonicalize().unwrap()
    }

    #[test]
    fn the_search_order_is_flag_env_binary_then_working_dir() {
        let a = tree("a");
        let b = tree("b");
        let c = tree("c");
        let exe = b.join("target/release/bibo");
        std::fs::create_dir_all(exe.parent().unwrap()).unwrap();
        std::fs::write(&exe, "").unwrap();
        let nowhere = std::env::temp_dir();
        let found = |flag: Option<&Path>, env: Option<&Path>, exe: &Path, cwd: &Path| {
            search(
                flag,
                env.map(Path::to_path_buf),
                Some(exe.to_path_buf()),
                Some(cwd.to_path_buf()),
            )
        };
        let s = found(Some(&a), Some(&c), &exe, &c).unwrap();
        assert_eq!((s.dir, s.source), (a.clone(), Source::Flag));
        let s = found(None, Some(&c), &exe, &a).unwrap();
        assert_eq!((s.dir, s.source), (c.clone(), Source::Env));
        let s = found(None, None, &exe, &a).unwrap();
        assert_eq!((s.dir, s.source), (b.clone(), Source::Binary));
        let s = found(None, None, &nowhere.join("bin/bibo"), &c).unwrap();
        assert_eq!((s.dir, s.source), (c.clone(), Source::WorkingDir));
        // An install prefix: PREFIX/bin/bibo with PREFIX/share/bibo.
        let prefix = nowhere.join(format!("bibo-share-{}-prefix", std::process::id()));
        let _ = std::fs::remove_dir_all(&prefix);
        std::fs::create_dir_all(prefix.join("share/bibo/launch_yaml")).unwrap();
        std::fs::write(prefix.join("share/bibo").join(MARKER), "").unwrap();
        let s = found(None, None, &prefix.join("bin/bibo"), &nowhere).unwrap();
        assert_eq!(s.dir, prefix.join("share/bibo").canonicalize().unwrap());
        // A flag or variable that misses is an error naming it, not a silent fallback.
        let e = found(Some(&nowhere), None, &exe, &a)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--share ") && e.contains(MARKER), "{e}");
        let e = found(None, Some(&nowhere), &exe, &a)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("BIBO_HOME ") && e.contains(MARKER), "{e}");
        let e = found(None, None, &nowhere.join("bin/bibo"), &nowhere)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--share DIR or set BIBO_HOME"), "{e}");
    }
}
