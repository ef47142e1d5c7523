#!/usr/bin/env python3
"""Benchmark of the primitive core (issue 2, section 6).

    .venv/bin/python bench/primitives.py --n 1000000 --json

Workload: p0, pf uniform in [0, 5]^3 m; v0, vf uniform in the ball |v| < 3 m/s; a0 uniform in the
ball |a| < 3 m/s^2; af uniform in the ball |a| < 3 for half of the problems and free for the rest;
T uniform in [0.5, 3] s; thrust [5, 30] m/s^2, body rate 20 rad/s, floor z > 0; fixed seed.

Figures (nanoseconds per primitive, median of --repeats runs, threads=1 unless stated):
  generate_ns          solve (coefficients only) in the C++ kernel
  cost_ns              cost of solved primitives
  thrust_rate_ns       certified check: thrust + body rate
  full_ns              certified check: thrust + body rate + floor
  full_ns_all_threads  the same on all cores
  plan5000_ms          Python call to status array for 5,000 candidates: prim.solve(...) +
                       batch.check(limits), threads=1, milliseconds
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import time

import numpy as np

from aerialswing import _core
from aerialswing import primitives as prim

from _machine import cpu_model  # noqa: E402  (bench/ is on sys.path when run as a script)


def ball(rng, n, r):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * r * rng.random((n, 1)) ** (1.0 / 3.0)


def workload(n: int, seed: int):
    rng = np.random.default_rng(seed)
    p0 = rng.uniform(0, 5, (n, 3))
    pf = rng.uniform(0, 5, (n, 3))
    v0 = ball(rng, n, 3.0)
    vf = ball(rng, n, 3.0)
    a0 = ball(rng, n, 3.0)
    af = ball(rng, n, 3.0)
    af[: n // 2] = np.nan  # free for half of the problems
    af = af[rng.permutation(n)]
    T = rng.uniform(0.5, 3.0, n)
    return p0, v0, a0, pf, vf, af, T


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000, help="primitives (default 1e6)")
    ap.add_argument("--seed", type=int, default=2, help="workload seed")
    ap.add_argument("--repeats", type=int, default=5, help="repeats; the median is reported")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    n = args.n

    p0, v0, a0, pf, vf, af, T = workload(n, args.seed)
    alpha, beta, gamma = (np.empty((n, 3)) for _ in range(3))
    cost = np.empty(n)

    gen = median_time(lambda: _core.solve(p0, v0, a0, pf, vf, af, T, alpha, beta, gamma, None, 1),
                      args.repeats)
    cst = median_time(lambda: _core.cost(p0, v0, a0, alpha, beta, gamma, T, cost, 1), args.repeats)

    del alpha, beta, gamma, cost  # the batch below holds its own
    batch = prim.solve(p0, v0, a0, T, pf=pf, vf=vf, af=af, threads=1)
    del pf, vf, af
    thrust_rate = prim.Limits(thrust=(5.0, 30.0), body_rate=20.0)
    full = prim.Limits(thrust=(5.0, 30.0), body_rate=20.0, halfspaces=[((0.0, 0.0, 1.0), 0.0)])
    tr = median_time(lambda: batch.check(thrust_rate, threads=1), args.repeats)
    fu = median_time(lambda: batch.check(full, threads=1), args.repeats)
    fa = median_time(lambda: batch.check(full, threads=None), args.repeats)
    status, witness = batch.check(full, threads=1)
    counts = {s.name: int(np.count_nonzero(status == s)) for s in prim.Status}

    m = 5000
    q = workload(m, args.seed + 1)

    def plan():
        b = prim.solve(q[0], q[1], q[2], q[6], pf=q[3], vf=q[4], af=q[5], threads=1)
        return b.check(full, threads=1)[0]

    plan()
    plan_s = median_time(plan, max(args.repeats, 21))

    out = {
        "n": n,
        "seed": args.seed,
        "repeats": args.repeats,
        "generate_ns": 1e9 * gen / n,
        "cost_ns": 1e9 * cst / n,
        "thrust_rate_ns": 1e9 * tr / n,
        "full_ns": 1e9 * fu / n,
        "full_ns_all_threads": 1e9 * fa / n,
        "plan5000_ms": 1e3 * plan_s,
        "full_status_fractions": {k: v / n for k, v in counts.items() if v},
        "indeterminate_fraction": counts["INDETERMINATE"] / n,
        "nproc": os.cpu_count(),
        "threads_all": _core.hardware_threads(),
        "block_path": {1: "baseline x86-64", 2: "AVX2", 3: "AVX-512VL"}[_core.block_isa_auto()],
        "cpu_model": cpu_model(),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out.items():
            print(f"{k:24s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
