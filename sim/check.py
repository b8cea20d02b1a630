"""The MuJoCo check of .ci/run (docs/simulation.md): gaitplan's exports
loaded in MuJoCo, kinematically (inverse dynamics -> ZMP), dynamically
(forward simulation on MuJoCo's contact model, open-loop) and in closed loop
under the balance controller (sim/stabilizer.py, sim/walk.py).

usage: python sim/check.py GAITPLAN_BINARY WORK_DIR [SVG]
(SVG: where to draw planned ZMP vs simulated centre of pressure)
"""

import concurrent.futures
import json
import subprocess
import sys
import time

import numpy as np

import dynamic
import kinematic
import plot
import walk

ZMP_TOLERANCE = 1e-9  # m

# The paper's presets at their 5 mm grid optima (docs/results.md).
KINEMATIC_CASES = {
    "paper-fig7": {"preset": "paper-fig7", "hip": {"x_sd": 0.17, "x_ed": 0.30}},
    "paper-fig8": {"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}},
}


# The lateral plane (docs/model.md §11): both presets in 3-D at the 5 mm
# plans' optimum of each preset's sagittal knots and the lateral knots
# (-0.025, 0.03); and fig8 with wider, unequal widths, anisotropic inertias
# (each a rigid body's: MuJoCo requires A + B >= C) and a larger sway.
TORQUE_TOLERANCE = 1e-6  # N m
LATERAL_CASES = {
    "paper-fig7 lateral": {"preset": "paper-fig7", "lateral": {},
                           "hip": {"x_sd": 0.17, "x_ed": 0.30, "y_s": -0.025, "y_e": 0.03}},
    "paper-fig8 lateral": {"preset": "paper-fig8", "lateral": {},
                           "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.025, "y_e": 0.03}},
    "paper-fig8 lateral, widths 0.18/0.12/0.24, anisotropic": {
        "preset": "paper-fig8",
        "lateral": {"hip_width": 0.18, "foot_width": 0.12, "step_width": 0.24},
        "robot": {"trunk": {"inertia_roll": 0.9, "inertia_yaw": 0.4},
                  "thigh": {"inertia_roll": 0.17, "inertia_yaw": 0.02},
                  "shin": {"inertia_roll": 0.085, "inertia_yaw": 0.01},
                  "foot": {"inertia_roll": 0.004, "inertia_yaw": 0.012}},
        "hip": {"x_sd": 0.15, "x_ed": 0.30, "y_s": -0.04, "y_e": 0.05}},
    # The 3-D optimiser's optimum: the hip and sway through its x and y knots.
    "paper-fig8 lateral optimum": {"preset": "paper-fig8", "lateral": {}},
}
LATERAL_OPS = {"paper-fig8 lateral optimum": "optimise"}

# Footstep walks (docs/model.md §12): docs/api.md's turning, stepping example
# (one step slower and lower) as evaluate answers it and as optimise does,
# and a quarter turn in eight steps with a side step, anisotropic inertias.
FOOTSTEPS = [
    {"side": "left", "x": 0.0, "y": 0.1},
    {"side": "right", "x": 0.0, "y": -0.1},
    {"side": "left", "x": 0.3, "y": 0.12, "yaw": 0.15},
    {"side": "right", "x": 0.55, "y": -0.05, "yaw": 0.3,
     "gait": {"step_period": 0.8, "apex_lift": 0.05}},
    {"side": "left", "x": 0.7, "y": 0.2, "yaw": 0.3},
    {"side": "right", "x": 0.75, "y": 0.02, "yaw": 0.3},
]


def quarter_turn(width=0.2, advance=0.3):
    """Both feet at rest at the origin, then seven steps turning by pi/14
    each and a closing step beside the last."""
    out, c = [], np.zeros(2)
    def place(c, yaw, i):
        w = 0.5 * width if i % 2 == 0 else -0.5 * width
        return {"side": "left" if i % 2 == 0 else "right",
                "x": float(c[0] - w * np.sin(yaw)), "y": float(c[1] + w * np.cos(yaw)), "yaw": yaw}
    out += [place(c, 0.0, 0), place(c, 0.0, 1)]
    for k in range(1, 8):
        yaw = np.pi / 2 * k / 7
        c = c + advance * np.array([np.cos(yaw), np.sin(yaw)])
        out.append(place(c, yaw, k + 1))
    out.append(place(c, np.pi / 2, 9))
    return out


# Three strides up 0.08 m treads onto a landing (docs/model.md §12, raised
# patches): each foot climbs 0.16 m per stride after the first.
STAIRS = [
    {"side": "left", "x": 0.0, "y": 0.1},
    {"side": "right", "x": 0.0, "y": -0.1},
    {"side": "left", "x": 0.3, "y": 0.1, "z": 0.08},
    {"side": "right", "x": 0.6, "y": -0.1, "z": 0.16},
    {"side": "left", "x": 0.9, "y": 0.1, "z": 0.24},
    {"side": "right", "x": 1.2, "y": -0.1, "z": 0.24},
    {"side": "left", "x": 1.2, "y": 0.1, "z": 0.24},
]

def replanned(gaitplan, request, t, offset=0.02, rate=0.1):
    """`request` with `from`: its optimised walk's hip at the sample at `t`
    (rates and accelerations by central differences), moved by `offset` m
    and `rate` m/s in x and y (docs/api.md `replan`)."""
    planned = json.loads(subprocess.run(
        [gaitplan, "optimise", "--input", "-", "--series"], input=json.dumps(request),
        capture_output=True, text=True, check=True).stdout)["walk"]["series"]
    k = int(np.searchsorted(planned["t"], t - 1e-9))
    dt = planned["t"][k + 1] - planned["t"][k]
    d = lambda v: (v[k + 1] - v[k - 1]) / (2 * dt)
    dd = lambda v: (v[k + 1] - 2 * v[k] + v[k - 1]) / dt ** 2
    x, y, yaw = planned["hip_x"], planned["hip_y"], planned["hip_yaw"]
    return {**request, "from": {"t": planned["t"][k], "hip": {
        "x": x[k] + offset, "y": y[k] + offset, "z": planned["hip_z"][k], "yaw": yaw[k],
        "velocity": {"x": d(x) + rate, "y": d(y) + rate, "yaw": d(yaw)},
        "acceleration": {"x": dd(x), "y": dd(y)}}}}


FOOTSTEP_CASES = [
    ("footsteps, the api.md example, evaluate", "evaluate",
     {"preset": "paper-fig8", "lateral": {}, "hip": {"x_sd": 0.17, "x_ed": 0.325},
      "footsteps": FOOTSTEPS}),
    ("footsteps, the api.md example, optimise", "optimise",
     {"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 2, "footsteps": FOOTSTEPS}),
    ("footsteps, a quarter turn in 8 steps, anisotropic, evaluate", "evaluate",
     {"preset": "paper-fig7", "lateral": {},
      "robot": {"trunk": {"inertia_roll": 0.9, "inertia_yaw": 0.4},
                "foot": {"inertia_roll": 0.004, "inertia_yaw": 0.012}},
      "hip": {"x_sd": 0.17, "x_ed": 0.30, "y_s": -0.025, "y_e": 0.03},
      "footsteps": quarter_turn()}),
    ("footsteps, up three treads onto a landing, optimise", "optimise",
     {"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 2, "footsteps": STAIRS}),
]


# Terrain cases (docs/terrain.md's check values): paper-fig7 on a slope of
# 0.1 rad, and up stairs of 0.1 m at hip height 0.595 m; the exported MJCF
# stands on the same ground.
SLOPE = 0.1
RISE = 0.1
TERRAIN_CASES = {
    "paper-fig7 slope 0.1 rad": (
        {"preset": "paper-fig7", "terrain": {"kind": "slope", "angle": SLOPE},
         "hip": {"x_sd": 0.17, "x_ed": 0.30}}, SLOPE, 0.0),
    "paper-fig7 stairs 0.1 m": (
        {"preset": "paper-fig7", "gait": {"hip_height": 0.595},
         "terrain": {"kind": "stairs", "rise": RISE},
         "hip": {"x_sd": 0.145, "x_ed": 0.28}}, 0.0, RISE),
}


# The lateral plane on the same terrains (docs/model.md §11, on slopes and
# stairs): the steady period and a walk of 2 steps at the sagittal cases'
# knots, and fig7's 3-D optimum on the slope; the ZMP on the slope's plane
# or the rear tread's, x and y.
LATERAL_TERRAIN_CASES = [
    ("paper-fig7 lateral, slope 0.1 rad", "evaluate",
     {**TERRAIN_CASES["paper-fig7 slope 0.1 rad"][0], "lateral": {}}, SLOPE),
    ("paper-fig7 lateral, stairs 0.1 m", "evaluate",
     {**TERRAIN_CASES["paper-fig7 stairs 0.1 m"][0], "lateral": {}}, 0.0),
    ("paper-fig7 lateral optimum m = 2, slope 0.1 rad", "optimise",
     {"preset": "paper-fig7", "terrain": {"kind": "slope", "angle": SLOPE}, "lateral": {},
      "knots_per_phase": 2}, SLOPE),
]


def rear_tread(rise, steps):
    """The height of the step's rear foothold at walk time t (docs/walk.md
    §6): P_(j-1) in step j, P_0 in steps 0 and 1, P_(N+2) after the last
    stride; one steady period stands on P_0."""
    if steps is None:
        return lambda t: 0.0
    return lambda t: rise * min(max(np.floor(t / STEP_PERIOD + 1e-9) - 1, 0), steps + 2)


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


# A plan with a margin of at least +50 mm (paper-fig8 optimised with four
# knots per phase, +105 mm) and a hip far outside the stable region (-0.51 m),
# each as a walk of six steady steps.
WALKING = ("optimise", {"preset": "paper-fig8", "knots_per_phase": 4, "steps": 6})
FALLING = ("evaluate", {"preset": "paper-fig8", "gait": {"hip_height": 0.68},
                        "hip": {"x_sd": 0.25, "x_ed": 0.25}, "steps": 6})
STEP_PERIOD, DOUBLE_SUPPORT, STEPS = 0.9, 0.18, 6
TOLERANCE = 0.10  # trunk height and forward progress, relative to the plan


def follows_plan(r, duration):
    """Walked to the end with trunk height and progress within 10 %."""
    height = np.abs(r["z"] - r["z_plan"]).max() / r["z_plan"].min()
    progress = (r["x"][-1] - r["x"][0]) / (r["x_plan"][-1] - r["x_plan"][0])
    finished = r["t"][-1] >= duration - 1e-9
    ok = finished and height <= TOLERANCE and abs(progress - 1) <= TOLERANCE
    return ok, finished, height, progress


def cop_errors(r):
    """CoP - planned ZMP per phase: (phase, RMS, max) [m]."""
    phases = [("start phase", 0, 2 * STEP_PERIOD), ("steady phase", 2 * STEP_PERIOD, (STEPS + 2) * STEP_PERIOD),
              ("end phase", (STEPS + 2) * STEP_PERIOD, np.inf)]
    out = []
    for name, a, b in phases:
        inside = (r["t"] >= a) & (r["t"] < b) & np.isfinite(r["cop"])
        e = r["cop"][inside] - r["zmp"][inside]
        if e.size:  # a fall ends the walk before its later phases
            out.append((name, np.sqrt(np.mean(e**2)), np.abs(e).max()))
    local = np.mod(r["t"], STEP_PERIOD)
    double = (local < DOUBLE_SUPPORT + 1e-9) | (local > STEP_PERIOD - 1e-9)
    for name, inside in [("single support", ~double), ("double support", double)]:
        e = (r["cop"] - r["zmp"])[inside & np.isfinite(r["cop"])]
        if e.size:
            out.append((name, np.sqrt(np.mean(e**2)), np.abs(e).max()))
    return out


def cop_against_motion(r):
    """CoP - the simulated motion's own ZMP, steady phase: (median, RMS) [m]."""
    inside = ((r["t"] >= 2 * STEP_PERIOD) & (r["t"] < (STEPS + 2) * STEP_PERIOD)
              & np.isfinite(r["cop"]) & np.isfinite(r["motion_zmp"]))
    e = (r["cop"] - r["motion_zmp"])[inside]
    f = (r["motion_zmp"] - r["zmp"])[inside]
    return np.median(np.abs(e)), np.sqrt(np.mean(e**2)), np.median(np.abs(f))


# The closed loop (sim/stabilizer.py; docs/simulation.md, *Closed loop*): the
# sagittal optima of both presets with rolling feet (the contacts do not
# slide), each as a walk of ten steady steps, at several knots_per_phase, and
# each also with its hip moved by +-1e-4 m at every knot: all must walk.
# A plan far outside the stable region must fall or leave the plan even so.
def closed_loop_request(preset, knots, **gait):
    return {"preset": preset, "knots_per_phase": knots, "steps": 10,
            "gait": {"foot_model": "rolling", **gait}}


CLOSED_LOOP_WALKING = [
    ("paper-fig8 optimised, m = 0", closed_loop_request("paper-fig8", 0)),
    ("paper-fig8 optimised, m = 4", closed_loop_request("paper-fig8", 4)),
    ("paper-fig7 optimised, m = 2", closed_loop_request("paper-fig7", 2)),
    ("paper-fig7 optimised, m = 8", closed_loop_request("paper-fig7", 8)),
]
HIP_SHIFT = 1e-4  # m
# The 3-D optimum (fig8, lateral, m = 2): its steady period repeated for ten
# steady steps (each the mirror image of the last), and its walk of ten steps
# from rest, whose transitions optimise shapes on their 3-D margins (docs/walk.md
# §7; unshaped, the walk started 56 mm outside the stance sole and fell).
LATERAL_OPTIMUM = {"preset": "paper-fig8", "knots_per_phase": 2, "lateral": {},
                   "gait": {"foot_model": "rolling"}}
CLOSED_LOOP_3D = [("paper-fig8 lateral optimised, m = 2, 10 steady steps", LATERAL_OPTIMUM, 10),
                  ("paper-fig8 lateral optimised, m = 2, walk of 10 steps from rest",
                   {**LATERAL_OPTIMUM, "steps": 10}, None)]
CLOSED_LOOP_FALLING = ("margin -0.51 m (hip 0.25/0.25, z_h 0.68)",
                       {"preset": "paper-fig8", "gait": {"hip_height": 0.68, "foot_model": "rolling"},
                        "hip": {"x_sd": 0.25, "x_ed": 0.25}, "steps": 10})
FALLING_MARGIN = -0.3  # m: the falling plan's margin is below it


def closed_loop_walk(job):
    """One closed-loop walk (a worker process's job): its report."""
    directory, shift, periods, controller, request = job
    robot = walk.Robot(directory, hip_shift=shift, periods=periods)
    return walk.report(walk.Walk(robot, controller).run(), request)


def verdict(r):
    return "walks" if r["walked"] else ("falls" if r["fell_at"] is not None else "leaves the plan")


def closed_loop(gaitplan, work, failures):
    """The closed-loop cases, simulated two at a time (the walks are
    independent and deterministic); prints each outcome and its CoP tracking."""
    print("closed loop: the stabilizer at 1 kHz on servos kp "
          f"{walk.KP:g} N m/rad, kv {walk.KV:g} N m s/rad, plus feed-forward torques")
    jobs, cases = [], []
    for label, request in CLOSED_LOOP_WALKING:
        name = label.replace(" ", "-").replace(",", "").replace("=", "")
        directory = walk.export(gaitplan, work, request, "optimise", name)
        margin = walk.answer(gaitplan, work, request, "optimise", name)["margin"]["min"]
        for shift in (0.0, HIP_SHIFT, -HIP_SHIFT):
            jobs.append((directory, shift, None, True, request))
            cases.append(("sagittal", label, margin, shift))
    for n, (label, request, periods) in enumerate(CLOSED_LOOP_3D):
        name = f"closed-3d-{n}"
        directory = walk.export(gaitplan, work, request, "optimise", name)
        answer = walk.answer(gaitplan, work, request, "optimise", name)
        # A walk from rest is judged by its whole margin, start and stop included.
        margin = (answer["walk"]["margin"]["whole"] if "walk" in answer else answer["margin"])["min"]
        for controller in (True, False):
            jobs.append((directory, 0.0, periods, controller, request))
            cases.append(("3-D", label, margin, controller))
    label, request = CLOSED_LOOP_FALLING
    directory = walk.export(gaitplan, work, request, "evaluate", "closed-fall")
    margin = walk.answer(gaitplan, work, request, "evaluate", "closed-fall")["margin"]["min"]
    jobs.append((directory, 0.0, None, True, request))
    cases.append(("falling", label, margin, None))
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        reports = list(pool.map(closed_loop_walk, jobs))
    for (kind, label, margin, what), r in zip(cases, reports):
        run = (f"simulated {r['simulated']:.2f} of {r['duration']:.2f} s, trunk height off by "
               f"{100 * r['trunk_height_error']:.1f} %, progress {100 * r['progress']:.1f} %")
        if kind == "sagittal":
            which = "plan" if what == 0 else f"hip {what:+g} m"
            print(f"  {label} (steady margin {1000 * margin:+.1f} mm), {which}: {verdict(r)} ({run}); "
                  f"CoP - planned ZMP steady RMS {1000 * (r['cop_rms']['steady'] or np.nan):.1f} mm, "
                  f"max {1000 * (r['cop_max']['steady'] or np.nan):.1f} mm; contacts slipped "
                  f"{1000 * r['contact_slip']:.1f} mm")
            if not r["walked"]:
                failures.append(f"closed loop, {label}, {which}: expected to walk 10 steps, it {verdict(r)}")
        elif kind == "3-D":
            print(f"  {label} (margin {1000 * margin:+.1f} mm), controller {'on' if what else 'off'}: "
                  f"{verdict(r)} ({run}); CoP - planned ZMP RMS {1000 * (r['cop_rms']['steady'] or np.nan):.1f} mm")
            if what and not r["walked"]:
                failures.append(f"closed loop, {label}: expected to walk, it {verdict(r)}")
        else:
            print(f"  {label} (margin {margin:+.3f} m): {verdict(r)} ({run})")
            if r["walked"] or margin >= FALLING_MARGIN:
                failures.append(f"closed loop, {label}: margin {margin:+.3f} m, expected to fall, it {verdict(r)}")


def check_3d(name, case, directory, failures, slope=0.0):
    """MuJoCo's inverse dynamics of one 3-D export against gaitplan's ZMP
    (x, y), torques and contacts: prints the errors, records a failure."""
    ex, ey, tau, root = kinematic.lateral_errors(directory, slope)
    ok = max(ex.max(), ey.max()) <= ZMP_TOLERANCE and tau.max() <= TORQUE_TOLERANCE \
        and root.max() <= TORQUE_TOLERANCE
    print(f"  {name}: {len(ex)} samples, max |ZMP - zmp_x| = {ex.max():.3e} m, "
          f"|ZMP - zmp_y| = {ey.max():.3e} m, |torque - gaitplan's| = {tau.max():.3e} N m, "
          f"root residual {root.max():.3e} {'ok' if ok else 'FAIL'}")
    if not ok:
        failures.append(f"{case}: ZMP off by {ex.max():.3e}/{ey.max():.3e} m, "
                        f"torques by {tau.max():.3e} N m, root residual {root.max():.3e}")


def main(gaitplan, work, svg=None):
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
    for name, (request, slope, rise) in TERRAIN_CASES.items():
        for label, steps in [("steady period", None), ("walk of 2 steps", 2)]:
            req = request if steps is None else {**request, "steps": steps}
            case = f"{name.replace(' ', '-')}-{label.split()[0]}"
            err = kinematic.zmp_errors(export(gaitplan, work, case, req), slope,
                                       rear_tread(rise, steps))
            ok = err.max() <= ZMP_TOLERANCE
            print(f"  {name} {label}: {len(err)} samples, "
                  f"max |ZMP - zmp_x| = {err.max():.3e} m {'ok' if ok else 'FAIL'}")
            if not ok:
                failures.append(f"{case}: ZMP off by {err.max():.3e} m")
    print("kinematic, 3-D: mj_inverse of the floating root and the 6-DoF legs, root wrench -> "
          "(ZMP x, y); joint torques less gaitplan's ground contacts")
    for name, request in LATERAL_CASES.items():
        op = LATERAL_OPS.get(name, "evaluate")
        # The steady period and the 3-D walk around it (docs/walk.md §7).
        for label, req in [("steady period", request),
                           ("walk of 2 steps", {**request, "steps": 2})]:
            case = f"{name}-{label.split()[0]}".replace(" ", "-").replace(",", "").replace("/", "-")
            check_3d(f"{name} {label}", case, export(gaitplan, work, case, req, op=op), failures)
    for name, op, request, slope in LATERAL_TERRAIN_CASES:
        for label, req in [("steady period", request),
                           ("walk of 2 steps", {**request, "steps": 2})]:
            case = f"{name}-{label.split()[0]}".replace(" ", "-").replace(",", "").replace("=", "")
            check_3d(f"{name} {label}", case, export(gaitplan, work, case, req, op=op), failures,
                     slope)
    # A replanned continuation (docs/api.md `replan`): the example's walk
    # 2 cm and 0.1 m/s off its plan at mid single support of its third step.
    example = {"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 2,
               "footsteps": FOOTSTEPS}
    replan_case = ("footsteps, the api.md example, replanned at 1.3 s 2 cm and 0.1 m per s off its plan",
                   "replan", replanned(gaitplan, example, 1.3))
    for name, op, request in FOOTSTEP_CASES + [replan_case]:
        case = name.replace(" ", "-").replace(",", "").replace(".", "")
        check_3d(name, case, export(gaitplan, work, case, request, op=op), failures)
    # Open loop the optimum's walk is a measurement, not a verdict: with no
    # balance controller an error in the divergent component of motion grows
    # like e^(omega t), and the same optimum 1e-6 m apart may walk or fall
    # (docs/simulation.md). The closed loop below judges the plans; the
    # falling plan must fall either way.
    print(f"dynamic, open loop (reported; the closed loop judges): servos kp {dynamic.KP:g} "
          f"N m/rad, kv {dynamic.KV:g} N m s/rad, plus feed-forward torques")
    duration = (STEPS + 3) * STEP_PERIOD + DOUBLE_SUPPORT
    for label, (op, request), expect in [("margin +105 mm (optimised paper-fig8)", WALKING, True),
                                          ("margin -0.51 m (hip 0.25/0.25, z_h 0.68)", FALLING, False)]:
        directory = export(gaitplan, work, "walk" if expect else "fall", request, op=op)
        r = dynamic.simulate(directory)
        ok, finished, height, progress = follows_plan(r, duration)
        verdict = "walks the plan" if ok else ("falls" if not finished else "leaves the plan")
        print(f"  {label}: {verdict} (simulated {r['t'][-1]:.2f} of {duration:.2f} s, "
              f"trunk height off by {100 * height:.1f} %, progress {100 * progress:.1f} % of plan)")
        if not expect and ok:
            failures.append(f"{label}: expected to fall, it {verdict}")
        if expect:
            for phase, rms, worst in cop_errors(r):
                print(f"    CoP - planned ZMP, {phase}: RMS {1000 * rms:.1f} mm, max {1000 * worst:.1f} mm")
            median, rms, off = cop_against_motion(r)
            print(f"    CoP - the simulated motion's own ZMP, steady phase: median {1000 * median:.2f} mm, "
                  f"RMS {1000 * rms:.1f} mm; that ZMP - planned: median {1000 * off:.1f} mm")
            print(f"    windows with no loaded contact: {int(np.sum(~np.isfinite(r['cop'])))} of {len(r['cop'])}")
            if svg:
                plot.cop_svg(r, svg)
            bare = dynamic.simulate(directory, feed_forward=False)
            ok, finished, _, _ = follows_plan(bare, duration)
            print(f"    without feed-forward: {'walks' if ok else 'falls' if not finished else 'leaves the plan'}"
                  f" (simulated {bare['t'][-1]:.2f} s)")
    closed_loop(gaitplan, work, failures)
    print(f"MuJoCo check: {time.monotonic() - start:.1f} s")
    if failures:
        print("FAILED:\n  " + "\n  ".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:4]))
