"""aerialswing.sim: the closed-loop MuJoCo simulation of the swing (docs/simulation.md).

* :func:`build_model` (``aerialswing.sim.build.build``) / :class:`SimConfig` -- the MuJoCo model generated from the robot's URDF + TOML
  (rotor sites and thrust actuators with motor lag and drag torque, joint servos, imu, floor,
  ball, hover keyframe);
* :class:`Simulation` / :class:`RunConfig` -- estimator + controller at 500 Hz on MuJoCo at 2 kHz,
  contact events, metrics (:class:`SimResult`);
* :func:`simulate_swing` -- plan -> flight -> hit -> recovery for one ball; :func:`sample_envelope`
  and :func:`aggregate` for sweeps;
* :func:`measure_restitution` -- the ball/strings restitution measurement used to tune contacts;
* :func:`sample_throws` / :class:`Throw` / :func:`throw_config` -- thrown balls (issue 13): the
  throw envelope, launch velocities solved with drag; the ball flies through MuJoCo's own fluid
  model (``aerialswing.sim.ball``: :func:`fly_ball`, :func:`reference_flight`);
* :func:`simulate_throw` / :class:`ThrowSettings` / :class:`ThrowRun` -- one thrown ball in the
  closed loop: tracked, predicted, replanned at 50 Hz, swung at (``aerialswing.sim.throw``;
  docs/replanning.md).
"""

from aerialswing.sim.ball import BallFlight, fly_ball, reference_flight
from aerialswing.sim.build import RobotDescription, SimConfig, SimModel
from aerialswing.sim.build import build as build_model
from aerialswing.sim.calibration import measure_restitution
from aerialswing.sim.runner import RunConfig, SimResult, Simulation
from aerialswing.sim.scenario import (NoFeasibleSwing, ScenarioError, aggregate, sample_envelope,
                                      simulate_swing)
from aerialswing.sim.throw import ThrowRun, ThrowSettings, simulate_throw
from aerialswing.sim.throws import Throw, sample_throws, solve_launch_velocity, throw_config

__all__ = ["BallFlight", "Throw", "fly_ball", "reference_flight", "sample_throws", "solve_launch_velocity",
           "throw_config", "NoFeasibleSwing", "RobotDescription", "RunConfig", "ScenarioError", "SimConfig", "SimModel", "SimResult", "Simulation",
           "ThrowRun", "ThrowSettings", "aggregate", "build_model", "measure_restitution",
           "sample_envelope", "simulate_swing", "simulate_throw"]
