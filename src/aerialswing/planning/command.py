"""``aerialswing plan``: plan one swing, write ``plan.json`` and ``plan.png``, print a summary."""

from __future__ import annotations

import json
import math

import numpy as np

from aerialswing.cli_support import EXIT_INFEASIBLE, EXIT_OK, output_folder


def check_scenario(ball, start, hit_direction) -> np.ndarray:
    """The CLI's checks of a ball and a start before planning (ValueError, exit 2): both above
    the floor as ``simulate`` requires, and a hit direction that can be derived or is given."""
    from .problem import ball_above_floor, start_above_floor, vector3

    ball = ball_above_floor("--ball", ball)
    start = start_above_floor("--start", start)
    if hit_direction is None:
        if math.hypot(*(ball[:2] - start[:2]).tolist()) < 1e-9:
            where = ("at the robot's own start position" if math.dist(ball, start) < 1e-9
                     else f"straight above or below the start {tuple(start.tolist())}")
            raise ValueError(f"--ball {tuple(ball.tolist())} is {where}: the hit direction "
                             "cannot be derived from it, give --hit-direction X Y Z")
    elif not np.any(vector3("--hit-direction", hit_direction)):
        raise ValueError("--hit-direction: must not be the zero vector")
    return ball


def run_plan(*, ball, start=(0.0, 0.0, 1.5), candidates=5000, seed=0, out="out/plan", yaw=None,
             threads=None, hit_direction=None, arena=None, as_json=False, battery_voltage=None) -> int:
    """Print the summary (aligned text like ``simulate``'s, or JSON with ``as_json``). Returns the
    exit status: 0 for a feasible plan, 3 when none is feasible (files still written); bad input
    raises ValueError (exit 2, ``cli_support.run_guarded``)."""
    from aerialswing.cli_support import robot_model
    from aerialswing.viz.plan_plot import plot_plan

    from .figure import figure_data
    from .planner import plan_swing

    check_scenario(ball, start, hit_direction)
    model = robot_model(battery_voltage)
    folder = output_folder("--out", out)
    diagnostics: dict = {}
    plan = plan_swing(model, start, ball, start_yaw=yaw, candidates=candidates, seed=seed,
                      threads=threads, hit_direction=hit_direction, diagnostics=diagnostics,
                      arena=arena)
    (folder / "plan.json").write_text(plan.to_json(indent=1))
    plot_plan(folder / "plan.png", **figure_data(model, plan, diagnostics))
    summary = {"status": plan.status, "candidates": plan.candidates,
               "feasible_candidates": plan.feasible_candidates, "rejections": plan.rejections,
               "planning_ms": round(plan.planning_time * 1e3, 3)}
    if plan.feasible:
        summary.update(hit_time_s=round(plan.hit_time, 3), duration_s=round(plan.duration, 3),
                       yaw_rad=round(plan.yaw, 4), cost=round(plan.cost, 4),
                       sweet_spot_speed_mps=round(float(np.linalg.norm(plan.sweet_spot_at_hit[1])), 3),
                       hit_speed_mps=round(plan.hit_speed, 3),
                       hit_speed_target_mps=round(plan.hit_speed_target, 3),
                       hit_speed_met=bool(plan.details.get("hit_speed_met", False)),
                       selection=plan.details.get("selection"),
                       racket_rate_at_hit=round(plan.details["hit_velocity_racket"], 3))
    else:
        summary["message"] = plan.message
    summary["files"] = [str(folder / "plan.json"), str(folder / "plan.png")]
    if as_json:
        print(json.dumps(summary, indent=1))
    else:
        from aerialswing.textsummary import aligned_lines

        print(f"planned swing to the ball at {tuple(round(float(x), 3) for x in ball)} "
              f"from {tuple(round(float(x), 3) for x in start)} (seed {seed}):")
        print("\n".join(aligned_lines(summary)))
    return EXIT_OK if plan.feasible else EXIT_INFEASIBLE
