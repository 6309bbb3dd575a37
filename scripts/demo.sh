#!/usr/bin/env bash
# Set up (scripts/setup.sh), then run the demo: the paper's experiments, headless, with a report
# of what was measured. Arguments go to hexapod_demo (try --help).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${HEXAPOD_VENV:-$ROOT/.venv}"

bash "$ROOT/scripts/setup.sh"

export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((100 + RANDOM % 100))}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-$MUJOCO_GL}"

cd "$ROOT"
exec "$VENV/bin/hexapod_demo" "$@"
