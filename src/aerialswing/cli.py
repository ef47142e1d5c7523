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
    args = parser.parse_args(argv)
    return args.func(args)
