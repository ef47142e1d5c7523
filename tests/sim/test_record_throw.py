"""The replay's record of a thrown ball (``sim.record.record_throw``): the planned path is the
one the robot flew — each plan from the time it took effect to the next switch — checked against
a second source, the reference the controller itself logged at every control step; the phases
tile the simulation clock; the record survives its run file."""

from types import SimpleNamespace

import numpy as np
import pytest

from aerialswing.sim import simulate_throw
from aerialswing.sim.record import RunRecord, record_throw
from aerialswing.sim.throw_command import DEMO_THROW
from aerialswing.sim.throws import sample_throws


def phase_at(phases, t):
    return next(name for name, start, end in phases if start <= t < end)


@pytest.fixture(scope="module")
def thrown(robot_model):
    count, seed, index = DEMO_THROW
    t = sample_throws(count, seed)[index]
    run = simulate_throw(t.launch_position, t.launch_velocity, seed=0, drag_coefficient=t.drag_coefficient,
                         robot_model=robot_model, frame_rate=30.0, aim_time=t.flight_time)
    assert len(run.record.taken) >= 2          # the demo throw switches plans: the case to check
    return run, record_throw(run, robot_model)


def test_the_planned_path_is_the_reference_the_controller_flew(thrown):
    run, record = thrown
    time, reference = np.asarray(run.log["time"]), np.asarray(run.log["cog_ref"])
    after = time >= record.plan_time[0]
    assert record.plan_time[0] == pytest.approx(run.record.taken[0][0])
    path = np.stack([np.interp(time[after], record.plan_time, record.plan_cog[:, k]) for k in range(3)], axis=1)
    # linear interpolation between samples at most 34 ms apart of a path at < 5 m/s, < 10 m/s²
    assert np.abs(path - reference[after]).max() < 2e-3


def test_the_phases_tile_the_clock_and_hold_the_hit(thrown):
    run, record = thrown
    phases = record.phases
    assert phases[0][:2] == ("hover", 0.0) and phases[-1][2] == np.inf
    assert all(a[2] == b[1] for a, b in zip(phases, phases[1:]))            # contiguous
    assert all(a[0] != b[0] for a, b in zip(phases, phases[1:]))            # no phase split by a switch
    assert phase_at(phases, run.throw.launch_time + 1e-6) == "hover, the ball in flight"
    assert record.hit and phase_at(phases, record.contact_time) == "hit"
    at, last, _ = run.record.taken[-1]
    assert record.planned_hit_time == pytest.approx(at + last.hit_time)
    assert abs(record.contact_time - record.planned_hit_time) < 0.05


def test_the_record_survives_its_run_file(thrown, tmp_path):
    _, record = thrown
    loaded = RunRecord.load(record.save(tmp_path / "throw.run.json"))
    assert np.array_equal(loaded.plan_cog, record.plan_cog) and loaded.phases == record.phases
    assert loaded.candidates.size == 0 and np.array_equal(loaded.ball_position, record.ball_position)


def test_a_run_without_a_plan_has_no_record(robot_model):
    never = SimpleNamespace(record=SimpleNamespace(taken=[]))
    with pytest.raises(ValueError, match="never switched to a plan"):
        record_throw(never, robot_model)


def test_without_a_plan_the_phases_are_the_hover_and_the_ball_in_flight():
    from aerialswing.viz.phases import flown_phases

    assert [tuple(p) for p in flown_phases(0.5, [])] == [("hover", 0.0, 0.5),
                                                          ("hover, the ball in flight", 0.5, np.inf)]
