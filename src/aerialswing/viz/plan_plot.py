"""Plot of a swing plan in the spirit of the paper's Fig. 2.

Candidates (a subsample, green), the selected approach (red) and recovery (dark red), the ball
(yellow), and the robot drawn at start, end of backswing, start of swing, hit and end of recovery.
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


def plot_plan(path, *, approach, recovery, candidates, ball, ball_radius, outlines, timeline,
              title="", floor_height=0.0):
    """Write the figure to ``path``.

    approach, recovery : (K, 3) CoG paths of the selected plan; candidates : (M, K, 3) CoG paths of
    a subsample of candidates (green) — ``feasible`` ones drawn darker if given as a tuple
    (paths, feasible_mask); outlines : [(label, outline dict)]; timeline : dict of arrays
    ``time``, ``racket_angle``, ``racket_rate``, ``sweet_spot_distance`` and ``hit_time``.
    """
    fig = plt.figure(figsize=(15, 7.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax_top = fig.add_subplot(2, 2, 2)
    ax_time = fig.add_subplot(2, 2, 4)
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
    # the ball is drawn at twice its size so that it shows at this scale
    _sphere(ax3, ball, 2 * ball_radius, "gold")
    ax_top.add_patch(plt.Circle(ball[:2], 2 * ball_radius, color="gold", ec="k", lw=0.5, zorder=5,
                                label="ball (drawn 2x)"))
    # equal-ish scaling
    everything = np.concatenate([approach, recovery, ball[None]] +
                                [o["links"] for _, o in outlines] + [o["racket_head"] for _, o in outlines])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    center, half = (lo + hi) / 2, max((hi - lo).max() / 2, 0.5) * 1.1
    ax3.set_xlim(center[0] - half, center[0] + half)
    ax3.set_ylim(center[1] - half, center[1] + half)
    ax3.set_zlim(max(floor_height, center[2] - half), center[2] + half)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.view_init(elev=28, azim=-60)
    ax3.set_title("CoG candidates (green), selected (red), ball (yellow)")
    ax_top.set_aspect("equal", adjustable="box")
    ax_top.set_xlim(center[0] - half, center[0] + half)
    ax_top.set_ylim(center[1] - half, center[1] + half)
    ax_top.set_xlabel("x [m]")
    ax_top.set_ylabel("y [m]")
    ax_top.set_title("top view: robot at start, backswing, swing start, hit, recovery")
    ax_top.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=7)
    ax_top.grid(alpha=0.3)
    t = timeline["time"]
    if len(t) < 2 or t[-1] - t[0] < 1e-2:
        ax_time.text(0.5, 0.5, "no swing planned", ha="center", va="center", transform=ax_time.transAxes)
        ax_time.set_axis_off()
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return path
    ax_time.plot(t, timeline["racket_angle"], color="tab:blue", label="racket angle [rad]")
    ax_time.plot(t, timeline["racket_rate"], color="tab:orange", label="racket rate [rad/s]")
    ax_time.plot(t, timeline["sweet_spot_distance"], color="tab:green",
                 label="sweet spot to ball [m]")
    ax_time.axvline(timeline["hit_time"], color="red", ls="--", lw=1, label="hit")
    ax_time.set_xlabel("time [s]")
    ax_time.legend(loc="best", fontsize=7)
    ax_time.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
