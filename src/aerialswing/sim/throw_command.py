"""``aerialswing simulate --throw`` / ``sweep --throws`` / ``demo --throw``: the thrown ball
(issue 13) from the command line; the sweep's job is one plain function (:func:`run_throw_job`)
for the in-process loop, the process pool and Ray alike (``campaign.run_jobs``).

Exit status as the fixed ball's commands (``sim.command``): 0 on success, 2 for bad input. A
throw the robot cannot hit is a result (``hit`` false, the robot hovering), not an error.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aerialswing.cli_support import output_file, output_folder
from aerialswing.sizes import MAX_SWEEP
from aerialswing.robot import load_hydrus
from aerialswing.sim.command import METRIC_KEYS, _fmt, _write_json, aligned_lines
from aerialswing.sim.throw import simulate_throw
from aerialswing.sim.throws import DEFAULT_START, sample_throws

THROW_KEYS = ("replans", "plan_switches", "plans_kept", "replan_ms_p50", "replan_ms_p99", "predict_ms_p50",
              "first_plan_s",
              "prediction_error_at_hit_m", "observations_rejected", "drag_coefficient_true")
TIMING_KEYS = ("replan_ms_p50", "replan_ms_p99", "predict_ms_p50", "sim_realtime_factor")

#: the demo's throw: throw 3 of the envelope's ``sample_throws(6, 0)`` (launcher 7.1 m away, aimed
#: 1.2 m from the start at 1.8 m height, 1.29 s after the launch; C_d 0.63): one the robot hits
DEMO_THROW = (6, 0, 3)


@dataclass(frozen=True)
class ThrowJob:
    """One throw of a sweep: ``index``, the seed of its tracker, estimator and planner, the
    launch (m, m/s), the true drag coefficient, the aimed flight time (s) and the battery (V)."""

    index: int
    seed: int
    launch_position: tuple
    launch_velocity: tuple
    drag_coefficient: float
    flight_time: float
    battery_voltage: float | None = None
    replay: str | None = None           # write this throw's replay (HTML and run file) here


def throw_jobs(n: int, seed: int, *, battery_voltage=None, replay_dir=None) -> list[ThrowJob]:
    """The jobs of ``sweep --throws --n n --seed seed``: ``sample_throws(n, seed)``, job ``i``
    with seed ``seed * 1000 + i``; with ``replay_dir``, each writes ``throw_NNN.html`` there."""
    return [ThrowJob(i, seed * 1000 + i, tuple(map(float, t.launch_position)), tuple(map(float, t.launch_velocity)),
                     float(t.drag_coefficient), float(t.flight_time),
                     None if battery_voltage is None else float(battery_voltage),
                     None if replay_dir is None else str(Path(replay_dir) / f"throw_{i:03d}.html"))
            for i, t in enumerate(sample_throws(n, seed))]


def _model(battery_voltage):
    return load_hydrus() if battery_voltage is None else load_hydrus(battery_voltage=battery_voltage)


def run_throw_job(job: ThrowJob) -> dict:
    """Fly one throw; the row of the sweep's table and JSON (plain data); ``replay``: the
    replay written (None when the robot never took a plan), with ``job.replay``. Recording the
    frames for it changes nothing else in the row."""
    model = _model(job.battery_voltage)
    run = simulate_throw(job.launch_position, job.launch_velocity, seed=job.seed,
                         drag_coefficient=job.drag_coefficient, aim_time=job.flight_time,
                         robot_model=model, frame_rate=30.0 if job.replay else 0.0)
    row = {"index": job.index, "seed": job.seed, "launch_position": list(job.launch_position),
           "launch_velocity": list(job.launch_velocity), "flight_time_s": job.flight_time,
           "status": "ok" if run.plan is not None else "no_plan"}
    row.update({k: run.metrics.get(k) for k in METRIC_KEYS + THROW_KEYS})
    row["contact_time_s"] = run.metrics.get("contact_time_s")
    if job.replay:
        path = _write_throw_replay(run, model, job.replay, quiet=True)
        row["replay"] = None if path is None else str(path)
    return row


def throw_aggregate(rows: list[dict]) -> dict:
    """The fixed ball's aggregate (``sim.scenario.aggregate``) with the throws' figures; results
    only (the same rows give the same aggregate on any machine: the replanner's latency is a
    fixed budget, so no result depends on the wall clock)."""
    from aerialswing.sim.scenario import aggregate

    agg = aggregate(rows)
    agg["planned"] = sum(1 for r in rows if r.get("plan_switches"))
    agg["replans_total"] = int(sum(r.get("replans") or 0 for r in rows))
    for key in ("first_plan_s", "prediction_error_at_hit_m"):
        values = [r[key] for r in rows if r.get(key) is not None]
        agg[f"{key}_median"] = float(np.median(values)) if values else None
    agg["observations_rejected_total"] = int(sum(r.get("observations_rejected") or 0 for r in rows))
    return agg


def timing_aggregate(rows: list[dict]) -> dict:
    """The wall-clock figures over the rows: each run's replan p99 (median and largest), its
    median prediction time."""
    out = {}
    for key in ("replan_ms_p50", "replan_ms_p99", "predict_ms_p50"):
        values = [r[key] for r in rows if r.get(key) is not None]
        out[f"{key}_median"] = float(np.median(values)) if values else None
        out[f"{key}_max"] = float(max(values)) if values else None
    return out


def _check_throw(throw, drag_coefficient):
    """``--throw`` and ``--drag-coefficient`` through ``sim.throw.check_launch`` (the API's own
    checks), the messages naming the options."""
    from aerialswing.sim.ball import check_drag_coefficient
    from aerialswing.sim.throw import check_launch

    values = list(throw)
    try:
        position, velocity = check_launch(values[:3], values[3:], DEFAULT_START)
    except ValueError as error:
        raise ValueError(f"--throw: {error}") from None
    try:
        c_d = check_drag_coefficient(drag_coefficient)
    except ValueError as error:
        raise ValueError(f"--drag-coefficient: {error}") from None
    return position, velocity, c_d


def run_simulate_throw(*, throw, drag_coefficient=0.55, seed=0, json_path=None, video_path=None, replay_path=None,
                       progress=True, battery_voltage=None) -> int:
    from aerialswing.cli_support import robot_model
    from aerialswing.primitives._validate import integer
    from aerialswing.sim.command import _distinct_outputs

    position, velocity, c_d = _check_throw(throw, drag_coefficient)
    seed = integer("--seed", seed, minimum=0)
    model = robot_model(battery_voltage)
    json_path, video_path = output_file("--json", json_path), output_file("--video", video_path)
    replay_path = output_file("--replay", replay_path)
    _distinct_outputs(json_path, video_path, replay_path)
    run = simulate_throw(position, velocity, seed=seed, drag_coefficient=c_d, robot_model=model,
                         frame_rate=30.0 if video_path or replay_path else 0.0)
    print(f"simulated throw from {tuple(round(float(x), 3) for x in position)} at "
          f"{tuple(round(float(x), 3) for x in velocity)} m/s, C_d {c_d} (seed {seed}):")
    print("\n".join(aligned_lines(run.metrics, METRIC_KEYS + THROW_KEYS)))
    if json_path:
        _write_json(json_path, run.metrics)
        print(f"  metrics -> {json_path}")
    if replay_path:
        _write_throw_replay(run, model, replay_path)
    if video_path:
        _render_throw(run, video_path, progress)
    return 0


def _write_throw_replay(run, model, replay_path, *, quiet: bool = False):
    """The replay of a throw (``sim.record.record_throw``) and its run file beside it; None, and
    a line saying so, when the robot never switched to a plan (nothing planned to show)."""
    from aerialswing.sim.command import _slow_window, save_replay
    from aerialswing.sim.record import record_throw

    if run.plan is None:
        print("  replay  -> none: the robot never switched to a plan")
        return None
    at, plan, _ = run.record.taken[-1]
    record = record_throw(run, model, slow_motion_window=_slow_window(plan, at))
    return save_replay(record, replay_path, quiet=quiet)


def _plot_throw_plan(run, model, path) -> None:
    """plan.png of the last plan the robot switched to, on its own clock (0 when it took effect),
    with the ball's path as that plan's prediction saw it; the replanner keeps no candidates."""
    from aerialswing.planning.figure import figure_data
    from aerialswing.viz.plan_plot import plot_plan

    at, plan, prediction = run.record.taken[-1]
    data = figure_data(model, plan, ball_at=_predicted_ball(prediction, at))
    data["title"] = (f"thrown ball: the last of {len(run.record.taken)} plans the robot switched to, in effect "
                     f"from t = {at:.2f} s (its times from then; no candidates kept)\n" + data["title"])
    plot_plan(path, **data)


def _predicted_ball(prediction, at):
    """The ball's predicted positions at plan times (from ``at`` on the simulation clock), NaN
    outside the prediction's span."""
    def ball_at(times):
        t = at + np.asarray(times, dtype=float)
        inside = (t >= prediction.times[0]) & (t <= prediction.horizon)
        out = np.full(t.shape + (3,), np.nan)
        if inside.any():
            out[inside] = prediction.at(t[inside])[0]
        return out
    return ball_at


def _render_throw(run, video_path, progress):
    import os

    from aerialswing.sim.command import VIDEO_SIZE
    from aerialswing.viz.video import render_video, side_camera

    frames = run.result.frames
    view = side_camera(run.sim, frames, contact_time=run.metrics.get("contact_time_s"), width=VIDEO_SIZE[0],
                       height=VIDEO_SIZE[1])
    path = render_video(run.sim, frames, video_path, view=view, width=VIDEO_SIZE[0], height=VIDEO_SIZE[1],
                        progress=progress, overlay=throw_overlay(run, [t for t, _ in frames]))
    if path is not None:
        print(f"  video   -> {path} ({len(frames)} frames, MUJOCO_GL={os.environ.get('MUJOCO_GL')})")
    return path


def throw_overlay(run, times) -> list[tuple[str, str]]:
    """The video's text per frame: the time, the phase (hover before the launch, the ball in
    flight while the robot has no plan, then the phases of the plan in effect, shifted to its
    start), the racket speed from the hit on."""
    from aerialswing.viz.phases import flown_phases, phase_at

    taken = run.record.taken
    contact = run.contact.time if run.contact is not None else None
    speed = run.metrics.get("racket_speed_mps")
    phases = flown_phases(run.throw.launch_time, [(at, plan) for at, plan, _ in taken], contact)
    out = []
    for t in times:
        in_effect = [at for at, _, _ in taken if at <= t + 1e-9]
        phase = phase_at(phases, t)
        lines = [f"t = {t:5.2f} s", f"phase: {phase}", f"plans taken: {len(in_effect)}"]
        if contact is not None and speed is not None and t >= contact:
            lines.append(f"racket speed at the hit: {speed:.2f} m/s")
        out.append(("\n".join(lines), ""))
    return out


def _row_line(r: dict) -> str:
    return (f"{r['index']:3d} {r['flight_time_s']:5.2f} {_fmt(r.get('hit')):>4} {_fmt(r.get('racket_speed_mps')):>6} "
            f"{_fmt(r.get('ball_launch_direction_error_deg')):>7} {_fmt(r.get('crashed')):>5} "
            f"{_fmt(r.get('recovered')):>5} {r.get('replans') or 0:>4} {r.get('plan_switches') or 0:>3} "
            f"{_fmt(r.get('replan_ms_p99')):>6} {_fmt(r.get('first_plan_s')):>6} "
            f"{_fmt(r.get('prediction_error_at_hit_m')):>6}")


def run_sweep_throws(*, n=50, seed=0, json_path=None, progress=True, workers=None, ray_address=None,
                     battery_voltage=None, replay_dir=None) -> int:
    from aerialswing.campaign import default_workers, run_command_jobs
    from aerialswing.cli_support import robot_model
    from aerialswing.primitives._validate import integer

    n = integer("--n", n, minimum=1, maximum=MAX_SWEEP)
    seed = integer("--seed", seed, minimum=0)
    robot_model(battery_voltage)
    json_path = output_file("--json", json_path)
    if replay_dir is not None:
        replay_dir = output_folder("--replay-dir", replay_dir)
    jobs = throw_jobs(n, seed, battery_voltage=battery_voltage, replay_dir=replay_dir)
    rows, wall = run_command_jobs(run_throw_job, jobs, workers=workers, ray_address=ray_address,
                                  progress=progress, desc="throws")
    results = [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in rows]
    agg = throw_aggregate(results)
    agg["seed"] = seed
    timing = timing_aggregate(rows)
    header = (f"{'#':>3} {'T_fl':>5} {'hit':>4} {'v_rkt':>6} {'launch°':>7} {'crash':>5} {'recov':>5} "
              f"{'plans':>4} {'sw':>3} {'p99 ms':>6} {'1st s':>6} {'pred m':>6}")
    print("\n".join([header] + [_row_line(r) for r in rows]))
    used = "ray " + ray_address if ray_address is not None else f"{min(workers or default_workers(), n)} worker(s)"
    print(f"\n{n} throws (seed {seed}): hit rate {agg['hit_rate']:.0%}, crash rate {agg['crash_rate']:.0%}, "
          f"recovery rate {agg['recovery_rate']:.0%}, racket speed median {_fmt(agg['racket_speed_median_mps'])} m/s, "
          f"return direction error median {_fmt(agg['ball_launch_direction_error_deg_median'])}°; replan p99 "
          f"median {_fmt(timing['replan_ms_p99_median'])} ms, max {_fmt(timing['replan_ms_p99_max'])} ms, "
          f"prediction {_fmt(timing['predict_ms_p50_median'])} ms; {wall:.1f} s on {used}")
    if json_path:
        _write_json(json_path, {"aggregate": agg, "rows": results,
                                "timing": {"backend": used, "wall_s": wall, **timing,
                                           "rows": [{"index": r["index"], **{k: r.get(k) for k in TIMING_KEYS}}
                                                    for r in rows]}})
        print(f"results -> {json_path}")
    if replay_dir:
        print(f"replays -> {replay_dir}/throw_NNN.html (one per throw the robot planned)")
    return 0


def run_demo_throw(*, out="out", seed=0, progress=True, video=True, battery_voltage=None) -> int:
    """The demo for a thrown ball (:data:`DEMO_THROW`) in ``out``: metrics.json, and for the last
    plan the robot switched to plan.json and plan.png; flight.png; replay.html and its run file;
    swing.mp4 (``video``)."""
    from aerialswing.cli_support import robot_model
    from aerialswing.viz.flight import plot_flight

    model = robot_model(battery_voltage)
    folder = output_folder("--out", out)
    count, throw_seed, index = DEMO_THROW
    throw = sample_throws(count, throw_seed)[index]
    position, velocity, c_d = (tuple(round(float(x), 3) for x in throw.launch_position),
                               tuple(round(float(x), 3) for x in throw.launch_velocity), round(throw.drag_coefficient, 3))
    print(f"aerialswing demo --throw: robot hovering at {DEFAULT_START} m, ball launched from {position} m "
          f"at {velocity} m/s (C_d {c_d}); the robot sees it only through its tracker")
    run = simulate_throw(throw.launch_position, throw.launch_velocity, seed=seed,
                         drag_coefficient=throw.drag_coefficient, robot_model=model,
                         frame_rate=30.0, aim_time=throw.flight_time)
    m = run.metrics
    _write_json(folder / "metrics.json", m)
    written = ["metrics.json"]
    if run.plan is not None:
        (folder / "plan.json").write_text(run.plan.to_json(indent=1))
        _plot_throw_plan(run, model, folder / "plan.png")
        written += ["plan.json", "plan.png"]
    res = run.result
    plot_flight(res.log, folder / "flight.png", thrust_range=res.thrust_range, contact_time=m.get("contact_time_s"),
                hit=bool(m.get("hit")), joint_names=list(model.joint_names),
                racket_joint=run.plan.racket_joint if run.plan is not None else None,
                title=f"thrown ball (MuJoCo): hit={m['hit']}, racket {_fmt(m.get('racket_speed_mps'))} m/s, "
                      f"{m['replans']} replans, {m['plan_switches']} switches")
    written.append("flight.png")
    print("\n".join(aligned_lines(m, METRIC_KEYS + THROW_KEYS)))
    if _write_throw_replay(run, model, folder / "replay.html", quiet=True) is not None:
        written += ["replay.html", "replay.run.json"]
    if video and _render_throw(run, folder / "swing.mp4", progress) is not None:
        written.append("swing.mp4")
    print(f"wrote {', '.join(str(folder / w) for w in written)}")
    return 0
