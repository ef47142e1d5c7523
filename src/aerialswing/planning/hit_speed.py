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
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np



def cog_rate(geometry, angle: float, step: float = 1e-6) -> np.ndarray:
    """∂(CoG)/∂(racket angle) in the base frame (central difference of the closed form)."""
    return (geometry.cog_at(angle + step) - geometry.cog_at(angle - step)) / (2.0 * step)


#: candidates per prediction chunk (as in ``sampling``)
CHUNK = 8192


class HitSpeedPredictor:
    """``predictor(index)`` → predicted sweet-spot speed along ``direction`` (m/s) of the candidates
    ``index`` of ``batch`` (whose end states are ``hit_velocity``, ``hit_acceleration``)."""

    def __init__(self, batch, hit_velocity, hit_acceleration, pose, geometry, speed_table,
                 direction, gravity, threads=None):
        self.threads = threads
        self.batch = batch
        # the coefficient arrays once (the batch's properties return fresh views)
        self.duration = np.asarray(batch.duration)
        self.alpha, self.beta, self.gamma = (np.asarray(x) for x in (batch.alpha, batch.beta,
                                                                     batch.gamma))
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
        """Predicted speeds (len(index),), in chunks of ``CHUNK`` (temporaries stay in cache) on
        ``threads`` threads (None: all cores; numpy releases the GIL in the arithmetic)."""
        index = np.asarray(index, dtype=np.int64)
        if len(index) <= CHUNK:
            return self._predict(index)
        out = np.empty(len(index))
        starts = range(0, len(index), CHUNK)

        def fill(k):
            out[k:k + CHUNK] = self._predict(index[k:k + CHUNK])

        workers = self.threads if self.threads is not None else (os.cpu_count() or 1)
        if workers <= 1:
            for k in starts:
                fill(k)
        else:
            with ThreadPoolExecutor(max_workers=min(workers, len(starts))) as pool:
                list(pool.map(fill, starts))
        return out

    def _predict(self, index) -> np.ndarray:
        if len(index) == 0:
            return np.empty(0)
        # gathers with np.take (≈ 3× faster than fancy indexing for (N, 3) rows; the same values)
        T = self.duration.take(index)
        half_t2 = 0.5 * T * T
        jerk = (np.take(self.gamma, index, axis=0) + np.take(self.beta, index, axis=0) * T[:, None]
                + np.take(self.alpha, index, axis=0) * half_t2[:, None])
        acc = np.take(self.hit_acceleration, index, axis=0)
        d, g, o, k = self.direction, self.gravity, self.offset, self.lever
        # attitude columns b₁, b₂, n (``flatness.attitude_columns``) and ‖a − g‖, inline: the
        # components are needed again for the body rate
        nx, ny, nz = acc[:, 0] - g[0], acc[:, 1] - g[1], acc[:, 2] - g[2]
        f = np.sqrt(nx * nx + ny * ny + nz * nz)
        inv = 1.0 / f
        nx, ny, nz = nx * inv, ny * inv, nz * inv
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        b1x, b1y, b1z = c * nz, s * nz, -s * ny - c * nx
        inv1 = 1.0 / np.sqrt(b1x * b1x + b1y * b1y + b1z * b1z)
        b1x, b1y, b1z = b1x * inv1, b1y * inv1, b1z * inv1
        b2x, b2y, b2z = ny * b1z - nz * b1y, nz * b1x - nx * b1z, nx * b1y - ny * b1x
        # e = Rᵀd: the desired direction in the base frame
        ex = b1x * d[0] + b1y * d[1] + b1z * d[2]
        ey = b2x * d[0] + b2y * d[1] + b2z * d[2]
        ez = nx * d[0] + ny * d[1] + nz * d[2]
        # body rate at fixed yaw (``flatness.body_rate_from_jerk``): ṅ = (j − (j·n) n)/‖a − g‖ in
        # the yaw frame, roll φ = −asin(n'_y), so cos φ = √(1 − n'_y²), sin φ = −n'_y
        jx, jy, jz = jerk[:, 0], jerk[:, 1], jerk[:, 2]
        jn = jx * nx + jy * ny + jz * nz
        dx, dy, dz = (jx - jn * nx) * inv, (jy - jn * ny) * inv, (jz - jn * nz) * inv
        lx, ly = c * nx + s * ny, -s * nx + c * ny
        ldx, ldy = c * dx + s * dy, -s * dx + c * dy
        cos_roll = np.sqrt(np.maximum(0.0, 1.0 - ly * ly))
        roll_rate = -ldy / cos_roll
        pitch_rate = (nz * ldx - lx * dz) / (lx * lx + nz * nz)
        wx, wy, wz = roll_rate, pitch_rate * cos_roll, pitch_rate * ly
        # d·R(ω × o) = e·(ω × o) = ω·(o × e)
        spin = (wx * (o[1] * ez - o[2] * ey) + wy * (o[2] * ex - o[0] * ez)
                + wz * (o[0] * ey - o[1] * ex))
        racket = self.table(T) * (ex * k[0] + ey * k[1] + ez * k[2])
        v = np.take(self.hit_velocity, index, axis=0)
        return v[:, 0] * d[0] + v[:, 1] * d[1] + v[:, 2] * d[2] + spin + racket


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
