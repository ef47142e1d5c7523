"""A plan document from outside is validated field by field (issue 14 §2): every tampered
document below is refused with a ValueError that names the field; every document the planner
writes is accepted and round-trips exactly."""

import copy
import json
import math

import numpy as np
import pytest

from aerialswing.planning import SwingPlan, plan_swing
from aerialswing.planning.plan_schema import FIELDS
from aerialswing.robot import load_hydrus

START = (0.0, 0.0, 1.5)


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


@pytest.fixture(scope="module")
def feasible(model):
    plan = plan_swing(model, START, (1.8, 0.6, 1.6), start_yaw=None, candidates=800, seed=2,
                      threads=1)
    assert plan.feasible
    return plan


@pytest.fixture(scope="module")
def document(feasible):
    return json.loads(feasible.to_json())


def _set(doc, path, value):
    """doc with the entry at ``path`` (keys and indices) replaced (or removed: value DELETE)."""
    out = copy.deepcopy(doc)
    node = out
    for key in path[:-1]:
        node = node[key]
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value(node[path[-1]]) if callable(value) else value
    return out


DELETE = object()
BIG = 10**400
MAX_FLOAT = 1.7976931348623157e308


def _scale(factor):
    return lambda v: [x * factor for x in v]


# (path, new value or function of the old one, the field the message must name)
TAMPERED = [
    # wrong types, missing fields, non-finite numbers
    (("hit_time",), "1.0", "hit_time"),
    (("hit_time",), None, "hit_time"),
    (("hit_time",), True, "hit_time"),
    (("hit_time",), math.nan, "hit_time"),
    (("hit_time",), -0.5, "hit_time"),
    (("hit_time",), BIG, "hit_time"),
    (("hit_time",), lambda t: t + 0.1, "approach.duration"),
    (("duration",), math.inf, "duration"),
    (("duration",), lambda d: d + 0.5, "recovery.duration"),
    (("duration",), 1.0, "hit_time"),                  # hit_time > duration
    (("yaw",), "0", "yaw"),
    (("yaw",), math.nan, "yaw"),
    (("status",), 0, "status"),
    (("status",), None, "status"),
    (("joint_angles",), "abc", "joint_angles"),
    (("joint_angles", 2), None, "joint_angles[2]"),
    (("joint_angles", 0), "1.57", "joint_angles[0]"),
    (("joint_angles",), lambda q: q[:2], "racket_joint"),
    (("racket_joint",), 4, "racket_joint"),
    (("racket_joint",), -1, "racket_joint"),
    (("racket_joint",), 1.0, "racket_joint"),
    (("racket_joint",), True, "racket_joint"),
    (("racket_joint",), 2, "racket"),                  # another joint: the racket's start differs
    (("approach",), None, "approach"),
    (("approach",), [], "approach"),
    (("approach", "alpha", 1), math.nan, "approach.alpha[1]"),
    (("approach", "alpha", 1), None, "approach.alpha[1]"),
    (("approach", "alpha"), lambda v: v[:2], "approach.alpha"),
    (("approach", "alpha"), _scale(1.01), "approach"),
    (("approach", "beta"), _scale(0.99), "approach"),
    (("approach", "gamma", 2), lambda x: x + 1e-3, "approach"),
    (("approach", "p0", 0), lambda x: x + 0.01, "approach"),
    (("approach", "v0", 1), lambda x: x + 0.01, "approach"),
    (("approach", "a0", 2), "0", "approach.a0[2]"),
    (("approach", "duration"), -1.0, "approach.duration"),
    (("approach", "duration"), lambda T: T * 1.01, "approach.duration"),
    (("approach", "cost"), lambda c: c * 1.1, "approach.cost"),
    (("approach", "extra"), 1.0, "approach"),
    (("approach", "p0"), DELETE, "approach.p0"),
    (("recovery", "alpha"), _scale(1.01), "recovery"),
    (("recovery", "p0", 0), lambda x: x + 0.01, "approach"),
    (("recovery", "v0", 0), math.inf, "recovery.v0[0]"),
    (("recovery", "duration"), lambda T: T + 0.1, "recovery.duration"),
    (("racket",), {}, "racket.segments"),
    (("racket", "segments"), [], "racket.segments"),
    (("racket", "segments"), lambda s: s[::-1], "racket.segments[1]"),
    (("racket", "segments", 0, "coefficients"), [], "racket.segments[0].coefficients"),
    (("racket", "segments", 0, "coefficients", 0), math.nan, "racket.segments[0].coefficients[0]"),
    (("racket", "segments", 0, "end"), -1.0, "racket.segments[0]"),
    (("racket", "segments", 0, "name"), 3, "racket.segments[0].name"),
    (("racket", "segments", 0, "coefficients", 0), lambda c: c + 0.2, "racket"),
    (("sweet_spot_at_hit",), None, "sweet_spot_at_hit"),
    (("sweet_spot_at_hit", 0), [1.0, 2.0], "sweet_spot_at_hit[0]"),
    (("sweet_spot_at_hit", 1, 0), None, "sweet_spot_at_hit"),   # NaN (null) in a feasible plan
    (("ball_position",), [-1.8, -0.6, 1.2], "ball_position"),
    (("ball_position", 2), math.nan, "ball_position[2]"),
    (("ball_position",), [1.8, 0.6], "ball_position"),
    (("hit_direction",), [2.0, 0.0, 0.0], "hit_direction"),
    (("hit_direction",), [0.0, 0.0, 0.0], "hit_direction"),
    (("rejections",), [], "rejections"),
    (("rejections", "halfspace"), -1, "rejections['halfspace']"),
    (("rejections", "halfspace"), 1.5, "rejections['halfspace']"),
    (("candidates",), -1, "candidates"),
    (("candidates",), 3, "feasible_candidates"),
    (("feasible_candidates",), 10**6, "feasible_candidates"),
    (("selected",), -1, "selected"),
    (("selected",), 10**6, "selected"),
    (("cost",), -1.0, "cost"),
    (("cost",), lambda c: c * 2, "cost"),
    (("planning_time",), -1e-3, "planning_time"),
    (("seed",), -2, "seed"),
    (("seed",), 2.0, "seed"),
    (("feedforward_time",), lambda t: t[::-1], "feedforward_time"),
    (("feedforward_time",), [], "feedforward_time"),
    (("feedforward_time", 3), math.nan, "feedforward_time[3]"),
    (("feedforward_time",), lambda t: [x + 100.0 for x in t], "feedforward_time"),
    (("feedforward_time",), lambda t: t[:-1], "feedforward_rotor_thrusts"),
    (("feedforward_rotor_thrusts", 5), lambda r: r[:3], "feedforward_rotor_thrusts[5]"),
    (("feedforward_rotor_thrusts", 5, 1), None, "feedforward_rotor_thrusts"),
    (("feedforward_rotor_thrusts", 5, 1), "9.8", "feedforward_rotor_thrusts[5][1]"),
    (("hover_rotor_thrusts",), [1.0, 2.0], "feedforward_rotor_thrusts"),
    (("gravity",), [0.0, -9.81], "gravity"),
    (("gravity", 2), 0.0, "gravity"),        # accepted: sample() then divided by a zero thrust
    (("gravity", 2), 9.80665, "gravity"),    # accepted: upside-down attitudes
    (("gravity", 0), 1e308, "gravity"),
    # finite entries whose end state overflows: inf was "close" to inf, the plan accepted
    (("approach", "alpha", 0), 1e308, "approach"),
    (("yaw_plan", "coupling", "center"), 1e308, "yaw_plan"),
    (("message",), None, "message"),
    (("hit_speed",), "fast", "hit_speed"),
    (("hit_speed_target",), -1.0, "hit_speed_target"),
    (("details",), [], "details"),
    (("robot_mass",), "4", "robot_mass"),
    (("joint_names",), ["a", "b"], "joint_names"),
    (("joint_names", 0), 7, "joint_names[0]"),
    (("unknown_field",), 1, "plan"),
    # the planned yaw (issue 12): its coupling, its start at ``yaw``, its end at ``final_yaw``
    (("yaw_plan",), [], "yaw_plan"),
    (("yaw_plan", "coupling", "phi", 0), math.nan, "yaw_plan.coupling.phi[0]"),
    (("yaw_plan", "coupling", "phi"), [], "yaw_plan.coupling.phi"),
    (("yaw_plan", "coupling", "scale"), 0.0, "yaw_plan.coupling.scale"),
    (("yaw_plan", "free", "segments", 0, "coefficients", 0), lambda x: x + 0.1, "yaw_plan"),
    (("yaw_plan", "free", "segments"), [], "yaw_plan.free.segments"),
    (("yaw",), lambda y: y + 0.1, "yaw_plan"),
    (("final_yaw",), lambda y: y + 0.2, "final_yaw"),
    (("hit_yaw",), "x", "hit_yaw"),
    (("hit_time",), DELETE, "hit_time"),
    (("approach",), DELETE, "approach"),
    # overflow and infinity pass no longer through the consistency checks' tolerance (it took
    # an infinite value's own scale); a feasible plan's cost is that of its approach
    (("cost",), math.inf, "cost"),
    (("cost",), None, "cost"),                         # null: how to_dict writes inf
    (("approach", "alpha", 0), MAX_FLOAT, "approach"),   # t·α overflows to inf
    (("recovery", "alpha", 1), -MAX_FLOAT, "recovery"),
    # gravity as the planner writes it, (0, 0, -g), g > 0: sample() divides by the thrust
    (("gravity",), [0.0, 0.0, 0.0], "gravity"),
    (("gravity",), [0.0, 0.0, 9.80665], "gravity"),
    (("gravity",), [1.0, 0.0, -9.80665], "gravity"),
    (("gravity",), [0.0, 0.0, -5e-324], "gravity"),    # g² underflows to 0
    (("gravity",), [0.0, 0.0, -1e300], "gravity"),     # g² overflows
    # a feasible plan's rotor thrusts within what it was certified for: [0, thrust_max]
    (("feedforward_rotor_thrusts", 5, 1), -1.0, "feedforward_rotor_thrusts[5][1]"),
    (("feedforward_rotor_thrusts", 5, 1), 1e308, "feedforward_rotor_thrusts[5][1]"),
    (("feedforward_rotor_thrusts", 0, 2), lambda f: 25.0, "feedforward_rotor_thrusts[0][2]"),
    (("hover_rotor_thrusts", 3), 21.0, "hover_rotor_thrusts[3]"),
    (("hover_rotor_thrusts", 0), -0.5, "hover_rotor_thrusts[0]"),
    (("feedforward_time",), DELETE, "feedforward_time"),
]


def test_there_are_many_tamperings():
    assert len(TAMPERED) >= 69


@pytest.mark.parametrize("path, value, field", TAMPERED,
                         ids=[f"{'.'.join(map(str, p))}-{i}" for i, (p, _, _) in enumerate(TAMPERED)])
def test_tampered_document_is_refused_naming_the_field(document, path, value, field):
    doc = _set(document, path, value)
    with pytest.raises(ValueError) as info:
        SwingPlan.from_dict(doc)
    message = str(info.value)
    assert message.startswith(field), (message, field)
    # and through JSON text the same (NaN and inf as JSON's non-standard literals)
    with pytest.raises(ValueError, match="^" + field.replace("[", r"\[").replace("]", r"\]")
                       .replace(".", r"\.")):
        SwingPlan.from_json(json.dumps(doc))


@pytest.mark.parametrize("text, match", [
    ("{}", r"^status: missing from the plan"),
    ("[]", r"^plan: must be a JSON object"),
    ("null", r"^plan: must be a JSON object"),
    ("{not json", r"^text: not valid JSON"),
    (b"\xff\xfe", r"^text: not valid JSON"),
])
def test_documents_that_are_not_plans(text, match):
    with pytest.raises(ValueError, match=match):
        SwingPlan.from_json(text)


def test_nan_coefficient_no_longer_flies(document):
    """The case of the issue: a NaN coefficient with status "ok" gave NaN references."""
    text = json.dumps(document).replace(json.dumps(document["approach"]["alpha"][1]), "NaN", 1)
    assert "NaN" in text
    with pytest.raises(ValueError, match=r"^approach\.alpha\[1\]: must be finite, got nan"):
        SwingPlan.from_json(text)


def test_a_huge_duration_is_refused_not_an_overflow_error(document):
    """A plan that holds still for 1e300 s passes the joins; its cost integral's T**k raised
    OverflowError (float ** does; * gives inf) instead of the ValueError naming the field."""
    hold = {"v0": [0.0] * 3, "a0": [0.0] * 3, "alpha": [0.0] * 3, "beta": [0.0] * 3,
            "gamma": [0.0] * 3, "cost": 0.0}
    doc = dict(document, hit_time=1e300, duration=1e300, cost=0.0)
    doc["approach"] = dict(hold, p0=document["approach"]["p0"], duration=1e300)
    doc["recovery"] = dict(hold, p0=document["approach"]["p0"], duration=0.0)
    with pytest.raises(ValueError, match=r"^approach\.cost: 0\.0, but its coefficients give inf"):
        SwingPlan.from_dict(doc)


def test_every_field_has_a_rule():
    """The table covers SwingPlan exactly: a new field needs a row (and gets validated)."""
    import dataclasses

    assert [f.name for f in FIELDS] == [f.name for f in dataclasses.fields(SwingPlan)]


@pytest.mark.parametrize("ball, start, kwargs", [
    ((1.8, 0.6, 1.6), START, dict(start_yaw=None)),
    ((1.5, 0.5, 0.3), START, dict(start_yaw=None)),                 # infeasible: the floor
    ((40.0, 0.0, 1.6), START, dict(start_yaw=None)),                # out of reach
    ((1.2, 0.3, 1.5), (0.0, 0.0, 1.5), dict(start_yaw=0.0, start_velocity=(0.5, 0.0, 0.0))),
    ((1.5, -0.5, 1.4), (0.2, 0.1, 1.3), dict(start_yaw=None, hit_direction=(1.0, -0.2, 0.1))),
])
def test_planner_documents_are_accepted_and_round_trip(model, ball, start, kwargs):
    plan = plan_swing(model, start, ball, candidates=600, seed=1, threads=1, **kwargs)
    text = plan.to_json()
    again = SwingPlan.from_json(text)
    assert again.to_json() == text
    for t in np.linspace(-0.5, plan.duration + 1.0, 23):
        a, b = plan.sample(t), again.sample(t)
        for x, y in zip(a, b):
            assert np.array_equal(np.asarray(x), np.asarray(y))


def test_a_document_without_the_new_optional_fields_still_loads(document):
    """Plans written before robot_mass / joint_names existed (or without the optional fields)."""
    doc = dict(document)
    for name in [f.name for f in FIELDS if f.optional]:
        doc.pop(name)
    plan = SwingPlan.from_dict(doc)
    assert plan.feasible and plan.joint_names == [] and math.isnan(plan.robot_mass)


@pytest.mark.parametrize("t, match", [
    ("1.0", r"^t must be numeric, got a string '1.0'"),
    (True, r"^t must be a real number or array, got a boolean"),
    (None, r"^t must be a real number, got None"),
    (np.array([0.5]), r"^t must be a scalar, got shape \(1,\)"),
    (math.nan, r"^t: must be finite, got nan"),
    (np.float32("inf"), r"^t: must be finite, got inf"),
])
def test_sample_refuses_what_is_not_a_time(feasible, t, match):
    """A string or boolean was read as a time (float("1.0"), float(True)); None and arrays
    raised TypeError."""
    with pytest.raises(ValueError, match=match):
        feasible.sample(t)


@pytest.mark.parametrize("times, match", [
    ([0.1, math.nan], r"^times: must be finite, got times\[1\] = nan"),
    ([math.inf], r"^times: must be finite"),
    (0.5, r"^times: must be a list of times \(N,\)"),         # was TypeError (len())
    (np.ones((2, 2)), r"^times: must be a list of times \(N,\)"),  # was IndexError
    (["1.0"], r"^times must be a real number or array, got a string"),
    ([True], r"^times must be a real number or array, got a boolean"),
])
def test_sample_many_refuses_what_are_not_times(feasible, times, match):
    """NaN times gave NaN rows silently (no phase holds them), strings and booleans were read
    as times."""
    with pytest.raises(ValueError, match=match):
        feasible.sample_many(times)


def test_sample_takes_the_numbers_it_took(feasible):
    for t in (0.3, np.float64(0.3), np.float32(0.3), 1, np.int64(1)):
        assert np.array_equal(feasible.sample(t).cog_position, feasible.sample(float(t)).cog_position)
    many = feasible.sample_many(np.float32([0.3, 1.0]))
    assert np.array_equal(many["q"], feasible.sample_many([float(np.float32(0.3)), 1.0])["q"])


def test_every_racket_segment_joins_the_one_before(feasible, document):
    """A wrong coefficient in a segment after the first loaded as 'ok' and was flown: the joins
    of the racket (angle and rate) and of the free yaw (angle) are checked against each other,
    evaluated from the coefficients (the planner's own plans pass)."""
    segments = document["racket"]["segments"]
    moving = [i for i, s in enumerate(segments) if i > 0 and len(s["coefficients"]) > 1]
    assert moving, "the plan's racket has moving segments after the first"
    for i in moving:
        for k, shift in ((0, 0.05), (1, 0.5)):          # the start angle, the start rate
            doc = copy.deepcopy(document)
            doc["racket"]["segments"][i]["coefficients"][k] += shift
            with pytest.raises(ValueError, match=rf"^racket\.segments\[{i}\]: starts at angle"):
                SwingPlan.from_dict(doc)
    free = document["yaw_plan"]["free"]["segments"]
    assert len(free) > 2      # a hold, the kick's settle, a hold: change the middle one
    doc = copy.deepcopy(document)
    doc["yaw_plan"]["free"]["segments"][1]["coefficients"][0] += 0.1
    with pytest.raises(ValueError, match=r"^yaw_plan\.free\.segments\["):
        SwingPlan.from_dict(doc)
    assert SwingPlan.from_dict(copy.deepcopy(document)).feasible


def test_a_plan_of_a_moving_start_and_a_thrown_ball_loads(model):
    """The joins of a braked racket (a replan from a moving racket) and of a kicked yaw pass."""
    from aerialswing.planning import Planner, PlannerSettings, PlannerState, SamplingSettings

    planner = Planner(model, PlannerSettings(sampling=SamplingSettings(candidates=800, threads=1)))
    q = np.array(model.default_q, dtype=float)
    state = PlannerState(START, yaw=0.3, joint_angles=q, racket_rate=1.5)
    plan = planner.plan(state, (1.8, 0.6, 1.6), seed=3)
    assert plan.feasible and plan.racket.segments[0].name == "brake"
    assert SwingPlan.from_json(plan.to_json()).feasible


def test_a_plan_that_falls_freely_for_an_instant_is_refused(feasible):
    """The attitude is the thrust's direction: where a − g vanishes it is undefined, and a crafted
    plan falling freely at one instant made ``sample`` divide by zero there. The thrust of a
    feasible plan's approach and recovery is certified above MIN_PLAN_THRUST (first principles:
    a quintic whose acceleration passes through g at t = T/2 exactly)."""
    from aerialswing.planning.plan import Polynomial
    from aerialswing.planning.plan_schema import MIN_PLAN_THRUST, _thrust

    g = [0.0, 0.0, -9.80665]
    T = 1.0
    # a(t) = a0 + γ t + β t²/2 with a0 = (1, 0, g_z + 1), β = 0, γ = -2 (a0 - g)/T: a(T/2) = g
    a0 = [1.0, 0.0, g[2] + 1.0]
    gamma = [-2.0 * (a - b) / T for a, b in zip(a0, g)]
    falling = Polynomial(p0=[0.0, 0.0, 1.5], v0=[0.0] * 3, a0=a0, alpha=[0.0] * 3, beta=[0.0] * 3,
                         gamma=gamma, duration=T)
    accel = [a + c * T / 2 for a, c in zip(a0, gamma)]
    assert np.allclose(accel, g)                              # it does fall freely at T/2
    plan = {"status": "ok", "approach": falling, "recovery": feasible.recovery, "gravity": g}
    with pytest.raises(ValueError, match=r"^approach: its thrust ‖a − g‖ is not certified above"):
        _thrust(plan)
    ok = {"status": "ok", "approach": feasible.approach, "recovery": feasible.recovery, "gravity": g}
    _thrust(ok)                                               # the planner's own plan passes
    assert MIN_PLAN_THRUST < 3.8                              # far below the certified thrust box
