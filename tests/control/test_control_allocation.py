"""Allocation with saturation priorities, checked against the wrench it must produce."""

import numpy as np
import pytest

from aerialswing.control import allocate

LO, HI = 1.0, 20.0


@pytest.fixture(scope="module")
def A(robot_model):
    return robot_model.allocation(np.array([np.pi / 2, np.pi / 2, np.pi / 2, 0.0]))


def test_feasible_wrench_is_reproduced_exactly(A, robot_model):
    f_hover = robot_model.hover_thrusts(np.array([np.pi / 2, np.pi / 2, np.pi / 2, 0.0]))
    w = A @ f_hover + np.array([3.0, 0.2, -0.3, 0.05])
    f, saturated = allocate(A, w, LO, HI)
    assert not saturated
    assert np.allclose(A @ f, w, atol=1e-9)


def test_too_much_yaw_is_dropped_first(A):
    w = np.array([40.0, 0.5, -0.4, 3.0])       # 3 N m of yaw: far beyond the drag authority
    f, saturated = allocate(A, w, LO, HI)
    assert saturated
    assert f.min() >= LO - 1e-9 and f.max() <= HI + 1e-9
    out = A @ f
    assert np.allclose(out[:3], w[:3], atol=1e-9)           # thrust, roll, pitch kept exactly
    assert 0.0 < out[3] < w[3]                              # yaw reduced, same sign
    # and it is the largest feasible yaw: a bit more breaks a limit
    f_more = np.linalg.solve(A, [*w[:3], out[3] * 1.01])
    assert f_more.min() < LO - 1e-9 or f_more.max() > HI + 1e-9


def test_thrust_gives_way_before_roll_pitch(A):
    w = np.array([79.0, 3.0, 0.0, 0.0])        # near full collective with a large roll torque
    f, saturated = allocate(A, w, LO, HI)
    out = A @ f
    assert saturated
    assert f.min() >= LO - 1e-9 and f.max() <= HI + 1e-9
    assert np.isclose(out[1], 3.0, atol=1e-9) and np.isclose(out[2], 0.0, atol=1e-9)
    assert out[0] < 79.0


def test_impossible_roll_is_scaled_within_range(A):
    w = np.array([40.0, 50.0, 0.0, 0.0])
    f, saturated = allocate(A, w, LO, HI)
    assert saturated
    assert f.min() >= LO - 1e-9 and f.max() <= HI + 1e-9
    assert (A @ f)[1] > 0.0
