"""Helpers for the robot-model tests (a MuJoCo twin built from the same URDF)."""

import mujoco
import numpy as np


def mujoco_model(urdf_path):
    """MuJoCo model compiled from the URDF (MuJoCo's importer), root body given a free joint."""
    spec = mujoco.MjSpec.from_file(str(urdf_path))
    spec.worldbody.first_body().add_freejoint()
    spec.option.gravity = [0, 0, -9.81]
    return spec.compile()


def mj_set(mj, position, rotation, q, lin_vel_world=None, omega_body=None, q_dot=None):
    """Put the MuJoCo twin in a state (free joint: world linear velocity, body angular velocity)."""
    m, d = mj
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rotation, float).ravel())
    d.qpos[:3] = position
    d.qpos[3:7] = quat
    d.qpos[7:] = q
    d.qvel[:] = 0
    if lin_vel_world is not None:
        d.qvel[:3] = lin_vel_world
    if omega_body is not None:
        d.qvel[3:6] = omega_body
    if q_dot is not None:
        d.qvel[6:] = q_dot
    d.qfrc_applied[:] = 0
    d.xfrc_applied[:] = 0
    d.ctrl[:] = 0
    mujoco.mj_forward(m, d)
    return d


SQUARE = np.array([np.pi / 2] * 3)
