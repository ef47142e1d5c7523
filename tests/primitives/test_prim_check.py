"""Certified feasibility against dense sampling with the numpy twin (property tests, fixed seeds)."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import minimize_scalar

from aerialswing import _core
from aerialswing import primitives as prim

import prim_twin as twin

FLOOR = ((0.0, 0.0, 1.0), 0.0)
K_DENSE = 4001


def ball(rng, n, r):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * r * rng.random((n, 1)) ** (1 / 3)


def workload(rng, n):
    """The issue's benchmark workload."""
    p0 = rng.uniform(0, 5, (n, 3))
    pf = rng.uniform(0, 5, (n, 3))
    v0, vf, a0 = ball(rng, n, 3), ball(rng, n, 3), ball(rng, n, 3)
    af = ball(rng, n, 3)
    af[rng.random(n) < 0.5] = np.nan
    T = rng.uniform(0.5, 3.0, n)
    return prim.solve(p0, v0, a0, T, pf=pf, vf=vf, af=af)


def slack_scale(name, limits, p, v, a):
    """Scale for the 'violation really holds' tolerance (1e-12 of it): magnitudes in the check."""
    return 1.0 + np.abs(p).max() + np.abs(v).max() + np.abs(a).max() + 10.0


def verify(batch, limits, status, witness, g=twin.G):
    """Oracle: FEASIBLE => no violation on a dense grid (and at the grid's refined minimum);
    violation status => that check is violated at the witness time (numpy evaluation)."""
    n = len(batch)
    T = batch.duration
    grid = np.linspace(0.0, 1.0, K_DENSE)[None, :] * T[:, None]
    args = (batch.p0, batch.v0, batch.a0, batch.alpha, batch.beta, batch.gamma)
    dense = twin.slacks(limits, *twin.state(*args, grid), g=g)
    at_w = twin.slacks(limits, *twin.state(*args, np.nan_to_num(witness)[:, None]), g=g)
    p, v, a, _ = twin.state(*args, grid)
    scale = slack_scale(None, limits, p, v, a)
    for i in range(n):
        s = prim.Status(int(status[i]))
        if s == prim.Status.FEASIBLE:
            assert np.isnan(witness[i])
            for name, (sl, strict) in dense.items():
                ok = np.all(sl[i] > 0) if strict else np.all(sl[i] >= 0)
                assert ok, (name, repr(batch[i]), float(np.nanmin(sl[i])))
        elif s == prim.Status.INDETERMINATE:
            raise AssertionError(f"INDETERMINATE on a generic case: {batch[i]!r} {limits!r}")
        else:
            assert 0.0 <= witness[i] <= T[i], (s, witness[i])
            sl, strict = at_w[s.name]
            # the violation holds at the witness (1e-12 relative slack for evaluation order)
            assert sl[i, 0] <= 1e-12 * scale, (s, repr(batch[i]), witness[i], sl[i, 0])


def test_status_matches_cpp_enum_member_for_member():
    cpp = {name: int(v.value) for name, v in _core.Status.__members__.items()}
    py = {m.name: int(m) for m in prim.Status}
    assert py == cpp
    assert prim.Status.FEASIBLE == 0
    assert issubclass(prim.Status, int)


def test_floor_dip_is_halfspace_with_real_witness():
    b = prim.solve((0, 0, 0.5), (0, 0, -3), (0, 0, 3), 1.0, pf=(0, 0, 1), vf=(0, 0, 6), af=(0, 0, 15))
    assert np.allclose(b.alpha, 0) and np.allclose(b.beta, 0)  # constant jerk
    z = b.sample(np.linspace(0, 1, 10001)[None, :]).position[0, :, 2]
    assert z.min() == pytest.approx(-0.375, abs=1e-9)
    status, witness = b.check(prim.Limits(halfspaces=[FLOOR]))
    assert status[0] == prim.Status.HALFSPACE
    assert 0 <= witness[0] <= 1 and b.sample(witness).position[0, 2] <= 0.0
    # with thrust and body rate limits that this primitive meets, still the floor
    s1, w1 = b[0].check(prim.Limits(thrust=(0.0, 40.0), body_rate=1000.0, halfspaces=[FLOOR]))
    assert s1 == prim.Status.HALFSPACE and b[0].sample(w1).position[2] <= 0.0


def test_floor_touch_is_a_violation():
    # hover exactly on the floor z = 0: touching counts as a violation (strict half-space)
    z = np.zeros(3)
    b = prim.solve(z, z, z, 1.0, pf=z, vf=z, af=z)
    status, witness = b.check(prim.Limits(halfspaces=[FLOOR]))
    assert status[0] == prim.Status.HALFSPACE and b.sample(witness).position[0, 2] <= 0


def test_hover_is_feasible_with_thrust_equal_gravity():
    p = np.array([0.0, 0.0, 1.0])
    z = np.zeros(3)
    b = prim.solve(p, z, z, 2.0, pf=p, vf=z, af=z)
    lim = prim.Limits(thrust=(5, 30), body_rate=1.0, velocity=(-1, 1), acceleration=(-1, 1),
                      halfspaces=[FLOOR], spheres=[((3, 0, 1), 1.0)], boxes=[((-1, -1, 2), (1, 1, 3))])
    assert b[0].check(lim) == (prim.Status.FEASIBLE, pytest.approx(np.nan, nan_ok=True))
    assert b[0].check(prim.Limits(thrust=(10, 30)))[0] == prim.Status.THRUST_LOW
    assert b[0].check(prim.Limits(thrust=(1, 9)))[0] == prim.Status.THRUST_HIGH


@pytest.mark.parametrize("T", [1e-3, 1e3])
def test_tiny_and_large_durations(T):
    p = np.array([0.0, 0.0, 1.0])
    z = np.zeros(3)
    b = prim.solve(p, z, z, T, pf=p + 0.01, vf=z, af=z)
    lim = prim.Limits(thrust=(1, 50), body_rate=50, halfspaces=[FLOOR])
    status, witness = b.check(lim)
    verify(b, lim, status, witness)
    if T == 1e3:
        assert status[0] == prim.Status.FEASIBLE
    else:  # 1 cm in 1 ms needs ~ 6e4 m/s^2
        assert status[0] == prim.Status.THRUST_HIGH


def test_overflow_is_never_feasible():
    p = np.array([0.0, 0.0, 1.0])
    z = np.zeros(3)
    b = prim.solve(p, z, z, 1e-70, pf=p + 1.0, vf=z, af=z)  # T^5 underflows: coefficients inf
    status, witness = b.check(prim.Limits(halfspaces=[FLOOR]))
    assert status[0] == prim.Status.NOT_FINITE
    assert b.check(prim.Limits())[0][0] == prim.Status.NOT_FINITE


def test_no_limits_is_feasible():
    b = workload(np.random.default_rng(0), 100)
    status, witness = b.check(prim.Limits())
    assert np.all(status == prim.Status.FEASIBLE) and np.all(np.isnan(witness))


def random_limits(rng, kind):
    if kind == "thrust":
        return prim.Limits(thrust=(rng.uniform(0, 8), rng.uniform(12, 40)))
    if kind == "body_rate":
        return prim.Limits(body_rate=rng.uniform(1, 30))
    if kind == "velocity":
        return prim.Limits(velocity=(-rng.uniform(1, 6, 3), rng.uniform(1, 6, 3)))
    if kind == "acceleration":
        return prim.Limits(acceleration=(-rng.uniform(2, 20, 3), rng.uniform(2, 20, 3)))
    if kind == "halfspace":
        n = rng.normal(size=3)
        return prim.Limits(halfspaces=[FLOOR, (n, float(n @ rng.uniform(-1, 3, 3)))])
    if kind == "sphere":
        return prim.Limits(spheres=[(rng.uniform(0, 5, 3), rng.uniform(0.2, 2.0)) for _ in range(2)])
    if kind == "box":
        lo = rng.uniform(0, 4, (2, 3))
        return prim.Limits(boxes=[(l, l + rng.uniform(0.2, 2.0, 3)) for l in lo])
    return prim.Limits(thrust=(5, 30), body_rate=20, velocity=(-6, 6), acceleration=(-30, 30),
                       halfspaces=[FLOOR], spheres=[(rng.uniform(0, 5, 3), 0.5)],
                       boxes=[(rng.uniform(0, 4, 3), rng.uniform(4.5, 5, 3))])


KINDS = ["thrust", "body_rate", "velocity", "acceleration", "halfspace", "sphere", "box", "all"]


@pytest.mark.parametrize("kind", KINDS)
@settings(derandomize=True, max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_property_feasible_has_no_violation_and_witnesses_are_real(kind, seed):
    rng = np.random.default_rng(seed)
    b = workload(rng, 150)
    lim = random_limits(rng, kind)
    status, witness = b.check(lim)
    verify(b, lim, status, witness)


@pytest.mark.parametrize("kind", KINDS)
def test_statuses_cover_both_outcomes(kind):
    """Guards the property tests against a degenerate generator (all feasible or all failing)."""
    rng = np.random.default_rng(1234)
    b = workload(rng, 2000)
    status, _ = b.check(random_limits(rng, kind))
    assert np.any(status == prim.Status.FEASIBLE) and np.any(status != prim.Status.FEASIBLE)


def true_min(f, T, grid_t, grid_v):
    """Minimum of a smooth scalar function on [0, T] by dense grid + bounded refinement."""
    i = int(np.argmin(grid_v))
    lo, hi = grid_t[max(i - 1, 0)], grid_t[min(i + 1, len(grid_t) - 1)]
    r = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-14})
    return min(float(r.fun), float(grid_v[i]))


@settings(derandomize=True, max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), rel=st.sampled_from([1e-2, 1e-4, 1e-6, 1e-8, -1e-6, -1e-3]))
def test_near_tangent_floor(seed, rel):
    """A floor placed a relative distance `rel` below (rel > 0) or above (rel < 0) the lowest point
    of the trajectory: beyond the 1e-9 band the answer must be decided correctly."""
    rng = np.random.default_rng(seed)
    b = workload(rng, 1)
    T = b.duration[0]
    grid = np.linspace(0, T, 20001)
    z = b.sample(grid[None, :]).position[0, :, 2]
    zf = lambda t: float(b[0].sample(t).position[2])  # noqa: E731
    zmin = true_min(zf, T, grid, z)
    scale = max(abs(zmin), 1.0)
    d = zmin - rel * scale
    status, witness = b[0].check(prim.Limits(halfspaces=[((0, 0, 1), d)]))
    if rel > 0:
        assert status == prim.Status.FEASIBLE, (repr(b[0]), d)
    else:
        assert status == prim.Status.HALFSPACE, (repr(b[0]), d)
        assert zf(witness) <= d


@settings(derandomize=True, max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), rel=st.sampled_from([1e-3, 1e-6, -1e-6, -1e-3]))
def test_near_tangent_thrust(seed, rel):
    rng = np.random.default_rng(seed)
    b = workload(rng, 1)
    T = b.duration[0]
    grid = np.linspace(0, T, 20001)
    f = twin.thrust(b.sample(grid[None, :]).acceleration[0])
    ff = lambda t: -float(twin.thrust(b[0].sample(t).acceleration))  # noqa: E731
    fmax = -true_min(ff, T, grid, -f)
    lim_hi = fmax * (1 + rel)
    status, witness = b[0].check(prim.Limits(thrust=(0.0, lim_hi)))
    if rel > 0:
        assert status == prim.Status.FEASIBLE, repr(b[0])
    else:
        assert status == prim.Status.THRUST_HIGH, repr(b[0])
        assert -ff(witness) > lim_hi


def test_indeterminate_only_inside_band():
    """A floor exactly at the (double-rounded) minimum of a symmetric dip: within the band."""
    b = prim.solve((0, 0, 0.5), (0, 0, -3), (0, 0, 3), 1.0, pf=(0, 0, 1), vf=(0, 0, 6), af=(0, 0, 15))
    # z(t) = 0.5 - 3t + 1.5t^2 + 2t^3 ... minimum -0.375 at t = 0.5
    for d, expected in ((-0.375 - 1e-3, {prim.Status.FEASIBLE}),
                        (-0.375 + 1e-3, {prim.Status.HALFSPACE}),
                        (-0.375 - 1e-12, {prim.Status.FEASIBLE, prim.Status.INDETERMINATE}),
                        (-0.375, {prim.Status.HALFSPACE, prim.Status.INDETERMINATE})):
        s, w = b[0].check(prim.Limits(halfspaces=[((0, 0, 1), d)]))
        assert s in expected, (d, s)
        if s == prim.Status.HALFSPACE:
            assert b[0].sample(w).position[2] <= d


# Regression cases found on the benchmark workload (pasted from Primitive reprs).
# Low thrust makes the degree-12 body-rate slack tiny next to its largest terms: before the probes
# of undecided pieces these came out INDETERMINATE although the body rate exceeds the limit.
LOW_THRUST_VIOLATIONS = [
    "aerialswing.primitives.Primitive(p0=(4.916535490437574, 4.931390724021596, 4.443629660865303), v0=(-0.38688662714400657, -1.9429451251983592, 2.1640995731335066), a0=(1.1306782658024637, -2.5642584477253063, -0.19370146388004428), alpha=(-22.50299320182127, -58.39386098384112, -252.86075860172494), beta=(22.055154382426135, 35.57932427747651, 217.89742915511627), gamma=(-7.379490047889208, -0.8021560349632872, -62.47244432490799), duration=1.7483971636292845)",
    "aerialswing.primitives.Primitive(p0=(0.6510605628600896, 3.370265819158628, 0.45912375748731415), v0=(1.4702719239019277, -1.9019114527899728, 1.3150755606493105), a0=(-0.5680098530877059, 0.2218713942277146, 0.4935509480128005), alpha=(113.64616568634382, 373.0328035512805, 718.2891118812249), beta=(-68.42147248457492, -256.6583211146643, -444.40174472116064), gamma=(12.814772691963631, 60.66969147872753, 87.48659917413333), duration=1.2815796356508553)",
]
# Body rate just below the limit at t = 0, where the slack is exact but small next to the
# uniform rounding margin: decided by the per-coefficient margins (was INDETERMINATE).
ENDPOINT_NEAR_LIMIT = "aerialswing.primitives.Primitive(p0=(0.6231282775352287, 0.8078849577531927, 3.4975169994497204), v0=(-0.7893738380604719, -0.8342046511879216, -0.25462223216057284), a0=(-0.00785149525310017, -2.5220454850588503, 1.1390086798498267), alpha=(1372.25140456868, 1284.0284576277381, 355.7354152763532), beta=(-810.5718704805115, -754.5501328275549, -183.66359046781707), gamma=(162.30103900298192, 153.20867966888514, 27.276884170848067), duration=1.1537428128508056)"


def _rate(p, t):
    s = p.sample(np.atleast_1d(t))
    return twin.body_rate(s.acceleration, s.jerk)


@pytest.mark.parametrize("text", LOW_THRUST_VIOLATIONS)
def test_low_thrust_body_rate_violation_is_found(text):
    import aerialswing
    p = eval(text, {"aerialswing": aerialswing})
    rate = _rate(p, np.linspace(0, p.duration, 100001))
    assert rate.max() > 20.0  # the oracle: a real violation
    status, witness = p.check(prim.Limits(body_rate=20.0))
    assert status == prim.Status.BODY_RATE
    assert _rate(p, witness)[0] > 20.0


def test_body_rate_near_limit_at_start_is_decided():
    import aerialswing
    p = eval(ENDPOINT_NEAR_LIMIT, {"aerialswing": aerialswing})
    rate = _rate(p, np.linspace(0, p.duration, 100001))
    assert 19.99 < rate.max() < 20.0  # the oracle: feasible, close to the limit, at t = 0
    assert np.argmax(rate) == 0
    assert p.check(prim.Limits(body_rate=20.0))[0] == prim.Status.FEASIBLE


# The cheap sufficient body-rate test (w <= max|j| / f_low, from the exact range of each jerk
# component and a proven lower bound of f) decides most primitives before the degree-6/12 slacks.
def _lateral_jerk(J, T=1.0):
    """Constant jerk J along x from hover: w(t) = 9.81 J / (J^2 t^2 + 9.81^2), largest at t = 0
    (J / 9.81), exactly where the cheap test is tight (max|j| = J, f_low = 9.81)."""
    return prim.Primitive(p0=(0.0, 0.0, 1.0), v0=(0.0, 0.0, 0.0), a0=(0.0, 0.0, 0.0),
                          alpha=(0.0, 0.0, 0.0), beta=(0.0, 0.0, 0.0), gamma=(J, 0.0, 0.0),
                          duration=T)


@pytest.mark.parametrize("thrust", [None, (5.0, 60.0)])
@pytest.mark.parametrize("rel", [1e-3, 1e-6, -1e-6, -1e-3])
@pytest.mark.parametrize("J", [3.0, 50.0, 400.0])
def test_near_tangent_body_rate_cheap_test(J, rel, thrust):
    p = _lateral_jerk(J)
    rate = _rate(p, np.linspace(0, p.duration, 20001))
    assert np.argmax(rate) == 0 and rate[0] == pytest.approx(J / 9.81, rel=1e-12)
    w = J / 9.81 * (1 + rel)
    if thrust is not None and 9.81 ** 2 + J ** 2 > thrust[1] ** 2:
        thrust = (thrust[0], 1.01 * np.sqrt(9.81 ** 2 + J ** 2))
    status, witness = p.check(prim.Limits(thrust=thrust, body_rate=w))
    if rel > 0:
        assert status == prim.Status.FEASIBLE, (J, rel)
        assert rate.max() <= w
    else:
        assert status == prim.Status.BODY_RATE, (J, rel, status)
        assert _rate(p, witness)[0] > w


def test_body_rate_jerk_along_thrust_needs_the_exact_slack():
    """Jerk parallel to u = a - g: w = 0, while max|j| / f_low is far above the limit, so the
    cheap test cannot decide and the exact slack proves it."""
    p = prim.Primitive(p0=(0.0, 0.0, 1.0), v0=(0.0, 0.0, 0.0), a0=(0.0, 0.0, 0.0),
                       alpha=(0.0, 0.0, 0.0), beta=(0.0, 0.0, 0.0), gamma=(0.0, 0.0, 1000.0),
                       duration=1.0)
    assert p.check(prim.Limits(body_rate=1.0))[0] == prim.Status.FEASIBLE
    assert p.check(prim.Limits(thrust=(5.0, 2000.0), body_rate=1.0))[0] == prim.Status.FEASIBLE


@pytest.mark.parametrize("seed", [12, 13])
def test_benchmark_limits_against_dense_sampling(seed):
    """The benchmark's limits (thrust, body rate, floor) on its workload: every FEASIBLE is
    confirmed by dense sampling, every violation at its witness."""
    rng = np.random.default_rng(seed)
    b = workload(rng, 1500)
    for lim in (prim.Limits(thrust=(5.0, 30.0), body_rate=20.0, halfspaces=[FLOOR]),
                prim.Limits(body_rate=20.0), prim.Limits(body_rate=5.0),
                prim.Limits(thrust=(8.0, 30.0), body_rate=10.0)):
        status, witness = b.check(lim)
        verify(b, lim, status, witness)
