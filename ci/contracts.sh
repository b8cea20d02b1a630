#!/usr/bin/env bash
# CI step: the service's contracts checked by tools outside the project.
#  - proto/: `buf lint` and `buf breaking` against the previous commit's
#    proto (buf from the npm registry; rules kept off are listed, with their
#    reasons, in buf.yaml);
#  - /openapi.json validated by openapi-spec-validator;
#  - every JSON example of README.md and docs/*.md validated against
#    /schema/v1.json (tests/contracts/doc_examples.py, jsonschema);
#  - a Python grpcio client, its stubs generated from proto/ by
#    grpcio-tools, calls every Planner method, health and reflection and
#    decodes the errors' google.rpc.Status details
#    (tests/contracts/grpc_client.py);
#  - Python's http.client uploads 64 MiB and reads the 413 (lingering
#    close, tests/contracts/http_client.py).
# Against a `gaitplan serve` this script starts on free loopback ports and
# stops. Needs only the package registries (PyPI, npm).
set -euo pipefail
cd "$(dirname "$0")/.."

BUF_VERSION=1.61.0
PYTHON_PACKAGES=(
  openapi-spec-validator==0.7.1 jsonschema==4.23.0
  grpcio==1.68.1 grpcio-tools==1.68.1 grpcio-status==1.68.1
  grpcio-health-checking==1.68.1 grpcio-reflection==1.68.1
)
venv=${GAITPLAN_CONTRACTS_VENV:-${TMPDIR:-/tmp}/gaitplan-contracts}
npm_prefix=${GAITPLAN_CONTRACTS_NPM:-${TMPDIR:-/tmp}/gaitplan-contracts-npm}
scratch="$(mktemp -d)"
server_pid=
cleanup() {
  if [[ -n $server_pid ]]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  rm -rf "$scratch"
}
trap cleanup EXIT

# ---- tools, pinned
if [[ ! -x $venv/bin/openapi-spec-validator ]]; then
  python3 -m venv "$venv"
  timeout 600 "$venv/bin/pip" install --quiet --disable-pip-version-check "${PYTHON_PACKAGES[@]}"
fi
buf="$npm_prefix/node_modules/.bin/buf"
if [[ ! -x $buf ]] || [[ $("$buf" --version) != "$BUF_VERSION" ]]; then
  timeout 300 npm install --silent --no-audit --no-fund --prefix "$npm_prefix" "@bufbuild/buf@$BUF_VERSION"
fi

# ---- proto: lint, and breaking changes against the previous commit
echo "buf lint (buf $BUF_VERSION, buf.yaml)"
timeout 120 "$buf" lint
if git rev-parse --verify --quiet HEAD~1 >/dev/null && git ls-tree -d HEAD~1 proto >/dev/null 2>&1 \
   && [[ -n $(git ls-tree HEAD~1 proto) ]]; then
  mkdir -p "$scratch/previous"
  git archive HEAD~1 proto | tar -x -C "$scratch/previous"
  echo "buf breaking against $(git rev-parse --short HEAD~1)"
  timeout 120 "$buf" breaking proto --against "$scratch/previous/proto"
else
  echo "buf breaking: no previous commit with proto/ (shallow clone?); skipped"
fi

# ---- a server on free ports. With the features `cargo test --release`
# builds (the fault hooks answer only a test header), so that in CI,
# right after the tests, nothing is rebuilt.
timeout 1200 cargo build --locked --release --bin gaitplan --features fault-injection
target/release/gaitplan serve --http 127.0.0.1:0 --grpc 127.0.0.1:0 --json-logs \
  >"$scratch/serve.log" 2>&1 &
server_pid=$!
for _ in $(seq 100); do
  grep -q "gaitplan listening" "$scratch/serve.log" && break
  sleep 0.1
done
read -r http grpc < <("$venv/bin/python" - "$scratch/serve.log" <<'PY'
import json, sys
for line in open(sys.argv[1]):
    try:
        f = json.loads(line).get("fields", {})
    except ValueError:
        continue
    if f.get("message") == "gaitplan listening":
        print(f["http"], f["grpc"])
        break
PY
)
echo "gaitplan serve: HTTP $http, gRPC $grpc"

# ---- OpenAPI and JSON Schema
curl -fsS "http://$http/openapi.json" -o "$scratch/openapi.json"
echo "openapi-spec-validator: /openapi.json"
timeout 120 "$venv/bin/openapi-spec-validator" "$scratch/openapi.json"
echo "JSON examples of the docs against /schema/v1.json"
timeout 120 "$venv/bin/python" tests/contracts/doc_examples.py "http://$http/schema/v1.json" README.md docs/*.md

# ---- a Python gRPC client
mkdir -p "$scratch/stubs"
"$venv/bin/python" -m grpc_tools.protoc -I proto --python_out="$scratch/stubs" \
  --grpc_python_out="$scratch/stubs" gaitplan/v1/planner.proto
echo "Python grpcio client against $grpc"
timeout 300 "$venv/bin/python" tests/contracts/grpc_client.py "$scratch/stubs" "$grpc"
echo "Python http.client: 64 MiB uploads against $http"
timeout 120 "$venv/bin/python" tests/contracts/http_client.py "$http"
echo "contracts: OK"
