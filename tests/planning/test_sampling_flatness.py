"""End-state sampling (the C++ kernel behind ``sample_candidates``) and the flatness map, against
first principles: the distributions the docstring promises (statistical tests with fixed seeds),
the robot model's own sweet spot on the ball, the duration rule, the numpy streams."""

import math

import numpy as np
import pytest

from aerialswing import _core
from aerialswing.planning.flatness import (attitude_from_acceleration, body_rate_from_jerk,
                                           rotation_zyx)
from aerialswing.planning.hit_geometry import RobotGeometry
from aerialswing.planning.problem import SamplingSettings
from aerialswing.planning.sampling import CHUNK, HitRequest, sample_candidates
from aerialswing.robot import load_hydrus

G = np.array([0.0, 0.0, -9.81])
D = np.array([1.0, 0.2, 0.0]) / np.hypot(1.0, 0.2)
BALL = np.array([1.0, 1.0, 1.2])
START = np.zeros(3)


def draw(settings, direction=D, yaw=0.4, offset=(0.3, -0.8, 0.0), normal=(1.0, 0.0, 0.0),
         ball=BALL, start=START, duration_min=0.5, cos_tolerance=math.cos(0.2), threads=None):
    request = HitRequest(direction=np.asarray(direction, float), yaw=yaw, gravity=G,
                         offset=np.asarray(offset, float), normal=np.asarray(normal, float),
                         ball=np.asarray(ball, float), start_position=np.asarray(start, float),
                         duration_min=duration_min, cos_tolerance=cos_tolerance)
    return sample_candidates(settings.seed, settings, request, threads=threads)


def ks_uniform(x, lo, hi):
    """Kolmogorov–Smirnov distance of the sample x from the uniform law on [lo, hi]."""
    x = np.sort((np.asarray(x) - lo) / (hi - lo))
    n = len(x)
    i = np.arange(1, n + 1)
    return max((i / n - x).max(), (x - (i - 1) / n).max())


def ks_bound(n):
    """The KS distance a uniform sample of n exceeds with probability ≈ 1e-6."""
    return math.sqrt(-0.5 * math.log(0.5e-6) / n)


def perpendicular_basis(d):
    e1 = np.cross([0.0, 0.0, 1.0], d)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(d, e1)


N = 200_000


@pytest.fixture(scope="module")
def many():
    s = SamplingSettings(candidates=N, seed=21, hit_speed=(0.5, 4.0),
                         velocity_cone=math.radians(25), hit_acceleration_max=2.0)
    return s, draw(s)


def test_velocity_directions_are_uniform_on_the_cap_and_speeds_uniform(many):
    s, c = many
    v = c["hit_velocity"]
    speed = np.linalg.norm(v, axis=1)
    assert speed.min() >= 0.5 - 1e-12 and speed.max() <= 4.0 + 1e-12
    assert ks_uniform(speed, 0.5, 4.0) < ks_bound(N)
    u = v / speed[:, None]
    cos_theta = u @ D
    assert cos_theta.min() >= math.cos(s.velocity_cone) - 1e-12
    # uniform on the cap: cos θ uniform on [cos cone, 1]; azimuth uniform about d
    assert ks_uniform(cos_theta, math.cos(s.velocity_cone), 1.0) < ks_bound(N)
    e1, e2 = perpendicular_basis(D)
    azimuth = np.arctan2(u @ e2, u @ e1)
    assert ks_uniform(azimuth, -math.pi, math.pi) < ks_bound(N)
    # direction independent of speed (no correlation between them)
    assert abs(np.corrcoef(speed, cos_theta)[0, 1]) < 5 / math.sqrt(N)


def test_accelerations_are_uniform_in_the_ball(many):
    s, c = many
    a = c["hit_acceleration"]
    r = np.linalg.norm(a, axis=1)
    R = s.hit_acceleration_max
    assert r.max() <= R * (1 + 1e-12)
    # uniform in the ball: (r/R)³ uniform on [0, 1], cos(polar) uniform on [−1, 1], azimuth uniform
    assert ks_uniform((r / R) ** 3, 0.0, 1.0) < ks_bound(N)
    assert ks_uniform(a[:, 2] / r, -1.0, 1.0) < ks_bound(N)
    assert ks_uniform(np.arctan2(a[:, 1], a[:, 0]), -math.pi, math.pi) < ks_bound(N)
    # isotropic: each axis has variance R²/5 and mean 0
    assert np.allclose(a.var(axis=0), R * R / 5.0, rtol=0.02)
    assert np.abs(a.mean(axis=0)).max() < 0.01


def test_candidates_reproduce_the_numpy_streams():
    """Chunk k's uniforms are ``default_rng(SeedSequence(seed).spawn(K)[k]).random((7, m))``; the
    speeds and the accelerations' z components follow from them as the docstring says."""
    s = SamplingSettings(candidates=CHUNK + 100, seed=5)
    c = draw(s, threads=1)
    children = np.random.SeedSequence(5).spawn(2)
    for k, (a, b) in enumerate([(0, CHUNK), (CHUNK, CHUNK + 100)]):
        u = np.random.default_rng(children[k]).random((7, b - a))
        lo, hi = s.hit_speed
        speed = np.linalg.norm(c["hit_velocity"][a:b], axis=1)
        assert np.allclose(speed, lo + (hi - lo) * u[0], rtol=1e-14, atol=0)
        cos_theta = c["hit_velocity"][a:b] @ D / speed
        assert np.allclose(cos_theta, 1 - (1 - math.cos(s.velocity_cone)) * u[1], rtol=0,
                           atol=1e-14)
        z = s.hit_acceleration_max * np.cbrt(u[4]) * (2 * u[3] - 1)
        assert np.allclose(c["hit_acceleration"][a:b, 2], z, rtol=1e-14, atol=1e-15)
        azimuth = np.arctan2(c["hit_acceleration"][a:b, 1], c["hit_acceleration"][a:b, 0])
        assert np.allclose(np.exp(1j * azimuth), np.exp(2j * math.pi * u[5]), atol=1e-12)


def test_candidates_do_not_depend_on_the_thread_count():
    s = SamplingSettings(candidates=3 * CHUNK + 17, seed=11)
    one = draw(s, threads=1)
    two = draw(s, threads=2)
    for key in one:
        assert np.array_equal(one[key], two[key]), key
    other = draw(SamplingSettings(candidates=3 * CHUNK + 17, seed=12), threads=2)
    assert not np.array_equal(one["hit_velocity"], other["hit_velocity"])


@pytest.fixture(scope="module")
def hydrus():
    return load_hydrus()


def test_sweet_spot_is_on_the_ball_by_the_robot_model(hydrus):
    """The returned hit position puts the model's sweet spot on the ball at the hit attitude, and
    ``normal_ok`` is the model's face normal within the tolerance of the desired direction."""
    model = hydrus
    q = np.array(model.params["model"]["default_q"], dtype=float)
    r = len(q) - 1
    geometry = RobotGeometry(model, q, r)
    pose = geometry.hit_pose(D, None)
    assert pose is not None
    q_hit = q.copy()
    q_hit[r] = pose.hit_angle
    tolerance = math.radians(8)
    s = SamplingSettings(candidates=3000, seed=2, hit_acceleration_max=6.0)
    c = draw(s, yaw=pose.yaw, offset=pose.offset, normal=pose.normal,
             cos_tolerance=math.cos(tolerance))
    R = attitude_from_acceleration(c["hit_acceleration"], pose.yaw, G)
    cog = np.asarray(model.cog(q_hit))
    along = []
    for i in range(0, 3000, 7):
        spot, _, normal = model.sweet_spot((c["hit_position"][i] - R[i] @ cog, R[i]), q_hit)
        assert np.allclose(spot, BALL, rtol=0, atol=1e-9), i
        along.append(pose.face * np.asarray(normal) @ D)
    along = np.array(along)
    ok = c["normal_ok"][::7]
    clear = np.abs(along - math.cos(tolerance)) > 1e-9
    assert np.array_equal(ok[clear], along[clear] >= math.cos(tolerance))
    assert 0 < ok.sum() < len(ok)          # the tolerance really filters


def test_durations_follow_distance_over_average_speed_and_clip(many):
    s, c = many
    lo, hi = max(s.duration[0], 0.5), s.duration[1]
    T = c["duration"]
    assert T.min() >= lo and T.max() <= hi
    inside = (T > lo) & (T < hi)
    assert 0.1 < inside.mean() < 0.99
    distance = np.linalg.norm(c["hit_position"] - START, axis=1)
    implied = s.path_stretch * distance[inside] / T[inside]   # the average speed drawn
    assert implied.min() >= s.average_speed[0] * (1 - 1e-12)
    assert implied.max() <= s.average_speed[1] * (1 + 1e-12)
    # clipped at the top: the drawn speed was below distance·stretch/hi
    top = T == hi
    assert np.all(s.path_stretch * distance[top] / hi >= s.average_speed[0] * (1 - 1e-12))
    # a duration_min above the range's lower end raises it; a one-point range fixes T
    fixed = SamplingSettings(candidates=500, seed=3, duration=(1.5, 1.5))
    assert np.all(draw(fixed, duration_min=0.0)["duration"] == 1.5)
    assert np.all(draw(fixed, duration_min=2.0)["duration"] == 2.0)


def test_bad_sampler_input_raises_value_error():
    s = SamplingSettings(candidates=10)
    with pytest.raises(ValueError, match="direction"):
        draw(s, direction=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="offset"):
        draw(s, offset=(0.0, math.nan, 0.0))
    sampler = _core.CandidateSampler(
        direction=(1.0, 0.0, 0.0), yaw=0.0, gravity=tuple(G), offset=(0.3, 0.0, 0.0),
        normal=(1.0, 0.0, 0.0), ball=(1.0, 0.0, 1.0), start=(0.0, 0.0, 1.0), hit_speed=(0.2, 1.0),
        velocity_cone=0.5, hit_acceleration_max=2.0, average_speed=(0.3, 3.0), path_stretch=1.2,
        duration=(0.8, 4.0), cos_tolerance=0.9)
    out = [np.empty((4, 3)), np.empty((4, 3)), np.empty((4, 3)), np.empty(4), np.empty(4, bool)]
    u = np.full((7, 4), 0.5)
    sampler.sample(u, *out)
    u[3, 2] = 1.0
    with pytest.raises(ValueError, match=r"uniforms\[3, 2\]"):
        sampler.sample(u, *out)
    u[3, 2] = math.nan
    with pytest.raises(ValueError, match="uniforms"):
        sampler.sample(u, *out)
    with pytest.raises(ValueError, match="position"):
        sampler.sample(np.full((7, 4), 0.5), np.empty((3, 3)), *out[1:])
    with pytest.raises(ValueError, match="uniforms"):
        sampler.sample(np.full((6, 4), 0.5), *out)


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
