"""The data behind the plan figure: CoG paths of candidates, robot outlines at key instants.

Why separate from ``viz``: this is geometry (robot poses along the plan); the plot module only
draws the polylines it is given.
"""

from __future__ import annotations

import numpy as np

from .flatness import attitude_from_acceleration
from .hit_geometry import RobotGeometry, robot_outline
from .plan import Polynomial


def candidate_paths(diagnostics: dict | None, *, candidates: int = 150, seed: int = 0,
                    points: int = 80) -> tuple:
    """CoG paths ``(M, points, 3)`` of ``min(candidates, N)`` candidates drawn at random from the
    batch in ``diagnostics`` (``plan_swing``'s), and whether each passed the checks ``(M,)``;
    empty arrays without diagnostics."""
    paths = np.zeros((0, points, 3))
    feasible = np.zeros(0, dtype=bool)
    if diagnostics and "batch" in diagnostics:
        batch = diagnostics["batch"]
        n = len(batch.duration)
        pick = np.random.default_rng(seed).choice(n, size=min(candidates, n), replace=False)
        s = np.linspace(0.0, 1.0, points)
        paths = np.array([Polynomial.from_primitive(batch, int(i)).evaluate(s * batch.duration[i])[0]
                          for i in pick])
        feasible = np.asarray(diagnostics["feasible"])[pick]
    return paths, feasible


def figure_data(model, plan, diagnostics: dict | None = None, candidates: int = 150, seed: int = 0,
                points: int = 80, ball_at=None) -> dict:
    """Keyword arguments for ``aerialswing.viz.plan_plot.plot_plan``. ``ball_at``: for a moving
    ball, its (predicted) positions (K, 3) at plan times (K,) — NaN where unknown; the sweet spot
    is then measured to the ball where it is at each time, and its path is drawn up to the hit."""
    geometry = RobotGeometry(model, np.array(plan.joint_angles), plan.racket_joint)
    paths, feasible = candidate_paths(diagnostics, candidates=candidates, seed=seed, points=points)
    if plan.feasible:
        approach_t = np.linspace(0.0, plan.hit_time, 200)
        recovery_t = np.linspace(plan.hit_time, plan.duration, 120)
    else:
        approach_t = recovery_t = np.array([0.0])
    approach = plan.sample_many(approach_t)["cog_position"]
    recovery = plan.sample_many(recovery_t)["cog_position"]
    segments = {s.name: s for s in plan.racket.segments}
    instants = [("start", 0.0)]
    if plan.feasible:
        if "hold_backswing" in segments:
            instants.append(("backswing done", segments["hold_backswing"].start))
        if "swing" in segments:
            instants.append(("swing starts", segments["swing"].start))
        instants += [("hit", plan.hit_time), ("recovered", plan.duration)]
    outlines = []
    for label, t in instants:
        sample = plan.sample(t)
        outlines.append((f"{label} (t={t:.2f} s)",
                         robot_outline(geometry, sample.cog_position, sample.attitude,
                                       float(sample.q[plan.racket_joint]))))
    times = np.linspace(0.0, max(plan.duration, 1e-3), 400)
    many = plan.sample_many(times)
    racket = many["q"][:, plan.racket_joint]
    R = attitude_from_acceleration(many["cog_acceleration"], plan.yaw, plan.gravity)
    offsets = np.array([geometry.spot_at(a) - geometry.cog_at(a) for a in racket])
    spots = many["cog_position"] + np.einsum("kij,kj->ki", R, offsets)
    ball = np.asarray(plan.ball_position) if ball_at is None else ball_at(times)
    gap = spots - ball
    distance = np.hypot(np.hypot(gap[:, 0], gap[:, 1]), gap[:, 2])   # no overflow for far balls
    timeline = {"time": times, "racket_angle": racket,
                "racket_rate": many["q_dot"][:, plan.racket_joint],
                "sweet_spot_distance": distance, "hit_time": plan.hit_time}
    if plan.feasible:
        speed = np.linalg.norm(plan.sweet_spot_at_hit[1])
        title = (f"status ok: {plan.feasible_candidates}/{plan.candidates} candidates passed the "
                 f"certified checks; hit at t={plan.hit_time:.2f} s, sweet-spot speed {speed:.2f} m/s "
                 f"({plan.hit_speed:.2f} along the ball direction, target {plan.hit_speed_target:.2f}), "
                 f"planning {plan.planning_time * 1e3:.1f} ms")
    else:
        worst = sorted(plan.rejections.items(), key=lambda kv: -kv[1])[:3]
        title = (f"NO FEASIBLE SWING (status {plan.status}): {plan.feasible_candidates}/{plan.candidates} "
                 f"candidates passed the certified checks; most rejections: "
                 + ", ".join(f"{k} {v}" for k, v in worst) + " (rejected candidates light green)")
    ball_path = None if ball_at is None else ball_at(np.linspace(0.0, plan.hit_time, 100))
    return dict(approach=approach, recovery=recovery, candidates=(paths, feasible),
                ball=np.asarray(plan.ball_position), ball_radius=0.0335, outlines=outlines,
                timeline=timeline, title=title, ball_path=ball_path,
                floor_height=float(plan.details.get("floor_height", 0.0)))

