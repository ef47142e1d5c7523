"""The ``aerialswing`` command line."""

from __future__ import annotations

import argparse


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="aerialswing", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("demo", help="run the main demo")
    args = parser.parse_args(argv)
    if args.command == "demo":
        print("aerialswing demo: not built yet")
    return 0
