"""The selection's room test (``selection._stops_inside``, the C++ kernel ``stops_inside``):
whether a certified candidate can stop inside the compact swing's room after the hit. Checked
against the primitive core itself: for each candidate, the free-end recovery from its hit state
is solved by ``primitives.solve`` (pf free, at rest at the end) over the test's duration, and
its end point — at the start height — is tested against the room by hand."""

import math

import numpy as np
import pytest

from aerialswing import primitives as prim
from aerialswing.planning import SamplingSettings, plan_swing
from aerialswing.planning import selection
from aerialswing.planning.problem import ARENA_HORIZONTAL_ROOM, PlannerLimits
from aerialswing.planning.yaw import KICK_BRAKE_AUTHORITY


@pytest.fixture(scope="module")
def planned(robot_model):
    seen = {}
    original = selection._room_to_stop

    def spy(context, batch, index, speed, rejections):
        seen.setdefault("args", (context, batch, np.array(index), np.array(speed)))
        return original(context, batch, index, speed, rejections)

    selection._room_to_stop = spy
    try:
        plan = plan_swing(robot_model, (0.0, 0.0, 1.5), (1.8, 0.6, 1.6),
                          sampling=SamplingSettings(candidates=3000, seed=5, threads=1))
    finally:
        selection._room_to_stop = original
    return plan, seen["args"]


def _by_hand(context, batch, i, speed):
    limits = PlannerLimits()
    T = float(batch.duration[i])
    s = batch[int(i)].sample(T)
    p, v, a = (np.asarray(x, float).reshape(3) for x in (s.position, s.velocity, s.acceleration))
    lo_a, hi_a = limits.acceleration_box()
    D = selection.STOP_SLOWDOWN * max(1.5 * abs(v[k]) / min(-lo_a[k], hi_a[k]) for k in range(3))
    kick = context.kick_per_speed * max(speed, 0.0)
    brake = max(selection.YAW_SETTLE_MIN, 1.5 * kick * context.yaw_inertia
                / (KICK_BRAKE_AUTHORITY * context.yaw_authority))
    D = max(D, selection.RECOVERY_DURATIONS[0], brake)
    nan = math.nan
    stop = prim.solve(p, v, a, D, pf=(nan, nan, nan), vf=(0, 0, 0), af=(0, 0, 0))
    end = np.asarray(stop.sample(D).position, float).reshape(3)
    end[2] = context.p0[2]
    box_lo = np.minimum(context.p0, context.ball)
    box_hi = np.maximum(context.p0, context.ball)
    out = np.linalg.norm(end - np.clip(end, box_lo, box_hi))
    arena = context.arena
    lo, hi = np.asarray(arena.lower) + arena.margin, np.asarray(arena.upper) - arena.margin
    wall = np.minimum(selection.RECOVERY_WALL_ROOM, 0.25 * (hi - lo))
    inside = bool(np.all(end >= lo + wall) and np.all(end <= hi - wall))
    return inside and out <= ARENA_HORIZONTAL_ROOM - selection.EXCURSION_MARGIN, end


def test_room_test_agrees_with_the_core_solving_the_stop(planned):
    plan, (context, batch, index, speed) = planned
    assert plan.status == "ok" and context.arena_default
    got = selection._stops_inside(context, batch, index, speed)
    assert got.any() and not got.all()          # both outcomes occur in a real plan
    rng = np.random.default_rng(0)
    for j in rng.choice(len(index), 150, replace=False):
        want, end = _by_hand(context, batch, index[j], float(speed[j]))
        assert got[j] == want, (index[j], end)


def test_the_kernel_refuses_a_room_that_is_not_finite(planned):
    from aerialswing import _core

    _, (context, batch, index, speed) = planned
    constants = list(selection._room_constants(context))
    constants[13] = (math.nan, 0.0, 0.0)            # hi: the arena's far walls
    out = np.empty(5, dtype=bool)
    duration, alpha, beta, gamma = context.candidate_arrays
    with pytest.raises(ValueError, match="hi"):
        _core.stops_inside(*constants, np.ascontiguousarray(index[:5]), duration, alpha, beta,
                           gamma, np.ascontiguousarray(speed[:5]), out)


def test_the_kernel_on_threads_gives_the_one_thread_answer(planned):
    """The index repeated past two of ``parallel_for``'s 2,048-item chunks: every thread count
    gives the same booleans as one thread, item by item (each item is computed on its own)."""
    from aerialswing import _core

    _, (context, batch, index, speed) = planned
    reps = -(-3 * 2048 // len(index))
    many = np.ascontiguousarray(np.tile(index, reps))
    fast = np.ascontiguousarray(np.tile(speed, reps))
    constants = selection._room_constants(context)
    answers = []
    for threads in (1, 2, 3, 0):
        out = np.empty(len(many), dtype=bool)
        _core.stops_inside(*constants, many, *context.candidate_arrays, fast, out, threads)
        answers.append(out)
    assert answers[0].any() and not answers[0].all()
    for other in answers[1:]:
        assert np.array_equal(other, answers[0])
