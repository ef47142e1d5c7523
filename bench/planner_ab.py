#!/usr/bin/env python3
"""Interleaved A/B of the planner against an earlier version of ``aerialswing.planning``.

    git worktree add /tmp/base <commit>
    .venv/bin/python bench/planner_ab.py /tmp/base/src/aerialswing/planning --runs 300 [--lazy]

The earlier package is loaded as ``aerialswing.planning_base`` (its own modules; the robot model
and the primitives core are the current ones, so the comparison is of the planning layer alone).
Runs alternate between the two planners plan by plan (seeds 0..runs-1, bench scenario, 5,000
candidates, one thread), so both see the same machine load: on a shared machine the ratio of the
medians is the trustworthy figure. Prints medians, fastest runs, median stages and the ratio.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import time


def load_base(path: str):
    spec = importlib.util.spec_from_file_location(
        "aerialswing.planning_base", os.path.join(path, "__init__.py"),
        submodule_search_locations=[path])
    module = importlib.util.module_from_spec(spec)
    sys.modules["aerialswing.planning_base"] = module
    spec.loader.exec_module(module)
    return module


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("base", help="path of the earlier aerialswing/planning package")
    parser.add_argument("--runs", type=int, default=300)
    parser.add_argument("--candidates", type=int, default=5000)
    parser.add_argument("--lazy", action="store_true", help="check_all=False (cost-ordered)")
    args = parser.parse_args(argv)
    base = load_base(args.base)
    import aerialswing.planning as new
    from aerialswing.robot import load_hydrus
    model = load_hydrus()
    start, ball = (0.0, 0.0, 1.5), (1.5, 0.5, 1.4)
    for module in (base, new):   # warm-up: geometry and racket budget cached
        module.plan_swing(model, start, ball, start_yaw=None, candidates=args.candidates, threads=1)
    times = {"base": [], "new": []}
    stages = {"base": [], "new": []}
    for seed in range(args.runs):
        for name, module in (("base", base), ("new", new)):
            settings = module.SamplingSettings(candidates=args.candidates, seed=seed, threads=1,
                                               check_all=not args.lazy)
            clock = time.perf_counter()
            plan = module.plan_swing(model, start, ball, start_yaw=None, sampling=settings)
            times[name].append(1e3 * (time.perf_counter() - clock))
            stages[name].append(plan.details.get("timing", {}))
    for name in ("base", "new"):
        keys = stages[name][-1].keys()
        median_stages = {k: round(1e3 * statistics.median(s.get(k, 0.0) for s in stages[name]), 3)
                         for k in keys}
        print(f"{name}: median {statistics.median(times[name]):.3f} ms, fastest "
              f"{min(times[name]):.3f} ms, stages {median_stages}")
    ratio = statistics.median(times["new"]) / statistics.median(times["base"])
    print(f"check_all={not args.lazy} runs={args.runs} median ratio new/base {ratio:.3f} "
          f"load average {[round(x, 2) for x in os.getloadavg()]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
