//! The real CMU clips of Debian's `assimp-testmodels` (`scripts/install-test-deps.sh`
//! installs it), shared by the BVH and import tests.

use std::path::{Path, PathBuf};

/// Where the package puts its BVH files.
pub const CMU_DIR: &str = "/usr/share/assimp/models/BVH";

/// The clip's path; panics when it is missing, since the test command installs it.
pub fn cmu_clip(name: &str) -> PathBuf {
    let path = Path::new(CMU_DIR).join(name);
    assert!(
        path.exists(),
        "{} not found: run scripts/install-test-deps.sh (Debian package assimp-testmodels)",
        path.display()
    );
    path
}
