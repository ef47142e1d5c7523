"""aerialswing.sim: the closed-loop MuJoCo simulation of the swing (docs/simulation.md).

* :func:`build` / :class:`SimConfig` -- the MuJoCo model generated from the robot's URDF + TOML
  (rotor sites and thrust actuators with motor lag and drag torque, joint servos, imu, floor,
  ball, hover keyframe);
* :class:`Simulation` / :class:`RunConfig` -- estimator + controller at 500 Hz on MuJoCo at 2 kHz,
  contact events, metrics (:class:`SimResult`);
* :func:`simulate_swing` -- plan -> flight -> hit -> recovery for one ball; :func:`sample_envelope`
  and :func:`aggregate` for sweeps;
* :func:`measure_restitution` -- the ball/strings restitution measurement used to tune contacts.

Importing this package does not import ``mujoco`` until a submodule is used.
"""

from __future__ import annotations

_EXPORTS = {
    "build": "aerialswing.sim.build", "SimConfig": "aerialswing.sim.build", "SimModel": "aerialswing.sim.build",
    "RobotDescription": "aerialswing.sim.build",
    "Simulation": "aerialswing.sim.runner", "RunConfig": "aerialswing.sim.runner", "SimResult": "aerialswing.sim.runner",
    "simulate_swing": "aerialswing.sim.scenario", "sample_envelope": "aerialswing.sim.scenario",
    "aggregate": "aerialswing.sim.scenario", "ScenarioError": "aerialswing.sim.scenario",
    "measure_restitution": "aerialswing.sim.calibration",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'aerialswing.sim' has no attribute {name!r}")
