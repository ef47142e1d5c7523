"""A state estimator model: the true state plus configurable noise, rates and latency.

Defaults are near a motion-capture rig with an IMU on the flight controller:

* position from motion capture: updates at ``position_rate_hz`` (100 Hz), white noise
  ``position_noise_m`` (2 mm), latency ``position_latency_s`` (5 ms); between updates the
  position is predicted with the estimated velocity (as a Kalman filter's prediction would);
* linear velocity: same updates and latency as the position, noise ``velocity_noise_mps``;
* attitude from the fused IMU/mocap estimate: updates at ``imu_rate_hz`` (1 kHz, or the control
  rate if that is lower), an error rotation whose components are a first-order Gauss-Markov
  process with standard deviation ``attitude_noise_rad`` (0.5 deg) and correlation time
  ``attitude_noise_correlation_s`` (0.2 s: a fused estimate's error drifts slowly; 0 gives white
  noise), latency ``imu_latency_s``;
* body rates from the gyro: IMU updates, white noise ``gyro_noise_radps``;
* joint angles/velocities from the servos' encoders: white noise ``joint_noise_rad`` /
  ``joint_velocity_noise_radps``.

The estimator is fed the true state at every control tick (it keeps a short history for the
latency) and returns a :class:`StateEstimate`.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from aerialswing.control.state import StateEstimate
from aerialswing.primitives._validate import check_ranges, ranges_doc

_PI = math.pi
#: EstimatorConfig's plausible ranges (field: low, high, unit, reason)
ESTIMATOR_RANGES = {
    "position_noise_m": (0.0, 10.0, "m", "motion capture's is millimetres"),
    "velocity_noise_mps": (0.0, 100.0, "m/s", "faster than the robot flies"),
    "position_rate_hz": (1.0, 1e9, "Hz", "perfect() uses 1e9, every tick; 1e-308 froze the estimate"),
    "position_latency_s": (0.0, 1.0, "s", "default 5 ms; the history grows with it"),
    "attitude_noise_rad": (0.0, _PI, "rad", "no angle error is larger"),
    "attitude_noise_correlation_s": (0.0, 3600.0, "s", "longer than a run"),
    "gyro_noise_radps": (0.0, 100.0, "rad/s", "default 0.005"),
    "imu_rate_hz": (1.0, 1e9, "Hz", "perfect() uses 1e9, every tick"),
    "imu_latency_s": (0.0, 1.0, "s", "default 1 ms; the history grows with it"),
    "joint_noise_rad": (0.0, _PI, "rad", "no angle error is larger"),
    "joint_velocity_noise_radps": (0.0, 100.0, "rad/s", "default 0.01"),
}


@dataclass
class EstimatorConfig:
    position_noise_m: float = 0.002
    velocity_noise_mps: float = 0.01
    position_rate_hz: float = 100.0
    position_latency_s: float = 0.005
    attitude_noise_rad: float = np.deg2rad(0.5)
    attitude_noise_correlation_s: float = 0.2
    gyro_noise_radps: float = 0.005
    imu_rate_hz: float = 1000.0
    imu_latency_s: float = 0.001
    joint_noise_rad: float = 0.0005
    joint_velocity_noise_radps: float = 0.01

    def __post_init__(self) -> None:
        check_ranges(self, ESTIMATOR_RANGES)

    @classmethod
    def perfect(cls) -> "EstimatorConfig":
        return cls(0.0, 0.0, 1e9, 0.0, 0.0, 0.0, 0.0, 1e9, 0.0, 0.0, 0.0)


EstimatorConfig.__doc__ = ("The noise, rates and latencies of the state estimate (module docstring)."
                           + ranges_doc(ESTIMATOR_RANGES))


def _exp_so3(w) -> np.ndarray:
    """Rodrigues' formula, written out (small 3x3: faster than numpy calls)."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    th2 = x * x + y * y + z * z
    if th2 < 1e-18:
        a, b = 1.0, 0.5
    else:
        th = math.sqrt(th2)
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    return np.array([[1 - b * (y * y + z * z), -a * z + b * x * y, a * y + b * x * z],
                     [a * z + b * x * y, 1 - b * (x * x + z * z), -a * x + b * y * z],
                     [-a * y + b * x * z, a * x + b * y * z, 1 - b * (x * x + y * y)]])


class NoisyEstimator:
    def __init__(self, config: EstimatorConfig | None = None, seed: int | None = 0):
        self.config = config or EstimatorConfig()
        self.rng = np.random.default_rng(seed)
        self._history: deque[StateEstimate] = deque()
        self._last_pos_update = -np.inf
        self._last_imu_update = -np.inf
        self._pos_meas = None   # (time of measurement, position, velocity)
        self._att = None
        self._gyro = None
        self._att_noise = np.zeros(3)
        self._att_noise_t = (0.0, 0.0, 0.0)      # the same as floats
        self._block = np.empty(0)
        self._block_i = 0

    def _normal(self, k: int) -> np.ndarray:
        """``k`` standard normal numbers (drawn in blocks: one generator call per 8192 numbers)."""
        if self._block_i + k > self._block.size:
            self._block = self.rng.standard_normal(max(8192, k))
            self._block_i = 0
        self._block_i += k
        return self._block[self._block_i - k:self._block_i]

    def _normal3(self) -> np.ndarray:
        return self._normal(3)

    def _delayed(self, t: float, latency: float) -> StateEstimate:
        target = t - latency
        h = self._history
        best = h[0]
        for s in reversed(h):
            if s.time <= target + 1e-12:
                best = s
                break
        return best

    def update(self, truth: StateEstimate) -> StateEstimate:
        c = self.config
        t = truth.time
        self._history.append(truth)
        keep = max(c.position_latency_s, c.imu_latency_s) + 0.05
        while len(self._history) > 2 and self._history[1].time < t - keep:
            self._history.popleft()
        if t - self._last_pos_update >= 1.0 / c.position_rate_hz - 1e-9 or self._pos_meas is None:
            d = self._delayed(t, c.position_latency_s)
            pos = d.base_position + c.position_noise_m * self._normal3() if c.position_noise_m else d.base_position.copy()
            vel = d.base_linear_velocity + (c.velocity_noise_mps * self._normal3() if c.velocity_noise_mps else 0.0)
            self._pos_meas = (d.time, pos, vel)
            self._last_pos_update = t
        if t - self._last_imu_update >= 1.0 / c.imu_rate_hz - 1e-9 or self._att is None:
            d = self._delayed(t, c.imu_latency_s)
            last = self._last_imu_update
            dt = t - last if math.isfinite(last) else 0.0
            if c.attitude_noise_rad > 0:
                # per component with floats: the same operations as the 3-vector expressions
                if c.attitude_noise_correlation_s > 0 and dt > 0:
                    a = math.exp(-dt / c.attitude_noise_correlation_s)
                    k = math.sqrt(1 - a * a) * c.attitude_noise_rad
                    n0, n1, n2 = self._normal3().tolist()
                    x0, x1, x2 = self._att_noise_t
                    x = (a * x0 + k * n0, a * x1 + k * n1, a * x2 + k * n2)
                else:
                    k = c.attitude_noise_rad
                    n0, n1, n2 = self._normal3().tolist()
                    x = (k * n0, k * n1, k * n2)
                self._att_noise_t = x
                self._att_noise = np.array(x)
                self._att = d.base_orientation @ _exp_so3(x)
            else:
                self._att = d.base_orientation.copy()
            self._gyro = d.base_angular_velocity + (c.gyro_noise_radps * self._normal3() if c.gyro_noise_radps else 0.0)
            self._last_imu_update = t
        t_m, pos, vel = self._pos_meas
        pos_pred = pos + vel * (t - t_m)
        q = truth.joint_positions + (c.joint_noise_rad * self._normal(truth.joint_positions.size) if c.joint_noise_rad else 0.0)
        qd = truth.joint_velocities + (c.joint_velocity_noise_radps * self._normal(truth.joint_velocities.size) if c.joint_velocity_noise_radps else 0.0)
        return StateEstimate(t, pos_pred, self._att, vel, self._gyro, q, qd)
