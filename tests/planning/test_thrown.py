"""Hits on a thrown ball (``planning/thrown.py``): the plan's sweet spot is where the ball's
prediction puts the ball at the plan's hit time (checked by the model's forward kinematics), the
hit direction defaults to back where the ball came from, the hit time stays inside the window
(the prediction's horizon, ``max_time_to_hit``, a good-enough prediction), replanning from a
moving state on the prediction is continuous, and no hittable slot is an infeasible plan."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from aerialswing.perception.prediction import BallPrediction
from aerialswing.planning import (Arena, Planner, PlannerSettings, PlannerState,
                                  SamplingSettings)
from aerialswing.planning.thrown import hit_window
from aerialswing.robot import load_hydrus

G = np.array([0.0, 0.0, -9.80665])
HIT, T_HIT = np.array([1.5, 0.5, 1.4]), 2.0
ARENA = Arena((-3.0, -3.0, 0.0), (9.0, 4.0, 8.0))


def ballistic(vx=-2.5, vy=0.0, horizon=2.6, sigma0=0.005, growth=0.01, stamp=0.0):
    """A drag-free ball through HIT at T_HIT (closed form), its σ growing linearly."""
    v0 = np.array([vx, vy, 0.5 * -G[2] * T_HIT])
    p0 = HIT - v0 * T_HIT - 0.5 * G * T_HIT ** 2
    t = stamp + np.linspace(0.0, horizon, 261)
    dt = (t - stamp)[:, None]
    s = (sigma0 + growth * (t - stamp)) ** 2
    cov = s[:, None, None] * np.eye(3)
    return BallPrediction(stamp, t, p0 + v0 * dt + 0.5 * G * dt * dt, v0 + G * dt, cov, cov)


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


def planner(model, **kw):
    sampling = kw.pop("sampling", SamplingSettings(candidates=3000, seed=1, threads=1))
    return Planner(model, PlannerSettings(arena=ARENA, sampling=sampling, **kw))


def base_pose(model, plan, t):
    s = plan.sample(t)
    return s.cog_position - s.attitude @ model.cog(s.q), s.attitude, s


@pytest.fixture(scope="module")
def thrown(model):
    p = planner(model)
    prediction = ballistic()
    state = PlannerState((0.0, 0.0, 1.5), yaw=0.0)
    return p, prediction, state, p.plan(state, prediction)


def test_the_sweet_spot_is_at_the_predicted_ball_at_the_hit(model, thrown):
    _, prediction, state, plan = thrown
    assert plan.feasible, plan.message
    ball = prediction.at(state.time + plan.hit_time)[0]
    p_base, R, s = base_pose(model, plan, plan.hit_time)
    spot, _, normal = model.sweet_spot((p_base, R), s.q)
    assert np.linalg.norm(spot - ball) < 1e-6          # the fixed-ball check's tolerance
    assert np.allclose(plan.ball_position, ball, atol=1e-12)
    assert normal @ np.array(plan.hit_direction) >= math.cos(math.radians(10.0)) - 1e-12
    # the hit time is one of the window's slots, which lie inside the prediction's horizon
    assert plan.hit_time in plan.details["hit_window"]
    assert state.time + max(plan.details["hit_window"]) <= prediction.horizon + 1e-12


def test_the_hit_direction_is_back_where_the_ball_came_from(model):
    prediction = ballistic(vx=-2.5, vy=0.8)
    plan = planner(model).plan(PlannerState((0.0, 0.0, 1.5), yaw=None), prediction)
    v = prediction.at(plan.hit_time)[1]          # horizontal velocity: constant (no drag)
    want = -np.array([v[0], v[1], 0.0]) / math.hypot(v[0], v[1])
    assert np.allclose(plan.hit_direction, want, atol=1e-12)


def test_the_window_ends_at_max_time_to_hit_and_at_the_horizon(model):
    p = planner(model, max_time_to_hit=1.8)
    plan = p.plan(PlannerState((0.0, 0.0, 1.5), yaw=0.0), ballistic())
    assert max(plan.details.get("hit_window", [0.0])) <= 1.8 + 1e-12
    assert plan.hit_time <= 1.8 + 1e-12
    short = planner(model).plan(PlannerState((0.0, 0.0, 1.5), yaw=0.0), ballistic(horizon=0.5))
    assert short.status == "ball_window" and not short.feasible
    # the window is cut at the prediction's end (0.5 s), where this ball is still out of reach
    assert "0.500] s" in short.message
    far = planner(model).plan(PlannerState((0.0, 0.0, 1.5), yaw=0.0, time=0.6), ballistic(horizon=0.5))
    assert far.status == "ball_window" and "prediction ends" in far.message


def test_a_poor_prediction_is_not_hit(model):
    """σ above half the head radius everywhere: no slot; a σ that grows past it late: only the
    early slots (σ at each slot checked against the rule)."""
    plan = planner(model).plan(PlannerState((0.0, 0.0, 1.5), yaw=0.0),
                               ballistic(sigma0=0.2, growth=0.0))
    assert plan.status == "ball_window" and "σ" in plan.message
    settings = PlannerSettings(sampling=SamplingSettings(duration=(0.6, 2.0)))
    prediction = ballistic(sigma0=0.01, growth=0.03)
    window = hit_window(settings, PlannerState((0.0, 0.0, 1.5)), prediction, 0.135)
    sigma = 0.01 + 0.03 * window.times
    assert np.allclose(window.sigmas, sigma, rtol=1e-9)
    last = (0.5 * 0.135 - 0.01) / 0.03          # σ reaches half the head radius at 1.917 s
    assert window.sigmas.max() <= 0.5 * 0.135 and window.times.max() <= last
    assert window.times.max() + 0.02 > last
    assert np.allclose(np.diff(window.times), 0.02)


def test_replanning_on_the_prediction_is_continuous(model, thrown):
    p, prediction, _, plan = thrown
    start = 0.0
    for _ in range(3):
        t = 0.1
        reference = plan.sample(t)
        state = PlannerState.from_plan(plan, t, start_time=start)
        new = p.plan(state, prediction)
        assert new.feasible, new.message
        s = new.sample(0.0)
        assert np.allclose(s.cog_position, reference.cog_position, rtol=0, atol=1e-12)
        assert np.allclose(s.cog_velocity, reference.cog_velocity, rtol=0, atol=1e-12)
        assert np.allclose(s.cog_acceleration, reference.cog_acceleration, rtol=0, atol=1e-12)
        assert abs(s.yaw - reference.yaw) < 1e-12 and abs(s.yaw_rate - reference.yaw_rate) < 1e-9
        assert abs(s.q_dot[-1] - reference.q_dot[-1]) < 1e-12
        ball = prediction.at(state.time + new.hit_time)[0]
        assert np.linalg.norm(np.array(new.sweet_spot_at_hit[0]) - ball) < 1e-6
        plan, start = new, state.time


def test_same_seed_same_plan_on_any_thread_count(model):
    prediction = ballistic()
    state = PlannerState((0.0, 0.0, 1.5), yaw=0.0)
    plans = [planner(model, sampling=SamplingSettings(candidates=3000, seed=4, threads=k)).plan(
        state, prediction) for k in (1, 2)]
    a, b = (x.to_dict() for x in plans)
    for d in (a, b):
        d.pop("planning_time")
        d["details"].pop("timing")
    assert a == b


def test_the_slots_travel_test_is_out_of_reach_for_each_slot(model):
    """``_ReachBound.within_travel`` (all slots at once) decides as ``reach.out_of_reach`` does
    for one hit time, on balls around the reach's edge."""
    from types import SimpleNamespace

    from aerialswing.planning.reach import out_of_reach
    from aerialswing.planning.selection import racket_joint_index
    from aerialswing.planning.thrown import _ReachBound

    settings = PlannerSettings(arena=Arena((-20.0, -20.0, 0.0), (20.0, 20.0, 20.0)))
    joint = racket_joint_index(model)
    q = np.array(model.params["model"]["default_q"], dtype=float)
    geometry = Planner(model, settings).store.geometry(q, joint)
    state = PlannerState((0.2, -0.1, 1.5), velocity=(0.5, 0.0, 0.0))
    bound = _ReachBound(model, geometry, joint, state, settings)
    rng = np.random.default_rng(5)
    times = rng.uniform(0.05, 2.0, 400)
    reach = np.array(settings.limits.velocity_max) * times[:, None] + bound.radius
    balls = np.asarray(state.position) + reach * rng.uniform(-1.15, 1.15, (400, 3))
    got = bound.within_travel(times, balls)
    want = [out_of_reach(lambda: geometry, model, joint, state.position, b, settings.limits,
                         SimpleNamespace(duration=(t, t))) is None
            for t, b in zip(times.tolist(), balls)]
    assert got.tolist() == want and 0 < got.sum() < len(got)


def _prediction_args(**change):
    good = ballistic()
    args = dict(stamp=good.stamp, times=good.times, positions=good.positions,
                velocities=good.velocities, position_covariances=good.position_covariances,
                velocity_covariances=good.velocity_covariances)
    args.update(change)
    return args


@pytest.mark.parametrize("change, match", [
    (dict(times=[str(x) for x in np.linspace(0, 1, 261)]), r"^times must be a real number or array, got a string"),
    (dict(stamp="0"), r"^stamp must be numeric, got a string '0'"),
    (dict(stamp=None), r"^stamp must be a real number, got None"),
    (dict(stamp=False), r"^stamp must be a real number or array, got a boolean"),
    (dict(positions=ballistic().positions + 0j), r"^positions must be a real number or array, got complex"),
    (dict(position_covariances=-ballistic().position_covariances),
     r"^position_covariances\[0, 0, 0\]: a variance must be >= 0, got -2\.5e-05"),
    (dict(velocity_covariances=ballistic().velocity_covariances * np.array([1.0, -1.0, 1.0])[:, None]),
     r"^velocity_covariances\[0, 1, 1\]: a variance must be >= 0"),
])
def test_a_prediction_refuses_what_it_would_misread(change, match):
    """Strings and booleans were parsed (np.asarray), a complex position lost its imaginary part
    with a warning only, a str/None stamp raised TypeError, and a negative variance became
    σ = 0 in the hit window: a perfectly known ball."""
    with pytest.raises(ValueError, match=match):
        BallPrediction(**_prediction_args(**change))


def _with_covariance(field, k, matrix):
    covariances = ballistic().position_covariances.copy()
    covariances[k] = matrix
    return _prediction_args(**{field: covariances})


@pytest.mark.parametrize("field", ["position_covariances", "velocity_covariances"])
def test_a_prediction_refuses_a_covariance_that_is_none(field):
    """A non-symmetric matrix, one with a negative eigenvalue but no negative variance (σ along
    (1, -1, 0)/√2 would be imaginary) and a NaN covariance entry were accepted (the NaN with a
    message naming no entry); each is refused naming the field, the grid index and the value."""
    lopsided = np.diag([1e-4, 1e-4, 1e-4])
    lopsided[0, 1] = 1e-6
    with pytest.raises(ValueError, match=rf"^{field}\[5\]: a covariance must be symmetric .*"
                                         r"\[0, 1\] = 1e-06 but \[1, 0\] = 0\.0"):
        BallPrediction(**_with_covariance(field, 5, lopsided))
    indefinite = np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]])   # eigenvalues -1, 1, 3
    with pytest.raises(ValueError, match=rf"^{field}\[7\]: a covariance must be positive "
                                         r"semi-definite, got the eigenvalue -(1\.0|0\.99)\d* \(largest (3\.0|2\.99)"):
        BallPrediction(**_with_covariance(field, 7, indefinite))
    with pytest.raises(ValueError, match=rf"^{field}: must be a finite .* got {field}\[3, 0, 2\] = nan"):
        BallPrediction(**_with_covariance(field, 3, np.array([[1.0, 0, np.nan], [0, 1, 0], [np.nan, 0, 1]])))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
       st.lists(st.floats(-1.0, 1.0), min_size=9, max_size=9),
       st.integers(-12, 2))
def test_a_covariance_is_accepted_exactly_when_it_is_one(eigenvalues, mixing, exponent):
    """Q diag(λ) Qᵀ with a random rotation Q (from a QR factorisation) is a covariance exactly
    when every λ >= 0: accepted then (and the interpolated covariance between grid times is one
    too, a convex combination), refused naming the field when some λ is negative beyond the
    tolerance (1e-6 of the largest here, far above the 1e-9 relative tolerance)."""
    q, _ = np.linalg.qr(np.reshape(mixing, (3, 3)) + 3.0 * np.eye(3))
    lam = np.array(eigenvalues) * 10.0 ** exponent
    matrix = q @ np.diag(lam) @ q.T
    matrix = 0.5 * (matrix + matrix.T)            # symmetric to the last bit: only λ decides
    args = _with_covariance("position_covariances", 4, matrix)
    top = max(abs(lam).max(), 1e-300)
    if lam.min() >= 0.0:
        prediction = BallPrediction(**args)
        _, _, between = prediction.at(prediction.times[4] + 0.3 * (prediction.times[5] - prediction.times[4]))
        assert np.linalg.eigvalsh(between)[0] >= -1e-12 * top
    elif lam.min() < -1e-6 * top:
        with pytest.raises(ValueError, match=r"^position_covariances\[4"):
            BallPrediction(**args)


def test_a_prediction_keeps_its_own_read_only_copies():
    """The caller's arrays were kept as they were: changed afterwards, they broke the checked
    order of ``times`` under the planner."""
    times = ballistic().times.copy()
    prediction = BallPrediction(**_prediction_args(times=times))
    times[:] = times[::-1]
    assert np.all(np.diff(prediction.times) > 0)
    with pytest.raises(ValueError, match="read-only"):
        prediction.times[0] = 5.0
    with pytest.raises(ValueError, match=r"^t must be numeric, got a string"):
        prediction.at("0.5")
