"""Perturbations of the simulated robot (issue 14 §5): the data type's checks, what each field
does to MuJoCo's model (checked against MuJoCo's own derived quantities and closed forms), that
the controller keeps the nominal model, and the CLI options (exit 2 with one line)."""

import math

import mujoco
import numpy as np
import pytest

from aerialswing.cli import main
from aerialswing.control import EstimatorConfig, HoverReference
from aerialswing.sim.build import SimConfig, build
from aerialswing.sim.perturbation import NOISE_FIELDS, Perturbation, apply_to_model, scaled_estimator
from aerialswing.sim.runner import RunConfig, Simulation

SQUARE = np.array([math.pi / 2, math.pi / 2, math.pi / 2, 0.0])


@pytest.fixture(scope="module")
def sim():
    return build(config=SimConfig(ball_position=(1.5, 0.5, 1.6), start_q=tuple(SQUARE)))


def perturbed(sim, **fields):
    return apply_to_model(sim.model, Perturbation(**fields), robot_bodies=sim.robot_bodies,
                          base_body=sim.base_body, rotor_actuators=sim.rotor_actuators)


@pytest.mark.parametrize("fields, needle", [
    ({"mass_scale": 0.0}, "mass_scale must be in [0.2, 5.0], got 0.0"),
    ({"mass_scale": float("nan")}, "mass_scale must be finite, got nan"),
    ({"mass_scale": "1.1"}, "mass_scale must be a number, got '1.1'"),
    ({"mass_scale": True}, "mass_scale must be a number, got True"),
    ({"mass_scale": 10**400}, "mass_scale must be finite, got an integer of 401 digits"),   # was OverflowError
    ({"inertia_scale": 9.0}, "inertia_scale must be in [0.2, 5.0], got 9.0"),
    ({"cog_offset": (0.3, 0.0, 0.0)}, "cog_offset must be within 0.2 m"),
    ({"cog_offset": (0.0, 0.0)}, "cog_offset must have 3 numbers"),
    ({"cog_offset": (0.0, float("inf"), 0.0)}, "cog_offset[1] must be finite, got inf"),
    ({"motor_lag": 0.0}, "motor_lag must be in [0.001, 1.0], got 0.0"),
    ({"motor_lag": -0.02}, "motor_lag must be in [0.001, 1.0], got -0.02"),
    ({"thrust_scale": (0.9, 1.0, 0.0, 1.0)}, "thrust_scale must be factors in [0.1, 2]"),
    ({"noise_scale": -1.0}, "noise_scale must be in [0.0, 100.0], got -1.0"),
    ({"wind": (30.0, 0.0, 0.0)}, "wind must be at most 20 m/s"),
    ({"gust_sigma": -0.5}, "gust_sigma must be in [0.0, 20.0], got -0.5"),
])
def test_bad_fields_name_the_field_and_the_value(fields, needle):
    with pytest.raises(ValueError) as error:
        Perturbation(**fields)
    assert needle in str(error.value)


def test_nominal_is_nominal_and_describes_itself():
    assert Perturbation().is_nominal and Perturbation().describe() == "nominal"
    p = Perturbation(mass_scale=1.15, motor_lag=0.04)
    assert not p.is_nominal and p.describe() == "mass_scale=1.15, motor_lag=0.04"


def test_mass_scale_scales_mujocos_masses_and_the_total(sim):
    m = perturbed(sim, mass_scale=1.15)
    bodies = sim.robot_bodies
    np.testing.assert_allclose(m.body_mass[bodies], 1.15 * sim.model.body_mass[bodies], rtol=1e-15)
    np.testing.assert_allclose(m.body_inertia[bodies], 1.15 * sim.model.body_inertia[bodies], rtol=1e-15)
    # mj_setConst recomputed the derived subtree mass: the robot's total, the ball excluded
    assert m.body_subtreemass[sim.base_body] == pytest.approx(1.15 * sim.model.body_subtreemass[sim.base_body], rel=1e-12)
    assert m.body_mass[sim.ball_body] == sim.model.body_mass[sim.ball_body]
    # the nominal model is untouched (the perturbed one is a copy)
    assert sim.model.body_subtreemass[sim.base_body] == pytest.approx(float(sim.model.body_mass[bodies].sum()))
    assert m.body_subtreemass[sim.base_body] != sim.model.body_subtreemass[sim.base_body]


def test_inertia_scale_scales_the_rotational_inertia_only(sim):
    m = perturbed(sim, inertia_scale=0.8)
    bodies = sim.robot_bodies
    np.testing.assert_allclose(m.body_inertia[bodies], 0.8 * sim.model.body_inertia[bodies], rtol=1e-15)
    np.testing.assert_array_equal(m.body_mass, sim.model.body_mass)


def _com_in_base_frame(model, qpos, body):
    """The robot's CoG (MuJoCo's subtree_com of the base) in the base link's frame."""
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    R = d.xmat[body].reshape(3, 3)
    return R.T @ (d.subtree_com[body] - d.xpos[body])


def test_cog_offset_moves_the_whole_robots_cog_by_the_offset_in_the_base_frame(sim):
    offset = np.array([0.02, -0.01, 0.005])
    m = perturbed(sim, cog_offset=tuple(offset))
    qpos = sim.model.key("hover").qpos.copy()
    qpos[3:7] = [math.cos(0.35), 0.0, 0.0, math.sin(0.35)]      # a yawed pose: the offset turns with the base
    c0 = _com_in_base_frame(sim.model, qpos, sim.base_body)
    c1 = _com_in_base_frame(m, qpos, sim.base_body)
    np.testing.assert_allclose(c1 - c0, offset, atol=1e-12)


def test_motor_lag_is_the_rotors_time_constant_and_the_controller_keeps_the_nominal_one(sim, robot_model):
    m = perturbed(sim, motor_lag=0.06)
    np.testing.assert_array_equal(m.actuator_dynprm[sim.rotor_actuators, 0], 0.06)
    # first-order step response against its closed form: act(t) = u + (act0 - u) exp(-t / tau)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("hover").id)
    a = sim.rotor_actuators[0]
    act0, u = float(d.act[m.actuator_actadr[a]]), 15.0
    d.ctrl[a] = u
    steps = 120                                             # 60 ms at 0.5 ms
    for _ in range(steps):
        mujoco.mj_step(m, d)
    expected = u + (act0 - u) * math.exp(-steps * m.opt.timestep / 0.06)
    assert float(d.act[m.actuator_actadr[a]]) == pytest.approx(expected, rel=1e-9)
    ref = HoverReference(robot_model, (0.0, 0.0, 1.5), 0.0, SQUARE)
    run = Simulation(sim, robot_model, ref, config=RunConfig(perturbation=Perturbation(motor_lag=0.06)))
    assert run.controller.motor_time_constant == pytest.approx(0.02)
    assert float(run.m.actuator_dynprm[sim.rotor_actuators[0], 0]) == 0.06
    assert float(sim.model.actuator_dynprm[sim.rotor_actuators[0], 0]) == pytest.approx(0.02)


def test_thrust_scale_scales_what_each_rotor_delivers(sim):
    m = perturbed(sim, thrust_scale=(0.9, 1.0, 1.0, 1.0))
    d0, d1 = mujoco.MjData(sim.model), mujoco.MjData(m)
    for model, d in ((sim.model, d0), (m, d1)):
        mujoco.mj_resetDataKeyframe(model, d, model.key("hover").id)
        mujoco.mj_forward(model, d)
    rotors = sim.rotor_actuators
    np.testing.assert_allclose(d1.actuator_force[rotors], d0.actuator_force[rotors] * [0.9, 1, 1, 1], rtol=1e-12)
    with pytest.raises(ValueError, match="one factor per rotor"):
        perturbed(sim, thrust_scale=(0.9, 1.0, 1.0))


def test_noise_scale_scales_every_noise_level_and_nothing_else():
    base = EstimatorConfig()
    scaled = scaled_estimator(base, Perturbation(noise_scale=5.0))
    for name in base.__dataclass_fields__:
        factor = 5.0 if name in NOISE_FIELDS else 1.0
        assert getattr(scaled, name) == pytest.approx(factor * getattr(base, name)), name


def test_a_perturbed_hover_uses_the_nominal_model_in_the_controller(sim, robot_model):
    """Mass +15 %: the simulated robot sinks until the controller's integral and position terms
    carry the extra weight; the controller's own mass stays the nominal one."""
    ref = HoverReference(robot_model, (0.0, 0.0, 1.5), 0.0, SQUARE)
    cfg = RunConfig(duration=3.0, estimator=EstimatorConfig.perfect(), perturbation=Perturbation(mass_scale=1.15))
    run = Simulation(sim, robot_model, ref, config=cfg)
    r = run.run()
    assert run.controller.mass == pytest.approx(robot_model.mass)
    assert not r.metrics["crashed"] and not r.metrics["aborted"]
    # the thrust the motors deliver at the end carries 1.15 x the nominal weight (within 2 %)
    weight = 1.15 * robot_model.mass * 9.81
    assert float(r.log["thrust"][-1].sum()) == pytest.approx(weight, rel=0.02)


@pytest.mark.parametrize("argv, needle", [
    (["--mass-scale", "0"], "--mass-scale: mass_scale must be in [0.2, 5.0], got 0.0"),
    (["--mass-scale", "nan"], "must be finite, got nan"),
    (["--mass-scale", "heavy"], "must be a number, got 'heavy'"),
    (["--inertia-scale", "7"], "--inertia-scale: inertia_scale must be in [0.2, 5.0], got 7.0"),
    (["--cog-offset", "0.3", "0", "0"], "--cog-offset: cog_offset must be within 0.2 m"),
    (["--cog-offset", "0.01", "0"], "expected 3 arguments"),
    (["--motor-lag", "0"], "--motor-lag: motor_lag must be in [0.001, 1.0], got 0.0"),
    (["--thrust-scale", "0.9", "1", "1"], "expected 4 arguments"),
    (["--thrust-scale", "0.9", "1", "1", "5"], "--thrust-scale: thrust_scale must be factors in [0.1, 2]"),
    (["--noise-scale", "-2"], "--noise-scale: noise_scale must be in [0.0, 100.0], got -2.0"),
    (["--wind", "25", "0", "0"], "--wind: wind must be at most 20 m/s"),
    (["--gust", "-1"], "--gust: gust_sigma must be in [0.0, 20.0], got -1.0"),
])
@pytest.mark.parametrize("command", [["simulate", "--ball", "1.5", "0.5", "1.6"], ["sweep", "--n", "1"]])
def test_cli_perturbation_options_refuse_bad_values_with_exit_2(command, argv, needle, capsys):
    try:
        code = main([*command, *argv, "--no-progress"])
    except SystemExit as stop:
        code = stop.code
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("aerialswing") or "usage" in err


def test_cli_perturbation_options_reach_the_run_config(monkeypatch):
    """Every option is parsed into the Perturbation that the sweep's jobs carry."""
    import aerialswing.sim.command as command

    seen = {}

    def fake_sweep(**kwargs):
        seen.update(kwargs)
        return 0

    monkeypatch.setattr(command, "run_sweep", fake_sweep)
    assert main(["sweep", "--n", "1", "--mass-scale", "1.15", "--inertia-scale", "0.8", "--cog-offset", "0.02", "0", "0",
                 "--motor-lag", "0.04", "--thrust-scale", "0.9", "1", "1", "1", "--noise-scale", "2",
                 "--wind", "2", "0", "0", "--gust", "1"]) == 0
    assert seen["perturbation"] == Perturbation(mass_scale=1.15, inertia_scale=0.8, cog_offset=(0.02, 0.0, 0.0),
                                                motor_lag=0.04, thrust_scale=(0.9, 1.0, 1.0, 1.0), noise_scale=2.0,
                                                wind=(2.0, 0.0, 0.0), gust_sigma=1.0)
