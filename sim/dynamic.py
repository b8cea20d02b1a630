"""Dynamic check: the exported walk forward-simulated on MuJoCo's contact
model (docs/simulation.md).

Each joint has a stiff, well-damped position servo tracking the plan plus
the plan's inverse-dynamics torque fed forward; the root is free (planar).
The servo's damping is MuJoCo's implicit actuator damping; its velocity
target rides on the feed-forward motor (kv * qvel_ref), so that the sum is
kp (q_ref - q) + kv (qvel_ref - qvel) + tau_ff.
"""

import mujoco
import numpy as np

import kinematic

KP = 30000.0  # N m / rad
KV = 600.0    # N m s / rad
JOINTS = kinematic.COORDINATES[3:]


def with_servos(directory):
    """The exported model with a position servo beside each motor."""
    with open(f"{directory}/gaitplan.xml") as f:
        xml = f.read()
    servos = "".join(f'    <position name="{j}_servo" joint="{j}" kp="{KP}" kv="{KV}"/>\n'
                     for j in JOINTS)
    return mujoco.MjModel.from_xml_string(xml.replace("  </actuator>", servos + "  </actuator>"))


def hermite(t, ts, q, v):
    """Cubic Hermite interpolation of q (with rates v) at time t."""
    k = min(max(np.searchsorted(ts, t, side="right") - 1, 0), len(ts) - 2)
    h = ts[k + 1] - ts[k]
    s = (t - ts[k]) / h
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    dq = (6 * s**2 - 6 * s) / h, 3 * s**2 - 4 * s + 1, (-6 * s**2 + 6 * s) / h, 3 * s**2 - 2 * s
    pos = h00 * q[k] + h10 * h * v[k] + h01 * q[k + 1] + h11 * h * v[k + 1]
    vel = dq[0] * q[k] + dq[1] * v[k] + dq[2] * q[k + 1] + dq[3] * v[k + 1]
    return pos, vel


def contact_load(model, data):
    """Normal force of the floor contacts and its moment about x = 0."""
    force = np.zeros(6)
    fz = moment = 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, force)
        normal = force[0]  # the floor's normal is +z: the contact frame's x
        fz += normal
        moment += normal * data.contact[i].pos[0]
    return fz, moment


def motion_zmp(model, data, scratch):
    """The ZMP of the simulated motion itself: mj_inverse of its own state
    and accelerations with contacts off (as the kinematic check does for the
    plan), with the vertical reaction it needs."""
    scratch.qpos[:], scratch.qvel[:], scratch.qacc[:] = data.qpos, data.qvel, data.qacc
    mujoco.mj_inverse(model, scratch)
    fx, fz, moment = scratch.qfrc_inverse[:3]
    return data.qpos[0] + (moment - data.qpos[1] * fx) / fz, fz


def simulate(directory, feed_forward=True):
    """Runs the walk; returns times, planned and simulated trunk and ZMP/CoP."""
    model = with_servos(directory)
    _, table = kinematic.load(directory)
    data = mujoco.MjData(model)
    ts = table["time"]
    qpos, qvel = kinematic.columns(table, "qpos"), kinematic.columns(table, "qvel")
    tau = np.stack([table[f"ctrl_{j}"] for j in JOINTS], axis=1)
    data.qpos[:] = qpos[0]
    data.qvel[:] = qvel[0]
    mujoco.mj_forward(model, data)
    dt = model.opt.timestep
    per_sample = int(round((ts[1] - ts[0]) / dt))
    record = {"t": [], "x": [], "z": [], "x_plan": [], "z_plan": [], "cop": [], "zmp": [],
              "motion_zmp": []}
    bare = with_servos(directory)
    bare.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    scratch = mujoco.MjData(bare)
    for k in range(len(ts) - 1):
        # Over the window to ts[k + 1]: the contacts' normal force and moment,
        # and the simulated motion's own ZMP weighted by the reaction it needs.
        load = np.zeros(2)
        own = np.zeros(2)
        for i in range(per_sample):
            t = ts[k] + i * dt
            ref, ref_vel = hermite(t, ts, qpos[:, 3:], qvel[:, 3:])
            s = i / per_sample
            ff = (1 - s) * tau[k] + s * tau[k + 1] if feed_forward else 0.0
            data.ctrl[:6] = ff + KV * ref_vel
            data.ctrl[6:] = ref
            mujoco.mj_step(model, data)
            load += contact_load(model, data)
            x, fz = motion_zmp(bare, data, scratch)
            own += (x * fz, fz)
        # Now at ts[k + 1]: the window's centre of pressure (force-weighted
        # over its steps, so contact chatter within it averages out).
        record["t"].append(ts[k + 1])
        record["x"].append(data.qpos[0])
        record["z"].append(data.qpos[1])
        record["x_plan"].append(qpos[k + 1, 0])
        record["z_plan"].append(qpos[k + 1, 1])
        record["cop"].append(load[1] / load[0] if load[0] > 1e-9 else None)
        record["motion_zmp"].append(own[0] / own[1] if own[1] > 1e-9 else None)
        record["zmp"].append(table["zmp_x"][k + 1])
        if not np.isfinite(data.qpos).all() or data.qpos[1] < 0.2:
            break
    return {k: np.array(v, dtype=float) for k, v in record.items()}
