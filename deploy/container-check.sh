#!/usr/bin/env bash
# CI step: the gaitplan runtime image, built and run for real with podman.
#
# No base image can be pulled here, so the image is deploy/Dockerfile's
# runtime stage (FROM scratch, copied verbatim from the Dockerfile: same
# user, environment, ports, health check and command line) over a root
# filesystem laid out by deploy/rootfs.sh from the release binary that
# `cargo build --release --locked --bin gaitplan` makes, as the Dockerfile's
# builder stage does. It runs as the image's non-root user with a read-only
# root filesystem; the check asks /readyz, one JSON evaluate over HTTP, one
# gRPC Evaluate and health check (examples/grpc_probe.rs), the image's own
# HEALTHCHECK, then stops it with SIGTERM and removes container and image.
#
# Needs podman, runc and iproute2 (.ci/run installs them). The container
# runs in a network namespace of its own (made here with `ip netns`, with
# only loopback), so it listens on the image's own ports 8080 and 50051
# whatever the host runs; the clients run in that namespace too.
set -euo pipefail
cd "$(dirname "$0")/.."

export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$PWD/target}
tag="localhost/gaitplan-ci:$$"
name="gaitplan-ci-$$"
work=$(mktemp -d)
netns="gaitplan-ci-$$"
in_ns=(ip netns exec "$netns")
podman=(timeout 120 podman --runtime runc --cgroup-manager cgroupfs)

cleanup() {
  status=$?
  if [[ $status -ne 0 ]] && "${podman[@]}" container exists "$name" 2>/dev/null; then
    echo "-- container logs"
    "${podman[@]}" logs "$name" 2>&1 | tail -n 50 || true
  fi
  "${podman[@]}" rm -f -t 0 "$name" >/dev/null 2>&1 || true
  "${podman[@]}" rmi -f "$tag" >/dev/null 2>&1 || true
  ip netns del "$netns" 2>/dev/null || true
  rm -rf "$work"
  exit $status
}
trap cleanup EXIT
trap 'exit 130' INT TERM

fail() { echo "container-check: FAIL: $*" >&2; exit 1; }

missing=()
for pkg in podman runc iproute2 curl; do
  dpkg-query -W -f '${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || missing+=("$pkg")
done
if ((${#missing[@]})); then
  echo "-- apt-get install ${missing[*]}"
  timeout 300 apt-get update -qq
  DEBIAN_FRONTEND=noninteractive timeout 600 apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
for tool in podman runc curl ldd ip python3; do
  command -v "$tool" >/dev/null || fail "$tool is not installed (.ci/run installs podman, runc and iproute2)"
done
ip netns add "$netns"
"${in_ns[@]}" ip link set lo up

echo "-- release binary and gRPC client"
cargo build --release --locked --bin gaitplan --example grpc_probe
binary="$CARGO_TARGET_DIR/release/gaitplan"

echo "-- image: deploy/Dockerfile's runtime stage over deploy/rootfs.sh"
deploy/rootfs.sh "$binary" "$work/rootfs"
# Everything after the Dockerfile's last FROM, with the builder's /rootfs
# replaced by the one just laid out.
awk '/^FROM /{stage=""} {stage = stage $0 "\n"} END{printf "%s", stage}' deploy/Dockerfile |
  sed 's|^COPY --from=builder /rootfs/ /$|COPY rootfs/ /|' > "$work/Containerfile"
grep -q '^FROM scratch$' "$work/Containerfile" || fail "deploy/Dockerfile's last stage is not FROM scratch"
grep -q '^COPY rootfs/ /$' "$work/Containerfile" || fail "deploy/Dockerfile's runtime stage does not COPY --from=builder /rootfs/ /"
cat "$work/Containerfile"
# Docker format keeps HEALTHCHECK (OCI images have none).
"${podman[@]}" build --quiet --format docker -t "$tag" -f "$work/Containerfile" "$work"

user=$("${podman[@]}" image inspect --format '{{.Config.User}}' "$tag")
[[ -n $user && ${user%%:*} != 0 && ${user%%:*} != root ]] || fail "image user is '$user', not a non-root user"

echo "-- run (user $user, read-only root filesystem, network namespace $netns)"
"${podman[@]}" run -d --name "$name" --network "ns:/run/netns/$netns" --read-only \
  --cap-drop ALL --security-opt no-new-privileges \
  --ulimit nofile=1024:1024 --ulimit nproc=1024:1024 "$tag" >/dev/null

deadline=$((SECONDS + 30))
until "${in_ns[@]}" curl -fsS --max-time 2 http://127.0.0.1:8080/readyz >/dev/null 2>&1; do
  [[ $("${podman[@]}" inspect --format '{{.State.Running}}' "$name") == true ]] || fail "the container exited"
  ((SECONDS < deadline)) || fail "/readyz did not answer 200 within 30 s"
  sleep 0.5
done
ready=$("${in_ns[@]}" curl -fsS --max-time 5 http://127.0.0.1:8080/readyz)
[[ $ready == ready ]] || fail "/readyz answered '$ready'"
echo "/readyz: $ready"

pid=$("${podman[@]}" inspect --format '{{.State.Pid}}' "$name")
uid=$(awk '/^Uid:/{print $2}' "/proc/$pid/status")
[[ $uid != 0 ]] || fail "the server runs as root"
echo "server process uid: $uid"
if touch_out=$("${podman[@]}" exec "$name" /usr/local/bin/gaitplan batch --input /etc/passwd --output /probe.ndjson 2>&1); then
  fail "the root filesystem is writable"
fi
echo "root filesystem read-only: $touch_out"

answer=$("${in_ns[@]}" curl -fsS --max-time 30 -H 'Content-Type: application/json' \
  -d '{"hip": {"x_sd": 0.12, "x_ed": 0.33}}' http://127.0.0.1:8080/v1/evaluate)
library=$(printf '%s' '{"hip": {"x_sd": 0.12, "x_ed": 0.33}}' | "$binary" evaluate --input - )
python3 - "$answer" "$library" <<'PY' || fail "HTTP evaluate differs from the CLI's answer"
import json, sys
http, cli = (json.loads(a) for a in sys.argv[1:3])
assert http["margin"] == cli["margin"], (http["margin"], cli["margin"])
print("HTTP evaluate margin.min =", http["margin"]["min"], "(as the CLI)")
PY

"${in_ns[@]}" "$CARGO_TARGET_DIR/release/examples/grpc_probe" http://127.0.0.1:50051 || fail "gRPC call"

"${podman[@]}" healthcheck run "$name" || fail "the image's HEALTHCHECK reports unhealthy"
echo "HEALTHCHECK: healthy"

echo "-- stop (SIGTERM, drain)"
"${podman[@]}" stop -t 30 "$name" >/dev/null
code=$("${podman[@]}" inspect --format '{{.State.ExitCode}}' "$name")
[[ $code == 0 ]] || fail "exit code $code after SIGTERM"
"${podman[@]}" logs "$name" 2>&1 | grep -q '"drained; stopped"' || fail "no 'drained; stopped' log line"
echo "container-check: OK"
