#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: installs what the tests need (the
# Python venv with rclpy, rosbags and cyclonedds; Debian test data where a script for it
# exists), then the whole Rust workspace's tests. Extra arguments go to `cargo test`.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
if [ -x scripts/install-test-deps.sh ]; then
    scripts/install-test-deps.sh
fi
scripts/setup-python.sh
cargo test --workspace "$@"
