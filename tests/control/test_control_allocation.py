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


def test_float_twin_equals_allocate_in_every_branch(robot_model):
    """allocate_floats (the controller's per-tick path) against allocate on random wrenches around
    hover, many saturated: the same branch (saturated flag) and the same thrusts to rounding."""
    from aerialswing.control.allocation import allocate_floats

    rng = np.random.default_rng(2)
    seen = {False: 0, True: 0}
    for _ in range(400):
        q = np.r_[rng.uniform(0.6, 1.9, 3), rng.uniform(-2, 2)]
        A = robot_model.allocation(q)
        inv = np.linalg.inv(A)
        w = np.array([rng.uniform(0, 90), *rng.normal(0, [1.5, 1.5, 0.6])])
        want, sat = allocate(A, w, LO, HI, inv)
        cols = [inv[:, k].tolist() for k in range(4)]
        got, sat_f = allocate_floats(cols, w.tolist(), (inv @ w).tolist(), LO, HI)
        assert sat_f == sat
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
        seen[sat] += 1
    assert seen[False] > 20 and seen[True] > 100
