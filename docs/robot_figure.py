"""Draw docs/robot_frames.png: the Hydrus model's frames and conventions (top view, square shape).

    python docs/robot_figure.py            # writes docs/robot_frames.png next to this script
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from aerialswing import robot  # noqa: E402


def draw(ax, model, q, title):
    pm, data = model._pin, model._pin.createData()
    qf = model._full_q(q)
    pin.framesForwardKinematics(pm, data, qf)

    def xy(name, point=(0, 0, 0)):
        M = data.oMf[pm.getFrameId(name)]
        return (M.translation + M.rotation @ np.asarray(point, float))[:2]

    for i in range(1, 5):
        a, b = xy(f"link{i}"), xy(f"link{i}", (0.6, 0, 0))
        ax.plot(*np.c_[a, b], color="0.2", lw=5, solid_capstyle="butt", zorder=2)
        ax.annotate(f"link{i}", a + 0.3 * (b - a), xytext=(-8, 8), textcoords="offset points", fontsize=7,
                    fontweight="bold")
        if i < 4:
            ax.plot(*b, "o", ms=7, mfc="white", mec="k", zorder=4)
            ax.annotate(f"joint{i}", b, xytext=(5, -12), textcoords="offset points", fontsize=7)
    for r, pos in zip(model.rotors, model.rotor_positions(q) + model.cog(q)):
        ax.add_patch(plt.Circle(pos[:2], 0.1925, fc=(0.6, 0.7, 0.9, 0.35), ec="0.4", lw=0.8, zorder=1))
        ax.annotate(f"{r.frame}\nspin {'+' if r.spin > 0 else '-'}", pos[:2], ha="center", va="center", fontsize=6.5)
    if model.racket is not None:
        j = xy("racket")
        tip = xy("racket", (0.68, 0, 0))
        ax.plot(*np.c_[j, tip], color="tab:red", lw=2.5, zorder=3)
        head = xy("racket", model.racket["head_center"])
        ax.add_patch(plt.Circle(head, 0.02, color="tab:red"))
        ax.plot(*j, "o", ms=7, mfc="white", mec="tab:red", zorder=4)
        ax.annotate("racket_joint", j, xytext=(6, -10), textcoords="offset points", fontsize=7, color="tab:red")
        spot, _, normal = model.sweet_spot((np.zeros(3), np.eye(3)), q)
        ax.plot(*spot[:2], "*", color="gold", mec="k", ms=11, zorder=5)
        ax.annotate("", spot[:2] + 0.2 * normal[:2], spot[:2], arrowprops=dict(arrowstyle="->", color="tab:orange"))
        ax.annotate("sweet spot,\nface normal", spot[:2], xytext=(10, -4), textcoords="offset points", fontsize=7,
                    color="tab:orange")
    c = model.cog(q)
    ax.plot(*c[:2], "P", color="tab:green", ms=9, zorder=5)
    ax.annotate("CoG", c[:2], xytext=(6, -10), textcoords="offset points", fontsize=7, color="tab:green")
    for v, col, lab in (((0.2, 0), "tab:blue", "x"), ((0, 0.2), "tab:blue", "y")):
        ax.annotate("", v, (0, 0), arrowprops=dict(arrowstyle="-|>", color=col, lw=2), zorder=6)
        ax.annotate(lab, v, xytext=(-9, -9) if lab == "x" else (-9, 0), textcoords="offset points", color=col,
                    fontsize=8, fontweight="bold")
    ax.annotate("base = link1 frame (z up)", (0, 0), xytext=(-0.2, -0.32), textcoords="data", fontsize=7,
                color="tab:blue", arrowprops=dict(arrowstyle="-", color="tab:blue", lw=0.5))
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.set_ylim(min(ax.get_ylim()[0], -0.4), max(ax.get_ylim()[1], 0.45))
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x [m] (base link)", fontsize=8)


def main():
    model = robot.load_hydrus()
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 4.6), gridspec_kw={"width_ratios": [1.0, 1.35]})
    draw(axes[0], model, model.default_q, "square q = (pi/2, pi/2, pi/2), racket 0")
    draw(axes[1], model, np.array([0.0, 0.0, 0.0, 0.8]), "straight line q = 0 (singular), racket 0.8 rad")
    axes[0].set_ylabel("y [m] (base link)", fontsize=8)
    fig.tight_layout()
    out = Path(__file__).with_name("robot_frames.png")
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
