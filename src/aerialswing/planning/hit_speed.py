"""The hit-speed objective: each candidate's predicted sweet-spot speed, and the selection order.

Why: the paper's selection (the cheapest ∫‖jerk‖² candidate) almost always takes the slowest
approach — the longest duration, the smallest end velocity — so the racket barely moves the ball.
A swing that barely moves the ball is not a tennis swing. The selection is therefore
lexicographic: first the sweet-spot speed along the desired ball direction (reach
``hit_speed_target``), then the paper's cost among the candidates that are equally good on speed.

Prediction, per candidate, exact up to the racket's speed table (the C++ kernel
``predict_hit_speed`` of ``aerialswing/candidates.hpp``, no per-candidate Python): at the hit the
base attitude R follows from the end acceleration and the hit yaw, the body rate ω from the end
acceleration and jerk (``flatness``) and the yaw rate at the hit — the body turning against the
racket, ψ̇ = −Φ'(q_hit)·q̇_r (``planning/yaw.py``; ``yaw_per_racket`` = −Φ'(q_hit) times the swing
direction) —, the racket's hit rate ω_r from the hit
time (``swing_joint.HitSpeedTable``, a lower bound within 0.4 % of ``plan_swing_joint``). The
sweet spot s and the CoG c move rigidly with the racket about the base z axis, so (base frame)

    v_spot = v_cog + R·(ω × (s − c)) + R·(∂s/∂q_r − ∂c/∂q_r)·ω_r,

the formula ``_sweet_spot_at_hit`` (in ``selection``) evaluates for the selected plan, which the
tests compare with the model's forward kinematics (``model.sweet_spot``). Only the projection on the desired direction d is
needed: d·R·x = (Rᵀd)·x.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from ..primitives._validate import threads_arg


def cog_rate(geometry, angle: float, step: float = 1e-6) -> np.ndarray:
    """∂(CoG)/∂(racket angle) in the base frame (central difference of the closed form)."""
    return (geometry.cog_at(angle + step) - geometry.cog_at(angle - step)) / (2.0 * step)


def _rows(a, n: int) -> np.ndarray:
    """``a`` as a C-contiguous float64 (n, 3) or (n,) array (a broadcast row expanded)."""
    a = np.asarray(a, dtype=np.float64)
    if a.shape[0] != n:
        a = np.broadcast_to(a, (n,) + a.shape[1:])
    return a if a.flags.c_contiguous else np.ascontiguousarray(a)


def _kernel(pose, geometry, speed_table, direction, gravity, yaw_per_racket=0.0, kernels=None):
    """The kernel (and lever) of one robot shape, racket table and hit pose; ``kernels``: a dict
    the caller keeps them in (a planner's ``SetupStore``: it predicts with the same ones on every
    plan with the same settings). Values keep the geometry and table they were built from
    (identity-checked: ids can be reused)."""
    key = (id(geometry), id(speed_table), pose.hit_angle, pose.swing_direction, pose.yaw,
           tuple(pose.offset), tuple(pose.lever), tuple(direction), tuple(gravity),
           float(yaw_per_racket))
    hit = None if kernels is None else kernels.get(key)
    if hit is not None and hit[0] is geometry and hit[1] is speed_table:
        return hit[2], hit[3]
    # effective lever of the racket rate on the sweet spot relative to the CoG (base frame),
    # signed so that the swing direction moves the face along the desired direction
    lever = pose.swing_direction * (np.asarray(pose.lever, dtype=float)
                                    - cog_rate(geometry, pose.hit_angle))
    kernel = _core.HitSpeedModel(direction=key[7], gravity=key[8], yaw=float(pose.yaw),
                                 offset=key[5], lever=tuple(lever), needed=speed_table.needed,
                                 speeds=speed_table.speeds, yaw_per_racket=key[9])
    if kernels is not None:
        if len(kernels) > 32:
            kernels.clear()
        kernels[key] = (geometry, speed_table, lever, kernel)
    return lever, kernel


class HitSpeedPredictor:
    """``predictor(index)`` → predicted sweet-spot speed along ``direction`` (m/s) of the candidates
    ``index`` of ``batch`` (whose end states are ``hit_velocity``, ``hit_acceleration``).

    The arithmetic per candidate (attitude, body rate, racket speed from ``speed_table``, the
    formula above) is the C++ kernel ``predict_hit_speed`` of ``aerialswing/candidates.hpp``."""

    def __init__(self, batch, hit_velocity, hit_acceleration, pose, geometry, speed_table,
                 direction, gravity, threads=None, yaw_per_racket=0.0, kernels=None):
        self.threads = threads
        self.batch = batch
        n = len(batch)
        # the coefficient arrays once (the batch's properties return fresh views)
        self.duration = _rows(batch.duration, n)
        self.alpha, self.beta, self.gamma = (_rows(x, n) for x in (batch.alpha, batch.beta,
                                                                   batch.gamma))
        self.hit_velocity = _rows(hit_velocity, n)
        self.hit_acceleration = _rows(hit_acceleration, n)
        self.yaw = pose.yaw
        self.offset = pose.offset
        self.table = speed_table
        self.direction = direction
        self.gravity = gravity
        self.lever, self._kernel = _kernel(pose, geometry, speed_table, direction, gravity,
                                           yaw_per_racket, kernels)

    def __call__(self, index, buffer=None) -> np.ndarray:
        """Predicted speeds (len(index),), on ``threads`` threads (None: all cores). ``buffer``:
        a float64 array of at least len(index) entries to write them into (the result is a view
        of its first len(index)), else a fresh one."""
        index = np.ascontiguousarray(index, dtype=np.int64)
        out = np.empty(len(index)) if buffer is None else buffer[:len(index)]
        self._kernel.predict(index, self.duration, self.alpha, self.beta, self.gamma,
                             self.hit_velocity, self.hit_acceleration, out,
                             threads=0 if self.threads is None else int(self.threads))
        return out


def select_order(cost, speed, target: float, band: float, count: int, index=None, threads=1):
    """The first ``count`` candidates (indices into ``cost``/``speed``, the feasible ones) in the
    selection's lexicographic order, and the speed threshold of the first class. With ``index``
    (int64, one per speed), candidate j's cost is ``cost[index[j]]`` (read in place).

    First class: the candidates whose predicted speed reaches ``target`` — or, if none does, those
    within ``band`` of the fastest (equally fast, for all the prediction can tell). Then one class
    per ``band`` below that threshold. Within a class: cheapest (∫‖jerk‖²) first, then the lower
    index. ``target`` = 0 gives the paper's selection (every candidate is in the first class).
    One pass of the C++ kernel ``select_order`` (``aerialswing/candidates.hpp``) keeping the best
    ``count`` (numpy's partition and lexsort of the thousands of feasible candidates were a dozen
    calls, ≈ 0.05 ms per plan), on ``threads`` threads (None: all cores): each keeps the best
    ``count`` of its range of candidates, then those are merged by the same order — the order
    is total (ties broken by the lower index), so the result does not depend on the split."""
    n = len(speed)
    if n == 0:
        return np.empty(0, dtype=np.int64), math.nan
    count = min(int(count), n)   # of n, a huge count (10**40) keeps all n (the kernel: a size_t)
    order = np.empty(count, dtype=np.int64)
    kept, threshold = _core.select_order(
        np.ascontiguousarray(cost, dtype=np.float64), np.ascontiguousarray(speed, dtype=np.float64),
        float(target), float(band), count, order,
        None if index is None else np.ascontiguousarray(index, dtype=np.int64),
        threads=threads_arg(threads))
    return order[:kept], threshold
