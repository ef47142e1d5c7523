"""The ball estimator on its own: bad observations are rejected, counted and never fed to the
filter; the drag coefficient is learnt from its prior; a hit (a new path) restarts it; the
prediction is plain, well-formed data. The truth is SciPy's DOP853 flight of the simulator's
force law (aerialswing.sim.ball.reference_flight), not the estimator's own model."""

import math

import numpy as np
import pytest

from aerialswing.perception import BallEstimator, BallFilterConfig, BallPrediction, MocapBallTracker, TrackerConfig
from aerialswing.sim.ball import reference_flight

P0, V0 = np.array([8.0, 1.0, 1.5]), np.array([-6.5, -0.5, 6.0])


def observations(c_d=0.55, duration=1.2, seed=0, p0=P0, v0=V0, t0=0.0):
    times = np.arange(0.0, duration + 1e-12, 0.0005)
    f = reference_flight(p0, v0, times, drag_coefficient=c_d)
    tr = MocapBallTracker(TrackerConfig(drop_probability=0.0), seed=seed, start_time=0.0)
    return tr.track(times + t0, f.positions), f


def test_bad_observations_are_rejected_counted_and_never_fed():
    obs, _ = observations(duration=0.6)
    good = BallEstimator()
    for o in obs:
        assert good.add(o) in ("accepted", "buffered")
    bad = BallEstimator()
    kinds = []
    for i, o in enumerate(obs):
        bad.add(o)
        if i in (1, 20, 40):
            kinds.append(bad.add(o.stamp + 0.0001, [math.nan, 0.0, 1.0]))           # NaN position
            kinds.append(bad.add(math.inf, o.position))                             # no stamp
            kinds.append(bad.add(o.stamp + 0.0001, [1.0, 2.0]))                     # not a 3-vector
        if i in (30, 41):
            kinds.append(bad.add(o.stamp - 0.02, o.position))                       # older than the last
            kinds.append(bad.add(o.stamp, o.position))                              # the same stamp again
        if i in (2, 35, 50):
            kinds.append(bad.add(o.stamp + 0.0002, o.position + [0.0, 2.5, 0.0]))   # a jump of metres
    assert kinds.count("nan") == 9 and kinds.count("out_of_order") == 4 and kinds.count("jump") == 3
    r = bad.rejections
    assert (r.nan, r.out_of_order, r.jump, r.restarts, r.total) == (9, 4, 3, 0, 16)
    assert bad.accepted == good.accepted == len(obs)
    x_good, P_good = good.state
    x_bad, P_bad = bad.state
    assert np.array_equal(x_good, x_bad) and np.array_equal(P_good, P_bad)     # as if never seen


def test_a_bad_first_frame_costs_one_frame():
    obs, _ = observations(duration=0.3)
    clean = BallEstimator()
    for o in obs[1:]:
        clean.add(o)
    est = BallEstimator()
    assert est.add(obs[0].stamp, obs[0].position + [3.0, 0.0, 0.0]) == "buffered"
    for o in obs[1:]:
        est.add(o)
    assert est.rejections.jump == 1 and est.rejections.restarts == 0
    assert all(np.array_equal(a, b) for a, b in zip(est.state, clean.state))


def test_a_small_jump_passes_the_gate_but_a_large_one_does_not():
    obs, _ = observations(duration=0.5)
    est = BallEstimator()
    for o in obs[:-1]:
        est.add(o)
    x, P = est.state
    sigma = math.sqrt(P[0, 0] + 0.003**2)
    assert est.add(obs[-1].stamp, obs[-1].position + [0.0, 0.0, 8 * sigma]) == "jump"    # 8 sigma: out
    assert est.add(obs[-1].stamp, obs[-1].position + [0.0, 0.0, 1 * sigma]) == "accepted"


@pytest.mark.parametrize("c_d", [0.45, 0.65])
def test_the_drag_coefficient_is_learnt_from_its_prior(c_d):
    obs, _ = observations(c_d=c_d, duration=1.4, seed=3)
    est = BallEstimator()
    assert est.config.drag_prior_mean == 0.55 and est.config.drag_prior_std == 0.15
    for o in obs:
        est.add(o)
    x, P = est.state
    sd = math.sqrt(P[6, 6])
    assert sd < 0.02 and abs(x[6] - c_d) < max(3 * sd, 0.01)


def test_a_new_path_restarts_the_filter():
    """A hit: from one observation on, the ball is elsewhere and faster. Each is a jump; after
    reset_after of them the filter restarts and tracks the new path."""
    before, f = observations(duration=0.4)
    t_hit = before[-1].stamp
    after, g = observations(duration=0.5, seed=4, p0=f.positions[-1], v0=[6.0, 3.0, 2.0], t0=t_hit + 0.001)
    est = BallEstimator()
    for o in before:
        est.add(o)
    results = [est.add(o) for o in after]
    cfg = est.config
    assert results[: cfg.reset_after] == ["jump"] * cfg.reset_after
    assert est.rejections.restarts == 1 and est.initialized
    x, P = est.state
    k = int(round((est.stamp - t_hit - 0.001) / 0.0005))          # the truth at the estimate's stamp
    assert np.linalg.norm(x[0:3] - g.positions[k]) < 0.005
    assert np.linalg.norm(x[3:6] - g.velocities[k]) < 0.05


def test_prediction_is_plain_data_over_the_next_two_seconds():
    obs, _ = observations(duration=0.3)
    est = BallEstimator()
    with pytest.raises(RuntimeError, match="not started"):
        est.predict()
    for o in obs:
        est.add(o)
    p = est.predict()
    assert isinstance(p, BallPrediction) and p.stamp == obs[-1].stamp
    assert math.isclose(p.horizon - p.stamp, 2.0) and np.allclose(np.diff(p.times), 0.02)
    pos, vel, cov = p.at(p.stamp + 0.5)
    assert pos.shape == (3,) and cov.shape == (3, 3) and np.all(np.linalg.eigvalsh(cov) > 0)
    sd = np.sqrt(np.einsum("kii->ki", p.position_covariances))
    assert np.all(np.diff(sd.sum(1)) > -1e-9)          # the uncertainty grows along the path
    with pytest.raises(ValueError, match="horizon"):
        est.predict(horizon=-1.0)


@pytest.mark.parametrize("field, value", [("stamp", None), ("stamp", "0.0"), ("times", [0.0, 1j]),
                                          ("positions", {}), ("velocities", [[0, 0, "1"]] * 2)])
def test_a_prediction_built_from_bad_data_names_the_field(field, value):
    """None or a string stamp was a TypeError, a complex time lost its imaginary part with a
    warning, a dict was a TypeError: each a ValueError naming the field."""
    data = dict(stamp=0.0, times=np.array([0.0, 0.1]), positions=np.zeros((2, 3)), velocities=np.zeros((2, 3)),
                position_covariances=np.zeros((2, 3, 3)), velocity_covariances=np.zeros((2, 3, 3)))
    data[field] = value
    with pytest.raises(ValueError, match=field):
        BallPrediction(**data)


def test_a_prediction_grid_too_large_for_memory_is_refused():
    """horizon / step sets the path's size (840 bytes a grid time): 2000 s at 0.1 ms asked for
    17 GB and the process was killed. At most MAX_PREDICTION_STEPS steps; strings refused."""
    from aerialswing.perception.estimator import MAX_PREDICTION_STEPS

    obs, _ = observations(duration=0.3)
    est = BallEstimator()
    for o in obs:
        est.add(o)
    assert len(est.predict(2.0, 2.0 / MAX_PREDICTION_STEPS).times) == MAX_PREDICTION_STEPS + 1
    for horizon, step, name in ((200.0, 1e-3, "grid steps"), ("2", 0.02, "horizon"), (2.0, True, "step")):
        with pytest.raises(ValueError, match=name):
            est.predict(horizon, step)
    with pytest.raises(ValueError, match="prediction_step_s"):
        BallFilterConfig(horizon_s=60.0, prediction_step_s=1e-3)   # 60,000 steps: within each range


@pytest.mark.parametrize("field, value", [("gate_probability", "0.9"), ("gate_probability", None),
                                          ("ball_mass", 10**400)], ids=["gate-str", "gate-none", "mass-bigint"])
def test_settings_that_are_not_numbers_are_value_errors(field, value):
    """A string or None gate probability was a TypeError, an int too large an OverflowError."""
    with pytest.raises(ValueError, match=field):
        BallFilterConfig(**{field: value})


@pytest.mark.parametrize("field, value", [("noise_m", 0.0), ("drag_prior_std", float("nan")),
                                          ("gate_probability", 1.0), ("init_observations", 2),
                                          ("acceleration_psd", -1.0), ("reset_after", True)])
def test_bad_settings_are_value_errors_naming_them(field, value):
    with pytest.raises(ValueError, match=field):
        BallFilterConfig(**{field: value})


def test_the_model_s_flow_agrees_with_the_simulator_s_law_integrated_by_dop853():
    """The estimator's RK4 flow (its own code, 20 ms steps) and SciPy's DOP853 on the simulator's
    force law (aerialswing.sim.ball) agree over the 2 s horizon: the model is the simulator's."""
    from aerialswing.perception.estimator import flow

    cfg = BallFilterConfig()
    times = np.arange(0.0, 2.0 + 1e-9, 0.02)
    for c_d, v0 in ((0.45, V0), (0.65, [12.0, -3.0, 2.0])):
        ref = reference_flight(P0, v0, times, drag_coefficient=c_d)
        y = np.concatenate([P0, v0, [c_d]])
        for k in range(1, len(times)):
            y = flow(y, 0.02, cfg)
            assert np.linalg.norm(y[0:3] - ref.positions[k]) < 1e-5
            assert np.linalg.norm(y[3:6] - ref.velocities[k]) < 1e-5
        assert y[6] == c_d


def test_the_path_transform_is_filterpys_unscented_transform_at_every_time():
    """The prediction's one-call transform over the whole path equals filterpy's own
    ``unscented_transform`` applied time by time (with the process noise of each time)."""
    from filterpy.kalman import MerweScaledSigmaPoints, unscented_transform

    from aerialswing.perception.estimator import (BallFilterConfig, _unscented_path, process_noise,
                                                  process_noise_path)

    rng = np.random.default_rng(4)
    points = MerweScaledSigmaPoints(7, alpha=0.3, beta=2.0, kappa=0.0)
    path = rng.normal(size=(12, 15, 7)) * rng.uniform(0.01, 3.0, size=(1, 1, 7))
    cfg = BallFilterConfig()
    taus = np.linspace(0.0, 2.0, 12)
    means, covs = _unscented_path(path, points.Wm, points.Wc)
    covs += process_noise_path(taus, cfg)
    for k, tau in enumerate(taus):
        x, P = unscented_transform(path[k], points.Wm, points.Wc, process_noise(tau, cfg))
        assert np.allclose(means[k], x, rtol=1e-12, atol=1e-14)
        assert np.allclose(covs[k], P, rtol=1e-12, atol=1e-14)


def test_the_path_kernel_is_the_flow_interval_by_interval_and_a_parabola_without_drag():
    """``_core.ball_flow_path`` (the prediction's) gives, bit for bit, the per-interval flow of
    ``flow`` (the filter's); without drag both are the exact parabola (RK4 integrates a
    quadratic in t exactly)."""
    from aerialswing import _core
    from aerialswing.perception.estimator import flow

    cfg = BallFilterConfig()
    rng = np.random.default_rng(7)
    x0 = np.column_stack([rng.uniform(-5, 5, (15, 3)), rng.uniform(-12, 12, (15, 3)),
                          rng.uniform(0.3, 0.8, 15)])
    path = np.empty((11, 15, 7))
    _core.ball_flow_path(x0, 0.01, 2, path, 0.0, 0.0, -cfg.gravity, cfg.drag_gain,
                         cfg.viscous_rate)
    y = x0
    for k in range(1, 11):
        y = flow(y, 0.02, BallFilterConfig(rk4_step_s=0.01))
        assert np.array_equal(path[k], y)
    t, end = 1.3, x0.copy()
    _core.ball_flow(end, t / 65, 65, 0.0, 0.0, -cfg.gravity, 0.0, 0.0)      # no air
    expected = x0[:, 0:3] + x0[:, 3:6] * t + 0.5 * np.array([0, 0, -cfg.gravity]) * t * t
    assert np.allclose(end[:, 0:3], expected, rtol=0, atol=1e-12)
    assert np.array_equal(end[:, 6], x0[:, 6])


def test_the_flow_kernels_refuse_bad_arrays():
    from aerialswing import _core

    with pytest.raises(ValueError, match="y: expected"):
        _core.ball_flow(np.zeros((3, 6)), 0.01, 1, 0.0, 0.0, -9.8, 0.01, 0.0)
    with pytest.raises(ValueError, match="steps"):
        _core.ball_flow(np.zeros((3, 7)), 0.01, 0, 0.0, 0.0, -9.8, 0.01, 0.0)
    with pytest.raises(ValueError, match="out: expected"):
        _core.ball_flow_path(np.zeros((3, 7)), 0.01, 1, np.zeros((4, 2, 7)), 0.0, 0.0, -9.8,
                             0.01, 0.0)
    with pytest.raises(ValueError, match="finite"):
        _core.ball_flow(np.zeros((3, 7)), 0.01, 1, 0.0, float("nan"), -9.8, 0.01, 0.0)


def _numpy_rk4(x, dt, cfg, steps):
    """An independent RK4 of the estimator's model in numpy (the flow's first implementation)."""
    g = np.array([0.0, 0.0, -cfg.gravity])
    k, b = cfg.drag_gain, cfg.viscous_rate

    def f(y):
        v, c = y[..., 3:6], y[..., 6:7]
        speed = np.sqrt((v * v).sum(axis=-1, keepdims=True))
        return np.concatenate([v, g - (k * c * speed + b) * v, np.zeros_like(c)], axis=-1)

    y, h = np.array(x, dtype=float), dt / steps
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def test_the_flow_is_rk4_of_the_model_for_any_memory_layout():
    from aerialswing.perception.estimator import flow

    cfg = BallFilterConfig()
    rng = np.random.default_rng(11)
    x = np.column_stack([rng.uniform(-5, 5, (15, 3)), rng.uniform(-12, 12, (15, 3)),
                         rng.uniform(0.3, 0.8, 15)])
    want = _numpy_rk4(x, 0.05, cfg, 3)        # 3 steps of <= rk4_step_s (0.02 s)
    for layout in (x, np.asfortranarray(x), x.T.copy().T, x.astype(np.float32).astype(float)):
        got = flow(layout, 0.05, cfg)
        assert np.allclose(got, _numpy_rk4(layout, 0.05, cfg, 3), rtol=1e-14, atol=1e-14)
    assert np.allclose(flow(x, 0.05, cfg), want, rtol=1e-14, atol=1e-14)
    assert np.allclose(flow(x[3], -0.05, cfg), _numpy_rk4(x[3], -0.05, cfg, 3), rtol=1e-14,
                       atol=1e-14)
    for bad in (np.zeros(14), np.zeros((7, 2)), np.float64(1.0)):
        with pytest.raises(ValueError, match="x: expected states"):
            flow(bad, 0.02, cfg)


def test_the_kernels_refuse_arrays_they_could_only_write_a_copy_of():
    from aerialswing import _core

    big = np.zeros((3, 14))
    for y in (big[:, ::2], np.asfortranarray(np.zeros((3, 7))), np.zeros((3, 7), np.float32)):
        with pytest.raises(TypeError):
            _core.ball_flow(y, 0.01, 1, 0.0, 0.0, -9.8, 0.01, 0.0)
    out = np.zeros((4, 3, 14))[:, :, ::2]
    with pytest.raises(TypeError):
        _core.ball_flow_path(np.zeros((3, 7)), 0.01, 1, out, 0.0, 0.0, -9.8, 0.01, 0.0)


@pytest.mark.parametrize("field, largest, refused, match", [
    ("ball_mass", 1.0, 1e308, r"ball_mass: must be in \[0\.001, 1\] kg"),
    ("ball_mass", 1e-3, 1e-308, r"ball_mass: must be in \[0\.001, 1\] kg"),    # overflowed the drag gain
    ("ball_radius", 0.5, 1e308, r"ball_radius: must be in \[0, 0\.5\] m"),      # OverflowError
    ("air_density", 10.0, 10**30, r"air_density: must be in \[0, 10\] kg/m\^3"),
    ("air_viscosity", 1e-3, 1e308, r"air_viscosity: must be in \[0, 0\.001\] Pa s"),
    ("gravity", 100.0, 1e308, r"gravity: must be in \[0\.1, 100\] m/s\^2"),
    ("drag_prior_mean", 10.0, 1e308, r"drag_prior_mean: must be in \[0, 10\] \("),
    ("drag_prior_std", 1e-6, 1e-308, r"drag_prior_std: must be in \[1e-06, 10\]"),  # LinAlgError
    ("noise_m", 1e-9, 1e-308, r"noise_m: must be in \[1e-09, 1\] m"),              # LinAlgError
    ("acceleration_psd", 1e4, 1e308, r"acceleration_psd: must be in \[0, 10000\]"),  # LinAlgError
    ("drag_psd", 1.0, 100.0, r"drag_psd: must be in \[0, 1\] 1/s"),                 # NaN covariance
    ("max_speed", 340.0, 1e308, r"max_speed: must be in \[0, 340\] m/s"),
    ("horizon_s", 60.0, 1e308, r"horizon_s: must be in \[0, 60\] s"),
    ("rk4_step_s", 1e-6, 1e-308, r"rk4_step_s: must be in \[1e-06, 1\] s"),        # TypeError in the core
    ("init_observations", 1_000_000, 10**30, r"init_observations must be an integer <= 1000000"),
])
def test_an_absurd_filter_setting_is_refused_where_it_is_given(field, largest, refused, match):
    """Each was accepted and failed at the first prediction with numpy's or the core's words
    (OverflowError, LinAlgError "not positive definite", TypeError, NaN), or made a filter that
    never starts. The documented bound itself is accepted."""
    assert getattr(BallFilterConfig(**{field: largest}), field) == largest
    with pytest.raises(ValueError, match=rf"^{match}.* got "):
        BallFilterConfig(**{field: refused})


def test_a_prediction_step_longer_than_the_horizon_is_named_at_construction():
    """horizon_s 1e-308 (or a step of 1e308 s) passed and failed at predict() as "horizon, step":
    the estimator's argument names, not the settings'."""
    with pytest.raises(ValueError, match=r"^prediction_step_s: must be at most horizon_s \(0\.01\), got 0\.02$"):
        BallFilterConfig(horizon_s=0.01)
    assert "``rk4_step_s``: [1e-06, 1] s" in BallFilterConfig.__doc__


def test_a_tracker_rate_beyond_motion_capture_is_refused():
    """rate_hz 1e308 was accepted and the tracker stepped frame by frame for ever."""
    assert TrackerConfig(rate_hz=10_000.0).rate_hz == 10_000.0
    with pytest.raises(ValueError, match=r"^rate_hz: must be a finite number in \(0\.0, 10000\.0\], got 1e\+308$"):
        TrackerConfig(rate_hz=1e308)
