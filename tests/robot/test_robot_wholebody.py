"""Whole-body inverse dynamics, flatness map and feasibility check (issue 3, section 4).

Second methods: Pinocchio's centroidal dynamics + RNEA (the reference path), finite differences of
the attitude and of Pinocchio's centroidal momentum along the trajectory, forward dynamics (ABA)
driven by the computed thrusts and joint torques, and closed-form hover/vertical-acceleration cases.
"""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from robot_helpers import SQUARE, poly_trajectory

from aerialswing import robot
from aerialswing.robot.model import euler_rate_body

seeds = st.integers(0, 2**32 - 1)


def square_q(model, racket=0.0):
    return np.r_[SQUARE, racket][: model.n_joints]


@seed(201)
@settings(max_examples=12, deadline=None, derandomize=True)
@given(seeds, st.booleans(), st.floats(-0.5, 0.5))
def test_fast_path_matches_pinocchio_reference(hydrus, s, move_links, yaw_rate):
    rng = np.random.default_rng(s)
    t = np.linspace(0, 1, 7)
    q0 = np.r_[rng.uniform(0.9, 1.5, 3), rng.uniform(-2, 2)]
    args, _ = poly_trajectory(rng, 4, q0, t, joint_scale=0.3)
    if not move_links:
        for k in (6, 7, 8):
            args[k][:, :3] = q0[:3] if k == 6 else 0.0
    yr = np.full(t.size, yaw_rate)
    fast = hydrus.inverse_dynamics(*args, yaw_rate=yr, yaw_acceleration=0.1)
    ref = hydrus.inverse_dynamics(*args, yaw_rate=yr, yaw_acceleration=0.1, method="pinocchio")
    for name in ("torque", "rotor_thrusts", "joint_torques", "base_position", "allocation_condition"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), atol=1e-9, err_msg=name)


@seed(202)
@settings(max_examples=10, deadline=None, derandomize=True)
@given(seeds, st.floats(-0.4, 0.4), st.floats(-0.3, 0.3))
def test_flatness_attitude_rates_by_finite_differences(hydrus, s, yaw_rate, yaw_acc):
    rng = np.random.default_rng(s)
    _, at = poly_trajectory(rng, 4, square_q(hydrus), [0.0])
    t0, h = 0.4, 1e-5
    times = np.array([t0 - h, t0, t0 + h])
    args = list(at(times))
    yaw = args[5][1] + yaw_rate * (times - t0) + 0.5 * yaw_acc * (times - t0) ** 2
    args[5] = yaw
    out = hydrus.inverse_dynamics(*args, yaw_rate=yaw_rate + yaw_acc * (times - t0), yaw_acceleration=yaw_acc)
    R = out.attitude
    assert np.abs(R[1].T @ R[1] - np.eye(3)).max() < 1e-12 and np.linalg.det(R[1]) == pytest.approx(1.0)
    # the requested ZYX yaw
    assert math.atan2(R[1][1, 0], R[1][0, 0]) == pytest.approx(math.remainder(yaw[1], 2 * math.pi), abs=1e-10)
    W = R[1].T @ (R[2] - R[0]) / (2 * h)
    assert out.body_rate[1] == pytest.approx([W[2, 1], W[0, 2], W[1, 0]], abs=1e-6)
    assert out.angular_acceleration[1] == pytest.approx((out.body_rate[2] - out.body_rate[0]) / (2 * h), abs=1e-4)
    # translational balance: R e3 T / m - g e3 = a
    acc = R[1][:, 2] * out.total_thrust[1] / hydrus.mass - np.r_[0, 0, hydrus.gravity]
    assert acc == pytest.approx(args[2][1], abs=1e-12)


@seed(203)
@settings(max_examples=10, deadline=None, derandomize=True)
@given(seeds)
def test_torque_is_rate_of_centroidal_angular_momentum(hydrus, s):
    """tau = R^T dh_G/dt with h_G from Pinocchio's computeCentroidalMomentum, differentiated numerically."""
    rng = np.random.default_rng(s)
    _, at = poly_trajectory(rng, 4, np.r_[rng.uniform(0.9, 1.5, 3), 0.3], [0.0], joint_scale=0.4)
    t0, h = 0.3, 1e-5
    times = np.array([t0 - h, t0, t0 + h])
    args = at(times)
    out = hydrus.inverse_dynamics(*args)
    pm = hydrus._pin
    data = pm.createData()
    hs = []
    for k in range(3):
        qf = hydrus._full_q(args[6][k], out.base_position[k], out.attitude[k])
        # base linear velocity does not change the angular momentum about the CoG (it adds m (c - G) x v = 0)
        v = np.r_[0, 0, 0, out.body_rate[k], args[7][k]]
        hs.append(pin.computeCentroidalMomentum(pm, data, qf, v).angular.copy())
    tau_fd = out.attitude[1].T @ (hs[2] - hs[0]) / (2 * h)
    assert out.torque[1] == pytest.approx(tau_fd, abs=2e-5 * max(1.0, np.abs(tau_fd).max()))
    # and the rotors deliver it: allocation(q) f = [T, tau]
    A = hydrus.allocation(args[6][1])
    assert A @ out.rotor_thrusts[1] == pytest.approx(np.r_[out.total_thrust[1], out.torque[1]], abs=1e-9)


@seed(204)
@settings(max_examples=10, deadline=None, derandomize=True)
@given(seeds)
def test_forward_dynamics_reproduces_the_trajectory(hydrus, s):
    """Feed the computed thrusts and joint torques to forward dynamics (ABA): the trajectory comes back."""
    rng = np.random.default_rng(s)
    _, at = poly_trajectory(rng, 4, np.r_[rng.uniform(0.9, 1.5, 3), 0.2], [0.0], joint_scale=0.4)
    t0, h = 0.5, 1e-4
    times = t0 + h * np.arange(-2, 3)
    args = at(times)
    out = hydrus.inverse_dynamics(*args)
    pb = out.base_position
    k = 2
    R = out.attitude[k]
    roll, pitch, yaw = math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]), math.atan2(R[1, 0], R[0, 0])
    E = euler_rate_body(roll, pitch)
    s_ = np.r_[pb[k], roll, pitch, yaw, args[6][k]]
    sd = np.r_[(pb[k + 1] - pb[k - 1]) / (2 * h), np.linalg.solve(E, out.body_rate[k]), args[7][k]]
    sdd = hydrus.forward_dynamics(s_, sd, out.rotor_thrusts[k], out.joint_torques[k])
    assert sdd[6:] == pytest.approx(args[8][k], abs=1e-6)                       # joint accelerations
    Edot = robot.model._euler_rate_body_dot_times(roll, pitch, sd[3:6])
    assert E @ sdd[3:6] + Edot == pytest.approx(out.angular_acceleration[k], abs=1e-5)
    fd = (-pb[k + 2] + 16 * pb[k + 1] - 30 * pb[k] + 16 * pb[k - 1] - pb[k - 2]) / (12 * h * h)
    assert sdd[:3] == pytest.approx(fd, abs=2e-5)                                # base acceleration


def test_hover_from_first_principles(hydrus):
    K = 5
    q = np.tile(square_q(hydrus, 0.7), (K, 1))
    z = np.zeros((K, 3))
    out = hydrus.inverse_dynamics(np.tile([1.0, 2.0, 1.5], (K, 1)), z, z, z, z, 0.3, q, np.zeros_like(q),
                                  np.zeros_like(q))
    f_hover = hydrus.hover_thrusts(q[0])
    assert out.rotor_thrusts == pytest.approx(np.tile(f_hover, (K, 1)), abs=1e-10)
    c, s = math.cos(0.3), math.sin(0.3)
    assert out.attitude[0] == pytest.approx(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), abs=1e-14)
    assert np.abs(out.body_rate).max() == 0 and np.abs(out.torque).max() < 1e-12
    # yaw joints hold still against gravity for free; they carry the yaw drag of the rotors beyond them
    drag = hydrus.drag_ratio * hydrus.rotor_spin * f_hover
    expect = [drag[1:].sum(), drag[2:].sum(), drag[3:].sum(), 0.0]
    assert out.joint_torques[0] == pytest.approx(expect, abs=1e-12)
    assert out.base_position[0] == pytest.approx(np.r_[1.0, 2.0, 1.5] - out.attitude[0] @ hydrus.cog(q[0]), abs=1e-14)


def test_racket_reaction_torque(hydrus):
    """Racket angular acceleration alone: the base must supply -(racket's angular momentum rate) about the CoG."""
    K = 3
    q = np.tile(square_q(hydrus), (K, 1))
    qdd = np.zeros_like(q)
    qdd[:, 3] = 2.0
    z = np.zeros((K, 3))
    out = hydrus.inverse_dynamics(np.zeros((K, 3)), z, z, z, z, 0.0, q, np.zeros_like(q), qdd)
    # By hand: q_dot = 0, so the torque is h evaluated with accelerations in place of velocities. The
    # racket spins about its joint (base origin at the square, racket along -y); the rest of the robot
    # translates (omega = 0 is imposed) so that the total CoG stays put.
    ins = hydrus._pin.inertias[5]
    m_r, M = ins.mass, hydrus.mass
    r = np.array([ins.lever[1], -ins.lever[0], ins.lever[2]])     # racket CoG in base axes
    G = hydrus.cog(q[0])
    G_rest = (G * M - m_r * r) / (M - m_r)
    a_rel = np.cross([0, 0, 2.0], r)                              # racket CoG acceleration relative to the base
    a_base = -m_r * a_rel / M
    expect = ins.inertia @ [0, 0, 2.0] + m_r * np.cross(r - G, a_rel + a_base) \
        + (M - m_r) * np.cross(G_rest - G, a_base)
    assert out.torque[0] == pytest.approx(expect, abs=1e-12)
    # the racket servo drives the racket about its joint (at the base origin here): Izz q_ddot + m r x a
    tau_r = ins.inertia[2, 2] * 2.0 + m_r * np.cross(r, a_rel + a_base)[2]
    assert out.joint_torques[0, 3] == pytest.approx(tau_r, abs=1e-12)


# ------------------------------------------------------------------ feasibility check
def vertical(model, times, jerk_z, q=None):
    K = times.size
    q = np.tile(square_q(model) if q is None else q, (K, 1))
    acc = np.zeros((K, 3))
    acc[:, 2] = jerk_z * times
    jerk = np.zeros((K, 3))
    jerk[:, 2] = jerk_z
    z = np.zeros((K, 3))
    return (times, z, z, acc, jerk, z, 0.0, q, np.zeros_like(q), np.zeros_like(q))


def test_hover_is_feasible(hydrus):
    t = np.linspace(0, 2, 201)
    chk = hydrus.check_whole_body(*vertical(hydrus, t, 0.0))
    assert chk.feasible and chk.reason == "ok" and chk.time is None
    assert chk.sampling_error == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("jerk, reason", [(10.0, "rotor_high"), (-10.0, "rotor_low")])
def test_first_rotor_limit_time_from_first_principles(hydrus, jerk, reason):
    """Vertical acceleration a(t) = j t at a fixed shape scales the hover thrusts by (g + a)/g."""
    t = np.linspace(0, 2, 401)
    chk = hydrus.check_whole_body(*vertical(hydrus, t, jerk))
    f_h = hydrus.hover_thrusts(square_q(hydrus))
    g = hydrus.gravity
    if reason == "rotor_high":
        t_star = (20.0 * g / f_h.max() - g) / jerk
    else:
        t_star = (1.0 * g / f_h.min() - g) / jerk
    assert not chk.feasible and chk.reason == reason
    assert t_star <= chk.time < t_star + (t[1] - t[0]) + 1e-12
    # with a margin the limit binds earlier
    early = hydrus.check_whole_body(*vertical(hydrus, t, jerk), thrust_margin=1.0)
    assert early.reason == reason and early.time < chk.time


def test_joint_limits_reported(hydrus):
    t = np.linspace(0, 1, 11)
    args = list(vertical(hydrus, t, 0.0))
    qd = np.zeros((11, 4))
    qd[6:, 3] = 9.0                                   # racket faster than its 8 rad/s servo from t = 0.6
    args[8] = qd
    chk = hydrus.check_whole_body(*args)
    assert (chk.reason, chk.time) == ("joint_velocity", pytest.approx(0.6))
    args = list(vertical(hydrus, t, 0.0))
    q = args[7].copy()
    q[3:, 0] = 1.7                                    # joint1 beyond pi/2 from t = 0.3
    args[7] = q
    chk = hydrus.check_whole_body(*args)
    assert (chk.reason, chk.time) == ("joint_angle", pytest.approx(0.3))


def test_joint_torque_limit(hydrus):
    weak = robot.load_hydrus(racket_torque_max=0.05)
    t = np.linspace(0, 1, 11)
    args = list(vertical(weak, t, 0.0))
    qdd = np.zeros((11, 4))
    qdd[4:, 3] = 3.0
    args[9] = qdd
    chk = weak.check_whole_body(*args, thrust_margin=0.0)
    assert chk.reason == "joint_torque" and chk.time == pytest.approx(0.4)
    assert abs(chk.inverse_dynamics.joint_torques[4, 3]) > 0.05
    assert hydrus.check_whole_body(*args).reason != "joint_torque"


def test_singular_shape_reported_not_inverted(hydrus_bare):
    T = 1.0
    t = np.linspace(0, T, 101)
    K = t.size
    q = np.outer(1 - t / T, SQUARE)                  # unfold the square into the straight line
    qd = np.tile(-SQUARE / T, (K, 1))
    z = np.zeros((K, 3))
    chk = hydrus_bare.check_whole_body(t, z, z, z, z, z, 0.0, q, qd, np.zeros_like(q))
    cond = np.array([hydrus_bare.allocation_condition(qk) for qk in q])
    first = int(np.argmax(cond < hydrus_bare.singular_tolerance))
    # the joints' 0.5 rad/s servo limit binds first (1.57 rad/s here): raise it to see the singularity
    assert chk.reason == "joint_velocity" and chk.time == 0.0
    fast = robot.load_hydrus(racket=False, joints={n: {"velocity_max": 5.0} for n in ("joint1", "joint2", "joint3")})
    chk = fast.check_whole_body(t, z, z, z, z, z, 0.0, q, qd, np.zeros_like(q))
    assert chk.reason in ("singular_allocation", "rotor_low", "rotor_high")
    ids = chk.inverse_dynamics
    assert np.isnan(ids.rotor_thrusts[first:]).all() and np.isfinite(ids.rotor_thrusts[:first]).all()
    line = fast.check_whole_body(t[-3:], z[-3:], z[-3:], z[-3:], z[-3:], z[-3:], 0.0, q[-3:] * 0, 0 * qd[-3:],
                                 np.zeros((3, 3)))
    assert (line.reason, line.time) == ("singular_allocation", t[-3])


def test_free_fall_is_non_finite(hydrus):
    t = np.linspace(0, 1, 5)
    args = list(vertical(hydrus, t, 0.0))
    acc = np.zeros((5, 3))
    acc[2:, 2] = -hydrus.gravity                      # zero thrust: attitude undefined
    args[3] = acc
    chk = hydrus.check_whole_body(*args)
    assert (chk.reason, chk.time) == ("non_finite", 0.5)


def test_sampling_error_brackets_a_dense_grid(hydrus):
    rng = np.random.default_rng(9)
    _, at = poly_trajectory(rng, 4, square_q(hydrus), [0.0], scale=0.5, joint_scale=0.2)
    coarse_t = np.linspace(0, 1, 51)
    chk = hydrus.check_whole_body(coarse_t, *at(coarse_t))
    dense = hydrus.inverse_dynamics(*at(np.linspace(0, 1, 2001))).rotor_thrusts
    f = chk.inverse_dynamics.rotor_thrusts
    assert chk.sampling_error > 0
    assert dense.max() <= f.max() + chk.sampling_error + 1e-9
    assert dense.min() >= f.min() - chk.sampling_error - 1e-9


def test_five_rotors_fast_matches_reference(five_rotor_files):
    """Min-norm allocation with moving rotor hubs (N = 5, link joints moving)."""
    m = robot.load(*five_rotor_files)
    rng = np.random.default_rng(4)
    args, _ = poly_trajectory(rng, 4, np.r_[1.2, 1.3, 1.1, 0.0], np.linspace(0, 1, 6))
    fast = m.inverse_dynamics(*args)
    ref = m.inverse_dynamics(*args, method="pinocchio")
    np.testing.assert_allclose(fast.rotor_thrusts, ref.rotor_thrusts, atol=1e-9)
    np.testing.assert_allclose(fast.joint_torques, ref.joint_torques, atol=1e-9)


# ------------------------------------------------------------------ bad input
def test_bad_trajectory_input(hydrus):
    t = np.linspace(0, 1, 4)
    args = list(vertical(hydrus, t, 0.0))
    bad = list(args)
    bad[5] = bad[5].copy()
    bad[5][2, 1] = np.nan
    with pytest.raises(ValueError, match="cog_snap"):
        hydrus.check_whole_body(*bad)
    bad = list(args)
    bad[7] = bad[7][:, :3]
    with pytest.raises(ValueError, match=r"^q: expected shape \(4, 4\)"):
        hydrus.check_whole_body(*bad)
    bad = list(args)
    bad[0] = t[::-1]
    with pytest.raises(ValueError, match="times"):
        hydrus.check_whole_body(*bad)
    with pytest.raises(ValueError, match="thrust_margin"):
        hydrus.check_whole_body(*args, thrust_margin=-1)
    with pytest.raises(ValueError, match="yaw"):
        hydrus.inverse_dynamics(*args[1:6], np.zeros(3), *args[7:])
    with pytest.raises(ValueError, match="method"):
        hydrus.inverse_dynamics(*args[1:], method="magic")


@pytest.mark.parametrize("index, name", [(0, "times"), (1, "cog_position"), (5, "cog_snap"),
                                         (6, "yaw"), (7, "q"), (9, "q_ddot")])
def test_strings_and_booleans_are_not_trajectories(hydrus, index, name):
    """np.asarray(x, dtype=float) parsed a string array ('0.25' -> 0.25) and read booleans as
    0/1: a trajectory of text was checked as numbers. Now the package's rule (ValueError)."""
    args = list(vertical(hydrus, np.linspace(0, 1, 4), 0.0))
    for bad in (np.asarray(args[index]).astype(str), np.asarray(args[index]).astype(bool)):
        wrong = list(args)
        wrong[index] = bad
        with pytest.raises(ValueError, match=rf"^{name} must be a real number or array, got a"):
            hydrus.check_whole_body(*wrong)
        if index:
            with pytest.raises(ValueError, match=rf"^{name} must be a real number or array"):
                hydrus.inverse_dynamics(*wrong[1:])
    for margin in ("0.5", True):
        with pytest.raises(ValueError, match=r"^thrust_margin"):
            hydrus.check_whole_body(*args, thrust_margin=margin)
    for rate in (True, np.asarray("0.5")):
        with pytest.raises(ValueError, match=r"^yaw_rate must be a real number or array"):
            hydrus.check_whole_body(*args, yaw_rate=rate)


@seed(205)
@settings(max_examples=5, deadline=None, derandomize=True)
@given(seeds)
def test_fast_path_matches_reference_without_racket(hydrus_bare, s):
    rng = np.random.default_rng(s)
    args, _ = poly_trajectory(rng, 3, rng.uniform(0.9, 1.5, 3), np.linspace(0, 1, 5), joint_scale=0.3)
    fast = hydrus_bare.inverse_dynamics(*args)
    ref = hydrus_bare.inverse_dynamics(*args, method="pinocchio")
    for name in ("torque", "rotor_thrusts", "joint_torques"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), atol=1e-9, err_msg=name)


def test_five_link_shape_with_racket_moved(tmp_path):
    """Another multilink from files only: a fifth link (joint4, rotor5) and the racket on link5."""
    import copy
    import xml.etree.ElementTree as ET
    from pathlib import Path

    from robot_helpers import mujoco_model
    src = Path(robot.model.HYDRUS_DIR)
    root = ET.parse(src / "hydrus.urdf").getroot()
    by_name = {(el.tag, el.get("name")): el for el in root}
    link5 = copy.deepcopy(by_name[("link", "link4")])
    link5.set("name", "link5")
    rotor5 = copy.deepcopy(by_name[("link", "rotor4")])
    rotor5.set("name", "rotor5")
    mount = copy.deepcopy(by_name[("joint", "rotor4_mount")])
    mount.set("name", "rotor5_mount")
    mount.find("parent").set("link", "link5")
    mount.find("child").set("link", "rotor5")
    joint4 = copy.deepcopy(by_name[("joint", "joint3")])
    joint4.set("name", "joint4")
    joint4.find("parent").set("link", "link4")
    joint4.find("child").set("link", "link5")
    by_name[("joint", "racket_joint")].find("parent").set("link", "link5")
    for el in (link5, rotor5, mount, joint4):
        root.append(el)
    (tmp_path / "penta.urdf").write_text(ET.tostring(root, encoding="unicode"))
    text = (src / "hydrus.toml").read_text()
    text = text.replace("default_q = [1.5707963267948966, 1.5707963267948966, 1.5707963267948966, 0.0]",
                        "default_q = [1.2566370614359172, 1.2566370614359172, 1.2566370614359172, "
                        "1.2566370614359172, 0.0]")
    text = text.replace("[joints.racket_joint]", "[joints.joint4]\nposition_min = -1.5707963267948966\n"
                        "position_max = 1.5707963267948966\nvelocity_max = 0.5\ntorque_max = 10.0\n\n"
                        "[joints.racket_joint]")
    text += '\n[[rotors]]\nframe = "rotor5"\nlink = "link5"\nposition = [0.3, 0.0, 0.013]\n' \
            'axis = [0.0, 0.0, 1.0]\nspin = -1\n'
    (tmp_path / "penta.toml").write_text(text)
    m = robot.load(tmp_path / "penta.urdf", tmp_path / "penta.toml")
    assert m.joint_names == ["joint1", "joint2", "joint3", "joint4", "racket_joint"] and m.n_rotors == 5
    q = m.default_q
    f = m.hover_thrusts(q)
    assert m.allocation(q) @ f == pytest.approx([m.mass * 9.80665, 0, 0, 0], abs=1e-9)
    assert m.allocation_condition(q) > 0.5
    rng = np.random.default_rng(8)
    args, _ = poly_trajectory(rng, 5, np.r_[q[:4], 0.3], np.linspace(0, 1, 5), joint_scale=0.2)
    fast = m.inverse_dynamics(*args)
    ref = m.inverse_dynamics(*args, method="pinocchio")
    np.testing.assert_allclose(fast.rotor_thrusts, ref.rotor_thrusts, atol=1e-9)
    np.testing.assert_allclose(fast.joint_torques, ref.joint_torques, atol=1e-9)
    # paper mass matrix against MuJoCo for this shape too
    import mujoco
    mj = mujoco_model(m.urdf_path)
    d = mujoco.MjData(mj)
    s = np.r_[0.1, -0.2, 1.0, 0.2, -0.1, 0.4, q[:4] * 0.7, 0.5]
    d.qpos[:3] = s[:3]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, robot.euler_zyx_to_matrix(*s[3:6]).ravel())
    d.qpos[3:7] = quat
    d.qpos[7:] = s[6:]
    mujoco.mj_forward(mj, d)
    M = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, d, M)
    J = np.eye(mj.nv)
    J[3:6, 3:6] = euler_rate_body(s[3], s[4])
    assert np.abs(m.mass_matrix(s) - J.T @ M @ J).max() < 1e-9


@pytest.mark.parametrize("piece", [{}, set(), None, 5])
def test_a_piece_that_is_no_tuple_is_named(piece):
    """A dict or set as a piece raised TypeError ('unhashable type: slice') from the yaw test that
    looked into it first; None and 5 a TypeError from len()."""
    model = robot.load_hydrus()
    with pytest.raises(ValueError, match=r"^pieces\[0\]: expected a tuple"):
        model.check_whole_body_pieces([piece])
