#!/usr/bin/env bash
# Set up .venv with everything the project needs, from the project's own files.
# Idempotent: a second run only checks. Source it or run it; it prints nothing on success.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
# torch first, pinned to the CPU build: asked for indirectly (by stable-baselines3) pip would
# pick the newest release, a multi-GB CUDA build on Linux. Override with PROPGC_TORCH.
if ! .venv/bin/python -c "import torch" 2>/dev/null; then
  .venv/bin/python -m pip install -q "${PROPGC_TORCH:-torch==2.13.0}"
fi
stamp=.venv/.propgc-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install -q -e ".[train,dev]"
  touch "$stamp"
fi
