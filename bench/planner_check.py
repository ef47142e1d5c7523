#!/usr/bin/env python3
"""The planner's certified-check stage alone, reproducibly (issue 4, "check" of bench/planner.py).

    .venv/bin/python bench/planner_check.py --json
    .venv/bin/python bench/planner_check.py --save planner_batch.npz   # the batch and limits, once
    .venv/bin/python bench/planner_check.py --load planner_batch.npz --once   # for callgrind

Rebuilds the batch and the limits that ``plan_swing`` certifies in bench/planner.py's scenario
(Hydrus hovering at (0, 0, 1.5) m, ball at (1.5, 0.5, 1.4) m, yaw chosen by the planner, seed 0,
5,000 candidates, check_all=True): the planner is run once with ``diagnostics`` (which returns its
batch) and its cached set-up gives the ``TieredLimits`` it used. Then ``Batch.check`` of the
main limits is timed on that batch (threads=1; minimum and median of --repeats, every version
alternated in the same loop) through the block path of each compiled ISA, through the scalar
path only, and in the planner's own mode ("planner_mode": the best ISA with exact_witness=False,
the same statuses), with:
  ns_per_candidate      {version: min ns}, median in ns_median
  feasible_fraction     fraction of candidates FEASIBLE (any path)
  status_counts         counts per Status name
  near_floor_ns         the TieredLimits second check (the HALFSPACE-rejected ones again), min ns
                        per candidate of the whole batch
``--once`` runs one check only (``--scalar``: the scalar path; ``--isa``: the block version), for
callgrind instruction counts, e.g.
    valgrind --tool=callgrind --toggle-collect='*check_batch*' .venv/bin/python \
        bench/planner_check.py --load planner_batch.pkl --once --isa avx2
(valgrind runs no AVX-512: count the AVX2 and baseline versions). How many candidates the block
path itself proves is not visible from Python; cpp/tests/test_primitives.cpp counts it on a
planner-like batch, and docs/primitives.md section 6 gives the figures for this batch.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

from aerialswing import _core
from aerialswing import primitives as prim

from _machine import emit  # noqa: E402  (bench/ is on sys.path when run as a script)

START = (0.0, 0.0, 1.5)
BALL = (1.5, 0.5, 1.4)
ISAS = {"auto": 0, "baseline": 1, "avx2": 2, "avx512vl": 3}


def planner_batch(candidates=5000, seed=0):
    """(batch, main limits, near-floor limits or None) of the bench scenario."""
    from aerialswing.planning import Planner, PlannerSettings, PlannerState, SamplingSettings
    from aerialswing.robot import load_hydrus
    planner = Planner(load_hydrus(), PlannerSettings(
        sampling=SamplingSettings(candidates=candidates, seed=seed, threads=1)))
    diagnostics: dict = {}
    planner.plan(PlannerState(START, yaw=None), BALL, diagnostics=diagnostics)
    (setup,) = planner.store.setups.values()
    tiered = setup.approach_limits
    return diagnostics["batch"], tiered.main, tiered.near_floor


def arrays_of(batch):
    return {name: np.asarray(getattr(batch, "_" + name)) for name in
            ("p0", "v0", "a0", "alpha", "beta", "gamma", "T", "gravity")}


def limits_args(limits):
    return limits._pack()


def dump(path, arrays, pack):
    """Raw float64 file for bench/planner_check_driver.cpp: n, p0, v0, a0 (one start state),
    gravity, alpha, beta, gamma (n x 3), T (n), then the limits: thrust (min, max), body rate,
    velocity (2 x 3), acceleration (2 x 3), the number of half-spaces and their rows (4 each),
    the number of spheres and their rows (4 each)."""
    a = arrays
    if a["p0"].shape[0] != 1 or pack["boxes"].shape[0] != 0:
        raise SystemExit("--dump: expects the planner's shape of batch and limits")
    parts = [np.array([a["T"].shape[0]], dtype=float), a["p0"].ravel(), a["v0"].ravel(),
             a["a0"].ravel(), a["gravity"].ravel(), a["alpha"].ravel(), a["beta"].ravel(),
             a["gamma"].ravel(), a["T"].ravel(),
             np.array([pack["thrust_min"], pack["thrust_max"], pack["body_rate_max"]]),
             pack["velocity"].ravel(), pack["acceleration"].ravel(),
             [pack["halfspaces"].shape[0]], pack["halfspaces"].ravel(),
             [pack["spheres"].shape[0]], pack["spheres"].ravel()]
    np.concatenate([np.asarray(x, dtype=np.float64) for x in parts]).tofile(path)


class RawBatch:
    """The saved arrays, checked through _core.check directly (no Python Limits rebuilt)."""

    def __init__(self, arrays, pack):
        self.a, self.pack = arrays, pack
        self.n = max(len(arrays[k]) for k in ("p0", "alpha", "T"))

    def check(self, fast=True, isa=0, exact_witness=True):
        status = np.empty(self.n, dtype=np.int8)
        witness = np.empty(self.n)
        a = self.a
        _core.check(a["p0"], a["v0"], a["a0"], a["alpha"], a["beta"], a["gamma"], a["T"],
                    a["gravity"], **self.pack, status=status, witness=witness, threads=1,
                    fast_path=fast, block_isa=isa, exact_witness=exact_witness)
        return status, witness


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--candidates", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--save", help="save the batch and limits (a pickle of the arrays)")
    parser.add_argument("--load", help="load a batch saved with --save")
    parser.add_argument("--dump", help="write the batch and main limits as raw doubles for the C++ "
                                       "driver bench/planner_check_driver.cpp (callgrind)")
    parser.add_argument("--once", action="store_true", help="one block-path check (callgrind)")
    parser.add_argument("--scalar", action="store_true", help="with --once: the scalar path")
    parser.add_argument("--isa", default="auto", choices=sorted(ISAS))
    args = parser.parse_args(argv)

    if args.load:
        import pickle
        with open(args.load, "rb") as fh:
            arrays, pack, near_pack = pickle.load(fh)
        raw, raw_near = RawBatch(arrays, pack), None
    else:
        batch, main_limits, near = planner_batch(args.candidates, args.seed)
        arrays = arrays_of(batch)
        raw = RawBatch(arrays, limits_args(main_limits))
        near_pack = None if near is None else limits_args(near)
        if args.save:
            import pickle
            with open(args.save, "wb") as fh:
                pickle.dump((arrays, raw.pack, near_pack), fh)
    if args.dump:
        dump(args.dump, arrays, raw.pack)
    if args.once:
        raw.check(fast=not args.scalar, isa=ISAS[args.isa])
        return 0

    versions = {"scalar": (False, 0, True)}
    for name, code in ISAS.items():
        if code and _core.block_isa_supported(code):
            versions[name] = (True, code, True)
    # the planner's own mode: the best ISA, exact_witness=False (the same statuses; the
    # witnesses of the violations the block decides are its own)
    versions["planner_mode"] = (True, 0, False)
    ref = raw.check(fast=False)
    for name, (fast, code, exact) in versions.items():
        s, w = raw.check(fast, code, exact)
        same = np.array_equal(s, ref[0]) and (not exact or np.array_equal(w, ref[1], equal_nan=True))
        if not same:
            raise SystemExit(f"{name}: statuses/witnesses differ from the scalar path")
    times = {name: [] for name in versions}
    for _ in range(args.repeats):
        for name, (fast, code, exact) in versions.items():
            t = time.perf_counter()
            raw.check(fast, code, exact)
            times[name].append(time.perf_counter() - t)
    n = raw.n
    status = ref[0]
    names = {int(v): k for k, v in prim.Status.__members__.items()}
    counts = {names[int(c)]: int(k) for c, k in zip(*np.unique(status, return_counts=True))}
    result = {
        "candidates": n,
        "ns_per_candidate": {k: round(1e9 * min(v) / n, 1) for k, v in times.items()},
        "ns_median": {k: round(1e9 * statistics.median(v) / n, 1) for k, v in times.items()},
        "feasible_fraction": round(float(np.mean(status == int(prim.Status.FEASIBLE))), 4),
        "status_counts": counts,
    }
    if near_pack is not None:
        again = np.flatnonzero(status == int(prim.Status.HALFSPACE))
        if len(again):
            sub = {k: (v if v.shape[0] == 1 or k == "gravity" else np.ascontiguousarray(v[again]))
                   for k, v in arrays.items()}
            rn = RawBatch(sub, near_pack)
            best = min(_timed(rn) for _ in range(max(5, args.repeats // 4)))
            result["near_floor_candidates"] = int(len(again))
            result["near_floor_ns_per_candidate_of_batch"] = round(1e9 * best / n, 1)
    result["nproc"] = os.cpu_count()
    result["load_average"] = [round(x, 2) for x in os.getloadavg()]
    emit(result, args.json)
    return 0


def _timed(raw):
    t = time.perf_counter()
    raw.check()
    return time.perf_counter() - t


if __name__ == "__main__":
    sys.exit(main())
