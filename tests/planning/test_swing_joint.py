"""Racket swing-joint profile: boundary conditions, limits under dense sampling, optimality."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from aerialswing.planning.swing_joint import (JointLimits, backswing_duration, build_swing,
                                              plan_swing_joint)

LIMITS = JointLimits((-2.2, 2.2), 8.0, 6.0)


def dense(profile, extra=0.5, n=100001):
    t = np.linspace(-0.1, profile.hit_time + profile.follow_through_duration + extra, n)
    return t, *profile.trajectory.evaluate(t)


def check_profile(profile, q0, hit_angle, hit_time, direction, limits):
    assert profile.feasible, profile.reason
    t, q, qd, qdd = dense(profile)
    # boundary conditions: at rest at q0 at t = 0, hit angle exactly at the hit time, at rest at end
    q_start, qd_start, qdd_start = profile.trajectory.evaluate(np.array([0.0]))
    assert q_start[0] == pytest.approx(q0, abs=1e-12)
    assert qd_start[0] == pytest.approx(0.0, abs=1e-12)
    assert qdd_start[0] == pytest.approx(0.0, abs=1e-9)
    q_hit, qd_hit, qdd_hit = profile.trajectory.evaluate(np.array([hit_time]))
    assert q_hit[0] == pytest.approx(hit_angle, abs=1e-9)
    assert qd_hit[0] == pytest.approx(profile.hit_velocity, rel=1e-9, abs=1e-12)
    assert qdd_hit[0] == pytest.approx(0.0, abs=1e-9)
    assert direction * profile.hit_velocity > 0        # toward the ball
    end = profile.hit_time + profile.follow_through_duration
    q_end, qd_end, qdd_end = profile.trajectory.evaluate(np.array([end, end + 1.0]))
    assert np.allclose(qd_end, 0.0, atol=1e-9) and np.allclose(qdd_end, 0.0, atol=1e-9)
    assert q_end[0] == pytest.approx(q_end[1])
    # limits, dense sampling
    lo, hi = limits.angle
    assert q.min() >= lo - 1e-9 and q.max() <= hi + 1e-9
    assert np.abs(qd).max() <= limits.velocity * (1 + 1e-9)
    assert np.abs(qdd).max() <= limits.acceleration * (1 + 1e-6)
    # continuity of q, q̇, q̈ (no jumps bigger than what the slope allows on the grid)
    dt = t[1] - t[0]
    assert np.abs(np.diff(q)).max() <= limits.velocity * dt * 1.01
    assert np.abs(np.diff(qd)).max() <= limits.acceleration * dt * 1.01
    assert np.abs(np.diff(qdd)).max() <= limits.jerk * dt * 1.01 + 1e-12
    # velocity is the integral of the acceleration, acceleration the integral of the jerk
    # around the hit (swing and follow-through) the hit is the fastest moment, and the racket
    # moves only toward the ball
    window = (t >= hit_time - profile.swing_duration) & (t <= hit_time + profile.follow_through_duration)
    assert np.abs(qd[window]).max() == pytest.approx(abs(profile.hit_velocity), rel=1e-6)
    assert (direction * qd[window]).min() >= -1e-12
    # velocity is the derivative of the angle (finite differences on the grid)
    numeric = np.gradient(q, t)
    assert np.abs(numeric - qd)[5:-5].max() < 1e-3


def test_swing_reaches_hit_angle_at_hit_time_within_limits():
    p = plan_swing_joint(0.0, 0.3, 1.5, +1, LIMITS)
    check_profile(p, 0.0, 0.3, 1.5, +1, LIMITS)


def test_negative_direction_swings_the_other_way():
    p = plan_swing_joint(0.5, -0.2, 2.0, -1, LIMITS)
    check_profile(p, 0.5, -0.2, 2.0, -1, LIMITS)
    assert p.backswing_angle > -0.2 > p.end_angle


def test_speed_is_maximal_within_limits():
    """A slightly faster swing of the same family violates a limit or does not fit in time."""
    for q0, hit, T, d in [(0.0, 0.3, 1.5, 1), (0.0, 0.0, 0.9, -1), (1.0, -0.5, 3.0, 1),
                          (0.0, 0.0, 10.0, 1)]:
        p = plan_swing_joint(q0, hit, T, d, LIMITS)
        faster = abs(p.hit_velocity) * 1.001
        if faster > LIMITS.velocity:
            assert abs(p.hit_velocity) == pytest.approx(LIMITS.velocity, rel=1e-3)
            continue
        f = build_swing(q0, hit, T, d * faster, LIMITS)
        lo, hi = LIMITS.angle
        fits = (f.backswing_duration + f.swing_duration <= T
                and lo <= f.backswing_angle <= hi and lo <= f.end_angle <= hi)
        assert not fits


def test_long_time_saturates_velocity_or_angle():
    """With time to spare the speed is set by the room (2.2 rad each side): a trapezoidal
    acceleration (ramps at the jerk limit) sweeping exactly the room, from first principles:
    ω²/(2a) + ωa/(2J) = room."""
    for limits in (LIMITS, JointLimits((-2.2, 2.2), 8.0, 1.5, 10.0), JointLimits((-2.2, 2.2), 2.0, 6.0)):
        p = plan_swing_joint(0.0, 0.0, 20.0, 1, limits)
        a, J, room = limits.acceleration, limits.jerk, 2.2
        trapezoid = a * (-a / (2 * J) + math.sqrt(a * a / (4 * J * J) + 2 * room / a))
        triangle = (room * room * J) ** (1 / 3)
        room_speed = trapezoid if trapezoid >= a * a / J else triangle
        assert abs(p.hit_velocity) == pytest.approx(min(limits.velocity, room_speed), rel=1e-6)


def test_impossible_timing_is_reported_not_raised():
    p = plan_swing_joint(-2.0, 2.0, 0.2, 1, LIMITS)
    assert not p.feasible and p.reason == "racket_timing"
    p = plan_swing_joint(0.0, 3.0, 2.0, 1, LIMITS)
    assert not p.feasible and p.reason == "racket_angle"


def test_backswing_duration_is_the_quintic_bound():
    d = 1.3
    T = float(backswing_duration(d, LIMITS))
    s = np.linspace(0, 1, 100001)
    vel = d / T * (30 * s**2 - 60 * s**3 + 30 * s**4)
    acc = d / T**2 * (60 * s - 180 * s**2 + 120 * s**3)
    jerk = d / T**3 * (60 - 360 * s + 360 * s**2)
    assert max(np.abs(vel).max() / LIMITS.velocity, np.abs(acc).max() / LIMITS.acceleration,
               np.abs(jerk).max() / LIMITS.jerk) == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("bad", [dict(angle=(1, 0), velocity=1, acceleration=1),
                                 dict(angle=(0, 1), velocity=0, acceleration=1),
                                 dict(angle=(0, 1), velocity=1, acceleration=float("nan")),
                                 dict(angle=(0, 1), velocity=1, acceleration=1, jerk=-1.0)])
def test_bad_limits_raise(bad):
    with pytest.raises(ValueError):
        JointLimits(**bad)


@pytest.mark.parametrize("bad, name", [
    (dict(angle=0.5, velocity=1, acceleration=1), "angle"),          # a TypeError
    (dict(angle=(0, "1"), velocity=1, acceleration=1), "angle"),     # a string parsed
    (dict(angle=(0, 1), velocity="5", acceleration=1), "velocity"),
    (dict(angle=(0, 1), velocity=None, acceleration=1), "velocity"),
    (dict(angle=(0, 1), velocity=1, acceleration=1j), "acceleration"),
    (dict(angle=(0, 1), velocity=1, acceleration=1, jerk=True), "jerk"),   # True read as 1
])
def test_limits_that_are_not_numbers_name_themselves(bad, name):
    with pytest.raises(ValueError, match=name):
        JointLimits(**bad)


@pytest.mark.parametrize("kwargs, name", [
    (dict(q0="0"), "q0"), (dict(q0=None), "q0"), (dict(hit_time=True), "hit_time"),
    (dict(hit_angle=[1.0, 2.0]), "hit_angle"), (dict(limits=None), "limits"),   # an AttributeError
    (dict(grid=0), "grid"), (dict(grid=2.5), "grid"), (dict(direction=True), "direction"),
])
def test_swing_arguments_that_are_not_numbers_name_themselves(kwargs, name):
    args = {**dict(q0=0.0, hit_angle=0.5, hit_time=0.8, direction=1.0, limits=LIMITS, grid=64), **kwargs}
    with pytest.raises(ValueError, match=name):
        plan_swing_joint(**args)


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="hit_time"):
        plan_swing_joint(0.0, 0.0, -1.0, 1, LIMITS)
    with pytest.raises(ValueError, match="direction"):
        plan_swing_joint(0.0, 0.0, 1.0, 0, LIMITS)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(q0=st.floats(-2.2, 2.2), hit=st.floats(-1.5, 1.5), T=st.floats(0.3, 6.0),
       d=st.sampled_from([-1, 1]), v=st.floats(0.5, 10.0), a=st.floats(0.5, 50.0),
       ramp=st.floats(0.01, 0.5))
def test_property_profiles_respect_everything(q0, hit, T, d, v, a, ramp):
    limits = JointLimits((-2.2, 2.2), v, a, a / ramp)
    p = plan_swing_joint(q0, hit, T, d, limits)
    if p.feasible:
        check_profile(p, q0, hit, T, d, limits)
    else:
        # infeasible only when even a vanishing swing cannot get from q0 to the hit angle in time
        assert p.reason == "racket_timing"
        assert float(backswing_duration(hit - q0, limits)) > T * (1 - 1e-3)


def test_grid_speed_is_the_last_one_that_fits_by_brute_force():
    """``plan_swing_joint`` starts its bisection from the largest grid speed whose swing fits in the
    hit time (the needed time is not monotone in the speed): against a scan of the grid."""
    from aerialswing.planning import swing_joint
    limits = JointLimits((-2.25, 0.68), 8.0, 2.41, 2.41 / 0.05)
    rng = np.random.default_rng(3)
    for q0, hit, direction in [(0.0, -0.785, 1.0), (0.0, -0.785, -1.0), (0.5, 0.0, 1.0),
                               (-2.0, -1.0, -1.0), (-0.7, -0.785, 1.0)]:
        speed_max = swing_joint.room_limited_speed(q0, hit, direction, limits)
        speeds = np.linspace(0.0, speed_max, 257)
        needed = swing_joint._layout(speeds, q0, hit, direction, limits)[3]
        for T in np.concatenate([rng.uniform(0.05, 4.0, 200), needed[::16]]):
            fits = np.flatnonzero(needed <= T)
            plan = plan_swing_joint(q0, hit, float(T), direction, limits)
            if len(fits) and fits[-1] >= 1:
                best = fits[-1]
                # the planned speed is at least that grid speed, below the next one if any
                assert abs(plan.hit_velocity) >= speeds[best]
                if best < 256:
                    assert abs(plan.hit_velocity) < speeds[best + 1]
            elif not needed[0] < T:
                assert not plan.feasible and plan.reason == "racket_timing"


@pytest.mark.parametrize("direction", [True, np.True_, np.array([1.0]), np.array(1.0) * [1, 1], "1"])
def test_a_direction_is_plus_or_minus_one_itself(direction):
    """numpy's True compared equal to 1 and was taken as +1; an array raised numpy's 'truth
    value is ambiguous', naming nothing."""
    with pytest.raises(ValueError, match=r"^direction: must be \+1 or -1"):
        plan_swing_joint(0.0, 0.5, 1.0, direction, LIMITS)
    assert plan_swing_joint(0.0, 0.5, 1.0, np.float64(1.0), LIMITS).feasible
