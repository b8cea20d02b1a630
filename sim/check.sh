#!/usr/bin/env bash
# CI step: gaitplan's exports checked in MuJoCo (docs/simulation.md): the planar
# and the 3-D (lateral plane) models kinematically, the planar walk dynamically; with
# PyPI's mujoco (pinned in sim/requirements.txt) in a venv made here.
set -euo pipefail
cd "$(dirname "$0")/.."

venv=${GAITPLAN_MUJOCO_VENV:-${TMPDIR:-/tmp}/gaitplan-mujoco}
if [[ ! -x $venv/bin/python ]] || ! "$venv/bin/python" -c "import mujoco" 2>/dev/null; then
  python3 -m venv "$venv"
  timeout 300 "$venv/bin/pip" install --quiet --disable-pip-version-check -r sim/requirements.txt
fi

# scripts/test passes the binary its cargo test just built (GAITPLAN_BIN),
# the same planner; alone, this builds the release binary.
bin=${GAITPLAN_BIN:-}
if [[ -z $bin ]]; then
  cargo build --locked --release --bin gaitplan
  bin=target/release/gaitplan
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
timeout 180 "$venv/bin/python" sim/check.py "$bin" "$work"
