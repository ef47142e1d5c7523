"""The phases of a swing, as time intervals, for the video's overlay and the replay's display.

From the plan's racket trajectory (its segment names, see ``planning.swing_joint``) and the hit:

* ``approach + backswing``: from the start to the end of the racket's backswing (the CoG
  approaches the ball meanwhile);
* ``approach``: the racket holds its backswing angle while the CoG goes on approaching;
* ``swing``: the racket accelerates toward the ball;
* ``hit``: a short window around the contact (:data:`HIT_WINDOW`) so that it can be read;
* ``recovery``: the planned recovery to hover, up to the plan's end;
* ``hover``: after it.

The hit is the contact time of the simulation when the racket touched the ball, else the plan's.
A thrown ball's run switches plans: :func:`flown_phases` puts each plan's phases on the
simulation clock, after ``hover`` and ``hover, the ball in flight``.
"""

from __future__ import annotations

from typing import NamedTuple

HIT_WINDOW = (0.04, 0.08)   # s before and after the hit labelled "hit" (readable at 4x slow motion)


class Phase(NamedTuple):
    name: str
    start: float
    end: float


def swing_phases(plan, hit_time: float | None = None) -> list[Phase]:
    """The phases of ``plan`` (a ``SwingPlan``) in time order; ``hit_time`` overrides the plan's."""
    hit = float(plan.hit_time if hit_time is None else hit_time)
    end = max(float(plan.duration), hit)
    if not plan.feasible:
        return [Phase("hover", 0.0, float("inf"))]
    segments = list(plan.racket.segments)
    back_end = max((s.end for s in segments if s.name == "backswing"), default=0.0)
    swing_start = min((s.start for s in segments if s.name.startswith("swing")), default=hit)
    hit_start, hit_end = max(0.0, hit - HIT_WINDOW[0]), hit + HIT_WINDOW[1]
    swing_start = min(swing_start, hit_start)
    back_end = min(back_end, swing_start)
    phases = [Phase("approach + backswing", 0.0, back_end), Phase("approach", back_end, swing_start),
              Phase("swing", swing_start, hit_start), Phase("hit", hit_start, hit_end),
              Phase("recovery", hit_end, max(end, hit_end)), Phase("hover", max(end, hit_end), float("inf"))]
    return [p for p in phases if p.end > p.start]


def phase_at(phases: list[Phase], t: float) -> str:
    """The name of the phase holding time ``t`` (the first, before the start)."""
    for p in phases:
        if p.start <= t < p.end:
            return p.name
    return phases[0].name if t < phases[0].start else phases[-1].name


def flown_phases(launch: float, taken, hit_time: float | None = None) -> list[Phase]:
    """The phases of a thrown ball's run on the simulation clock: ``hover`` to the ``launch``,
    ``hover, the ball in flight`` to the first plan, then each plan's own phases (shifted to the
    time it took effect) until the next took over. ``taken``: (effect time, plan) in time order;
    ``hit_time``: the contact (simulation clock), else each plan's own. A switch inside a phase
    does not split it."""
    if not taken:
        return [p for p in (Phase("hover", 0.0, launch), Phase("hover, the ball in flight", launch, float("inf")))
                if p.end > p.start]
    first = taken[0][0]
    out = [Phase("hover", 0.0, min(launch, first)), Phase("hover, the ball in flight", launch, first)]
    out = [p for p in out if p.end > p.start]
    ends = [switch for switch, _ in taken[1:]] + [float("inf")]
    for (at, plan), end in zip(taken, ends):
        for name, start, stop in swing_phases(plan, None if hit_time is None else hit_time - at):
            start, stop = start + at, min(stop + at, end)
            if stop <= start:
                continue
            if out and out[-1].name == name and out[-1].end == start:
                out[-1] = Phase(name, out[-1].start, stop)
            else:
                out.append(Phase(name, start, stop))
    return out
