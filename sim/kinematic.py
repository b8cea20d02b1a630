"""Kinematic check: MuJoCo's inverse dynamics of the exported model and
trajectory give gaitplan's ZMP (docs/simulation.md).

Contacts off, qpos/qvel/qacc of every sample set, mj_inverse: the root's
generalised forces are the ground reaction the motion needs, as a force at
the hip and a moment about it (the pitch hinge turns about -y, the model's
counter-clockwise sense, docs/model.md §6). The ZMP is where that reaction
has no moment on the ground: x_h + (M - z_h F_x) / F_z on level ground,
along the slope on a slope, on the rear tread's plane on stairs.
"""

import csv

import mujoco
import numpy as np


def load(directory):
    """The exported model and its trajectory table (columns by name)."""
    model = mujoco.MjModel.from_xml_path(f"{directory}/gaitplan.xml")
    with open(f"{directory}/gaitplan_trajectory.csv") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return model, {name: data[:, i] for i, name in enumerate(header)}


COORDINATES = ["root_x", "root_z", "root_pitch",
               "left_hip", "left_knee", "left_ankle",
               "right_hip", "right_knee", "right_ankle"]


def columns(table, prefix):
    return np.stack([table[f"{prefix}_{c}"] for c in COORDINATES], axis=1)


def ground_zmp(hip_x, hip_z, fx, fz, moment, slope=0.0, tread=0.0):
    """Where the reaction (fx, fz, moment about the hip) has no moment on
    the ground (docs/model.md §10): along a slope of angle `slope` from the
    origin, s = (M + x_h F_z - z_h F_x) / (F_z cos a - F_x sin a); on a tread
    at height `tread`, x = x_h + (M - (z_h - tread) F_x) / F_z."""
    if slope:
        c, s = np.cos(slope), np.sin(slope)
        return (moment + hip_x * fz - hip_z * fx) / (fz * c - fx * s)
    return hip_x + (moment - (hip_z - tread) * fx) / fz


def zmp_errors(directory, slope=0.0, tread=lambda t: 0.0):
    """|ZMP from mj_inverse - gaitplan's zmp_x| at every sample [m]; on a
    slope of angle `slope` along it, on stairs on the tread `tread(t)`."""
    model, table = load(directory)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    qpos, qvel, qacc = (columns(table, p) for p in ("qpos", "qvel", "qacc"))
    errors = []
    for k in range(len(table["time"])):
        data.qpos[:], data.qvel[:], data.qacc[:] = qpos[k], qvel[k], qacc[k]
        mujoco.mj_inverse(model, data)
        fx, fz, moment = data.qfrc_inverse[:3]
        zmp = ground_zmp(qpos[k, 0], qpos[k, 1], fx, fz, moment, slope,
                         tread(table["time"][k]))
        errors.append(abs(zmp - table["zmp_x"][k]))
    return np.array(errors)


# The 3-D model (docs/simulation.md, docs/model.md §11): a floating root
# (slides x, y, z; hinges yaw, roll, pitch at the hip point) and 6-DoF legs.
COORDINATES_3D = ["root_x", "root_y", "root_z", "root_yaw", "root_roll", "root_pitch"] + [
    f"{side}_{joint}" for side in ("left", "right")
    for joint in ("hip_yaw", "hip_roll", "hip", "knee", "ankle", "ankle_roll")]


def lateral_errors(directory, slope=0.0):
    """The 3-D export in MuJoCo, contacts off, at every sample:

    - |ZMP - (zmp_x, zmp_y)| [m], the ZMP where mj_inverse's root wrench
      (F, and the moments about the hip point: the roll hinge about x, the
      pitch hinge about -y) has no horizontal moment on the plane
      z = zmp_z (the floor, a stair's rear tread, or a footstep walk's
      patch): x = x_h + (M_-y - (z_h - zmp_z) F_x) / F_z, likewise y with
      M_x; on a slope of angle `slope` the point of the slope's plane where
      the moment has no component in the plane, zmp_x along the slope;
    - |joint torque - gaitplan's| [N m]: qfrc_inverse less the generalised
      forces of gaitplan's ground contacts (each foot's force at its point,
      J_p^T F, and its free moment about z, J_r^T (0, 0, tau_z), on a slope
      about its normal), the twelve joints;
    - the root's share of that difference [N, N m]: zero when the contacts
      carry the whole reaction the motion needs.
    """
    model, table = load(directory)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    stack = lambda prefix: np.stack([table[f"{prefix}_{c}"] for c in COORDINATES_3D], axis=1)
    qpos, qvel, qacc = stack("qpos"), stack("qvel"), stack("qacc")
    ctrl = np.stack([table[f"ctrl_{c}"] for c in COORDINATES_3D[6:]], axis=1)
    feet = [model.body(f"{side}_foot").id for side in ("left", "right")]
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    zmp_x, zmp_y, torque, root = [], [], [], []
    for k in range(len(table["time"])):
        data.qpos[:], data.qvel[:], data.qacc[:] = qpos[k], qvel[k], qacc[k]
        mujoco.mj_inverse(model, data)
        fx, fy, fz, _, m_roll, m_pitch = data.qfrc_inverse[:6]
        x_h, y_h, z_h = qpos[k, :3]
        # The ZMP's plane: a footstep walk's patch landed last (docs/model.md
        # §12, raised patches), else the floor.
        z_h = z_h - (table["zmp_z"][k] if "zmp_z" in table else 0.0)
        # The roll and pitch hinges turn with the root's yaw (a footstep
        # walk's trunk, docs/model.md §12): their axes are (c, s, 0) and
        # (s, -c, 0), so the world moments are M_x = c m_roll + s m_pitch,
        # M_y = s m_roll - c m_pitch (with no yaw m_x and -m_pitch).
        c, s = np.cos(qpos[k, 3]), np.sin(qpos[k, 3])
        m_x, m_y = c * m_roll + s * m_pitch, s * m_roll - c * m_pitch
        if slope:
            # The moment about the origin, M_O = M_h + h x F; on the plane
            # n.p = 0 the ZMP is p = (n x M_O) / (n.F), n the slope's normal.
            force = np.array([fx, fy, fz])
            m_o = np.array([m_x, m_y, data.qfrc_inverse[3]]) + np.cross(qpos[k, :3], force)
            normal = np.array([-np.sin(slope), 0.0, np.cos(slope)])
            p = np.cross(normal, m_o) / normal.dot(force)
            along = p[0] * np.cos(slope) + p[2] * np.sin(slope)
            zmp_x.append(abs(along - table["zmp_x"][k]))
            zmp_y.append(abs(p[1] - table["zmp_y"][k]))
        else:
            zmp_x.append(abs(x_h + (-m_y - z_h * fx) / fz - table["zmp_x"][k]))
            zmp_y.append(abs(y_h + (m_x - z_h * fy) / fz - table["zmp_y"][k]))
        contact = np.zeros(model.nv)
        for side, body in zip(("left", "right"), feet):
            force = np.array([table[f"{side}_force_{a}"][k] for a in "xyz"])
            point = np.array([table[f"{side}_at_{a}"][k] for a in "xyz"])
            mujoco.mj_jac(model, data, jacp, jacr, point, body)
            axis = np.array([-np.sin(slope), 0.0, np.cos(slope)])
            contact += jacp.T @ force + jacr.T @ (axis * table[f"{side}_yaw_moment"][k])
        joint = data.qfrc_inverse - contact
        torque.append(np.abs(joint[6:] - ctrl[k]).max())
        root.append(np.abs(joint[:6]).max())
    return np.array(zmp_x), np.array(zmp_y), np.array(torque), np.array(root)
