"""The controller flying the MuJoCo model (no planner): hover under the default noise, and a
quintic point-to-point move with a racket sweep. Bounds are stated here and in docs/simulation.md."""

import math

import numpy as np
import pytest

from aerialswing.control import EstimatorConfig, HoverReference, QuinticReference
from aerialswing.sim.build import SimConfig, build
from aerialswing.sim.runner import RunConfig, Simulation

SQUARE = np.array([math.pi / 2, math.pi / 2, math.pi / 2, 0.0])


@pytest.fixture(scope="module")
def sim():
    return build(config=SimConfig(start_cog_position=(0.0, 0.0, 1.5)))


def test_hover_under_noise_for_10_s(sim, robot_model):
    ref = HoverReference(robot_model, (0.0, 0.0, 1.5), 0.0, SQUARE)
    run = Simulation(sim, robot_model, ref, config=RunConfig(duration=10.0, seed=3), recovery_point=(0, 0, 1.5))
    r = run.run()
    log, m = r.log, r.metrics
    err = np.linalg.norm(log["cog"] - np.array([0, 0, 1.5]), axis=1)
    assert not m["crashed"]
    # 2 mm / 0.5 deg estimate noise: the CoG stays within 2 cm, RMS below 1 cm
    assert err.max() < 0.02, err.max()
    assert m["tracking_rms_m"] < 0.01
    assert m["max_tilt_deg"] < 3.0
    assert m["max_yaw_error_deg"] < 3.0
    # thrusts stay inside the range with margin: no saturation while hovering
    assert m["rotor_saturation_s"] < 0.1
    assert log["thrust"].min() > 1.0 and log["thrust"].max() < 20.0
    assert m["recovered"]


def test_hover_with_a_perfect_estimate_is_still(sim, robot_model):
    """Sanity: with no noise the closed loop sits at the set point (sub-millimetre)."""
    ref = HoverReference(robot_model, (0.0, 0.0, 1.5), 0.0, SQUARE)
    cfg = RunConfig(duration=2.0, estimator=EstimatorConfig.perfect())
    r = Simulation(sim, robot_model, ref, config=cfg).run()
    assert np.abs(r.log["cog"][-50:] - np.array([0, 0, 1.5])).max() < 1e-3


def test_tracks_a_quintic_move_with_a_racket_sweep(sim, robot_model):
    """1.6 m diagonal climb in 2 s (peak 1.5 m/s, 2.6 m/s^2) while the racket sweeps 2 rad in 0.8 s."""
    q_end = SQUARE.copy()
    q_end[3] = 2.0
    end = (1.2, 0.9, 2.0)
    ref = QuinticReference(robot_model, (0.0, 0.0, 1.5), end, 2.0, t_start=0.3, q_start=SQUARE, q_end=q_end,
                           joint_t_start=0.8, joint_duration=0.8)
    run = Simulation(sim, robot_model, ref, config=RunConfig(settle_time=2.0, seed=5), recovery_point=end)
    r = run.run()
    log, m = r.log, r.metrics
    err = np.linalg.norm(log["cog"] - log["cog_ref"], axis=1)
    assert not m["crashed"]
    assert err.max() < 0.05, err.max()            # bound: 5 cm during the move
    assert m["tracking_rms_m"] < 0.02
    assert np.abs(log["q"][:, 3] - log["q_ref"][:, 3]).max() < 0.05   # racket follows within 0.05 rad
    assert m["recovered"] and m["recovery_time_s"] is not None
    assert np.linalg.norm(log["cog"][-1] - np.asarray(end)) < 0.02


@pytest.mark.parametrize("kwargs, match", [
    (dict(position_p=[1e308, 16.0, 25.0]), r"^position_p\[0\]: must be in \[0, 10000\] 1/s\^2"),
    (dict(attitude_p=[150.0, -1.0, 9.0]), r"^attitude_p\[1\]: must be in \[0, 100000\] 1/s\^2"),
    (dict(attitude_d=[20.0, 20.0]), r"^attitude_d: must be 3 gains \(x, y, z\), got shape \(2,\)"),
    (dict(position_i="2"), r"^position_i must be numeric, got a string"),
    (dict(tilt_max=2.0), r"^tilt_max: must be in \[0, 1\.5708\] rad"),
    (dict(acceleration_max=10**30), r"^acceleration_max: must be in \[0, 100\] m/s\^2"),
])
def test_controller_gains_are_checked_where_they_are_given(kwargs, match):
    """ControllerGains checked nothing: a gain of 1e308 or a negative one flew NaN thrusts, a
    string failed as a TypeError in the first control tick. The defaults and safe_gains pass."""
    from aerialswing.control.controller import ControllerGains
    from aerialswing.control.supervisor import safe_gains

    with pytest.raises(ValueError, match=match):
        ControllerGains(**kwargs)
    assert ControllerGains().position_p.tolist() == [16.0, 16.0, 25.0] and safe_gains().tilt_max > 0
