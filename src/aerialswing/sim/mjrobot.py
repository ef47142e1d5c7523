"""Robot-model quantities computed by MuJoCo from the compiled simulation model.

An independent second computation of ``cog``, ``inertia_cog``, ``allocation``, ``hover_thrusts``
and the joint-space mass matrix, used by the tests to cross-check ``aerialswing.robot`` (Pinocchio)
against the model the simulator actually integrates, and as a stand-in model with the same
method names where the Pinocchio model is not needed. Not fast (one ``mj_forward`` per call).
"""

from __future__ import annotations

from types import SimpleNamespace

import mujoco
import numpy as np

from aerialswing.sim.build import SimModel, mujoco_allocation


class MujocoRobotModel:
    def __init__(self, sim: SimModel):
        self.sim = sim
        self.m = sim.model
        self.d = mujoco.MjData(self.m)
        desc = sim.description
        self.joint_names = list(desc.joint_names)
        self.n_joints = len(self.joint_names)
        self.n_rotors = len(sim.rotor_actuators)
        self.urdf_path = desc.urdf_path
        self.params_path = desc.params_path
        self.mass = float(self.m.body_subtreemass[sim.base_body])
        self.params = SimpleNamespace(thrust_range=(desc.thrust_min, desc.thrust_max))

    def _pose(self, q):
        q = np.asarray(q, dtype=float).reshape(self.n_joints)
        d = self.d
        d.qpos[:] = self.m.qpos0
        d.qpos[0:7] = [0, 0, 0, 1, 0, 0, 0]
        d.qpos[self.sim.joint_qpos] = q
        mujoco.mj_kinematics(self.m, d)
        mujoco.mj_comPos(self.m, d)
        return d

    def cog(self, q):
        q = np.asarray(q, dtype=float)
        if q.ndim == 2:
            return np.array([self.cog(x) for x in q])
        return self._pose(q).subtree_com[self.sim.base_body].copy()

    def inertia_cog(self, q):
        d = self._pose(q)
        com = d.subtree_com[self.sim.base_body]
        inertia = np.zeros((3, 3))
        for b in self.sim.robot_bodies:
            m = self.m.body_mass[b]
            R = d.ximat[b].reshape(3, 3)
            inertia += R @ np.diag(self.m.body_inertia[b]) @ R.T
            r = d.xipos[b] - com
            inertia += m * (r @ r * np.eye(3) - np.outer(r, r))
        return inertia

    def allocation(self, q):
        d = self._pose(q)
        return mujoco_allocation(self.m, d, self.sim.rotor_actuators, d.subtree_com[self.sim.base_body])

    def hover_thrusts(self, q):
        A = self.allocation(q)
        w = self.mass * -self.m.opt.gravity[2]
        return np.linalg.solve(A, [w, 0.0, 0.0, 0.0])

    def mass_matrix(self, s):
        """Joint-space inertia at base pose zero (only the joint block is meaningful here: the
        base coordinates are MuJoCo's, not the paper's ZYX Euler angles)."""
        s = np.asarray(s, dtype=float)
        d = self._pose(s[6:])
        mujoco.mj_crb(self.m, d)
        M = np.zeros((self.m.nv, self.m.nv))
        mujoco.mj_fullM(self.m, d, M)
        idx = np.concatenate([np.arange(6), self.sim.joint_dof])
        return M[np.ix_(idx, idx)]
