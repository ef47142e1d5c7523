"""The whole-body pre-screen of the recovery tries (``selection._verify``) only skips tries whose
full check fails: every try it marks is checked here in full, alone, with ``check_whole_body``."""

import numpy as np
import pytest

from aerialswing.planning import SamplingSettings, plan_swing
from aerialswing.planning import selection
from aerialswing.robot import load_hydrus


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


def test_prescreened_tries_fail_their_full_check(model, monkeypatch):
    marked = []
    original_rejects = selection._prescreen_rejects
    original_pieces = selection._pieces

    def pieces(context, pose, parts, swing):
        out = original_pieces(context, pose, parts, swing)
        pieces.last = (context, pose, parts, swing)
        return out

    def rejects(model_, check, lengths, margin):
        result = original_rejects(model_, check, lengths, margin)
        context, pose, parts, swing = pieces.last
        tail = parts[len(parts) - len(lengths):]
        for (recovery, head, hit_time), skip in zip(tail, result):
            if skip:
                marked.append((context, pose, recovery, hit_time, swing, margin))
        return result

    monkeypatch.setattr(selection, "_pieces", pieces)
    monkeypatch.setattr(selection, "_prescreen_rejects", rejects)
    for seed in range(12):
        for fraction in (0.5, 1.0):
            plan_swing(model, (0, 0, 1.5), (1.5, 0.5, 1.4), start_yaw=None,
                       swing_torque_fraction=fraction,
                       sampling=SamplingSettings(candidates=2000, seed=seed, threads=1))
    assert len(marked) >= 5, len(marked)   # the pre-screen did skip tries in these scenarios
    dt = SamplingSettings().check_dt
    for context, pose, recovery, hit_time, swing, margin in marked:
        boundaries = [seg.start - hit_time for seg in swing.trajectory.segments]
        fine = dt / 4.0 * np.arange(1, 8)
        times = hit_time + selection._time_grid(recovery.duration, dt, boundaries + list(fine))
        piece = selection._piece(context, pose, recovery, times, hit_time, swing)
        check = model.check_whole_body(*piece, thrust_margin=margin)
        assert not check.feasible
        assert check.reason in ("rotor_low", "rotor_high", "joint_torque")
