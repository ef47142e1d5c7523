"""The planner's setup (geometry, hit pose, clearances, certified limit sets) is cached per
(model, shape, direction, yaw, limits, ball, obstacles): a changed input must give a fresh setup,
and one plan's details must not leak into the next."""

import pytest

from aerialswing.planning import Obstacles, PlannerLimits, plan_swing
from aerialswing.robot import load_hydrus

START, BALL = (0.0, 0.0, 1.5), (1.5, 0.5, 1.4)


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


def plan(model, **kw):
    return plan_swing(model, START, kw.pop("ball", BALL), start_yaw=None, candidates=500, seed=0,
                      threads=1, **kw)


def test_a_limit_changed_in_place_is_seen(model):
    limits = PlannerLimits()
    before = plan(model, limits=limits).details["floor_clearance"]
    limits.floor_margin += 0.25          # the clearance is reach·sin(tilt) + depth + margin
    after = plan(model, limits=limits).details["floor_clearance"]
    assert after - before == pytest.approx(0.25, abs=1e-12)


def test_the_ball_and_obstacles_enter_the_certified_limits(model):
    a = plan(model).details["limits"]
    b = plan(model, ball=(1.5, 0.5, 1.3)).details["limits"]
    assert "1.4" in a and "1.3" in b and a != b
    c = plan(model, obstacles=Obstacles(spheres=[((3.0, 3.0, 1.0), 0.2)])).details["limits"]
    assert "3.0" in c and c != a


def test_details_are_the_plans_own(model):
    first = plan(model)
    first.details["racket_budget"]["acceleration"] = -1.0
    first.details["racket_range"].append(99.0)
    first.details["thrust_box"][0] = -1.0
    second = plan(model)
    assert second.details["racket_budget"]["acceleration"] > 0
    assert 99.0 not in second.details["racket_range"] and second.details["thrust_box"][0] > 0
