#!/usr/bin/env bash
# Issue 19's selection study: every arm of configs/studies/selection/, two at a time (one core
# each), into runs/studies/select_<arm>/ (resumable: rerun this script), then the comparison table.
set -euo pipefail
cd "$(dirname "$0")/../../.."
PY=${PYTHON:-.venv/bin/python}
arms=(plain zero caps_low caps_high filter caps_high_posture integral_posture integral_caps_posture offsets_integral_posture offsets_integral_caps_posture offsets_integral_caps_posture_k1 offsets_integral_command_caps_posture offsets_integral_caps_magnitude_posture offsets_integral_caps_magnitude_low_posture offsets_integral_caps_bias_posture offsets_integral_caps_bias_high_posture offsets_integral_caps_magnitude_mid_posture)
run() { "$PY" -m agents.study "configs/studies/selection/$1.yml" --resume >"runs/studies/select_$1.log" 2>&1 \
        || "$PY" -m agents.study "configs/studies/selection/$1.yml" >>"runs/studies/select_$1.log" 2>&1; }
mkdir -p runs/studies
for ((i = 0; i < ${#arms[@]}; i += 2)); do
  run "${arms[i]}" &
  if ((i + 1 < ${#arms[@]})); then run "${arms[i+1]}" & fi
  wait
done
"$PY" -m agents.selection configs/studies/selection/*.yml --out docs/selection/README.md
