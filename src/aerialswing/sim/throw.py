"""A thrown ball in the closed loop (issue 13): the ball flies in MuJoCo's air, a motion-capture
tracker sees it, the robot's estimator predicts it, the robot replans at 50 Hz and swings.

``simulate_throw(launch_position, launch_velocity, ...)`` flies one throw and returns a
:class:`ThrowRun` with ``metrics``, ``log`` and ``contact`` as ``simulate_swing``'s run has. The
robot starts hovering at ``start_position`` (yaw 0, the square shape) and knows nothing before
the launch: the tracker is fed from the launch on. Each control tick the simulator hands the
true ball position to the tracker and the delivered observations to the robot's
``control.Replanner``, which owns the estimator, the planner and the reference; the simulator
never tells the robot anything else about the ball.

Metrics besides the fixed ball's (docs/simulation.md §10): ``replans``, ``replan_ms_p50``,
``replan_ms_p99``, ``first_plan_s`` (launch to the first plan in effect),
``prediction_error_at_hit_m`` (the final plan's prediction at the contact, or at its planned hit
without one, against the true ball), ``observations_rejected``, ``time_to_hit_s`` (launch to
contact), ``excursion_m`` (the CoG's largest distance outside the box of the start and the hit
point), ``racket_speed_mps``, ``ball_launch_direction_error_deg`` (against the final plan's
``hit_direction``: back towards the launcher, level, by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from aerialswing.control import HoverReference
from aerialswing.control.replanner import Replanner, ReplanSettings, hover_state
from aerialswing.control.switching import SwitchingReference
from aerialswing.sim.build import build
from aerialswing.sim.runner import MAX_RUN_DURATION_S, RunConfig, SimResult, Simulation

DEFAULT_START = (0.0, 0.0, 1.5)
AFTER_PASS = 4.0      # s simulated after the ball's aimed passing time (hit, recovery, hover)


@dataclass(frozen=True)
class ThrowSettings:
    """The robot's side of a throw: its tracker, ball filter, replanning loop and planner
    (``None``: their defaults; the planner's arena: the start's box grown by ``ARENA_REACH``)."""
    tracker: object = None            # perception.TrackerConfig
    ball_filter: object = None        # perception.BallFilterConfig
    replan: ReplanSettings = field(default_factory=ReplanSettings)
    planner: object = None            # planning.PlannerSettings
    candidates: int = 2000            # 1 .. MAX_CANDIDATES (aerialswing.sizes), when planner is None

    def __post_init__(self):
        """Each part of its own type (or None), so that a wrong one is named here and not where
        it is first used; ``candidates`` an integer in [1, MAX_CANDIDATES]."""
        from aerialswing.perception import BallFilterConfig, TrackerConfig
        from aerialswing.planning import PlannerSettings
        from aerialswing.primitives._validate import integer, show
        from aerialswing.sizes import MAX_CANDIDATES

        for name, kind in (("tracker", TrackerConfig), ("ball_filter", BallFilterConfig),
                           ("replan", ReplanSettings), ("planner", PlannerSettings)):
            value = getattr(self, name)
            if not (isinstance(value, kind) or (value is None and name != "replan")):
                raise ValueError(f"{name}: must be a {kind.__name__}{'' if name == 'replan' else ' or None'}, "
                                 f"got {show(value)}")
        integer("candidates", self.candidates, minimum=1, maximum=MAX_CANDIDATES)


#: the default arena for throws: the start grown by the envelope's 2.5 m reach plus the fixed
#: ball's 1.5 m margin, horizontally; from the floor clearance to 1 m above the highest target
ARENA_REACH = 4.0
ARENA_TOP = 3.2
#: the planner's yaw excursion for throws: the body may turn as far as the swing needs (the fixed
#: ball's ±60° default lets the robot choose its start yaw, facing the ball; a robot hovering at
#: yaw 0 when a ball comes from any bearing must turn towards the launcher during the approach:
#: with ±60°, 0 of 50 envelope throws had a feasible plan even from a perfect prediction 0.1 s
#: after the launch; with ±180°, 5 of 50 — docs/perception.md §closed loop)
THROW_YAW_EXCURSION = math.pi


@dataclass
class ThrowRun:
    throw: object
    result: SimResult
    metrics: dict
    record: object                      # control.ReplanRecord
    sim: object
    reference: object = None            # control.SwitchingReference: the plans in effect, as flown

    @property
    def log(self) -> dict:
        return self.result.log

    @property
    def contact(self):
        return self.result.contact

    @property
    def plan(self):
        """The last plan the robot switched to (None: it never planned)."""
        return self.record.taken[-1][1] if self.record.taken else None


def default_arena(start):
    from aerialswing.planning import Arena

    s = np.asarray(start, dtype=float)
    return Arena((s[0] - ARENA_REACH, s[1] - ARENA_REACH, 0.0), (s[0] + ARENA_REACH, s[1] + ARENA_REACH, ARENA_TOP))


def default_planner_settings(start, candidates: int = 2000):
    """The planner's settings for throws: the throws' arena about ``start``, ``candidates``
    candidates per replan, the yaw excursion ``THROW_YAW_EXCURSION``."""
    from aerialswing.planning import PlannerSettings, SamplingSettings

    return PlannerSettings(arena=default_arena(start), sampling=SamplingSettings(candidates=candidates),
                           max_yaw_excursion=THROW_YAW_EXCURSION)


def _planner(model, settings: ThrowSettings, start):
    from aerialswing.planning import Planner

    return Planner(model, settings.planner or default_planner_settings(start, settings.candidates))


def _robot_side(model, settings: ThrowSettings, start, dt: float, seed: int):
    from aerialswing.perception import BallEstimator, MocapBallTracker

    hover = HoverReference(model, start, 0.0, model.default_q)
    reference = SwitchingReference(hover, dt=dt)
    replan = replace(settings.replan, seed=seed)
    replanner = Replanner(_planner(model, settings, start), BallEstimator(settings.ball_filter), reference,
                          hover_state(model, start), replan)
    return reference, replanner, MocapBallTracker(settings.tracker, seed=seed)


#: a launch's bounds: above the floor, no faster than the estimator's speed gate, clear of the robot
MIN_LAUNCH_HEIGHT = 0.05
MAX_LAUNCH_SPEED = 60.0
MIN_LAUNCH_DISTANCE = 1.0


def check_launch(launch_position, launch_velocity, start=DEFAULT_START) -> tuple[np.ndarray, np.ndarray]:
    """The launch as two (3,) arrays, or a ValueError naming ``launch_position`` or
    ``launch_velocity`` and the value (not finite, below the floor, faster than 60 m/s, within
    1 m of the robot's ``start``)."""
    from aerialswing.planning.problem import vector3

    position = vector3("launch_position", launch_position)
    velocity = vector3("launch_velocity", launch_velocity)
    if position[2] < MIN_LAUNCH_HEIGHT:
        raise ValueError(f"launch_position: the launch height z = {position[2]} m is below the floor "
                         f"(z >= {MIN_LAUNCH_HEIGHT} m)")
    speed = float(np.linalg.norm(velocity))
    if speed > MAX_LAUNCH_SPEED:
        raise ValueError(f"launch_velocity: the launch speed {speed:.1f} m/s exceeds {MAX_LAUNCH_SPEED:g} m/s")
    if np.linalg.norm(position - np.asarray(start, dtype=float)) < MIN_LAUNCH_DISTANCE:
        raise ValueError(f"launch_position: {tuple(position.tolist())} is within {MIN_LAUNCH_DISTANCE:g} m "
                         f"of the robot at {tuple(float(x) for x in start)}")
    return position, velocity


def simulate_throw(launch_position, launch_velocity, *, seed: int = 0, drag_coefficient: float = 0.55,
                   launch_time: float | None = None, start_position=DEFAULT_START, robot_model=None,
                   settings: ThrowSettings | None = None, run_config: RunConfig | None = None,
                   frame_rate: float = 0.0, progress=None, aim_time: float | None = None) -> ThrowRun:
    """Fly one throw (module docstring). ``drag_coefficient``: the air's true C_d (the robot's
    filter learns it from its prior); ``aim_time``: the throw's flight time to its aimed point
    (only sets how long to simulate; default 1.8 s, the envelope's longest)."""
    from aerialswing.planning.problem import vector3
    from aerialswing.primitives._validate import integer, real_number
    from aerialswing.robot import load_hydrus
    from aerialswing.sim.ball import check_drag_coefficient
    from aerialswing.sim.throws import LAUNCH_TIME, MAX_FLIGHT_TIME, Throw, throw_config

    seed = integer("seed", seed, minimum=0)
    settings = settings or ThrowSettings()
    model = robot_model if robot_model is not None else load_hydrus()
    start = vector3("start_position", start_position)
    position, velocity = check_launch(launch_position, launch_velocity, start)
    flight = 1.8 if aim_time is None else real_number("aim_time", aim_time, minimum=0.0, strict_minimum=True)
    if flight > MAX_FLIGHT_TIME:
        raise ValueError(f"aim_time: must be at most {MAX_FLIGHT_TIME:g} s, got {flight!r}")
    launch_at = LAUNCH_TIME if launch_time is None else real_number("launch_time", launch_time, minimum=0.0)
    if launch_at + flight + AFTER_PASS > MAX_RUN_DURATION_S:   # the run's length, checked by name
        raise ValueError(f"launch_time: the run (launch_time + aim_time + {AFTER_PASS:g} s) must be "
                         f"at most {MAX_RUN_DURATION_S:g} s, got launch_time = {launch_at!r}")
    throw = Throw(position, velocity, np.full(3, np.nan), flight, check_drag_coefficient(drag_coefficient),
                  launch_at)
    sim = build(model, throw_config(throw, start_cog_position=tuple(start), start_yaw=0.0,
                                    start_q=tuple(model.default_q)))
    # the caller's RunConfig is left as it was: this run's copy simulates the throw's time and lets
    # the SwitchingReference tabulate each plan itself
    cfg = replace(run_config or RunConfig(seed=seed), duration=throw.launch_time + flight + AFTER_PASS,
                  tabulate_reference=False)
    if frame_rate:
        cfg.frame_rate = frame_rate
    reference, replanner, tracker = _robot_side(model, settings, start, 1.0 / cfg.control_rate_hz, seed)
    # until a plan is taken the robot hovers where it started: that is its recovery point
    simulation = Simulation(sim, model, reference, config=cfg, throw=throw, recovery_point=start.copy())
    simulation.tick_hook = _loop(simulation, replanner, tracker, throw)
    result = simulation.run(progress=progress)
    metrics = throw_metrics(result, replanner, throw, start)
    return ThrowRun(throw, result, metrics, replanner.record, sim, reference)


def _loop(simulation: Simulation, replanner: Replanner, tracker, throw):
    """The per-tick hook: the true ball to the tracker (from the launch on), its observations to
    the robot; the simulator's metrics follow the plan in effect (recovery point, direction)."""
    d, ball_body = simulation.d, simulation.sim.ball_body
    taken = replanner.record.taken

    def tick(t: float, touched: bool) -> None:
        # the ball touched, or the supervisor aborted to its safe hover: nothing more to plan
        if (touched or simulation.supervisor.aborted) and not replanner.stopped:
            replanner.stop()
        if replanner.stopped:
            return      # the ball was touched or has fallen: nothing left to see or plan
        if t >= throw.launch_time - 1e-9:
            replanner.observe(tracker.update(t, d.xpos[ball_body]))
        n = len(taken)
        replanner.tick(t)
        if len(taken) > n:
            at, plan, _ = taken[-1]
            simulation.ball_direction = np.asarray(plan.hit_direction, dtype=float) / np.linalg.norm(plan.hit_direction)
            simulation.recovery_point = np.asarray(plan.sample(plan.duration + 10.0).cog_position)
            simulation.hit_time = at + plan.hit_time
    return tick


def _percentile(values, q):
    return float(np.percentile(values, q)) if len(values) else None


def throw_metrics(result: SimResult, replanner: Replanner, throw, start) -> dict:
    """The run's metrics (``compute_metrics``') with the thrown ball's (module docstring)."""
    m = dict(result.metrics)
    rec = replanner.record
    log = result.log
    m["replans"] = len(rec.times_ms)
    m["plan_switches"] = len(rec.taken)
    m["replan_ms_p50"] = _percentile(rec.times_ms, 50)
    m["replan_ms_p99"] = _percentile(rec.times_ms, 99)
    m["predict_ms_p50"] = _percentile(rec.predict_ms, 50)    # the estimator's 2-s prediction, apart
    m["first_plan_s"] = None if rec.first_plan_time is None else float(rec.first_plan_time - throw.launch_time)
    m["plans_kept"] = int(rec.kept)
    m["observations_rejected"] = int(replanner.estimator.rejections.total)
    m["infeasible_replans"] = dict(rec.infeasible)
    contact = result.contact
    m["time_to_hit_s"] = None if contact is None else float(contact.time - throw.launch_time)
    m["drag_coefficient_true"] = float(throw.drag_coefficient)
    m["prediction_error_at_hit_m"] = None
    m["excursion_m"] = None
    if rec.taken:
        at, plan, prediction = rec.taken[-1]
        t_hit = contact.time if contact is not None else at + plan.hit_time
        t = np.asarray(log["time"], dtype=float)
        ball = np.asarray(log["ball"], dtype=float)
        if prediction.times[0] <= t_hit <= prediction.horizon and len(t) > 1:
            truth = np.array([np.interp(t_hit, t, ball[:, k]) for k in range(3)])
            m["prediction_error_at_hit_m"] = float(np.linalg.norm(prediction.at(t_hit)[0] - truth))
        hit_point = contact.position if contact is not None else np.asarray(plan.ball_position, dtype=float)
        lo, hi = np.minimum(start, hit_point), np.maximum(start, hit_point)
        cog = np.asarray(log["cog"], dtype=float)
        outside = np.maximum(np.maximum(lo - cog, cog - hi), 0.0)
        m["excursion_m"] = float(np.linalg.norm(outside, axis=1).max())
        m["final_yaw_error_deg"] = _final_yaw_error(log, plan)
    return m


def _final_yaw_error(log, plan) -> float:
    final = getattr(plan, "final_yaw", math.nan)
    final = plan.yaw if not math.isfinite(final) else final
    yaw = float(np.asarray(log["rpy"], dtype=float)[-1, 2])
    return float(np.degrees(abs((yaw - final + math.pi) % (2 * math.pi) - math.pi)))
