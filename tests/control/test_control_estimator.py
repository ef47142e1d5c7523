"""The estimator model: noise levels, update rates and latency as configured."""

import numpy as np
import pytest

from aerialswing.control import EstimatorConfig, NoisyEstimator, StateEstimate


def truth(t):
    # moving at 1 m/s along x, rotating at 0.2 rad/s about z
    c, s = np.cos(0.2 * t), np.sin(0.2 * t)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    return StateEstimate(t, np.array([t, 0.0, 1.5]), R, np.array([1.0, 0, 0]), np.array([0, 0, 0.2]),
                         np.zeros(4), np.zeros(4))


def run(config, seconds=4.0, dt=0.002):
    est = NoisyEstimator(config, seed=1)
    return [(truth(k * dt), est.update(truth(k * dt))) for k in range(int(seconds / dt))]


def test_noise_levels_match_the_configuration():
    cfg = EstimatorConfig()
    out = run(cfg)[100:]
    # position: measured at 100 Hz and predicted with the (noisy) velocity; sample right at updates
    pos_err = np.array([e.base_position - t.base_position for t, e in out[::5]])
    assert 0.5 * cfg.position_noise_m < pos_err[:, 1].std() < 2.0 * cfg.position_noise_m
    att_err = []
    for t, e in out:
        E = t.base_orientation.T @ e.base_orientation
        att_err.append([E[2, 1], E[0, 2], E[1, 0]])
    att_err = np.array(att_err)
    assert 0.4 * cfg.attitude_noise_rad < att_err.std() < 2.0 * cfg.attitude_noise_rad
    gyro_err = np.array([e.base_angular_velocity - t.base_angular_velocity for t, e in out])
    assert 0.5 * cfg.gyro_noise_radps < gyro_err.std() < 2.0 * cfg.gyro_noise_radps


def test_latency_and_update_rate_without_noise():
    cfg = EstimatorConfig(
        position_noise_m=0, velocity_noise_mps=0, attitude_noise_rad=0, gyro_noise_radps=0,
        joint_noise_rad=0, joint_velocity_noise_radps=0, position_latency_s=0.01, imu_latency_s=0.004)
    out = run(cfg, seconds=1.0)
    # the constant-velocity prediction removes the latency exactly for this motion
    for t, e in out[20:]:
        assert np.allclose(e.base_position, t.base_position, atol=1e-12)
    # the attitude is 4 ms old: yaw lags by 0.2 rad/s * 4 ms
    t, e = out[300]
    yaw_t = np.arctan2(t.base_orientation[1, 0], t.base_orientation[0, 0])
    yaw_e = np.arctan2(e.base_orientation[1, 0], e.base_orientation[0, 0])
    assert np.isclose(yaw_t - yaw_e, 0.2 * 0.004, atol=1e-9)


def test_perfect_estimator_returns_the_truth():
    out = run(EstimatorConfig.perfect(), seconds=0.2)
    for t, e in out:
        assert np.allclose(e.base_position, t.base_position)
        assert np.allclose(e.base_orientation, t.base_orientation)
        assert np.allclose(e.base_angular_velocity, t.base_angular_velocity)


@pytest.mark.parametrize("name, largest, refused, match", [
    ("position_rate_hz", 1e9, 1e-308, r"position_rate_hz: must be in \[1, 1e\+09\] Hz"),
    ("imu_rate_hz", 1.0, 1e308, r"imu_rate_hz: must be in \[1, 1e\+09\] Hz"),
    ("position_latency_s", 1.0, 1e308, r"position_latency_s: must be in \[0, 1\] s"),
    ("attitude_noise_rad", np.pi, 1e308, r"attitude_noise_rad: must be in \[0, 3\.14159\] rad"),
    ("position_noise_m", 10.0, -1.0, r"position_noise_m: must be in \[0, 10\] m"),
    ("gyro_noise_radps", 100.0, "0.1", r"gyro_noise_radps: must be in \[0, 100\] rad/s"),
])
def test_an_absurd_estimator_setting_is_refused_where_it_is_given(name, largest, refused, match):
    """EstimatorConfig checked nothing: a position rate of 1e-308 Hz froze the estimate at its
    first value, a latency of 1e308 s kept the whole history, a negative noise or a string
    failed in numpy's generator mid-run."""
    assert getattr(EstimatorConfig(**{name: largest}), name) == largest
    with pytest.raises(ValueError, match=rf"^{match}.* got "):
        EstimatorConfig(**{name: refused})
    assert EstimatorConfig.perfect().imu_rate_hz == 1e9
