"""Primitive solve, sampling and cost against the numpy twin and numerical quadrature."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import quad

from aerialswing import primitives as prim

import prim_twin as twin

CASES = list(itertools.product([True, False], repeat=3))  # (p fixed, v fixed, a fixed)


def random_problem(rng, n):
    p0 = rng.uniform(0, 5, (n, 3))
    pf = rng.uniform(0, 5, (n, 3))
    v0 = rng.uniform(-3, 3, (n, 3))
    vf = rng.uniform(-3, 3, (n, 3))
    a0 = rng.uniform(-3, 3, (n, 3))
    af = rng.uniform(-3, 3, (n, 3))
    T = rng.uniform(0.5, 3.0, n)
    return p0, v0, a0, pf, vf, af, T


def close(a, b, rel=1e-9, scale=1.0):
    """|a - b| <= rel * max(|b|, scale) elementwise."""
    a, b = np.asarray(a), np.asarray(b)
    return np.all(np.abs(a - b) <= rel * np.maximum(np.abs(b), scale))


@pytest.mark.parametrize("fixed", CASES, ids=lambda f: "".join("pva"[i] if x else "-" for i, x in enumerate(f)))
def test_end_conditions_and_optimality_all_cases(fixed):
    rng = np.random.default_rng(sum(1 << i for i, x in enumerate(fixed)))
    n = 200
    p0, v0, a0, pf, vf, af, T = random_problem(rng, n)
    pf_in = pf if fixed[0] else None
    vf_in = vf if fixed[1] else None
    af_in = af if fixed[2] else None
    b = prim.solve(p0, v0, a0, T, pf=pf_in, vf=vf_in, af=af_in)
    s = b.sample(T)
    if fixed[0]:
        assert close(s.position, pf, scale=5.0)
    if fixed[1]:
        assert close(s.velocity, vf, scale=3.0)
    if fixed[2]:
        assert close(s.acceleration, af, scale=3.0)
    al, be, ga = b.alpha, b.beta, b.gamma
    Tn = T[:, None]
    scale = np.abs(al) * Tn**2 + np.abs(be) * Tn + np.abs(ga) + 1e-300
    if not fixed[2]:  # free acceleration: j(T) = 0
        assert np.all(np.abs(s.jerk) <= 1e-9 * scale)
    if not fixed[1]:  # free velocity: beta + alpha T = 0
        assert np.all(np.abs(be + al * Tn) <= 1e-9 * (np.abs(be) + np.abs(al) * Tn + 1e-300))
    if not fixed[0]:  # free position: alpha = 0
        assert np.all(al == 0.0)
    # coefficients equal the twin's linear-system solution
    for i in range(0, n, 17):
        for k in range(3):
            ref = twin.solve_axis(p0[i, k], v0[i, k], a0[i, k],
                                  pf[i, k] if fixed[0] else np.nan,
                                  vf[i, k] if fixed[1] else np.nan,
                                  af[i, k] if fixed[2] else np.nan, T[i])
            got = np.array([al[i, k], be[i, k], ga[i, k]])
            assert close(got, ref, rel=1e-8, scale=np.abs(ref).max() + 1e-12), (i, k, got, ref)


def test_issue_full_formula():
    """The issue's printed full-end-state formula (alpha, beta, gamma in terms of dp, dv, da)."""
    rng = np.random.default_rng(7)
    p0, v0, a0, pf, vf, af, T = random_problem(rng, 50)
    b = prim.solve(p0, v0, a0, T, pf=pf, vf=vf, af=af)
    t = T[:, None]
    dp = pf - p0 - v0 * t - a0 * t**2 / 2
    dv = vf - v0 - a0 * t
    da = af - a0
    alpha = (720 * dp - 360 * t * dv + 60 * t**2 * da) / t**5
    beta = (-360 * t * dp + 168 * t**2 * dv - 24 * t**3 * da) / t**5
    gamma = (60 * t**2 * dp - 24 * t**3 * dv + 3 * t**4 * da) / t**5
    for got, ref in ((b.alpha, alpha), (b.beta, beta), (b.gamma, gamma)):
        assert close(got, ref, rel=1e-9, scale=np.abs(ref).max())


def test_per_axis_nan_frees_that_axis_only():
    rng = np.random.default_rng(3)
    p0, v0, a0, pf, vf, af, T = random_problem(rng, 1)
    af_mixed = af.copy()
    af_mixed[0, 1] = np.nan
    b = prim.solve(p0, v0, a0, T, pf=pf, vf=vf, af=af_mixed)
    s = b.sample(T)
    assert close(s.position, pf, scale=5.0) and close(s.velocity, vf, scale=3.0)
    assert close(s.acceleration[0, [0, 2]], af[0, [0, 2]], scale=3.0)
    assert abs(s.jerk[0, 1]) <= 1e-9 * (abs(b.gamma[0, 1]) + 1.0)
    assert abs(s.jerk[0, 0]) > 1e-6  # the fixed axes do not satisfy the free condition


@settings(derandomize=True, max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(CASES))
def test_cost_equals_quadrature(seed, fixed):
    rng = np.random.default_rng(seed)
    p0, v0, a0, pf, vf, af, T = random_problem(rng, 1)
    b = prim.solve(p0, v0, a0, T, pf=pf if fixed[0] else None, vf=vf if fixed[1] else None,
                   af=af if fixed[2] else None)
    al, be, ga = b.alpha[0], b.beta[0], b.gamma[0]
    ref, err = quad(lambda t: twin.jerk_squared(al, be, ga, t), 0.0, T[0], epsabs=0, epsrel=1e-13)
    assert abs(b.cost[0] - ref) <= 1e-9 * max(ref, 1e-12) + 10 * err
    assert b[0].cost == pytest.approx(b.cost[0], rel=1e-15)


def test_sample_matches_twin_and_shapes():
    rng = np.random.default_rng(11)
    n = 20
    p0, v0, a0, pf, vf, af, T = random_problem(rng, n)
    b = prim.solve(p0, v0, a0, T, pf=pf, vf=vf)
    times = rng.uniform(0, 1, (n, 7)) * T[:, None]
    s = b.sample(times)
    ref = twin.state(b.p0, b.v0, b.a0, b.alpha, b.beta, b.gamma, times)
    for got, want in zip(s, ref):
        assert got.shape == (n, 7, 3)
        assert close(got, want, rel=1e-12, scale=np.abs(want).max())
    assert all(x.shape == (n, 3) for x in b.sample(0.3))
    assert all(x.shape == (n, 3) for x in b.sample(T / 2))
    assert close(b.sample(0.0).position, p0) and close(b.sample(0.0).velocity, v0)
    snap = b.snap(times)
    assert close(snap, b.beta[:, None, :] + b.alpha[:, None, :] * times[..., None], rel=1e-14,
                 scale=np.abs(snap).max())
    one = b[3]
    assert one.sample(0.2).position.shape == (3,)
    assert one.sample([0.1, 0.2]).position.shape == (2, 3)
    assert close(one.sample(0.2).position, b.sample(np.full(n, 0.2)).position[3])
    assert one.snap(0.2).shape == (3,)
    with pytest.raises(ValueError, match="t"):
        b.sample(np.zeros(n + 1))


def test_broadcasting():
    rng = np.random.default_rng(5)
    n = 9
    p0, v0, a0, pf, vf, af, T = random_problem(rng, n)
    b = prim.solve(p0[0], v0, a0[0], T[0], pf=pf, vf=vf[0])
    assert b.alpha.shape == (n, 3) and b.cost.shape == (n,) and b.duration.shape == (n,)
    assert b.p0.shape == (n, 3) and np.all(b.p0 == p0[0])
    for i in range(n):
        bi = prim.solve(p0[0], v0[i], a0[0], T[0], pf=pf[i], vf=vf[0])
        assert np.array_equal(bi.alpha[0], b.alpha[i]) and np.array_equal(bi.gamma[0], b.gamma[i])
    b1 = prim.solve(p0[0], v0[0], a0[0], T, pf=pf[0])
    assert len(b1) == n and np.all(b1.duration == T)
    assert len(prim.solve(p0[0], v0[0], a0[0], 1.0)) == 1


def test_threads_give_identical_results():
    rng = np.random.default_rng(9)
    p0, v0, a0, pf, vf, af, T = random_problem(rng, 20000)
    b1 = prim.solve(p0, v0, a0, T, pf=pf, vf=vf, af=af, threads=1)
    b2 = prim.solve(p0, v0, a0, T, pf=pf, vf=vf, af=af, threads=2)
    assert np.array_equal(b1.alpha, b2.alpha) and np.array_equal(b1.cost, b2.cost)
    lim = prim.Limits(thrust=(5, 30), body_rate=20, halfspaces=[((0, 0, 1), 0.0)])
    s1, w1 = b1.check(lim, threads=1)
    s2, w2 = b2.check(lim, threads=2)
    assert np.array_equal(s1, s2) and np.array_equal(w1, w2, equal_nan=True)


def test_hover_all_free_and_extreme_durations():
    p = np.array([1.0, 2.0, 3.0])
    z = np.zeros(3)
    hover = prim.solve(p, z, z, 2.0, pf=p, vf=z, af=z)
    assert np.all(hover.alpha == 0) and np.all(hover.beta == 0) and np.all(hover.gamma == 0)
    assert hover.cost[0] == 0.0
    free = prim.solve(p, (1.0, 0.0, 0.0), (0.0, 0.5, 0.0), 2.0)
    assert np.all(free.alpha == 0) and np.all(free.beta == 0) and np.all(free.gamma == 0)
    assert close(free.sample(2.0).position, p + np.array([2.0, 1.0, 0.0]))
    for T in (1e-3, 1e3):
        b = prim.solve(p, z, z, T, pf=p + 1.0, vf=z, af=z)
        s = b.sample(T)
        assert close(s.position, p + 1.0, rel=1e-9, scale=1.0)
        assert np.all(np.abs(s.velocity) <= 1e-9 * (1.0 / T) * 10)
        assert np.all(np.abs(s.acceleration) <= 1e-9 * (1.0 / T**2) * 100)
