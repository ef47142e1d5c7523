"""A plan document from outside (``plan.json``): every field checked before a ``SwingPlan`` is built.

A plan crosses process boundaries (files, a ROS 2 node), so ``SwingPlan.from_dict`` /
``from_json`` treat it as untrusted input: a document that is not exactly what the planner
writes raises ``ValueError`` naming the field (``approach.alpha[1]: must be finite, got nan``),
and the controller never flies NaN references or coefficients that disagree with the plan's own
end states.

Table-driven, so that a new field is one row:

- ``FIELDS``: every top-level field, its rule (type, shape, finiteness, range) and whether the
  document may omit it (then the dataclass default applies). Unknown fields are an error.
- ``CONSISTENCY``: the checks across fields (times in order, 0 <= hit_time <= duration, the racket
  joint exists, the approach's coefficients reproduce the recovery's start state and the stored
  cost, the feed-forward table's shape), each naming the field it blames.

``check_plan_fits`` is the other half: a valid plan is refused for a scenario it was not made for
(another ball, start or robot).

Why hand-written rather than a JSON-Schema library: most checks are numerical (a polynomial
evaluated at its end, an integral), which a schema cannot express, and the error must name the
field in the project's style.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

from ..primitives._validate import show

#: relative (and absolute, in SI units) tolerance of the numerical consistency checks: the
#: planner's own values agree to ~1e-15 relative; a changed coefficient moves them far more
TOLERANCE = 1e-9
#: how far a plan's ball and start may be from the scenario's (m)
POSITION_TOLERANCE = 1e-6

_MISSING = object()


class Field(NamedTuple):
    name: str
    rule: Callable[[str, object], object]   # (field path, JSON value) -> constructor value
    optional: bool = False                  # may be absent (the dataclass default applies)


# ---- rules for single values ----------------------------------------------------------------------
def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _plain(value):
    """numpy scalars and arrays (a plan built in Python, then ``to_dict``) as plain Python."""
    tolist = getattr(value, "tolist", None)
    return tolist() if tolist is not None and not isinstance(value, (list, tuple)) else value


def number(*, minimum: float | None = None, null=_MISSING, nan: bool = False, inf: bool = False):
    """A JSON number; ``null`` (None) becomes ``null`` when given (how ``to_dict`` writes NaN/inf)."""
    def rule(path, value):
        value = _plain(value)
        if value is None and null is not _MISSING:
            return null
        if not _is_number(value):
            raise ValueError(f"{path}: must be a number, got {show(value)}")
        try:
            x = float(value)
        except OverflowError:
            raise ValueError(f"{path}: too large for a float, got {show(value)}") from None
        if (math.isnan(x) and not nan) or (math.isinf(x) and not inf):
            raise ValueError(f"{path}: must be finite, got {x!r}")
        if minimum is not None and x < minimum:
            raise ValueError(f"{path}: must be >= {minimum!r}, got {x!r}")
        return x
    return rule


def integer(*, minimum: int | None = None):
    def rule(path, value):
        value = _plain(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{path}: must be an integer, got {show(value)}")
        if minimum is not None and value < minimum:
            raise ValueError(f"{path}: must be >= {minimum}, got {value}")
        return value
    return rule


def text(path, value):
    if not isinstance(value, str):
        raise ValueError(f"{path}: must be a string, got {show(value)}")
    return value


def _sequence(path, value, length: int | None):
    value = _plain(value)
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"{path}: must be a list, got {show(value)}")
    if length is not None and len(value) != length:
        raise ValueError(f"{path}: must have {length} entries, got {len(value)}")
    return value


def vector(length: int | None = None, *, null_is_nan: bool = False, ordered: bool = False):
    """A list of finite numbers (``null`` entries are NaN where ``null_is_nan``)."""
    entry = number(null=math.nan, nan=True) if null_is_nan else number()

    def rule(path, value):
        out = [entry(f"{path}[{i}]", x) for i, x in enumerate(_sequence(path, value, length))]
        if ordered:   # non-decreasing: the hit time appears twice (approach end, recovery start)
            for i in range(1, len(out)):
                if out[i] < out[i - 1]:
                    raise ValueError(f"{path}: must be sorted, but [{i - 1}] = "
                                     f"{out[i - 1]!r} > [{i}] = {out[i]!r}")
        return out
    return rule


def matrix(*, null_is_nan: bool = False):
    """A list of rows of numbers, all rows of one length."""
    row_rule = vector(null_is_nan=null_is_nan)

    def rule(path, value):
        rows = [row_rule(f"{path}[{i}]", r) for i, r in enumerate(_sequence(path, value, None))]
        for i, r in enumerate(rows):
            if len(r) != len(rows[0]):
                raise ValueError(f"{path}[{i}]: has {len(r)} entries, row 0 has {len(rows[0])}")
        return rows
    return rule


def counts(path, value):
    if not isinstance(value, dict):
        raise ValueError(f"{path}: must be an object of counts, got {show(value)}")
    check = integer(minimum=0)
    return {text(f"{path} key", k): check(f"{path}[{k!r}]", v) for k, v in value.items()}


def mapping(path, value):
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise ValueError(f"{path}: must be an object with string keys, got {show(value)}")
    return dict(value)


def _object(path, value, rules: dict, optional=()):
    """A JSON object with exactly the keys of ``rules`` (those in ``optional`` may be absent)."""
    if not isinstance(value, dict):
        raise ValueError(f"{path}: must be an object, got {show(value)}")
    unknown = sorted(set(value) - set(rules), key=str)
    if unknown:
        raise ValueError(f"{path}: unknown field {unknown[0]!r}")
    out = {}
    for key, rule in rules.items():
        if key not in value:
            if key in optional:
                continue
            raise ValueError(f"{path}.{key}: missing")
        out[key] = rule(f"{path}.{key}", value[key])
    return out


_VEC3 = vector(3)
_POLYNOMIAL_RULES = {"p0": _VEC3, "v0": _VEC3, "a0": _VEC3, "alpha": _VEC3, "beta": _VEC3,
                     "gamma": _VEC3, "duration": number(minimum=0.0),
                     "cost": number(minimum=0.0)}


def polynomial(path, value):
    from .plan import Polynomial

    return Polynomial(**_object(path, value, _POLYNOMIAL_RULES, optional=("cost",)))


_SEGMENT_RULES = {"start": number(), "end": number(), "coefficients": vector(), "name": text}


def joint_trajectory(path, value):
    from .swing_joint import JointTrajectory, Segment

    data = _object(path, value, {"segments": lambda p, v: _sequence(p, v, None)})
    segments = []
    for i, raw in enumerate(data["segments"]):
        where = f"{path}.segments[{i}]"
        s = _object(where, raw, _SEGMENT_RULES)
        if not s["coefficients"]:
            raise ValueError(f"{where}.coefficients: must not be empty")
        if s["end"] < s["start"]:
            raise ValueError(f"{where}: end {s['end']!r} < start {s['start']!r}")
        if segments and s["start"] < segments[-1].end - TOLERANCE:
            raise ValueError(f"{where}.start: {s['start']!r} is before the end of segment "
                             f"{i - 1} ({segments[-1].end!r}): segments must be in time order")
        segments.append(Segment(s["start"], s["end"], s["coefficients"], s["name"]))
    if not segments:
        raise ValueError(f"{path}.segments: must not be empty")
    return JointTrajectory(segments)


def yaw_plan(path, value):
    """The plan's yaw (``planning/yaw.py``): the free yaw's segments and the coupling Φ; ``null``
    for a yaw held fixed."""
    from .yaw import YawCoupling, YawPlan

    if value is None:
        return None
    data = _object(path, value, {"free": joint_trajectory, "coupling": lambda p, v: _object(
        p, v, {"phi": vector(), "center": number(), "scale": number(minimum=0.0),
               "fit_error": number(minimum=0.0)}, optional=("fit_error",))})
    c = data["coupling"]
    if not c["phi"]:
        raise ValueError(f"{path}.coupling.phi: must not be empty")
    if c["scale"] <= 0.0:
        raise ValueError(f"{path}.coupling.scale: must be > 0, got {c['scale']!r}")
    return YawPlan(data["free"], YawCoupling(tuple(c["phi"]), c["center"], c["scale"],
                                             c.get("fit_error", 0.0)))


def gravity(path, value):
    """(0, 0, -g) with g > 0, as the planner writes it (``GRAVITY``, or the model's own g, which
    ``robot.params`` requires positive): ``sample`` divides by the thrust's length, which a
    sideways, upward, zero or under/overflowing g (g² not a positive float) breaks or bends."""
    g = vector(3)(path, value)
    if g[0] != 0.0 or g[1] != 0.0 or not (g[2] < 0.0 and 0.0 < g[2] * g[2] < math.inf):
        raise ValueError(f"{path}: must point straight down, (0, 0, -g) with g > 0 (g² a "
                         f"positive float), got {show(g)}")
    return g


def sweet_spot(path, value):
    entry = vector(3, null_is_nan=True)
    rows = _sequence(path, value, 3)
    return tuple(entry(f"{path}[{i}]", v) for i, v in enumerate(rows))


#: every field of a plan document, in ``SwingPlan``'s order
FIELDS = (
    Field("status", text),
    Field("hit_time", number(minimum=0.0)),
    Field("duration", number(minimum=0.0)),
    Field("yaw", number()),
    Field("joint_angles", vector()),
    Field("racket_joint", integer(minimum=0)),
    Field("approach", polynomial),
    Field("recovery", polynomial),
    Field("racket", joint_trajectory),
    Field("sweet_spot_at_hit", sweet_spot),
    Field("ball_position", vector(3)),
    Field("hit_direction", vector(3)),
    Field("rejections", counts),
    Field("candidates", integer(minimum=0)),
    Field("feasible_candidates", integer(minimum=0)),
    Field("selected", integer(minimum=-1)),
    Field("cost", number(minimum=0.0, null=math.inf, inf=True)),
    Field("planning_time", number(minimum=0.0)),
    Field("seed", integer(minimum=0)),
    Field("feedforward_time", vector(ordered=True)),
    Field("feedforward_rotor_thrusts", matrix(null_is_nan=True)),   # NaN: singular, infeasible
    Field("hover_rotor_thrusts", vector(null_is_nan=True), optional=True),
    Field("gravity", gravity, optional=True),
    Field("message", text, optional=True),
    Field("hit_speed", number(null=math.nan, nan=True), optional=True),
    Field("hit_speed_target", number(minimum=0.0), optional=True),
    Field("details", mapping, optional=True),
    Field("robot_mass", number(minimum=0.0, null=math.nan, nan=True), optional=True),
    Field("joint_names", lambda p, v: [text(f"{p}[{i}]", x) for i, x in
                                       enumerate(_sequence(p, v, None))], optional=True),
    Field("thrust_max", vector(), optional=True),
    Field("yaw_plan", yaw_plan, optional=True),
    Field("hit_yaw", number(null=math.nan, nan=True), optional=True),
    Field("final_yaw", number(null=math.nan, nan=True), optional=True),
)


# ---- checks across fields --------------------------------------------------------------------
def _close(a: float, b: float, scale: float = 1.0) -> bool:
    """a and b agree to TOLERANCE relative to the larger of them; never for a non-finite one (a
    coefficient of 1e308 overflows the end state to inf, and inf is within inf of inf)."""
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(scale)):
        return False
    return abs(a - b) <= TOLERANCE * max(1.0, abs(a), abs(b), scale)


def _times(plan: dict) -> None:
    if plan["hit_time"] > plan["duration"]:
        raise ValueError(f"hit_time: must be <= duration, got {plan['hit_time']!r} > "
                         f"{plan['duration']!r}")
    times = plan["feedforward_time"]
    if not times:
        raise ValueError("feedforward_time: must not be empty")
    if times[0] < -TOLERANCE or (plan["status"] == "ok" and times[-1] > plan["duration"] + TOLERANCE):
        raise ValueError(f"feedforward_time: must lie in [0, duration = {plan['duration']!r}], "
                         f"got {times[0]!r} .. {times[-1]!r}")


def _joints(plan: dict) -> None:
    n = len(plan["joint_angles"])
    if plan["racket_joint"] >= n:
        raise ValueError(f"racket_joint: no joint {plan['racket_joint']} among the {n} "
                         "joint_angles")
    names = plan.get("joint_names")
    if names and len(names) != n:
        raise ValueError(f"joint_names: {len(names)} names for {n} joint_angles")


def _rotors(plan: dict) -> None:
    table, times = plan["feedforward_rotor_thrusts"], plan["feedforward_time"]
    if len(table) != len(times):
        raise ValueError(f"feedforward_rotor_thrusts: {len(table)} rows for {len(times)} "
                         "feedforward_time entries")
    hover = plan.get("hover_rotor_thrusts")
    if hover and table and len(table[0]) != len(hover):
        raise ValueError(f"feedforward_rotor_thrusts: {len(table[0])} rotors per row, "
                         f"hover_rotor_thrusts has {len(hover)}")
    certified = plan.get("thrust_max")
    if certified and table and len(certified) != len(table[0]):
        raise ValueError(f"thrust_max: {len(certified)} rotors, feedforward_rotor_thrusts has "
                         f"{len(table[0])} per row")
    if certified and min(certified) <= 0.0:
        raise ValueError(f"thrust_max: must be positive, got {certified!r}")
    if plan["status"] == "ok":
        for name, rows in (("feedforward_rotor_thrusts", table), ("hover_rotor_thrusts", [hover or []])):
            if not all(math.isfinite(x) for row in rows for x in row):
                raise ValueError(f"{name}: must be finite in a plan with status 'ok'")
            _certified_thrusts(name, rows, certified)


def _certified_thrusts(name: str, rows, certified) -> None:
    """A feasible plan's rotor thrusts lie in [0, thrust_max] (the whole-body check certified
    them between the model's thrust_min, >= 0 by ``robot.params``, and its thrust_max, which
    the plan records; no bound above where it does not)."""
    for k, row in enumerate(rows):
        for i, x in enumerate(row):
            top = certified[i] * (1.0 + TOLERANCE) if certified else math.inf
            if not -TOLERANCE <= x <= top:
                where = f"{name}[{k}][{i}]" if name.startswith("feed") else f"{name}[{i}]"
                raise ValueError(f"{where}: {x!r} N is outside [0, thrust_max = "
                                 f"{certified[i] if certified else math.inf!r}] N in a plan "
                                 "with status 'ok'")


def _counts(plan: dict) -> None:
    n = plan["candidates"]
    if plan["feasible_candidates"] > n:
        raise ValueError(f"feasible_candidates: {plan['feasible_candidates']} > candidates {n}")
    if plan["selected"] >= max(n, 1):
        raise ValueError(f"selected: {plan['selected']} is not one of the {n} candidates")
    if plan["status"] == "ok" and plan["selected"] < 0:
        raise ValueError("selected: a plan with status 'ok' must name its candidate (>= 0)")


def _jerk_cost(poly) -> float:
    """∫_0^T ‖γ + βt + αt²/2‖² dt in closed form (the core's cost)."""
    T = poly.duration
    total = 0.0
    try:
        for a, b, g in zip(poly.alpha, poly.beta, poly.gamma):
            # (g + b t + a t²/2)² = g² + 2gb t + (b² + ga) t² + ab t³ + a²/4 t⁴
            total += (g * g * T + g * b * T**2 + (b * b + g * a) * T**3 / 3.0
                      + a * b * T**4 / 4.0 + a * a * T**5 / 20.0)
    except OverflowError:   # T**k of a huge duration (float ** raises where * gives inf)
        return math.inf
    return total


def _motion(plan: dict) -> None:
    """A feasible plan's pieces join: the approach ends at the hit in the recovery's start state,
    the recovery ends at the plan's end, and the stored costs are those of the coefficients."""
    if plan["status"] != "ok":
        return
    approach, recovery = plan["approach"], plan["recovery"]
    if not _close(approach.duration, plan["hit_time"]):
        raise ValueError(f"approach.duration: {approach.duration!r} differs from hit_time "
                         f"{plan['hit_time']!r}")
    if not _close(recovery.duration, plan["duration"] - plan["hit_time"]):
        raise ValueError(f"recovery.duration: {recovery.duration!r} differs from duration - "
                         f"hit_time = {plan['duration'] - plan['hit_time']!r}")
    end = approach.evaluate_scalar(approach.duration)[:3]
    start = (recovery.p0, recovery.v0, recovery.a0)
    for name, got, want in zip(("p0", "v0", "a0"), start, end):
        scale = max(abs(x) for x in (*got, *want))
        if not all(_close(g, w, scale) for g, w in zip(got, want)):
            raise ValueError(f"approach: its coefficients end at {name[0]} = {show(list(want))} "
                             f"at the hit, but recovery.{name} = {show(list(got))}")
    for name, poly in (("approach", approach), ("recovery", recovery)):
        cost = _jerk_cost(poly)
        if not _close(cost, poly.cost, 1e3 * max(1.0, cost)):   # cancellation in the integral
            raise ValueError(f"{name}.cost: {poly.cost!r}, but its coefficients give {cost!r}")
    if not _close(plan["cost"], approach.cost):
        raise ValueError(f"cost: {plan['cost']!r} differs from approach.cost {approach.cost!r}")
    end = recovery.evaluate_scalar(recovery.duration)
    if max(abs(x) for x in (*end[1], *end[2])) > 1e-6:
        raise ValueError(f"recovery: must end in hover, but ends at v = {show(list(end[1]))}, "
                         f"a = {show(list(end[2]))}")
    spot = plan["sweet_spot_at_hit"]
    if not all(math.isfinite(x) for row in spot for x in row):
        raise ValueError("sweet_spot_at_hit: must be finite in a plan with status 'ok'")
    gap = math.dist(spot[0], plan["ball_position"])
    if gap > POSITION_TOLERANCE:
        raise ValueError(f"ball_position: {show(plan['ball_position'])} is {gap:.3g} m from "
                         f"the planned sweet spot at the hit {show(spot[0])}")
    q0 = plan["racket"].evaluate_scalar(0.0)[0]
    racket = plan["joint_angles"][plan["racket_joint"]]
    if not _close(q0, racket):
        raise ValueError(f"racket: starts at {q0!r} rad, but joint_angles[{plan['racket_joint']}]"
                         f" = {racket!r}")


def _yaw(plan: dict) -> None:
    """A feasible plan's yaw starts at ``yaw`` and ends at ``final_yaw`` (its racket at rest)."""
    yaw = plan.get("yaw_plan")
    if plan["status"] != "ok" or yaw is None:
        return
    racket = plan["racket"]
    q0 = racket.evaluate_scalar(0.0)
    start = yaw.state(0.0, *q0)[0]
    if not _close(start, plan["yaw"]):
        raise ValueError(f"yaw_plan: starts at yaw {start!r}, but yaw = {plan['yaw']!r}")
    final = plan.get("final_yaw", math.nan)
    if math.isfinite(final):
        end_time = max(plan["duration"], racket.end_time, yaw.free.end_time) + 1.0
        end = yaw.state(end_time, *racket.evaluate_scalar(end_time))[0]
        if not _close(end, final):
            raise ValueError(f"final_yaw: {final!r}, but yaw_plan ends at {end!r}")


#: the least thrust (mass-normalised, ‖a − g‖, m/s²) a feasible plan's approach and recovery
#: must keep, certified: the attitude is the thrust's direction, undefined where it vanishes
#: (``sample`` divided by zero in a crafted plan that falls freely for an instant); the planner's
#: own plans keep the certified thrust box, ≥ 3.8 m/s² for Hydrus
MIN_PLAN_THRUST = 0.1


def _thrust(plan: dict) -> None:
    """A feasible plan's approach and recovery never fall freely: ‖a − g‖ ≥ ``MIN_PLAN_THRUST``
    over each, by the primitives' certified check."""
    if plan["status"] != "ok":
        return
    from aerialswing import primitives as prim
    from .plan import GRAVITY

    gravity = plan.get("gravity", GRAVITY)
    limits = prim.Limits(thrust=(MIN_PLAN_THRUST, 1e6))
    for name in ("approach", "recovery"):
        poly = plan[name]
        if not poly.duration > 0.0:
            continue
        batch = prim.Batch(poly.p0, poly.v0, poly.a0, poly.alpha, poly.beta, poly.gamma,
                           poly.duration, gravity=tuple(gravity))
        status, witness = batch.check(limits)
        if int(status[0]) != int(prim.Status.FEASIBLE):
            raise ValueError(f"{name}: its thrust ‖a − g‖ is not certified above "
                             f"{MIN_PLAN_THRUST} m/s² ({prim.Status(int(status[0])).name.lower()} "
                             f"at t = {float(witness[0]):.4g} s): no attitude there")


def _piece_ends(segment) -> tuple:
    """(angle, rate) of one segment at its start and at its end (q = Σ c_k (t − start)^k)."""
    c, tau = segment.coefficients, segment.end - segment.start
    angle = rate = 0.0
    for k in range(len(c) - 1, -1, -1):        # Horner, the rate with it
        rate = rate * tau + angle
        angle = angle * tau + c[k]
    return (c[0], c[1] if len(c) > 1 else 0.0), (angle, rate)


def _joins(plan: dict) -> None:
    """A feasible plan's racket joint is continuous in angle and rate where its segments meet (the
    profile's acceleration is continuous too: ``swing_joint``), and its free yaw in angle (the
    rate jumps at the hit by design: the ball's kick). A wrong coefficient in any segment but the
    first would otherwise be flown."""
    if plan["status"] != "ok":
        return
    yaw = plan.get("yaw_plan")
    for name, trajectory, rate_too in (("racket", plan["racket"], True),
                                       ("yaw_plan.free", None if yaw is None else yaw.free, False)):
        if trajectory is None:
            continue
        segments = trajectory.segments
        for i in range(len(segments) - 1):
            _, (angle, rate) = _piece_ends(segments[i])
            (angle_next, rate_next), _ = _piece_ends(segments[i + 1])
            if not _close(angle, angle_next) or (rate_too and not _close(rate, rate_next)):
                raise ValueError(
                    f"{name}.segments[{i + 1}]: starts at angle {angle_next!r}, rate "
                    f"{rate_next!r}, but segment {i} ends at angle {angle!r}, rate {rate!r}")


def _direction(plan: dict) -> None:
    norm = math.sqrt(sum(x * x for x in plan["hit_direction"]))
    if abs(norm - 1.0) > 1e-6:
        raise ValueError(f"hit_direction: must be a unit vector, got norm {norm!r}")


#: the checks across fields, in order (each assumes the fields themselves passed ``FIELDS``)
CONSISTENCY = (_times, _joints, _rotors, _counts, _direction, _motion, _thrust, _yaw,
               _joins)


def parse(data) -> dict:
    """The keyword arguments of ``SwingPlan`` from a plan document, or ValueError naming the field."""
    if not isinstance(data, dict):
        raise ValueError(f"plan: must be a JSON object, got {show(data)}")
    known = {f.name for f in FIELDS}
    unknown = sorted((k for k in data if k not in known), key=str)
    if unknown:
        raise ValueError(f"plan: unknown field {unknown[0]!r}")
    out = {}
    for f in FIELDS:
        if f.name not in data:
            if not f.optional:
                raise ValueError(f"{f.name}: missing from the plan")
            continue
        out[f.name] = f.rule(f.name, data[f.name])
    for check in CONSISTENCY:
        check(out)
    return out


def validate(plan) -> None:
    """ValueError if a ``SwingPlan`` object (built in Python, perhaps changed) breaks a rule."""
    from .plan import SwingPlan

    if not isinstance(plan, SwingPlan):
        raise ValueError(f"plan: expected an aerialswing.planning.SwingPlan, got {show(plan)}")
    parse(plan.to_dict())


def check_plan_fits(plan, *, model, start_position, ball_position) -> None:
    """ValueError unless ``plan`` was made for this robot, start and ball (``simulate_swing``)."""
    validate(plan)
    ball = [float(x) for x in ball_position]
    if any(abs(a - b) > POSITION_TOLERANCE for a, b in zip(plan.ball_position, ball)):
        raise ValueError(f"plan: made for the ball at {show(plan.ball_position)}, not at "
                         f"{show(ball)}")
    start = [float(x) for x in start_position]
    if any(abs(a - b) > POSITION_TOLERANCE for a, b in zip(plan.approach.p0, start)):
        raise ValueError(f"plan: starts at {show(list(plan.approach.p0))}, not at the start "
                         f"position {show(start)}")
    names = list(model.joint_names)
    if plan.joint_names and list(plan.joint_names) != names:
        raise ValueError(f"plan: made for the joints {plan.joint_names}, this model has {names}")
    if len(plan.joint_angles) != len(names):
        raise ValueError(f"plan: {len(plan.joint_angles)} joint angles, this model has "
                         f"{len(names)} joints")
    mass = float(plan.robot_mass)
    if math.isfinite(mass) and abs(mass - model.mass) > TOLERANCE * max(1.0, model.mass):
        raise ValueError(f"plan: made for a robot of {mass!r} kg, this model weighs "
                         f"{model.mass!r} kg")
    gravity = [0.0, 0.0, -float(model.params["model"].get("gravity", 9.81))]
    if any(abs(a - b) > TOLERANCE * 10.0 for a, b in zip(plan.gravity, gravity)):
        raise ValueError(f"plan: made for gravity {show(list(plan.gravity))}, this model has "
                         f"{show(gravity)}")
    certified = [float(x) for x in plan.thrust_max]
    if certified and (len(certified) != len(model.rotors)
                      or any(c > f * (1.0 + TOLERANCE) for c, f in zip(certified, model.thrust_max))):
        raise ValueError(f"plan: certified for rotor thrusts up to {show(certified)} N, this robot "
                         f"gives {show([float(x) for x in model.thrust_max])} N (battery "
                         f"{model.battery_voltage} V): plan again for this battery")
    rotors = len(plan.feedforward_rotor_thrusts[0])
    if rotors != len(model.rotors):
        raise ValueError(f"plan: {rotors} rotor thrusts per row, this model has "
                         f"{len(model.rotors)} rotors")
    lo, hi = model.joint_position_min, model.joint_position_max
    for i, (name, q) in enumerate(zip(names, plan.joint_angles)):
        if not lo[i] - TOLERANCE <= q <= hi[i] + TOLERANCE:
            raise ValueError(f"joint_angles[{i}]: {q!r} rad is outside {name}'s range "
                             f"[{lo[i]!r}, {hi[i]!r}] rad of this model")
