"""End-state sampling statistics and the flatness map, against first principles."""

import math

import numpy as np
import pytest

from aerialswing.planning.flatness import (attitude_from_acceleration, body_rate_from_jerk,
                                           rotation_zyx)
from aerialswing.planning.problem import SamplingSettings
from aerialswing.planning.sampling import durations, sample_ball, sample_cone, sample_hit_states

G = np.array([0.0, 0.0, -9.81])


def test_cone_directions_are_unit_and_inside_the_cone_and_fill_it():
    rng = np.random.default_rng(1)
    axis = np.array([1.0, 2.0, 0.5])
    axis /= np.linalg.norm(axis)
    half = math.radians(25)
    u = sample_cone(rng, axis, half, 200000)
    assert np.allclose(np.linalg.norm(u, axis=1), 1.0)
    angle = np.arccos(np.clip(u @ axis, -1, 1))
    assert angle.max() <= half + 1e-12
    # uniform on the cap: cos(angle) uniform on [cos(half), 1]
    c = u @ axis
    assert np.mean(c) == pytest.approx((1 + math.cos(half)) / 2, abs=2e-4)
    # no preferred azimuth: the mean direction is the axis
    mean = u.mean(axis=0)
    assert np.linalg.norm(mean / np.linalg.norm(mean) - axis) < 1e-3


def test_ball_samples_are_uniform_in_the_ball():
    rng = np.random.default_rng(2)
    p = sample_ball(rng, 2.0, 200000)
    r = np.linalg.norm(p, axis=1)
    assert r.max() <= 2.0
    # P(r < R/2) = 1/8 for a uniform ball
    assert np.mean(r < 1.0) == pytest.approx(1 / 8, abs=3e-3)
    assert np.abs(p.mean(axis=0)).max() < 0.01


def test_hit_states_respect_settings_and_seed():
    s = SamplingSettings(hit_speed=(0.5, 1.5), velocity_cone=math.radians(20), hit_acceleration_max=1.5)
    d = np.array([0.0, 1.0, 0.0])
    v1, a1, w1 = sample_hit_states(np.random.default_rng(7), s, d, 5000)
    v2, a2, w2 = sample_hit_states(np.random.default_rng(7), s, d, 5000)
    assert np.array_equal(v1, v2) and np.array_equal(a1, a2) and np.array_equal(w1, w2)
    speed = np.linalg.norm(v1, axis=1)
    assert speed.min() >= 0.5 and speed.max() <= 1.5
    assert np.arccos(np.clip(v1 @ d / speed, -1, 1)).max() <= math.radians(20) + 1e-12
    assert np.linalg.norm(a1, axis=1).max() <= 1.5
    assert w1.min() >= s.average_speed[0] and w1.max() <= s.average_speed[1]


def test_durations_follow_distance_over_speed_and_clip():
    s = SamplingSettings(duration=(1.0, 3.0), path_stretch=1.0)
    start = np.zeros(3)
    ends = np.array([[2.0, 0, 0], [0.1, 0, 0], [100.0, 0, 0]])
    T = durations(start, ends, np.array([1.0, 1.0, 1.0]), s, duration_min=0.0)
    assert T.tolist() == [2.0, 1.0, 3.0]
    assert durations(start, ends, np.ones(3), s, duration_min=2.5).tolist() == [2.5, 2.5, 3.0]


@pytest.mark.parametrize("n", [1, 1000])
def test_attitude_thrust_axis_and_yaw(n):
    rng = np.random.default_rng(3)
    acc = rng.uniform(-4, 4, (n, 3))
    yaw = rng.uniform(-math.pi, math.pi, n)
    R = attitude_from_acceleration(acc, yaw, G)
    # orthonormal, right-handed
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    # body z along a − g
    n_ = (acc - G) / np.linalg.norm(acc - G, axis=1)[:, None]
    assert np.allclose(R[:, :, 2], n_, atol=1e-12)
    # ZYX yaw = atan2(R10, R00) equals the requested yaw
    assert np.allclose(np.angle(np.exp(1j * (np.arctan2(R[:, 1, 0], R[:, 0, 0]) - yaw))), 0, atol=1e-12)


def test_body_rate_matches_finite_differences_of_the_attitude():
    rng = np.random.default_rng(4)
    for _ in range(20):
        a0 = rng.uniform(-3, 3, 3)
        j0 = rng.uniform(-5, 5, 3)
        s0 = rng.uniform(-5, 5, 3)
        yaw = rng.uniform(-3, 3)
        h = 1e-6
        acc = lambda t: a0 + j0 * t + s0 * t * t / 2
        Rm, R0, Rp = (attitude_from_acceleration(acc(t), yaw, G) for t in (-h, 0.0, h))
        Omega = R0.T @ (Rp - Rm) / (2 * h)            # skew, body frame
        numeric = np.array([Omega[2, 1], Omega[0, 2], Omega[1, 0]])
        analytic = body_rate_from_jerk(a0, j0, yaw, G)
        assert np.allclose(analytic, numeric, atol=1e-6)


def test_rotation_zyx_composition():
    r, p, y = 0.3, -0.2, 1.1
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    assert np.allclose(rotation_zyx(r, p, y), Rz @ Ry @ Rx)


def test_rotate_by_attitude_equals_matrix_product():
    from aerialswing.planning.flatness import rotate_by_attitude
    rng = np.random.default_rng(5)
    acc = rng.uniform(-4, 4, (500, 3))
    v1, v2 = rng.normal(size=3), rng.normal(size=3)
    for yaw in (0.0, 0.7, -2.9):
        R = attitude_from_acceleration(acc, yaw, G)
        r1, r2 = rotate_by_attitude(acc, yaw, [v1, v2], G)
        assert np.allclose(r1, R @ v1, atol=1e-12) and np.allclose(r2, R @ v2, atol=1e-12)


def test_sampled_hit_accelerations_fill_the_ball_uniformly():
    s = SamplingSettings(hit_acceleration_max=2.0)
    _, acc, _ = sample_hit_states(np.random.default_rng(8), s, np.array([1.0, 0, 0]), 200000)
    r = np.linalg.norm(acc, axis=1)
    assert r.max() <= 2.0 and np.mean(r < 1.0) == pytest.approx(1 / 8, abs=3e-3)
    assert np.abs(acc.mean(axis=0)).max() < 0.01
    # isotropic: each axis has variance R²/5 for a uniform ball
    assert np.allclose(acc.var(axis=0), 4.0 / 5.0, rtol=0.02)


def test_candidates_do_not_depend_on_the_thread_count():
    from aerialswing.planning.sampling import CHUNK, sample_candidates
    s = SamplingSettings(candidates=3 * CHUNK + 17, seed=11)
    args = (s.seed, s, np.array([1.0, 0.2, 0.0]) / np.hypot(1.0, 0.2), 0.4, G, np.array([0.3, -0.8, 0.0]),
            np.array([1.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.2]), np.zeros(3), 0.5, math.cos(0.2))
    one = sample_candidates(*args, threads=1)
    two = sample_candidates(*args, threads=2)
    for key in one:
        assert np.array_equal(one[key], two[key]), key
    # and the hit positions are the ball minus the rotated offset, the normal test is the cone test
    R = attitude_from_acceleration(one["hit_acceleration"], 0.4, G)
    assert np.allclose(one["hit_position"], np.array([1.0, 1.0, 1.2]) - R @ np.array([0.3, -0.8, 0.0]))
    d = np.array([1.0, 0.2, 0.0]) / np.hypot(1.0, 0.2)
    assert np.array_equal(one["normal_ok"], (R @ np.array([1.0, 0.0, 0.0])) @ d >= math.cos(0.2))
