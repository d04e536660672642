#!/usr/bin/env bash
# Runs the navigator's A* benchmarks, including the side-by-side pyastar2d comparison.
# Creates .venv (ignored by git) with pyastar2d and numpy on first use.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ ! -x "$root/.venv/bin/python" ]; then
    python3 -m venv "$root/.venv"
fi
if ! "$root/.venv/bin/python" -c 'import pyastar2d, numpy' 2>/dev/null; then
    "$root/.venv/bin/pip" install --quiet pyastar2d numpy
fi
cd "$root"
BIBO_PYTHON="$root/.venv/bin/python" cargo bench -p bibo_navigator --bench astar "$@"
