#!/usr/bin/env bash
# Set up (scripts/setup.sh), lint with ruff, run the tests with pytest.
#
#   scripts/test.sh                   everything but the soak tests
#   scripts/test.sh -m 'not slow'     extra arguments go to pytest
#
# DDS stays on this machine: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID of this
# run's own (100..199) unless the caller set them. MuJoCo renders offscreen through EGL.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${HEXAPOD_VENV:-$ROOT/.venv}"

bash "$ROOT/scripts/setup.sh"

export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((100 + RANDOM % 100))}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-$MUJOCO_GL}"

cd "$ROOT"
echo "test: ruff check"
"$VENV/bin/ruff" check hexapod_ros launch scripts test setup.py
echo "test: pytest (ROS_DOMAIN_ID=$ROS_DOMAIN_ID)"
"$VENV/bin/python" -m pytest -q "$@"
