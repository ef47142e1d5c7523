"""Replanning while the ball flies (issue 13 §3): observations in, a continuous reference out.

The robot's onboard loop, independent of the simulator (it sees time-stamped ball observations
and its own reference, as a real robot behind a motion-capture system would):

1. Every observation goes to the ball estimator (``perception.BallEstimator``), which rejects and
   counts bad ones (NaN, jumps, out-of-order stamps).
2. Every ``period`` (20 ms: 50 Hz) the estimator predicts the ball's path and its covariance
   over the next 2 s (``BallPrediction``) and the planner plans from the reference state at the
   moment the new plan will take effect, ``t + latency``: position, velocity and acceleration of
   the CoG, the yaw with its rate and acceleration, the racket's angle and rate
   (``PlannerState.from_plan``). So the switch is continuous.
3. The planning time counts, as a fixed budget: a plan computed from the estimate at ``t`` takes
   effect at ``t + latency`` (20 ms, one period), whatever the machine took; the measured times
   are reported (``replan_ms``) and must stay under the budget (``bench/replan.py`` and the
   sweep's p99). A fixed budget keeps a run's result independent of the machine's load.
4. A feasible plan replaces the one in effect at ``t + latency`` (``SwitchingReference``) only
   when the plan in effect no longer hits: the ball's newly predicted position at that plan's hit
   time is more than ``keep_tolerance`` from where it aims its sweet spot. A plan that still hits
   is kept. Switching to every fresh plan (a new hit time, yaw and racket timing every 20 ms) made
   the robot chase: each switch is continuous to the acceleration, but not in jerk, snap and the
   racket's acceleration, and a dozen of them in a row saturated rotors and crashed the robot in
   the first closed-loop throws. An infeasible plan is dropped and the current plan kept. Once the plan in effect is within
   ``commit_time`` of its hit, replanning stops: the swing is committed (the racket is already
   swinging, a new plan could only start from mid-swing). After the contact, or once the ball
   has passed, nothing is replanned: every plan ends in its own recovery to hover, inside the
   planner's arena, so a ball that can no longer be hit leaves the robot hovering.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from aerialswing.control.switching import SwitchingReference
from aerialswing.primitives._validate import check_ranges, integer, ranges_doc, real_in


@dataclass(frozen=True)
class ReplanSettings:
    """The replanning loop's timing and its keep rule (module docstring)."""

    period: float = 0.02          # s between replans (50 Hz)
    latency: float = 0.02         # s from the estimate to the plan taking effect (the budget)
    horizon: float = 2.0          # s of predicted ball path
    commit_time: float = 0.15     # s before the planned hit after which the swing is committed
    keep_tolerance: float = 0.03  # m: a plan whose predicted miss is within this is kept
    seed: int = 0                 # the candidates' seed of the first plan (then seed + replan index)

    def __post_init__(self):
        for name in ("period", "latency", "horizon", "commit_time", "keep_tolerance"):
            strict = name in ("period", "horizon")
            real_in(name, getattr(self, name), "{name}: must be a finite number of seconds"
                    f"{' > 0' if strict else ' >= 0'}, got {{value}}", low=0.0, low_open=strict)
        check_ranges(self, REPLAN_RANGES)
        integer("seed", self.seed, minimum=0)


#: ReplanSettings' plausible ranges (field: low, high, unit, reason)
REPLAN_RANGES = {
    "period": (0.0, 1.0, "s", "a thrown ball flies about 2 s; default 20 ms"),
    "latency": (0.0, 1.0, "s", "the planning budget; default 20 ms"),
    "horizon": (0.0, 60.0, "s", "the ball estimator's horizon_s bound"),
    "commit_time": (0.0, 60.0, "s", "default 0.15 s"),
    "keep_tolerance": (0.0, 10.0, "m", "default 0.03 m"),
}
ReplanSettings.__doc__ += ranges_doc(REPLAN_RANGES)


@dataclass
class ReplanRecord:
    """What the loop did (plain data for the metrics)."""
    times_ms: list = field(default_factory=list)      # wall-clock planning time of every replan
    predict_ms: list = field(default_factory=list)    # wall-clock time of each 2-s ball prediction
    taken: list = field(default_factory=list)          # (effect time s, plan, prediction) per switch
    infeasible: dict = field(default_factory=dict)     # status -> count of dropped plans
    kept: int = 0                                      # feasible plans not taken: the one in effect still hits
    first_plan_time: float | None = None               # s, absolute: the first plan's effect


class Replanner:
    """The replanning loop of module docstring. ``planner`` is a ``planning.Planner``;
    ``estimator`` a ``perception.BallEstimator``; ``reference`` the ``SwitchingReference`` the
    controller follows (its first segment the hover the robot starts in); ``hover_state`` the
    ``PlannerState`` of that hover (the start of the first plan)."""

    def __init__(self, planner, estimator, reference: SwitchingReference, hover_state,
                 settings: ReplanSettings | None = None):
        self.planner = planner
        self.estimator = estimator
        self.reference = reference
        self.hover_state = hover_state
        self.settings = settings or ReplanSettings()
        self.record = ReplanRecord()
        self._next = -math.inf
        self.stopped = False

    def observe(self, observations) -> None:
        for obs in observations:
            self.estimator.add(obs)

    def stop(self) -> None:
        """No more replanning (the ball was touched)."""
        self.stopped = True

    def tick(self, t: float) -> None:
        """Called every control tick at time ``t`` (s); replans every ``period``."""
        cfg = self.settings
        if self.stopped or t < self._next - 1e-9 or not self.estimator.initialized:
            return
        self._next = t + cfg.period
        at = t + cfg.latency
        state = self._state_at(at)
        if state is None:
            return
        clock = _time.perf_counter()
        prediction = self.estimator.predict(cfg.horizon)
        self.record.predict_ms.append((_time.perf_counter() - clock) * 1e3)
        if prediction.horizon <= at:
            return
        if self._ball_gone(prediction):
            self.stop()
            return
        clock = _time.perf_counter()
        plan = self.planner.plan(state, prediction, seed=cfg.seed + len(self.record.times_ms))
        self.record.times_ms.append((_time.perf_counter() - clock) * 1e3)
        if not plan.feasible:
            self.record.infeasible[plan.status] = self.record.infeasible.get(plan.status, 0) + 1
            return
        if self._still_hits(at, prediction):
            self.record.kept += 1
            return
        self.reference.switch(plan, at)
        self.record.taken.append((at, plan, prediction))
        if self.record.first_plan_time is None:
            self.record.first_plan_time = at

    def _ball_gone(self, prediction) -> bool:
        """The ball is falling below the lowest hit height (the planner's ``MIN_BALL_HEIGHT``):
        it can no longer be hit, and every later observation is of a ball on the floor."""
        from aerialswing.planning.problem import MIN_BALL_HEIGHT

        return bool(prediction.positions[0, 2] < MIN_BALL_HEIGHT and prediction.velocities[0, 2] < 0.0)

    def _still_hits(self, at: float, prediction) -> bool:
        """Whether the plan in effect at ``at`` aims within ``keep_tolerance`` of the ball's
        position that ``prediction`` gives for that plan's hit time."""
        seg = self.reference.peek(at)
        plan = seg.plan
        if not getattr(plan, "feasible", False) or not hasattr(plan, "hit_time"):
            return False
        t_hit = seg.start + plan.hit_time
        if not prediction.times[0] <= t_hit <= prediction.horizon:
            return False
        miss = np.asarray(prediction.at(t_hit)[0], dtype=float) - np.asarray(plan.ball_position, dtype=float)
        return float(np.linalg.norm(miss)) <= self.settings.keep_tolerance

    def _state_at(self, at: float):
        """The reference state at ``at`` (a new plan's start), or None when the swing in effect is
        committed or over."""
        from aerialswing.planning import PlannerState

        seg = self.reference.peek(at)
        plan = seg.plan
        if not getattr(plan, "feasible", False) or not hasattr(plan, "hit_time"):
            return replace(self.hover_state, time=at)
        local = at - seg.start
        if local > plan.hit_time - self.settings.commit_time:
            return None
        return PlannerState.from_plan(plan, local, seg.start)


def hover_state(model, position, yaw: float = 0.0, joint_angles=None):
    """The ``PlannerState`` of a robot hovering still at ``position`` with ``yaw``."""
    from aerialswing.planning import PlannerState

    q = model.default_q if joint_angles is None else np.asarray(joint_angles, dtype=float)
    return PlannerState(position=np.asarray(position, dtype=float), yaw=float(yaw), joint_angles=q)
