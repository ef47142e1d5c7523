"""Plot of a swing plan in the spirit of the paper's Fig. 2.

Candidates (a subsample, green), the selected approach (red) and recovery (dark red), the ball
(yellow, at its true size), and the robot drawn at start, end of backswing, start of swing, hit and
end of recovery; 3D axes with equal scales fitted to the plan; the racket angle, rate and the
sweet spot's distance to the ball against time, one panel (one unit) each.
Draws only what it is given: CoG paths and robot outlines (world-frame polylines) come from the
planner (``aerialswing.planning.hit_geometry.robot_outline``).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

POSE_COLORS = ["#1f77b4", "#9467bd", "#8c564b", "#d62728", "#2ca02c", "#17becf"]


def _draw_outline(ax, outline, color, three_d: bool, label=None):
    def line(points, **kw):
        points = np.asarray(points)
        if three_d:
            ax.plot(points[:, 0], points[:, 1], points[:, 2], **kw)
        else:
            ax.plot(points[:, 0], points[:, 1], **kw)

    line(outline["links"], color=color, lw=2.2, label=label)
    for disk in outline["propellers"]:
        line(disk, color=color, lw=0.8, alpha=0.7)
    line(outline["racket_handle"], color=color, lw=1.6)
    line(outline["racket_head"], color=color, lw=1.2)


def _sphere(ax, center, radius, color):
    u, v = np.mgrid[0:2 * np.pi:16j, 0:np.pi:10j]
    ax.plot_surface(center[0] + radius * np.cos(u) * np.sin(v), center[1] + radius * np.sin(u) * np.sin(v),
                    center[2] + radius * np.cos(v), color=color, shade=True, linewidth=0)


#: the figure shows the ball only within this distance of the robot's paths and poses (m): a ball
#: farther away (an "out of reach" plan) would stretch equal-scale axes until matplotlib's
#: transforms are singular (a ball at 1e16 m failed the whole figure); it is named instead
VIEW_REACH = 50.0


def _in_view(ball, robot) -> bool:
    """Whether ``ball`` lies within ``VIEW_REACH`` of the box of the robot's points."""
    lo, hi = robot.min(axis=0), robot.max(axis=0)
    outside = np.maximum(np.maximum(lo - ball, ball - hi), 0.0)
    return bool(np.all(np.isfinite(ball)) and outside.max() <= VIEW_REACH
                and np.linalg.norm(outside) <= VIEW_REACH)


def _draw_ball(ax3, ax_top, ball, ball_radius, robot) -> np.ndarray:
    """The ball at its true size in both views when it is in view (``_in_view``), else named in a
    note; returns the points the views are fitted to (the robot's, with the ball if drawn)."""
    if not _in_view(ball, robot):
        where = ", ".join(f"{x:.4g}" for x in ball)
        ax3.text2D(0.02, 0.02, f"ball at ({where}) m: out of view (over {VIEW_REACH:g} m away)",
                   transform=ax3.transAxes, fontsize=9)
        return robot
    _sphere(ax3, ball, ball_radius, "gold")
    ax_top.add_patch(plt.Circle(ball[:2], ball_radius, color="gold", ec="k", lw=0.5, zorder=5,
                                label=f"ball (true size, r = {100 * ball_radius:.2f} cm)"))
    ax_top.annotate("ball", ball[:2], xytext=(12, -14), textcoords="offset points", fontsize=8,
                    arrowprops=dict(arrowstyle="->", lw=0.8))
    return np.concatenate([robot, ball[None]])


def _draw_ball_path(ax3, ax_top, path) -> np.ndarray:
    """A moving ball's path (its known rows) in both views; returns those rows."""
    path = np.asarray(path, dtype=float)
    path = path[np.all(np.isfinite(path), axis=1)]
    kw = dict(color="goldenrod", ls="--", lw=1.5)
    ax3.plot(path[:, 0], path[:, 1], path[:, 2], **kw)
    ax_top.plot(path[:, 0], path[:, 1], label="ball path to the hit (predicted)", **kw)
    return path


def _fit_3d(ax3, points, floor_height: float, margin: float = 0.3) -> None:
    """Limits that fit ``points`` (with ``margin``, not below the floor) and a box aspect equal to
    their ranges: one metre is as long on every axis."""
    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    lo[2] = max(lo[2], floor_height)
    ax3.set_xlim(lo[0], hi[0])
    ax3.set_ylim(lo[1], hi[1])
    ax3.set_zlim(lo[2], hi[2])
    ax3.set_box_aspect(tuple(hi - lo), zoom=1.05)


def _time_panels(axes, timeline) -> None:
    """Racket angle (rad), racket rate (rad/s) and sweet spot to ball (m): one unit per y axis."""
    t = timeline["time"]
    rows = (("racket_angle", "tab:blue", "racket angle\n[rad]"), ("racket_rate", "tab:orange", "racket rate\n[rad/s]"),
            ("sweet_spot_distance", "tab:green", "sweet spot\nto ball [m]"))
    for ax, (key, color, label) in zip(axes, rows):
        ax.plot(t, timeline[key], color=color)
        ax.axvline(timeline["hit_time"], color="red", ls="--", lw=1)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
        if ax is not axes[-1]:
            ax.tick_params(labelbottom=False)
    axes[0].text(timeline["hit_time"], 0.95, " hit", color="red", fontsize=8, va="top",
                 transform=axes[0].get_xaxis_transform())
    axes[-1].set_xlabel("time [s]")


def plot_plan(path, **kwargs):
    """Write :func:`plan_figure` (same keyword arguments) to ``path``."""
    fig = plan_figure(**kwargs)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plan_figure(*, approach, recovery, candidates, ball, ball_radius, outlines, timeline,
                title="", floor_height=0.0, ball_path=None):
    """The plan figure.

    approach, recovery : (K, 3) CoG paths of the selected plan; candidates : (M, K, 3) CoG paths of
    a subsample of candidates (green) — ``feasible`` ones drawn darker if given as a tuple
    (paths, feasible_mask); outlines : [(label, outline dict)]; timeline : dict of arrays
    ``time``, ``racket_angle``, ``racket_rate``, ``sweet_spot_distance`` and ``hit_time``.
    The 3D axes have equal scales and fit the plan; the ball is drawn at its true size.
    ball_path : (K, 3) a moving ball's path up to the hit (NaN rows skipped), dashed, or None.
    """
    fig = plt.figure(figsize=(15, 9))
    grid = fig.add_gridspec(6, 2, width_ratios=(1.3, 1))
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    ax_top = fig.add_subplot(grid[0:3, 1])
    ax_time = [fig.add_subplot(grid[3, 1])]
    ax_time += [fig.add_subplot(grid[k, 1], sharex=ax_time[0]) for k in (4, 5)]
    paths, feasible = candidates if isinstance(candidates, tuple) else (candidates, None)
    for axis, three_d in ((ax3, True), (ax_top, False)):
        for m, p in enumerate(paths):
            ok = feasible is None or feasible[m]
            kw = dict(color="#2ca02c" if ok else "#98df8a", lw=0.5, alpha=0.45 if ok else 0.25)
            if three_d:
                axis.plot(p[:, 0], p[:, 1], p[:, 2], **kw)
            else:
                axis.plot(p[:, 0], p[:, 1], **kw)
        for points, color, label in ((approach, "red", "selected approach"),
                                     (recovery, "darkred", "recovery")):
            if three_d:
                axis.plot(points[:, 0], points[:, 1], points[:, 2], color=color, lw=2.5, label=label)
            else:
                axis.plot(points[:, 0], points[:, 1], color=color, lw=2.5, label=label)
        for k, (label, outline) in enumerate(outlines):
            _draw_outline(axis, outline, POSE_COLORS[k % len(POSE_COLORS)], three_d, label)
    robot = np.concatenate([approach, recovery] + [o["links"] for _, o in outlines]
                           + [o["racket_head"] for _, o in outlines])
    if ball_path is not None:
        robot = np.concatenate([robot, _draw_ball_path(ax3, ax_top, ball_path)])
    everything = _draw_ball(ax3, ax_top, ball, ball_radius, robot)
    _fit_3d(ax3, everything, floor_height)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]", labelpad=2)
    ax3.view_init(elev=24, azim=-62)
    ax3.set_title("CoG candidates (green), selected (red), ball (yellow); equal scales")
    lo, hi = everything.min(axis=0) - 0.3, everything.max(axis=0) + 0.3
    ax_top.set_aspect("equal", adjustable="box")
    ax_top.set_xlim(lo[0], hi[0])
    ax_top.set_ylim(lo[1], hi[1])
    ax_top.set_xlabel("x [m]")
    ax_top.set_ylabel("y [m]")
    ax_top.set_title("top view: robot at start, backswing, swing start, hit, recovery")
    ax_top.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=7)
    ax_top.grid(alpha=0.3)
    t = timeline["time"]
    if len(t) < 2 or t[-1] - t[0] < 1e-2:
        ax_time[1].text(0.5, 0.5, "no swing planned", ha="center", va="center", transform=ax_time[1].transAxes)
        for ax in ax_time:
            ax.set_axis_off()
    else:
        _time_panels(ax_time, timeline)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
