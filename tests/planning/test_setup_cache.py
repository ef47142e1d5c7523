"""A ``Planner`` keeps its set-up (geometry, hit pose, clearances, certified limit sets, the
candidate verifier, the workspaces) between plans, in its own ``SetupStore`` — no module-level
cache: a kept set-up must give the same plans as a fresh planner, a changed input (the ball,
the obstacles, the yaw) a fresh set-up, the settings are the planner's own copy, and one plan's
details must not leak into the next."""

import json

import numpy as np
import pytest

from aerialswing.planning import (Obstacles, Planner, PlannerLimits, PlannerSettings,
                                  PlannerState, SamplingSettings, plan_swing)
from aerialswing.planning import hit_speed, planner as planner_module, sampling, selection
from aerialswing.planning import store as store_module, swing_joint
from aerialswing.robot import load_hydrus

START, BALL = (0.0, 0.0, 1.5), (1.5, 0.5, 1.4)


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


def settings(**kw):
    return PlannerSettings(sampling=SamplingSettings(candidates=500, seed=0, threads=1), **kw)


def plan(planner, ball=BALL, yaw=None):
    return planner.plan(PlannerState(START, yaw=yaw), ball)


def _text(plan) -> str:
    d = plan.to_dict()
    d.pop("planning_time")
    d["details"].pop("timing", None)
    return json.dumps(d, sort_keys=True)


def test_no_module_level_caches():
    """The planner's modules hold no dict keyed by argument values (only the planner does)."""
    for module in (selection, planner_module, sampling, store_module, hit_speed, swing_joint):
        tables = [name for name, value in vars(module).items()
                  if isinstance(value, dict) and name.startswith("_") and name != "__builtins__"]
        assert tables == [], (module.__name__, tables)


def test_a_kept_setup_gives_the_same_plans_as_a_fresh_planner(model):
    planner = Planner(model, settings())
    balls = [BALL, (1.5, 0.5, 1.3), (1.2, -0.4, 1.6), BALL]
    kept = [_text(plan(planner, ball)) for ball in balls]
    fresh = [_text(plan(Planner(model, settings()), ball)) for ball in balls]
    assert kept == fresh
    assert len(planner.store.setups) == 3          # one per distinct ball


def test_a_limit_changed_after_the_planner_was_made_is_not_seen(model):
    limits = PlannerLimits()
    planner = Planner(model, settings(limits=limits))
    before = plan(planner).details["floor_clearance"]
    limits.floor_margin += 0.25          # the clearance is reach·sin(tilt) + depth + margin
    assert plan(planner).details["floor_clearance"] == before
    after = plan(Planner(model, settings(limits=limits))).details["floor_clearance"]
    assert after - before == pytest.approx(0.25, abs=1e-12)


def test_the_ball_and_obstacles_enter_the_certified_limits(model):
    planner = Planner(model, settings())
    a = plan(planner).details["limits"]
    b = plan(planner, ball=(1.5, 0.5, 1.3)).details["limits"]
    assert "1.4" in a and "1.3" in b and a != b
    c = plan(Planner(model, settings(obstacles=Obstacles(spheres=[((3.0, 3.0, 1.0), 0.2)])))
             ).details["limits"]
    assert "3.0" in c and c != a


def test_a_new_start_yaw_gives_a_new_hit_pose(model):
    planner = Planner(model, settings())
    a, b = plan(planner, yaw=0.0), plan(planner, yaw=0.4)
    assert a.details["start_yaw"] == 0.0 and b.details["start_yaw"] == 0.4
    assert a.details["hit_angle"] != b.details["hit_angle"]


def test_details_are_the_plans_own(model):
    planner = Planner(model, settings())
    first = plan(planner)
    first.details["racket_budget"]["acceleration"] = -1.0
    first.details["racket_range"].append(99.0)
    first.details["thrust_box"][0] = -1.0
    second = plan(planner)
    assert second.details["racket_budget"]["acceleration"] > 0
    assert 99.0 not in second.details["racket_range"] and second.details["thrust_box"][0] > 0


def test_a_changed_rotor_range_is_seen_by_a_kept_planner(model):
    """The model's thrust range is read at each plan (a battery setting may change it): the
    set-up is keyed by it, so a kept planner sees the change."""
    planner = Planner(model, settings())
    rotor = model.params["rotor"]
    old = rotor["thrust_max"]
    try:
        before = plan(planner).details["thrust_box"]
        rotor["thrust_max"] = old * 0.8
        after = plan(planner).details["thrust_box"]
    finally:
        rotor["thrust_max"] = old
    assert after[1] < before[1]
    fresh = plan_swing(model, START, BALL, start_yaw=None, candidates=500, seed=0, threads=1)
    assert fresh.details["thrust_box"] == before


def test_a_full_table_drops_its_least_recently_used_entry():
    """A replanning robot adds a start shape to the store's tables every plan; the entries
    every plan reads (the racket range's shapes) must stay: the least recently used go."""
    table: dict = {}
    store_module._bounded(table, 3)["range"] = 1
    for k in range(10):
        assert store_module._recent(table, "range") == 1           # read by every plan
        store_module._bounded(table, 3)[f"start {k}"] = k
        assert len(table) <= 3
    assert "range" in table and "start 0" not in table and "start 9" in table
    assert store_module._recent(table, "absent") is None


def test_a_replanning_robot_keeps_the_racket_ranges_flyability(model, monkeypatch):
    """Plans from 80 racket start angles (the store's tables hold 64): the range's 25 shapes
    are tested once, each start shape once."""
    calls = []
    real = type(model).flyable
    monkeypatch.setattr(type(model), "flyable",
                        lambda self, q: calls.append(np.shape(q)) or real(self, q))
    planner = Planner(model, settings())
    default = np.array(model.params["model"]["default_q"], dtype=float)
    for angle in np.linspace(-0.2, 0.2, 80):
        q = default.copy()
        q[-1] += angle
        planner.plan(PlannerState(START, yaw=0.0, joint_angles=q), BALL)
    assert calls.count((25, len(q))) == 1
    assert calls.count((1, len(q))) == 80
