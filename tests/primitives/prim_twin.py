"""Slow, obvious numpy twin of the primitive core: the oracle of the primitive tests.

Written from the equations of issue 2 (not from the C++ code): coefficients come from solving the
3x3 linear system of end conditions and optimality conditions per axis; constraints are evaluated
as written (norms, cross products, divisions), never as the polynomials the core certifies.
"""

from __future__ import annotations

import numpy as np

G = np.array([0.0, 0.0, -9.81])


def solve_axis(p0, v0, a0, pf, vf, af, T):
    """(alpha, beta, gamma) of one axis from the end/optimality conditions (NaN end = free)."""
    rows, rhs = [], []
    if np.isnan(pf):
        rows.append([1.0, 0.0, 0.0]); rhs.append(0.0)                     # free p: alpha = 0
    else:
        rows.append([T**5 / 120, T**4 / 24, T**3 / 6]); rhs.append(pf - p0 - v0 * T - a0 * T**2 / 2)
    if np.isnan(vf):
        rows.append([T, 1.0, 0.0]); rhs.append(0.0)                       # free v: beta + alpha T = 0
    else:
        rows.append([T**4 / 24, T**3 / 6, T**2 / 2]); rhs.append(vf - v0 - a0 * T)
    if np.isnan(af):
        rows.append([T**2 / 2, T, 1.0]); rhs.append(0.0)                  # free a: j(T) = 0
    else:
        rows.append([T**3 / 6, T**2 / 2, T]); rhs.append(af - a0)
    return np.linalg.solve(np.array(rows), np.array(rhs))


def state(p0, v0, a0, alpha, beta, gamma, t):
    """Position, velocity, acceleration, jerk of (N, 3) primitives at times t of shape (N, K)."""
    t = np.asarray(t, dtype=float)[..., None]
    P0, V0, A0 = (np.asarray(x)[:, None, :] for x in (p0, v0, a0))
    al, be, ga = (np.asarray(x)[:, None, :] for x in (alpha, beta, gamma))
    j = ga + be * t + al * t**2 / 2
    a = A0 + ga * t + be * t**2 / 2 + al * t**3 / 6
    v = V0 + A0 * t + ga * t**2 / 2 + be * t**3 / 6 + al * t**4 / 24
    p = P0 + V0 * t + A0 * t**2 / 2 + ga * t**3 / 6 + be * t**4 / 24 + al * t**5 / 120
    return p, v, a, j


def jerk_squared(alpha, beta, gamma, t):
    j = gamma + beta * t + alpha * t**2 / 2
    return float(np.sum(j * j))


# ---- constraint slacks (>= 0 satisfied; half-space: > 0), shape (N, K) ---------------------------
def thrust(a, g=G):
    return np.linalg.norm(a - g, axis=-1)


def body_rate(a, j, g=G):
    u = a - g
    f = np.linalg.norm(u, axis=-1)
    n = u / f[..., None]
    return np.linalg.norm(np.cross(n, j), axis=-1) / f


def slacks(limits, p, v, a, j, g=G):
    """Dict status name -> (slack array (N, K), strict) for the checks enabled in ``limits``."""
    out = {}
    if limits.thrust is not None:
        f = thrust(a, g)
        out["THRUST_LOW"] = (f - limits.thrust[0], False)
        out["THRUST_HIGH"] = (limits.thrust[1] - f, False)
    if limits.body_rate is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            out["BODY_RATE"] = (limits.body_rate - body_rate(a, j, g), False)
    if limits.velocity is not None:
        lo, hi = (np.array(x) for x in limits.velocity)
        out["VELOCITY"] = (np.minimum((v - lo).min(-1), (hi - v).min(-1)), False)
    if limits.acceleration is not None:
        lo, hi = (np.array(x) for x in limits.acceleration)
        out["ACCELERATION"] = (np.minimum((a - lo).min(-1), (hi - a).min(-1)), False)
    if limits.halfspaces:
        out["HALFSPACE"] = (np.min([p @ np.array(n) - d for n, d in limits.halfspaces], axis=0), True)
    if limits.spheres:
        out["SPHERE"] = (np.min([np.linalg.norm(p - np.array(c), axis=-1) - r
                                 for c, r in limits.spheres], axis=0), False)
    if limits.boxes:
        # inside depth of the open box (> 0 inside); the slack is minus the largest depth
        depths = [np.minimum((p - np.array(lo)).min(-1), (np.array(hi) - p).min(-1))
                  for lo, hi in limits.boxes]
        out["BOX"] = (-np.max(depths, axis=0), False)
    return out
