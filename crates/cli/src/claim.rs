//! Exclusive claims on what two `bibo eval` runs must not share: an output directory and
//! the DDS domains of their episodes. Two evaluations on the same domains discover each
//! other's nodes, and each episode then reads the other's simulator ("the simulator
//! restarted"), silently spoiling both result sets. A claim is an advisory file lock,
//! released by the operating system when the process ends, however it ends.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

use anyhow::Context;

/// A held claim; dropping it releases the lock.
#[derive(Debug)]
pub struct Claim {
    _file: File,
}

/// The lock file of DDS domain `domain`, shared by every `bibo` process of this machine
/// that honours the claims (the temporary directory's `bibo-dds-domain-N.lock`).
pub fn domain_lock_path(domain: u32) -> PathBuf {
    std::env::temp_dir().join(format!("bibo-dds-domain-{domain}.lock"))
}

/// Claims `path` for this process, or says who holds it in `taken`'s words.
fn claim(path: &Path, taken: impl FnOnce() -> String) -> anyhow::Result<Claim> {
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(path)
        .with_context(|| format!("opening the lock file {}", path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(Claim { _file: file }),
        Err(TryLockError::WouldBlock) => Err(anyhow::anyhow!(taken())),
        Err(TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("locking {}", path.display()))
        }
    }
}

/// Claims the output directory `out` (its `.lock` file) for one evaluation.
pub fn output_dir(out: &Path) -> anyhow::Result<Claim> {
    claim(&out.join(".lock"), || {
        format!(
            "--out {}: another `bibo eval` is writing there (it holds {})",
            out.display(),
            out.join(".lock").display()
        )
    })
}

/// Claims DDS domains `first..first + count`.
pub fn domains(first: u32, count: u32) -> anyhow::Result<Vec<Claim>> {
    (first..first + count)
        .map(|d| {
            let path = domain_lock_path(d);
            claim(&path, || {
                format!(
                    "DDS domain {d} is in use by another `bibo eval` (it holds {}); \
                     choose other domains with --domain-base",
                    path.display()
                )
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_claimed_directory_cannot_be_claimed_again_until_released() {
        let dir = std::env::temp_dir().join(format!("bibo-claim-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = output_dir(&dir).unwrap();
        let again = output_dir(&dir).unwrap_err().to_string();
        assert!(
            again.contains("another `bibo eval` is writing there"),
            "{again}"
        );
        drop(held);
        output_dir(&dir).expect("released with the claim");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
