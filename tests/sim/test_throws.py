"""sample_throws (issue 13 §1): every throw respects the envelope, and MuJoCo flies it through its
target point at its target time; the thrown-ball mode of the closed-loop simulator."""

import math

import mujoco
import numpy as np
import pytest

from aerialswing.sim.ball import fly_ball
from aerialswing.sim.throws import Throw, sample_throws, solve_launch_velocity, throw_config

START = np.array([0.0, 0.0, 1.5])


@pytest.fixture(scope="module")
def throws():
    return sample_throws(16, seed=7)


def test_throws_respect_the_envelope(throws):
    assert len(throws) == 16 and all(isinstance(t, Throw) for t in throws)
    for t in throws:
        launcher = np.linalg.norm(t.launch_position[:2] - START[:2])
        target = np.linalg.norm(t.target_position[:2] - START[:2])
        assert 7.0 <= launcher <= 10.0 and 1.0 <= t.launch_position[2] <= 2.0
        assert 1.0 <= target <= 2.5 and 0.8 <= t.target_position[2] <= 2.2
        assert 1.0 <= t.flight_time <= 1.8 and 0.45 <= t.drag_coefficient <= 0.65
        assert t.launch_time == 0.5 and math.isclose(t.target_time, 0.5 + t.flight_time)
        assert abs(t.flight_time / 0.0005 - round(t.flight_time / 0.0005)) < 1e-6
    bearings = np.array([math.atan2(t.launch_position[1], t.launch_position[0]) for t in throws])
    assert bearings.min() < -1.5 and bearings.max() > 1.5        # all round the robot


def test_mujoco_flies_each_throw_through_its_target(throws):
    """At MuJoCo's 0.5 ms step the miss is the semi-implicit integrator's first-order error (a few
    mm, ~g t dt / 2 vertically); at 0.05 ms it is ten times smaller: the shooting itself is exact."""
    misses = []
    for t in throws:
        f = fly_ball(t.launch_position, t.launch_velocity, t.flight_time, drag_coefficient=t.drag_coefficient)
        assert math.isclose(f.times[-1], t.flight_time, abs_tol=1e-9)
        misses.append(np.linalg.norm(f.positions[-1] - t.target_position))
        assert f.positions[:, 2].min() > 0.75 and t.launch_velocity[2] > 0   # an arc well above the floor
    assert max(misses) < 6e-3
    for t in throws[:3]:
        f = fly_ball(t.launch_position, t.launch_velocity, t.flight_time, drag_coefficient=t.drag_coefficient,
                     timestep=5e-5)
        assert np.linalg.norm(f.positions[-1] - t.target_position) < 6e-4


def test_drag_matters_for_the_aim(throws):
    """A drag-free aim (or one with another C_d) misses by decimetres: the velocity is solved with drag."""
    t = throws[0]
    g = np.array([0, 0, -9.80665])
    ballistic = (t.target_position - t.launch_position) / t.flight_time - 0.5 * g * t.flight_time
    f = fly_ball(t.launch_position, ballistic, t.flight_time, drag_coefficient=t.drag_coefficient)
    assert np.linalg.norm(f.positions[-1] - t.target_position) > 0.3
    other = solve_launch_velocity(t.launch_position, t.target_position, t.flight_time, t.drag_coefficient + 0.1)
    f = fly_ball(t.launch_position, other, t.flight_time, drag_coefficient=t.drag_coefficient)
    assert np.linalg.norm(f.positions[-1] - t.target_position) > 0.03


def test_seeded_and_plain():
    a, b, c = sample_throws(2, 3), sample_throws(2, 3), sample_throws(2, 4)
    assert all(np.array_equal(x.launch_velocity, y.launch_velocity) for x, y in zip(a, b))
    assert not np.array_equal(a[0].launch_position, c[0].launch_position)
    assert sample_throws(0, 0) == []


@pytest.mark.parametrize("kwargs, name", [({"n": -1, "seed": 0}, "n"), ({"n": 1.5, "seed": 0}, "n"),
                                          ({"n": 10**9, "seed": 0}, "n"),   # hours of launch solves
                                          ({"n": 1, "seed": True}, "seed"),
                                          ({"n": 1, "seed": 0, "launch_time": 0.1234}, "launch_time"),
                                          ({"n": 1, "seed": 0, "start_position": (0, float("nan"), 1)}, "start_position"),
                                          ({"n": 1, "seed": 0, "drag_range": (0.7, 0.5)}, "drag_range")])
def test_bad_input_is_a_value_error_naming_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        sample_throws(**kwargs)


def test_solve_launch_velocity_rejects_bad_input():
    with pytest.raises(ValueError, match="flight_time"):
        solve_launch_velocity([8, 0, 1.5], [1, 0, 1.5], 0.0, 0.55)
    with pytest.raises(ValueError, match="target_position"):
        solve_launch_velocity([8, 0, 1.5], [1, float("nan"), 1.5], 1.2, 0.55)
    with pytest.raises(ValueError, match="drag_coefficient"):
        solve_launch_velocity([8, 0, 1.5], [1, 0, 1.5], 1.2, -0.1)


def _time_limit(seconds):
    """A context that turns a call running past ``seconds`` into a TimeoutError (a hang is a failure)."""
    import contextlib
    import signal

    @contextlib.contextmanager
    def limit():
        def stop(*_):
            raise TimeoutError(f"did not return within {seconds} s")
        previous = signal.signal(signal.SIGALRM, stop)
        signal.alarm(seconds)
        try:
            yield
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)
    return limit()


@pytest.mark.parametrize("kwargs, name", [
    ({"flight_time": 1e300}, "flight_time"),        # integrated for ever: a hang
    ({"flight_time": 100.0}, "flight_time"),        # 10 s of shooting, then no convergence
    ({"flight_time": "1.2"}, "flight_time"),        # a string was parsed
    ({"flight_time": True}, "flight_time"),
    ({"flight_time": None}, "flight_time"),         # a TypeError
    ({"launch_position": "abc"}, "launch_position"),
    ({"launch_position": {}}, "launch_position"),
    ({"target_position": [1.0, 2.0]}, "target_position"),
])
def test_solve_launch_velocity_refuses_what_it_cannot_shoot(kwargs, name):
    args = {"launch_position": [8.0, 0.0, 1.5], "target_position": [1.0, 0.0, 1.5], "flight_time": 1.2,
            "drag_coefficient": 0.55, **kwargs}
    with _time_limit(20), pytest.raises(ValueError, match=name):
        solve_launch_velocity(**args)


@pytest.mark.parametrize("kwargs, name", [
    ({"drag_range": (math.nan, 0.6)}, "drag_range"), ({"drag_range": None}, "drag_range"),
    ({"drag_range": (0.4, 0.5, 0.6)}, "drag_range"), ({"launch_time": "0.5"}, "launch_time"),
    ({"launch_time": None}, "launch_time"), ({"start_position": {}}, "start_position"),
])
def test_sample_throws_refuses_non_numbers_by_name(kwargs, name):
    """Strings, None, complex and wrong counts: a ValueError naming the argument (were a TypeError,
    or a string parsed as a number)."""
    with pytest.raises(ValueError, match=name):
        sample_throws(1, 0, **kwargs)


def test_simulation_launches_the_ball_at_its_launch_time(robot_model):
    """The closed-loop simulator's thrown-ball mode: the ball waits at the launcher, leaves at the
    launch time, and flies as the ball-only model flies it (the robot hovering far from it)."""
    from aerialswing.control import HoverReference
    from aerialswing.sim.build import build
    from aerialswing.sim.runner import RunConfig, Simulation

    t = sample_throws(1, seed=11)[0]
    sim = build(robot_model, throw_config(t))
    assert sim.model.opt.density == 1.2
    ref = HoverReference(robot_model, (0.0, 0.0, 1.5), 0.0, sim.description.default_q)
    r = Simulation(sim, robot_model, ref, config=RunConfig(duration=1.2), throw=t).run()
    times, ball = r.log["time"], r.log["ball"]
    before = times < t.launch_time - 1e-9
    assert np.abs(ball[before] - t.launch_position).max() < 1e-9
    alone = fly_ball(t.launch_position, t.launch_velocity, 0.7, drag_coefficient=t.drag_coefficient,
                     launch_time=t.launch_time)
    after = (times > t.launch_time + 0.01) & (times < t.launch_time + 0.69)
    # the log's ball is the body's xpos, one physics step behind qpos
    expected = np.array([alone.positions[int(round((s - t.launch_time) / 0.0005)) - 1] for s in times[after]])
    assert np.abs(ball[after] - expected).max() < 1e-6
    assert sim.model.body_gravcomp[sim.ball_body] == 1.0     # the model is left as it was built


@pytest.mark.parametrize("kwargs, match", [
    ({"launch_time": 5000.0}, r"^launch_time: the run \(launch_time \+ aim_time \+ 4 s\) must be at most 3600 s"),
    ({"aim_time": 1e5}, r"^aim_time: must be at most 30 s"),
])
def test_a_throw_too_long_to_simulate_names_its_argument(kwargs, match):
    """They reached RunConfig, which refused 'duration', an argument nobody passed."""
    from aerialswing.sim import simulate_throw

    with pytest.raises(ValueError, match=match):
        simulate_throw((8.0, 0.0, 1.5), (-5.0, 0.0, 4.0), **kwargs)
