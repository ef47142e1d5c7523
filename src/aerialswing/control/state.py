"""Plain data the controller sees and writes."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class StateEstimate:
    """What the controller knows about the robot at ``time``.

    ``base_position`` and ``base_orientation`` (3x3 rotation, body to world) are those of the
    base link (the URDF root); ``base_linear_velocity`` is in the world frame,
    ``base_angular_velocity`` in the base-link frame (what a gyro on the base link reads).
    Joint arrays follow ``model.joint_names`` (racket joint last).
    """

    time: float
    base_position: np.ndarray
    base_orientation: np.ndarray
    base_linear_velocity: np.ndarray
    base_angular_velocity: np.ndarray
    joint_positions: np.ndarray
    joint_velocities: np.ndarray

    def copy(self) -> "StateEstimate":
        return StateEstimate(
            float(self.time),
            np.array(self.base_position, dtype=float),
            np.array(self.base_orientation, dtype=float),
            np.array(self.base_linear_velocity, dtype=float),
            np.array(self.base_angular_velocity, dtype=float),
            np.array(self.joint_positions, dtype=float),
            np.array(self.joint_velocities, dtype=float),
        )


@dataclass
class ActuatorCommand:
    """What the controller writes: rotor thrust commands (N, before the motor lag) and joint
    position targets (rad) for the servos, plus diagnostics."""

    rotor_thrusts: np.ndarray
    joint_targets: np.ndarray
    saturated: bool = False
    diagnostics: dict = field(default_factory=dict)
