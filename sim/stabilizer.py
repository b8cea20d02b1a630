"""The balance controller (docs/simulation.md, *Closed loop*): a walking
stabilizer in the manner of Kajita et al. 2010 (hrpsys `Stabilizer`, LIPM
tracking) and Caron et al. 2019 (lipm_walking_controller), on top of the
plan's joint references and feed-forward torques.

Every control period it reads the simulator's state and contact forces and
returns offsets to the joint references:

- DCM feedback to a desired ZMP, `p_d = p_ref + (1 + k_p/w) dxi + (k_i/w) I`,
  saturated to the support polygon, the integrator held while
  saturated (and leaking, time constant `integrator_leak`);
- the desired ZMP split between the feet (Kajita 2010's ratio: each foot's
  desired CoP is its sole's point nearest `p_d`, the load in inverse
  proportion to those points' distances to `p_d`);
- foot damping: each flat, loaded foot's ankle pitch (and roll in 3-D)
  follows its desired CoP, `dtheta' = -(tau_d - tau)/D - dtheta/T`;
- foot force difference control in double support (and when a swing foot
  touches early): the legs lengthen and shorten by `+-dz/2`,
  `dz' = K (dF_d - dF) - dz/T`;
- the trunk's attitude taken back by the stance legs, a swing leg's foot
  kept on its planned path relative to the stance foot;
- the corrections that move the trunk relative to the feet go through each
  leg's Jacobian (foot body, leg joints): `J_leg dq = d_foot - J_root dr`.

The plan is the export: qpos/qvel per sample, the ZMP, and (computed here
from the reference configuration) the CoM, its velocity and which contact
spheres touch the ground.
"""

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

GRAVITY = 9.81
TOUCH = 1e-3  # m: a contact sphere within this of the ground touches in the plan (gaitplan's contact_tolerance)


@dataclass
class Gains:
    """The stabilizer's gains. Sources: Caron et al. 2019 and its
    lipm_walking_controller (etc/LIPMWalking.conf, HRP-4: DCM prop 5,
    integral 10, integrator time constant 10 s, CoP admittance 0.01 rad/(N m s),
    dfz admittance 1e-4 m/(N s)); Kajita et al. 2010 / hrpsys Stabilizer
    (damping return time constants of about 1.5 s). Retuned for this robot
    where docs/simulation.md says so."""
    dcm_p: float = 6.0           # 1/s, the DCM error's decay rate (k_p); retuned (Caron's 5 = 1 + k_p/w)
    dcm_i: float = 10.0          # 1/s^2 (k_i)
    integrator_leak: float = 10.0  # s
    foot_damping: float = 100.0  # N m s/rad (D = 1/0.01)
    foot_return: float = 1.5     # s (T)
    force_difference: float = 1e-3  # m/(N s) (K); retuned from Caron's 1e-4
    force_return: float = 1.5    # s
    attitude: float = 0.3        # share of the trunk's pitch (and roll) error taken back
    swing_height: float = 1.0    # share of the hip's height error a swing foot takes out
    early_contact: bool = True   # force difference control also on a swing foot's early contact
    force_filter: float = 0.002  # s: the measured forces' low-pass (contact chatter)
    sole_margin: float = 0.015   # m: desired CoPs kept this far inside a sole's edges
    max_tilt: float = 0.1        # rad: the foot damping's offset bound
    max_dz: float = 0.02         # m: the force difference's bound


def convex_hull(points):
    """Counter-clockwise hull of 2-D points (monotone chain)."""
    pts = sorted(set(map(tuple, points)))
    if len(pts) <= 2:
        return np.array(pts)
    cross = lambda o, a, b: (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def nearest_in(points, p):
    """The point of the convex hull of `points` (n x dims) nearest to p."""
    if points.shape[1] == 1:
        lo, hi = points[:, 0].min(), points[:, 0].max()
        return np.array([lo if p[0] < lo else hi if p[0] > hi else p[0]])
    hull = convex_hull(points)
    if len(hull) == 1:
        return hull[0]
    best, inside = None, len(hull) > 2
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        edge = b - a
        if edge[0] * (p[1] - a[1]) - edge[1] * (p[0] - a[0]) < 0:
            inside = False
        s = np.clip(np.dot(p - a, edge) / np.dot(edge, edge), 0.0, 1.0)
        q = a + s * edge
        if best is None or np.sum((p - q) ** 2) < np.sum((p - best) ** 2):
            best = q
    return p.copy() if inside else best


def damped_solve(jac, rhs, damping=1e-3):
    """J dq = rhs in the damped least-squares sense: a leg stretched straight
    (knee at 0, J singular) gets a bounded step."""
    return jac.T @ np.linalg.solve(jac @ jac.T + damping**2 * np.eye(len(rhs)), rhs)


def shrunk(points, margin):
    """The points moved towards their centroid by up to `margin` per axis
    (a sole's polygon shrunk, so a desired CoP never asks for its edge)."""
    if len(points) < 2:
        return points
    centre = points.mean(axis=0)
    off = points - centre
    return centre + np.sign(off) * np.maximum(np.abs(off) - margin, 0.0)


class Plan:
    """The exported reference, with the CoM and the contact state computed
    from its configurations (the same model, so the CoM is the plan's)."""

    def __init__(self, model, table, joints, feet, lateral):
        self.ts = table["time"]
        self.qpos = np.stack([table[f"qpos_{j}"] for j in joints], axis=1)
        self.qvel = np.stack([table[f"qvel_{j}"] for j in joints], axis=1)
        self.zmp = np.stack([table["zmp_x"]] + ([table["zmp_y"]] if lateral else []), axis=1)
        data = mujoco.MjData(model)
        jac = np.zeros((3, model.nv))
        trunk = model.body("trunk").id
        n = len(self.ts)
        self.com, self.com_vel = np.zeros((n, 3)), np.zeros((n, 3))
        self.touching = np.zeros((n, len(feet), len(feet[0])), dtype=bool)  # which spheres touch
        self.foot = np.zeros((n, len(feet), 3))  # the feet's (ankles') positions
        self.corners = np.zeros((n, len(feet), len(feet[0]), 2))  # the spheres' (x, y)
        bodies = [model.geom_bodyid[spheres[0]] for spheres in feet]
        self.flat = np.zeros((n, len(feet)), dtype=bool)
        for k in range(n):
            data.qpos[:] = self.qpos[k]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            self.com[k] = data.subtree_com[trunk]
            mujoco.mj_jacSubtreeCom(model, data, jac, trunk)
            self.com_vel[k] = jac @ self.qvel[k]
            for f, spheres in enumerate(feet):
                xyz = data.geom_xpos[spheres]
                down = xyz[:, 2] - model.geom_size[spheres, 0] < TOUCH
                self.touching[k, f] = down
                self.corners[k, f] = xyz[:, :2]
                self.foot[k, f] = data.xpos[bodies[f]]
                self.flat[k, f] = down.all()
        self.omega = np.sqrt(GRAVITY / self.com[:, 2].mean())
        # One array to interpolate per control period: CoM, its velocity, the
        # ZMP, the feet, the configuration.
        self.packed = np.hstack([self.com, self.com_vel, self.zmp, self.foot.reshape(n, -1), self.qpos])
        z = self.zmp.shape[1]
        self.slices = {"com": slice(0, 3), "com_vel": slice(3, 6), "zmp": slice(6, 6 + z),
                       "foot": slice(6 + z, 12 + z), "qpos": slice(12 + z, None)}
        self.touching_geoms = [[np.array(spheres)[self.touching[k, f]] for f, spheres in enumerate(feet)]
                               for k in range(n)]
        self.in_contact = self.touching.any(axis=2)

    def reference(self, t):
        """The plan at t (linear between samples): k, and a dict of its parts."""
        k, s = self.at(t)
        r = (1 - s) * self.packed[k] + s * self.packed[k + 1]
        return k, {name: r[sl] for name, sl in self.slices.items()}

    def at(self, t):
        """Sample index k with ts[k] <= t and the fraction towards k + 1."""
        k = int(np.clip(np.searchsorted(self.ts, t, side="right") - 1, 0, len(self.ts) - 2))
        return k, (t - self.ts[k]) / (self.ts[k + 1] - self.ts[k])


class Stabilizer:
    """The closed loop's state (integrator, damping and force-difference
    offsets) and its update, one control period at a time."""

    def __init__(self, model, plan, feet, lateral, gains=Gains()):
        self.model, self.plan, self.gains = model, plan, gains
        self.lateral = lateral
        self.dims = 2 if lateral else 1
        self.trunk = model.body("trunk").id
        self.integral = np.zeros(self.dims)
        self.tilt = np.zeros((2, self.dims))    # per foot: ankle pitch (, roll) offsets
        self.dz = 0.0                           # leg length difference, left longer
        sides = ("left", "right")
        self.foot_bodies = [model.body(f"{s}_foot").id for s in sides]
        self.spheres = feet
        leg = ["hip_yaw", "hip_roll", "hip", "knee", "ankle", "ankle_roll"] if lateral else ["hip", "knee", "ankle"]
        self.leg_dofs = [[model.jnt_dofadr[model.joint(f"{s}_{j}").id] for j in leg] for s in sides]
        ankles = ["ankle", "ankle_roll"] if lateral else ["ankle"]
        self.ankle_dofs = [[model.jnt_dofadr[model.joint(f"{s}_{j}").id] for j in ankles] for s in sides]
        self.root_dofs = list(range(6 if lateral else 3))
        # Rows of the foot Jacobian: the constrained directions (planar: x, z, pitch).
        self.rows = list(range(6)) if lateral else [0, 2, 4]
        self.pitch_dof = model.jnt_dofadr[model.joint("root_pitch").id]
        self.z_dof = model.jnt_dofadr[model.joint("root_z").id]
        self.roll_dof = model.jnt_dofadr[model.joint("root_roll").id] if lateral else None
        self.filtered = None
        self.jacp, self.jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        self.log = {"p_d": None, "saturated": False}

    def fork(self):
        """A copy of the loop's state (the model and plan shared)."""
        other = copy.copy(self)
        for name in ("integral", "tilt", "filtered"):
            value = getattr(self, name)
            setattr(other, name, None if value is None else value.copy())
        return other

    def feet_offset(self, data, t, k=None, ref=None):
        """Where the feet in contact in the plan are, less where the plan
        has them (mean, m), or None in flight."""
        plan, d = self.plan, self.dims
        if ref is None:
            k, ref = plan.reference(t)
        feet = ref["foot"].reshape(2, 3)
        offsets = [data.xpos[self.foot_bodies[f]][:d] - feet[f, :d]
                   for f in range(2) if plan.in_contact[k, f]]
        if not offsets:
            return None
        return offsets[0] if len(offsets) == 1 else 0.5 * (offsets[0] + offsets[1])

    def update(self, data, t, dt, feet):
        """Joint reference offsets (nv, zero on the root) for the next control
        period. `feet`: per foot (F_z, CoP x, y) measured over the last period."""
        g, plan = self.gains, self.plan
        feet = np.array(feet, dtype=float)
        if self.filtered is None:
            self.filtered = feet.copy()
        # Force-weighted low-pass: the CoP of a foot that just landed comes in
        # with its force.
        a = min(1.0, dt / g.force_filter)
        moments = self.filtered[:, :1] * self.filtered[:, 1:]
        moments += a * (feet[:, :1] * feet[:, 1:] - moments)
        self.filtered[:, 0] += a * (feet[:, 0] - self.filtered[:, 0])
        self.filtered[:, 1:] = moments / np.maximum(self.filtered[:, :1], 1e-9)
        feet = self.filtered
        w = plan.omega
        k, ref = plan.reference(t)
        d = self.dims
        c, cd = data.subtree_com[self.trunk], data.subtree_linvel[self.trunk]
        xi = (c + cd / w)[:d]
        xi_ref = (ref["com"] + ref["com_vel"] / w)[:d]
        p_ref = ref["zmp"]
        # The plan relative to the feet where they are: its ZMP and DCM moved
        # by the feet's offset from their planned places, the polygon the
        # actual soles' touching corners.
        in_contact = plan.in_contact[k]
        offset = self.feet_offset(data, t, k, ref)
        if offset is not None:
            p_ref, xi_ref = p_ref + offset, xi_ref + offset
        dxi = xi - xi_ref
        p_d = p_ref + (1 + g.dcm_p / w) * dxi + (g.dcm_i / w) * self.integral
        touching = [data.geom_xpos[plan.touching_geoms[k][f]][:, :d] for f in range(2)]
        support = np.concatenate(touching)
        saturated = False
        if len(support):
            q = nearest_in(support, p_d)
            saturated = np.linalg.norm(q - p_d) > 1e-12
            p_d = q
        if not saturated:  # anti-windup: held while saturated
            self.integral += dt * (dxi - self.integral / g.integrator_leak)
        self.log = {"p_d": p_d, "saturated": saturated, "dxi": dxi, "p_ref": p_ref}

        # The desired ZMP split between the feet: each foot's nearest point,
        # the load inversely to the distances (Kajita 2010).
        cops = [nearest_in(shrunk(touching[f], g.sole_margin), p_d) if in_contact[f] else None
                for f in range(2)]
        total = sum(f[0] for f in feet)
        if all(in_contact):
            d0, d1 = (np.linalg.norm(p_d - cops[f]) for f in range(2))
            share = np.array([d1, d0]) / (d0 + d1) if d0 + d1 > 1e-12 else np.array([0.5, 0.5])
        else:
            share = np.array([1.0 if c_ else 0.0 for c_ in in_contact])
        force_d = share * total

        # Foot damping: a flat, loaded foot's ankle moves its CoP to the desired one.
        for f in range(2):
            fz, cop = feet[f][0], np.asarray(feet[f][1:1 + d])
            loaded = plan.flat[k, f] and fz > 0.05 * total and force_d[f] > 0
            if loaded:
                # The moment error at the measured force, F (q - cop): the
                # force's own error is the force difference loop's.
                err = fz * (cops[f] - cop)
                self.tilt[f] += dt * (-err / g.foot_damping - self.tilt[f] / g.foot_return)
                self.tilt[f] = np.clip(self.tilt[f], -g.max_tilt, g.max_tilt)
            else:
                self.tilt[f] += dt * (-self.tilt[f] / g.foot_return)

        # Force difference control in double support: dF = F_left - F_right;
        # also when a swing foot touches early (its desired force is 0).
        early = g.early_contact and min(feet[0][0], feet[1][0]) > 0.05 * total
        if (all(in_contact) or early) and total > 0:
            err = (force_d[0] - force_d[1]) - (feet[0][0] - feet[1][0])
            self.dz += dt * (g.force_difference * err - self.dz / g.force_return)
            self.dz = float(np.clip(self.dz, -g.max_dz, g.max_dz))
        else:
            self.dz += dt * (-self.dz / g.force_return)

        # The root's error relative to the feet in contact (position less the
        # feet's offset, and attitude). The stance legs take back a share of
        # its attitude; a swing leg takes out its tilt and height, so that its
        # foot follows the plan's path relative to the stance foot, not the
        # tilted trunk's.
        qref = ref["qpos"]
        error = data.qpos[self.root_dofs] - qref[self.root_dofs]
        if offset is not None:
            error[:d] -= offset
        stance = np.zeros(len(self.root_dofs))
        for dof in [self.pitch_dof] + ([self.roll_dof] if self.lateral else []):
            stance[dof] = -g.attitude * error[dof]
        # A swing foot keeps its planned place relative to the hip along the
        # ground (where a displaced trunk puts it is a step towards where the
        # trunk went), its height and attitude relative to the stance foot.
        swing = error.copy()
        swing[:d] = 0.0
        swing[self.z_dof] *= g.swing_height
        dq = np.zeros(self.model.nv)
        for f in range(2):
            mujoco.mj_jacBody(self.model, data, self.jacp, self.jacr, self.foot_bodies[f])
            jac = np.vstack([self.jacp, self.jacr])[self.rows]
            d_foot = np.zeros(len(self.rows))
            d_foot[1 if not self.lateral else 2] = (-0.5 if f == 0 else 0.5) * self.dz
            dr = stance if in_contact[f] else swing
            rhs = d_foot - jac[:, self.root_dofs] @ dr
            dq[self.leg_dofs[f]] = damped_solve(jac[:, self.leg_dofs[f]], rhs)
            dq[self.ankle_dofs[f]] += self.tilt[f]
        return dq
