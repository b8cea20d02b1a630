#!/usr/bin/env bash
# CI step: gaitplan's exports checked in MuJoCo (docs/simulation.md): the planar
# and the 3-D (lateral plane) models kinematically, the planar walk dynamically,
# planar and 3-D walks under the balance controller; with PyPI's mujoco (pinned in
# sim/requirements.txt) in a venv made here.
set -euo pipefail
cd "$(dirname "$0")/.."

. sim/common.sh
venv=${GAITPLAN_MUJOCO_VENV:-${TMPDIR:-/tmp}/gaitplan-mujoco}
venv_with "$venv" sim/requirements.txt "import mujoco"
bin=$(gaitplan_binary)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
timeout 180 "$venv/bin/python" sim/check.py "$bin" "$work"
