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

    # a hundredth of the servo's torque: the racket accelerates at ≈ 3 rad/s² instead of 144
    slow_plan = plan_swing(robot_model, (0.0, 0.0, 1.5), BALL, seed=0, start_yaw=None, swing_torque_fraction=0.01)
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


def test_the_logged_cog_velocity_is_the_rate_of_the_logged_cog(swing):
    """MuJoCo's subtree velocity, as logged, against the central difference of the logged CoG
    positions (first principles: v = dp/dt; at 100-500 Hz the difference's error is ~a·dt, well
    under 5 cm/s for this swing's accelerations). It read 0 on every step before the
    simulation asked MuJoCo for it (``mj_subtreeVel``)."""
    log = swing.result.log
    t, p, v = log["time"], log["cog"], log["cog_velocity"]
    fd = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
    assert np.linalg.norm(v[1:-1], axis=1).max() > 1.0            # the robot flies: v is not 0
    assert np.abs(v[1:-1] - fd).max() < 0.05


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
    mg = swing.sim.model.body_subtreemass[swing.sim.base_body] * 9.80665
    assert np.all(np.abs(total - mg) < 0.05 * mg)


def test_metrics_are_complete(swing):
    required = ["hit", "contact_offset_m", "racket_speed_mps", "ball_speed_mps", "ball_direction_error_deg",
                "crashed", "recovered", "recovery_time_s", "max_tilt_deg", "max_yaw_error_deg",
                "rotor_saturation_s", "tracking_rms_m", "planning_ms", "sim_realtime_factor",
                "time_to_hit_s", "excursion_m", "racket_joint_speed_radps", "max_yaw_excursion_deg",
                "final_yaw_error_deg"]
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
    and the robot still recovers (recovery is measured from the planned hit time).
    ``simulate_swing`` refuses such a mismatch (issue 14); the lower-level ``Simulation`` flies
    any reference, which is what this test needs."""
    from aerialswing.planning import plan_swing
    from aerialswing.sim.build import SimConfig, build
    from aerialswing.sim.runner import RunConfig, Simulation

    plan = plan_swing(robot_model, (0.0, 0.0, 1.5), BALL, seed=0, start_yaw=None)
    moved = (BALL[0], BALL[1], BALL[2] + 0.4)
    with pytest.raises(ValueError, match="plan: made for the ball at"):
        simulate_swing(moved, seed=0, robot_model=robot_model, plan=plan)
    sim = build(robot_model, SimConfig(ball_position=moved, start_cog_position=(0.0, 0.0, 1.5),
                                       start_yaw=float(plan.yaw), start_q=tuple(plan.joint_angles)))
    final = plan.sample(plan.duration + 10.0)
    result = Simulation(sim, robot_model, plan, config=RunConfig(seed=0),
                        ball_direction=plan.hit_direction,
                        recovery_point=np.asarray(final.cog_position), hit_time=plan.hit_time).run()
    m = result.metrics
    assert not m["hit"]
    assert m["racket_speed_mps"] is None or m["contact_offset_m"] is None or m["contact_offset_m"] > 0.05
    assert not m["crashed"]
    assert m["recovered"]
    # the ball never moved (no contact at all): it still hangs at its place
    assert np.allclose(result.log["ball"][-1], moved, atol=1e-6)


def test_flying_into_the_floor_is_a_crash(robot_model):
    from aerialswing.control import HoverReference
    from aerialswing.control.supervisor import SupervisorSettings
    from aerialswing.sim.build import SimConfig, build
    from aerialswing.sim.runner import RunConfig, Simulation

    sim = build(robot_model, SimConfig(start_cog_position=(0.0, 0.0, 0.8)))
    ref = HoverReference(robot_model, (0.0, 0.0, -0.5), 0.0, [math.pi / 2] * 3 + [0.0])
    # the crash detector, so without the supervisor (it would abort this flight to a hover)
    off = SupervisorSettings(enabled=False)
    r = Simulation(sim, robot_model, ref, config=RunConfig(duration=3.0, supervisor=off)).run()
    assert r.metrics["crashed"]
    assert r.log["min_height"][-1] < 0.05 + 0.01
    saved = Simulation(sim, robot_model, ref, config=RunConfig(duration=3.0)).run().metrics
    assert saved["aborted"] and saved["abort_reason"] == "tracking_error" and not saved["crashed"]


def test_the_planned_yaw_takes_the_rackets_reaction(swing, robot_model):
    """The racket's servo-limited stroke (≈ 144 rad/s²) puts ≈ 12 N·m of reaction on the body, 30
    times the rotors' yaw authority: with the planned yaw (the body turning against the racket) the
    yaw follows its reference before the contact; the same plan flown with the yaw held at the
    start (its ``yaw_plan`` dropped, the counterfactual of the paper's fixed yaw) is thrown off."""
    import dataclasses
    import math as m

    from aerialswing.sim.runner import RunConfig

    held_plan = dataclasses.replace(swing.plan, yaw_plan=None, final_yaw=m.nan)
    held = simulate_swing(BALL, seed=0, robot_model=robot_model, plan=held_plan,
                          run_config=RunConfig(seed=0))
    without_ff = simulate_swing(BALL, seed=0, robot_model=robot_model, plan=swing.plan,
                                run_config=RunConfig(seed=0, use_feedforward=False))

    def max_yaw_error_before(run, until):
        log = run.result.log
        before = log["time"] < until
        assert before.sum() > 50
        return float(np.max(log["yaw_error"][before]))

    until = swing.metrics["contact_time_s"]
    planned = max_yaw_error_before(swing, until)
    assert planned < 3.0                                  # degrees, through the stroke
    assert max_yaw_error_before(without_ff, until) < 3.0  # the yaw takes it, not the feed-forward
    assert max_yaw_error_before(held, until) > 3.0 * planned


def test_a_swing_with_the_yaw_moving_hits_and_ends_where_planned(swing):
    """Issue 12's swing, flown: the body turns against the racket during the stroke (the yaw moves
    by degrees within a tenth of a second), the racket joint is near its servo's 8 rad/s at the
    contact, the ball's kick is braked, and the flight stays compact."""
    m, log, plan = swing.metrics, swing.result.log, swing.plan
    assert m["hit"] and not m["crashed"] and m["recovered"]
    t, yaw = log["time"], np.unwrap(log["rpy"][:, 2])
    stroke = (t > plan.hit_time - 0.15) & (t < plan.hit_time)
    planned = plan.sample_many(t[stroke])["yaw"]
    assert np.ptp(planned) > math.radians(2.0)
    assert np.ptp(yaw[stroke]) == pytest.approx(np.ptp(planned), rel=0.3)
    assert m["racket_joint_speed_radps"] > 6.0
    assert m["time_to_hit_s"] == pytest.approx(m["contact_time_s"])
    # the metrics by their definitions, from the log: the yaw's largest deviation from the start,
    # and the last yaw against the plan's final hover yaw
    deviation = np.degrees(np.abs((log["rpy"][:, 2] - plan.yaw + np.pi) % (2 * np.pi) - np.pi)).max()
    assert m["max_yaw_excursion_deg"] == pytest.approx(deviation)
    assert m["final_yaw_error_deg"] < 5.0
    assert m["excursion_m"] < 1.6
    assert m["max_yaw_excursion_deg"] < 60.0
