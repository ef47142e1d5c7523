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


@pytest.mark.parametrize("seed", [11, 12])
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


# Feasible primitives whose body-rate extremum lies in the interior, 2e-5 to 0.15 (relative) below
# the limit, often at low thrust: the degree-12 slack's rounding bound, relative to the whole
# primitive's largest terms, exceeded the band, and they came out INDETERMINATE. Undecided pieces
# are now re-expanded from the primitive restricted to the piece (local magnitudes, the
# restriction's own rounding carried as a perturbation bound) and decided.
LOCAL_REEXPANSION = [
    "aerialswing.primitives.Primitive(p0=(4.835294444393872, 0.057180267743868196, 0.39298753396361574), v0=(1.4906315025382104, 0.4614298137440038, -0.9825232564094427), a0=(0.2973391000074455, 1.0019519484709225, -0.9471605511145135), alpha=(-365.66408825837266, 566.3350877093834, 938.3489302399871), beta=(237.99133579337303, -360.72259831508484, -610.6563304020187), gamma=(-52.72406917598639, 76.52873572735685, 135.84801368503437), duration=1.2889251167960714)",
    "aerialswing.primitives.Primitive(p0=(4.622737281930353, 0.04705777772509634, 2.929788055206761), v0=(-0.1589928926170247, -2.1642243209068153, 0.2899930098749613), a0=(-1.3434827774709541, 1.8761724836716778, 0.39085616897352976), alpha=(-1396.98315998588, 639.370602683304, -504.72864472947253), beta=(839.1661283622248, -399.992556795544, 299.8302913243711), gamma=(-162.87064316402214, 82.66985969170507, -57.46061017547122), duration=1.2288786662949078)",
    "aerialswing.primitives.Primitive(p0=(0.37215228818219426, 4.3327663592302486, 4.900973394483645), v0=(1.2597211493187843, 2.0436124547892938, -0.05366845078987786), a0=(0.3735472429120638, -0.7627621187098176, 1.8432881674377273), alpha=(1468.9764542520186, -1320.5860191471136, -1088.5572361747352), beta=(-715.5269246308861, 704.879575111168, 583.2586532883194), gamma=(109.9409359546501, -127.1112669403259, -110.39569687268514), duration=1.0300481316340009)",
    "aerialswing.primitives.Primitive(p0=(3.6988614588081763, 0.9603236892534045, 0.7497140357985854), v0=(-2.9199766000034915, 0.10264815763992513, -0.12122328310155175), a0=(0.8855833667922949, -2.1762173501872573, -0.0607397683332542), alpha=(127.47230445299994, 660.2300851583224, 992.3384452421419), beta=(-84.91284856660523, -429.5103013427215, -623.7725767294005), gamma=(19.111637736047605, 95.3220750086986, 128.7576750037782), duration=1.2935685496710332)",
    "aerialswing.primitives.Primitive(p0=(3.327196209449181, 2.2227900262942524, 1.7628295064312298), v0=(0.13567847901964253, -1.5283270242372657, -1.5044946742196115), a0=(-0.665005925874079, 1.935791044585835, -1.5205255392909465), alpha=(-37.18973357195919, 6.306478941809644, 622.4158764149059), beta=(26.943698501998778, -5.817024242314006, -434.8816745465501), gamma=(-6.278454034023964, 0.19158390392698021, 106.2118745676619), duration=1.357682712051817)",
    "aerialswing.primitives.Primitive(p0=(1.6629250171163075, 2.587853392017384, 2.6752951459958063), v0=(-0.325882419772669, 0.3806444241287737, -2.0303965023903223), a0=(-2.125814948789026, 0.5509929547817612, -1.7528041492260256), alpha=(1.0598344109390743, -26.77586689176461, 188.42604552719618), beta=(-7.493228375115327, 27.042796039844873, -182.29871962199658), gamma=(7.103542354320364, -10.574489701814933, 60.68998981940821), duration=1.929543173851121)",
]


def _max_rate(p):
    t = np.linspace(0, p.duration, 200001)
    r = _rate(p, t)
    f = lambda x: -float(_rate(p, min(max(x, 0.0), p.duration))[0])  # noqa: E731
    return -true_min(f, p.duration, t, -r)


@pytest.mark.parametrize("text", LOCAL_REEXPANSION)
def test_body_rate_decided_by_local_reexpansion(text):
    import aerialswing
    p = eval(text, {"aerialswing": aerialswing})
    rmax = _max_rate(p)
    assert rmax < 20.0  # the oracle: feasible
    assert p.check(prim.Limits(body_rate=20.0))[0] == prim.Status.FEASIBLE
    assert p.check(prim.Limits(thrust=(0.0, 1e4), body_rate=20.0))[0] == prim.Status.FEASIBLE
    # near-tangent limits on both sides of the true maximum
    assert p.check(prim.Limits(body_rate=rmax * (1 + 1e-6)))[0] == prim.Status.FEASIBLE
    status, witness = p.check(prim.Limits(body_rate=rmax * (1 - 1e-6)))
    assert status == prim.Status.BODY_RATE
    assert _rate(p, witness)[0] > rmax * (1 - 1e-6)


# Body rate 0.2-0.3 % above the limit in the interior at low thrust (benchmark workload, seed 7):
# the probes of the undecided pieces missed the violation and these came out INDETERMINATE; the
# re-expanded piece finds it.
LOCAL_REEXPANSION_VIOLATIONS = [
    "aerialswing.primitives.Primitive(p0=(4.166584679712836, 0.40526704394934165, 0.41379458676667036), v0=(-1.8756754548696732, 1.9014662050530835, -1.2280902314105353), a0=(-0.5525077952911955, -0.230652151052077, -0.49082117433348316), alpha=(49.485999061363, -32.62914577420618, 140.28444948317392), beta=(-51.709674958539466, 33.97519177889539, -138.20448081505526), gamma=(20.401166943475832, -13.264046604943339, 44.73840713366488), duration=1.5620111926614273)",
    "aerialswing.primitives.Primitive(p0=(1.965446214757418, 1.634967716664767, 1.4766590523648686), v0=(1.7802497340427832, -0.32794617517744584, -1.7989212155500274), a0=(-1.7107694629696066, -2.1584240006915936, -0.7072185185287099), alpha=(-24.62636790076186, 21.16903976322264, 139.3246281446515), beta=(22.203647422137493, -25.083380570924493, -146.86350362766103), gamma=(-5.2940081587161325, 12.076919878263572, 51.862228235736886), duration=2.067489388685306)",
]


@pytest.mark.parametrize("text", LOCAL_REEXPANSION_VIOLATIONS)
def test_body_rate_violation_found_by_local_reexpansion(text):
    import aerialswing
    p = eval(text, {"aerialswing": aerialswing})
    assert _max_rate(p) > 20.0  # the oracle: a real violation
    status, witness = p.check(prim.Limits(body_rate=20.0))
    assert status == prim.Status.BODY_RATE
    assert _rate(p, witness)[0] > 20.0


@settings(derandomize=True, max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), rel=st.sampled_from([1e-2, 1e-4, 1e-6, -1e-6, -1e-3]))
def test_near_tangent_thrust_low(seed, rel):
    """Lower thrust limit a relative `rel` below (rel > 0) or above (rel < 0) the true minimum of
    f: exercises the gravity-axis bound f >= e . u, the Bernstein bound of f^2 and the
    subdivision, which must agree with the oracle beyond the band."""
    rng = np.random.default_rng(seed)
    b = workload(rng, 1)
    T = b.duration[0]
    grid = np.linspace(0, T, 20001)
    f = twin.thrust(b.sample(grid[None, :]).acceleration[0])
    ff = lambda t: float(twin.thrust(b[0].sample(t).acceleration))  # noqa: E731
    fmin = true_min(ff, T, grid, f)
    lim_lo = fmin * (1 - rel)
    # upper limit out of the way but not huge: the rounding margin scales with f_max^2 too
    status, witness = b[0].check(prim.Limits(thrust=(lim_lo, 1.5 * f.max())))
    if rel > 0:
        assert status == prim.Status.FEASIBLE, repr(b[0])
    else:
        assert status == prim.Status.THRUST_LOW, repr(b[0])
        assert ff(witness) < lim_lo


@pytest.mark.parametrize("dip", [0.5, 2.0, 4.0])
@pytest.mark.parametrize("rel", [1e-3, 1e-6, -1e-6, -1e-3])
def test_thrust_low_vertical_dip(dip, rel):
    """Vertical motion only (f = u_z: the gravity-axis bound is the exact thrust), with u_z
    dipping to 9.81 - dip in the interior, where the level-0 Bernstein hulls are loose; the
    limit is placed just below or above that minimum."""
    T = 1.0
    # a_z(t) = -4 dip t (1 - t): minimum -dip at t = 1/2 (cubic coefficients: gamma = -4 dip,
    # beta = 8 dip, alpha = 0)
    p = prim.Primitive(p0=(0.0, 0.0, 5.0), v0=(0.0, 0.0, 0.0), a0=(0.0, 0.0, 0.0),
                       alpha=(0.0, 0.0, 0.0), beta=(0.0, 0.0, 8.0 * dip),
                       gamma=(0.0, 0.0, -4.0 * dip), duration=T)
    fz = 9.81 - dip
    f = twin.thrust(p.sample(np.linspace(0, T, 20001)).acceleration)
    assert f.min() == pytest.approx(fz, rel=1e-12)
    lim_lo = fz * (1 - rel)
    status, witness = p.check(prim.Limits(thrust=(lim_lo, 100.0)))
    if rel > 0:
        assert status == prim.Status.FEASIBLE
    else:
        assert status == prim.Status.THRUST_LOW
        assert twin.thrust(p.sample(np.atleast_1d(witness)).acceleration)[0] < lim_lo


@settings(derandomize=True, max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), w=st.sampled_from([1.0, 3.0, 8.0]))
def test_body_rate_end_violations_are_reported_at_the_end(seed, w):
    """Tight body-rate limits: many primitives violate at t = 0 or t = T (the check tries the ends
    before building its degree-12 slack, after a probe where its degree-6 sufficient test failed).
    Every BODY_RATE witness is a real violation (the rate from the sampled acceleration and jerk
    exceeds the limit), and end witnesses (exactly 0 or T) occur."""
    rng = np.random.default_rng(seed)
    b = workload(rng, 300)
    status, witness = b.check(prim.Limits(body_rate=w))
    T = np.asarray(b.duration)
    rated = np.flatnonzero(status == prim.Status.BODY_RATE)
    assert rated.size > 0
    ends = 0
    for i in rated:
        assert _rate(b[i], witness[i])[0] > w, (i, witness[i])
        ends += witness[i] == 0.0 or witness[i] == T[i]
    assert ends > 0


@settings(derandomize=True, max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), a_max=st.sampled_from([2.0, 4.0, 8.0]))
def test_acceleration_witness_is_a_real_violation_at_an_extreme(seed, a_max):
    """Acceleration-box rejections: the witness is a time where some axis's acceleration is
    beyond the box, and for interior overshoots (the box's usual failure) it is the cubic's
    critical point, where that axis's jerk vanishes (the check reports the extreme itself)."""
    rng = np.random.default_rng(seed)
    b = workload(rng, 300)
    lim = prim.Limits(acceleration=(-a_max, a_max))
    status, witness = b.check(lim)
    T = np.asarray(b.duration)
    rejected = np.flatnonzero(status == prim.Status.ACCELERATION)
    assert rejected.size > 0
    at_extreme = 0
    for i in rejected:
        s = b[i].sample(float(witness[i]))
        beyond = np.abs(s.acceleration) > a_max
        assert beyond.any(), (i, witness[i], s.acceleration)
        k = int(np.argmax(np.abs(s.acceleration) - a_max))
        if 0.0 < witness[i] < T[i]:
            scale = 1.0 + np.abs(b[i].sample(np.linspace(0, T[i], 201)).jerk[:, k]).max()
            at_extreme += abs(s.jerk[k]) < 1e-6 * scale
    assert at_extreme > 0
