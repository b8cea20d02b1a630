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
