#!/usr/bin/env bash
# A plan walked in MuJoCo under the balance controller (docs/simulation.md,
# *Closed loop*): exports REQUEST with the built gaitplan, simulates it and
# prints one JSON object.
#   sim/walk.sh --input REQUEST.json --op evaluate|plan|optimise [--controller on|off]
#               [--push DIRECTION,PHASE,IMPULSE] [--trunk-mass-scale S] [--robustness]
#               [--trunk-com-shift DZ] [--periods N]
# DIRECTION: forward, backward, left, right; PHASE: double_support_start,
# single_support_start, single_support_middle, single_support_end (of the
# walk's middle steady step); IMPULSE in N s over 0.1 s at the trunk's CoM.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
args=()
while (($#)); do  # the request's path made absolute: the simulation runs from sim/
  if [[ $1 == --input && $# -ge 2 ]]; then
    args+=(--input "$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"); shift 2
  else
    args+=("$1"); shift
  fi
done
cd "$root"
. sim/common.sh
venv=${GAITPLAN_MUJOCO_VENV:-${TMPDIR:-/tmp}/gaitplan-mujoco}
venv_with "$venv" sim/requirements.txt "import mujoco" >&2
bin=$(gaitplan_binary)
[[ $bin == /* ]] || bin="$root/$bin"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$venv/bin/python" sim/walk.py "$bin" "$work" "${args[@]}"
