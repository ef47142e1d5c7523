"""The ``aerialswing`` command line."""

from __future__ import annotations

import argparse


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="aerialswing", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    # `demo` runs the main job; for now that is the primitive demo.
    p = sub.add_parser("demo", help="run the main demo (for now: the primitive demo)")
    _add_primitives_demo_args(p)
    p.set_defaults(func=_primitives_demo)
    p = sub.add_parser("primitives-demo",
                       help="plan a batch of random primitives toward a point and check them")
    _add_primitives_demo_args(p)
    p.set_defaults(func=_primitives_demo)
    p = sub.add_parser("plan", help="plan a tennis swing to a ball; write plan.json and plan.png")
    _add_plan_args(p)
    p.set_defaults(func=_plan)
    args = parser.parse_args(argv)
    return args.func(args)
