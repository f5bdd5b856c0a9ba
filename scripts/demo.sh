#!/usr/bin/env bash
# README command 1: set up (first run only) and run the short demo of the method.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
exec .venv/bin/python -m propgc_env.demo "$@"
