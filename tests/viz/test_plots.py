"""plan.png and flight.png read as the issue asks: equal 3D scales fitted to the plan, one unit
per time axis, the ball at its true size; thrust limits in the legend, references on top of the
simulated curves, the link joints told apart, the hit label inside its panel."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from aerialswing.planning.figure import figure_data  # noqa: E402
from aerialswing.viz.flight import flight_figure  # noqa: E402
from aerialswing.viz.plan_plot import plan_figure  # noqa: E402


@pytest.fixture(scope="module")
def plan_fig(demo_swing):
    model, run, diagnostics = demo_swing
    data = figure_data(model, run.plan, diagnostics)
    return plan_figure(**data), data


def test_plan_3d_axes_equal_and_fitted(plan_fig):
    fig, data = plan_fig
    ax3 = next(a for a in fig.axes if a.name == "3d")
    limits = np.array([ax3.get_xlim(), ax3.get_ylim(), ax3.get_zlim()])
    ranges = limits[:, 1] - limits[:, 0]
    aspect = np.asarray(ax3.get_box_aspect())
    assert np.allclose(aspect / aspect[0], ranges / ranges[0], rtol=1e-6)     # one metre, one length
    path = np.concatenate([data["approach"], data["recovery"]])
    assert np.all(limits[:, 0] <= path.min(axis=0)) and np.all(limits[:, 1] >= path.max(axis=0))
    assert ranges[2] < np.ptp(path[:, 2]) + 1.5                               # z fits the flight


def test_plan_time_panels_one_unit_each(plan_fig):
    fig, _ = plan_fig
    labels = [a.get_ylabel() for a in fig.axes if a.name != "3d" and a.get_xlabel() in ("", "time [s]")
              and a.get_ylabel() and "y [m]" not in a.get_ylabel()]
    units = [label[label.rindex("[") + 1:label.rindex("]")] for label in labels]
    assert units == ["rad", "rad/s", "m"]


def test_plan_ball_true_size(plan_fig):
    fig, data = plan_fig
    top = next(a for a in fig.axes if a.get_title().startswith("top view"))
    circles = [p for p in top.patches if isinstance(p, Circle)]
    assert len(circles) == 1 and circles[0].get_radius() == data["ball_radius"]


@pytest.mark.parametrize("ball", [(0.0, 1e16, 1.6), (1e200, 0.0, 1.6), (60.0, 0.0, 1.6)])
def test_a_ball_far_out_of_reach_is_named_not_drawn(demo_swing, ball):
    """``plan --ball 0 1e16 1.6`` failed the whole figure (equal-scale axes 1e16 m wide: a
    singular transform, exit 2 'Singular matrix'); now the view fits the robot and names the ball."""
    import matplotlib.pyplot as plt

    from aerialswing.planning import plan_swing

    model = demo_swing[0]
    plan = plan_swing(model, (0.0, 0.0, 1.5), ball, start_yaw=None, candidates=200, threads=1)
    assert plan.status == "out_of_reach"
    fig = plan_figure(**figure_data(model, plan))
    fig.canvas.draw()                                   # where the singular transform raised
    ax3 = next(a for a in fig.axes if a.name == "3d")
    limits = np.array([ax3.get_xlim(), ax3.get_ylim(), ax3.get_zlim()])
    assert np.all(np.abs(limits) < 10.0)                # the robot's surroundings, not the ball's
    assert any("out of view" in t.get_text() for t in ax3.texts)
    top = next(a for a in fig.axes if a.get_title().startswith("top view"))
    assert not [q for q in top.patches if isinstance(q, Circle)]
    plt.close(fig)


@pytest.fixture(scope="module")
def flight_fig(demo_swing):
    model, run, _ = demo_swing
    res, m = run.result, run.metrics
    return flight_figure(res.log, thrust_range=res.thrust_range, contact_time=m["contact_time_s"], hit=True,
                         joint_names=list(model.joint_names), racket_joint=run.plan.racket_joint)


def test_flight_thrust_limits_in_legend(flight_fig):
    texts = [t.get_text() for a in flight_fig.axes if a.get_legend() for t in a.get_legend().get_texts()]
    assert any(t.startswith("thrust limits 1 / 20 N") for t in texts), texts


def test_flight_reference_drawn_on_top(flight_fig):
    for ax in flight_fig.axes[:2]:
        lines = {line.get_label(): line for line in ax.get_lines()}
        refs = [line for name, line in lines.items() if name.startswith("ref ") or name.endswith(" desired")]
        assert refs
        for ref in refs:
            assert ref.get_linestyle() == "--"
            actual = [line for line in ax.get_lines() if line.get_color() == ref.get_color() and line is not ref]
            assert actual and all(ref.get_zorder() > a.get_zorder() for a in actual)


def test_flight_link_joints_distinguishable(flight_fig):
    ax = flight_fig.axes[4]
    joints = [line for line in ax.get_lines() if line.get_label().startswith("joint")]
    assert len(joints) == 3
    styles = {(line.get_color(), str(line.get_linestyle())) for line in joints}
    assert len({c for c, _ in styles}) == 3 and len({s for _, s in styles}) == 3
    # the curves differ (tracking errors), unlike the held angles that lie on each other
    y = np.array([line.get_ydata() for line in joints])
    assert min(np.max(np.abs(y[i] - y[j])) for i in range(3) for j in range(i + 1, 3)) > 0.01


def test_flight_hit_label_inside_panel(flight_fig):
    ax = flight_fig.axes[0]
    label = next(t for t in ax.texts if t.get_text().strip() == "hit")
    x, y = label.get_position()
    assert ax.get_xlim()[0] < x < ax.get_xlim()[1] and 0.0 < y < 1.0
    flight_fig.canvas.draw()
    box = label.get_window_extent()
    panel = ax.get_window_extent()
    assert panel.x0 <= box.x0 and box.x1 <= panel.x1 and panel.y0 <= box.y0 and box.y1 <= panel.y1
