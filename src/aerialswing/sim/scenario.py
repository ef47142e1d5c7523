"""The main job end to end: plan a swing, fly it in MuJoCo, hit the ball, recover, measure.

:func:`simulate_swing` is what ``aerialswing simulate`` / ``sweep`` / ``demo`` call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerialswing.sizes import MAX_SWEEP as MAX_SAMPLES   # what a sweep flies at most
from aerialswing.errors import NoFeasiblePlan
from aerialswing.sim.build import BALL_RADIUS, SimConfig, build
from aerialswing.sim.runner import RunConfig, SimResult, Simulation

DEFAULT_START = (0.0, 0.0, 1.5)
DEFAULT_BALL = (1.8, 0.6, 1.6)
# the working envelope of issue 5 (sweep): horizontal distance from the start, height
ENVELOPE_DISTANCE = (1.0, 3.0)
ENVELOPE_HEIGHT = (0.8, 2.5)


class ScenarioError(ValueError):
    """Bad scenario input (ball in the floor, NaN): the CLI prints it and exits 2."""


class NoFeasibleSwing(ScenarioError, NoFeasiblePlan):
    """Valid input, but the planner found no feasible swing (or the ball is out of reach): the
    CLI prints it and exits 3."""


@dataclass
class SwingRun:
    plan: object
    result: SimResult | None
    sim: object
    metrics: dict


def validate_ball(ball_position, start_position=DEFAULT_START) -> np.ndarray:
    """The ball as a finite (3,) array above the floor (``planning.problem.ball_above_floor``)."""
    from aerialswing.planning.problem import ball_above_floor

    try:
        return ball_above_floor("ball_position", ball_position, BALL_RADIUS)
    except ValueError as error:
        raise ScenarioError(str(error)) from None


def simulate_swing(ball_position, *, seed: int = 0, start_position=DEFAULT_START, robot_model=None,
                   candidates: int | None = None, run_config: RunConfig | None = None,
                   frame_rate: float = 0.0, progress=None, plan=None, arena=None) -> SwingRun:
    """Plan (unless ``plan`` is given; ``arena``: the planner's, default around start and ball) and
    simulate one swing. Raises :class:`ScenarioError` (a ValueError naming the argument) for bad
    input, :class:`NoFeasibleSwing` when no feasible swing exists (the message names what blocked
    it). A given ``plan`` must be valid (``plan_schema.validate``) and made for this ball, start
    and robot (``check_plan_fits``)."""
    from aerialswing.planning import plan_swing
    from aerialswing.robot import load_hydrus

    from aerialswing.planning.plan_schema import check_plan_fits
    from aerialswing.planning.problem import robot_model as model_arg
    from aerialswing.planning.problem import vector3
    from aerialswing.primitives._validate import integer

    ball = validate_ball(ball_position, start_position)
    start = vector3("start_position", start_position)
    seed = integer("seed", seed, minimum=0)
    model = model_arg("robot_model", robot_model) if robot_model is not None else load_hydrus()
    if plan is not None:
        check_plan_fits(plan, model=model, start_position=start, ball_position=ball)
    else:
        kwargs = {"seed": seed, "start_yaw": None, "arena": arena}
        if candidates is not None:
            kwargs["candidates"] = candidates
        plan = plan_swing(model, start, ball, **kwargs)
    if plan.status != "ok":
        raise NoFeasibleSwing(f"no feasible swing to the ball at {tuple(round(float(x), 4) for x in ball)}: {plan.status}"
                            + (f" ({plan.message})" if getattr(plan, "message", "") else ""))
    q0 = np.asarray(plan.sample(0.0).q, dtype=float)
    sim = build(model, SimConfig(ball_position=tuple(ball), start_cog_position=tuple(start),
                                 start_yaw=float(plan.yaw), start_q=tuple(q0)))
    cfg = run_config or RunConfig(seed=seed)
    if frame_rate:
        cfg.frame_rate = frame_rate
    final = plan.sample(plan.duration + 10.0)
    simulation = Simulation(sim, model, plan, config=cfg, ball_direction=plan.hit_direction,
                            recovery_point=np.asarray(final.cog_position), hit_time=plan.hit_time)
    result = simulation.run(progress=progress)
    metrics = dict(result.metrics)
    metrics["planning_ms"] = float(plan.planning_time * 1000.0)
    metrics["planned_hit_time_s"] = float(plan.hit_time)
    metrics["planned_racket_speed_mps"] = float(np.linalg.norm(plan.sweet_spot_at_hit[1]))
    metrics["ball_position"] = [float(x) for x in ball]
    metrics["seed"] = int(seed)
    result.metrics = metrics
    return SwingRun(plan, result, sim, metrics)


def sample_envelope(n: int, seed: int, start_position=DEFAULT_START) -> np.ndarray:
    """``n`` ball positions drawn uniformly from the working envelope: horizontal distance
    1.0-3.0 m from the start (uniform in distance), any bearing, height 0.8-2.5 m."""
    from aerialswing.planning.problem import vector3
    from aerialswing.primitives._validate import integer

    n = integer("n", n, minimum=0, maximum=MAX_SAMPLES)   # 10⁹ balls asked for 24 GB
    seed = integer("seed", seed, minimum=0)
    s = vector3("start_position", start_position)
    rng = np.random.default_rng(seed)
    r = rng.uniform(*ENVELOPE_DISTANCE, n)
    bearing = rng.uniform(-math.pi, math.pi, n)
    z = rng.uniform(*ENVELOPE_HEIGHT, n)
    return np.column_stack([s[0] + r * np.cos(bearing), s[1] + r * np.sin(bearing), z])


def aggregate(rows: list[dict]) -> dict:
    """Rates and medians of a sweep's rows (results only: no wall-clock figures, so the same rows
    give the same aggregate on any machine)."""
    n = len(rows)
    speeds = [r["racket_speed_mps"] for r in rows if r.get("hit") and r.get("racket_speed_mps") is not None]
    out = {
        "n": n,
        "planned": sum(1 for r in rows if r.get("status") == "ok"),
        "hit_rate": sum(1 for r in rows if r.get("hit")) / n if n else float("nan"),
        "crash_rate": sum(1 for r in rows if r.get("crashed")) / n if n else float("nan"),
        "recovery_rate": sum(1 for r in rows if r.get("recovered")) / n if n else float("nan"),
        "abort_rate": sum(1 for r in rows if r.get("aborted")) / n if n else float("nan"),
        "racket_speed_median_mps": float(np.median(speeds)) if speeds else None,
        "racket_speed_min_mps": float(np.min(speeds)) if speeds else None,
        "ball_speed_median_mps": float(np.median([r["ball_speed_mps"] for r in rows if r.get("hit") and r.get("ball_speed_mps")])) if speeds else None,
    }
    # the compact swing's figures (issue 12): median and extreme over the runs that report them
    for key, worst in (("time_to_hit_s", max), ("excursion_m", max), ("racket_joint_speed_radps", min),
                       ("max_yaw_excursion_deg", max), ("final_yaw_error_deg", max),
                       ("ball_launch_direction_error_deg", max), ("recovery_time_s", max)):
        values = [r[key] for r in rows if r.get(key) is not None]
        out[f"{key}_median"] = float(np.median(values)) if values else None
        out[f"{key}_{worst.__name__}"] = float(worst(values)) if values else None
    return out
