"""Closed-form racket geometry against the robot model, self-collision range, input validation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from aerialswing.planning import Obstacles, PlannerLimits, SamplingSettings
from aerialswing.planning.hit_geometry import RobotGeometry, _free_runs
from aerialswing.robot import load_hydrus


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


@pytest.fixture(scope="module")
def geometry(model):
    return RobotGeometry(model, model.params["model"]["default_q"], 3)


def test_closed_forms_match_the_model_at_every_racket_angle(model, geometry):
    identity = (np.zeros(3), np.eye(3))
    for angle in np.linspace(-3.0, 3.0, 25):
        q = np.array(model.params["model"]["default_q"], dtype=float)
        q[3] = angle
        rate = np.array([0.0, 0.0, 0.0, 1.0])
        spot, lever, normal = model.sweet_spot(identity, q, q_dot=rate)
        assert np.allclose(geometry.spot_at(angle), spot, atol=1e-12)
        assert np.allclose(geometry.lever_at(angle), lever, atol=1e-12)
        assert np.allclose(geometry.normal_at(angle), normal, atol=1e-12)
        assert np.allclose(geometry.cog_at(angle), model.cog(q), atol=1e-12)
        # the tip lies on the line joint -> sweet spot, one racket length from the joint
        tip = geometry.tip_at(angle)
        assert np.linalg.norm(tip - geometry.joint_position) == pytest.approx(model.params["racket"]["length"])
        assert np.linalg.norm(np.cross(tip - geometry.joint_position, spot - geometry.joint_position)) < 1e-12


def test_hit_pose_turns_the_face_onto_the_direction(geometry):
    rng = np.random.default_rng(0)
    for _ in range(20):
        heading = rng.uniform(-math.pi, math.pi)
        d = np.array([math.cos(heading), math.sin(heading), 0.0])
        for yaw in (None, float(rng.uniform(-math.pi, math.pi))):
            pose = geometry.hit_pose(d, yaw)
            if pose is None:
                continue
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
            assert Rz @ pose.normal @ d == pytest.approx(1.0, abs=1e-12)
            # the swing direction moves the sweet spot along the direction
            assert pose.swing_direction * (Rz @ pose.lever) @ d > 0
            lo, hi = pose.admissible
            assert lo <= pose.hit_angle <= hi
            if yaw is None:   # the planner's yaw puts the hit angle mid-range
                assert pose.hit_angle == pytest.approx((lo + hi) / 2, abs=1e-9)


def test_two_faces_cover_most_headings_at_a_fixed_yaw(geometry):
    """One face covers the collision-free range (2.9 rad of 2π); with both faces, twice that."""
    headings = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    poses = [geometry.hit_pose(np.array([math.cos(h), math.sin(h), 0.0]), 0.3) for h in headings]
    found = [p for p in poses if p is not None]
    lo, hi = geometry.widest_interval()
    assert len(found) / len(headings) == pytest.approx(min(1.0, 2 * (hi - lo) / (2 * math.pi)), abs=0.02)
    assert {p.face for p in found} == {1.0, -1.0}


def test_collision_free_range_keeps_the_racket_off_the_propellers(model, geometry):
    """Inside the admissible range no racket point comes within a propeller radius of a hub;
    just outside it, one does (the range is as wide as it can be, to the grid step)."""
    lo, hi = geometry.widest_interval()
    hubs = geometry.hubs[:, :2]
    r = np.linspace(0.0, 1.0, 200)[:, None]

    def min_clearance(angle):
        j, t = geometry.joint_position[:2], geometry.tip_at(angle)[:2]
        points = j + r * (t - j)
        return (np.linalg.norm(points[:, None, :] - hubs[None], axis=-1) - geometry.propeller_radius).min()

    for angle in np.linspace(lo, hi, 50):
        assert min_clearance(angle) >= geometry.racket_clearance - 1e-3
    step = math.radians(1.0)
    outside = [a for a in (lo - step, hi + step) if -math.pi <= a <= math.pi]
    assert outside and all(min_clearance(a) < geometry.racket_clearance + 1e-3
                           or a < -math.pi or a > math.pi for a in outside)


def test_max_tilt_bound_holds_for_accelerations_in_the_box():
    limits = PlannerLimits()
    f_max = 17.0
    theta = limits.max_tilt(f_max)
    rng = np.random.default_rng(1)
    lo, hi = limits.acceleration_box()
    a = rng.uniform(lo, hi, (100000, 3))
    t = a - np.array([0, 0, -9.81])
    f = np.linalg.norm(t, axis=1)
    a = a[f <= f_max]
    t = t[f <= f_max]
    tilt = np.arccos(t[:, 2] / np.linalg.norm(t, axis=1))
    assert tilt.max() <= theta + 1e-12
    assert tilt.max() > 0.9 * theta    # and the bound is not loose


@pytest.mark.parametrize("factory, name", [
    (lambda: PlannerLimits(thrust=(5.0, 5.0)), "limits.thrust"),
    (lambda: PlannerLimits(body_rate_max=0.0), "limits.body_rate_max"),
    (lambda: PlannerLimits(velocity_max=(1.0, -1.0, 1.0)), "limits.velocity_max"),
    (lambda: PlannerLimits(acceleration_z=(1.0, 2.0)), "limits.acceleration_z"),
    (lambda: SamplingSettings(hit_speed=(2.0, 1.0)), "hit_speed"),
    (lambda: SamplingSettings(velocity_cone=4.0), "velocity_cone"),
    (lambda: SamplingSettings(check_all="yes"), "check_all"),
    (lambda: SamplingSettings(threads=0), "threads"),
    (lambda: Obstacles(spheres=[((0, 0, 1), -1.0)]), r"obstacles.spheres\[0\].radius"),
    (lambda: Obstacles(boxes=[((1, 0, 0), (0, 1, 1))]), r"obstacles.boxes\[0\]"),
    (lambda: Obstacles(halfspaces=[((0, 0, 0), 1.0)]), r"obstacles.halfspaces\[0\].normal"),
])
def test_bad_settings_name_the_field(factory, name):
    with pytest.raises(ValueError, match=name):
        factory()


def test_reprs_are_runnable():
    import aerialswing  # noqa: F401  (the reprs name aerialswing.planning.*)
    import aerialswing.planning.problem  # noqa: F401
    for obj in (PlannerLimits(body_rate_max=1.5), SamplingSettings(candidates=77, seed=5),
                Obstacles(spheres=[((1, 2, 3), 0.5)], boxes=[((0, 0, 0), (1, 1, 1))])):
        again = eval(repr(obj), {"aerialswing": aerialswing})
        assert repr(again) == repr(obj)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(st.booleans(), min_size=1, max_size=60))
def test_free_runs_are_the_runs_a_walk_along_the_grid_finds(free):
    free = np.array(free)
    first, last = _free_runs(free)
    for i in np.flatnonzero(free):
        lo = hi = i
        while lo > 0 and free[lo - 1]:
            lo -= 1
        while hi < len(free) - 1 and free[hi + 1]:
            hi += 1
        assert (first[i], last[i]) == (lo, hi)
        assert free[first[i]:last[i] + 1].all()
