"""Acceleration box (proven between the cubic's critical points) and keep-out sphere (degree-10
slack formed from the position's Bernstein form) near their limits, and on planner-like
trajectories that end next to the sphere: FEASIBLE against dense sampling, violations at their
witnesses, and the 1e-9 band respected (fixed seeds)."""

import numpy as np
from hypothesis import assume, given, settings, strategies as st
from scipy.optimize import minimize_scalar

from aerialswing import primitives as prim

from test_prim_check import verify, workload


def extremum(f, grid_values, T):
    """Minimum of a smooth scalar function of t on [0, T]: its values on a dense grid (given),
    then bounded refinement around the grid's smallest."""
    n = len(grid_values)
    grid = np.linspace(0.0, T, n)
    i = int(np.argmin(grid_values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]
    r = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-14})
    return min(float(r.fun), float(grid_values[i]))


def dense(batch, T, n=20001):
    return batch.sample(np.linspace(0.0, T, n)[None, :])


@settings(derandomize=True, max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), axis=st.integers(0, 2), upper=st.booleans(),
       rel=st.sampled_from([1e-3, 1e-6, 1e-8, -1e-8, -1e-6, -1e-3]))
def test_near_tangent_acceleration_box(seed, axis, upper, rel):
    """One side of the acceleration box a relative `rel` (of the check's size) beyond (rel > 0) or
    inside (rel < 0) the trajectory's extreme acceleration on that axis; the other sides far away."""
    batch = workload(np.random.default_rng(seed), 1)
    T, b = float(batch.duration[0]), batch[0]
    sign = -1.0 if upper else 1.0
    grid = sign * dense(batch, T).acceleration[0, :, axis]
    ext = sign * extremum(lambda t: sign * float(b.sample(t).acceleration[axis]), grid, T)
    # the check's size of this side (its band is 1e-9 of it): |a(s)|'s coefficients in s, |limit|
    k = axis
    scale = (abs(batch.a0[0, k]) + abs(batch.gamma[0, k]) * T + abs(batch.beta[0, k]) * T**2 / 2
             + abs(batch.alpha[0, k]) * T**3 / 6 + abs(ext))
    lim = ext - sign * rel * scale
    lo, hi = np.full(3, -1e3), np.full(3, 1e3)
    (hi if upper else lo)[axis] = lim
    status, witness = b.check(prim.Limits(acceleration=(lo, hi)))
    if rel > 0:
        assert status == prim.Status.FEASIBLE, (repr(b), lim)
    else:
        assert status == prim.Status.ACCELERATION, (repr(b), lim)
        value = float(b.sample(float(witness)).acceleration[axis])
        assert (value > lim) if upper else (value < lim), (value, lim)


@settings(derandomize=True, max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), rel=st.sampled_from([1e-5, 1e-7, 1e-8, -1e-8, -1e-7, -1e-5]))
def test_near_tangent_sphere(seed, rel):
    """A sphere whose radius is just below (rel > 0) or above (rel < 0) the trajectory's smallest
    distance from its centre: beyond the band the answer must be decided correctly."""
    rng = np.random.default_rng(seed)
    batch = workload(rng, 1)
    T, b = float(batch.duration[0]), batch[0]
    c = b.sample(rng.uniform(0, T)).position + rng.normal(size=3)
    grid = np.linalg.norm(dense(batch, T).position[0] - c, axis=1)
    dmin = extremum(lambda t: float(np.linalg.norm(b.sample(t).position - c)), grid, T)
    # the slack |p - c|^2 - r^2 at its minimum is rel * A, A the check's size (its band 1e-9 A):
    # sum_k (sum_i |p_k,i| + |c_k|)^2 + r^2 with p_k,i the position's coefficients in s
    coef = np.stack([batch.p0[0], batch.v0[0] * T, batch.a0[0] * T**2 / 2,
                     batch.gamma[0] * T**3 / 6, batch.beta[0] * T**4 / 24,
                     batch.alpha[0] * T**5 / 120])
    A = float(np.sum((np.abs(coef).sum(axis=0) + np.abs(c)) ** 2) + dmin**2)
    assume(dmin**2 - rel * A > 0.01)
    r = float(np.sqrt(dmin**2 - rel * A))
    status, witness = b.check(prim.Limits(spheres=[(c, r)]))
    if rel > 0:
        assert status == prim.Status.FEASIBLE, (repr(b), c, r)
    else:
        assert status == prim.Status.SPHERE, (repr(b), c, r)
        assert np.linalg.norm(b.sample(float(witness)).position - c) < r


def planner_like(rng, n):
    """Trajectories from hover to one hit point next to a ball (as the planner's candidates):
    random hit velocities, accelerations and durations."""
    p0, z = np.array([0.0, 0.0, 1.5]), np.zeros(3)
    pf = np.tile([1.0, 0.2, 1.3], (n, 1))
    vf = rng.uniform(-4, 4, (n, 3))
    af = rng.uniform(-2, 2, (n, 3))
    T = rng.uniform(1.4, 4.0, n)
    return prim.solve(p0, z, z, T, pf=pf, vf=vf, af=af)


@settings(derandomize=True, max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_planner_like_acceleration_box_and_end_sphere(seed):
    rng = np.random.default_rng(seed)
    b = planner_like(rng, 300)
    lim = prim.Limits(acceleration=((-4, -4, -3), (4, 4, 5)),
                      spheres=[((1.5, 0.5, 1.4), rng.uniform(0.45, 0.55))])
    status, witness = b.check(lim)
    verify(b, lim, status, witness)
    # the generator exercises both outcomes of both checks
    for s in (prim.Status.FEASIBLE, prim.Status.ACCELERATION, prim.Status.SPHERE):
        assert np.any(status == s), s
