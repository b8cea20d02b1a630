#!/usr/bin/env bash
# CI step: gaitplan's ROS 2 recording (docs/ros.md) read by real readers:
# Python's mcap with mcap-ros2-support and rosbags (pinned in
# sim/mcap-requirements.txt), in a venv made here. Exports a sagittal and a
# 3-D walk with the release binary (sim/mcap_check.py says what is checked).
set -euo pipefail
cd "$(dirname "$0")/.."

. sim/common.sh
venv=${GAITPLAN_MCAP_VENV:-${TMPDIR:-/tmp}/gaitplan-mcap}
venv_with "$venv" sim/mcap-requirements.txt "import mcap, mcap_ros2, rosbags"
bin=$(gaitplan_binary)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
timeout 180 "$venv/bin/python" sim/mcap_check.py "$bin" "$work"
