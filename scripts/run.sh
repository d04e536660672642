#!/usr/bin/env bash
# The first command on a fresh machine: builds what `bibo run` needs (the release `bibo`
# binary; the Python venv whose MiniLM text encoder the executor loads), then runs one
# instruction through the whole graph and prints where the bag, video and summary are.
#   scripts/run.sh "have a rest"             (any `bibo run` options may follow)
#   scripts/run.sh --live                    (keep running; instructions on /instruction)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/setup-python.sh
cargo build --release -q -p bibo
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-42} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
exec "${CARGO_TARGET_DIR:-target}/release/bibo" run "$@"
