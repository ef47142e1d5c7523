"""``aerialswing simulate`` / ``sweep`` / ``demo`` / ``replay``: run the closed-loop swing, print and
write results.

Exit status (``cli_support``): 0 on success; bad input raises ValueError / ``ScenarioError``
(exit 2), a valid scenario without a feasible swing ``NoFeasibleSwing`` (exit 3), both with a
one-line message on stderr. Output paths are checked before the simulation starts.
"""

from __future__ import annotations

import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aerialswing.cli_support import output_file, output_folder
from aerialswing.sizes import MAX_SWEEP
from aerialswing.sim.record import json_default as _json_default
from aerialswing.textsummary import aligned_lines, fmt

METRIC_KEYS = ("hit", "contact_offset_m", "racket_speed_mps", "ball_speed_mps", "ball_direction_error_deg",
               "ball_launch_speed_mps", "ball_launch_direction_error_deg",
               "crashed", "recovered", "recovery_time_s", "max_tilt_deg", "max_yaw_error_deg",
               "rotor_saturation_s", "time_to_hit_s", "excursion_m", "racket_joint_speed_radps",
               "max_yaw_excursion_deg", "final_yaw_error_deg", "tracking_rms_m",
               "aborted", "abort_reason", "abort_time_s", "supervisor_max_tracking_error_m",
               "supervisor_max_tilt_deg", "supervisor_max_saturation_run_s", "supervisor_max_attitude_error_deg",
               "supervisor_max_attitude_error_run_s", "planning_ms", "sim_realtime_factor")


def _gl_default() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")


def _progress_bar(total: float, desc: str, enabled: bool = True):
    """A tqdm bar over simulated seconds; returns (callback, close)."""
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=round(total, 1), desc=desc, unit="sim s", leave=False, file=sys.stderr, mininterval=0.25,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]")

    def update(t, _total):
        step = round(min(t, bar.total), 1) - bar.n
        if step > 0:
            bar.update(step)

    return update, bar.close


_fmt = fmt


def summary_lines(metrics: dict) -> list[str]:
    return aligned_lines(metrics, METRIC_KEYS)


def _write_json(path, data) -> None:
    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, default=_json_default) + "\n")


def _estimated_duration(plan, settle: float) -> float:
    return float(plan.duration) + settle


@dataclass(frozen=True)
class SwingRequest:
    """One swing to plan and fly (``run_one``): the ball (m, world frame), the seed, the start
    (default ``scenario.DEFAULT_START``), the start yaw (default: the planner's choice), the
    hit direction and the arena (default: the planner's), the sampled candidates (default: the
    planner's), the simulated robot's perturbation (default: none) and the battery voltage (V,
    default the full battery: the robot measures it; the plan and the flight use it). Plain
    values: ``run_one`` checks them (``ScenarioError`` naming the option)."""
    ball: object
    seed: int = 0
    start: object = None
    yaw: float | None = None
    hit_direction: object = None
    arena: object = None
    candidates: int | None = None
    perturbation: object = None
    battery_voltage: float | None = None


def run_one(swing: SwingRequest, *, progress: bool, frame_rate: float = 0.0, diagnostics=None):
    """Plan and simulate ``swing``, with ``frame_rate`` video frames a second (0: none) and the
    planner's ``diagnostics``. Returns ``(robot model, SwingRun)``; ``NoFeasibleSwing`` if the
    planner finds no swing."""
    from aerialswing.cli_support import robot_model
    from aerialswing.sim.scenario import simulate_swing

    start, ball = _checked(swing)
    model = robot_model(swing.battery_voltage)
    plan = _plan_one(swing, model, start, ball, diagnostics)
    cfg = _run_config(swing, plan, frame_rate)
    callback, close = _progress_bar(_estimated_duration(plan, cfg.settle_time), "simulating", progress)
    try:
        run = simulate_swing(ball, seed=swing.seed, start_position=start, robot_model=model, plan=plan,
                             run_config=cfg, frame_rate=frame_rate, progress=callback)
    finally:
        close()
    return model, run


def _checked(swing: SwingRequest) -> tuple:
    """(start, ball) of ``swing`` as arrays; ``ScenarioError`` for a bad start, ball, yaw or
    candidate count."""
    from aerialswing.planning.problem import yaw
    from aerialswing.sim.scenario import DEFAULT_START, ScenarioError, validate_ball

    start = validate_start(DEFAULT_START if swing.start is None else swing.start)
    ball = validate_ball(swing.ball, start)
    if swing.yaw is not None:
        try:
            yaw("--yaw", swing.yaw)
        except ValueError as error:
            raise ScenarioError(str(error)) from None
    if swing.candidates is not None and swing.candidates < 1:
        raise ScenarioError(f"--candidates must be >= 1, got {swing.candidates}")
    return start, ball


def _plan_one(swing: SwingRequest, model, start, ball, diagnostics):
    """The swing's plan; ``NoFeasibleSwing`` naming what blocked it."""
    from aerialswing.planning import plan_swing
    from aerialswing.sim.scenario import NoFeasibleSwing

    kwargs = {"seed": swing.seed, "start_yaw": swing.yaw, "diagnostics": diagnostics,
              "hit_direction": swing.hit_direction, "arena": swing.arena}
    if swing.candidates is not None:
        kwargs["candidates"] = swing.candidates
    plan = plan_swing(model, start, ball, **kwargs)
    if plan.status != "ok":
        raise NoFeasibleSwing(f"no feasible swing to the ball at {tuple(float(x) for x in ball)}: blocked by "
                              f"{plan.status!r}" + (f" ({plan.message})" if plan.message else ""))
    return plan


def _run_config(swing: SwingRequest, plan, frame_rate: float):
    """The flight's ``RunConfig``: the swing's seed and perturbation; with frames, 4x slow motion
    (120 frames/s played at 30) for 0.3 s either side of the planned hit."""
    from aerialswing.sim.runner import RunConfig

    perturbation = swing.perturbation
    cfg = RunConfig(seed=swing.seed) if perturbation is None else RunConfig(seed=swing.seed,
                                                                             perturbation=perturbation)
    if frame_rate:
        cfg.slow_motion_window = _slow_window(plan)
        cfg.slow_motion_rate = 4 * frame_rate
    return cfg


def validate_start(start) -> np.ndarray:
    from aerialswing.planning.problem import start_above_floor
    from aerialswing.sim.scenario import ScenarioError

    try:
        s = np.asarray(start, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ScenarioError(f"--start must be 3 numbers, got {start!r}") from None
    if not np.all(np.isfinite(s)):
        raise ScenarioError(f"--start must be finite, got {tuple(float(x) for x in s)}")
    try:
        return start_above_floor("--start", s)
    except ValueError as error:
        raise ScenarioError(str(error)) from None


def run_simulate(swing: SwingRequest, *, json_path=None, video_path=None, replay_path=None, camera="side",
                 progress=True) -> int:
    """``aerialswing simulate --ball``: plan and fly ``swing``, print its metrics, write the
    outputs asked for (checked, with the scenario and the battery voltage, before any work)."""
    if video_path:
        _gl_default()  # before anything imports mujoco: the GL backend is chosen at import
    from aerialswing.cli_support import robot_model
    from aerialswing.planning.command import check_scenario
    from aerialswing.sim.scenario import DEFAULT_START

    check_scenario(swing.ball, DEFAULT_START if swing.start is None else swing.start, swing.hit_direction)
    robot_model(swing.battery_voltage)   # a bad --battery-voltage before any work
    json_path, video_path = output_file("--json", json_path), output_file("--video", video_path)
    replay_path = output_file("--replay", replay_path)
    _distinct_outputs(json_path, video_path, replay_path)
    diagnostics: dict | None = {} if replay_path else None
    model, run = run_one(swing, progress=progress, diagnostics=diagnostics,
                         frame_rate=30.0 if video_path or replay_path else 0.0)
    print(_simulated_header(swing))
    print("\n".join(summary_lines(run.metrics)))
    if json_path:
        _write_json(json_path, run.metrics)
        print(f"  metrics -> {json_path}")
    if video_path:
        _render(run, video_path, progress, camera=camera)
    if replay_path:
        _write_replay(run, model, diagnostics, replay_path)
    return 0


def _simulated_header(swing: SwingRequest) -> str:
    """The line above the metrics: the ball, the start (if given), the seed, the perturbation."""
    start, perturbation = swing.start, swing.perturbation
    where = "" if start is None else f" from {tuple(round(float(x), 3) for x in start)}"
    flown = "" if perturbation is None or perturbation.is_nominal else f", perturbed: {perturbation.describe()}"
    return (f"simulated swing to the ball at {tuple(round(float(x), 3) for x in swing.ball)}{where} "
            f"(seed {swing.seed}{flown}):")


def _distinct_outputs(json_path, video_path, replay_path) -> None:
    """No two outputs of one run are the same file (``--json a.run.json --replay a.html``: the
    metrics and the replay's run file overwrote each other, and the replay could not load)."""
    from aerialswing.cli_support import BadOutput

    named = [("--json", json_path), ("--video", video_path), ("--replay", replay_path)]
    if replay_path:
        named.append(("--replay's run file", run_path_for(replay_path)))
    seen: dict = {}
    for flag, path in named:
        if not path:
            continue
        key = Path(path).resolve()
        if key in seen:
            raise BadOutput(f"{flag}: {str(path)!r} is also the {seen[key]} output; give another path")
        seen[key] = flag


def run_path_for(replay_path) -> Path:
    """Where the run file of the replay ``replay_path`` goes: ``NAME.run.json`` beside it."""
    replay_path = Path(replay_path)
    return replay_path.with_name(replay_path.stem + ".run.json")


def _write_replay(run, model, diagnostics, replay_path, *, quiet: bool = False) -> Path:
    from aerialswing.sim.record import record_run

    record = record_run(run, model, diagnostics, slow_motion_window=_slow_window(run.plan))
    return save_replay(record, replay_path, quiet=quiet)


def save_replay(record, replay_path, *, quiet: bool = False) -> Path:
    """``record`` (a ``sim.record.RunRecord``) as its run file (``run_path_for``) and the replay
    HTML at ``replay_path``; a line saying where, unless ``quiet``."""
    from aerialswing.viz.replay import write_replay

    run_file = record.save(run_path_for(replay_path))
    path = write_replay(record, replay_path)
    if not quiet:
        print(f"  replay  -> {path} (open in a browser; run file {run_file}, rebuild: aerialswing replay {run_file})")
    return path


def _slow_window(plan, start: float = 0.0):
    """The video's 4x slow motion: 0.3 s either side of the planned hit (``start``: when the
    plan took effect on the simulation clock)."""
    return (start + plan.hit_time - 0.3, start + plan.hit_time + 0.3)


def run_replay(*, run_file, out=None) -> int:
    """``aerialswing replay RUN.json``: rebuild the replay HTML from a saved run (exit 2 if unreadable)."""
    from aerialswing.sim.record import RunRecord
    from aerialswing.viz.replay import write_replay

    run_file = Path(run_file)
    if out is None:
        name = run_file.name[:-len(".run.json")] if run_file.name.endswith(".run.json") else run_file.stem
        out = run_file.with_name(name + ".html")
    out = output_file("--out", out)       # before the work, as every command's output (exit 2)
    record = RunRecord.load(run_file)    # ValueError naming the field: exit 2 (cli_support)
    path = write_replay(record, out)
    print(f"replay -> {path} ({len(record.time)} frames, {record.time[-1]:.2f} s)")
    return 0


VIDEO_SIZE = (1024, 576)   # px: legible overlay text; software GL render time grows with the pixel count


def _render(run, video_path, progress: bool, camera: str = "side") -> Path | None:
    from aerialswing.viz.video import follow_camera, overlay_lines, render_video, side_camera

    frames = run.result.frames
    m = run.metrics
    hit_time = m.get("contact_time_s") if m.get("hit") else None
    overlay = overlay_lines(run.plan, [t for t, _ in frames], slow_motion_window=_slow_window(run.plan),
                            hit_time=hit_time, racket_speed=m.get("racket_speed_mps"))
    if camera == "follow":
        view = follow_camera(run.sim, run.plan)
    else:
        view = side_camera(run.sim, frames, contact_time=m.get("contact_time_s"), width=VIDEO_SIZE[0],
                           height=VIDEO_SIZE[1])
    path = render_video(run.sim, frames, video_path, view=view, width=VIDEO_SIZE[0], height=VIDEO_SIZE[1],
                        progress=progress, overlay=overlay)
    if path is not None:
        print(f"  video   -> {path} ({len(frames)} frames, {camera} camera, MUJOCO_GL={os.environ.get('MUJOCO_GL')}, "
              "4x slow motion around the hit)")
    return path


# Wall-clock measurements of a swing: in the sweep's JSON they go to "timing", apart from the
# results, which are the same for the same seed on any number of workers (docs/simulation.md §9).
TIMING_KEYS = ("planning_ms", "sim_realtime_factor")


def _sweep_line(row: dict) -> str:
    ball = row["ball_position"]
    off = row.get("contact_offset_m")
    return (f"{row['index']:3d} {ball[0]:7.2f} {ball[1]:6.2f} {ball[2]:5.2f} {row['status']:>14} "
            f"{_fmt(row.get('hit')):>4} {_fmt(row.get('racket_speed_mps')):>6} "
            f"{_fmt(row.get('ball_speed_mps')):>6} {_fmt(row.get('ball_direction_error_deg')):>5} "
            f"{_fmt(row.get('ball_launch_direction_error_deg')):>7} "
            f"{_fmt(off * 100 if off is not None else None):>6} {_fmt(row.get('crashed')):>5} "
            f"{_fmt(row.get('recovered')):>5} {_fmt(row.get('recovery_time_s')):>5} "
            f"{_fmt(row.get('max_tilt_deg')):>5} {_fmt(row.get('sim_realtime_factor')):>5}")


def _workers_text(k: int) -> str:
    return "1 worker (this process)" if k == 1 else f"{k} worker processes"


def _split_timing(rows: list[dict]) -> tuple[list[dict], list[dict]]:
    """(results without the TIMING_KEYS, per-row timing records)."""
    results = [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in rows]
    timing = [{"index": r["index"], **{k: r.get(k) for k in TIMING_KEYS}} for r in rows]
    return results, timing


def run_sweep(*, n=50, seed=0, json_path=None, progress=True, workers=None, ray_address=None,
              replay_dir=None, arena=None, perturbation=None, battery_voltage=None) -> int:
    from aerialswing.campaign import default_workers, run_command_jobs, run_swing_job, sweep_jobs
    from aerialswing.cli_support import robot_model
    from aerialswing.primitives._validate import integer
    from aerialswing.sim.scenario import aggregate

    n = integer("--n", n, minimum=1, maximum=MAX_SWEEP)
    seed = integer("--seed", seed, minimum=0)
    robot_model(battery_voltage)   # a bad --battery-voltage before any work
    json_path = output_file("--json", json_path)
    if replay_dir is not None:
        replay_dir = output_folder("--replay-dir", replay_dir)
    jobs = sweep_jobs(n, seed, arena=arena, replay_dir=replay_dir, perturbation=perturbation,
                      battery_voltage=battery_voltage)
    rows, wall = run_command_jobs(run_swing_job, jobs, workers=workers, ray_address=ray_address,
                                  progress=progress, desc="sweep")
    header = (f"{'#':>3} {'ball x':>7} {'y':>6} {'z':>5} {'status':>14} {'hit':>4} {'v_rkt':>6} {'v_ball':>6} "
              f"{'dir°':>5} {'launch°':>7} {'off cm':>6} {'crash':>5} {'recov':>5} {'t_rec':>5} {'tilt°':>5} {'rtf':>5}")
    results, timing = _split_timing(rows)
    agg = aggregate(results)
    agg["seed"] = seed
    if perturbation is not None and not perturbation.is_nominal:
        agg["perturbation"] = perturbation.as_dict()
    print("\n".join([header] + [_sweep_line(r) for r in rows]))
    used = "ray " + ray_address if ray_address is not None else _workers_text(min(workers or default_workers(), n))
    print(f"\n{n} balls (seed {seed}): planned {agg['planned']}/{n}, hit rate {agg['hit_rate']:.0%}, "
          f"crash rate {agg['crash_rate']:.0%}, recovery rate {agg['recovery_rate']:.0%}, racket speed at the hit "
          f"median {_fmt(agg['racket_speed_median_mps'])} m/s, min {_fmt(agg['racket_speed_min_mps'])} m/s, "
          f"ball speed median {_fmt(agg['ball_speed_median_mps'])} m/s; {wall:.1f} s on {used}")
    if json_path:
        rtfs = [t["sim_realtime_factor"] for t in timing if t["sim_realtime_factor"]]
        _write_json(json_path, {"aggregate": agg, "rows": results,
                                "timing": {"backend": used, "wall_s": wall, "swings_per_s": n / wall,
                                           "sim_realtime_factor_median": float(np.median(rtfs)) if rtfs else None,
                                           "rows": timing}})
        print(f"results -> {json_path}")
    if replay_dir:
        print(f"replays -> {replay_dir}/swing_NNN.html (one per planned swing)")
    return 0


DEMO_BALL = (1.8, 0.6, 1.6)


def run_demo(*, out="out", seed=0, ball=DEMO_BALL, progress=True, video=True, camera="side", arena=None,
             battery_voltage=None) -> int:
    _gl_default()  # before anything imports mujoco: the GL backend is chosen at import
    from aerialswing.planning.figure import figure_data
    from aerialswing.viz.flight import plot_flight
    from aerialswing.viz.plan_plot import plot_plan

    from aerialswing.cli_support import robot_model

    _gl_default()
    robot_model(battery_voltage)   # a bad --battery-voltage before any work
    folder = output_folder("--out", out)
    diagnostics: dict = {}
    print(f"aerialswing demo: robot hovering at (0, 0, 1.5) m, ball at {tuple(float(x) for x in ball)} m")
    model, run = run_one(SwingRequest(ball, seed=seed, arena=arena, battery_voltage=battery_voltage),
                         progress=progress, frame_rate=30.0, diagnostics=diagnostics)
    m = run.metrics
    _write_json(folder / "metrics.json", m)
    (folder / "plan.json").write_text(run.plan.to_json(indent=1))
    plot_plan(folder / "plan.png", **figure_data(model, run.plan, diagnostics))
    res = run.result
    names = list(model.joint_names)
    plot_flight(res.log, folder / "flight.png", thrust_range=res.thrust_range, contact_time=m.get("contact_time_s"),
                hit=bool(m.get("hit")), joint_names=names, racket_joint=run.plan.racket_joint,
                title=f"closed-loop swing (MuJoCo): hit={m['hit']}, racket {_fmt(m.get('racket_speed_mps'))} m/s, "
                      f"ball {_fmt(m.get('ball_speed_mps'))} m/s")
    plan = run.plan
    print(f"plan: {plan.status} in {m['planning_ms']:.1f} ms, hit at t = {plan.hit_time:.2f} s, "
          f"planned racket speed {m['planned_racket_speed_mps']:.2f} m/s, recovery ends at t = {plan.duration:.2f} s")
    print("simulation (MuJoCo, 2 kHz physics, 500 Hz control, noisy estimate):")
    print("\n".join(summary_lines(m)))
    replay = _write_replay(run, model, diagnostics, folder / "replay.html", quiet=True)
    rendered = _render(run, folder / "swing.mp4", progress, camera=camera) if video else None
    written = ["metrics.json", "plan.json", "plan.png", "flight.png", replay.name, run_path_for(replay).name]
    written += ["swing.mp4"] if rendered else []
    print(f"wrote {', '.join(str(folder / w) for w in written)}")
    return 0
