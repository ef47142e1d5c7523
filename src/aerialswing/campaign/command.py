"""``aerialswing campaign``: the sweep's balls flown under each condition of the fixed table
(``campaign.conditions``); prints hit, crash, recovered and abort rates per condition.

All conditions' swings go to one :func:`run_jobs` call (the pool stays busy to the end); the
rows come back in the jobs' order and are split by condition. As for the sweep, the JSON's
``conditions`` and ``rows`` depend on the jobs only, the wall-clock figures are in ``timing``.
Exit status 0 whether or not a condition meets its target (the table says which do); bad input 2.
"""

from __future__ import annotations


import numpy as np

from aerialswing.cli_support import output_file
from aerialswing.sizes import MAX_SWEEP


def campaign_jobs(conditions, n: int, seed: int) -> list:
    """One ``SwingJob`` per condition and ball: the balls and seeds of ``sweep --n n --seed seed``,
    the condition's perturbation and battery voltage."""
    from dataclasses import replace

    from aerialswing.campaign.jobs import sweep_jobs

    base = sweep_jobs(n, seed)
    return [replace(job, index=k * n + job.index, perturbation=c.perturbation, battery_voltage=c.battery_voltage)
            for k, c in enumerate(conditions) for job in base]


def summarise(condition, rows: list[dict]) -> dict:
    """One line of the table: counts and rates of ``rows`` (one condition's), and its target."""
    n = len(rows)
    count = {key: sum(1 for r in rows if r.get(key)) for key in ("hit", "crashed", "recovered", "aborted")}
    reasons: dict = {}
    for r in rows:
        if r.get("aborted"):
            reasons[r.get("abort_reason")] = reasons.get(r.get("abort_reason"), 0) + 1
    speeds = [r["racket_speed_mps"] for r in rows if r.get("hit") and r.get("racket_speed_mps") is not None]
    return {"condition": condition.name, "perturbation": condition.perturbation.as_dict(),
            "battery_voltage": condition.battery_voltage, "n": n,
            "planned": sum(1 for r in rows if r.get("status") == "ok"),
            "hits": count["hit"], "crashes": count["crashed"], "recovered": count["recovered"],
            "aborts": count["aborted"], "abort_reasons": reasons,
            "hit_rate": count["hit"] / n, "crash_rate": count["crashed"] / n,
            "recovery_rate": count["recovered"] / n, "abort_rate": count["aborted"] / n,
            "racket_speed_median_mps": float(np.median(speeds)) if speeds else None,
            "target": condition.target, "meets_target": condition.meets(count["hit"], count["crashed"], n)}


def table_lines(summaries: list[dict]) -> list[str]:
    width = max(len(s["condition"]) for s in summaries)
    head = f"{'condition':<{width}}  {'n':>4} {'hit':>6} {'crash':>6} {'recov':>6} {'abort':>6}  target"
    lines = [head]
    for s in summaries:
        lines.append(f"{s['condition']:<{width}}  {s['n']:>4} {s['hit_rate']:>6.0%} {s['crash_rate']:>6.0%} "
                     f"{s['recovery_rate']:>6.0%} {s['abort_rate']:>6.0%}  {s['target']}: "
                     f"{'met' if s['meets_target'] else 'NOT met'}")
    return lines


def run_campaign(*, n=50, seed=0, json_path=None, progress=True, workers=None, ray_address=None,
                 conditions=None) -> int:
    from aerialswing.campaign import conditions as table
    from aerialswing.campaign import run_command_jobs, run_swing_job
    from aerialswing.primitives._validate import integer
    from aerialswing.sim.command import _split_timing, _write_json

    n = integer("--n", n, minimum=1, maximum=MAX_SWEEP)
    seed = integer("--seed", seed, minimum=0)
    chosen = table.find(conditions)
    json_path = output_file("--json", json_path)
    jobs = campaign_jobs(chosen, n, seed)
    rows, wall = run_command_jobs(run_swing_job, jobs, workers=workers, ray_address=ray_address,
                                  progress=progress, desc="campaign")
    results, timing = _split_timing(rows)
    summaries = [summarise(c, results[k * n:(k + 1) * n]) for k, c in enumerate(chosen)]
    print(f"robustness campaign: {len(chosen)} conditions x {n} balls of the sweep envelope (seed {seed}); "
          f"the planner and the controller keep the nominal model (the battery's voltage is measured: they get it)")
    print("\n".join(table_lines(summaries)))
    print(f"{len(jobs)} swings in {wall:.0f} s")
    if json_path:
        for k, r in enumerate(results):
            r["condition"] = chosen[k // n].name
        _write_json(json_path, {"n": n, "seed": seed, "conditions": summaries, "rows": results,
                                "timing": {"wall_s": wall, "swings_per_s": len(jobs) / wall, "rows": timing}})
        print(f"results -> {json_path}")
    return 0
