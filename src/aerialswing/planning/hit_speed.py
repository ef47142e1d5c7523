"""The hit-speed objective: each candidate's predicted sweet-spot speed, and the selection order.

Why: the paper's selection (the cheapest ∫‖jerk‖² candidate) almost always takes the slowest
approach — the longest duration, the smallest end velocity — so the racket barely moves the ball.
A swing that barely moves the ball is not a tennis swing. The selection is therefore
lexicographic: first the sweet-spot speed along the desired ball direction (reach
``hit_speed_target``), then the paper's cost among the candidates that are equally good on speed.

Prediction, per candidate, exact up to the racket's speed table (vectorised, no per-candidate
Python): at the hit the base attitude R follows from the end acceleration (fixed yaw), the body
rate ω from the end acceleration and jerk (``flatness``), the racket's hit rate ω_r from the hit
time (``swing_joint.HitSpeedTable``, a lower bound within 0.4 % of ``plan_swing_joint``). The
sweet spot s and the CoG c move rigidly with the racket about the base z axis, so (base frame)

    v_spot = v_cog + R·(ω × (s − c)) + R·(∂s/∂q_r − ∂c/∂q_r)·ω_r,

the same formula ``model.sweet_spot`` evaluates for the selected plan (``_sweet_spot_at_hit`` in
``selection``; the tests compare the two). Only the projection on the desired direction d is
needed: d·R·x = (Rᵀd)·x.
"""

from __future__ import annotations

import math

import numpy as np

from .flatness import attitude_columns, body_rate_from_jerk


def cog_rate(geometry, angle: float, step: float = 1e-6) -> np.ndarray:
    """∂(CoG)/∂(racket angle) in the base frame (central difference of the closed form)."""
    return (geometry.cog_at(angle + step) - geometry.cog_at(angle - step)) / (2.0 * step)


class HitSpeedPredictor:
    """``predictor(index)`` → predicted sweet-spot speed along ``direction`` (m/s) of the candidates
    ``index`` of ``batch`` (whose end states are ``hit_velocity``, ``hit_acceleration``)."""

    def __init__(self, batch, hit_velocity, hit_acceleration, pose, geometry, speed_table,
                 direction, gravity):
        self.batch = batch
        self.hit_velocity = hit_velocity
        self.hit_acceleration = hit_acceleration
        self.yaw = pose.yaw
        self.offset = np.asarray(pose.offset, dtype=float)
        # effective lever of the racket rate on the sweet spot relative to the CoG (base frame),
        # signed so that the swing direction moves the face along the desired direction
        self.lever = pose.swing_direction * (np.asarray(pose.lever, dtype=float)
                                             - cog_rate(geometry, pose.hit_angle))
        self.table = speed_table
        self.direction = np.asarray(direction, dtype=float)
        self.gravity = gravity

    def __call__(self, index) -> np.ndarray:
        index = np.asarray(index, dtype=np.int64)
        if len(index) == 0:
            return np.empty(0)
        batch = self.batch
        T = np.asarray(batch.duration)[index]
        half_t2 = 0.5 * T * T
        jerk = (np.asarray(batch.gamma)[index] + np.asarray(batch.beta)[index] * T[:, None]
                + np.asarray(batch.alpha)[index] * half_t2[:, None])
        acc = self.hit_acceleration[index]
        d = self.direction
        b1, b2, b3 = attitude_columns(acc, self.yaw, self.gravity)
        e = np.empty((len(index), 3))           # Rᵀd, the direction in the base frame
        for k, b in enumerate((b1, b2, b3)):
            e[:, k] = b[0] * d[0] + b[1] * d[1] + b[2] * d[2]
        omega = body_rate_from_jerk(acc, jerk, self.yaw, self.gravity)
        spin = np.einsum("ki,ki->k", omega, np.cross(self.offset, e))   # e·(ω × o) = ω·(o × e)
        racket = self.table(T) * (e @ self.lever)
        return self.hit_velocity[index] @ d + spin + racket


def select_order(cost, speed, target: float, band: float, count: int):
    """The first ``count`` candidates (indices into ``cost``/``speed``, the feasible ones) in the
    selection's lexicographic order, and the speed threshold of the first class.

    First class: the candidates whose predicted speed reaches ``target`` — or, if none does, those
    within ``band`` of the fastest (equally fast, for all the prediction can tell). Then one class
    per ``band`` below that threshold. Within a class: cheapest (∫‖jerk‖²) first. ``target`` = 0
    gives the paper's selection (every candidate is in the first class)."""
    n = len(cost)
    if n == 0:
        return np.empty(0, dtype=np.int64), math.nan
    best = float(speed.max())
    threshold = float(target) if best >= target else best - band
    first = np.flatnonzero(speed >= threshold)
    if len(first) >= count:
        if len(first) > count:
            first = first[np.argpartition(cost[first], count - 1)[:count]]
        return first[np.argsort(cost[first], kind="stable")], threshold
    classes = np.where(speed >= threshold, 0.0,
                       np.floor((threshold - speed) / max(band, 1e-12)) + 1.0)
    order = np.lexsort((cost, classes))
    return order[:count], threshold
