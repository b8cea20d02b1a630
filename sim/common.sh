# Sourced by sim/check.sh and sim/mcap_check.sh: the venv a check runs its
# Python in, and the gaitplan binary it checks.

# venv_with DIR REQUIREMENTS IMPORT: makes (or reuses) the venv DIR with the
# pinned REQUIREMENTS, unless `python -c IMPORT` already works there.
venv_with() {
  local venv=$1 requirements=$2 import=$3
  if [[ ! -x $venv/bin/python ]] || ! "$venv/bin/python" -c "$import" 2>/dev/null; then
    python3 -m venv "$venv"
    timeout 300 "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$requirements"
  fi
}

# gaitplan_binary: prints the binary to check. scripts/test passes the one
# its cargo test just built (GAITPLAN_BIN), the same planner; alone, the
# release binary is built.
gaitplan_binary() {
  if [[ -n ${GAITPLAN_BIN:-} ]]; then
    echo "$GAITPLAN_BIN"
  else
    cargo build --locked --release --bin gaitplan >&2
    echo target/release/gaitplan
  fi
}
