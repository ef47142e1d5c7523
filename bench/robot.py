"""Benchmark of the whole-body inverse dynamics / feasibility check (issue 3, section 4).

A 2 s swing of the Hydrus quad with its racket: the CoG moves along a quintic (rest to rest, 1.1 m),
yaw fixed, link joints held in the square, the racket joint backswings to -0.5 rad and swings
through +0.3 rad (1.7 rad/s at the end: the rotors' yaw authority, drag ratio 0.0172 m, limits how
hard a yaw racket joint can accelerate while the base yaw is held). Times ``inverse_dynamics`` and ``check_whole_body`` on a 10 ms grid
(201 samples), the planner's three checks (approach 61 + recovery 41 samples + final hover on its
20 ms grid) as three ``check_whole_body`` calls and as one ``check_whole_body_pieces`` call, and
the same pieces at the planner's real sizes (a 4.2 s approach: 211 + 101 + 1 samples; the cost per
sample is the same, the planner's calls hold more samples), the
Pinocchio reference path once, and checks the grid: the largest rotor thrust on
a 0.5 ms grid against the 10 ms samples plus the check's ``sampling_error``. The fast path is the
C++ kernel of ``cpp/include/aerialswing/wholebody.hpp`` (one call per Python call): also timed on
one sample, its per-call cost.

    python bench/robot.py [--json] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

from aerialswing import robot

from _machine import machine  # noqa: E402  (bench/ is on sys.path when run as a script)


def swing(model, dt: float, duration: float = 2.0):
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    tau = t / duration
    p0, p1 = np.array([0.0, 0.0, 1.5]), np.array([1.0, 0.4, 1.7])
    # rest-to-rest quintic s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its derivatives
    s = [10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4,
         60 * tau - 180 * tau**2 + 120 * tau**3, 60 - 360 * tau + 360 * tau**2, -360 + 720 * tau]
    d = p1 - p0
    cog = [p0 + np.outer(s[0], d)] + [np.outer(s[k], d) / duration**k for k in range(1, 5)]
    # racket: q(tau) = c2 tau^2 + c3 tau^3 + c4 tau^4 + c5 tau^5 with q(.6) = -.5, q'(.6) = 0, q(1) = .3, q''(1) = 0
    rows = [[0.6**k for k in range(2, 6)], [k * 0.6**(k - 1) for k in range(2, 6)], [1, 1, 1, 1],
            [k * (k - 1) for k in range(2, 6)]]
    c = np.linalg.solve(np.array(rows, float), [-0.5, 0.0, 0.3, 0.0])
    poly = np.polynomial.Polynomial([0, 0, *c])
    n = model.n_joints
    q = np.tile(model.default_q, (t.size, 1))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    q[:, -1] = poly(tau)
    qd[:, -1] = poly.deriv(1)(tau) / duration
    qdd[:, -1] = poly.deriv(2)(tau) / duration**2
    assert q.shape[1] == n
    return t, cog, q, qd, qdd


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), float(np.min(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--repeat", type=int, default=300)
    args = ap.parse_args()
    model = robot.load_hydrus()
    t, cog, q, qd, qdd = swing(model, 0.01)
    argv = (*cog, 0.0, q, qd, qdd)
    model.inverse_dynamics(*argv)  # warm up
    id_med, id_min = best_of(lambda: model.inverse_dynamics(*argv), args.repeat)
    ck_med, ck_min = best_of(lambda: model.check_whole_body(t, *argv), args.repeat)
    # the planner's three checks (approach, recovery, final hover) on its 20 ms grid: three
    # check_whole_body calls against one check_whole_body_pieces call
    t2, cog2, q2, qd2, qdd2 = swing(model, 0.02)
    z1, zq = np.zeros((1, 3)), np.zeros((1, model.n_joints))
    cut = 61
    pieces = [(t2[:cut], *(c[:cut] for c in cog2), 0.0, q2[:cut], qd2[:cut], qdd2[:cut]),
              (t2[cut - 1:], *(c[cut - 1:] for c in cog2), 0.0, q2[cut - 1:], qd2[cut - 1:], qdd2[cut - 1:]),
              (np.array([t2[-1] + 0.5]), cog2[0][-1:], z1, z1, z1, z1, 0.0, q2[-1:], zq, zq)]
    one = (cog[0][:1], *(np.zeros((1, 3)) for _ in range(4)), 0.0, q[:1], qd[:1], qdd[:1])
    one_med, one_min = best_of(lambda: model.inverse_dynamics(*one), args.repeat)
    sep_med, sep_min = best_of(lambda: [model.check_whole_body(*p) for p in pieces], args.repeat)
    pcs_med, pcs_min = best_of(lambda: model.check_whole_body_pieces(pieces), args.repeat)
    assert [c.reason for c in model.check_whole_body_pieces(pieces)] == [model.check_whole_body(*p).reason
                                                                         for p in pieces]
    # the same three pieces at the planner's real sizes: its approaches last ~4 s (211 samples on
    # the 20 ms grid with the hit's fine points), a recovery try ~100 samples; the cost per sample
    # is the same, the planner's calls cost more because they hold ~3x the samples
    t4, cog4, q4, qd4, qdd4 = swing(model, 0.02, duration=6.2)
    cut4 = 211
    planner_pieces = [(t4[:cut4], *(c[:cut4] for c in cog4), 0.0, q4[:cut4], qd4[:cut4], qdd4[:cut4]),
                      (t4[cut4 - 1:], *(c[cut4 - 1:] for c in cog4), 0.0, q4[cut4 - 1:], qd4[cut4 - 1:],
                       qdd4[cut4 - 1:]),
                      (np.array([t4[-1] + 0.5]), cog4[0][-1:], z1, z1, z1, z1, 0.0, q4[-1:], zq, zq)]
    big_med, big_min = best_of(lambda: model.check_whole_body_pieces(planner_pieces), args.repeat)
    t0 = time.perf_counter()
    ref = model.inverse_dynamics(*argv, method="pinocchio")
    pin_s = time.perf_counter() - t0
    fast = model.inverse_dynamics(*argv)
    check = model.check_whole_body(t, *argv)
    td, cogd, qD, qdD, qddD = swing(model, 0.0005)
    dense = model.inverse_dynamics(*cogd, 0.0, qD, qdD, qddD).rotor_thrusts
    coarse = fast.rotor_thrusts
    out = {
        "machine": {**machine(), "arch": platform.machine(), "numpy": np.__version__},
        "load_average_1min": round(os.getloadavg()[0], 2),   # the machine is shared: timings vary with load
        "fast_path": "C++ (aerialswing/wholebody.hpp)",
        "swing_duration_s": 2.0,
        "grid_s": 0.01,
        "samples": int(t.size),
        "inverse_dynamics_us_median": round(id_med * 1e6, 1),
        "inverse_dynamics_us_min": round(id_min * 1e6, 1),
        "check_whole_body_us_median": round(ck_med * 1e6, 1),
        "check_whole_body_us_min": round(ck_min * 1e6, 1),
        "inverse_dynamics_one_sample_us_median": round(one_med * 1e6, 1),
        "inverse_dynamics_one_sample_us_min": round(one_min * 1e6, 1),
        "planner_three_checks_samples": [len(p[0]) for p in pieces],
        "planner_three_checks_separate_us_median": round(sep_med * 1e6, 1),
        "planner_three_checks_separate_us_min": round(sep_min * 1e6, 1),
        "planner_three_checks_pieces_us_median": round(pcs_med * 1e6, 1),
        "planner_three_checks_pieces_us_min": round(pcs_min * 1e6, 1),
        "planner_sized_pieces_samples": [len(p[0]) for p in planner_pieces],
        "planner_sized_pieces_us_median": round(big_med * 1e6, 1),
        "planner_sized_pieces_us_min": round(big_min * 1e6, 1),
        "pieces_us_per_sample_min": [round(pcs_min * 1e6 / sum(len(p[0]) for p in pieces), 3),
                                     round(big_min * 1e6 / sum(len(p[0]) for p in planner_pieces), 3)],
        "pinocchio_reference_path_ms": round(pin_s * 1e3, 2),
        "fast_vs_pinocchio_max_thrust_diff_N": float(np.max(np.abs(fast.rotor_thrusts - ref.rotor_thrusts))),
        "check": {"feasible": check.feasible, "reason": check.reason, "time": check.time},
        "rotor_thrust_range_N": [float(coarse.min()), float(coarse.max())],
        "racket_speed_max_rad_s": float(np.abs(qd[:, -1]).max()),
        "sampling_error_estimate_N": check.sampling_error,
        "dense_grid_s": 0.0005,
        "dense_minus_coarse_max_N": float(dense.max() - coarse.max()),
        "coarse_minus_dense_min_N": float(coarse.min() - dense.min()),
    }
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:40s} {v}")


if __name__ == "__main__":
    main()
