"""Flight plot: what the simulated robot did, against time, with the hit marked."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_flight(log: dict, path, *, thrust_range=(1.0, 20.0), contact_time: float | None = None,
                hit: bool = False, joint_names=None, title: str | None = None) -> Path:
    """Write a PNG with CoG position (with the reference), attitude (roll/pitch/yaw with the
    reference), rotor thrusts (with their limits), joint angles (with the reference), and the
    contact time marked on every panel. ``log`` is ``SimResult.log``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(log["time"])
    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    colors = ["tab:red", "tab:green", "tab:blue", "tab:purple", "tab:orange", "tab:brown"]
    ax = axes[0]
    for k, name in enumerate("xyz"):
        ax.plot(t, log["cog"][:, k], color=colors[k], label=f"CoG {name}")
        ax.plot(t, log["cog_ref"][:, k], color=colors[k], ls="--", lw=1, label=f"ref {name}")
    if "ball" in log and np.isfinite(log["ball"]).all():
        ax.plot(t, log["ball"][:, 2], color="gold", lw=1.5, label="ball z")
    ax.set_ylabel("position (m)")
    ax.legend(ncol=4, fontsize=7, loc="best")
    ax = axes[1]
    rpy = np.degrees(log["rpy"])
    rpy_ref = np.degrees(log["rpy_ref"])
    for k, name in enumerate(("roll", "pitch")):
        ax.plot(t, rpy[:, k], color=colors[k], label=name)
        ax.plot(t, rpy_ref[:, k], color=colors[k], ls="--", lw=1, label=f"{name} desired")
    yaw_err = (rpy[:, 2] - rpy_ref[:, 2] + 180.0) % 360.0 - 180.0
    ax.plot(t, yaw_err, color=colors[2], label=f"yaw - desired (desired {rpy_ref[0, 2]:.0f} deg)")
    ax.set_ylabel("attitude (deg)")
    ax.legend(ncol=3, fontsize=7, loc="best")
    ax = axes[2]
    thrust = log["thrust"]
    for k in range(thrust.shape[1]):
        ax.plot(t, thrust[:, k], color=colors[k % len(colors)], label=f"rotor {k + 1}")
    for lim in thrust_range:
        ax.axhline(lim, color="k", ls=":", lw=1)
    ax.set_ylabel("rotor thrust (N)")
    ax.legend(ncol=4, fontsize=7, loc="best")
    ax = axes[3]
    q = log["q"]
    names = joint_names or [f"q{k + 1}" for k in range(q.shape[1])]
    for k in range(q.shape[1]):
        ax.plot(t, q[:, k], color=colors[k % len(colors)], label=names[k])
        ax.plot(t, log["q_ref"][:, k], color=colors[k % len(colors)], ls="--", lw=1)
    ax.set_ylabel("joint angle (rad)")
    ax.set_xlabel("time (s)")
    ax.legend(ncol=4, fontsize=7, loc="best")
    if contact_time is not None:
        for ax in axes:
            ax.axvline(contact_time, color="gold" if hit else "gray", lw=2, alpha=0.8)
        axes[0].annotate("hit" if hit else "contact (not the racket)", (contact_time, axes[0].get_ylim()[1]),
                         fontsize=8, ha="left", va="top")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title or "closed-loop flight (MuJoCo)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
