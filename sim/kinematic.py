"""Kinematic check: MuJoCo's inverse dynamics of the exported model and
trajectory give gaitplan's ZMP (docs/simulation.md).

Contacts off, qpos/qvel/qacc of every sample set, mj_inverse: the root's
generalised forces are the ground reaction the motion needs, as a force at
the hip and a moment about it (the pitch hinge turns about -y, the model's
counter-clockwise sense, docs/model.md §6). The ZMP is where that reaction
has no moment on the ground: x_h + (M - z_h F_x) / F_z.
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


def zmp_errors(directory):
    """|ZMP from mj_inverse - gaitplan's zmp_x| at every sample [m]."""
    model, table = load(directory)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    qpos, qvel, qacc = (columns(table, p) for p in ("qpos", "qvel", "qacc"))
    errors = []
    for k in range(len(table["time"])):
        data.qpos[:], data.qvel[:], data.qacc[:] = qpos[k], qvel[k], qacc[k]
        mujoco.mj_inverse(model, data)
        fx, fz, moment = data.qfrc_inverse[:3]
        zmp = qpos[k, 0] + (moment - qpos[k, 1] * fx) / fz
        errors.append(abs(zmp - table["zmp_x"][k]))
    return np.array(errors)
