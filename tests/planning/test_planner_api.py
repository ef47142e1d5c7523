"""The ``Planner`` object (issue 13 §3–4): ``plan_swing`` is the same plan, a plan made from the
reference state of the previous one starts exactly at that state (continuity, moving racket
included), and bad states, settings and balls are ValueErrors naming the field."""

import json
import math

import numpy as np
import pytest

from aerialswing.planning import (Planner, PlannerLimits, PlannerSettings, PlannerState,
                                  SamplingSettings, plan_swing)
from aerialswing.planning.racket_start import racket_brake
from aerialswing.planning.swing_joint import JointLimits
from aerialswing.robot import load_hydrus

START, BALL = (0.0, 0.0, 1.5), (1.5, 0.5, 1.4)
N = 2000


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


def settings(**kw):
    return PlannerSettings(sampling=SamplingSettings(candidates=N, seed=3, threads=1), **kw)


def _text(plan) -> str:
    d = plan.to_dict()
    d.pop("planning_time")
    d["details"].pop("timing", None)
    return json.dumps(d, sort_keys=True)


SCENARIOS = [
    dict(start=START, ball=BALL, yaw=None),
    dict(start=START, ball=(1.2, 0.3, 1.5), yaw=0.0),
    dict(start=START, ball=BALL, yaw=None, velocity=(0.5, 0.0, 0.0), acceleration=(0.0, 0.3, -0.2)),
    dict(start=(0.0, 0.0, 1.2), ball=(1.0, -0.6, 0.8), yaw=0.2, yaw_rate=0.4),
]


@pytest.mark.parametrize("case", SCENARIOS)
def test_plan_swing_is_the_planner_for_a_fixed_ball(model, case):
    kw = dict(start_velocity=case.get("velocity"), start_acceleration=case.get("acceleration"),
              start_yaw=case["yaw"], start_yaw_rate=case.get("yaw_rate", 0.0))
    want = plan_swing(model, case["start"], case["ball"], candidates=N, seed=3, threads=1, **kw)
    state = PlannerState(case["start"], velocity=case.get("velocity", (0, 0, 0)),
                         acceleration=case.get("acceleration", (0, 0, 0)), yaw=case["yaw"],
                         yaw_rate=case.get("yaw_rate", 0.0))
    fresh = Planner(model, settings())
    kept = Planner(model, settings())
    for other in SCENARIOS:                      # a planner that planned other things first
        kept.plan(PlannerState(other["start"], yaw=None), other["ball"])
    assert _text(fresh.plan(state, case["ball"])) == _text(want)
    assert _text(kept.plan(state, case["ball"])) == _text(want)


def _check_starts_at(plan, state, reference):
    """``plan`` starts at ``state`` (a PlannerState) and at ``reference`` (the old plan's
    sample at that moment), in every quantity of the state."""
    s = plan.sample(0.0)
    r = plan.racket_joint
    for got, want, old in ((s.cog_position, state.position, reference.cog_position),
                           (s.cog_velocity, state.velocity, reference.cog_velocity),
                           (s.cog_acceleration, state.acceleration, reference.cog_acceleration)):
        assert np.allclose(got, want, rtol=0, atol=1e-12)
        assert np.allclose(got, old, rtol=0, atol=1e-12)
    assert abs(s.yaw - reference.yaw) <= 1e-12
    assert abs(s.yaw_rate - reference.yaw_rate) <= 1e-9
    assert abs(s.yaw_acceleration - reference.yaw_acceleration) <= 1e-6
    assert abs(s.q[r] - reference.q[r]) <= 1e-12
    assert abs(s.q_dot[r] - reference.q_dot[r]) <= 1e-12
    assert abs(s.q_ddot[r] - reference.q_ddot[r]) <= 1e-9
    assert np.allclose(s.q, reference.q, rtol=0, atol=1e-12)


def test_consecutive_plans_start_at_the_reference_state(model):
    """Replanning every 20 ms along a plan (and further, mid-backswing): each new plan starts
    where the flown plan was — CoG position, velocity, acceleration, yaw with rate and
    acceleration, racket angle, rate and acceleration — and the chain goes on from the new one."""
    planner = Planner(model, settings())
    plan = planner.plan(PlannerState(START, yaw=None), BALL)
    assert plan.feasible
    moving_racket = moving_body = 0
    for step in range(6):
        t = 0.02 if step % 2 == 0 else 0.12          # inside the backswing (it lasts ≈ 0.3 s)
        reference = plan.sample(t)
        state = PlannerState.from_plan(plan, t)
        new = planner.plan(state, BALL)
        assert new.feasible, new.status
        _check_starts_at(new, state, reference)
        moving_racket += abs(state.racket_rate) > 0.1
        moving_body += float(np.linalg.norm(state.velocity)) > 1e-3 or abs(state.yaw_rate) > 1e-3
        plan = new
    assert moving_racket >= 3 and moving_body >= 3


def test_a_moving_racket_is_braked_to_rest_first(model):
    """From mid-backswing the new plan's racket brakes (rate and acceleration continuous at the
    start, at rest at the brake's end, within the racket's acceleration and jerk limits, checked
    densely), then swings through the hit angle at the hit time."""
    planner = Planner(model, settings())
    first = planner.plan(PlannerState(START, yaw=None), BALL)
    state = PlannerState.from_plan(first, 0.12)
    assert abs(state.racket_rate) > 0.5
    plan = planner.plan(state, BALL)
    brake = plan.racket.segments[0]
    assert brake.name == "brake" and brake.end > 0.0
    q, qd, qdd = brake.evaluate(np.array([0.0, brake.end]))
    assert abs(q[0] - state.joint_angles[plan.racket_joint]) < 1e-12
    assert abs(qd[0] - state.racket_rate) < 1e-12 and abs(qdd[0] - state.racket_acceleration) < 1e-9
    assert abs(qd[1]) < 1e-9 and abs(qdd[1]) < 1e-9
    t = np.linspace(0.0, brake.end, 2001)
    _, _, acc = brake.evaluate(t)
    budget = plan.details["racket_budget"]["acceleration"]
    assert np.abs(acc).max() <= budget * (1 + 1e-9)
    jerk = np.diff(acc) / np.diff(t)
    assert np.abs(jerk).max() <= budget / plan.details["racket_ramp_time"] * (1 + 1e-6)
    after = plan.racket.segments[1]
    assert abs(after.start - brake.end) < 1e-12
    hit = plan.racket.evaluate_scalar(plan.hit_time)
    assert abs(hit[0] - plan.details["hit_angle"]) < 1e-9


def test_racket_brake_closed_form():
    """The brake stops where the free-end minimum-jerk stop stops (q0 + v0τ/2 + a0τ²/12), at rest;
    a racket at rest needs none; an impossible one (too fast for the limits) gets None."""
    limits = JointLimits((-2.0, 1.0), 8.0, 20.0, 400.0)
    brake = racket_brake(-0.5, 2.0, 1.0, limits)
    tau = brake.duration
    assert brake.rest_angle == pytest.approx(-0.5 + 2.0 * tau / 2 + tau * tau / 12, abs=1e-12)
    q, qd, qdd = brake.segment.evaluate(np.array([tau]))
    assert q[0] == pytest.approx(brake.rest_angle, abs=1e-12)
    assert abs(qd[0]) < 1e-12 and abs(qdd[0]) < 1e-9
    assert racket_brake(0.3, 0.0, 0.0, limits).duration == 0.0
    assert racket_brake(0.9, 7.9, 0.0, limits) is None       # it would leave the range


@pytest.mark.parametrize("kwargs, match", [
    (dict(position=(0, 0, "x")), r"^state.position"),
    (dict(position=(0, 0, 1.5), velocity=(0, math.nan, 0)), r"^state.velocity"),
    (dict(position=(0, 0, 1.5), acceleration=(0, 0)), r"^state.acceleration"),
    (dict(position=(0, 0, 1.5), yaw="north"), r"^state.yaw"),
    (dict(position=(0, 0, 1.5), yaw=None, yaw_rate=0.3), r"^state.yaw: must be given"),
    (dict(position=(0, 0, 1.5), yaw_rate=math.inf), r"^state.yaw_rate"),
    (dict(position=(0, 0, 1.5), yaw_acceleration=True), r"^state.yaw_acceleration"),
    (dict(position=(0, 0, 1.5), racket_rate=math.nan), r"^state.racket_rate"),
    (dict(position=(0, 0, 1.5), racket_acceleration="1"), r"^state.racket_acceleration"),
    (dict(position=(0, 0, 1.5), time=math.nan), r"^state.time"),
    (dict(position=(0, 0, 1.5), joint_angles=[0.0, math.nan]), r"^state.joint_angles"),
])
def test_bad_states_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PlannerState(**kwargs)


def test_bad_planner_inputs_name_the_argument(model):
    planner = Planner(model, settings())
    state = PlannerState(START)
    with pytest.raises(ValueError, match=r"^state: expected"):
        planner.plan((0, 0, 1.5), BALL)
    for ball in ((1.0, 2.0), (1.0, math.nan, 1.0), "ball", None):
        with pytest.raises(ValueError, match=r"^ball"):
            planner.plan(state, ball)
    with pytest.raises(ValueError, match=r"^joint_angles"):
        planner.plan(PlannerState(START, joint_angles=[0.0, 0.1]), BALL)
    with pytest.raises(ValueError, match=r"^settings: expected PlannerSettings"):
        Planner(model, {"candidates": 5})
    with pytest.raises(ValueError, match=r"^model"):
        Planner("hydrus")
    for kw, match in ((dict(max_hit_slots=0), r"^max_hit_slots"),
                      (dict(hit_time_step=0.0), r"^hit_time_step"),
                      # a 15 GB window grid (MemoryError), an overflowing count (OverflowError)
                      (dict(hit_time_step=1e-9), r"^hit_time_step: must be at least 0.001 s"),
                      (dict(hit_time_step=5e-324), r"^hit_time_step: must be at least"),
                      (dict(ball_sigma_fraction=-1.0), r"^ball_sigma_fraction"),
                      (dict(limits="tight"), r"^limits: expected PlannerLimits"),
                      (dict(hit_direction=(0, 0, 0)), r"^hit_direction: zero"),
                      (dict(swing_torque_fraction=2.0), r"^swing_torque_fraction")):
        with pytest.raises(ValueError, match=match):
            PlannerSettings(**kw)


def test_a_racket_rate_too_large_to_square_names_the_field(model):
    """racket_rate = 1e160 rad/s (finite, so a valid PlannerState) raised OverflowError from
    the free yaw's start (float ** overflows); now the state refuses it, and 1e100, where it is
    made (at most 1e4 rad/s: no servo turns 1600 times a second). 1e4 is planned (and refused)."""
    for rate in (1e160, 1e100):
        with pytest.raises(ValueError, match=rf"^state\.racket_rate: must be in \[-10000, 10000\] rad/s .*, "
                                             rf"got {rate!r}".replace("+", r"\+")):
            PlannerState(START, yaw=0.0, racket_rate=rate)
    assert not Planner(model, settings()).plan(PlannerState(START, yaw=0.0, racket_rate=1e4), BALL).feasible


def test_diagnostics_must_be_a_mapping(model):
    """diagnostics=5 raised AttributeError ('int' object has no attribute 'update') once the
    candidates had been drawn and certified."""
    for plan in (lambda d: Planner(model, settings()).plan(PlannerState(START), BALL, diagnostics=d),
                 lambda d: plan_swing(model, START, BALL, candidates=200, diagnostics=d)):
        for bad in (5, [], "batch"):
            with pytest.raises(ValueError, match=r"^diagnostics: must be None or a dict, got"):
                plan(bad)


def test_settings_are_the_planners_own_copy(model):
    limits = PlannerLimits()
    planner = Planner(model, settings(limits=limits))
    limits.floor_margin = 5.0
    assert planner.settings.limits.floor_margin != 5.0
