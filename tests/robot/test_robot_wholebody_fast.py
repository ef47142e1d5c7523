"""The C++ default path of the whole-body check against the numpy implementation it replaced.

``inverse_dynamics(method="fast")`` runs the C++ kernels (``aerialswing/wholebody.hpp``); the
previous numpy implementation (``flatness`` / ``_fast`` / ``_solve_allocation`` /
``_sampling_error``, now in ``numpy_wholebody.py`` beside this file, used only here) is composed
side by side and must agree to rounding, the feasibility decision of ``check_whole_body`` must
agree with the full per-sample flags, and ``check_whole_body_pieces`` must equal separate
``check_whole_body`` calls.
"""

import numpy as np
import numpy_wholebody as ref_np
import pytest
from robot_helpers import SQUARE, poly_trajectory

from aerialswing import robot
from aerialswing.robot import wholebody as wb


def general_path(model, p, v, a, j, s, yaw, q, qd, qdd, yaw_rate=0.0, yaw_acc=0.0):
    """The previous numpy implementation (flatness + _fast + _solve_allocation)."""
    p, v, a, j, s, yaw, q, qd, qdd, yr, ya = wb._inputs(model, wb._Trajectory(p, v, a, j, s, yaw, q, qd, qdd,
                                                                         yaw_rate, yaw_acc))
    fk = ref_np.PlanarKinematics.from_model(model)
    with np.errstate(invalid="ignore", divide="ignore"):
        R, omega, omega_dot, thrust, (b1, b2, b3) = ref_np.flatness(model.mass, model.gravity, a, j, s, yaw, yr, ya)
        ag = a.T.copy()
        ag[2] += model.gravity
        acc_b = np.array([ref_np._dot(b1, ag), ref_np._dot(b2, ag), ref_np._dot(b3, ag)])
        torque, G, rotors, joint_moment = ref_np._fast(model, fk, acc_b, omega, omega_dot, q, qd, qdd)
        f, cond = ref_np._solve_allocation(model, fk, rotors, G, thrust, torque)
        drag = model.drag_ratio * model.rotor_spin * fk.rotor_sign
        joint_torques = fk.sign[1:] * (joint_moment + (f * drag) @ fk.rotor_in_sub)
    return dict(attitude=R, body_rate=omega.T, angular_acceleration=omega_dot.T, total_thrust=thrust,
                torque=torque.T, rotor_thrusts=f, joint_torques=joint_torques, allocation_condition=cond,
                base_position=p - np.einsum("kij,kj->ki", R, G))


def reference_check(model, t, ids, q, qd, margin):
    """check_whole_body's per-sample flags, without the all-finite fast path."""
    f, tau = ids.rotor_thrusts, ids.joint_torques
    finite_state = np.isfinite(ids.total_thrust + ids.attitude[:, :, 0].sum(1) + ids.torque.sum(1))
    good = np.isfinite(f.sum(1))
    good_tau = np.isfinite(tau.sum(1))
    singular = finite_state & (ids.allocation_condition < model.singular_tolerance)
    nonfinite = ~finite_state | (finite_state & ~singular & ~(good & good_tau))
    err = ref_np._sampling_error(t, f, good)
    lo, hi, tol = model.thrust_min + margin + err, model.thrust_max - margin - err, 1e-9
    flags = {
        "non_finite": nonfinite, "singular_allocation": singular,
        "joint_angle": ((q < model.joint_position_min - tol) | (q > model.joint_position_max + tol)).any(1),
        "joint_velocity": (np.abs(qd) > model.joint_velocity_max + tol).any(1),
        "rotor_low": good & (f < lo).any(1), "rotor_high": good & (f > hi).any(1),
        "joint_torque": good_tau & (np.abs(tau) > model.joint_torque_max).any(1),
    }
    first, reason = None, "ok"
    for name in wb._REASONS:
        idx = np.flatnonzero(flags[name])
        if idx.size and (first is None or idx[0] < first):
            first, reason = int(idx[0]), name
    return reason, first, err


def random_case(rng, model, move_links, scalar_yaw, K=9):
    q0 = np.r_[rng.uniform(0.9, 1.5, 3), rng.uniform(-2, 2)][: model.n_joints]
    args, _ = poly_trajectory(rng, model.n_joints, q0, np.linspace(0, 1, K), joint_scale=0.3)
    args = list(args)
    if not move_links:
        n = model.n_joints - 1
        args[6][:, :n] = q0[:n]
        args[7][:, :n] = 0.0
        args[8][:, :n] = 0.0
    if scalar_yaw:
        args[5] = float(args[5][0])
    return args


@pytest.mark.parametrize("move_links", [False, True])
@pytest.mark.parametrize("scalar_yaw", [False, True])
def test_lean_path_equals_general_path(hydrus, move_links, scalar_yaw):
    rng = np.random.default_rng(11 + 2 * move_links + scalar_yaw)
    for _ in range(25):
        args = random_case(rng, hydrus, move_links, scalar_yaw)
        fast = hydrus.inverse_dynamics(*args)
        ref = general_path(hydrus, *args)
        for name, want in ref.items():
            got = getattr(fast, name)
            assert got.shape == want.shape, name
            scale = max(1.0, float(np.abs(want).max()))
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * scale, err_msg=name)


def test_lean_path_moving_yaw_and_k1(hydrus):
    rng = np.random.default_rng(5)
    args = random_case(rng, hydrus, True, False)
    fast = hydrus.inverse_dynamics(*args, yaw_rate=0.3, yaw_acceleration=-0.2)
    ref = general_path(hydrus, *args, 0.3, -0.2)
    for name, want in ref.items():
        np.testing.assert_allclose(getattr(fast, name), want, rtol=0, atol=1e-12, err_msg=name)
    # one sample given as (3,) vectors and (n,) joint arrays
    one = [x[0] if isinstance(x, np.ndarray) else x for x in args]
    fast = hydrus.inverse_dynamics(*one)
    ref = general_path(hydrus, *one)
    for name, want in ref.items():
        np.testing.assert_allclose(getattr(fast, name), want, rtol=0, atol=1e-12, err_msg=name)


def test_singular_layout_lean_equals_general(hydrus_bare):
    K = 5
    z = np.zeros((K, 3))
    q = np.zeros((K, 3))                            # straight line: collinear rotors
    fast = hydrus_bare.inverse_dynamics(z, z, z, z, z, 0.0, q, q, q)
    ref = general_path(hydrus_bare, z, z, z, z, z, 0.0, q, q, q)
    assert np.isnan(fast.rotor_thrusts).all() and np.isnan(ref["rotor_thrusts"]).all()
    np.testing.assert_array_equal(fast.allocation_condition, ref["allocation_condition"])


def test_check_decisions_equal_per_sample_flags(hydrus):
    """Random trajectories against tightened limits: every reason occurs; same reason, index, error."""
    weak = robot.load_hydrus(racket_torque_max=0.02, racket_velocity_max=1.5)
    rng = np.random.default_rng(3)
    seen = set()
    for i in range(120):
        model = weak if i % 2 else hydrus
        args = random_case(rng, model, bool(i % 3), bool(i % 4 == 0), K=21)
        if i % 7 == 0:
            args[2] = args[2].copy()
            args[2][:] = (0.0, 0.0, -model.gravity)    # free fall: non-finite attitude
        t = np.linspace(0.0, 1.0, 21)
        margin = float(rng.choice([0.0, 2.0, 5.0]))
        chk = model.check_whole_body(t, *args, thrust_margin=margin)
        reason, first, err = reference_check(model, t, chk.inverse_dynamics, args[6], args[7], margin)
        assert (chk.reason, chk.index) == (reason, first)
        assert chk.feasible == (reason == "ok")
        assert chk.sampling_error == err
        seen.add(reason)
    assert {"ok", "rotor_low", "rotor_high", "joint_velocity", "joint_torque", "non_finite"} <= seen


def test_pieces_equal_separate_checks(hydrus):
    rng = np.random.default_rng(8)
    for trial in range(10):
        pieces = []
        t0 = 0.0
        for k in range(3):
            K = [13, 7, 1][k]
            args = random_case(rng, hydrus, trial % 2 == 1, True, K=max(K, 2))[: 10]
            args = [x[:K] if isinstance(x, np.ndarray) else x for x in args]
            if trial % 3 == 0:
                args[5] = 0.4                           # one fixed yaw for all pieces
            t = t0 + np.linspace(0.0, 0.5, K) if K > 1 else np.array([t0])
            t0 = float(t[-1]) + 0.1
            pieces.append((t, *args))
        margin = [0.0, 1.0][trial % 2]
        joint = hydrus.check_whole_body_pieces(pieces, thrust_margin=margin)
        assert len(joint) == 3
        for piece, got in zip(pieces, joint):
            want = hydrus.check_whole_body(*piece, thrust_margin=margin)
            assert (got.feasible, got.reason, got.time, got.index) == (want.feasible, want.reason, want.time,
                                                                      want.index)
            assert got.sampling_error == pytest.approx(want.sampling_error, rel=1e-12, abs=1e-15)
            for name in wb._ID_FIELDS:
                np.testing.assert_allclose(getattr(got.inverse_dynamics, name), getattr(want.inverse_dynamics, name),
                                           rtol=0, atol=1e-12, err_msg=name)


def test_pieces_planner_layout_and_errors(hydrus):
    """Approach + recovery + final hover, racket moving, link joints still: the planner's call."""
    t = np.linspace(0.0, 1.0, 51)
    q = np.tile(np.r_[SQUARE, 0.0], (51, 1))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    q[:, 3] = -0.5 + 0.8 * t ** 2
    qd[:, 3] = 1.6 * t
    qdd[:, 3] = 1.6
    pos = np.c_[t, 0.2 * t, 1.5 + 0.1 * t ** 3]
    vel = np.c_[np.ones_like(t), 0.2 * np.ones_like(t), 0.3 * t ** 2]
    acc = np.c_[0 * t, 0 * t, 0.6 * t]
    jerk = np.c_[0 * t, 0 * t, 0.6 + 0 * t]
    snap = np.zeros((51, 3))
    z1 = np.zeros((1, 3))
    pieces = [(t[:30], pos[:30], vel[:30], acc[:30], jerk[:30], snap[:30], 0.2, q[:30], qd[:30], qdd[:30]),
              (t[29:], pos[29:], vel[29:], acc[29:], jerk[29:], snap[29:], 0.2, q[29:], qd[29:], qdd[29:]),
              (np.array([1.5]), pos[-1:], z1, z1, z1, z1, 0.2, q[-1:], np.zeros((1, 4)), np.zeros((1, 4)))]
    joint = hydrus.check_whole_body_pieces(pieces, thrust_margin=0.5)
    for piece, got in zip(pieces, joint):
        want = hydrus.check_whole_body(*piece, thrust_margin=0.5)
        assert (got.reason, got.index) == (want.reason, want.index)
        assert got.sampling_error == pytest.approx(want.sampling_error, rel=1e-9, abs=1e-15)
        # the same arithmetic per sample; BLAS may round a longer batch differently (1 ulp)
        np.testing.assert_allclose(got.inverse_dynamics.rotor_thrusts, want.inverse_dynamics.rotor_thrusts,
                                   rtol=0, atol=1e-13)
    assert hydrus.check_whole_body_pieces([]) == []
    with pytest.raises(ValueError, match=r"pieces\[1\]"):
        hydrus.check_whole_body_pieces([pieces[0], pieces[1][:9]])
    with pytest.raises(ValueError, match="times"):
        hydrus.check_whole_body_pieces([(t[:5][::-1], *pieces[0][1:])])
    with pytest.raises(ValueError, match="cog_jerk"):
        bad = list(pieces[0])
        bad[4] = bad[4].copy()
        bad[4][3, 0] = np.nan
        hydrus.check_whole_body_pieces([bad])
    with pytest.raises(ValueError, match="thrust_margin"):
        hydrus.check_whole_body_pieces(pieces, thrust_margin=-1.0)


def test_control_quantities_equal_the_per_method_calls(hydrus):
    """model.control_quantities (the controller's re-evaluation) gives the very numbers of cog,
    inertia_cog and allocation."""
    rng = np.random.default_rng(4)
    n = hydrus.n_joints
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, n)
        cs, inertia, A = hydrus.control_quantities(q, 1e-5)
        qs = np.repeat(q[None], 2 * n + 1, 0)
        for k in range(n):
            qs[2 * k, k] += 1e-5
            qs[2 * k + 1, k] -= 1e-5
        np.testing.assert_array_equal(cs, hydrus.cog(qs))
        np.testing.assert_array_equal(inertia, hydrus.inertia_cog(q))
        np.testing.assert_array_equal(A, hydrus.allocation(q))


def test_pieces_reference_path(hydrus):
    """method="pinocchio" goes through the reference path and gives the separate checks' results."""
    rng = np.random.default_rng(21)
    pieces = []
    for K, t0 in ((5, 0.0), (3, 1.0)):
        args = random_case(rng, hydrus, True, True, K=K)
        pieces.append((t0 + np.linspace(0.0, 0.4, K), *args))
    joint = hydrus.check_whole_body_pieces(pieces, method="pinocchio")
    for piece, got in zip(pieces, joint):
        want = hydrus.check_whole_body(*piece, method="pinocchio")
        assert (got.reason, got.index) == (want.reason, want.index)
        np.testing.assert_allclose(got.inverse_dynamics.rotor_thrusts, want.inverse_dynamics.rotor_thrusts,
                                   rtol=0, atol=1e-12)
        fast = hydrus.check_whole_body(*piece)
        np.testing.assert_allclose(got.inverse_dynamics.rotor_thrusts, fast.inverse_dynamics.rotor_thrusts,
                                   rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="method"):
        hydrus.check_whole_body_pieces(pieces, method="magic")
