"""The ``aerialswing`` command line."""

from __future__ import annotations

import argparse
import os


def _primitives_demo(args: argparse.Namespace) -> int:
    from aerialswing.primitives import demo

    demo(n=args.n, seed=args.seed, threads=args.threads)
    return 0


def _add_primitives_demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--n", type=int, default=5000, help="number of candidates (default 5000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")


def _plan(args: argparse.Namespace) -> int:
    from aerialswing.planning.command import run_plan

    return run_plan(ball=args.ball, start=args.start, candidates=args.candidates, seed=args.seed,
                    out=args.out, yaw=args.yaw, threads=args.threads)


def _add_plan_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ball", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"),
                   help="ball position in m (world frame, z up)")
    p.add_argument("--start", type=float, nargs=3, default=(0.0, 0.0, 1.5), metavar=("X", "Y", "Z"),
                   help="robot CoG start position in m, hovering (default 0 0 1.5)")
    p.add_argument("--candidates", type=int, default=5000, help="sampled candidates (default 5000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--yaw", type=float, default=None,
                   help="yaw held through the swing in rad (default: chosen by the planner)")
    p.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    p.add_argument("--out", default="out/plan", help="output folder for plan.json, plan.png")


def _simulate(args: argparse.Namespace) -> int:
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen rendering
    from aerialswing.sim.command import run_simulate

    return run_simulate(ball=args.ball, seed=args.seed, json_path=args.json, video_path=args.video,
                        progress=not args.no_progress)


def _sweep(args: argparse.Namespace) -> int:
    from aerialswing.sim.command import run_sweep

    return run_sweep(n=args.n, seed=args.seed, json_path=args.json, progress=not args.no_progress)


def _demo(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen rendering
    from aerialswing.sim.command import run_demo

    return run_demo(out=args.out, seed=args.seed, progress=not args.no_progress)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="aerialswing", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("demo", help="the main job: plan a swing, fly it in MuJoCo, hit the ball, recover; "
                                    "write metrics.json, plan.png, flight.png, swing.mp4")
    p.add_argument("--out", default="out", help="output folder (default out)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_demo)
    p = sub.add_parser("simulate", help="plan and simulate one swing to a ball; print the metrics")
    p.add_argument("--ball", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"),
                   help="ball position in m (world frame, z up; the robot starts hovering at 0 0 1.5)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the metrics as JSON")
    p.add_argument("--video", default=None, metavar="PATH", help="render the flight to an MP4")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_simulate)
    p = sub.add_parser("sweep", help="simulate swings to random balls in the working envelope; "
                                     "print a table and hit/crash/recovery rates")
    p.add_argument("--n", type=int, default=50, help="number of balls (default 50)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--json", default=None, metavar="PATH", help="write rows and aggregates as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_sweep)
    p = sub.add_parser("primitives-demo",
                       help="plan a batch of random primitives toward a point and check them")
    _add_primitives_demo_args(p)
    p.set_defaults(func=_primitives_demo)
    p = sub.add_parser("plan", help="plan a tennis swing to a ball; write plan.json and plan.png")
    _add_plan_args(p)
    p.set_defaults(func=_plan)
    args = parser.parse_args(argv)
    return args.func(args)
