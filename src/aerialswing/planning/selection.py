"""``plan_swing``: sample hit states, keep the cheapest certified-feasible primitive, verify it with
the whole-body model, plan the racket swing and the recovery (paper §2.2–2.3, eq. 44–45).

Pipeline (one vectorised pass, then a short loop over the best few):

1. Geometry (``hit_geometry``): the racket angle (and, if asked, the yaw) that turns the face
   normal onto the desired direction, the collision-free racket range, the robot's reach.
2. Sampling (``sampling``): N hit velocities/accelerations/durations. The hit acceleration fixes
   the hit attitude, hence the CoG position that puts the sweet spot on the ball and the face
   normal; candidates whose normal misses the tolerance are rejected ("normal_tolerance").
3. Batch solve and certified check (``aerialswing.primitives``) from the current CoG state to each
   hit state, against: collective thrust and roll/pitch rate; velocity and acceleration boxes;
   the floor for the whole robot (a half-space for the CoG, raised by the robot's reach below its
   CoG at the largest tilt the limits allow); the ball, as a sphere about the ball for the CoG of
   radius ball + the body's bounding radius *without* the racket (the racket must touch the ball
   at the hit, so it cannot be part of the sphere — see docs/planning.md); user obstacles,
   inflated by the bounding radius *with* the racket.
4. Selection, lexicographic (``hit_speed``): among the candidates that passed, those predicted
   to reach ``hit_speed_target`` (sweet-spot speed along the desired direction) — or, if none
   does, those within ``hit_speed_band`` of the fastest —, cheapest (∫‖jerk‖²) first
   (``check_all=False`` certifies those candidates in cost order only until enough have passed:
   the same choice, less work). If none of them flies, the paper's cheapest are verified too.
   For each: the racket swing (``swing_joint``), a sampled racket–ball test (the racket may come
   near the ball only face first), the recovery to hover, and ``model.check_whole_body`` on the
   approach, the recovery and the final hover as separate smooth pieces (each rotor's thrust
   including the swing's reaction torque, joint limits). The first that passes is the plan. If
   every verified candidate fails on rotor or joint-torque limits, the racket's acceleration budget
   is halved and the same candidates are tried again (twice at most): a slower swing, but a
   flyable one.
5. Nothing feasible: ``status`` names what blocked the plan (the whole-body reason if certified
   candidates existed, else the certified rejection with the largest count) — never an
   exception, never a plan that was not checked.
"""

from __future__ import annotations

import bisect
import math
import time
from collections import Counter
import dataclasses
from typing import NamedTuple
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..primitives._validate import threads_arg
from ..primitives.core import _gravity
from .hit_geometry import RobotGeometry
from .hit_speed import HitSpeedPredictor, select_order
from .plan import Polynomial, SwingPlan, _flat_scalar_rows
from .problem import (ARENA_HORIZONTAL_ROOM, Arena, PlannerLimits, SamplingSettings,
                      joint_vector)
from .racket_start import RacketBrake, racket_brake, with_brake
from .reach import OUT_OF_REACH, out_of_reach
from .sampling import HitRequest, candidate_batch, sample_candidates
from .store import SetupStore, racket_acceleration_budget  # noqa: F401 (re-exported)
from .swing_joint import JointLimits, JointTrajectory, backswing_duration, plan_swing_joint
from .swing_joint import _infeasible as swing_infeasible
from .yaw import (KICK_BRAKE_AUTHORITY, YawCoupling, YawPlan, ball_kick_rate, free_yaw,
                  kick_brake_time, kick_per_speed, with_kick)

RECOVERY_DURATIONS = np.linspace(0.8, 4.0, 17)  # s, tried shortest first (after the follow-through)
_RECOVERY_LIST = RECOVERY_DURATIONS.tolist()
RECOVERY_TRIES = 4                                # whole-body checks per candidate's recovery
#: successive recovery tries are at least this factor longer: after a fast hit the shortest
#: recoveries fail together (their initial snap — angular acceleration — is what the rotors
#: cannot give), so the tries spread over the range instead of taking its first few durations
RECOVERY_SPREAD = 1.4
SWING_SLOWDOWNS = (1.0, 0.5, 0.25)                # racket acceleration budget scales, in order
#: default sweet-spot speed along the desired direction that the selection asks for (m/s): issue 5
#: aims at >= 5 m/s at the hit; the planned speed is what the closed loop reproduces (within a few
#: %), so the target sits a little above 5 (see docs/planning.md, "hit speed")
HIT_SPEED_TARGET = 5.5
#: when no feasible candidate reaches the target: the candidates within this much (m/s) of the
#: fastest feasible one count as equally fast, and the cheapest of them is taken
HIT_SPEED_BAND = 0.2


def _norm(v: np.ndarray) -> float:
    """``np.linalg.norm(v)``, and for a vector too long or too short to square (|x| > 1e154, or
    every |x| < 1e-154 but not all 0) the norm of the same direction, scaled (so that
    ``v / _norm(v)`` is still its unit vector, not zero or inf)."""
    with np.errstate(over="ignore", under="ignore"):
        norm = float(np.linalg.norm(v))
    if math.isfinite(norm) and (norm > 1e-150 or not np.any(v)):
        return norm
    scale = float(np.abs(v).max())
    return float(np.linalg.norm(v / scale)) * scale if math.isfinite(scale) else norm


def _readonly_copy(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


# ---- the plan's named objects --------------------------------------------------------------------
#: default largest deviation of the yaw from the start yaw over the plan (rad)
MAX_YAW_EXCURSION = math.radians(60.0)
#: the shortest time over which a turning body is brought to rest in yaw (s)
YAW_SETTLE_MIN = 0.3
#: a free-yaw rate (rad/s) and acceleration (rad/s²) this small count as at rest: a replan from a
#: plan's own state computes ψ̇_free = ψ̇ + Φ'(q)·q̇, which is 0 up to rounding when the body only
#: turned against the racket (``planning/yaw.py``); without this the rounding would start a
#: settle manoeuvre (``YAW_SETTLE_MIN``) on every replan
FREE_YAW_AT_REST = 1e-9


@dataclass(eq=False)
class PlanContext:
    """What the stages of one plan read: the validated start state, ball and settings, the
    set-up's pieces the candidates' checks use, and the plan's working values (filled as the
    plan goes: ``yaw_plan`` is the candidate's being verified)."""

    store: SetupStore
    model: object
    q: np.ndarray
    racket_joint: int
    p0: np.ndarray
    v0: np.ndarray
    a0: np.ndarray
    ball: np.ndarray
    ball_radius: float
    hit_speed_target: float
    direction: np.ndarray
    gravity: np.ndarray
    sampling: SamplingSettings
    clock: float
    gravity_tuple: tuple
    ball_tuple: tuple
    gravity_rows: np.ndarray
    feasible_code: int
    limits: PlannerLimits
    arena: Arena
    arena_default: bool
    ball_mass: float
    max_yaw_excursion: float
    coupling: YawCoupling
    normal_tolerance: float
    racket_rate: float = 0.0          # the racket's rate and acceleration at the start
    # the ball's velocity at the hit (m/s; None: a ball at rest): a thrown ball coming at the
    # strings kicks the body harder (``_candidate_yaw``)
    ball_velocity: np.ndarray | None = None
    racket_acceleration: float = 0.0
    details: dict = field(default_factory=dict)
    # from the set-up
    geometry: RobotGeometry | None = None
    racket_ball: object = None
    yaw_base: JointTrajectory | None = None
    start_yaw: float = 0.0
    yaw_plan: YawPlan | None = None
    yaw_inertia: float = 0.0
    yaw_authority: float = 0.0
    kick_per_speed: float = 0.0
    brake: RacketBrake | None = None  # the racket's start (``racket_start``)
    # the plan's working values
    candidate_arrays: tuple | None = None
    room_constants: object = None          # ``RoomConstants``, built on first use
    batch_arrays: tuple | None = None
    verifier: object = False          # False: not looked up yet; None: no planar fast path


@dataclass(eq=False)
class Setup:
    """What a plan needs before sampling (``_setup``): a pure function of the model, the shape,
    the direction, the start yaw state, the limits, the ball, the obstacles and the arena, kept
    by the planner's ``SetupStore``. ``failure`` (yaw, status, message) when no plan can exist."""

    failure: tuple | None
    details: dict | None
    model: object = None
    geometry: RobotGeometry | None = None
    pose: object = None
    budget: dict | None = None
    yaw_free: JointTrajectory | None = None
    start_yaw: float = 0.0
    yaw_per_racket: float = 0.0
    yaw_inertia: float = 0.0
    approach_limits: object = None
    recovery_limits: object = None
    ramp_time: float = 0.0
    racket_limits: JointLimits | None = None
    duration_min: float = 0.0
    racket_ball: object = None
    brake: RacketBrake | None = None


@dataclass(eq=False)
class Candidates:
    """The sampled, solved and certified candidates of one plan."""

    batch: object
    cost: np.ndarray
    normal_ok: np.ndarray
    predict: HitSpeedPredictor
    status: np.ndarray
    speed_of: np.ndarray | None
    index: np.ndarray              # certified, normal within tolerance, room to stop (ascending)
    speed: np.ndarray              # their predicted hit speeds
    rejections: dict
    feasible_count: int
    checked_at: float              # perf_counter() when the certified check ended (stage timer)


# ---- the fixed-ball plan -------------------------------------------------------------------------
def plan_fixed_ball(store: SetupStore, settings, state, ball, diagnostics=None,
                    clock=None) -> SwingPlan:
    """One plan from ``state`` (a ``PlannerState``) to the fixed ``ball`` ((3,), validated) with
    ``settings`` (a ``PlannerSettings``), on ``store``'s set-up: the pipeline of the module
    docstring. ``Planner.plan`` and ``plan_swing`` call it."""
    clock = time.perf_counter() if clock is None else clock
    from aerialswing import primitives as prim  # the C++ core; imported here to keep import light

    context, free_start = _plan_context(store, settings, state, ball, clock, prim)
    sampling = context.sampling
    far = out_of_reach(lambda: store.geometry(context.q, context.racket_joint), context.model,
                       context.racket_joint, context.p0, ball, settings.limits, sampling)
    if far is not None:
        return _infeasible(context, state.yaw or 0.0, OUT_OF_REACH,
                           {OUT_OF_REACH: sampling.candidates}, far)
    setup = _stored_setup(context, settings, free_start, prim)
    if setup.details is not None:
        # the plan's own copy (the caller may change it; the kept setup must stay as computed)
        context.details = dict(setup.details, racket_range=list(setup.details["racket_range"]),
                               thrust_box=list(setup.details["thrust_box"]),
                               racket_budget=dict(setup.details["racket_budget"]))
    if setup.failure is not None:
        yaw, status, message = setup.failure
        return _infeasible(context, yaw, status, {status: sampling.candidates}, message)
    _adopt(context, setup)
    q0_racket = setup.brake.rest_angle      # where the racket's swing starts from rest
    candidates = _draw_and_certify(context, setup, q0_racket, prim, diagnostics)
    return _select(context, setup, candidates, settings, q0_racket, prim, diagnostics)


def _plan_context(store, settings, state, ball, clock, prim):
    """The plan's ``PlanContext`` from the validated state, ball and settings, and the start
    state of the free yaw (None: the planner chooses the yaw)."""
    model = store.model
    names = list(model.joint_names)
    joint_angles = state.joint_angles
    if joint_angles is None:
        joint_angles = model.params["model"]["default_q"]
    q = joint_vector("joint_angles", joint_angles, names)
    racket_joint = racket_joint_index(model)
    p0 = np.array(state.position, dtype=float)
    direction = _direction(settings.hit_direction, p0, ball)
    gravity = np.array([0.0, 0.0, -float(model.params["model"].get("gravity", 9.81))])
    arena = _arena(settings.arena, p0, ball, settings.limits)
    coupling = store.coupling(q, racket_joint)
    free_start = None if state.yaw is None else _free_start(coupling, float(q[racket_joint]),
                                                             state)
    context = PlanContext(
        store=store, model=model, q=q, racket_joint=racket_joint, p0=p0,
        v0=np.array(state.velocity, dtype=float), a0=np.array(state.acceleration, dtype=float),
        ball=ball, ball_radius=settings.ball_radius, hit_speed_target=settings.hit_speed_target,
        direction=direction, gravity=gravity, sampling=settings.sampling, clock=clock,
        gravity_tuple=tuple(gravity.tolist()), ball_tuple=tuple(ball.tolist()),
        gravity_rows=_readonly_copy(gravity), feasible_code=int(prim.Status.FEASIBLE),
        limits=settings.limits, arena=arena, arena_default=settings.arena is None,
        ball_mass=settings.ball_mass, max_yaw_excursion=settings.max_yaw_excursion,
        coupling=coupling, normal_tolerance=settings.normal_tolerance,
        racket_rate=state.racket_rate, racket_acceleration=state.racket_acceleration)
    return context, free_start


def racket_joint_index(model) -> int:
    """The racket joint's index among the model's joints: the parameter file's ``[racket]
    joint``, else the last joint."""
    names = list(model.joint_names)
    name = model.params.get("racket", {}).get("joint", names[-1])
    return names.index(name) if name in names else len(names) - 1


def _free_start(coupling, q0, state) -> tuple:
    """The free yaw's start (ψ_free = ψ + Φ(q), its rate and acceleration: ``planning/yaw.py``;
    with the racket at rest, ψ̇ and ψ̈ themselves)."""
    phi, slope, curvature = coupling.value(q0)
    rate, acceleration = state.yaw_rate, state.yaw_acceleration
    if state.racket_rate != 0.0 or state.racket_acceleration != 0.0:
        try:
            square = state.racket_rate ** 2
        except OverflowError:   # float ** raises where * would give inf
            raise ValueError(f"state.racket_rate: {state.racket_rate!r} rad/s is too large "
                             "(its square overflows a float)") from None
        rate = rate + slope * state.racket_rate
        acceleration = (acceleration + slope * state.racket_acceleration
                        + curvature * square)
    return (state.yaw + phi, float(rate), float(acceleration))


def _direction(hit_direction, p0, ball) -> np.ndarray:
    """The unit hit direction: ``hit_direction`` (validated, nonzero) or, if None, horizontal
    from the start to the ball."""
    if hit_direction is None:
        direction = ball - p0
        direction[2] = 0.0
        norm = _norm(direction)
        if norm < 1e-9:
            raise ValueError("hit_direction: the ball is straight above or below the start; "
                             "give hit_direction explicitly")
    else:
        direction = np.array(hit_direction, dtype=float)
        norm = _norm(direction)
    return direction / norm


def _stored_setup(context, settings, free_start, prim, durations=None) -> Setup:
    """The plan's ``Setup``, from the planner's store or computed (and kept). ``durations``:
    the hit-time range the set-up is for (default the sampling's; a thrown ball's slots pass
    the whole window's, so that they share one set-up). Only the approach's certified limits
    depend on where the ball is (its keep-out sphere): a set-up for another ball with
    everything else equal is reused with those limits rebuilt (``SetupStore.base_setups``)."""
    store = context.store
    durations = context.sampling.duration if durations is None else durations
    key = _setup_key(context, settings, free_start, durations)
    setup = None if key is None else store.setups.get(key)
    if setup is not None:
        return setup
    base_key = None if key is None else key[1:]
    base = None if base_key is None else store.base_setups.get(base_key)
    if base is None:
        setup = _setup(prim, context, free_start, settings, durations)
        setup.model = store.model
    elif base.failure is not None:
        setup = base                       # no failure depends on the ball's position
    else:
        setup = dataclasses.replace(base, approach_limits=_approach_limits(
            context, base.recovery_limits, base.details))
    if key is not None:
        for table, k in ((store.setups, key), (store.base_setups, base_key)):
            if len(table) > 64:
                table.clear()
            table[k] = setup
    return setup


def _adopt(context, setup) -> None:
    """The set-up's pieces into the plan's context."""
    pose, budget = setup.pose, setup.budget
    context.yaw_base, context.start_yaw = setup.yaw_free, setup.start_yaw
    context.yaw_plan = YawPlan(setup.yaw_free, context.coupling)
    context.yaw_inertia, context.yaw_authority = setup.yaw_inertia, budget["yaw_authority"]
    context.kick_per_speed = kick_per_speed(pose, context.ball_mass, setup.yaw_inertia)
    context.geometry, context.racket_ball = setup.geometry, setup.racket_ball
    context.brake = setup.brake


def _hit_request(context, setup) -> HitRequest:
    """What the plan's candidates are drawn for: the context's ball, direction, normal tolerance
    and start state, the set-up's hit pose (yaw, sweet-spot offset, face normal) and shortest
    duration."""
    pose = setup.pose
    return HitRequest(direction=context.direction, yaw=pose.yaw, gravity=context.gravity,
                      offset=pose.offset, normal=pose.normal, ball=context.ball,
                      start_position=context.p0, duration_min=setup.duration_min,
                      cos_tolerance=math.cos(context.normal_tolerance),
                      start_velocity=context.v0, start_acceleration=context.a0)


def _draw_and_certify(context, setup, q0_racket, prim, diagnostics) -> Candidates:
    """Steps 2–3: sample and solve the candidates, certify them, count them, keep those with
    room to stop."""
    clock, sampling, details = context.clock, context.sampling, context.details
    pose, p0, v0, a0, gravity = setup.pose, context.p0, context.v0, context.a0, context.gravity
    timing = {"setup": time.perf_counter() - clock}
    details["timing"] = timing
    mark = time.perf_counter()
    n = sampling.candidates
    # the per-candidate buffers, reused between plans of this size when nobody else holds them
    # (``sampling.Workspaces``: no fresh pages to fault in and zero)
    workspace = context.store.workspaces.take(n)
    # the hit states and their approach primitives (jerk coefficients, cost) in one C++ call
    drawn = sample_candidates(sampling.seed, sampling, _hit_request(context, setup),
                              sampling.threads, hit_positions=False, out=workspace)
    normal_ok = drawn["normal_ok"]
    timing["sampling"] = time.perf_counter() - mark
    mark = time.perf_counter()
    # the batch holds the sampler's arrays (validated starts, C-contiguous outputs; no copies)
    batch = candidate_batch(drawn, _row3(p0), _row3(v0), _row3(a0), _gravity(tuple(gravity)))
    cost = drawn["cost"]
    predict = HitSpeedPredictor(batch, drawn["hit_velocity"], drawn["hit_acceleration"], pose,
                                setup.geometry,
                                context.store.speed_table(q0_racket, pose, setup.racket_limits,
                                                          setup.brake.duration),
                                context.direction, gravity, sampling.threads,
                                setup.yaw_per_racket, kernels=context.store.kernels)
    context.candidate_arrays = (predict.duration, predict.alpha, predict.beta, predict.gamma)
    timing["solve"] = time.perf_counter() - mark
    mark = time.perf_counter()
    status, speed_of = _certify(context, batch, cost, normal_ok, predict, setup.approach_limits,
                                workspace)
    timing["check"] = time.perf_counter() - mark
    mark = time.perf_counter()
    index, rejections = _census(status, normal_ok, prim.Status, workspace["index"],
                                sampling.threads, context.store)
    speed = predict(index, workspace["speed"]) if speed_of is None else speed_of[index]
    index, speed = _room_to_stop(context, batch, index, speed, rejections)
    if diagnostics is not None:
        # views of the workspace: while the caller keeps them, plans of this size get a fresh
        # workspace (``sampling.Workspaces``' rule), so these are never overwritten;
        # ``feasible``: certified, face normal within tolerance, and room to stop in the arena
        eligible = np.zeros(n, dtype=bool)
        eligible[index] = True
        diagnostics.update(batch=batch, status=status, normal_ok=normal_ok, feasible=eligible)
    return Candidates(batch, cost, normal_ok, predict, status, speed_of, index, speed,
                      rejections, len(index), mark)


def _select(context, setup, cands, settings, q0_racket, prim, diagnostics) -> SwingPlan:
    """Step 4: the lexicographic selection (the hit-speed target, then the cost), the best
    candidates verified whole-body in that order; the first that flies is the plan."""
    details, sampling, store = context.details, context.sampling, context.store
    approach_limits = setup.approach_limits
    details["limits"] = store.limits_repr(approach_limits.main)
    if approach_limits.near_floor is not None:
        details["limits_near_floor"] = store.limits_repr(approach_limits.near_floor)
    mark = cands.checked_at
    index, speed = cands.index, cands.speed
    best, threshold = select_order(cands.cost, speed, context.hit_speed_target,
                                   settings.hit_speed_band, sampling.verify_best, index,
                                   sampling.threads)
    best = index[best]
    details.update(hit_speed_target=context.hit_speed_target,
                   hit_speed_band=settings.hit_speed_band, hit_speed_threshold=threshold,
                   hit_speed_best_predicted=float(speed.max()) if len(speed) else math.nan)
    if diagnostics is not None:
        diagnostics["verified"] = best
        diagnostics["predicted_speed"] = np.full(sampling.candidates, np.nan)
        diagnostics["predicted_speed"][index] = speed
    failed: dict = {}   # candidate -> whole-body reason of its first (full-budget) attempt
    groups = _groups([("hit_speed", best)], lambda: _cheapest_fallback(
        cands.batch, cands.cost, cands.normal_ok, cands.status, approach_limits, sampling, best,
        prim))
    for group_name, group in groups:
        plan = _verify_group(context, setup, cands, settings, q0_racket, prim, group_name, group,
                             failed, mark)
        if plan is not None:
            return plan
    return _no_feasible_plan(context, setup, cands, failed, prim)


def _verify_group(context, setup, cands, settings, q0_racket, prim, group_name, group, failed,
                  mark):
    """Verify ``group``'s candidates in order at each racket slowdown (a slower swing only if a
    candidate failed on rotor or joint-torque limits); the plan of the first that flies, else
    None (``failed`` gets each candidate's full-budget reason)."""
    pose, budget, geometry = setup.pose, setup.budget, setup.geometry
    details = context.details
    for scale in SWING_SLOWDOWNS:
        limits_j = setup.racket_limits if scale == 1.0 else JointLimits(
            pose.admissible, geometry.racket_velocity_max, budget["acceleration"] * scale,
            budget["acceleration"] * scale / setup.ramp_time)
        retry = False
        for i in group:
            outcome = _verify(context, cands.batch, int(i), pose, limits_j,
                              settings.recovery_position, setup.recovery_limits,
                              settings.limits, prim, q0_racket)
            if outcome["feasible"]:
                details["timing"]["select_verify"] = time.perf_counter() - mark
                details["racket_slowdown"] = scale
                details["selection"] = group_name
                failed.pop(int(i), None)
                counts: dict = {}          # Counter(failed.values()), without the class
                for reason in failed.values():
                    counts[reason] = counts.get(reason, 0) + 1
                details["whole_body_rejections"] = counts
                rejections, feasible_count = cands.rejections, cands.feasible_count
                if not context.sampling.check_all and group_name != "hit_speed":
                    # the fallback certified the rest (``_cheapest_fallback``): count again
                    rejections, feasible_count = _recount(context, cands, prim)
                details["hit_speed_predicted"] = _predicted(int(i), cands.index, cands.speed,
                                                            cands.speed_of, cands.predict)
                return _assemble(context, cands.batch, int(i), pose, outcome, rejections,
                                 feasible_count)
            failed.setdefault(int(i), outcome["reason"])   # the full-budget reason
            retry |= outcome["reason"] in ("rotor_low", "rotor_high", "joint_torque")
        if not retry:
            break
    return None


def _recount(context, cands, prim):
    """The rejections and the feasible count over every candidate (after a partial check)."""
    rest, rejections = _census(cands.status, cands.normal_ok, prim.Status, store=context.store)
    rest, _ = _room_to_stop(context, cands.batch, rest, cands.predict(rest), rejections)
    return rejections, len(rest)


def _no_feasible_plan(context, setup, cands, failed, prim) -> SwingPlan:
    """Step 5: no verified candidate flies; the status names what blocked the plan."""
    rejections, feasible_count = cands.rejections, cands.feasible_count
    if not context.sampling.check_all:
        rejections, feasible_count = _recount(context, cands, prim)
    whole_body = Counter(failed.values())
    for reason, count in whole_body.items():
        rejections[f"whole_body_{reason}"] = rejections.get(f"whole_body_{reason}", 0) + count
    if whole_body:
        # candidates passed the certified checks, but none of the verified ones flies: the limit
        # that blocked the plan is the whole-body one
        blocking = "whole_body_" + max(whole_body, key=whole_body.get)
    else:
        reasons = {k_: v for k_, v in rejections.items() if k_ != "unchecked"}
        blocking = max(reasons, key=reasons.get) if reasons else "no_candidates"
    message = (f"none of {context.sampling.candidates} candidates is feasible; certified batch "
               f"rejections "
               f"{ {k_: v for k_, v in rejections.items() if not k_.startswith('whole_body')} }, "
               f"whole-body rejections of the best {len(failed)}: {dict(whole_body)}")
    return _infeasible(context, setup.start_yaw, blocking, rejections, message,
                       feasible_count=feasible_count)


def _yaw_pose(geometry, coupling, direction, free_end):
    """The hit pose and the free yaw ψ_free after the start (``planning/yaw.py``): the yaw at the
    hit is ψ_free − Φ(q_hit), and the hit angle is the one that turns the face onto
    ``direction`` at that yaw — a fixed point (|Φ'| < 1: the iteration contracts). With
    ``free_end`` None the yaw is chosen (the racket mid-range at the hit) and ψ_free follows."""
    if free_end is None:
        pose = geometry.hit_pose(direction, None)
        return pose, None if pose is None else pose.yaw + coupling.value(pose.hit_angle)[0]
    yaw = free_end - coupling.value(geometry.q_ref)[0]
    for _ in range(60):
        pose = geometry.hit_pose(direction, yaw)
        if pose is None:
            return None, free_end
        new = free_end - coupling.value(pose.hit_angle)[0]
        if abs(new - yaw) < 1e-13:
            return geometry.hit_pose(direction, new), free_end
        yaw = new
    return None, free_end   # the face or the turn alternates: no consistent hit angle


def _arena(arena, p0, ball, limits) -> Arena:
    """The plan's arena: ``arena`` checked (the start must be inside), or the default around the
    start and the ball (``Arena.around``)."""
    if arena is None:
        arena = Arena.around(p0, ball, limits.floor_height)
    elif not isinstance(arena, Arena):
        raise ValueError(f"arena: expected aerialswing.planning.Arena, got {type(arena).__name__}")
    if not arena.contains(p0):
        raise ValueError(f"arena: the start {p0.tolist()} is not inside the arena {arena!r} "
                         f"({arena.margin} m inside its walls)")
    return arena


def _certify(context, batch, cost, normal_ok, predict, approach_limits, workspace):
    """The certified check of the candidates: (status codes, predicted speeds or None). Every
    candidate with ``check_all`` (the default); else cost-ordered, the candidates the selection
    prefers (predicted to reach the target, with room to stop) first, the rest only when the
    selection needs them (``speed_of``: the predicted speeds, -inf where the normal fails)."""
    sampling = context.sampling
    if sampling.check_all:
        return approach_limits.check(batch, sampling.threads, workspace["status"],
                                     workspace["witness"]), None
    speed_of = workspace["speed"]
    speed_of.fill(-np.inf)
    ok_index = np.flatnonzero(normal_ok)
    speed_of[ok_index] = predict(ok_index)
    # only candidates with room to stop count towards the ones the selection may take
    room = np.zeros(len(normal_ok), dtype=bool)
    room[ok_index] = _stops_inside(context, batch, ok_index, speed_of[ok_index])
    meets = room & (speed_of >= context.hit_speed_target)
    status = workspace["status"]
    status.fill(UNCHECKED)
    found = _check_in_cost_order(batch, cost, meets, approach_limits, sampling, status)
    if found < sampling.verify_best:
        _check_rest(batch, normal_ok, approach_limits, sampling, status)
    return status, speed_of


def _setup(prim, context, free_start, settings, durations) -> Setup:
    """What a plan needs before sampling — geometry, the yaw and hit pose, racket budget,
    clearances, the certified limit sets, the racket's limits — for one (model, shape,
    direction, start yaw state, limits, ball, obstacles, arena): a pure function of them, kept
    by the planner (``SetupStore.setups``)."""
    yaw = _setup_yaw(context, free_start, durations)
    if isinstance(yaw, Setup):
        return yaw
    pose, start_yaw, yaw_free, settle = yaw
    store, q, racket_joint = context.store, context.q, context.racket_joint
    q0_racket = float(q[racket_joint])
    q_hit = q.copy()
    q_hit[racket_joint] = pose.hit_angle
    yaw_per_racket = -context.coupling.value(pose.hit_angle)[1]
    budget = store.budget(q_hit, racket_joint, settings.swing_torque_fraction, yaw_per_racket)
    failure = _budget_failure(context.model, budget, start_yaw, q, racket_joint, pose, store)
    if failure is not None:
        return failure
    geometry = store.geometry(q, racket_joint)
    details, horizontal = _clearances(context, settings, geometry, pose, budget)
    if details["sweet_spot_distance"] <= details["ball_sphere_radius"]:
        return _setup_failure(start_yaw, "ball_geometry", details=details, message=(
            f"the sweet spot is {details['sweet_spot_distance']:.3f} m from the CoG, inside the "
            f"ball keep-out radius {details['ball_sphere_radius']:.3f} m"))
    approach_limits, recovery_limits = _limit_sets(prim, context, settings, details)
    # the racket's acceleration ramps over five rotor time constants (≥ 50 ms): the reaction torque
    # it puts on the body then changes slowly enough for the rotors to follow
    ramp_time = max(0.05, 5.0 * float(context.model.params["rotor"].get("motor_time_constant",
                                                                         0.01)))
    details["racket_ramp_time"] = ramp_time
    racket_limits = JointLimits(pose.admissible, geometry.racket_velocity_max,
                                budget["acceleration"], budget["acceleration"] / ramp_time)
    brake = racket_brake(q0_racket, context.racket_rate, context.racket_acceleration,
                         racket_limits)
    if brake is None:
        return _setup_failure(start_yaw, "racket_brake", details=details, message=(
            f"the racket moves at {context.racket_rate:.3f} rad/s, "
            f"{context.racket_acceleration:.3f} rad/s²: no brake to rest within its limits"))
    duration_min = max(float(backswing_duration(pose.hit_angle - brake.rest_angle,
                                                racket_limits)) * 1.05 + 1e-3 + brake.duration,
                       settle)
    details.update(start_yaw=start_yaw, hit_yaw=pose.yaw, yaw_settle_time=settle,
                   yaw_coupling_fit_error=context.coupling.fit_error,
                   yaw_per_racket=yaw_per_racket, arena=context.arena.to_dict())
    return Setup(
        failure=None, details=details, geometry=geometry, pose=pose, budget=budget,
        yaw_free=yaw_free, start_yaw=start_yaw, yaw_per_racket=yaw_per_racket,
        yaw_inertia=float(np.asarray(context.model.inertia_cog(q_hit))[2, 2]),
        approach_limits=approach_limits, recovery_limits=recovery_limits, ramp_time=ramp_time,
        racket_limits=racket_limits, duration_min=duration_min, brake=brake,
        racket_ball=_racket_ball_constants(geometry, pose, horizontal, settings.ball_radius))


def _setup_yaw(context, free_start, durations):
    """The yaw part of the set-up: (hit pose, start yaw, free yaw trajectory, settle time), or
    a failed ``Setup``. A turning body is brought to rest first (the settle time)."""
    store, model, q, racket_joint = context.store, context.model, context.q, context.racket_joint
    geometry = store.geometry(q, racket_joint)
    q0_racket = float(q[racket_joint])
    phi0 = context.coupling.value(q0_racket)[0]
    settle = 0.0
    if free_start is None or (abs(free_start[1]) <= FREE_YAW_AT_REST
                              and abs(free_start[2]) <= FREE_YAW_AT_REST):
        free_end = None if free_start is None else free_start[0]
    else:
        # a turning body is brought to rest first: the free-end quintic's peak yaw acceleration
        # is 1.5·rate/T, given at most half the rotors' yaw authority
        authority = store.budget(q, racket_joint, 1.0)["yaw_authority"]
        inertia = float(np.asarray(model.inertia_cog(q))[2, 2])
        settle = max(YAW_SETTLE_MIN, 3.0 * abs(free_start[1]) * inertia / authority)
        if settle > durations[1]:
            return _setup_failure(free_start[0] - phi0, "yaw_rate", (
                f"the body turns at {free_start[1]:.3f} rad/s: bringing it to rest takes "
                f"{settle:.2f} s, longer than the latest hit time {durations[1]:.2f} s"))
        free_end = free_yaw(free_start, settle).evaluate_scalar(settle)[0]
    pose, free_end = _yaw_pose(geometry, context.coupling, context.direction, free_end)
    if pose is None and free_start is None:
        return _setup_failure(0.0, "racket_angle", "no collision-free racket angle exists")
    start_yaw = (free_end - phi0) if free_start is None else free_start[0] - phi0
    if pose is None:
        return _setup_failure(start_yaw, "racket_angle",
                              "no collision-free racket angle turns the face onto hit_direction "
                              "at this yaw")
    if free_start is not None and settle == 0.0:
        free_start = (free_start[0], 0.0, 0.0)      # at rest (up to ``FREE_YAW_AT_REST``)
    yaw_free = (JointTrajectory.hold(free_end) if free_start is None
                else free_yaw(free_start, settle))
    lo, hi = pose.admissible
    if not (lo <= q0_racket <= hi):
        return _setup_failure(start_yaw, "racket_angle",
                              f"the racket starts at {q0_racket:.3f} rad, outside the "
                              f"collision-free range [{lo:.3f}, {hi:.3f}] that contains the hit "
                              f"angle {pose.hit_angle:.3f}")
    return pose, start_yaw, yaw_free, settle


def _budget_failure(model, budget, start_yaw, q, racket_joint, pose, store):
    """A failed ``Setup`` when the shape cannot hover, the real stack would refuse it, or the
    racket has no budget, else None."""
    hover = budget["hover"]
    if not np.all(np.isfinite(hover)):
        return _setup_failure(start_yaw, "singular_allocation",
                              "the shape's rotor allocation is singular (collinear rotors): it "
                              "cannot hold its attitude, so no swing is planned; transform first")
    rotor_params = model.params["rotor"]
    for name, bad in (("hover_rotor_high", hover.max() > rotor_params["thrust_max"]),
                      ("hover_rotor_low", hover.min() < rotor_params["thrust_min"])):
        if bad:
            return _setup_failure(start_yaw, name,
                                  f"hovering in this shape needs rotor thrusts "
                                  f"{hover.round(3).tolist()} N, outside "
                                  f"[{rotor_params['thrust_min']}, {rotor_params['thrust_max']}] N")
    refused = _unflyable(model, q, racket_joint, pose.admissible, store)
    if refused:
        return _setup_failure(start_yaw, "unflyable_shape", refused)
    if not (math.isfinite(budget["acceleration"]) and budget["acceleration"] > 0):
        return _setup_failure(start_yaw, "racket_torque",
                              f"no usable racket acceleration budget: {budget}")
    return None


def _clearances(context, settings, geometry, pose, budget):
    """The thrust box (mass-normalised), the tilt bounds and the reach-based clearances, as the
    plan's ``details`` (and the horizontal reach)."""
    model, limits, gravity = context.model, settings.limits, context.gravity
    rotor = model.params["rotor"]
    n_rotors = len(model.params["rotors"])
    if limits.thrust is None:
        f_lo = n_rotors * float(rotor["thrust_min"]) / model.mass
        f_hi = n_rotors * float(rotor["thrust_max"]) / model.mass
        span = f_hi - f_lo
        thrust = (f_lo + limits.thrust_margin * span, f_hi - limits.thrust_margin * span)
    else:
        thrust = limits.thrust
    horizontal, body_radius, full_radius = geometry.reach(pose.admissible, limits.body_depth)
    tilt = limits.max_tilt(thrust[1], float(-gravity[2]))
    depth = max(limits.body_depth, geometry.head_radius)
    floor_offset = horizontal * math.sin(tilt) + depth + limits.floor_margin
    tiered = limits.near_floor_acceleration_max is not None
    if tiered:
        tilt_near = limits.max_tilt(thrust[1], float(-gravity[2]), near_floor=True)
        floor_offset_near = horizontal * math.sin(tilt_near) + depth + limits.floor_margin
    ball_sphere_radius = settings.ball_radius + body_radius + settings.ball_clearance
    offset_distance = float(np.linalg.norm(pose.offset))
    details = {"hit_angle": pose.hit_angle, "face": pose.face,
               "swing_direction": pose.swing_direction, "racket_range": list(pose.admissible),
               "racket_budget": {k: v for k, v in budget.items() if k != "hover"},
               "thrust_box": list(thrust), "max_tilt": tilt,
               "max_tilt_near_floor": tilt_near if tiered else None,
               "floor_clearance_near_floor": floor_offset_near if tiered else None,
               "floor_clearance": floor_offset, "reach_horizontal": horizontal,
               "body_radius": body_radius, "full_radius": full_radius,
               "ball_sphere_radius": ball_sphere_radius, "sweet_spot_distance": offset_distance}
    return details, horizontal


def _limit_sets(prim, context, settings, details):
    """The certified limit sets (``TieredLimits``) of the approach (with the ball's sphere) and
    of the recovery (without it), from the clearances in ``details``."""
    limits, obstacles, store = settings.limits, settings.obstacles, context.store
    full_radius = details["full_radius"]
    user_halfspaces = [(tuple(n), d + full_radius) for n, d in obstacles.halfspaces]
    user_halfspaces = user_halfspaces + context.arena.halfspaces   # the arena: on the CoG itself
    halfspaces = ([((0.0, 0.0, 1.0), limits.floor_height + details["floor_clearance"])]
                  + user_halfspaces)
    spheres = [(tuple(c), r + full_radius) for c, r in obstacles.spheres]
    boxes = [(tuple(lo_ - full_radius), tuple(hi_ + full_radius)) for lo_, hi_ in obstacles.boxes]
    common = dict(thrust=tuple(details["thrust_box"]), body_rate=limits.body_rate_max,
                  velocity=_sides(limits.velocity_box()),
                  acceleration=_sides(limits.acceleration_box()), halfspaces=halfspaces,
                  boxes=boxes, spheres=spheres)
    near = None
    if details["max_tilt_near_floor"] is not None:
        near = store.limits(prim, **dict(
            common, acceleration=_sides(limits.acceleration_box(near_floor=True)),
            halfspaces=[((0.0, 0.0, 1.0), limits.floor_height
                         + details["floor_clearance_near_floor"])] + user_halfspaces))
    recovery = TieredLimits(store.limits(prim, **common), near, int(prim.Status.HALFSPACE))
    return _approach_limits(context, recovery, details), recovery


def _approach_limits(context, recovery, details):
    """The approach's ``TieredLimits``: the recovery's with the ball's keep-out sphere first
    (``Limits.with_spheres``; a thrown ball's slots differ only in it)."""
    ball = (tuple(context.ball), details["ball_sphere_radius"])
    main, near = (None if limits is None else limits.with_spheres((ball,) + limits.spheres)
                  for limits in (recovery.main, recovery.near_floor))
    return TieredLimits(main, near, recovery.halfspace)


def _unflyable(model, q, racket_joint, racket_range, store) -> str:
    """Why the real robot's stack would refuse this shape somewhere in the racket's range ('' if
    it would not): ``model.flyable`` (fc_rp_min, fc_t_min, hover thrusts) at 25 racket angles
    across the collision-free range and at the start angle. The link joints stay put while the
    racket swings, so only the racket's share of the mass moves."""
    shapes = np.repeat(np.asarray(q, dtype=float)[None], 26, axis=0)
    shapes[:25, racket_joint] = np.linspace(racket_range[0], racket_range[1], 25)
    # the range's shapes and the start's apart: a replanning robot's start angle changes, the
    # range does not (``SetupStore.flyable`` keeps each)
    ok = np.concatenate([store.flyable(shapes[:25]), store.flyable(shapes[25:])])
    if ok.all():
        return ""
    worst = shapes[int(np.argmin(ok))]
    fc = model.feasible_control(worst)
    return (f"the real robot's stack refuses this shape (joint angles {np.round(worst, 3).tolist()}): "
            f"fc_rp_min {float(fc.rp_min):.3f} N m (needs >= {model.fc_rp_min}), fc_t_min "
            f"{float(fc.t_min):.3f} N m (needs >= {model.fc_t_min}) at thrust_max "
            f"{float(model.thrust_max.max()):.3g} N; transform to a wider shape first")


def _sides(box) -> tuple:
    """A (lo, hi) box of arrays as tuples of floats (the same values; a cheaper key)."""
    return tuple(tuple(np.asarray(side, dtype=float).tolist()) for side in box)


def _setup_failure(yaw, status, message, details=None) -> Setup:
    return Setup(failure=(float(yaw), status, message), details=details)


def _setup_key(context, settings, free_start, durations):
    """The exact values ``_setup`` depends on — the plan's shape, direction, ball, arena, gravity
    and racket motion (``context``), the settings it reads, the free yaw's start and the hit-time
    range — hashable (None when some value is not: then the setup is computed afresh). The
    model's rotor thrust range is part of it (the model's parameters may change between plans)."""
    model, arena = context.store.model, context.arena
    limits, obstacles = settings.limits, settings.obstacles
    try:
        rotor = model.params["rotor"]
        key = (tuple(context.ball.tolist()),      # first: ``_stored_setup``'s base key is key[1:]
               tuple(context.q.tolist()), context.racket_joint, tuple(context.direction.tolist()),
               free_start, arena.lower, arena.upper, arena.margin, tuple(durations),
               settings.max_yaw_excursion, settings.swing_torque_fraction, settings.ball_radius,
               settings.ball_clearance, tuple(context.gravity.tolist()), type(limits),
               tuple(limits.__dict__.items()),
               type(obstacles), tuple((tuple(c.tolist()), r) for c, r in obstacles.spheres),
               tuple((tuple(lo.tolist()), tuple(hi.tolist())) for lo, hi in obstacles.boxes),
               tuple((tuple(n.tolist()), d) for n, d in obstacles.halfspaces),
               float(rotor["thrust_min"]), float(rotor["thrust_max"]), float(model.mass),
               (context.racket_rate, context.racket_acceleration))
        hash(key)
    except (TypeError, AttributeError):
        return None
    return key


def _predicted(i, index, speed, speed_of, predict) -> float:
    """Predicted hit speed of candidate ``i``: from the selection's own prediction when ``i`` was
    among the candidates it ranked (``index``, sorted, with speeds ``speed``), else computed."""
    if speed_of is not None:
        return float(speed_of[i])
    position = int(np.searchsorted(index, i))
    if position < len(index) and index[position] == i:
        return float(speed[position])
    return float(predict(np.array([i]))[0])


def _row3(v) -> np.ndarray:
    """A validated 3-vector as a fresh C-contiguous float64 (1, 3) row (``candidate_batch``'s form)."""
    return np.array(v, dtype=np.float64).reshape(1, 3)


class TieredLimits:
    """The certified check with a second chance near the floor: candidates that ``main`` rejects
    for a half-space (the floor, whose clearance grows with the tilt ``main``'s acceleration box
    allows) are certified again under ``near_floor`` — a smaller acceleration box, hence a smaller
    tilt bound and a lower floor clearance, everything else the same. A candidate passes if either
    certifies it; a rejected one keeps the reason of the last check that rejected it."""

    def __init__(self, main, near_floor, halfspace_code: int):
        self.main, self.near_floor, self.halfspace = main, near_floor, halfspace_code

    def core_limits(self) -> tuple:
        """(main, near_floor) as ``_core.CertifiedLimits`` (near_floor None if absent), built
        once: the arguments of ``_core.recovery_batch``."""
        packed = self.__dict__.get("_core_limits")
        if packed is None:
            packed = self._core_limits = tuple(
                None if limits is None else _core.CertifiedLimits(**limits._pack())
                for limits in (self.main, self.near_floor))
        return packed

    def check(self, batch, threads, status=None, witness=None) -> np.ndarray:
        """Statuses (N,) int8 of ``batch``: one C++ call (batch.hpp, check_batch_tiered; the
        second check on the rejected rows gathered into a sub-batch). ``status`` (N,) int8 and
        ``witness`` (N,) float64: buffers to write into (the planner's workspace; the kernel
        writes every entry of both), else fresh ones. The witnesses are not returned (the
        planner reads only the statuses; the kernel writes them anyway): the check runs with
        ``exact_witness=False``, which gives the same statuses as ``Batch.check`` but skips the
        scalar check of the candidates the block path finds certainly violating the acceleration
        box (their witness is a violation time, not always the one ``Batch.check`` reports)."""
        main, near_floor = self.core_limits()
        if status is None:
            status = np.empty(batch._n, dtype=np.int8)
        if witness is None:
            witness = np.empty(batch._n)
        _core.tiered_check(batch._p0, batch._v0, batch._a0, batch._alpha, batch._beta,
                           batch._gamma, batch._T, batch._gravity, main, near_floor,
                           self.halfspace, status, witness, threads_arg(threads),
                           exact_witness=False)
        return status


UNCHECKED = -1


def _check_in_cost_order(batch, cost, mask, limits, sampling, status) -> int:
    """Certified check of the candidates in ``mask`` in cost order, in growing blocks, until
    ``verify_best`` of them have passed (or all were checked); writes ``status`` (``UNCHECKED``
    elsewhere) and returns how many passed. The cheapest feasible candidates of ``mask`` are the
    same as with a full check — every cheaper one was checked — but the rejection counts cover
    only the checked ones (the rest count as "unchecked")."""
    from aerialswing import primitives as prim
    candidates = np.flatnonzero(mask & (status == UNCHECKED))
    head = min(len(candidates), 4096)   # an O(N) partition finds the cheapest few first
    if head < len(candidates):
        first = np.argpartition(cost[candidates], head - 1)[:head]
        order = candidates[first[np.argsort(cost[candidates[first]], kind="stable")]]
    else:
        order = candidates[np.argsort(cost[candidates], kind="stable")]
    position, block, found = 0, 64, 0
    feasible = int(prim.Status.FEASIBLE)
    while position < len(candidates) and found < sampling.verify_best:
        if position + block > len(order) and len(order) < len(candidates):
            # past the partitioned head: order the rest (rare: needs > 4096 cheap rejections)
            rest = np.setdiff1d(candidates, order, assume_unique=True)
            order = np.concatenate([order, rest[np.argsort(cost[rest], kind="stable")]])
        chosen = order[position:position + block]
        result = limits.check(batch[chosen], sampling.threads)
        status[chosen] = result
        found += int(np.count_nonzero(result == feasible))
        position += block
        block *= 4
    return found


def _check_rest(batch, mask, limits, sampling, status) -> None:
    """Certify every candidate of ``mask`` not checked yet (in place)."""
    rest = np.flatnonzero(mask & (status == UNCHECKED))
    if len(rest):
        status[rest] = limits.check(batch[rest], sampling.threads)


def _groups(first, fallback):
    """The verification groups: the selection's own, then (only if needed) the paper's
    cheapest candidates not yet tried — a fast candidate that fails the whole-body check must not
    leave the robot without a plan when a slower one flies."""
    yield from first
    extra = fallback()
    if len(extra):
        yield "cheapest_fallback", extra


def _cheapest_fallback(batch, cost, normal_ok, status, limits, sampling, tried, prim):
    """The ``verify_best`` cheapest feasible candidates not in ``tried`` (certifying the rest
    first when ``check_all=False`` left some unchecked)."""
    if not sampling.check_all:
        _check_rest(batch, normal_ok, limits, sampling, status)
    feasible = (status == int(prim.Status.FEASIBLE)) & normal_ok
    feasible[np.asarray(tried, dtype=np.int64)] = False
    index = np.flatnonzero(feasible)
    k = min(sampling.verify_best, len(index))
    if k == 0:
        return index
    if k < len(index):
        index = index[np.argpartition(cost[index], k - 1)[:k]]
    return index[np.argsort(cost[index], kind="stable")]


#: the recovery's planned stop takes this many times the shortest the acceleration box allows:
#: the shortest ones start with a snap (an angular acceleration) the rotors cannot give after a
#: fast hit, so the hover point is set where an unhurried stop ends
STOP_SLOWDOWN = 2.0
#: the recovery's hover point is this far (m) inside the arena's walls
RECOVERY_WALL_ROOM = 0.3
#: and, with the default arena, at most ``ARENA_HORIZONTAL_ROOM − EXCURSION_MARGIN`` from the box
#: spanned by the start and the ball (room for the closed loop's tracking error)
EXCURSION_MARGIN = 0.15


def stop_duration(v, deceleration, brake=0.0) -> float:
    """The recovery's duration for a hit velocity v (3 floats): ``STOP_SLOWDOWN`` times the
    shortest the acceleration box (its smaller side per axis: ``deceleration``) allows (the
    free-end stop's peak deceleration is 1.5|v|/D), and no shorter than the recovery's shortest
    nor the yaw's brake after the ball's kick (``brake``: it runs during the recovery,
    ``_verify``). Scalar code (a few per plan; numpy's per-call cost was most of it); the room
    test's kernel (``stops_inside``) computes the same for every candidate."""
    D = STOP_SLOWDOWN * max(1.5 * abs(v[k]) / deceleration[k] for k in range(3))
    return max(max(D, float(RECOVERY_DURATIONS[0])), brake)


def stop_point(p, v, a, D) -> list:
    """Where the free-end recovery of duration D from the hit state (p, v, a) comes to rest: per
    axis j = γ + βt with β = 12(v + aD/2)/D³ (the minimum-jerk solution, α = 0) ends at
    p + vD/2 + aD²/12."""
    return [p[k] + v[k] * D / 2 + a[k] * D * D / 12 for k in range(3)]


def _reach(end, reach, box_lo, box_hi, lo, hi) -> tuple:
    """``end`` (3 floats) moved inside the recovery's room: no farther than ``reach`` from the
    start–ball box (``box_lo``, ``box_hi``; ``reach`` is infinite unless the arena is the default
    one: the corners of its box lie farther out than its sides, and the flight's excursion is a
    distance from that box), and inside [``lo``, ``hi``]: ``RECOVERY_WALL_ROOM`` (or less, in a
    small arena) inside the arena's walls (``_room_constants``)."""
    nearest = [min(max(end[k], box_lo[k]), box_hi[k]) for k in range(3)]
    d = [end[k] - nearest[k] for k in range(3)]
    out = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    if out > reach:
        scale = reach / max(out, 1e-300)
        end = [nearest[k] + (end[k] - nearest[k]) * scale for k in range(3)]
    return tuple(min(max(end[k], lo[k]), hi[k]) for k in range(3))


def _recovery_target(context, approach, brake) -> tuple:
    """The recovery's hover point for this approach: where its free-end stop of the recovery's
    duration (``stop_duration``, the yaw's ``brake`` included) ends, at the start height, moved
    inside the recovery's room (``_reach``): every recovery try then stops near its natural
    end, without overshooting past it. The constants are the room test's (``_room_constants``)."""
    p, v, a = approach.evaluate_scalar(approach.duration)[:3]
    room = _room_constants(context)
    end = stop_point(p, v, a, stop_duration(v, room.deceleration, brake))
    end[2] = room.height
    return _reach(end, room.reach, room.box_lo, room.box_hi, room.lo, room.hi)


def _room_to_stop(context, batch, index, speed, rejections):
    """The certified candidates that can stop inside their room after the hit (the others are
    counted as ``arena_stop``), and their predicted ``speed``: a necessary condition for their
    recovery, checked before the selection so that its few whole-body verifications go to
    candidates that can pass."""
    if len(index) == 0:
        return index, speed
    ok = _stops_inside(context, batch, index, speed)
    if not ok.all():
        rejections["arena_stop"] = int((~ok).sum())
    return index[ok], speed[ok]


def _stops_inside(context, batch, index, speed) -> np.ndarray:
    """``_room_to_stop``'s test, a boolean per candidate ``index`` (the C++ kernel
    ``stops_inside`` of candidates.hpp): the free-end stop (``stop_point``) of the recovery's
    duration (``stop_duration``, the yaw's brake of the ball's kick at the predicted hit ``speed``
    included) ends, at the start height, within the reach of the start–ball box (default arena)
    and ``RECOVERY_WALL_ROOM`` inside the arena's walls — where ``_reach`` leaves it unmoved."""
    index = np.ascontiguousarray(index, dtype=np.int64)
    out = np.empty(len(index), dtype=bool)
    duration, alpha, beta, gamma = context.candidate_arrays
    _core.stops_inside(*_room_constants(context), index, duration, alpha, beta, gamma,
                       np.ascontiguousarray(speed, dtype=np.float64), out,
                       threads_arg(context.sampling.threads))
    return out


class RoomConstants(NamedTuple):
    """``_core.stops_inside``'s arguments before the candidates' arrays (its order), once per
    plan: the start state, the stop's deceleration per axis and its duration rule, the kick's
    brake, the hover height, and the room (the reach from the start–ball box, infinite unless
    the arena is the default one; the walls less ``RECOVERY_WALL_ROOM``)."""

    p0: tuple
    v0: tuple
    a0: tuple
    deceleration: tuple
    slowdown: float
    shortest: float
    brake_per_speed: float
    settle_min: float
    height: float
    reach: float
    box_lo: tuple
    box_hi: tuple
    lo: tuple
    hi: tuple


def _room_constants(context) -> RoomConstants:
    """The arguments of ``_core.stops_inside`` before the candidates' arrays, once per plan."""
    room = context.room_constants
    if room is None:
        arena, limits = context.arena, context.limits
        lo_a, hi_a = limits.acceleration_box()
        lo = np.asarray(arena.lower) + arena.margin
        hi = np.asarray(arena.upper) - arena.margin
        wall = np.minimum(RECOVERY_WALL_ROOM, 0.25 * hi - 0.25 * lo)   # walls 1e308 apart: no overflow
        brake_per_speed = 1.5 * context.kick_per_speed * context.yaw_inertia / (
            KICK_BRAKE_AUTHORITY * context.yaw_authority)
        reach = ARENA_HORIZONTAL_ROOM - EXCURSION_MARGIN if context.arena_default else math.inf
        room = context.room_constants = RoomConstants(
            *(tuple(getattr(context, k).tolist()) for k in ("p0", "v0", "a0")),
            tuple(np.minimum(-lo_a, hi_a).tolist()), STOP_SLOWDOWN, float(RECOVERY_DURATIONS[0]),
            brake_per_speed, YAW_SETTLE_MIN, float(context.p0[2]), reach,
            tuple(np.minimum(context.p0, context.ball).tolist()),
            tuple(np.maximum(context.p0, context.ball).tolist()),
            tuple((lo + wall).tolist()), tuple((hi - wall).tolist()))
    return room


def _census(status, normal_ok, Status, index=None, threads=1, store=None):
    """The feasible candidates (indices, ascending) among those whose face normal passed, and the
    rejections by reason among those, in code order (``unchecked`` first), then
    ``normal_tolerance``: the C++ kernel ``status_census`` over the int8 codes seen as bytes (−1,
    ``UNCHECKED``, is 255), on ``threads`` threads (None: all cores). ``index``: an (N,) int64
    buffer for the indices (the result is a view of its first entries), else a fresh one."""
    counts = np.empty(256, dtype=np.int64)
    if index is None:
        index = np.empty(len(status), dtype=np.int64)
    found = _core.status_census(np.ascontiguousarray(status, dtype=np.int8),
                                np.ascontiguousarray(normal_ok, dtype=bool),
                                int(Status.FEASIBLE), counts, index, threads=threads_arg(threads))
    names = None if store is None else store.status_names
    if names is None:
        names = [(code, "unchecked" if code == UNCHECKED
                                          else Status(code).name.lower()) for code in
                                         [UNCHECKED] + [int(c) for c in Status
                                                        if int(c) != int(Status.FEASIBLE)]]
        if store is not None:
            store.status_names = names
    numbers = counts.tolist()
    rejections = {}
    for code, name in names:
        number = numbers[code & 0xFF]
        if number:
            rejections[name] = number
    bad = len(normal_ok) - sum(numbers)
    if bad:
        rejections["normal_tolerance"] = bad
    return index[:found], rejections



def _time_grid(end: float, dt: float, extra, offset: float = 0.0) -> np.ndarray:
    """``offset`` + the uniform grid over [0, end] (step ≤ dt) with the points of ``extra`` inside
    (0, end) added, sorted; a point that repeats the previous one up to 1e-9 s is dropped, never an
    end: strictly increasing, also after the shift by ``offset``. The merge is the C++ kernel
    ``time_grid`` (``aerialswing/verify.hpp``); the grid is ``np.linspace(0, end, steps)``'s values
    (k·step, the last point exactly ``end``)."""
    steps = max(2, int(math.ceil(end / dt)) + 1)
    step = end / (steps - 1)
    if step > 0.0 and math.isfinite(step):
        extra = extra if type(extra) is list else list(extra)
        out = np.empty(steps + len(extra))
        return out[:_core.time_grid(end, steps, step, extra, offset, out)]
    # a zero-length interval: every point is 0
    return offset + np.linspace(0.0, end, steps)[[0, -1]]


def _recovery_row(rec, durations, cost, k, pf, vf, af) -> tuple:
    """Recovery ``k`` of the recovery batch (coefficients ``rec`` (3, M, 3) alpha, beta, gamma,
    ``durations`` (list), ``cost``) as ``Polynomial``'s fields (p0, v0, a0, alpha, beta, gamma,
    duration, cost), its start state the hit state (pf, vf, af): only the tries that are used
    become lists (the taken one a ``Polynomial``)."""
    return (list(pf), list(vf), list(af), rec[0, k].tolist(), rec[1, k].tolist(),
            rec[2, k].tolist(), durations[k], float(cost[k]))


def _approach(context, batch, i) -> Polynomial:
    """``Polynomial.from_primitive(batch, i)``, reading the batch's arrays once per plan (its
    properties return fresh views); every approach starts at the plan's start state (the batch
    holds exactly these values)."""
    arrays = context.batch_arrays
    if arrays is None or arrays[0] is not batch:
        arrays = context.batch_arrays = (batch, [np.asarray(getattr(batch, name)) for name in (
            "alpha", "beta", "gamma", "duration", "cost")], [getattr(context, name).tolist() for name in
                                                            ("p0", "v0", "a0")])
    (alpha, beta, gamma, duration, cost), (p0, v0, a0) = arrays[1], arrays[2]
    return Polynomial(p0=list(p0), v0=list(v0), a0=list(a0), alpha=alpha[i].tolist(),
                      beta=beta[i].tolist(), gamma=gamma[i].tolist(),
                      duration=float(duration[i]), cost=float(cost[i]))


def _verify(context, batch, i, pose, joint_limits, recovery_point, recovery_limits, limits, prim,
            q0_racket) -> dict:
    """Racket swing + racket–ball test + recovery + whole-body check for candidate ``i``.

    The swing is planned here (``plan_swing_joint``); everything after it is one C++ call,
    ``_core.CandidateVerifier.verify`` (``aerialswing/verify.hpp``, ``verify_candidate``: the
    racket–ball test, the hit state, the recovery batch and its tries, the time grids, the final
    hover's sample and the whole-body decision), which returns what the plan stores as Python
    lists. Models without the planar fast path take ``_verify_reference`` (the same steps as
    Python glue around the public checks), which is also the tests' reference for the kernel."""
    approach = _approach(context, batch, i)
    hit_time = approach.duration
    swing = _racket_swing(context, q0_racket, pose, hit_time, joint_limits)
    if not swing.feasible:
        return {"feasible": False, "reason": swing.reason}
    yaw_plan, spot, brake = _candidate_yaw(context, pose, approach, swing)
    excursion = _yaw_excursion(context, swing)
    if excursion > context.max_yaw_excursion:
        return {"feasible": False, "reason": "yaw_excursion"}
    if recovery_point is None:
        target = _recovery_target(context, approach, brake)
    else:
        target = tuple(recovery_point.tolist())
    margin = limits.whole_body_thrust_margin
    verifier = _candidate_verifier(context, pose, recovery_limits, margin)
    if verifier is None:
        out = _verify_reference(context, approach, swing, pose, target, recovery_limits, margin,
                                prim, settle=max(swing.settle_duration, brake))
        out.update(yaw_plan=yaw_plan, sweet_spot=spot, yaw_brake_time=brake, yaw_excursion=excursion)
        return out
    settle = max(swing.settle_duration, brake)
    result = verifier.verify(approach, swing.trajectory.segments, context.yaw_base.segments,
                             yaw_plan.free.segments, settle, swing.rest_angle, target,
                             context.sampling.check_dt)
    if result[0] != _CANDIDATE_OK:
        return {"feasible": False, "reason": _candidate_reason(result, prim)}
    _, times, thrusts, hover_thrusts, recovery = result
    return {"feasible": True, "reason": "ok", "swing": swing, "approach": approach,
            "recovery": Polynomial(*recovery), "times": times, "rotor_thrusts": thrusts,
            "hover_thrusts": hover_thrusts, "yaw_plan": yaw_plan, "sweet_spot": spot,
            "yaw_brake_time": brake, "yaw_excursion": excursion}


def _racket_swing(context, q0_racket, pose, hit_time, joint_limits):
    """The racket's profile for a hit at ``hit_time``: from rest at ``q0_racket``
    (``plan_swing_joint``), behind the brake of a moving start (``racket_start``)."""
    brake = context.brake
    delay = 0.0 if brake is None else brake.duration
    if delay >= hit_time:     # not sampled (``duration_min`` covers the brake): a guard
        return swing_infeasible(q0_racket, pose.hit_angle, hit_time, "racket_timing")
    swing = plan_swing_joint(q0_racket, pose.hit_angle, hit_time - delay, pose.swing_direction,
                             joint_limits, return_to_start=True, cache=context.store.swing_grids)
    return swing if delay == 0.0 else with_brake(brake, swing)


def _candidate_yaw(context, pose, approach, swing):
    """The candidate's yaw: the setup's free yaw up to the hit, then the ball's kick
    (``planning/yaw.py``, ``ball_kick_rate``: the ball's momentum, predicted from the sweet spot's
    state at the hit, turns the body) brought to rest by the rotors. Returns (the yaw plan, also
    set as ``context.yaw_plan`` for this candidate's checks; the sweet spot at the hit; the
    brake time)."""
    base = YawPlan(context.yaw_base, context.coupling)
    spot = _sweet_spot_at_hit(context, pose, approach, swing, base)
    cog = approach.evaluate_scalar(approach.duration)[0]
    closing = spot[1] if context.ball_velocity is None else spot[1] - context.ball_velocity
    rate = ball_kick_rate(spot[0], cog, closing, context.direction, context.ball_mass,
                          context.yaw_inertia)
    brake = kick_brake_time(rate, context.yaw_inertia, context.yaw_authority, YAW_SETTLE_MIN)
    yaw_plan = YawPlan(with_kick(context.yaw_base, approach.duration, rate, brake),
                       context.coupling)
    context.yaw_plan = yaw_plan
    return yaw_plan, spot, brake


def _yaw_excursion(context, swing) -> float:
    """Largest |ψ − ψ_start| of the plan (rad): the free yaw's extremes (its ends: a hold, or a
    monotone stop) plus Φ's over the racket's extremes (the rest points of its segments; Φ is
    monotone, h/I > 0)."""
    yaw_plan = context.yaw_plan
    start = context.start_yaw
    free = [seg.coefficients[0] for seg in yaw_plan.free.segments]
    angles = [seg.coefficients[0] for seg in swing.trajectory.segments] + [swing.rest_angle]
    value = yaw_plan.coupling.value_scalar
    phi = [value(min(angles))[0], value(max(angles))[0]]     # Φ is monotone: its extremes
    return max(abs(f - p - start) for f in free + [free[-1]] for p in phi)


#: ``verify_candidate``'s stages (``aerialswing/verify.hpp``, ``CandidateStage``)
_CANDIDATE_OK, _CANDIDATE_RACKET_BALL, _CANDIDATE_RECOVERY = 0, 1, 2


def _candidate_reason(result, prim) -> str:
    """The reason string of a rejected ``CandidateVerifier.verify`` result (stage, code, hover)."""
    stage, code, by_hover = result
    if stage == _CANDIDATE_RACKET_BALL:
        return "racket_ball"
    if stage == _CANDIDATE_RECOVERY:
        return "recovery_" + prim.Status(code).name.lower()
    return ("hover_" if by_hover else "") + _WHOLEBODY_REASONS[code]



def _candidate_verifier(context, pose, recovery_limits, margin):
    """The ``_core.CandidateVerifier`` of this plan's setup (None for models without the planar
    fast path), built once per setup: cached by the setup's recovery limits (one object per
    cached setup), checked by identity with the racket–ball test and the model and by the values
    it holds; kept in ``context`` for the plan's further candidates."""
    verifier = context.verifier
    if verifier is not False:
        return verifier
    model = context.model
    wm = model._fast
    if wm is None:
        context.verifier = None
        return None
    q, racket_ball = context.q, context.racket_ball
    coupling = context.yaw_plan.coupling
    values = (coupling.phi, float(margin), context.racket_joint, context.ball_tuple,
              context.gravity_tuple, q.tobytes())
    verifiers = context.store.verifiers
    entry = verifiers.get(id(recovery_limits))
    if (entry is None or entry[0] is not recovery_limits or entry[1] is not racket_ball
            or entry[2] is not wm or entry[3] != values):
        if len(verifiers) > 64:
            verifiers.clear()
        main, near_floor = recovery_limits.core_limits()
        verifier = _core.CandidateVerifier(
            wm, racket_ball, main, near_floor, recovery_limits.halfspace, RECOVERY_DURATIONS,
            RECOVERY_SPREAD, RECOVERY_TRIES, q, context.racket_joint, coupling.core,
            float(margin), context.ball, context.gravity)
        entry = verifiers[id(recovery_limits)] = (recovery_limits, racket_ball, wm, values,
                                                        verifier)
    context.verifier = entry[4]
    return entry[4]


def _verify_reference(context, approach, swing, pose, target, recovery_limits, margin,
                      prim, settle=None) -> dict:
    """``_verify`` after the swing, as Python glue around the separate kernels and the public
    whole-body check (``_whole_body_decision_reference``): the path of models without the planar
    fast path, and the tests' reference for ``CandidateVerifier.verify``."""
    q, r = context.q, context.racket_joint
    hit_time = approach.duration
    if not _racket_clear_of_ball(context, approach, swing, pose):
        return {"feasible": False, "reason": "racket_ball"}
    pf, vf, af = approach.evaluate_scalar(hit_time)[:3]   # the same arithmetic as ``evaluate``
    follow = swing.settle_duration if settle is None else settle
    # RECOVERY_DURATIONS[RECOVERY_DURATIONS >= follow] (sorted: a suffix)
    choices = RECOVERY_DURATIONS[bisect.bisect_left(_RECOVERY_LIST, follow):]
    if len(choices) == 0:
        choices = np.array([follow * 1.2])
    # ``prim.solve`` of (pf, vf, af) over ``choices`` to hover at ``target`` and
    # ``recovery_limits.check`` of that batch, in one C++ call (``_core.recovery_batch``)
    count = len(choices)
    rec = np.empty((3, count, 3))                        # alpha, beta, gamma
    rec_cost = np.empty(count)
    rec_status = np.empty(count, dtype=np.int8)
    start = np.array([pf, vf, af])
    _core.recovery_batch(start, np.array(target, dtype=float), choices, context.gravity_rows,
                         *recovery_limits.core_limits(), recovery_limits.halfspace, rec[0],
                         rec[1], rec[2], rec_cost, rec_status)
    ok = np.flatnonzero(rec_status == context.feasible_code)
    if len(ok) == 0:
        return {"feasible": False, "reason": "recovery_" + prim.Status(int(rec_status[0])).name.lower()}
    dt = context.sampling.check_dt
    boundaries = [seg.start for seg in swing.trajectory.segments]
    # the hit is where the plan is most violent (the recovery's snap starts there, the racket's
    # reaction ramps down): a 4× finer grid for 35 ms on each side — a denser check, and a
    # feed-forward table that interpolates the rotor thrusts there to ≈ 0.01 N like elsewhere
    fine = [dt / 4.0 * k for k in range(1, 8)]
    times_a = _time_grid(hit_time, dt, boundaries + [hit_time - x for x in fine])
    n = len(q)
    q_end = q.copy()
    q_end[r] = swing.rest_angle
    durations = choices.tolist()
    tries = _recovery_tries(durations, ok)
    first = _recovery_row(rec, durations, rec_cost, tries[0], pf, vf, af)
    final = Polynomial(*first).evaluate_scalar(first[6])[0]
    hover_sample = [*final, *([0.0] * 12), *q_end.tolist(), *([0.0] * (2 * n))]
    # the recovery tries: their batch rows, on grids hit_time + the uniform grid (step ≤ dt) of
    # their duration with the swing's segment starts and the fine points after the hit
    recovery = (rec, choices, rec_cost, tries, start, [b - hit_time for b in boundaries] + fine, dt)
    chosen, reason, thrusts, hover_thrusts, grid = _whole_body_decision_reference(
        context, pose, approach, times_a, recovery, hit_time, swing, hover_sample, margin)
    if chosen < 0:
        return {"feasible": False, "reason": reason}
    return {"hover_thrusts": hover_thrusts.tolist(), "feasible": True, "reason": "ok",
            "swing": swing, "approach": approach,
            "recovery": Polynomial(*_recovery_row(rec, durations, rec_cost, tries[chosen], pf, vf,
                                                  af)),
            "times": np.concatenate([times_a, grid]).tolist(), "rotor_thrusts": thrusts.tolist()}


#: the decision over the pieces of ``_verify`` (``aerialswing/verify.hpp``, ``verify_whole_body``):
#: with the final hover feasible, the first recovery try that passes is taken and then the
#: approach decides (its reason if it fails); no try passes: the last try's reason; the hover
#: infeasible: the last try decides ("hover_" + the hover's reason if it passes, else its own).
#: A try before the last matters only through pass/fail, so the kernel drops it at its first
#: sample that fails whatever the sampling error, and computes the approach only once a try passed.
_WHOLEBODY_REASONS = _core.WHOLEBODY_REASONS


def _whole_body_decision_reference(context, pose, approach, times_a, recovery, hit_time, swing,
                                   hover_sample, margin):
    """The decision (above) on the public ``model.check_whole_body_pieces``, every piece it
    needs checked in full, the grids by ``_time_grid`` and the pieces' samples by
    ``_core.sample_pieces``: the path of models without the planar fast path, and the tests'
    reference for the kernel. ``recovery``: (batch coefficients (3, M, 3), durations (M,), costs,
    tries, the hit state rows (3, 3), the grids' extra points, dt). Returns (taken try or -1,
    reason, the approach's and the taken try's rotor thrusts (rows), the hover's, the taken
    try's grid)."""
    model, n = context.model, len(context.q)
    rec, durations, cost, tries, start, extra, dt = recovery
    pf, vf, af = start.tolist()
    durations_list = durations.tolist()
    rows = [_recovery_row(rec, durations_list, cost, k, pf, vf, af) for k in tries]
    grids = [_time_grid(row[6], dt, extra, hit_time) for row in rows]
    sample = np.asarray(hover_sample, dtype=float)[None, :]
    hover_time = np.array([grids[0][-1]])
    r = context.racket_joint
    yaw = context.yaw_plan.states(hover_time, sample[:, 15 + r], sample[:, 15 + n + r],
                                     sample[:, 15 + 2 * n + r])
    hover_piece = (hover_time, sample[:, 0:3], sample[:, 3:6], sample[:, 6:9],
                   sample[:, 9:12], sample[:, 12:15], yaw[:, 0], sample[:, 15:15 + n],
                   sample[:, 15 + n:15 + 2 * n], sample[:, 15 + 2 * n:], yaw[:, 1], yaw[:, 2])
    hover = model.check_whole_body_pieces([hover_piece], thrust_margin=margin)[0]
    reason = "recovery"
    for k, row in enumerate(rows):
        if not hover.feasible and k < len(rows) - 1:
            continue
        check = model.check_whole_body_pieces(
            [_piece(context, pose, Polynomial(*row), grids[k], hit_time, swing)],
            thrust_margin=margin)[0]
        if not check.feasible:
            reason = check.reason
            continue
        if not hover.feasible:
            return -1, "hover_" + hover.reason, None, None, None
        check_a = model.check_whole_body_pieces(
            [_piece(context, pose, approach, times_a, 0.0, swing)], thrust_margin=margin)[0]
        if not check_a.feasible:
            return -1, check_a.reason, None, None, None
        thrusts = np.vstack([check_a.inverse_dynamics.rotor_thrusts,
                             check.inverse_dynamics.rotor_thrusts])
        return (k, "ok", thrusts, np.asarray(hover.inverse_dynamics.rotor_thrusts)[0], grids[k])
    return -1, reason, None, None, None


def _recovery_tries(durations, ok):
    """Indices (into ``durations``) of the certified recoveries to verify: the shortest, then each
    next one at least ``RECOVERY_SPREAD`` times longer, ``RECOVERY_TRIES`` at most."""
    tries, last = [], 0.0
    durations = durations.tolist() if isinstance(durations, np.ndarray) else durations
    for j in (ok.tolist() if isinstance(ok, np.ndarray) else ok):
        if durations[j] >= last * RECOVERY_SPREAD:
            tries.append(int(j))
            last = float(durations[j])
            if len(tries) == RECOVERY_TRIES:
                break
    return tries


def _sample_parts(context, parts, swing):
    """The samples of ``parts`` (``(poly, times, offset)``), their times one after another, in one
    C++ call (``_core.sample_pieces``, ``verify.hpp``) into one (K, 15 + 3n) array: the CoG state
    of ``poly`` at the local times ``times - offset`` clipped to [0, duration] (as
    ``Polynomial.evaluate`` clips), the racket from the swing, the other joints at rest in the
    start shape. Returns (states (K, 15), q, q_dot, q_ddot (K, n) views, lengths)."""
    q = context.q
    lengths = [len(t) for _, t, _ in parts]
    if len(parts) > 1:
        times = np.concatenate([t for _, t, _ in parts])
    else:
        times = np.ascontiguousarray(parts[0][1], dtype=float)
    n = len(q)
    out = np.empty((len(times), 15 + 3 * n))
    table = np.array([[*poly.p0, *poly.v0, *poly.a0, *poly.alpha, *poly.beta, *poly.gamma,
                       poly.duration, offset] for poly, _, offset in parts], dtype=float)
    starts, ends, coefficients = swing.trajectory.segment_table()
    _core.sample_pieces(table, np.array(lengths, dtype=np.int64), times, starts, ends,
                        coefficients, q, context.racket_joint, out)
    return out[:, :15], out[:, 15:15 + n], out[:, 15 + n:15 + 2 * n], out[:, 15 + 2 * n:], lengths


def _pieces(context, pose, parts, swing) -> list:
    """``_piece`` for several ``(poly, times, offset)``, with one kernel call for all of them
    (``_sample_parts``; each piece's arrays are row slices)."""
    states, qs, qd, qdd, lengths = _sample_parts(context, parts, swing)
    r = context.racket_joint
    out, start = [], 0
    for (_, t, offset), length in zip(parts, lengths):
        end = start + length
        x = states[start:end]
        # the approach (offset 0) takes the yaw before the ball's kick, the recovery the one
        # after it (its rate jumps at the hit: verify.hpp's ``yaw`` and ``yaw_after``)
        yaw_plan = (YawPlan(context.yaw_base, context.coupling) if offset == 0.0
                    else context.yaw_plan)
        yaw = yaw_plan.states(t, qs[start:end, r], qd[start:end, r], qdd[start:end, r])
        out.append((t, x[:, 0:3], x[:, 3:6], x[:, 6:9], x[:, 9:12], x[:, 12:15],
                    np.ascontiguousarray(yaw[:, 0]), qs[start:end], qd[start:end], qdd[start:end],
                    np.ascontiguousarray(yaw[:, 1]), np.ascontiguousarray(yaw[:, 2])))
        start = end
    return out


def _piece(context, pose, poly, times, offset, swing):
    """The arguments of ``model.check_whole_body`` for one smooth piece (approach or recovery) at
    ``times``: the CoG state from ``poly`` (local time ``times - offset``), the racket from the
    swing, every other joint at rest in the start shape."""
    return _pieces(context, pose, [(poly, times, offset)], swing)[0]


RACKET_BALL_DT = 0.005  # s, sampling step of the racket–ball test (racket ≤ 8 rad/s: ≤ 4 cm/step)


def _racket_ball_constants(geometry, pose, reach_horizontal: float, ball_radius: float):
    """The racket–ball test of ``_racket_clear_of_ball`` for one geometry, pose and ball size
    (the C++ kernel's constants, ``_core.RacketBallTest``): part of the setup."""
    reach = reach_horizontal + geometry.head_radius
    spot = geometry.spot_ref - geometry.joint_position
    face_normal = pose.face * geometry.normal_ref
    return _core.RacketBallTest(
        close=(reach + ball_radius + geometry.head_radius) ** 2,
        near=(ball_radius + geometry.head_radius) ** 2,
        cog=tuple((geometry.cog_ref - geometry.cog_k - geometry.joint_position).tolist()),
        k=tuple(geometry.cog_k.tolist()), q_ref=float(geometry.q_ref),
        axis=tuple(geometry.racket_direction_ref.tolist()), length=float(geometry.racket_length),
        normal=tuple(face_normal.tolist()), front=float(spot @ face_normal), dt=RACKET_BALL_DT)


def _racket_clear_of_ball(context, approach, swing, pose) -> bool:
    """Before the hit, the racket may come near the ball only with its face, from behind the
    ball: wherever the ball is within (ball radius + head radius) of the racket's axis segment
    (a capsule that contains the head disk and the handle), it must lie on the front side of the
    face, (ball − sweet spot)·n > 0. Sampled every ``RACKET_BALL_DT`` (not certified: the racket
    is not part of the certified ball sphere because it must touch the ball at the hit).

    Computed in the racket's own frame (the base frame turned back by the racket angle about the
    racket joint), where the racket's segment, sweet spot and face normal are constants: only
    the ball moves there (the formulas: ``aerialswing/verify.hpp``, ``racket_clear_of_ball``; the
    C++ kernel evaluates the approach and the racket angle at every sample, no per-sample
    Python)."""
    starts, ends, coefficients = swing.trajectory.segment_table()
    yaw_plan = context.yaw_plan
    return context.racket_ball.clear(approach.core_row(), approach.duration, starts, ends,
                                        coefficients, *yaw_plan.free.segment_table(),
                                        yaw_plan.coupling.core, context.ball_tuple,
                                        context.gravity_tuple)


def _sweet_spot_at_hit(context, pose, approach, swing, yaw_plan):
    """Sweet-spot position, velocity and normal at the hit (world frame), in scalar code.

    From the robot geometry's closed forms (``RobotGeometry``: the model's own sweet spot, face
    normal and CoG at the reference angle, turned rigidly about the racket joint — verified
    against the model when the geometry is built): with the attitude R and body rate ω of the
    hit state (``_flat_scalar``), s = p + R·o, v_s = v + R·(ω × o + (∂s/∂q − ∂c/∂q)·q̇),
    n = R·n_b, o = s_b − c_b (``pose.offset``). ``model.sweet_spot`` (forward kinematics) gives
    the same to rounding; the tests compare the two."""
    pos, vel, acc, jerk = approach.evaluate_scalar(approach.duration)[:4]
    T = approach.duration
    yaw_rate = yaw_plan.state(T, *swing.trajectory.evaluate_scalar(T))[1]   # before the kick
    R, w = _flat_scalar_rows(acc, jerk, pose.yaw, context.gravity_tuple, yaw_rate)
    o, lever = pose.offset.tolist(), context.store.spot_lever(context.geometry, pose)
    q_dot = swing.hit_velocity
    rel = (w[1] * o[2] - w[2] * o[1] + lever[0] * q_dot,
           w[2] * o[0] - w[0] * o[2] + lever[1] * q_dot,
           w[0] * o[1] - w[1] * o[0] + lever[2] * q_dot)
    n = pose.normal.tolist()
    spot, velocity, normal = [], [], []
    for i in range(3):
        row = R[i]
        spot.append(pos[i] + (row[0] * o[0] + row[1] * o[1] + row[2] * o[2]))
        velocity.append(vel[i] + (row[0] * rel[0] + row[1] * rel[1] + row[2] * rel[2]))
        normal.append(row[0] * n[0] + row[1] * n[1] + row[2] * n[2])
    return spot, velocity, normal




def _assemble(context, batch, i, pose, outcome, rejections, feasible_count) -> SwingPlan:
    approach, recovery, swing = outcome["approach"], outcome["recovery"], outcome["swing"]
    hit_time = approach.duration
    details = context.details
    context.yaw_plan = outcome["yaw_plan"]
    details.update(hit_velocity_racket=swing.hit_velocity, backswing_angle=swing.backswing_angle,
                   end_angle=swing.end_angle, backswing_duration=swing.backswing_duration,
                   swing_duration=swing.swing_duration, rest_angle=swing.rest_angle,
                   return_duration=swing.return_duration,
                   yaw_excursion=outcome["yaw_excursion"])
    spot = outcome["sweet_spot"]
    d, v = context.direction.tolist(), spot[1]
    hit_speed = v[0] * d[0] + v[1] * d[1] + v[2] * d[2]
    details.update(hit_speed=hit_speed, hit_speed_magnitude=math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]),
                   hit_speed_met=bool(hit_speed >= context.hit_speed_target))
    if "timing" in details and "select_verify" in details["timing"]:
        details["timing"]["assemble"] = time.perf_counter() - context.clock - sum(details["timing"].values())
    return SwingPlan(
        status="ok", hit_time=hit_time, duration=hit_time + recovery.duration,
        yaw=context.start_yaw, yaw_plan=outcome["yaw_plan"], hit_yaw=pose.yaw,
        final_yaw=outcome["yaw_plan"].state(hit_time + recovery.duration + outcome["yaw_brake_time"],
                                            swing.rest_angle, 0.0, 0.0)[0],
        joint_angles=context.q.tolist(), racket_joint=context.racket_joint,
        approach=approach, recovery=recovery, racket=swing.trajectory, sweet_spot_at_hit=spot,
        ball_position=context.ball.tolist(), hit_direction=context.direction.tolist(),
        rejections=rejections, candidates=context.sampling.candidates,
        feasible_candidates=feasible_count, selected=i, cost=approach.cost,
        planning_time=time.perf_counter() - context.clock, seed=context.sampling.seed,
        feedforward_time=outcome["times"], feedforward_rotor_thrusts=outcome["rotor_thrusts"],
        hover_rotor_thrusts=outcome["hover_thrusts"], gravity=context.gravity.tolist(),
        message="", details=details, hit_speed=hit_speed,
        hit_speed_target=context.hit_speed_target, robot_mass=float(context.model.mass),
        thrust_max=[float(x) for x in context.model.thrust_max],
        joint_names=list(context.model.joint_names))


def _infeasible(context, yaw, status, rejections, message, feasible_count=0) -> SwingPlan:
    model, q = context.model, context.q
    hover = np.asarray(model.hover_thrusts(q), dtype=float)
    nan3 = [math.nan] * 3
    return SwingPlan(
        status=status, hit_time=0.0, duration=0.0, yaw=float(yaw), joint_angles=q.tolist(),
        racket_joint=context.racket_joint, approach=Polynomial.hold(context.p0),
        recovery=Polynomial.hold(context.p0),
        racket=JointTrajectory.hold(float(q[context.racket_joint])),
        sweet_spot_at_hit=(nan3, nan3, nan3), ball_position=context.ball.tolist(),
        hit_direction=context.direction.tolist(), rejections=dict(rejections),
        candidates=context.sampling.candidates, feasible_candidates=feasible_count, selected=-1,
        cost=math.inf, planning_time=time.perf_counter() - context.clock,
        seed=context.sampling.seed, feedforward_time=[0.0],
        feedforward_rotor_thrusts=[hover.tolist()], hover_rotor_thrusts=hover.tolist(), gravity=context.gravity.tolist(),
        message=message, details=context.details,
        hit_speed_target=context.hit_speed_target, robot_mass=float(model.mass),
        thrust_max=[float(x) for x in model.thrust_max],
        joint_names=list(model.joint_names))
