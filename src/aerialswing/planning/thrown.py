"""Hits on a thrown ball: candidates along the predicted ball path (issue 13 §3).

A ``BallPrediction`` gives the ball's position, velocity and position covariance at any time of
its horizon (``at(t)``). The plan hits it at time ``state.time + T``; the approach of duration T
must put the racket's sweet spot where the ball will be then. So the fixed-ball pipeline
(``selection``) runs once per *hit slot*: a hit time T_k with the ball at b_k = position(t + T_k),
the candidates' durations fixed to T_k (the sampler's clip [T_k, T_k]), the ball's keep-out
sphere and the racket–ball test about b_k. The slots' certified candidates are then ranked
together by the same lexicographic order (hit-speed target, then cost) and verified in that
order; the first that flies is the plan, whose ``hit_time`` is its slot's T_k and whose
``ball_position`` is b_k.

The window of hit times: from the earliest the robot can reach (``sampling.duration[0]``, and
the racket's shortest swing: a slot the swing cannot make is dropped) to the latest of the
prediction's horizon and ``max_time_to_hit`` (``sampling.duration[1]``), on a grid of
``hit_time_step``; only where the prediction is good enough: the largest position σ (square root
of the covariance's largest eigenvalue) at most ``ball_sigma_fraction`` × the racket head's
radius. At most ``max_hit_slots`` slots are planned (evenly spread over the usable ones; each
slot costs a set-up, ≈ 1–2 ms), the candidates shared among them.

The hit direction (``hit_direction`` None): back where the ball came from — opposite its
horizontal velocity at the middle of the usable window, level (a ballistic ball's horizontal
velocity does not turn).

Each slot's candidates are seeded by (seed, slot index) (``seed·4096 + k``): the same seed gives
the same candidates on any thread count. What a static ball sphere cannot express — the ball is
elsewhere before the hit — is a known limitation (docs/planning.md): the body's keep-out sphere
and the racket–ball test are about the hit point.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from .hit_speed import select_order
from .plan import SwingPlan
from .problem import MIN_BALL_HEIGHT
from .reach import out_of_reach
from .selection import (_adopt, _draw_and_certify, _infeasible, _plan_context, _stored_setup,
                        _verify_group, racket_joint_index)

@dataclasses.dataclass(frozen=True)
class HitWindow:
    """The usable hit slots: times T (s, from the plan's start), the ball's positions and
    velocities there, its largest position σ (m); ``reason`` when there is none."""

    times: np.ndarray
    balls: np.ndarray
    velocities: np.ndarray
    sigmas: np.ndarray
    reason: str = ""


def hit_window(settings, state, prediction, head_radius: float, reachable=None,
               earliest: float | None = None) -> HitWindow:
    """Every usable hit slot of ``prediction`` for a plan starting at ``state.time`` (module
    docstring), from ``earliest`` (default ``sampling.duration[0]``); ``reachable(times (K,),
    balls (K, 3))``: whether each slot can be reached at all (bool (K,): the ball high enough
    above the floor, ``_ReachBound``'s acceleration bound and ``reach.out_of_reach``'s travel
    test, ``_ReachBound.within_travel``), asked only for the well-predicted slots. ``spread``
    then keeps at most ``max_hit_slots`` of them."""
    sampling = settings.sampling
    latest = min(sampling.duration[1], prediction.horizon - state.time)
    earliest = max(sampling.duration[0] if earliest is None else earliest,
                   prediction.times[0] - state.time)
    if latest < earliest:
        return _empty(f"the prediction ends {prediction.horizon - state.time:.3f} s after the "
                      f"plan's start, before the earliest hit at {earliest:.3f} s")
    count = int(math.floor((latest - earliest) / settings.hit_time_step + 1e-9)) + 1
    times = earliest + settings.hit_time_step * np.arange(count)
    balls, velocities, covariances = prediction.at(state.time + times)
    sigmas = np.sqrt(np.clip(np.linalg.eigvalsh(covariances)[:, -1], 0.0, None))
    good = sigmas <= settings.ball_sigma_fraction * head_radius
    if not good.any():
        return _empty(f"the prediction's position σ is {sigmas.min():.3f} m at best in the hit "
                      f"window, above {settings.ball_sigma_fraction} × the racket head's radius "
                      f"{head_radius:.3f} m")
    if reachable is not None:
        asked = np.flatnonzero(good)
        good[asked] = reachable(times[asked], balls[asked])
        if not good.any():
            return _empty(f"the ball is out of reach (or too low) at every well-predicted hit "
                          f"time in [{earliest:.3f}, {latest:.3f}] s")
    keep = np.flatnonzero(good)
    return HitWindow(times[keep], balls[keep], velocities[keep], sigmas[keep])


def spread(window: HitWindow, earliest: float, count: int) -> HitWindow:
    """The slots at or after ``earliest``, at most ``count`` of them, evenly spread."""
    keep = np.flatnonzero(window.times >= earliest)
    if not len(keep):
        return _empty(f"every usable hit time {window.times.round(3).tolist()} s is before the "
                      f"racket can swing ({earliest:.3f} s)")
    if len(keep) > count:
        keep = keep[np.round(np.linspace(0, len(keep) - 1, count)).astype(int)]
    return HitWindow(window.times[keep], window.balls[keep], window.velocities[keep],
                     window.sigmas[keep])


def _empty(reason: str) -> HitWindow:
    z = np.zeros((0, 3))
    return HitWindow(np.zeros(0), z, z, np.zeros(0), reason)


def thrown_direction(velocities) -> np.ndarray:
    """Back where the ball came from: opposite its horizontal velocity (the window's middle),
    level."""
    v = np.asarray(velocities[len(velocities) // 2], dtype=float)
    d = np.array([-v[0], -v[1], 0.0])
    norm = float(np.linalg.norm(d))
    if not (norm > 1e-9):
        raise ValueError("hit_direction: the ball has no horizontal velocity in the hit window "
                         f"(velocity {v.tolist()} m/s); give hit_direction explicitly")
    return d / norm


@dataclasses.dataclass(eq=False)
class _Slot:
    index: int
    time: float
    sigma: float
    context: object
    setup: object
    settings: object
    candidates: object = None


def plan_thrown_ball(store, settings, state, prediction, diagnostics, clock) -> SwingPlan:
    """One plan from ``state`` to the ball of ``prediction`` (see the module docstring)."""
    from aerialswing import primitives as prim

    q, racket_joint = _joint_angles(store, state), racket_joint_index(store.model)
    geometry = store.geometry(q, racket_joint)
    reach = _ReachBound(store.model, geometry, racket_joint, state, settings)

    def reachable(times, balls) -> np.ndarray:
        return ((balls[:, 2] >= MIN_BALL_HEIGHT) & reach.may_reach(times, balls)
                & reach.within_travel(times, balls))

    window = hit_window(settings, state, prediction, geometry.head_radius, reachable,
                        earliest=settings.hit_time_step)
    if not len(window.times):
        return _no_window(store, settings, state, prediction, window.reason, clock, prim)
    direction = (settings.hit_direction if settings.hit_direction is not None
                 else thrown_direction(window.velocities))
    window = spread(window, _earliest_swing(store, settings, state, window, direction, clock,
                                            prim), settings.max_hit_slots)
    if not len(window.times):
        return _no_window(store, settings, state, prediction, window.reason, clock, prim)
    slots, refused = _slots(store, settings, state, window, direction, clock, prim)
    if not slots:
        status = max(refused, key=refused.get) if refused else "ball_window"
        context = _plan_context(store, _slot_settings(settings, 0, window.times[0], direction,
                                                      settings.sampling.candidates),
                                state, window.balls[0], clock, prim)[0]
        return _infeasible(context, state.yaw or 0.0, status, refused,
                           f"no hit slot of the window {window.times.round(3).tolist()} s can be "
                           f"planned: {refused}")
    return _select_over_slots(slots, settings, refused, window, prim, diagnostics)


class _ReachBound:
    """A necessary condition for a hit slot, exact for the certified limits: a CoG whose
    acceleration stays in the approach's box ``|a_k| <= A_k`` is, after ``T`` s, within
    ``A_k T^2 / 2`` of its drift ``p0 + v0 T`` on each axis; the sweet spot
    is within the racket's ``radius`` of the CoG; and the CoG stays in the arena. A ball beyond
    any of these at ``T`` cannot be hit then, so no slot is spent on it (the window's slots go
    where the ball passes through the room)."""

    def __init__(self, model, geometry, racket_joint, state, settings):
        joint = model.params["joints"][model.joint_names[racket_joint]]
        limits = settings.limits
        self.radius = float(geometry.reach((joint["position_min"], joint["position_max"]),
                                           limits.body_depth)[2])
        lo, hi = limits.acceleration_box()
        self.accel = np.maximum(-lo, hi)
        self.velocity_max = np.array([float(v) for v in limits.velocity_max])
        self.p0, self.v0 = np.asarray(state.position, float), np.asarray(state.velocity, float)
        arena = settings.arena
        self.box = None if arena is None else (np.asarray(arena.lower) + arena.margin - self.radius,
                                               np.asarray(arena.upper) - arena.margin + self.radius)

    def within_travel(self, times, balls) -> np.ndarray:
        """Per slot: ``reach.out_of_reach``'s test for a hit at its time (bool (K,)), all slots at
        once — every axis of the ball's offset from the start within the CoG's travel at the
        certified velocity box plus the racket's ``radius`` (the same arithmetic per slot)."""
        t = np.asarray(times, dtype=float)[:, None]
        offset = np.abs(np.asarray(balls, dtype=float) - self.p0)
        return np.all(offset <= self.velocity_max * t + self.radius, axis=1)

    def may_reach(self, times, balls) -> np.ndarray:
        """Per slot (``times`` (K,), ``balls`` (K, 3)): whether the bound admits it (bool (K,))."""
        t = np.asarray(times, dtype=float)[:, None]
        b = np.asarray(balls, dtype=float)
        ok = np.all(np.abs(b - (self.p0 + self.v0 * t)) <= 0.5 * self.accel * t * t + self.radius, axis=1)
        if self.box is not None:
            ok &= np.all((b >= self.box[0]) & (b <= self.box[1]), axis=1)
        return ok


def _earliest_swing(store, settings, state, window, direction, clock, prim) -> float:
    """The earliest hit time the racket can make from its start (the set-up's ``duration_min``:
    the backswing, a moving racket's brake, a turning body's settling), 0 when the set-up
    fails (the slots then report why)."""
    s0 = _slot_settings(settings, 0, float(window.times[-1]), direction, 1)
    ball = np.array(window.balls[-1], dtype=float)
    context, free_start = _plan_context(store, s0, state, ball, clock, prim)
    setup = _stored_setup(context, s0, free_start, prim, durations=settings.sampling.duration)
    return 0.0 if setup.failure is not None else float(setup.duration_min)


def _joint_angles(store, state):
    q = state.joint_angles
    return np.asarray(store.model.params["model"]["default_q"] if q is None else q, dtype=float)


def _slot_settings(settings, k: int, hit_time: float, direction, candidates: int):
    """The settings of slot ``k``: its candidates' share and seed (``seed·4096 + k``), the
    durations fixed to its hit time, the plan's direction. Copies of validated settings with
    validated values (a replan makes several: no re-validation)."""
    sampling = copy.copy(settings.sampling)
    sampling.candidates, sampling.seed = int(candidates), settings.sampling.seed * 4096 + k
    sampling.duration = (float(hit_time), float(hit_time))
    out = copy.copy(settings)
    out.hit_direction, out.max_time_to_hit, out.sampling = direction, None, sampling
    return out


def _slots(store, settings, state, window, direction, clock, prim):
    """Each slot's context, set-up and certified candidates; the reasons slots were dropped."""
    count = len(window.times)
    share = [settings.sampling.candidates // count + (k < settings.sampling.candidates % count)
             for k in range(count)]
    slots, refused, first = [], {}, None
    for k, (hit_time, ball, ball_velocity) in enumerate(zip(window.times.tolist(), window.balls,
                                                           window.velocities)):
        if share[k] == 0:
            continue
        s_k = _slot_settings(settings, k, hit_time, direction, share[k])
        ball = np.array(ball, dtype=float)
        if first is None or settings.arena is None:     # the default arena depends on the ball
            first = _plan_context(store, s_k, state, ball, clock, prim)
            context, free_start = first
        else:       # the same start, settings and arena: only the ball and the sampling differ
            context = _slot_context(first[0], ball, s_k.sampling)
        far = out_of_reach(lambda: store.geometry(context.q, context.racket_joint),
                           context.model, context.racket_joint, context.p0, ball, s_k.limits,
                           s_k.sampling)
        # one set-up for the whole window (``durations``): the slots share it
        setup = None if far else _stored_setup(context, s_k, free_start, prim,
                                               durations=settings.sampling.duration)
        reason = ("out_of_reach" if far else setup.failure[1] if setup.failure is not None
                  else "racket_timing" if setup.duration_min > hit_time else "")
        if reason:
            refused[reason] = refused.get(reason, 0) + share[k]
            continue
        context.details = dict(setup.details, racket_range=list(setup.details["racket_range"]),
                               thrust_box=list(setup.details["thrust_box"]),
                               racket_budget=dict(setup.details["racket_budget"]))
        _adopt(context, setup)
        context.ball_velocity = np.array(ball_velocity, dtype=float)   # the kick of a moving ball
        slot = _Slot(k, hit_time, float(window.sigmas[k]), context, setup, s_k)
        slot.candidates = _draw_and_certify(context, setup, setup.brake.rest_angle, prim, None)
        slots.append(slot)
    return slots, refused


def _slot_context(first, ball, sampling):
    """The first slot's context for another slot's ball and sampling: a shallow copy (what
    ``dataclasses.replace`` gives, without re-running ``__init__`` over its ~40 fields, ≈ 0.03 ms
    a slot). ``room_constants`` hold the ball's box: each slot builds its own."""
    context = copy.copy(first)
    context.ball, context.ball_tuple, context.sampling = ball, tuple(ball.tolist()), sampling
    context.details, context.room_constants = {}, None
    return context


def _select_over_slots(slots, settings, refused, window, prim, diagnostics) -> SwingPlan:
    """Rank every slot's candidates together, verify in that order; the first that flies."""
    import time

    mark = time.perf_counter()
    cost = np.concatenate([s.candidates.cost[s.candidates.index] for s in slots])
    speed = np.concatenate([s.candidates.speed for s in slots])
    owner = np.concatenate([np.full(len(s.candidates.index), j) for j, s in enumerate(slots)])
    local = np.concatenate([s.candidates.index for s in slots])
    sampling = settings.sampling
    best, _ = select_order(cost, speed, settings.hit_speed_target, settings.hit_speed_band,
                           sampling.verify_best, None, sampling.threads)
    rejections = dict(refused)
    for s in slots:
        for name, n in s.candidates.rejections.items():
            rejections[name] = rejections.get(name, 0) + n
    feasible = int(len(local))
    failed: dict = {}
    for position in best.tolist():
        slot = slots[int(owner[position])]
        plan = _verify_group(slot.context, slot.setup, slot.candidates, slot.settings,
                             slot.setup.brake.rest_angle, prim, "hit_speed",
                             [int(local[position])], failed, mark)
        if plan is not None:
            return _thrown_plan(plan, slot, window, rejections, feasible, sampling)
    whole_body = {}
    for reason in failed.values():
        whole_body[f"whole_body_{reason}"] = whole_body.get(f"whole_body_{reason}", 0) + 1
    rejections.update(whole_body)
    status = (max(whole_body, key=whole_body.get) if whole_body else
              max(rejections, key=rejections.get) if rejections else "no_candidates")
    slot = slots[0]
    return dataclasses.replace(
        _infeasible(slot.context, slot.setup.start_yaw, status, rejections,
                    f"none of {sampling.candidates} candidates over {len(slots)} hit slots is "
                    f"feasible: {rejections}", feasible_count=feasible),
        candidates=sampling.candidates, seed=sampling.seed)


def _thrown_plan(plan, slot, window, rejections, feasible, sampling) -> SwingPlan:
    details = dict(plan.details, hit_slot=slot.index, hit_slot_time=slot.time,
                   hit_window=window.times.tolist(), ball_sigma_at_hit=slot.sigma)
    return dataclasses.replace(plan, rejections=rejections, feasible_candidates=feasible,
                               candidates=sampling.candidates, seed=sampling.seed,
                               details=details)


def _no_window(store, settings, state, prediction, reason, clock, prim) -> SwingPlan:
    """The infeasible plan when no hit slot is usable (status ``ball_window``)."""
    t = min(max(state.time, prediction.times[0]), prediction.horizon)
    ball, velocity, _ = prediction.at(t)
    direction = settings.hit_direction
    if direction is None:
        direction = np.array([-velocity[0], -velocity[1], 0.0])
        if not np.linalg.norm(direction) > 1e-9:
            direction = np.array([1.0, 0.0, 0.0])
    s0 = _slot_settings(settings, 0, settings.sampling.duration[1], direction,
                        settings.sampling.candidates)
    context = _plan_context(store, s0, state, np.asarray(ball, dtype=float), clock, prim)[0]
    return _infeasible(context, state.yaw or 0.0, "ball_window",
                       {"ball_window": settings.sampling.candidates}, reason)
