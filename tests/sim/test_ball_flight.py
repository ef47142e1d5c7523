"""The thrown ball's flight in MuJoCo's own fluid model (issue 13 §1), checked against first
principles: the drag law itself, the closed forms of quadratic drag (vertical throw: time to apex,
apex height, velocity decay; horizontal, without gravity: v0 / (1 + k v0 t)), SciPy's DOP853 as
a second engine, and the robot left as it was by the air."""

import math

import mujoco
import numpy as np
import pytest

from aerialswing.sim.ball import (AIR_DENSITY, BALL_AREA, BALL_MASS, BALL_RADIUS, build_ball_model, fly_ball,
                                  launch, reference_flight, set_air)
from aerialswing.sim.build import RobotDescription, SimConfig, build, build_spec

G = 9.80665    # standard gravity: the robot description's, which the simulator flies the ball under


def k_of(c_d):
    """dv/dt = -k |v| v for F = 1/2 rho C_d A |v| v."""
    return 0.5 * AIR_DENSITY * c_d * BALL_AREA / BALL_MASS


@pytest.mark.parametrize("c_d", [0.45, 0.55, 0.65])
def test_mujoco_deceleration_is_half_rho_cd_a_v2_over_m(c_d):
    m = build_ball_model(c_d, viscosity=0.0)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    for _ in range(20):
        v = rng.normal(size=3)
        v *= rng.uniform(0.5, 30.0) / np.linalg.norm(v)
        d.qvel[:] = 0.0
        d.qvel[0:3] = v
        mujoco.mj_forward(m, d)
        speed = np.linalg.norm(v)
        expected = -0.5 * AIR_DENSITY * c_d * math.pi * BALL_RADIUS**2 * speed * v / BALL_MASS
        assert np.allclose(d.qacc[0:3] - m.opt.gravity, expected, rtol=1e-9, atol=1e-12)
    # at rest only gravity: no buoyancy, no force without motion
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    assert np.allclose(d.qacc[0:3], [0, 0, -G], atol=1e-12)


def test_viscous_term_is_stokes_law():
    m_v = build_ball_model(0.55)
    m_0 = build_ball_model(0.55, viscosity=0.0)
    v = np.array([3.0, -1.0, 2.0])
    acc = []
    for m in (m_v, m_0):
        d = mujoco.MjData(m)
        d.qvel[0:3] = v
        mujoco.mj_forward(m, d)
        acc.append(d.qacc[0:3].copy())
    stokes = -6 * math.pi * BALL_RADIUS * 1.8e-5 * v / BALL_MASS
    assert np.allclose(acc[0] - acc[1], stokes, rtol=1e-9, atol=1e-15)


def test_vertical_throw_matches_the_closed_form():
    """Up: v(t) = sqrt(g/k) tan(atan(v0 sqrt(k/g)) - sqrt(g k) t), apex at
    t_a = atan(v0 sqrt(k/g)) / sqrt(g k), height ln(1 + k v0^2 / g) / (2k)."""
    c_d, v0, dt = 0.55, 12.0, 5e-5
    k = k_of(c_d)
    m = build_ball_model(c_d, timestep=dt, viscosity=0.0)
    f = fly_ball([0, 0, 0], [0, 0, v0], 1.3, model=m)
    t_apex = math.atan(v0 * math.sqrt(k / G)) / math.sqrt(G * k)
    h_apex = math.log(1 + k * v0**2 / G) / (2 * k)
    vz = f.velocities[:, 2]
    i = int(np.nonzero(vz <= 0)[0][0])
    t_cross = f.times[i - 1] + dt * vz[i - 1] / (vz[i - 1] - vz[i])
    assert abs(t_cross - t_apex) < 2 * dt
    assert abs(f.positions[:, 2].max() - h_apex) < 1e-3 * h_apex      # drag-free: 7.34 m; here 6.42 m
    assert h_apex < v0**2 / (2 * G) - 0.5
    up = f.times < t_apex - 0.05
    closed = math.sqrt(G / k) * np.tan(math.atan(v0 * math.sqrt(k / G)) - math.sqrt(G * k) * f.times[up])
    assert np.abs(vz[up] - closed).max() < 2e-3


def test_horizontal_decay_without_gravity_is_v0_over_1_plus_k_v0_t():
    c_d, v0, dt = 0.55, 15.0, 5e-5
    k = k_of(c_d)
    m = build_ball_model(c_d, timestep=dt, viscosity=0.0)
    m.opt.gravity[:] = 0.0
    f = fly_ball([0, 0, 0], [v0, 0, 0], 1.0, model=m)
    v_closed = v0 / (1 + k * v0 * f.times)
    x_closed = np.log1p(k * v0 * f.times) / k
    assert np.abs(f.velocities[:, 0] - v_closed).max() < 1e-4 * v0
    assert np.abs(f.positions[:, 0] - x_closed).max() < 1e-3
    assert v_closed[-1] < 0.8 * v0       # the drag is not negligible over this second
    assert np.abs(f.positions[:, 1:]).max() == 0.0


def test_mujoco_flight_agrees_with_dop853_and_converges_at_first_order():
    """The second engine: SciPy's DOP853 on the same force law (viscosity on). MuJoCo's
    semi-implicit step is first order: 10x smaller step, ~10x smaller error."""
    p0, v0 = np.array([7.0, -2.0, 1.5]), np.array([-6.0, 1.5, 6.5])
    errors = []
    for dt in (5e-4, 5e-5):
        f = fly_ball(p0, v0, 1.8, drag_coefficient=0.6, timestep=dt)
        r = reference_flight(p0, v0, f.times[::10], drag_coefficient=0.6)
        errors.append(np.linalg.norm(f.positions[::10] - r.positions, axis=1).max())
    assert errors[0] < 6e-3 and errors[1] < 6e-4
    assert 7.0 < errors[0] / errors[1] < 13.0


def _robot_flight(spec_config, air: bool):
    """Fly the robot alone (gravity off, no actuation) with a linear and a yaw velocity."""
    desc = RobotDescription.load()
    spec = build_spec(desc, spec_config)
    if air:
        set_air(spec)
    m = spec.compile()
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    d.qpos[2] = 3.0
    d.qvel[0:3] = [3.0, -1.0, 0.5]
    d.qvel[5] = 2.0
    for _ in range(1000):
        mujoco.mj_step(m, d)
    return d.qpos[:7].copy()


def test_air_leaves_the_robot_as_it_was():
    """With the ball flying through air (opt.density, opt.viscosity > 0) the robot's bodies are
    shielded from MuJoCo's inertia-box fluid model: its free flight is the one without air; the
    same air without the shield visibly brakes it (so this test can fail)."""
    still = _robot_flight(SimConfig(ball_position=(5.0, 5.0, 1.0)), air=False)
    shielded = _robot_flight(SimConfig(ball_position=(5.0, 5.0, 1.0), ball_drag_coefficient=0.55), air=False)
    unshielded = _robot_flight(SimConfig(ball_position=(5.0, 5.0, 1.0)), air=True)
    assert np.abs(shielded - still).max() < 1e-7      # measured 1.3e-9 (the 1 um shields)
    assert np.abs(unshielded - still).max() > 1e-2    # measured 6 cm


def test_full_model_ball_flies_as_the_ball_only_model():
    """The ball in the full scene (robot hovering open loop, released by sim.ball.launch) flies
    exactly as in the ball-only model that the tests and sample_throws' checks use."""
    sim = build(config=SimConfig(ball_position=(6.0, 2.0, 1.5), ball_drag_coefficient=0.5))
    m = sim.model
    assert m.opt.density == 1.2 and m.opt.viscosity == 1.8e-5
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("hover").id)
    for _ in range(200):            # held still before the launch
        mujoco.mj_step(m, d)
    assert np.allclose(d.xpos[sim.ball_body], [6.0, 2.0, 1.5], atol=1e-9)
    v0 = np.array([-5.0, -1.0, 5.0])
    qa = m.jnt_qposadr[m.body_jntadr[sim.ball_body]]
    try:
        launch(m, d, v0)
        ball = []
        for _ in range(2000):
            mujoco.mj_step(m, d)
            ball.append(d.qpos[qa:qa + 3].copy())     # xpos lags one step (computed before integration)
    finally:
        m.body_gravcomp[sim.ball_body] = 1.0
    alone = fly_ball([6.0, 2.0, 1.5], v0, 1.0, drag_coefficient=0.5)
    assert np.abs(np.array(ball) - alone.positions[1:]).max() < 1e-9


@pytest.mark.parametrize("kwargs, name", [
    ({"times": [math.nan] * 3}, "times"),           # the solver never ended
    ({"times": [0.0, 1e300]}, "times"),             # integrated for ever
    ({"times": 1.0}, "times"), ({"times": []}, "times"), ({"times": [1.0, 0.5]}, "times"),
    ({"drag_coefficient": math.nan}, "drag_coefficient"),   # the solver never ended
    ({"drag_coefficient": math.inf}, "drag_coefficient"),
    ({"drag_coefficient": 1j}, "drag_coefficient"),  # the imaginary part was dropped
    ({"drag_coefficient": "0.5"}, "drag_coefficient"),
    ({"launch_velocity": "abc"}, "launch_velocity"), ({"launch_position": {}}, "launch_position"),
    ({"gravity": -9.8}, "gravity"),
])
def test_reference_flight_refuses_bad_input_by_name(kwargs, name):
    """reference_flight is public (``aerialswing.sim``): bad input is a ValueError naming the
    argument, before the solver runs (NaN or huge times and a NaN drag coefficient hung it)."""
    import signal

    def stop(*_):
        raise TimeoutError("reference_flight did not return within 20 s")

    args = {"launch_position": [5.0, 0.0, 1.5], "launch_velocity": [-4.0, 0.0, 3.0], "times": [0.0, 0.5],
            **kwargs}
    previous = signal.signal(signal.SIGALRM, stop)
    signal.alarm(20)
    try:
        with pytest.raises(ValueError, match=name):
            reference_flight(**args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("kwargs, name", [({"duration": math.nan}, "duration"), ({"duration": 1e9}, "duration"),
                                          ({"duration": -1.0}, "duration"), ({"launch_position": [1, 2]}, "launch_position"),
                                          ({"launch_velocity": "abc"}, "launch_velocity")])
def test_fly_ball_refuses_bad_input_by_name(kwargs, name):
    """A NaN duration was 'cannot convert float NaN to integer', 1e9 s an attempt to allocate 2e12 steps."""
    args = {"launch_position": [5.0, 0.0, 1.5], "launch_velocity": [-4.0, 0.0, 3.0], "duration": 0.01, **kwargs}
    with pytest.raises(ValueError, match=name):
        fly_ball(**args)
