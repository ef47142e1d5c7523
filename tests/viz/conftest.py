"""One simulated swing (the demo's ball) with video frames, shared by the replay and video tests."""

import pytest


@pytest.fixture(scope="session")
def demo_swing():
    """(robot model, SwingRun with frames at 30/s and 120/s around the hit, planner diagnostics)."""
    from aerialswing.sim.command import DEMO_BALL, SwingRequest, run_one

    diagnostics: dict = {}
    model, run = run_one(SwingRequest(DEMO_BALL, seed=0), progress=False, frame_rate=30.0,
                         diagnostics=diagnostics)
    return model, run, diagnostics


@pytest.fixture(scope="session")
def demo_record(demo_swing):
    from aerialswing.sim.command import _slow_window
    from aerialswing.sim.record import record_run

    model, run, diagnostics = demo_swing
    return record_run(run, model, diagnostics, slow_motion_window=_slow_window(run.plan))


@pytest.fixture(scope="session")
def demo_replay(demo_record, tmp_path_factory):
    from aerialswing.viz.replay import write_replay

    return write_replay(demo_record, tmp_path_factory.mktemp("replay") / "replay.html")
