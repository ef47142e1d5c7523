"""``aerialswing simulate`` / ``sweep`` / ``demo``: run the closed-loop swing, print and write results.

Exit status: 0 on success, 2 for bad input or an infeasible scenario (with a message on stderr).
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

import numpy as np

METRIC_KEYS = ("hit", "contact_offset_m", "racket_speed_mps", "ball_speed_mps", "ball_direction_error_deg",
               "ball_launch_speed_mps", "ball_launch_direction_error_deg",
               "crashed", "recovered", "recovery_time_s", "max_tilt_deg", "max_yaw_error_deg",
               "rotor_saturation_s", "tracking_rms_m", "planning_ms", "sim_realtime_factor")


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


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)


def summary_lines(metrics: dict) -> list[str]:
    return [f"  {k:32s} {_fmt(metrics.get(k))}" for k in METRIC_KEYS]


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def _write_json(path, data) -> None:
    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, default=_json_default) + "\n")


def _error(command: str, error: Exception) -> int:
    print(f"aerialswing {command}: {error}", file=sys.stderr)
    return 2


def _estimated_duration(plan, settle: float) -> float:
    return float(plan.duration) + settle


def run_one(ball, *, seed: int, progress: bool, frame_rate: float = 0.0, diagnostics=None, candidates=None):
    from aerialswing.planning import plan_swing
    from aerialswing.robot import load_hydrus
    from aerialswing.sim.runner import RunConfig
    from aerialswing.sim.scenario import DEFAULT_START, ScenarioError, simulate_swing, validate_ball

    ball = validate_ball(ball)
    model = load_hydrus()
    kwargs = {"seed": seed, "start_yaw": None, "diagnostics": diagnostics}
    if candidates is not None:
        kwargs["candidates"] = candidates
    plan = plan_swing(model, DEFAULT_START, ball, **kwargs)
    if plan.status != "ok":
        raise ScenarioError(f"no feasible swing to the ball at {tuple(float(x) for x in ball)}: blocked by "
                            f"{plan.status!r}" + (f" ({plan.message})" if plan.message else ""))
    cfg = RunConfig(seed=seed)
    if frame_rate:
        # 4x slow motion (120 frames/s played at 30) for 0.3 s either side of the planned hit
        cfg.slow_motion_window = (plan.hit_time - 0.3, plan.hit_time + 0.3)
        cfg.slow_motion_rate = 4 * frame_rate
    callback, close = _progress_bar(_estimated_duration(plan, cfg.settle_time), "simulating", progress)
    try:
        run = simulate_swing(ball, seed=seed, robot_model=model, plan=plan, run_config=cfg,
                             frame_rate=frame_rate, progress=callback)
    finally:
        close()
    return model, run


def run_simulate(*, ball, seed=0, json_path=None, video_path=None, progress=True) -> int:
    if video_path:
        _gl_default()  # before anything imports mujoco: the GL backend is chosen at import
    from aerialswing.sim.scenario import ScenarioError

    try:
        _, run = run_one(ball, seed=seed, progress=progress, frame_rate=30.0 if video_path else 0.0)
    except (ScenarioError, ValueError) as error:
        return _error("simulate", error)
    print(f"simulated swing to the ball at {tuple(round(float(x), 3) for x in ball)} (seed {seed}):")
    print("\n".join(summary_lines(run.metrics)))
    if json_path:
        _write_json(json_path, run.metrics)
        print(f"  metrics -> {json_path}")
    if video_path:
        _render(run, video_path, progress)
    return 0


def _render(run, video_path, progress: bool) -> Path | None:
    from aerialswing.viz.video import render_video

    ball = np.asarray(run.metrics["ball_position"])
    start = np.asarray(run.plan.sample(0.0).cog_position)
    end = np.asarray(run.plan.sample(run.plan.duration + 10.0).cog_position)
    pts = np.array([start, ball, end])
    look = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    d = ball[:2] - start[:2]
    span = float(np.max(np.linalg.norm(pts[:, None, :2] - pts[None, :, :2], axis=2))) + 1.2
    # from behind-left of the swing, 50 deg off the start->ball line: the racket face is visible
    azimuth = math.degrees(math.atan2(d[1], d[0])) + 50.0
    path = render_video(run.sim, run.result.frames, video_path, look_at=look, span=span, azimuth=azimuth,
                        width=856, height=480, progress=progress, track_body=run.sim.base_body, distance=3.4)
    if path is not None:
        print(f"  video   -> {path} ({len(run.result.frames)} frames, MUJOCO_GL={os.environ.get('MUJOCO_GL')}, "
              "4x slow motion around the hit)")
    return path


def run_sweep(*, n=50, seed=0, json_path=None, progress=True) -> int:
    from tqdm import tqdm

    from aerialswing.sim.scenario import ScenarioError, aggregate, sample_envelope

    if n < 1:
        return _error("sweep", ValueError(f"--n must be >= 1, got {n}"))
    balls = sample_envelope(n, seed)
    rows = []
    header = (f"{'#':>3} {'ball x':>7} {'y':>6} {'z':>5} {'status':>14} {'hit':>4} {'v_rkt':>6} {'v_ball':>6} "
              f"{'dir°':>5} {'launch°':>7} {'off cm':>6} {'crash':>5} {'recov':>5} {'t_rec':>5} {'tilt°':>5} {'rtf':>5}")
    lines = [header]
    it = tqdm(list(enumerate(balls)), desc="sweep", unit="swing", file=sys.stderr, disable=not progress, leave=False)
    for i, ball in it:
        row = {"index": i, "ball_position": [float(x) for x in ball], "seed": seed + i}
        try:
            _, run = run_one(ball, seed=seed + i, progress=False)
            row.update(status="ok", **{k: run.metrics.get(k) for k in METRIC_KEYS})
            row["contact_time_s"] = run.metrics.get("contact_time_s")
        except ScenarioError as error:
            row.update(status="infeasible", message=str(error), hit=False, crashed=False, recovered=False)
        rows.append(row)
        off = row.get("contact_offset_m")
        lines.append(f"{i:3d} {ball[0]:7.2f} {ball[1]:6.2f} {ball[2]:5.2f} {row['status']:>14} "
                     f"{_fmt(row.get('hit')):>4} {_fmt(row.get('racket_speed_mps')):>6} "
                     f"{_fmt(row.get('ball_speed_mps')):>6} {_fmt(row.get('ball_direction_error_deg')):>5} "
                     f"{_fmt(row.get('ball_launch_direction_error_deg')):>7} "
                     f"{_fmt(off * 100 if off is not None else None):>6} {_fmt(row.get('crashed')):>5} "
                     f"{_fmt(row.get('recovered')):>5} {_fmt(row.get('recovery_time_s')):>5} "
                     f"{_fmt(row.get('max_tilt_deg')):>5} {_fmt(row.get('sim_realtime_factor')):>5}")
    agg = aggregate(rows)
    agg["seed"] = seed
    print("\n".join(lines))
    print(f"\n{n} balls (seed {seed}): planned {agg['planned']}/{n}, hit rate {agg['hit_rate']:.0%}, "
          f"crash rate {agg['crash_rate']:.0%}, recovery rate {agg['recovery_rate']:.0%}, racket speed at the hit "
          f"median {_fmt(agg['racket_speed_median_mps'])} m/s, min {_fmt(agg['racket_speed_min_mps'])} m/s, "
          f"ball speed median {_fmt(agg['ball_speed_median_mps'])} m/s")
    if json_path:
        _write_json(json_path, {"aggregate": agg, "rows": rows})
        print(f"results -> {json_path}")
    return 0


DEMO_BALL = (1.8, 0.6, 1.6)


def run_demo(*, out="out", seed=0, ball=DEMO_BALL, progress=True) -> int:
    _gl_default()  # before anything imports mujoco: the GL backend is chosen at import
    from aerialswing.planning.figure import figure_data
    from aerialswing.sim.scenario import ScenarioError
    from aerialswing.viz.flight import plot_flight
    from aerialswing.viz.plan_plot import plot_plan

    _gl_default()
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    diagnostics: dict = {}
    print(f"aerialswing demo: robot hovering at (0, 0, 1.5) m, ball at {ball} m")
    try:
        model, run = run_one(ball, seed=seed, progress=progress, frame_rate=30.0, diagnostics=diagnostics)
    except (ScenarioError, ValueError) as error:
        return _error("demo", error)
    m = run.metrics
    _write_json(folder / "metrics.json", m)
    (folder / "plan.json").write_text(run.plan.to_json(indent=1))
    plot_plan(folder / "plan.png", **figure_data(model, run.plan, diagnostics))
    res = run.result
    names = list(model.joint_names)
    plot_flight(res.log, folder / "flight.png", thrust_range=res.thrust_range, contact_time=m.get("contact_time_s"),
                hit=bool(m.get("hit")), joint_names=names,
                title=f"closed-loop swing (MuJoCo): hit={m['hit']}, racket {_fmt(m.get('racket_speed_mps'))} m/s, "
                      f"ball {_fmt(m.get('ball_speed_mps'))} m/s")
    plan = run.plan
    print(f"plan: {plan.status} in {m['planning_ms']:.1f} ms, hit at t = {plan.hit_time:.2f} s, "
          f"planned racket speed {m['planned_racket_speed_mps']:.2f} m/s, recovery ends at t = {plan.duration:.2f} s")
    print("simulation (MuJoCo, 2 kHz physics, 500 Hz control, noisy estimate):")
    print("\n".join(summary_lines(m)))
    video = _render(run, folder / "swing.mp4", progress)
    written = ["metrics.json", "plan.json", "plan.png", "flight.png"] + (["swing.mp4"] if video else [])
    print(f"wrote {', '.join(str(folder / w) for w in written)}")
    return 0
