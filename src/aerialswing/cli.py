"""The ``aerialswing`` command line.

Exit codes: 0 success, 2 bad input, 3 no feasible plan for valid input, 1 internal error (one
line; ``--debug`` for the traceback). See ``cli_support`` and the README.
"""

from __future__ import annotations

import argparse
import os

from aerialswing import __version__
from aerialswing.sizes import MAX_CANDIDATES, MAX_SWEEP
from aerialswing.cli_support import (accept_negative_exponents, add_battery_voltage,
                                     add_seed, add_threads, add_vector, finite_float, integer, run_guarded,
                                     yaw_float)


def _arena(values):
    """``--arena XMIN XMAX YMIN YMAX ZMIN ZMAX`` as a planning.Arena (None when not given; a
    ValueError naming the arena for an empty box: exit code 2)."""
    if values is None:
        return None
    from aerialswing.planning import Arena

    x0, x1, y0, y1, z0, z1 = values
    return Arena((x0, y0, z0), (x1, y1, z1))


def _add_arena_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--arena", type=finite_float, nargs=6, default=None,
                   metavar=("XMIN", "XMAX", "YMIN", "YMAX", "ZMIN", "ZMAX"),
                   help="box (m) the CoG stays in for the whole flight (default: the box of start "
                        "and ball grown by 1.5 m horizontally, floor to 1 m above the higher)")


#: the perturbation options: flag -> (Perturbation field, nargs, help)
PERTURBATION_FLAGS = {
    "--mass-scale": ("mass_scale", None, "the simulated robot's masses and inertias times S (0.2 .. 5; default 1)"),
    "--inertia-scale": ("inertia_scale", None, "the simulated robot's rotational inertias times S (0.2 .. 5)"),
    "--cog-offset": ("cog_offset", 3, "the simulated CoG moved by DX DY DZ m in the base-link frame (|.| <= 0.2)"),
    "--motor-lag": ("motor_lag", None, "the simulated rotors' time constant in s (default: the simulator's 0.02)"),
    "--thrust-scale": ("thrust_scale", 4, "what each rotor delivers, per rotor (0.1 .. 2; a weak motor: 0.9 1 1 1)"),
    "--noise-scale": ("noise_scale", None, "the estimator's noise levels times S (0 .. 100)"),
    "--wind": ("wind", 3, "mean wind VX VY VZ in m/s (world frame), drag on the links"),
    "--gust": ("gust_sigma", None, "Dryden turbulence, horizontal intensity SIGMA in m/s (docs/simulation.md)"),
}
_METAVARS = {"--cog-offset": ("DX", "DY", "DZ"), "--thrust-scale": ("S1", "S2", "S3", "S4"),
             "--wind": ("VX", "VY", "VZ"), "--motor-lag": "SECONDS", "--gust": "SIGMA"}


def _add_perturbation_args(p: argparse.ArgumentParser) -> None:
    """The simulated robot's mismatch with the planner's and controller's model (sim.perturbation)."""
    group = p.add_argument_group("perturbations (the simulated robot only; planner and controller keep the nominal model)")
    for flag, (_, nargs, text) in PERTURBATION_FLAGS.items():
        group.add_argument(flag, type=finite_float, nargs=nargs, default=None, help=text,
                           metavar=_METAVARS.get(flag, "S"))


def _perturbation(args: argparse.Namespace):
    """The ``Perturbation`` of the options given; a bad value is a ValueError naming the flag (exit 2)."""
    from aerialswing.sim.perturbation import Perturbation

    values = {}
    for flag, (name, _, _) in PERTURBATION_FLAGS.items():
        value = getattr(args, flag[2:].replace("-", "_"), None)
        if value is None:
            continue
        values[name] = tuple(value) if isinstance(value, list) else value
        try:
            Perturbation(**{name: values[name]})
        except ValueError as error:
            raise ValueError(f"{flag}: {error}") from None
    return Perturbation(**values)


def _primitives_demo(args: argparse.Namespace) -> int:
    from aerialswing.primitives import demo

    demo(n=args.n, seed=args.seed, threads=args.threads)
    return 0


def _add_primitives_demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--n", type=integer(1, MAX_CANDIDATES), default=5000,
                   help=f"number of candidates, 1 .. {MAX_CANDIDATES} (default 5000)")
    add_seed(p)
    add_threads(p)


def _plan(args: argparse.Namespace) -> int:
    from aerialswing.planning.command import run_plan

    return run_plan(ball=args.ball, start=args.start, candidates=args.candidates, seed=args.seed,
                    out=args.out, yaw=args.yaw, threads=args.threads,
                    hit_direction=args.hit_direction, arena=_arena(args.arena), as_json=args.json,
                    battery_voltage=args.battery_voltage)


def _add_hit_direction(p: argparse.ArgumentParser) -> None:
    add_vector(p, "--hit-direction", default=None,
               help="where the ball should go (default: horizontal, from the start to the ball)")


def _add_plan_args(p: argparse.ArgumentParser) -> None:
    add_vector(p, "--ball", required=True, help="ball position in m (world frame, z up)")
    add_vector(p, "--start", default=(0.0, 0.0, 1.5),
               help="robot CoG start position in m, hovering (default 0 0 1.5)")
    _add_hit_direction(p)
    p.add_argument("--candidates", type=integer(1, MAX_CANDIDATES), default=5000,
                   help=f"sampled candidates, 1 .. {MAX_CANDIDATES} (default 5000)")
    add_seed(p)
    p.add_argument("--yaw", type=yaw_float, default=None,
                   help="the start yaw in rad, hovering (default: chosen by the planner)")
    add_threads(p)
    p.add_argument("--out", default="out/plan", help="output folder for plan.json, plan.png")
    _add_arena_arg(p)
    add_battery_voltage(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON (default: aligned text)")


def _simulate(args: argparse.Namespace) -> int:
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen rendering
    if args.throw is not None:
        return _simulate_throw(args)
    from aerialswing.sim.command import SwingRequest, run_simulate

    swing = SwingRequest(args.ball, seed=args.seed, start=args.start, yaw=args.yaw,
                         hit_direction=args.hit_direction, arena=_arena(args.arena),
                         candidates=args.candidates, perturbation=_perturbation(args),
                         battery_voltage=args.battery_voltage)
    return run_simulate(swing, json_path=args.json, video_path=args.video, replay_path=args.replay,
                        camera=args.camera or "side", progress=not args.no_progress)


def _perturbation_flags_given(args: argparse.Namespace) -> list[str]:
    """The perturbation flags given on the command line (the thrown ball's commands have none)."""
    return [flag for flag in PERTURBATION_FLAGS if getattr(args, flag[2:].replace("-", "_"), None) is not None]


def _simulate_throw(args: argparse.Namespace) -> int:
    from aerialswing.sim.throw_command import run_simulate_throw

    for flag, value in (("--hit-direction", args.hit_direction), ("--arena", args.arena), ("--start", args.start),
                        ("--yaw", args.yaw), ("--candidates", args.candidates), ("--camera", args.camera)):
        if value is not None:
            raise ValueError(f"{flag}: not used with --throw (the thrown ball's robot starts hovering at 0 0 1.5)")
    if _perturbation_flags_given(args):
        raise ValueError(f"{', '.join(_perturbation_flags_given(args))}: not used with --throw "
                         "(the thrown ball is flown by the nominal robot)")
    return run_simulate_throw(throw=args.throw, drag_coefficient=args.drag_coefficient, seed=args.seed,
                              json_path=args.json, video_path=args.video, replay_path=args.replay,
                              progress=not args.no_progress, battery_voltage=args.battery_voltage)


def _sweep(args: argparse.Namespace) -> int:
    if args.throws:
        from aerialswing.sim.throw_command import run_sweep_throws

        if args.arena is not None:
            raise ValueError("--arena: not used with --throws (the throws' arena is the start +- 4 m)")
        if _perturbation_flags_given(args):
            raise ValueError(f"{', '.join(_perturbation_flags_given(args))}: not used with --throws "
                             "(the thrown balls are flown by the nominal robot)")
        return run_sweep_throws(n=args.n, seed=args.seed, json_path=args.json, progress=not args.no_progress,
                                workers=args.workers, ray_address=args.ray, battery_voltage=args.battery_voltage,
                                replay_dir=args.replay_dir)
    from aerialswing.sim.command import run_sweep

    return run_sweep(n=args.n, seed=args.seed, json_path=args.json, progress=not args.no_progress,
                     arena=_arena(args.arena), replay_dir=args.replay_dir, workers=args.workers,
                     ray_address=args.ray, perturbation=_perturbation(args),
                     battery_voltage=args.battery_voltage)


def _campaign(args: argparse.Namespace) -> int:
    from aerialswing.campaign.command import run_campaign

    return run_campaign(n=args.n, seed=args.seed, json_path=args.json, progress=not args.no_progress,
                        workers=args.workers, ray_address=args.ray, conditions=args.conditions)


def _add_workers_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=integer(1, 4096), default=None, metavar="N",
                   help="worker processes (default: all cores; not used with --ray); the results do not depend on it")
    p.add_argument("--ray", default=None, metavar="ADDRESS",
                   help="run each swing as a task on the Ray cluster at ADDRESS ('auto', 'HOST:6379', "
                        "'ray://HOST:10001', or 'local' for a new local instance); needs aerialswing[cluster]")


def _demo(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen rendering
    if args.throw:
        from aerialswing.sim.throw_command import run_demo_throw

        for flag, value in (("--ball", args.ball), ("--arena", args.arena), ("--camera", args.camera)):
            if value is not None:
                raise ValueError(f"{flag}: not used with --throw (the demo throw is fixed: sim.throw_command.DEMO_THROW)")
        return run_demo_throw(out=args.out, seed=args.seed, progress=not args.no_progress, video=not args.no_video,
                              battery_voltage=args.battery_voltage)
    from aerialswing.sim.command import DEMO_BALL, run_demo

    return run_demo(out=args.out, seed=args.seed, progress=not args.no_progress, ball=tuple(args.ball or DEMO_BALL),
                    video=not args.no_video, camera=args.camera or "side", arena=_arena(args.arena),
                    battery_voltage=args.battery_voltage)


def _replay(args: argparse.Namespace) -> int:
    from aerialswing.sim.command import run_replay

    return run_replay(run_file=args.run, out=args.out)


def _add_view_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--camera", choices=("side", "follow"), default=None,   # None: side (refused with --throw)
                   help="video camera: fixed beside the start-ball line (side, default) or following the robot")


def _add_demo_command(sub) -> None:
    p = sub.add_parser("demo", help="the main job: plan a swing, fly it in MuJoCo, hit the ball, recover; "
                                    "write metrics.json, plan.png, flight.png, replay.html, swing.mp4")
    p.add_argument("--out", default="out", help="output folder (default out)")
    add_vector(p, "--ball", default=None, help="ball position in m (default 1.8 0.6 1.6)")
    p.add_argument("--no-video", action="store_true", help="do not render swing.mp4")
    p.add_argument("--throw", action="store_true",
                   help="a thrown ball instead (the demo throw: tracked, predicted, replanned at 50 Hz); "
                        "writes the demo's files; plan.json and plan.png are the last plan the robot took")
    _add_view_args(p)
    add_seed(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_arena_arg(p)
    add_battery_voltage(p)
    p.set_defaults(func=_demo)


def _add_simulate_command(sub) -> None:
    p = sub.add_parser("simulate", help="plan and simulate one swing to a ball; print the metrics")
    target = p.add_mutually_exclusive_group(required=True)
    add_vector(target, "--ball", help="a hanging ball's position in m (world frame, z up; the robot starts "
                                      "hovering at 0 0 1.5)")
    target.add_argument("--throw", type=finite_float, nargs=6, default=None,
                        metavar=("X", "Y", "Z", "VX", "VY", "VZ"),
                        help="a thrown ball: launch position (m) and velocity (m/s), launched at t = 0.5 s; the "
                             "robot sees it through its tracker and replans at 50 Hz")
    p.add_argument("--drag-coefficient", type=finite_float, default=0.55, metavar="CD",
                   help="the thrown ball's true drag coefficient (default 0.55; the robot learns it)")
    _add_hit_direction(p)
    add_seed(p)
    p.add_argument("--json", default=None, metavar="PATH", help="write the metrics as JSON")
    p.add_argument("--video", default=None, metavar="PATH", help="render the flight to an MP4")
    p.add_argument("--replay", default=None, metavar="PATH",
                   help="write the interactive 3D replay (HTML) and its run file PATH-stem.run.json")
    add_vector(p, "--start", default=None,
               help="robot CoG start position in m, hovering (default 0 0 1.5)")
    p.add_argument("--yaw", type=yaw_float, default=None, metavar="PSI",
                   help="the start yaw in rad, hovering (default: chosen by the planner)")
    p.add_argument("--candidates", type=integer(1, MAX_CANDIDATES), default=None, metavar="N",
                   help=f"sampled candidates, 1 .. {MAX_CANDIDATES} (default: the planner's)")
    _add_view_args(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_arena_arg(p)
    _add_perturbation_args(p)
    add_battery_voltage(p)
    p.set_defaults(func=_simulate)


def _add_sweep_command(sub) -> None:
    p = sub.add_parser("sweep", help="simulate swings to random balls in the working envelope; "
                                     "print a table and hit/crash/recovery rates")
    p.add_argument("--n", type=integer(1, MAX_SWEEP), default=50,
                   help=f"number of balls, 1 .. {MAX_SWEEP} (default 50)")
    p.add_argument("--throws", action="store_true",
                   help="thrown balls from the throw envelope (sim.sample_throws) instead of hanging ones")
    add_seed(p)
    p.add_argument("--json", default=None, metavar="PATH", help="write rows and aggregates as JSON")
    p.add_argument("--replay-dir", default=None, metavar="DIR",
                   help="write an interactive replay (swing_NNN.html + .run.json) per planned swing; "
                        "with --throws, throw_NNN.html per throw the robot planned")
    _add_workers_args(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_arena_arg(p)
    _add_perturbation_args(p)
    add_battery_voltage(p)
    p.set_defaults(func=_sweep)


def _add_campaign_command(sub) -> None:
    p = sub.add_parser("campaign", help="the robustness campaign: the sweep's balls under a fixed table of "
                                        "perturbations; hit, crash, recovered and abort rates per condition")
    p.add_argument("--n", type=integer(1, MAX_SWEEP), default=50,
                   help=f"balls per condition, 1 .. {MAX_SWEEP} (default 50)")
    add_seed(p)
    p.add_argument("--json", default=None, metavar="PATH", help="write the table and every row as JSON")
    p.add_argument("--conditions", nargs="+", default=None, metavar="NAME",
                   help="run only these conditions of the table (default: all)")
    _add_workers_args(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_campaign)


def _add_replay_command(sub) -> None:
    p = sub.add_parser("replay", help="rebuild the interactive 3D replay (HTML) from a saved run file")
    p.add_argument("run", metavar="RUN.json",
                   help="a run file written by demo, simulate --replay or sweep --replay-dir")
    p.add_argument("--out", default=None, metavar="PATH", help="the HTML to write (default: beside RUN.json)")
    p.set_defaults(func=_replay)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="aerialswing", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"aerialswing {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="on an internal error, show the traceback instead of one line")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_demo_command(sub)
    _add_simulate_command(sub)
    _add_sweep_command(sub)
    _add_campaign_command(sub)
    _add_replay_command(sub)
    p = sub.add_parser("primitives-demo",
                       help="plan a batch of random primitives toward a point and check them")
    _add_primitives_demo_args(p)
    p.set_defaults(func=_primitives_demo)
    p = sub.add_parser("plan", help="plan a tennis swing to a ball; write plan.json and plan.png")
    _add_plan_args(p)
    p.set_defaults(func=_plan)
    for command in sub.choices.values():   # --debug also after the command name
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                             help="on an internal error, show the traceback")
        accept_negative_exponents(command)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    return run_guarded(args.command, args.func, args, debug=args.debug)
