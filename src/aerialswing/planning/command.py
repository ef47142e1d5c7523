"""``aerialswing plan``: plan one swing, write ``plan.json`` and ``plan.png``, print a summary."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def run_plan(*, ball, start=(0.0, 0.0, 1.5), candidates=5000, seed=0, out="out/plan", yaw=None,
             threads=None) -> int:
    """Returns the exit status: 0 for a feasible plan, 2 when none is feasible (files still written)."""
    from aerialswing.robot import load_hydrus
    from aerialswing.viz.plan_plot import plot_plan

    from .figure import figure_data
    from .selection import plan_swing

    model = load_hydrus()
    diagnostics: dict = {}
    try:
        plan = plan_swing(model, start, ball, start_yaw=yaw, candidates=candidates, seed=seed,
                          threads=threads, diagnostics=diagnostics)
    except ValueError as error:
        print(f"aerialswing plan: {error}")
        return 1
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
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
    print(json.dumps(summary, indent=1))
    return 0 if plan.feasible else 2
