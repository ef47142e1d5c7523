"""The planner's whole-body decision in C++ (``selection._whole_body_decision``, the kernel
``verify_whole_body`` of ``aerialswing/verify.hpp``) against the same rule applied to the public
check of every piece in full (``selection._whole_body_decision_reference``: the pieces sampled by
``_core.sample_pieces`` and checked one by one with ``model.check_whole_body_pieces``): the same
try taken, the same reason, bit-identical rotor thrusts — on the decisions of real plans (rotor
limits binding through the thrust margins and fast swings, several tries) and on the hover
failing (a final shape outside the joint limits), which real plans do not reach."""

import math

import numpy as np
import pytest

from aerialswing import _core
from aerialswing.planning import PlannerLimits, SamplingSettings, plan_swing
from aerialswing.planning import selection
from aerialswing.robot import load_hydrus


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


@pytest.fixture(scope="module")
def decisions(model):
    """The arguments of every ``_whole_body_decision`` call of a few dozen plans."""
    calls = []
    original = selection._whole_body_decision

    def spy(*args):
        calls.append(args)
        return original(*args)

    selection._whole_body_decision = spy
    try:
        for seed in range(6):
            for margin, fraction, target in ((0.0, 0.5, 0.0), (0.0, 0.5, 5.5), (0.0, 2.0, 5.5),
                                             (4.0, 1.0, 5.5), (6.0, 0.5, 5.5)):
                plan_swing(model, (0, 0, 1.5), (1.5, 0.5, 1.4), start_yaw=None,
                           swing_torque_fraction=fraction, hit_speed_target=target,
                           limits=PlannerLimits(whole_body_thrust_margin=margin),
                           sampling=SamplingSettings(candidates=1000, seed=seed, threads=1))
    finally:
        selection._whole_body_decision = original
    return calls


def _same(got, want):
    assert got[0] == want[0]
    assert got[1] == want[1]
    if want[0] >= 0:
        for a, b in zip(got[2:], want[2:]):   # thrusts, hover thrusts, the taken try's grid
            assert np.array_equal(a, b)
    else:
        assert got[2:] == (None, None, None) and want[2:] == (None, None, None)


def test_decisions_of_plans_match_the_full_checks(decisions):
    outcomes = set()
    for args in decisions:
        want = selection._whole_body_decision_reference(*args)
        _same(selection._whole_body_decision(*args), want)
        outcomes.add(want[0] if want[0] >= 0 else want[1])
    # the scenarios reach a taken first try, a later try and rotor failures
    assert 0 in outcomes and any(isinstance(o, int) and o > 0 for o in outcomes), outcomes
    assert {"rotor_low", "rotor_high"} & outcomes, outcomes
    assert len(decisions) >= 40


def test_a_failing_hover_decides_as_the_full_checks(decisions, model):
    checked, by_hover = 0, 0
    for args in decisions[::4]:
        context, pose, approach, times_a, recovery, hit_time, swing, hover, margin = args
        n = len(context["q"])
        for bad in (-math.pi, 4.0):
            shape = list(hover)
            shape[15] = bad            # the first link joint far outside its range
            shifted = (*args[:7], shape, margin)
            want = selection._whole_body_decision_reference(*shifted)
            assert want[0] < 0      # never taken with the hover outside the limits
            _same(selection._whole_body_decision(*shifted), want)
            checked += 1
            by_hover += want[1] == "hover_joint_angle"
        assert len(hover) == 15 + 3 * n
    assert checked >= 10 and by_hover >= 3, (checked, by_hover)


def test_verify_binding_rejects_bad_arguments(decisions, model):
    context, pose, approach, times_a, recovery, hit_time, swing, hover, margin = decisions[0]
    rec, durations, _, tries, start, extra, dt = recovery
    starts, ends, coefficients = swing.trajectory.segment_table()
    N = model._fast.n_rotors
    row = np.array([*approach.p0, *approach.v0, *approach.a0, *approach.alpha, *approach.beta,
                    *approach.gamma, approach.duration, 0.0])
    room = 400
    good = dict(model=model._fast, approach=row, approach_times=times_a, rec=rec,
                durations=durations, tries=np.array(tries, dtype=np.int64), start=start,
                hit_time=float(hit_time), dt=float(dt), extra=np.array(extra, dtype=float),
                starts=starts, ends=ends, coefficients=coefficients, rest=context["q"],
                joint=context["racket_joint"], yaw=float(pose.yaw), thrust_margin=0.0,
                hover_sample=np.array(hover), thrusts=np.empty((len(times_a) + room, N)),
                hover_thrusts=np.empty(N), grid=np.empty(room))
    _core.wholebody_verify(**good)
    times = times_a.copy()
    times[3] = times[2]
    nan_row = row.copy()
    nan_row[4] = math.nan
    nan_hover = good["hover_sample"].copy()
    nan_hover[2] = math.inf
    for name, value in (("approach", row[:-1]), ("approach", nan_row), ("approach_times", times),
                        ("rec", rec[:, :-1]), ("tries", np.array([len(durations)], dtype=np.int64)),
                        ("tries", np.zeros(0, dtype=np.int64)), ("start", start[:2]),
                        ("dt", 0.0), ("extra", np.array([math.nan])),
                        ("rest", good["rest"][:-1]), ("joint", 99), ("yaw", math.nan),
                        ("thrust_margin", -1.0), ("hover_sample", nan_hover),
                        ("hover_sample", good["hover_sample"][:-1]),
                        ("thrusts", np.empty((len(times_a), N))), ("hover_thrusts", np.empty(N + 1)),
                        ("grid", np.empty(3))):
        with pytest.raises(ValueError, match=name.split("_")[0]):
            _core.wholebody_verify(**dict(good, **{name: value}))


def test_recovery_batch_matches_the_python_batch_and_tiered_check(model):
    """``_core.recovery_batch`` against ``primitives.solve`` + ``TieredLimits.check`` (the
    Python batch path): the same coefficients, costs and statuses, bit for bit, on hit states
    from low (the floor binding, the near-floor second chance deciding) to high."""
    from aerialswing import primitives as prim
    plan_swing(model, (0, 0, 1.5), (1.5, 0.5, 1.4), start_yaw=None,
               limits=PlannerLimits(floor_height=0.3), candidates=500, threads=1)
    setups = [s for s in selection._SETUP_CACHE.values() if s.get("failure") is None]
    tiered = next(s["recovery_limits"] for s in setups if s["recovery_limits"].near_floor is not None)
    rng = np.random.default_rng(11)
    gravity = np.array([0.0, 0.0, -9.81])
    second_chances = 0
    for k in range(200):
        start = np.array([rng.uniform(-1, 1, 3) + [0, 0, rng.uniform(0.8, 2.0)],
                          rng.uniform(-2, 2, 3), rng.uniform(-3, 3, 3)])
        target = np.array([math.nan, math.nan, rng.uniform(0.9, 1.8)]) if k % 2 else \
            np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.9, 1.8)])
        durations = selection.RECOVERY_DURATIONS[rng.integers(0, 16):]
        if k % 7 == 0:
            durations = durations[:1]
        batch = prim.solve(start[0], start[1], start[2], durations, target, np.zeros(3),
                           np.zeros(3), gravity=tuple(gravity), threads=1)
        want = tiered.check(batch, 1)
        first = np.asarray(batch.check(tiered.main, threads=1)[0])
        second_chances += int(np.count_nonzero((first == tiered.halfspace) & (want != first)))
        n = len(durations)
        rec, cost, status = np.empty((3, n, 3)), np.empty(n), np.empty(n, dtype=np.int8)
        _core.recovery_batch(start, target, durations, gravity, *tiered.core_limits(),
                             tiered.halfspace, rec[0], rec[1], rec[2], cost, status)
        assert np.array_equal(status, want)
        for got, name in zip(rec, ("alpha", "beta", "gamma")):
            assert np.array_equal(got, getattr(batch, name))
        assert np.array_equal(cost, batch.cost)
    assert second_chances >= 5, second_chances


def test_recovery_batch_rejects_bad_arguments(model):
    plan_swing(model, (0, 0, 1.5), (1.5, 0.5, 1.4), start_yaw=None, candidates=500, threads=1)
    tiered = next(s["recovery_limits"] for s in selection._SETUP_CACHE.values()
                  if s.get("failure") is None)
    main, near = tiered.core_limits()
    n = 5
    good = dict(start=np.array([[0.0, 0.0, 1.4], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
                target=np.array([math.nan, math.nan, 1.5]), durations=np.linspace(1.0, 3.0, n),
                gravity=np.array([0.0, 0.0, -9.81]), main=main, near_floor=near,
                halfspace_code=tiered.halfspace, alpha=np.empty((n, 3)), beta=np.empty((n, 3)),
                gamma=np.empty((n, 3)), cost=np.empty(n), status=np.empty(n, dtype=np.int8))
    _core.recovery_batch(**good)
    assert good["status"].dtype == np.int8
    for name, value in (("start", np.zeros((2, 3))), ("target", np.zeros(2)),
                        ("durations", np.zeros(0)), ("gravity", np.zeros(4)),
                        ("alpha", np.empty((n - 1, 3))), ("cost", np.empty(n + 1)),
                        ("status", np.empty(n - 1, dtype=np.int8))):
        with pytest.raises(ValueError, match=name):
            _core.recovery_batch(**dict(good, **{name: value}))
