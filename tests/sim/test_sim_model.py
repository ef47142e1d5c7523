"""The generated MuJoCo model: structure, Menagerie conventions, stepping without warnings."""

import math

import mujoco
import numpy as np
import pytest

from aerialswing.sim.build import BALL_MASS, BALL_RADIUS, RobotDescription, SimConfig, build, mujoco_allocation
from aerialswing.sim.calibration import measure_restitution


def test_structure_follows_the_description(sim_with_ball):
    s = sim_with_ball
    m = s.model
    desc = RobotDescription.load()
    # names: rotor sites + thrust actuators, imu site + sensors, hover keyframe
    for i in range(1, len(desc.rotors) + 1):
        assert m.site(f"thrust{i}").id >= 0
        a = m.actuator(f"thrust{i}")
        assert np.allclose(a.ctrlrange, [desc.thrust_min, desc.thrust_max])
        assert m.actuator_dyntype[a.id] == mujoco.mjtDyn.mjDYN_FILTEREXACT
        assert math.isclose(m.actuator_dynprm[a.id, 0], 0.02)
    assert m.site("imu").id >= 0
    for name in ("body_gyro", "body_linacc", "body_quat"):
        assert m.sensor(name).id >= 0
    assert m.key("hover").id == 0
    # masses: robot + racket as in the URDF, ball 57 g
    assert math.isclose(m.body_subtreemass[s.base_body], 3.7246 + 0.30, rel_tol=1e-6)
    assert math.isclose(m.body_mass[s.ball_body], BALL_MASS)
    assert np.allclose(m.body_ipos[s.ball_body], 0.0)      # centre of mass at the ball centre
    assert math.isclose(m.geom_size[s.ball_geom, 0], BALL_RADIUS)
    # servos respect the joint limits: force range = torque limit, joint range = angle limit
    for name in desc.joint_names:
        lim = desc.joints[name]
        a = m.actuator(name)
        assert np.allclose(a.forcerange, [-lim["torque_max"], lim["torque_max"]])
        assert np.allclose(m.joint(name).range, [lim["position_min"], lim["position_max"]])
    assert len(s.racket_head_geoms) == 1


def test_thrust_actuator_makes_force_along_axis_and_drag_torque(sim_with_ball):
    """Apply one rotor's thrust at a time (gravity off) and read the actuator's generalized force
    on the free joint: force f along the site's z, yaw torque -drag_ratio * spin * f about it."""
    s = sim_with_ball
    m = s.model
    d = mujoco.MjData(m)
    desc = s.description
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    for k, a in enumerate(s.rotor_actuators):
        f = 7.0
        d.act[:] = 0.0
        d.act[m.actuator_actadr[a]] = f
        mujoco.mj_fwdActuation(m, d)
        site = m.actuator_trnid[a, 0]
        R = d.site_xmat[site].reshape(3, 3)
        base = s.base_body
        # free joint generalized force: world force (dofs 0-2), torque in the body frame (3-5)
        qf = d.qfrc_actuator[:6]
        assert np.allclose(qf[:3], R[:, 2] * f, atol=1e-9)
        Rb = d.xmat[base].reshape(3, 3)
        r = d.site_xpos[site] - d.xpos[base]
        expected_torque = np.cross(r, R[:, 2] * f) + R[:, 2] * (-desc.drag_ratio * desc.rotors[k]["spin"] * f)
        assert np.allclose(Rb @ qf[3:6], expected_torque, atol=1e-9)


def test_hover_keyframe_balances_gravity(sim_with_ball):
    """With the hover keyframe's thrusts (already at steady state in the motor filters) the robot
    stays put for 1 s open loop: forces and torques about the CoG balance."""
    s = sim_with_ball
    m = s.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    com0 = d.subtree_com[s.base_body].copy()
    assert np.allclose(com0, SimConfig().start_cog_position, atol=1e-9)
    A = mujoco_allocation(m, d, s.rotor_actuators, com0)
    w = A @ d.ctrl[s.rotor_actuators]
    assert math.isclose(w[0], m.body_subtreemass[s.base_body] * 9.80665, rel_tol=1e-9)
    assert np.allclose(w[1:], 0.0, atol=1e-9)
    for _ in range(int(1.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    # open loop any residual would grow quadratically; the servos' small motions keep it tiny
    assert np.linalg.norm(d.subtree_com[s.base_body] - com0) < 0.02
    assert d.xmat[s.base_body][8] > math.cos(math.radians(2.0))


def test_steps_under_random_control_noise_without_warnings(sim_with_ball):
    s = sim_with_ball
    m = s.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(7)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    for _ in range(2000):
        d.ctrl[:] = np.clip(s.hover_ctrl + rng.normal(0.0, 0.05, m.nu) * (hi - lo), lo, hi)
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning), [(i, w.number) for i, w in enumerate(d.warning) if w.number]
    assert np.all(np.isfinite(d.qpos))


def test_falls_to_the_floor_and_rests_without_warnings():
    """Thrust at minimum: the robot drops onto the floor, its legs touch it, nothing blows up."""
    s = build(config=SimConfig(start_cog_position=(0.0, 0.0, 0.6)))
    m = s.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.ctrl[s.rotor_actuators] = m.actuator_ctrlrange[s.rotor_actuators, 0]
    for _ in range(int(2.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)
    assert d.ncon > 0
    assert abs(d.qvel[2]) < 0.05                        # at rest on the floor
    assert 0.0 < d.subtree_com[s.base_body][2] < 0.6


def test_ball_hangs_still_until_struck(sim_with_ball):
    s = sim_with_ball
    m = s.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    p0 = d.xpos[s.ball_body].copy()
    assert np.allclose(p0, [1.2, 0.8, 1.6])
    for _ in range(2000):
        mujoco.mj_step(m, d)
    assert np.linalg.norm(d.xpos[s.ball_body] - p0) < 1e-9
    m.body_gravcomp[s.ball_body] = 0.0
    try:
        for _ in range(200):          # 0.1 s free fall: 4.9 cm
            mujoco.mj_step(m, d)
        assert math.isclose(p0[2] - d.xpos[s.ball_body][2], 0.5 * 9.80665 * 0.1**2, rel_tol=0.02)
    finally:
        m.body_gravcomp[s.ball_body] = 1.0


@pytest.mark.parametrize("speed", [3.0, 10.0])
def test_ball_restitution_against_strings_is_about_075(speed):
    r = measure_restitution(speed)
    assert 0.70 <= r["restitution"] <= 0.80, r
    # a tennis ball stays on the strings for a few milliseconds
    assert 0.002 <= r["contact_duration_s"] <= 0.008


def test_bad_ball_positions_are_rejected():
    with pytest.raises(ValueError, match="floor"):
        build(config=SimConfig(ball_position=(1.0, 0.0, 0.01)))
    with pytest.raises(ValueError, match="finite"):
        build(config=SimConfig(ball_position=(1.0, float("nan"), 1.0)))


@pytest.mark.parametrize("kwargs, name", [
    ({"timestep": 0.0}, "timestep"), ({"timestep": float("nan")}, "timestep"),   # failed deep in a run
    ({"timestep": 1e-9}, "timestep"), ({"timestep": "0.001"}, "timestep"),
    ({"motor_time_constant": float("nan")}, "motor_time_constant"),
    ({"link_servo_time_constant": -0.05}, "link_servo_time_constant"),
    ({"servo_target_margin": -1.0}, "servo_target_margin"),
    ({"start_cog_position": (0.0, float("nan"), 1.5)}, "start_cog_position"),
    ({"start_yaw": "0"}, "start_yaw"), ({"start_q": (0.0, float("nan"), 0.0, 0.0)}, "start_q"),
    ({"ball_drag_coefficient": 0.0}, "drag_coefficient"),
])
def test_sim_config_names_its_bad_fields(kwargs, name):
    with pytest.raises(ValueError, match=name):
        SimConfig(**kwargs)
