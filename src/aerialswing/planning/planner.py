"""``Planner``: the swing planner as an object (issue 13 §4), and ``plan_swing``, its one-call form.

``Planner(model, settings)`` owns what a plan builds before it samples — the robot geometry,
the yaw coupling, the racket budget, the certified limit sets, the candidate verifier, the
workspaces (``store.SetupStore``) — and ``planner.plan(state, ball)`` plans from a
``PlannerState`` to a ball that is either a fixed position (3,) or a ``BallPrediction`` (a thrown
ball: ``planning/thrown.py``). Replanning at 50 Hz is calling ``plan`` again with the reference
state of the plan being flown at the moment the new one takes effect (``PlannerState.from_plan``).

``plan_swing(model, start_position, ball_position, ...)`` is a thin wrapper: it builds a fresh
``Planner`` for one fixed ball and plans once. The plans are the same, bit for bit (tests); a
caller that plans often (a sweep, a replanning loop, a benchmark) keeps one ``Planner`` and
saves the set-up (a few ms per call).

Settings are copied when the planner is made (``copy.deepcopy``): changing a ``PlannerLimits``
in place afterwards does not change the planner; make a new one. The planner also builds its
model's geometry and yaw coupling then, so a model the planner cannot use (a racket whose CoG
does not turn rigidly with it, ...) raises its ``ValueError`` when the planner is made, not at
the first plan.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import MutableMapping
from dataclasses import dataclass, fields

import numpy as np

from ..perception.prediction import BallPrediction
from .plan import SwingPlan
from ..primitives._validate import check_ranges, entries_in_range, integer, ranges_doc, show
from .problem import (MAX_DURATION, TENNIS_BALL_MASS, TENNIS_BALL_RADIUS, WORLD_RANGE, Arena, Obstacles,
                      PlannerLimits, SamplingSettings, _named, finite, positive, robot_model, vector3, yaw_or_none)
from .selection import (HIT_SPEED_BAND, HIT_SPEED_TARGET, MAX_YAW_EXCURSION, _norm,
                        plan_fixed_ball, racket_joint_index)
from .state import STATE_RANGES, PlannerState
from .store import SetupStore
from .thrown import plan_thrown_ball

#: thrown ball: a hit is only planned where the prediction's largest position σ is at most this
#: share of the racket head's radius (the sweet spot then lies on the ball's 1-σ cloud)
BALL_SIGMA_FRACTION = 0.5
#: thrown ball: spacing of the candidate hit times over the window (s)
HIT_TIME_STEP = 0.02
#: the finest spacing taken (s): the window is a grid over the prediction's horizon (≈ 2.6 s), and
#: a step of 1e-9 s asked for a 15 GB grid (MemoryError), 5e-324 s overflowed its count
MIN_HIT_TIME_STEP = 1e-3
#: thrown ball: hit slots planned at most (they share one set-up; each costs its own draw and
#: certified check of its share of the candidates, ≈ 0.5 ms)
MAX_HIT_SLOTS = 6


@dataclass
class PlannerSettings:
    """Everything but the state and the ball (validated when made; the names and meanings of
    ``plan_swing``'s keywords, see there). For a thrown ball (``BallPrediction``):
    ``hit_direction`` None means back where the ball came from (opposite its horizontal
    velocity at the hit, level); ``ball_sigma_fraction``, ``hit_time_step`` and
    ``max_hit_slots`` shape the window of hit times (``planning/thrown.py``)."""

    hit_direction: object = None
    normal_tolerance: float = math.radians(10.0)
    ball_radius: float = TENNIS_BALL_RADIUS
    ball_mass: float = TENNIS_BALL_MASS
    ball_clearance: float = 0.02
    recovery_position: object = None
    obstacles: Obstacles | None = None
    limits: PlannerLimits | None = None
    sampling: SamplingSettings | None = None
    swing_torque_fraction: float = 0.5
    hit_speed_target: float = HIT_SPEED_TARGET
    hit_speed_band: float = HIT_SPEED_BAND
    arena: Arena | None = None
    max_time_to_hit: float | None = None
    max_yaw_excursion: float = MAX_YAW_EXCURSION
    ball_sigma_fraction: float = BALL_SIGMA_FRACTION
    hit_time_step: float = HIT_TIME_STEP
    max_hit_slots: int = MAX_HIT_SLOTS

    def __post_init__(self) -> None:
        if self.hit_direction is not None:
            direction = vector3("hit_direction", self.hit_direction)
            if _norm(direction) == 0:
                raise ValueError("hit_direction: zero vector")
            self.hit_direction = direction
        for name, zero in (("normal_tolerance", True), ("ball_radius", True),
                           ("ball_mass", True), ("ball_clearance", True),
                           ("max_yaw_excursion", False), ("hit_speed_target", True),
                           ("hit_speed_band", False), ("ball_sigma_fraction", False),
                           ("hit_time_step", False)):
            setattr(self, name, positive(name, getattr(self, name), allow_zero=zero))
        if self.hit_time_step < MIN_HIT_TIME_STEP:
            raise ValueError(f"hit_time_step: must be at least {MIN_HIT_TIME_STEP:g} s, got "
                             f"{self.hit_time_step!r}")
        if self.recovery_position is not None:
            self.recovery_position = vector3("recovery_position", self.recovery_position)
        self._check_types()
        self.max_hit_slots = _hit_slots(self.max_hit_slots)
        self.swing_torque_fraction = positive("swing_torque_fraction", self.swing_torque_fraction)
        if self.swing_torque_fraction > 1.0:
            raise ValueError(f"swing_torque_fraction: a share of the racket servo's torque, in "
                             f"(0, 1], got {self.swing_torque_fraction!r}")
        if self.max_time_to_hit is not None:
            self.max_time_to_hit = positive("max_time_to_hit", self.max_time_to_hit)
        check_ranges(self, PLANNER_RANGES)
        if self.max_time_to_hit is not None:
            latest = self.max_time_to_hit
            self.sampling = SamplingSettings(**{**self.sampling.__dict__, "duration": (
                min(self.sampling.duration[0], 0.5 * latest), latest)})

    def _check_types(self) -> None:
        for name, kind, default in (("obstacles", Obstacles, Obstacles),
                                    ("limits", PlannerLimits, PlannerLimits),
                                    ("sampling", SamplingSettings, SamplingSettings)):
            value = getattr(self, name)
            if value is None:
                setattr(self, name, default())
            elif not isinstance(value, kind):
                where = "aerialswing.planning." if name == "obstacles" else ""
                raise ValueError(f"{name}: expected {where}{kind.__name__}, got "
                                 f"{type(value).__name__}")
        if self.arena is not None and not isinstance(self.arena, Arena):
            raise ValueError(f"arena: expected aerialswing.planning.Arena, got "
                             f"{type(self.arena).__name__}")


def _hit_slots(slots) -> int:
    """``max_hit_slots``: an integer in [1, MAX_HIT_SLOTS_LIMIT]."""
    if isinstance(slots, bool) or not isinstance(slots, (int, np.integer)) or slots < 1:
        raise ValueError(f"max_hit_slots: must be an integer >= 1, got {slots!r}")
    if slots > MAX_HIT_SLOTS_LIMIT:
        raise ValueError(f"max_hit_slots: must be at most {MAX_HIT_SLOTS_LIMIT} (more than a minute's "
                         f"window has at 1 ms), got {show(slots)}")
    return int(slots)


#: PlannerSettings' plausible ranges (field: low, high, unit, reason); ``max_hit_slots`` is an
#: integer in [1, MAX_HIT_SLOTS_LIMIT]
PLANNER_RANGES = {
    "normal_tolerance": (0.0, math.pi, "rad", "no two directions are further apart"),
    "ball_radius": (0.0, 0.5, "m", "a ball a racket hits; tennis 0.0335 m"),
    "ball_mass": (0.0, 1.0, "kg", "a ball a racket hits; tennis 0.057 kg"),
    "ball_clearance": (0.0, 1.0, "m", "the body's gap to the ball; default 0.02 m"),
    "swing_torque_fraction": (1e-3, 1.0, "", "a share of the racket servo's torque; below 1e-3 the "
                              "stroke's profile overflows"),
    "hit_speed_target": (0.0, 100.0, "m/s", "the fastest tennis serve is 73 m/s"),
    "hit_speed_band": (0.0, 100.0, "m/s", "the fastest tennis serve is 73 m/s"),
    "max_yaw_excursion": (0.0, 2 * math.pi, "rad", "a full turn"),
    "ball_sigma_fraction": (0.0, 10.0, "", "of the racket head's radius: 10 takes any prediction"),
    "hit_time_step": (MIN_HIT_TIME_STEP, 1.0, "s", "the window of a 2-s prediction"),
    "max_time_to_hit": (0.0, MAX_DURATION, "s", "a swing is planned seconds ahead; default 2 s"),
    "recovery_position": WORLD_RANGE,
}
#: the most hit slots asked for: more than the finest grid (1 ms) has in a minute's window
MAX_HIT_SLOTS_LIMIT = 100_000
PlannerSettings.__doc__ += ranges_doc(PLANNER_RANGES)


class Planner:
    """The swing planner of one robot model with fixed settings (see the module docstring)."""

    def __init__(self, model, settings: PlannerSettings | None = None):
        self.model = robot_model("model", model)
        if settings is None:
            settings = PlannerSettings()
        elif not isinstance(settings, PlannerSettings):
            raise ValueError(f"settings: expected PlannerSettings, got {type(settings).__name__}")
        self.settings = copy.deepcopy(settings)
        self.store = SetupStore(self.model)
        self._build_robot_setup()

    def _build_robot_setup(self) -> None:
        """The robot-only set-up of the model's own shape — its geometry and yaw coupling — built
        with the planner rather than by its first plan: a thrown ball's first replan paid
        ≈ 10 ms for them (a model without a racket has neither)."""
        model = self.model
        if model.params.get("racket", {}).get("joint") not in model.joint_names:
            return
        q = np.asarray(model.params["model"]["default_q"], dtype=float)
        joint = racket_joint_index(model)
        self.store.geometry(q, joint)
        self.store.coupling(q, joint)

    def plan(self, state: PlannerState, ball, *, seed: int | None = None,
             diagnostics: dict | None = None) -> SwingPlan:
        """A ``SwingPlan`` from ``state`` to ``ball``: a fixed position (3,) or a
        ``BallPrediction``. Its times run from 0 at ``state.time``. Infeasible: a plan with
        ``status`` naming what blocked it (the caller keeps its current plan). ``seed``: this
        plan's candidates' seed (default ``settings.sampling.seed``); ``diagnostics``: see
        ``plan_swing``."""
        clock = time.perf_counter()
        if not isinstance(state, PlannerState):
            raise ValueError(f"state: expected aerialswing.planning.PlannerState, got "
                             f"{type(state).__name__}")
        _diagnostics("diagnostics", diagnostics)
        settings = self.settings
        if seed is not None and seed != settings.sampling.seed:
            settings = copy.copy(settings)
            settings.sampling = _with_seed(settings.sampling, seed)
        if isinstance(ball, BallPrediction):
            return plan_thrown_ball(self.store, settings, state, ball, diagnostics, clock)
        ball = vector3("ball", ball)
        return plan_fixed_ball(self.store, settings, state, ball, diagnostics, clock)

    def clear_workspaces(self) -> None:
        """Free the candidates' buffers this planner keeps (``sampling.Workspaces``)."""
        self.store.workspaces.clear()


def _with_seed(sampling: SamplingSettings, seed) -> SamplingSettings:
    """A copy of ``sampling`` (validated when it was made) with ``seed``, only the seed checked
    (the same rule and message as ``SamplingSettings``): re-validating every field cost
    ≈ 0.05 ms a plan, and a replanning loop passes a seed to every plan."""
    out = copy.copy(sampling)
    out.seed = _named(integer, "seed", seed, minimum=0)
    return out


def plan_swing(model, start_position, ball_position, *, start_velocity=None,
               start_acceleration=None, start_yaw=None, start_yaw_rate=0.0,
               start_yaw_acceleration=0.0, joint_angles=None, candidates=None, seed=None,
               threads=None, sampling=None, diagnostics=None, **settings) -> SwingPlan:
    """Plan a tennis swing that hits the (fixed) ball at ``ball_position``: a fresh ``Planner``
    and one ``plan`` (see the module docstring).

    Parameters (SI units, world frame, z up)
    ----------
    model : the robot model (``aerialswing.robot.load_hydrus()``).
    start_position, start_velocity, start_acceleration : the CoG's current state (3,); velocity and
        acceleration default to 0 (hover).
    start_yaw, start_yaw_rate, start_yaw_acceleration : the body's yaw state at the start (rad,
        rad/s, rad/s²; the racket at rest). The yaw is planned (``planning/yaw.py``): the body
        turns against the racket, so the racket may use its servo's limits, and turns back when
        the racket returns to its start angle; a turning start is first brought to rest. The
        default None (the API and the CLI alike) lets the planner choose the start yaw that puts
        the racket mid-range at the hit — the robot turns to face the ball before the swing, as
        a player does — (then the robot must be at ``plan.yaw``, at rest in yaw, when the plan
        starts).
    joint_angles : current joint angles (racket last); default the model's ``default_q``. All
        joints but the racket stay at these angles.
    hit_direction : where the ball should go (3,); default horizontal from the start to the ball.
    normal_tolerance : largest angle between the racket face normal and ``hit_direction`` (rad).
    ball_radius, ball_clearance : the ball's radius and the gap kept between it and the body.
    ball_mass : the ball's mass (kg): its kick at the hit turns the body, and the plan's yaw
        (and so the controller) expects that turn and brakes it (``planning/yaw.py``).
    recovery_position : hover point after the hit; default: free x, y (where the robot stops
        most smoothly) at the start height.
    obstacles : ``Obstacles`` (spheres, boxes, half-spaces) for the whole robot.
    limits : ``PlannerLimits``; sampling : ``SamplingSettings``; ``candidates``, ``seed`` and
        ``threads`` override the matching sampling fields.
    swing_torque_fraction : share of the racket servo's torque given to the swing's acceleration.
    arena : ``Arena``; the CoG stays inside it over the whole flight (certified). Default
        ``Arena.around(start, ball)``: their box grown by 1.5 m horizontally, floor to 1 m above.
    max_time_to_hit : latest hit time (s); default ``sampling.duration[1]`` (2 s).
    max_yaw_excursion : largest deviation of the yaw from the start yaw over the plan (rad).
    hit_speed_target : sweet-spot speed along ``hit_direction`` at the hit (m/s) the selection
        asks for: among the feasible candidates, those predicted to reach it, cheapest first; if
        none does, those within ``hit_speed_band`` (m/s) of the fastest, cheapest first (then one
        band slower, and so on). 0 gives the paper's selection (the cheapest). See
        ``planning.hit_speed`` and docs/planning.md.
    diagnostics : optional dict; if given, the planner stores its working arrays there
        (``batch``, ``status``, ``normal_ok``, ``feasible``, ``verified``) for plots and studies.
        They are views of the planner's workspace, which stays alive while they are kept.

    Returns a ``SwingPlan``; ``status`` is "ok" or the name of the check that rejected most
    candidates. Invalid input raises ``ValueError`` naming the argument.
    """
    clock = time.perf_counter()
    model = robot_model("model", model)
    _diagnostics("diagnostics", diagnostics)
    known = {f.name for f in fields(PlannerSettings)} - {"ball_sigma_fraction", "hit_time_step",
                                                          "max_hit_slots"}
    unknown = set(settings) - known
    if unknown:
        raise TypeError(f"plan_swing() got unexpected keyword arguments {sorted(unknown)}")
    state = _start_state(model, start_position, start_velocity, start_acceleration, start_yaw,
                         start_yaw_rate, start_yaw_acceleration, joint_angles)
    ball = vector3("ball_position", ball_position)   # any finite ball: a far one is "out_of_reach"
    sampling = _sampling(sampling, candidates=candidates, seed=seed, threads=threads)
    # one plan: the settings need no private copy (``Planner`` makes one)
    return plan_fixed_ball(SetupStore(model), PlannerSettings(sampling=sampling, **settings), state,
                           ball, diagnostics, clock)


def _start_state(model, position, velocity, acceleration, yaw, yaw_rate, yaw_acceleration,
                 joint_angles) -> PlannerState:
    """``plan_swing``'s start arguments, checked under their names, as a ``PlannerState``."""
    p0 = vector3("start_position", position)
    v0 = np.zeros(3) if velocity is None else vector3("start_velocity", velocity)
    a0 = np.zeros(3) if acceleration is None else vector3("start_acceleration", acceleration)
    yaw = yaw_or_none("start_yaw", yaw)
    yaw_rate = finite("start_yaw_rate", yaw_rate)
    yaw_acceleration = finite("start_yaw_acceleration", yaw_acceleration)
    if yaw is None and (yaw_rate != 0.0 or yaw_acceleration != 0.0):
        raise ValueError("start_yaw: must be given with a nonzero start_yaw_rate or "
                         "start_yaw_acceleration (the planner chooses only a resting start yaw)")
    for name, value in (("position", p0), ("velocity", v0), ("acceleration", a0), ("yaw_rate", yaw_rate),
                        ("yaw_acceleration", yaw_acceleration)):   # the state's ranges, the caller's names
        entries_in_range(f"start_{name}", value, STATE_RANGES[name])
    return PlannerState(position=p0, velocity=v0, acceleration=a0, yaw=yaw, yaw_rate=yaw_rate,
                        yaw_acceleration=yaw_acceleration,
                        joint_angles=_joint_angles(model, joint_angles))


def _sampling(sampling, **overrides) -> SamplingSettings:
    """``sampling`` (default ``SamplingSettings()``) with the given non-None fields replaced."""
    sampling = SamplingSettings() if sampling is None else sampling
    if not isinstance(sampling, SamplingSettings):
        raise ValueError(f"sampling: expected SamplingSettings, got {type(sampling).__name__}")
    overrides = {k: v for k, v in overrides.items() if v is not None}
    return SamplingSettings(**{**sampling.__dict__, **overrides}) if overrides else sampling


def _diagnostics(name: str, value) -> None:
    """None or a mapping the planner can store its arrays in (anything else raised
    AttributeError after the whole plan had been made)."""
    if value is not None and not isinstance(value, MutableMapping):
        raise ValueError(f"{name}: must be None or a dict, got {show(value)}")


def _joint_angles(model, joint_angles):
    """``joint_angles`` checked as the model's joint vector (named ``joint_angles``)."""
    from .problem import joint_vector

    if joint_angles is None:
        return None
    return joint_vector("joint_angles", joint_angles, list(model.joint_names))


__all__ = ["Planner", "PlannerSettings", "PlannerState", "plan_swing"]
