"""A plan walked in MuJoCo, open-loop or under the stabilizer
(sim/stabilizer.py), with pushes and model errors (docs/simulation.md,
*Closed loop*).

usage: python sim/walk.py GAITPLAN_BINARY WORK_DIR --input REQUEST.json
         [--op evaluate|plan|optimise] [--controller on|off]
         [--push DIRECTION,PHASE,IMPULSE] [--trunk-mass-scale S]
         [--trunk-com-shift DZ] [--robustness] [--periods N]
prints one JSON object (see `report`): the walk's outcome and CoP tracking,
with --robustness the pushes survived (`push_survival`) and the model
errors (`model_error_survival`).
"""

import argparse
import copy
import json
import os
import subprocess
import sys

import mujoco
import numpy as np

import dynamic
import kinematic
import stabilizer

# The joint servos under the stabilizer: softer than the open-loop replay's
# (sim/dynamic.py, kp 30 000, kv 600), which with MuJoCo's stiff heel and toe
# contacts make the feet bounce (docs/simulation.md, *Closed loop*).
KP = 3000.0  # N m / rad
KV = 100.0   # N m s / rad
TOLERANCE = 0.10     # trunk height and forward progress, relative to the plan
PUSH_DURATION = 0.1  # s
CONTROL_PERIOD = 1e-3  # s: the stabilizer at 1 kHz (the simulator steps at 2 kHz)
DIRECTIONS = {"forward": (1.0, 0.0), "backward": (-1.0, 0.0), "left": (0.0, 1.0), "right": (0.0, -1.0)}
# Push instants in a steady step, step-local (s) from the gait's timing:
# the start of double support, the start, middle and end of single support
# (a push ending at the end).
PHASES = ("double_support_start", "single_support_start", "single_support_middle", "single_support_end")


def export(gaitplan, work, request, op, name="plan"):
    """`gaitplan export --format mjcf` of a request; returns its directory."""
    path = f"{work}/{name}.json"
    with open(path, "w") as f:
        json.dump(request, f)
    out = f"{work}/{name}-mjcf"
    subprocess.run([gaitplan, "export", "--format", "mjcf", "--op", op, "--input", path,
                    "--output", out], check=True, stderr=subprocess.DEVNULL)
    return out


def answer(gaitplan, work, request, op, name="plan"):
    """gaitplan's own answer to the request (its margins)."""
    path = f"{work}/{name}.json"
    with open(path, "w") as f:
        json.dump(request, f)
    out = subprocess.run([gaitplan, op, "--input", path], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def timing(request):
    """(step period, double support, steps) of a request: its gait, else the defaults."""
    gait = request.get("gait", {})
    return gait.get("step_period", 0.9), gait.get("double_support", 0.18), request.get("steps")


class Robot:
    """The exported model with a position servo beside each motor (the
    open-loop replay's, sim/dynamic.py), possibly with a model error."""

    def __init__(self, directory, trunk_mass_scale=1.0, trunk_com_shift=0.0, hip_shift=0.0, periods=None):
        with open(f"{directory}/gaitplan.xml") as f:
            xml = f.read()
        nominal = mujoco.MjModel.from_xml_string(xml)
        self.joints = [nominal.joint(i).name for i in range(nominal.njnt)]
        self.actuated = [nominal.actuator(i).name for i in range(nominal.nu)]
        servos = "".join(f'    <position name="{j}_servo" joint="{j}" kp="{KP}" kv="{KV}"/>\n'
                         for j in self.actuated)
        xml = xml.replace("  </actuator>", servos + "  </actuator>")
        self.nominal = mujoco.MjModel.from_xml_string(xml)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.lateral = "root_y" in self.joints
        trunk = self.model.body("trunk").id
        self.trunk = trunk
        self.perturbed = trunk_mass_scale != 1.0 or trunk_com_shift != 0.0
        self.model.body_mass[trunk] *= trunk_mass_scale
        self.model.body_inertia[trunk] *= trunk_mass_scale
        self.model.body_ipos[trunk][2] += trunk_com_shift
        _, self.table = kinematic.load(directory)
        if periods:
            self.table = steady_steps(self.table, self.joints, periods)
        self.feet = [[g for g in range(self.model.ngeom)
                      if self.model.geom_bodyid[g] == self.model.body(f"{s}_foot").id
                      and self.model.geom_contype[g]] for s in ("left", "right")]
        self.foot_of = {g: f for f, gs in enumerate(self.feet) for g in gs}
        self.mass = float(self.nominal.body_subtreemass[trunk])
        if hip_shift:
            self.shift_hip(hip_shift)

    def shift_hip(self, dx):
        """Moves the plan's hip by dx forward at every sample (every knot of
        its spline moved by dx), the legs re-solved so that the feet keep
        their planned poses (Newton on each foot's Jacobian); the joint
        rates get the change's derivative, the torques are kept (their
        change is O(dx))."""
        model, table = self.nominal, self.table
        data = mujoco.MjData(model)
        qpos = np.stack([table[f"qpos_{j}"] for j in self.joints], axis=1)
        shifted = qpos.copy()
        shifted[:, 0] += dx
        lateral = self.lateral
        rows = list(range(6)) if lateral else [0, 2, 4]
        legs = [[model.jnt_dofadr[model.joint(j).id] for j in self.actuated if j.startswith(s)]
                for s in ("left", "right")]
        bodies = [model.body(f"{s}_foot").id for s in ("left", "right")]
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        for k in range(len(qpos)):
            data.qpos[:] = qpos[k]
            mujoco.mj_kinematics(model, data)
            targets = [(data.xpos[b].copy(), data.xmat[b].reshape(3, 3).copy()) for b in bodies]
            for _ in range(4):
                data.qpos[:] = shifted[k]
                mujoco.mj_kinematics(model, data)
                for leg, body, (pos, rot) in zip(legs, bodies, targets):
                    e = rot @ data.xmat[body].reshape(3, 3).T
                    err = np.concatenate([pos - data.xpos[body],
                                          0.5 * np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])])
                    mujoco.mj_jacBody(model, data, jacp, jacr, body)
                    jac = np.vstack([jacp, jacr])[rows]
                    shifted[k, leg] += stabilizer.damped_solve(jac[:, leg], err[rows])
        rate = np.gradient(shifted - qpos, table["time"], axis=0)
        for i, j in enumerate(self.joints):
            table[f"qpos_{j}"] = shifted[:, i]
            table[f"qvel_{j}"] = table[f"qvel_{j}"] + rate[:, i]


class Walk:
    """One simulated walk: the state, the stabilizer's state and the record.
    `fork` copies it (the simulator's data included) to try pushes from a
    common state."""

    def __init__(self, robot, controller=True, gains=stabilizer.Gains()):
        self.robot = robot
        model, table = robot.model, robot.table
        self.data = mujoco.MjData(model)
        self.plan = stabilizer.Plan(robot.nominal, table, robot.joints, robot.feet, robot.lateral)
        self.control = stabilizer.Stabilizer(robot.nominal, self.plan, robot.feet, robot.lateral, gains)
        self.closed = controller
        self.tau = np.stack([table[f"ctrl_{j}"] for j in robot.actuated], axis=1)
        self.dofs = [model.jnt_dofadr[model.joint(j).id] for j in robot.actuated]
        self.ref_q, self.ref_v = self.plan.qpos[:, self.dofs].copy(), self.plan.qvel[:, self.dofs].copy()
        self.data.qpos[:] = self.plan.qpos[0]
        self.data.qvel[:] = self.plan.qvel[0]
        mujoco.mj_forward(model, self.data)
        self.estimate = mujoco.MjData(robot.nominal) if robot.perturbed else None
        self.dt = model.opt.timestep
        self.every = max(1, int(round(CONTROL_PERIOD / self.dt)))
        self.per_sample = int(round((self.plan.ts[1] - self.plan.ts[0]) / self.dt))
        self.offsets = np.zeros(model.nv)
        self.measured = np.zeros((2, 3))    # per foot: F_z, F_z x, F_z y over the control period
        self.push = None                    # (start, end, force xyz)
        self.k = 0
        self.anchor = {}                    # loaded sphere -> where its contact began
        self.slip = 0.0
        self.record = {name: [] for name in ("t", "x", "z", "cop", "zmp", "zmp_feet")}
        self.fell_at = None

    def plan_corners(self, k, f):
        """The plan's touching contact spheres of foot f at sample k, (x, y)."""
        return self.plan.corners[k, f][self.plan.touching[k, f]]

    def fork(self):
        other = copy.copy(self)
        other.data = copy.copy(self.data)
        other.control = self.control.fork()
        other.record = {name: list(v) for name, v in self.record.items()}
        other.anchor = dict(self.anchor)
        other.measured = self.measured.copy()
        other.offsets = self.offsets.copy()
        return other

    def contacts(self):
        """The contact forces of the step just taken: per foot F_z and its
        moments, and the slip of every loaded sphere since it touched."""
        model, data = self.robot.model, self.data
        force = np.zeros(6)
        feet = np.zeros((2, 3))
        loaded = set()
        for i in range(data.ncon):
            contact = data.contact[i]
            mujoco.mj_contactForce(model, data, i, force)
            geom = contact.geom2 if contact.geom2 in self.robot.foot_of else contact.geom1
            foot = self.robot.foot_of.get(geom)
            if foot is None or force[0] <= 0:
                continue
            feet[foot] += force[0] * np.array([1.0, contact.pos[0], contact.pos[1]])
            loaded.add(geom)
            at = data.geom_xpos[geom][:2]
            start = self.anchor.setdefault(geom, at.copy())
            self.slip = max(self.slip, float(np.linalg.norm(at - start)))
        for geom in list(self.anchor):
            if geom not in loaded:
                del self.anchor[geom]
        return feet

    def step_window(self):
        """Simulates the window from sample k to k + 1 (5 ms) and records
        its centre of pressure (force-weighted over its steps)."""
        model, data, plan, robot = self.robot.model, self.data, self.plan, self.robot
        k = self.k
        load = np.zeros(3)
        nu = len(robot.actuated)
        trunk = robot.trunk
        for i in range(self.per_sample):
            t = plan.ts[k] + i * self.dt
            mujoco.mj_step1(model, data)
            if self.closed and i % self.every == 0:
                feet = self.measured / self.every
                feet = [(f[0], f[1] / f[0], f[2] / f[0]) if f[0] > 1e-9 else (0.0, 0.0, 0.0) for f in feet]
                state = data
                if self.estimate is not None:  # the controller's own (nominal) model's CoM
                    self.estimate.qpos[:], self.estimate.qvel[:] = data.qpos, data.qvel
                    mujoco.mj_kinematics(robot.nominal, self.estimate)
                    mujoco.mj_comPos(robot.nominal, self.estimate)
                    mujoco.mj_comVel(robot.nominal, self.estimate)
                    state = self.estimate
                mujoco.mj_subtreeVel(robot.nominal if self.estimate is not None else model, state)
                self.offsets = self.control.update(state, t, self.every * self.dt, feet)
                self.measured[:] = 0.0
            ref, ref_vel = dynamic.hermite(t, plan.ts, self.ref_q, self.ref_v)
            s = i / self.per_sample
            data.ctrl[:nu] = (1 - s) * self.tau[k] + s * self.tau[k + 1] + KV * ref_vel
            data.ctrl[nu:] = ref + self.offsets[self.dofs]
            if self.push and self.push[0] <= t < self.push[1]:
                data.xfrc_applied[trunk, :3] = self.push[2]
            else:
                data.xfrc_applied[trunk, :3] = 0.0
            mujoco.mj_step2(model, data)
            feet = self.contacts()
            self.measured += feet
            load += feet.sum(axis=0)
        self.k += 1
        rec = self.record
        rec["t"].append(plan.ts[self.k])
        rec["x"].append(data.qpos[0])
        rec["z"].append(data.qpos[robot.joints.index("root_z")])
        rec["cop"].append(load[1:] / load[0] if load[0] > 1e-9 else [np.nan, np.nan])
        rec["zmp"].append(list(plan.zmp[self.k]) + ([0.0] if not robot.lateral else []))
        # The planned ZMP relative to the feet where they are (the stabilizer's reference).
        offset = self.control.feet_offset(data, plan.ts[self.k])
        offset = np.zeros(2) if offset is None else np.append(offset, 0.0)[:2]
        rec["zmp_feet"].append(np.array(rec["zmp"][-1]) + offset)
        z_plan = plan.qpos[self.k, robot.joints.index("root_z")]
        if not np.isfinite(data.qpos).all() or abs(data.qpos[robot.joints.index("root_z")] - z_plan) > TOLERANCE * z_plan:
            self.fell_at = float(plan.ts[self.k])

    def run(self, until=None):
        """Steps to sample `until` (the end), stopping at a fall."""
        until = len(self.plan.ts) - 1 if until is None else until
        while self.k < until and self.fell_at is None:
            self.step_window()
        return self

    def outcome(self):
        """walked, fell_at, progress, trunk_height_error (see report)."""
        plan, robot = self.plan, self.robot
        z = robot.joints.index("root_z")
        n = len(self.record["t"])
        height = np.abs(np.array(self.record["z"]) - plan.qpos[1:n + 1, z]).max() / plan.qpos[:, z].min()
        progress = (self.record["x"][-1] - plan.qpos[0, 0]) / (plan.qpos[-1, 0] - plan.qpos[0, 0])
        walked = self.fell_at is None and n == len(plan.ts) - 1 \
            and height <= TOLERANCE and abs(progress - 1) <= TOLERANCE
        return walked, height, progress


def mirrored(name):
    """A column's name and sign in the mirror image of the gait about the
    x-z plane (the next step of a steady period: the legs' roles swapped)."""
    for a, b in (("left_", "right_"), ("right_", "left_")):
        if a in name:
            name = name.replace(a, b)
            break
    lateral = ("root_y", "root_yaw", "root_roll", "hip_yaw", "hip_roll", "ankle_roll")
    flip = any(name.endswith(j) for j in lateral) or name in ("zmp_y",) or name.endswith("_y") \
        or name.endswith("yaw_moment")
    return name, -1.0 if flip else 1.0


def steady_steps(table, joints, periods):
    """The steady period of an export without `steps` repeated `periods`
    times: each next step the mirror image of the last (legs swapped, the
    lateral coordinates negated), moved on by the step (the hip's advance
    over the period). Starts and ends in the steady gait, not at rest."""
    n = len(table["time"])
    period = table["time"][-1] - table["time"][0]
    step = table["qpos_root_x"][-1] - table["qpos_root_x"][0]
    forward = {"qpos_root_x", "zmp_x", "left_at_x", "right_at_x"}
    out = {name: [] for name in table}
    for j in range(periods):
        rows = slice(0 if j == 0 else 1, n)
        for name in table:
            source, sign = mirrored(name) if j % 2 else (name, 1.0)
            value = sign * table[source][rows]
            if name == "time":
                value = table["time"][rows] + j * period
            elif name in forward:
                value = value + j * step
            out[name].append(value)
    return {name: np.concatenate(parts) for name, parts in out.items()}


def cop_errors(walk, step_period, double_support, steps, reference="zmp_feet"):
    """CoP - planned ZMP per phase (m): RMS and max of the distance. The
    reference is the plan's ZMP relative to the feet where they stand
    ("zmp_feet", what the stabilizer tracks) or in the world ("zmp")."""
    t = np.array(walk.record["t"])
    dims = 2 if walk.robot.lateral else 1  # the planar robot's contacts' y are its legs' offsets
    e = np.linalg.norm((np.array(walk.record["cop"], dtype=float) - np.array(walk.record[reference]))[:, :dims], axis=1)
    local = np.mod(t, step_period)
    double = (local < double_support + 1e-9) | (local > step_period - 1e-9)
    phases = {"steady": np.ones_like(t, dtype=bool)}  # a repeated steady period
    if steps is not None:
        phases = {"start": (t < 2 * step_period), "steady": (t >= 2 * step_period) & (t < (steps + 2) * step_period),
                  "end": t >= (steps + 2) * step_period}
    phases.update({"single_support": ~double, "double_support": double})
    out = {}
    for name, inside in phases.items():
        err = e[inside & np.isfinite(e)]
        out[name] = {"rms": float(np.sqrt(np.mean(err**2))) if len(err) else None,
                     "max": float(err.max()) if len(err) else None}
    return out


def report(walk, request):
    """The JSON object walk.sh prints for one walk."""
    walked, height, progress = walk.outcome()
    step_period, double_support, steps = timing(request)
    errors = cop_errors(walk, step_period, double_support, steps)
    t = np.array(walk.record["t"])
    e = np.array(walk.record["cop"], dtype=float)
    return {"walked": bool(walked), "fell_at": walk.fell_at, "progress": float(progress),
            "trunk_height_error": float(height), "simulated": float(t[-1]) if len(t) else 0.0,
            "duration": float(walk.plan.ts[-1]),
            "cop_rms": {k: v["rms"] for k, v in errors.items()},
            "cop_max": {k: v["max"] for k, v in errors.items()},
            "windows_without_contact": int(np.sum(~np.isfinite(e[:, 0]))),
            "contact_slip": walk.slip}


def push_instant(phase, step_period, double_support, step):
    """The push's start (absolute, s) in steady step `step`."""
    local = {"double_support_start": 0.0, "single_support_start": double_support,
             "single_support_middle": 0.5 * (double_support + step_period),
             "single_support_end": step_period - PUSH_DURATION}[phase]
    return step * step_period + local


def ankle_bound(walk, direction, start):
    """m w d: d the planned ZMP's distance to the support polygon's edge in
    the push's direction (the impulse the ankle strategy can take: it moves
    the DCM by J / (m w), the ZMP can follow it to the edge). d is the
    smallest over the push's samples (a push at the start of single support
    is taken on the stance foot alone)."""
    plan = walk.plan
    k0, _ = plan.at(start)
    k1, _ = plan.at(start + PUSH_DURATION)
    d = min(edge_distance(walk, direction, k) for k in range(k0, k1 + 1))
    return walk.robot.mass * plan.omega * d, d


def edge_distance(walk, direction, k):
    """The planned ZMP's distance at sample k to the edge, along
    `direction`, of the polygon of the plan's touching contact spheres."""
    plan = walk.plan
    points = [walk.plan_corners(k, f) for f in range(2)]
    support = np.concatenate(points)
    u = np.array(direction)
    zmp = np.append(plan.zmp[k], 0.0)[:2]
    if not walk.robot.lateral:
        edge = support[:, 0].max() if u[0] > 0 else support[:, 0].min()
        return max(0.0, (edge - zmp[0]) * u[0])
    hull = stabilizer.convex_hull(support)
    d = np.inf
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):  # the ray from the ZMP along u
        edge = b - a
        den = u[0] * edge[1] - u[1] * edge[0]
        if abs(den) < 1e-12:
            continue
        w = a - zmp
        s = (w[0] * edge[1] - w[1] * edge[0]) / den
        r = (w[0] * u[1] - w[1] * u[0]) / den
        if s >= 0 and -1e-12 <= r <= 1 + 1e-12:
            d = min(d, s)
    return 0.0 if not np.isfinite(d) else d


def survives(walk, direction, start, impulse):
    """The walk from `walk`'s state with the push applied completes within the tolerances."""
    trial = walk.fork()
    force = impulse / PUSH_DURATION * np.array([direction[0], direction[1], 0.0])
    trial.push = (start, start + PUSH_DURATION, force)
    trial.run()
    return trial.outcome()[0]


def largest(ok, high, iterations=7):
    """Bisection for the largest x in [0, high] with ok(x), assuming ok is
    monotone; (x, whether high itself was survived)."""
    if ok(high):
        return high, True
    lo, hi = 0.0, high
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo, False


def push_step(request, periods=None):
    """The steady step pushed: the middle one of the walk."""
    _, _, steps = timing(request)
    return periods // 2 if periods else (steps // 2 + 2) if steps else 0


def push_survival(robot, request, controller=True, gains=stabilizer.Gains(), phases=PHASES,
                  directions=None, iterations=7, periods=None):
    """The largest impulse at the trunk's CoM (0.1 s) survived, per direction
    and phase, as N s and as a fraction of m w d."""
    step_period, double_support, steps = timing(request)
    step = push_step(request, periods)
    base = Walk(robot, controller, gains)
    if directions is None:
        directions = list(DIRECTIONS) if robot.lateral else ["forward", "backward"]
    out = {}
    for phase in phases:
        start = push_instant(phase, step_period, double_support, step)
        base.run(int(np.floor(start / (base.plan.ts[1] - base.plan.ts[0]) + 1e-9)))
        for name in directions:
            u = DIRECTIONS[name]
            bound, d = ankle_bound(base, u, start)
            high = max(3.0 * bound, 60.0)
            impulse, capped = largest(lambda j: survives(base, u, start, j), high, iterations)
            out[f"{name},{phase}"] = {"impulse": impulse, "at_least": capped, "m_omega_d": bound,
                                      "d": d, "fraction": impulse / bound if bound > 0 else None,
                                      "time": start}
    return out


def model_error_survival(directory, request, controller=True, gains=stabilizer.Gains(), iterations=6,
                         periods=None):
    """The largest trunk mass error (scale above and below 1) and trunk CoM
    height error (up and down, m) walked with the plan unchanged."""
    walks = lambda **error: Walk(Robot(directory, periods=periods, **error), controller, gains).run().outcome()[0]
    heavier, heavier_capped = largest(lambda x: walks(trunk_mass_scale=1 + x), 2.0, iterations)
    lighter, lighter_capped = largest(lambda x: walks(trunk_mass_scale=1 - x), 0.9, iterations)
    up, up_capped = largest(lambda x: walks(trunk_com_shift=x), 0.3, iterations)
    down, down_capped = largest(lambda x: walks(trunk_com_shift=-x), 0.3, iterations)
    # "at_least": the bracket's end itself was walked (the bisection's upper bound).
    return {"trunk_mass_scale": {"low": 1 - lighter, "high": 1 + heavier,
                                 "at_least": [lighter_capped, heavier_capped]},
            "trunk_com_shift": {"down": -down, "up": up, "at_least": [down_capped, up_capped]}}


def main(argv):
    # MuJoCo prints its warnings (an unstable step, which counts as a fall)
    # on standard output: the JSON object alone goes there.
    out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("gaitplan")
    parser.add_argument("work")
    parser.add_argument("--input", required=True)
    parser.add_argument("--op", default="evaluate", choices=["evaluate", "plan", "optimise"])
    parser.add_argument("--controller", default="on", choices=["on", "off"])
    parser.add_argument("--push", help="DIRECTION,PHASE,IMPULSE: e.g. forward,single_support_middle,20")
    parser.add_argument("--trunk-mass-scale", type=float, default=1.0)
    parser.add_argument("--trunk-com-shift", type=float, default=0.0)
    parser.add_argument("--robustness", action="store_true")
    parser.add_argument("--periods", type=int, help="a request without steps: its steady period repeated "
                        "this many times, each step the mirror image of the last")
    args = parser.parse_args(argv)
    with open(args.input) as f:
        request = json.load(f)
    directory = export(args.gaitplan, args.work, request, args.op)
    controller = args.controller == "on"
    if args.periods and request.get("steps") is not None:
        parser.error("--periods: for a request without steps")
    robot = Robot(directory, args.trunk_mass_scale, args.trunk_com_shift, periods=args.periods)
    walk = Walk(robot, controller)
    step_period, double_support, steps = timing(request)
    if args.push:
        name, phase, impulse = args.push.split(",")
        if name not in DIRECTIONS or phase not in PHASES:
            parser.error(f"--push: DIRECTION one of {list(DIRECTIONS)}, PHASE one of {list(PHASES)}")
        if not robot.lateral and DIRECTIONS[name][1]:
            parser.error("--push: a planar export has no sideways motion; push it forward or backward")
        start = push_instant(phase, step_period, double_support, push_step(request, args.periods))
        u = DIRECTIONS[name]
        walk.push = (start, start + PUSH_DURATION, float(impulse) / PUSH_DURATION * np.array([u[0], u[1], 0.0]))
    walk.run()
    result = {"controller": controller, **report(walk, request)}
    margin = answer(args.gaitplan, args.work, request, args.op).get("margin", {})
    result["margin"] = margin.get("min")
    if args.robustness:
        result["pushes"] = push_survival(robot, request, controller, periods=args.periods)
        result["model_error"] = model_error_survival(directory, request, controller, periods=args.periods)
    print(json.dumps(result, indent=2), file=out)
    out.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
