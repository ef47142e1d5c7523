"""Reference trajectories the controller can follow besides a planner's ``SwingPlan``.

Every reference has ``sample(t)`` returning an object with the fields of the planner's
``PlanSample`` (see docs/CONTRACTS.md): ``cog_position``, ``cog_velocity``, ``cog_acceleration``,
``cog_jerk``, ``cog_snap`` (3,), ``yaw``, ``q``, ``q_dot``, ``q_ddot`` (n_joints,),
``rotor_thrusts`` (N,) or ``None``, ``attitude`` (3,3) or ``None``, ``body_rate`` (3,) or ``None``,
``phase``. The controller needs nothing else, so a plan and these hand-made references are
interchangeable (tests fly hover and a quintic point-to-point move with a racket sweep).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class ReferenceSample:
    cog_position: np.ndarray
    cog_velocity: np.ndarray
    cog_acceleration: np.ndarray
    cog_jerk: np.ndarray
    cog_snap: np.ndarray
    yaw: float
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    rotor_thrusts: np.ndarray | None = None
    attitude: np.ndarray | None = None
    body_rate: np.ndarray | None = None
    phase: str = "hover"


def _quintic(t: float, duration: float):
    """Rest-to-rest quintic s(t) in [0, 1] and its derivatives up to 4th order."""
    if duration <= 0:
        raise ValueError(f"duration must be > 0, got {duration!r}")
    tau = min(max(t / duration, 0.0), 1.0)
    inside = 0.0 < t / duration < 1.0
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    if not inside:
        return s, 0.0, 0.0, 0.0, 0.0
    d1 = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    d2 = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    d3 = (60 - 360 * tau + 360 * tau**2) / duration**3
    d4 = (-360 + 720 * tau) / duration**4
    return s, d1, d2, d3, d4


class HoverReference:
    """Hold the CoG at ``cog_position`` with yaw ``yaw`` and joint angles ``q``."""

    def __init__(self, model, cog_position, yaw: float = 0.0, q=None):
        self.model = model
        self.cog = np.asarray(cog_position, dtype=float).reshape(3)
        self.yaw = float(yaw)
        n = model.n_joints
        self.q = np.zeros(n) if q is None else np.asarray(q, dtype=float).reshape(n)
        self.rotor_thrusts = np.asarray(model.hover_thrusts(self.q), dtype=float)
        self.duration = 0.0
        self.final_cog_position = self.cog

    def sample(self, t: float) -> ReferenceSample:
        z = np.zeros(3)
        n = self.q.size
        return ReferenceSample(self.cog.copy(), z, z, z, z, self.yaw, self.q.copy(), np.zeros(n),
                               np.zeros(n), self.rotor_thrusts, None, None, "hover")


class QuinticReference:
    """A rest-to-rest quintic CoG move from ``start`` to ``end`` in ``duration`` seconds beginning
    at ``t_start``, with the joints moving on their own quintic from ``q_start`` to ``q_end`` over
    ``[joint_t_start, joint_t_start + joint_duration]``. Feed-forward rotor thrusts, attitude and
    body rates come from ``model.inverse_dynamics`` on a 1 ms grid (linear interpolation); the
    reference holds the end state afterwards."""

    def __init__(self, model, start, end, duration: float, *, t_start: float = 0.0, yaw: float = 0.0,
                 q_start=None, q_end=None, joint_t_start: float | None = None,
                 joint_duration: float | None = None, grid_dt: float = 1e-3):
        self.model = model
        n = model.n_joints
        self.start = np.asarray(start, dtype=float).reshape(3)
        self.end = np.asarray(end, dtype=float).reshape(3)
        self.move_duration = float(duration)
        self.t_start = float(t_start)
        self.yaw = float(yaw)
        self.q_start = np.zeros(n) if q_start is None else np.asarray(q_start, dtype=float).reshape(n)
        self.q_end = self.q_start.copy() if q_end is None else np.asarray(q_end, dtype=float).reshape(n)
        self.joint_t_start = self.t_start if joint_t_start is None else float(joint_t_start)
        self.joint_duration = self.move_duration if joint_duration is None else float(joint_duration)
        self.duration = max(self.t_start + self.move_duration,
                            self.joint_t_start + self.joint_duration)
        self.final_cog_position = self.end
        self._grid_dt = grid_dt
        self._grid_t = np.arange(0.0, self.duration + 2 * grid_dt, grid_dt)
        kin = [self._kinematics(t) for t in self._grid_t]
        pos, vel, acc, jerk, snap, q, qd, qdd = (np.array(x) for x in zip(*kin))
        if hasattr(model, "inverse_dynamics"):
            idyn = model.inverse_dynamics(pos, vel, acc, jerk, snap, np.full(len(pos), self.yaw), q, qd, qdd)
            self._thrusts = np.asarray(idyn.rotor_thrusts, dtype=float)
            self._attitude = np.asarray(idyn.attitude, dtype=float)
            self._body_rate = np.asarray(idyn.body_rate, dtype=float)
        else:  # a model without whole-body inverse dynamics: the controller uses its own feed-forward
            self._thrusts = self._attitude = self._body_rate = None

    def _kinematics(self, t: float):
        s, d1, d2, d3, d4 = _quintic(t - self.t_start, self.move_duration)
        delta = self.end - self.start
        sq, e1, e2, _, _ = _quintic(t - self.joint_t_start, self.joint_duration)
        dq = self.q_end - self.q_start
        return (self.start + s * delta, d1 * delta, d2 * delta, d3 * delta, d4 * delta,
                self.q_start + sq * dq, e1 * dq, e2 * dq)

    def sample(self, t: float) -> ReferenceSample:
        pos, vel, acc, jerk, snap, q, qd, qdd = self._kinematics(t)
        thrusts = rate = att = None
        if self._thrusts is not None:
            k = min(max(t / self._grid_dt, 0.0), len(self._grid_t) - 1.000001)
            i = int(k)
            w = k - i
            thrusts = (1 - w) * self._thrusts[i] + w * self._thrusts[i + 1]
            rate = (1 - w) * self._body_rate[i] + w * self._body_rate[i + 1]
            att = self._attitude[i] if w < 0.5 else self._attitude[i + 1]
        moving = self.t_start < t < self.t_start + self.move_duration
        return ReferenceSample(pos, vel, acc, jerk, snap, self.yaw, q, qd, qdd, thrusts, att, rate,
                               "approach" if moving else "hover")
