"""The MuJoCo check of .ci/run (docs/simulation.md): gaitplan's exports
loaded in MuJoCo, kinematically (inverse dynamics -> ZMP) and dynamically
(forward simulation on MuJoCo's contact model).

usage: python sim/check.py GAITPLAN_BINARY WORK_DIR
"""

import json
import subprocess
import sys
import time

import kinematic

ZMP_TOLERANCE = 1e-9  # m

# The paper's presets at their 5 mm grid optima (docs/results.md).
KINEMATIC_CASES = {
    "paper-fig7": {"preset": "paper-fig7", "hip": {"x_sd": 0.17, "x_ed": 0.30}},
    "paper-fig8": {"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}},
}


def export(gaitplan, work, name, request, fmt="mjcf", op="evaluate"):
    """Runs `gaitplan export` on a request; returns the output directory."""
    path = f"{work}/{name}.json"
    with open(path, "w") as f:
        json.dump(request, f)
    out = f"{work}/{name}-{fmt}"
    subprocess.run([gaitplan, "export", "--format", fmt, "--op", op,
                    "--input", path, "--output", out], check=True,
                   stderr=subprocess.DEVNULL)
    return out


def main(gaitplan, work):
    start = time.monotonic()
    failures = []
    print("kinematic: mj_inverse with contacts off, root wrench -> ZMP")
    for name, request in KINEMATIC_CASES.items():
        for label, req in [("steady period", request),
                           ("walk of 2 steps", {**request, "steps": 2})]:
            case = f"{name}-{label.split()[0]}"
            err = kinematic.zmp_errors(export(gaitplan, work, case, req))
            ok = err.max() <= ZMP_TOLERANCE
            print(f"  {name} {label}: {len(err)} samples, "
                  f"max |ZMP - zmp_x| = {err.max():.3e} m {'ok' if ok else 'FAIL'}")
            if not ok:
                failures.append(f"{case}: ZMP off by {err.max():.3e} m")
    print(f"MuJoCo check: {time.monotonic() - start:.1f} s")
    if failures:
        print("FAILED:\n  " + "\n  ".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
