"""Closed loop end to end: plan -> fly -> hit -> recover, at fixed seeds."""

import math

import numpy as np
import pytest

from aerialswing.sim.scenario import aggregate, sample_envelope, simulate_swing

BALL = (1.8, 0.6, 1.6)


@pytest.fixture(scope="module")
def swing(robot_model):
    return simulate_swing(BALL, seed=0, robot_model=robot_model)


def test_swing_hits_the_ball_with_the_sweet_spot(swing):
    m, plan = swing.metrics, swing.plan
    assert m["hit"]
    assert m["contact_offset_m"] < 0.05                       # within 5 cm of the sweet spot
    assert abs(m["contact_time_s"] - plan.hit_time) < 0.05    # on time (the ball's 3.35 cm radius early)
    # the racket arrives with the planned speed (closed loop, noisy estimate)
    planned = np.linalg.norm(plan.sweet_spot_at_hit[1])
    assert abs(m["racket_speed_mps"] - planned) < 0.2 * planned
    assert not m["crashed"]


def test_ball_exit_obeys_momentum_sense(swing):
    """Ball at rest, struck by a racket of effective mass M >> m_ball / e: along the face normal the
    ball leaves between v_racket and (1 + e) v_racket (Newton's impact law); with e ~ 0.75."""
    m = swing.metrics
    n = np.asarray(swing.plan.sweet_spot_at_hit[2])
    v_r = float(np.asarray(m["racket_velocity"]) @ n)
    v_b = float(np.asarray(m["ball_launch_velocity"]) @ n)
    assert v_r > 0.5
    assert 1.0 * v_r < v_b < 1.8 * v_r, (v_r, v_b)
    assert m["ball_launch_direction_error_deg"] < 15.0
    assert 0.002 <= m["contact_duration_s"] <= 0.010


def test_faster_racket_sends_the_ball_faster(swing, robot_model):
    from aerialswing.planning import plan_swing

    slow_plan = plan_swing(robot_model, (0.0, 0.0, 1.5), BALL, seed=0, start_yaw=None, swing_torque_fraction=0.15)
    assert slow_plan.status == "ok"
    slow = simulate_swing(BALL, seed=0, robot_model=robot_model, plan=slow_plan).metrics
    fast = swing.metrics
    assert slow["hit"] and fast["hit"]
    assert fast["racket_speed_mps"] > 1.2 * slow["racket_speed_mps"]
    assert fast["ball_launch_speed_mps"] > slow["ball_launch_speed_mps"]
    # and in proportion: the ratio of ball speeds follows the ratio of racket speeds (+-25 %)
    ratio_r = fast["racket_speed_mps"] / slow["racket_speed_mps"]
    ratio_b = fast["ball_launch_speed_mps"] / slow["ball_launch_speed_mps"]
    assert abs(ratio_b / ratio_r - 1.0) < 0.25


def test_recovery_ends_at_hover(swing):
    m, log, plan = swing.metrics, swing.result.log, swing.plan
    assert m["recovered"]
    assert m["recovery_time_s"] is not None and m["recovery_time_s"] < (plan.duration - plan.hit_time) + 2.0
    end = np.asarray(plan.sample(plan.duration + 10).cog_position)
    last = log["time"] > log["time"][-1] - 0.5
    assert np.linalg.norm(log["cog"][last] - end, axis=1).max() < 0.1
    assert np.linalg.norm(log["cog_velocity"][last], axis=1).max() < 0.1
    assert log["tilt"][last].max() < 5.0
    # hovering thrusts at the end: they hold the weight (sum ~ m g) within 5 %
    total = log["thrust"][last].sum(axis=1)
    mg = swing.sim.model.body_subtreemass[swing.sim.base_body] * 9.81
    assert np.all(np.abs(total - mg) < 0.05 * mg)


def test_metrics_are_complete(swing):
    required = ["hit", "contact_offset_m", "racket_speed_mps", "ball_speed_mps", "ball_direction_error_deg",
                "crashed", "recovered", "recovery_time_s", "max_tilt_deg", "max_yaw_error_deg",
                "rotor_saturation_s", "tracking_rms_m", "planning_ms", "sim_realtime_factor"]
    for key in required:
        assert key in swing.metrics, key
    assert swing.metrics["planning_ms"] > 0
    assert swing.metrics["sim_realtime_factor"] > 1.0


def test_short_sweep_hits_every_ball(robot_model):
    balls = sample_envelope(3, seed=11)
    rows = []
    for i, ball in enumerate(balls):
        r = simulate_swing(ball, seed=100 + i, robot_model=robot_model)
        rows.append(dict(r.metrics, status="ok"))
    agg = aggregate(rows)
    assert agg["hit_rate"] == 1.0
    assert agg["crash_rate"] == 0.0
    assert agg["recovery_rate"] == 1.0
    # the envelope of issue 5
    d = np.linalg.norm(balls[:, :2], axis=1)
    assert np.all((d >= 1.0) & (d <= 3.0)) and np.all((balls[:, 2] >= 0.8) & (balls[:, 2] <= 2.5))


def test_a_ball_that_is_not_where_the_plan_goes_is_a_miss(robot_model):
    """Plan for one ball, put the ball 0.4 m higher: the racket passes below it, `hit` is False,
    and the robot still recovers (recovery is measured from the planned hit time)."""
    from aerialswing.planning import plan_swing

    plan = plan_swing(robot_model, (0.0, 0.0, 1.5), BALL, seed=0, start_yaw=None)
    moved = (BALL[0], BALL[1], BALL[2] + 0.4)
    r = simulate_swing(moved, seed=0, robot_model=robot_model, plan=plan)
    m = r.metrics
    assert not m["hit"]
    assert m["racket_speed_mps"] is None or m["contact_offset_m"] is None or m["contact_offset_m"] > 0.05
    assert not m["crashed"]
    assert m["recovered"]
    # the ball never moved (no contact at all): it still hangs at its place
    assert np.allclose(r.result.log["ball"][-1], moved, atol=1e-6)


def test_flying_into_the_floor_is_a_crash(robot_model):
    from aerialswing.control import HoverReference
    from aerialswing.sim.build import SimConfig, build
    from aerialswing.sim.runner import RunConfig, Simulation

    sim = build(robot_model, SimConfig(start_cog_position=(0.0, 0.0, 0.8)))
    ref = HoverReference(robot_model, (0.0, 0.0, -0.5), 0.0, [math.pi / 2] * 3 + [0.0])
    r = Simulation(sim, robot_model, ref, config=RunConfig(duration=3.0)).run()
    assert r.metrics["crashed"]
    assert r.log["min_height"][-1] < 0.05 + 0.01


def test_reaction_torque_feedforward_reduces_the_yaw_error(swing, robot_model):
    """The racket swing's reaction torque (from the whole-body inverse dynamics, carried by the
    plan's feed-forward thrusts) is what the drag-limited yaw axis cannot afford to learn by
    feedback: without it the yaw error during the swing is clearly larger."""
    from aerialswing.sim.runner import RunConfig

    without = simulate_swing(BALL, seed=0, robot_model=robot_model, plan=swing.plan,
                             run_config=RunConfig(seed=0, use_feedforward=False))

    def max_yaw_error_before_contact(run):
        # The swing's reaction acts before the contact; after it the ball's kick (0.057 kg at
        # ~8 m/s, ~0.9 m from the CoG) saturates the drag-limited yaw axis with or without the
        # feed-forward, so the whole-run maximum says nothing about the feed-forward.
        log = run.result.log
        contact = run.metrics["contact_time_s"]
        assert contact is not None
        before = log["time"] < contact
        assert before.sum() > 50
        return float(np.max(log["yaw_error"][before]))

    with_ff, without_ff = max_yaw_error_before_contact(swing), max_yaw_error_before_contact(without)
    assert with_ff < 0.85 * without_ff, (with_ff, without_ff)
