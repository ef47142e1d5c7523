"""The replanning loop (control.replanner) and the thrown-ball closed loop (sim.throw).

First principles: a switch starts the new plan at the old one's reference state (the position to
the acceleration, the yaw and its rate, the racket's angle and rate are equal at the switch); a
plan takes effect one latency after the estimate it was made from; a kept plan is one whose aim
the newest prediction still confirms; nothing is planned once the swing is committed or the ball
has fallen; and a real throw, flown in MuJoCo and seen only through the tracker, is hit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerialswing.control import HoverReference
from aerialswing.control.replanner import Replanner, ReplanSettings, hover_state
from aerialswing.control.switching import SwitchingReference
from aerialswing.perception import BallEstimator, MocapBallTracker, TrackerConfig
from aerialswing.planning import Planner
from aerialswing.robot import load_hydrus
from aerialswing.sim.ball import fly_ball
from aerialswing import sim
from aerialswing.sim.throw import default_planner_settings
from aerialswing.sim.throw_command import DEMO_THROW
from aerialswing.sim.throws import sample_throws

START = np.array([0.0, 0.0, 1.5])


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


@pytest.fixture(scope="module")
def demo_throw():
    count, seed, index = DEMO_THROW
    return sample_throws(count, seed)[index]


@pytest.fixture(scope="module")
def flown(demo_throw, model):
    t = demo_throw
    # the public name (issue 13: ``aerialswing.sim.simulate_throw``)
    return sim.simulate_throw(t.launch_position, t.launch_velocity, seed=0, drag_coefficient=t.drag_coefficient,
                              aim_time=t.flight_time, robot_model=model)


def test_a_thrown_ball_is_hit_and_the_robot_recovers(flown, demo_throw):
    m = flown.metrics
    assert m["hit"] and not m["crashed"] and m["recovered"]
    assert flown.contact is not None and flown.contact.racket_head
    # the ball met the racket after its launch and before it would have fallen to the floor
    assert demo_throw.launch_time < flown.contact.time < demo_throw.launch_time + 2.5
    assert m["time_to_hit_s"] == pytest.approx(flown.contact.time - demo_throw.launch_time)
    # the robot knew nothing before the launch: its first plan came after it, at least one latency on
    assert m["first_plan_s"] >= ReplanSettings().latency - 1e-9
    assert m["replans"] >= 10 and m["plan_switches"] >= 1


def test_switches_are_continuous(flown):
    """At every switch the new plan starts at the reference state of the plan it replaces."""
    taken = flown.record.taken
    assert taken
    previous_start, previous = None, None
    for at, plan, _ in taken:
        new = plan.sample(0.0)
        if previous is None:       # the first plan starts from the hover the robot is in
            assert np.allclose(new.cog_position, START, atol=1e-12)
            assert np.allclose(new.cog_velocity, 0.0, atol=1e-12)
        else:
            old = previous.sample(at - previous_start)
            for field in ("cog_position", "cog_velocity", "cog_acceleration", "q", "q_dot"):
                assert np.allclose(getattr(new, field), getattr(old, field), atol=1e-9), field
            assert math.isclose(new.yaw, old.yaw, abs_tol=1e-9)
            assert math.isclose(new.yaw_rate, old.yaw_rate, abs_tol=1e-9)
        previous_start, previous = at, plan


def test_plans_take_effect_one_latency_after_their_estimate(flown):
    """A plan made at tick t from the estimate of the newest observation (stamped up to the
    tracker's latency and a frame before t) takes effect at t + latency, on the 20-ms grid of
    replans that starts with the first one."""
    settings, tracker = ReplanSettings(), TrackerConfig()
    taken = flown.record.taken
    for at, plan, prediction in taken:
        behind = at - settings.latency - prediction.stamp      # tick time minus the estimate's stamp
        assert tracker.latency_s - 1e-9 <= behind <= tracker.latency_s + 3.0 / tracker.rate_hz + 0.002
        ticks = (at - taken[0][0]) / settings.period
        assert abs(ticks - round(ticks)) < 0.11                   # the 2-ms control tick's rounding


def _loop(model, settings=None, tolerance=0.03):
    planner = Planner(model, default_planner_settings(START, candidates=1000))
    reference = SwitchingReference(HoverReference(model, START, 0.0, model.default_q), dt=0.002)
    replan = settings or ReplanSettings(keep_tolerance=tolerance)
    return Replanner(planner, BallEstimator(), reference, hover_state(model, START), replan)


def _feed(replanner, throw, until, noise=0.0):
    """The MuJoCo-flown ball through a tracker (``noise``) into ``replanner`` on the 500-Hz clock."""
    flight = fly_ball(throw.launch_position, throw.launch_velocity, until, drag_coefficient=throw.drag_coefficient,
                      launch_time=throw.launch_time)
    tracker = MocapBallTracker(TrackerConfig(noise_m=noise, drop_probability=0.0), start_time=throw.launch_time)
    for k in range(0, len(flight.times), 4):
        t = float(flight.times[k])
        replanner.observe(tracker.update(t, flight.positions[k]))
        replanner.tick(t)
        if replanner.stopped:
            break


def test_a_plan_that_still_hits_is_kept_and_a_moved_ball_replaces_it(model, demo_throw):
    """With exact observations the prediction hardly moves once the drag is learnt: feasible
    replans are mostly kept (the plan in effect still aims at the ball); with a zero tolerance
    every feasible replan replaces the plan in effect."""
    keeping = _loop(model, tolerance=0.03)
    _feed(keeping, demo_throw, 1.1)
    chasing = _loop(model, tolerance=0.0)
    _feed(chasing, demo_throw, 1.1)
    assert keeping.record.taken and chasing.record.taken
    assert chasing.record.kept == 0
    assert keeping.record.kept > 0
    assert len(keeping.record.taken) < len(chasing.record.taken)
    # a kept plan was confirmed: its aim is within the tolerance of the prediction that kept it
    at, plan, _ = keeping.record.taken[-1]
    prediction = keeping.estimator.predict(2.0)
    t_hit = at + plan.hit_time
    if prediction.times[0] <= t_hit <= prediction.horizon:
        assert np.linalg.norm(prediction.at(t_hit)[0] - plan.ball_position) < 0.1


def test_nothing_is_planned_once_the_swing_is_committed(model, demo_throw):
    replanner = _loop(model)
    _feed(replanner, demo_throw, 1.6)
    assert replanner.record.taken
    at, plan, _ = replanner.record.taken[-1]
    committed = at + plan.hit_time - replanner.settings.commit_time
    # the reference state at a time past the commitment is not offered to the planner
    assert replanner._state_at(committed + 0.01) is None
    n = len(replanner.record.times_ms)
    replanner.tick(committed + 0.05)
    assert len(replanner.record.times_ms) == n


def test_the_loop_stops_when_the_ball_has_fallen(model):
    """A ball that falls past the lowest hittable height stops the loop (no planning on the floor)."""
    from aerialswing.sim.throws import Throw

    drop = Throw(np.array([3.0, 3.0, 1.0]), np.array([0.0, 0.0, 0.5]), np.full(3, np.nan), 0.5, 0.55, 0.5)
    replanner = _loop(model)
    _feed(replanner, drop, 1.0)
    assert replanner.stopped


@pytest.mark.parametrize("name, value", [("period", 0.0), ("latency", -0.01), ("horizon", float("nan")),
                                         ("commit_time", "x"), ("keep_tolerance", -1.0), ("period", True)])
def test_bad_settings_name_the_setting(name, value):
    with pytest.raises(ValueError, match=name):
        ReplanSettings(**{name: value})


@pytest.mark.parametrize("name, largest, refused, match", [
    ("period", 1.0, 1e308, r"period: must be in \[0, 1\] s"),
    ("latency", 1.0, 1e308, r"latency: must be in \[0, 1\] s"),
    ("horizon", 60.0, 1e308, r"horizon: must be in \[0, 60\] s"),
    ("commit_time", 60.0, 10**30, r"commit_time: must be in \[0, 60\] s"),
    ("keep_tolerance", 10.0, 1e308, r"keep_tolerance: must be in \[0, 10\] m"),
    ("seed", 10**30, -1, r"seed must be an integer >= 0"),
])
def test_absurd_settings_are_refused_where_they_are_given(name, largest, refused, match):
    """horizon 1e308 reached the estimator as "horizon, step: at most 10000 grid steps", a
    latency of 1e308 s made every plan take effect never, seed -1 failed in the planner."""
    assert getattr(ReplanSettings(**{name: largest}), name) == largest
    with pytest.raises(ValueError, match=rf"^{match}.* got "):
        ReplanSettings(**{name: refused})


def test_the_throw_video_overlay_follows_the_run(flown, demo_throw):
    """Before the launch the robot hovers; between the launch and the first plan it waits with
    the ball in flight; from the hit on the racket speed is shown."""
    from aerialswing.sim.throw_command import throw_overlay

    first = flown.record.taken[0][0]
    hit = flown.contact.time
    times = [0.1, 0.5 * (demo_throw.launch_time + first), hit + 0.05]
    before, waiting, after = (text for text, _ in throw_overlay(flown, times))
    assert "phase: hover" in before and "plans taken: 0" in before
    assert "the ball in flight" in waiting
    assert "racket speed at the hit" in after and "plans taken: 0" not in after
