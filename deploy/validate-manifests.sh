#!/usr/bin/env bash
# CI step: every Kubernetes manifest under deploy/k8s (and compose's YAML
# syntax) validated offline against the schemas of a pinned Kubernetes
# version, with PyPI's kubernetes-validate (it ships the schemas) in a venv.
set -euo pipefail
cd "$(dirname "$0")/.."

K8S_VERSION=1.30.0
VALIDATOR="kubernetes-validate==1.31.0"
venv=${GAITPLAN_VALIDATE_VENV:-${TMPDIR:-/tmp}/gaitplan-k8s-validate}

if [[ ! -x $venv/bin/kubernetes-validate ]]; then
  python3 -m venv "$venv"
  timeout 300 "$venv/bin/pip" install --quiet --disable-pip-version-check "$VALIDATOR"
fi

# kustomization.yaml is kustomize's, not an API object: the validator has no
# schema for it; the resources it lists are validated one by one.
manifests=()
for f in deploy/k8s/*.yaml; do
  [[ $(basename "$f") == kustomization.yaml ]] || manifests+=("$f")
done
echo "kubernetes-validate (Kubernetes $K8S_VERSION, strict): ${manifests[*]}"
timeout 120 "$venv/bin/kubernetes-validate" --strict --kubernetes-version "$K8S_VERSION" "${manifests[@]}"

# kustomization.yaml: every listed resource exists; the Jobs are not among them.
"$venv/bin/python" - <<'PY'
import os, sys, yaml
k = yaml.safe_load(open("deploy/k8s/kustomization.yaml"))
assert k["kind"] == "Kustomization", k
missing = [r for r in k["resources"] if not os.path.exists(os.path.join("deploy/k8s", r))]
assert not missing, f"kustomization.yaml lists missing files: {missing}"
assert "batch-job.yaml" not in k["resources"], "the batch Job is applied on its own"
assert "design-job.yaml" not in k["resources"], "the design Job is applied on its own"
yaml.safe_load(open("deploy/compose.yaml"))
print("kustomization.yaml and compose.yaml: OK")
PY
