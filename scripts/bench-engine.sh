#!/usr/bin/env bash
# The executor's engine side by side with PyTorch (CPU) on the same model: agreement of
# losses, gradients and 200 training losses, then training steps per second at batch 16,
# 64 and 256 on 1 and 2 threads, with each engine's matmul peak (scripts/engine_vs_torch.py).
# Installs PyTorch from PyPI into .venv-torch (ignored; about 3 GB with the CUDA libraries
# that the Linux wheel needs to import, used here on the CPU only). Not part of CI.
# Arguments go to engine_vs_torch.py, e.g. --configs config/executor/default.yaml --batches 16,64
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
venv="$root/.venv-torch"
stamp="$venv/.bibo-ready-v1"
if [ ! -f "$stamp" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
    "$venv/bin/pip" install -q --disable-pip-version-check 'torch==2.15.0' 'safetensors==0.8.0' 'numpy'
    touch "$stamp"
fi
cargo build --release -q -p bibo
exec "$venv/bin/python" scripts/engine_vs_torch.py --bibo target/release/bibo "$@"
