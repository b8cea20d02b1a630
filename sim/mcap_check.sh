#!/usr/bin/env bash
# CI step: gaitplan's ROS 2 recording (docs/ros.md) read by real readers:
# Python's mcap with mcap-ros2-support and rosbags (pinned in
# sim/mcap-requirements.txt), in a venv made here. Exports a sagittal and a
# 3-D walk with the release binary (sim/mcap_check.py says what is checked).
set -euo pipefail
cd "$(dirname "$0")/.."

venv=${GAITPLAN_MCAP_VENV:-${TMPDIR:-/tmp}/gaitplan-mcap}
if [[ ! -x $venv/bin/python ]] ||
  ! "$venv/bin/python" -c "import mcap, mcap_ros2, rosbags" 2>/dev/null; then
  python3 -m venv "$venv"
  timeout 300 "$venv/bin/pip" install --quiet --disable-pip-version-check -r sim/mcap-requirements.txt
fi

# scripts/test passes the binary its cargo test just built (GAITPLAN_BIN);
# alone, this builds the release binary.
bin=${GAITPLAN_BIN:-}
if [[ -z $bin ]]; then
  cargo build --locked --release --bin gaitplan
  bin=target/release/gaitplan
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
timeout 180 "$venv/bin/python" sim/mcap_check.py "$bin" "$work"
