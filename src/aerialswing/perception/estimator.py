"""The ball estimator: time-stamped positions -> position, velocity and drag coefficient with their
covariance -> the predicted path over the next 2 s (:class:`BallPrediction`) (issue 13 §2).

**Model.** State ``x = [p (3), v (3), c]``: position (m), velocity (m/s) and the quadratic drag
coefficient ``c = C_d`` of ``F = -1/2 rho C_d A |v| v`` (``A = pi r^2``, the convention of
``aerialswing.sim.ball``), so ``dv/dt = g - k c |v| v - b v`` with ``k = rho A / (2 m)`` and
``b = 6 pi r mu / m`` (Stokes' viscous resistance, known physics of air, ~0.1 % of the drag).
The ball's mass, radius and the air are known; ``C_d`` is not: it is a state with the prior
``0.55 +/- 0.15`` and is learnt from the curvature of the path, as the ETH quadrocopter
ball-juggling system (Mueller, Lupashin & D'Andrea, IROS 2011) estimated its ball's drag online.
Process noise: white acceleration of power spectral density ``acceleration_psd`` per axis and a
random walk of ``drag_psd`` on ``c``. Measurement: the position, ``noise_m`` (3 mm) per axis.

**Filter: filterpy's UnscentedKalmanFilter** (``filterpy`` 2.0, MIT, maintained again since its
2.0 release; Merwe scaled sigma points). Chosen because the drag makes the motion nonlinear in
``v`` and ``c`` and an unscented filter needs no hand-derived Jacobians; the same sigma points
carry the uncertainty into the 2 s prediction. filterpy's UKF is used for the filtering steps;
the prediction applies the same unscented transform as filterpy's ``unscented_transform`` to the
whole path at once (``_unscented_path``: one numpy call instead of one per grid time, which was
most of a prediction's cost). The flow of the ODE (RK4 of the model above, fixed steps) is the
C++ core's (``aerialswing/ball.hpp``): in numpy, carrying 15 sigma points over a 2-s path was
~3,000 small array calls, 7.6 ms a prediction, every 20 ms while the robot replans.

**Start.** The filter starts from ``init_observations`` (3) accepted positions by least squares
with gravity and the prior's drag (position and velocity covariance from the fit, the drag
coefficient from the prior).

**Rejection** (each counted in :class:`RejectionCounts`, never fed to the filter): a non-finite
stamp or position (``nan``); a stamp not later than the last one processed (``out_of_order``); a
position farther than ``max_jump_m`` from the prediction, or whose innovation's squared
Mahalanobis distance exceeds the chi-square(3) quantile ``gate_probability`` (``jump``); before
the start, a position implying a speed above ``max_speed`` from the previous one (``jump``: the
new one if two consistent positions are buffered, else the older one, so a bad first frame costs
one frame).
After ``reset_after`` consecutive ``jump`` rejections the filter restarts (``restarts``): the
ball was hit or the track was lost.

The layer knows neither the robot nor MuJoCo.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter
from scipy.stats import chi2

from aerialswing import _core
from aerialswing.perception.prediction import BallPrediction
from aerialswing.primitives._validate import check_ranges, integer, ranges_doc, real_in, real_number

#: the most grid intervals a prediction may have (horizon / step): 2 s at 0.2 ms. The path holds
#: 15 sigma points of 7 states per grid time (840 bytes), so 10,000 intervals are 8 MB; a
#: horizon of 2000 s at 0.1 ms (2e7 intervals, 17 GB) was killed for memory
MAX_PREDICTION_STEPS = 10_000


#: init_observations and reset_after count tracker frames: at most this many (~2 hours at 120 Hz)
MAX_FRAME_COUNT = 1_000_000
#: BallFilterConfig's plausible ranges (field: low, high, unit, reason); each field is also
#: > 0 or >= 0 as its own check says
FILTER_RANGES = {
    "ball_mass": (1e-3, 1.0, "kg", "a ball a racket hits: table tennis 2.7 g, tennis 57 g"),
    "ball_radius": (0.0, 0.5, "m", "a ball a racket hits; tennis 0.0335 m"),
    "air_density": (0.0, 10.0, "kg/m^3", "sea-level air 1.2"),
    "air_viscosity": (0.0, 1e-3, "Pa s", "air 1.8e-5, water 1e-3"),
    "gravity": (0.1, 100.0, "m/s^2", "the Moon 1.62, Jupiter 24.8"),
    "drag_prior_mean": (0.0, 10.0, "", "a drag coefficient: tennis ball 0.55, flat plate 2"),
    "drag_prior_std": (1e-6, 10.0, "", "of the drag coefficient; 1e-308 made the prior singular"),
    "noise_m": (1e-9, 1.0, "m", "mocap noise is millimetres; 1e-308 made the filter singular"),
    "acceleration_psd": (0.0, 1e4, "m^2/s^3", "default 1e-7; 1e308 overflowed the filter"),
    "drag_psd": (0.0, 1.0, "1/s", "default 1e-6; 100 overflowed the filter"),
    "max_jump_m": (0.0, 100.0, "m", "default 0.5 m between frames"),
    "max_speed": (0.0, 340.0, "m/s", "the speed of sound; the fastest serve is 73 m/s"),
    "horizon_s": (0.0, 60.0, "s", "a flight lasts seconds; default 2 s"),
    "prediction_step_s": (0.0, 1.0, "s", "default 0.02 s"),
    "rk4_step_s": (1e-6, 1.0, "s", "drag's time scale is about 2 s; 1e-308 overflowed the step count"),
}


@dataclass(frozen=True)
class BallFilterConfig:
    """The ball filter's flight model, noise, gates and prediction grid (module docstring); a
    ValueError names a field that is not a finite number of its sign or is outside its range."""

    ball_mass: float = 0.057                 # kg
    ball_radius: float = 0.0335              # m
    air_density: float = 1.2                 # kg/m^3
    air_viscosity: float = 1.8e-5            # Pa s
    gravity: float = 9.80665                 # m/s^2 (standard gravity, as the simulator)
    drag_prior_mean: float = 0.55            # C_d
    drag_prior_std: float = 0.15
    noise_m: float = 0.003                   # measurement noise per axis (the tracker's)
    acceleration_psd: float = 1e-7           # m^2/s^3, white acceleration per axis (docstring)
    drag_psd: float = 1e-6                   # 1/s, random walk of C_d
    init_observations: int = 3
    gate_probability: float = 0.9999
    max_jump_m: float = 0.5
    max_speed: float = 60.0                  # m/s
    reset_after: int = 8
    horizon_s: float = 2.0
    prediction_step_s: float = 0.02          # grid of the BallPrediction (cubic Hermite in between)
    rk4_step_s: float = 0.02                 # RK4 is exact for gravity; drag's time scale is ~2 s

    def __post_init__(self):
        for name in ("ball_mass", "ball_radius", "air_density", "gravity", "drag_prior_mean", "drag_prior_std",
                     "noise_m", "max_jump_m", "max_speed", "horizon_s", "prediction_step_s", "rk4_step_s"):
            real_in(name, getattr(self, name), "{name}: must be a finite positive number, got {value}",
                    low=0.0, low_open=True)
        for name in ("air_viscosity", "acceleration_psd", "drag_psd"):
            real_in(name, getattr(self, name), "{name}: must be a finite number >= 0, got {value}", low=0.0)
        check_ranges(self, FILTER_RANGES)
        if self.horizon_s / self.prediction_step_s > MAX_PREDICTION_STEPS * (1 + 1e-9):
            raise ValueError(f"horizon_s, prediction_step_s: at most {MAX_PREDICTION_STEPS} steps of the "
                             f"prediction grid, got {self.horizon_s!r} / {self.prediction_step_s!r}")
        real_in("gate_probability", self.gate_probability, "{name}: must be in (0, 1), got {value}",
                low=0.0, high=1.0, low_open=True, high_open=True)
        for name in ("init_observations", "reset_after"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < (3 if name == "init_observations" else 1):
                raise ValueError(f"{name}: must be an integer >= {3 if name == 'init_observations' else 1}, got {v!r}")
            integer(name, v, maximum=MAX_FRAME_COUNT)   # more frames than ~2 hours at 120 Hz: no flight
        if self.prediction_step_s > self.horizon_s:
            raise ValueError(f"prediction_step_s: must be at most horizon_s ({self.horizon_s!r}), got "
                             f"{self.prediction_step_s!r}")

    @property
    def drag_gain(self) -> float:
        """k = rho A / (2 m): dv/dt = -k C_d |v| v."""
        return self.air_density * math.pi * self.ball_radius**2 / (2.0 * self.ball_mass)

    @property
    def viscous_rate(self) -> float:
        """b = 6 pi r mu / m (1/s)."""
        return 6.0 * math.pi * self.ball_radius * self.air_viscosity / self.ball_mass


BallFilterConfig.__doc__ += ranges_doc(FILTER_RANGES)


@dataclass
class RejectionCounts:
    nan: int = 0
    out_of_order: int = 0
    jump: int = 0
    restarts: int = 0

    @property
    def total(self) -> int:
        return self.nan + self.out_of_order + self.jump


@dataclass
class EstimatorRecord:
    """What the estimator did with each observation: stamps of accepted updates and their
    posterior means (N, 7) and covariances (N, 7, 7); innovations' squared Mahalanobis distances."""

    stamps: list = field(default_factory=list)
    means: list = field(default_factory=list)
    covariances: list = field(default_factory=list)
    nis: list = field(default_factory=list)


def _steps(dt: float, cfg: BallFilterConfig) -> tuple[float, int]:
    """RK4 steps of at most ``cfg.rk4_step_s`` covering ``dt``: (step, count)."""
    n = max(1, int(math.ceil(abs(dt) / cfg.rk4_step_s - 1e-9)))
    return dt / n, n


def _model(cfg: BallFilterConfig) -> tuple:
    """The flight model's constants as ``_core.ball_flow``'s trailing arguments."""
    return 0.0, 0.0, -cfg.gravity, cfg.drag_gain, cfg.viscous_rate


def flow(x: np.ndarray, dt: float, cfg: BallFilterConfig) -> np.ndarray:
    """Integrate the model (module docstring) over ``dt`` for states (…, 7) by RK4 steps of at
    most ``cfg.rk4_step_s``: the C++ core's ``ball_flow`` (``aerialswing/ball.hpp``), on a copy."""
    y = np.array(x, dtype=float, order="C")
    if y.ndim == 0 or y.shape[-1] != _STATE:
        raise ValueError(f"x: expected states of shape (..., {_STATE}), got {y.shape}")
    h, n = _steps(dt, cfg)
    _core.ball_flow(y.reshape(-1, _STATE), h, n, *_model(cfg))
    return y


def process_noise(dt: float, cfg: BallFilterConfig) -> np.ndarray:
    """Q (7, 7) of white acceleration (per axis [[dt^3/3, dt^2/2], [dt^2/2, dt]] q) and of the
    drag coefficient's random walk."""
    q = cfg.acceleration_psd
    Q = np.zeros((7, 7))
    eye = np.eye(3)
    Q[0:3, 0:3] = q * dt**3 / 3.0 * eye
    Q[0:3, 3:6] = Q[3:6, 0:3] = q * dt**2 / 2.0 * eye
    Q[3:6, 3:6] = q * dt * eye
    Q[6, 6] = cfg.drag_psd * dt
    return Q


_STATE = 7      # [position, velocity, drag coefficient]


def process_noise_path(taus: np.ndarray, cfg: BallFilterConfig) -> np.ndarray:
    """:func:`process_noise` at every time of ``taus`` (K,): (K, 7, 7)."""
    t = np.asarray(taus, dtype=float)[:, None, None]
    q, eye = cfg.acceleration_psd, np.eye(3)
    Q = np.zeros((len(taus), 7, 7))
    Q[:, 0:3, 0:3] = q * t**3 / 3.0 * eye
    Q[:, 0:3, 3:6] = Q[:, 3:6, 0:3] = q * t**2 / 2.0 * eye
    Q[:, 3:6, 3:6] = q * t * eye
    Q[:, 6, 6] = cfg.drag_psd * t[:, 0, 0]
    return Q


def _unscented_path(path: np.ndarray, Wm: np.ndarray, Wc: np.ndarray) -> tuple:
    """filterpy's ``unscented_transform`` (mean ``Wm·X``, covariance ``Σ Wc_j (X_j − x)(X_j − x)ᵀ``)
    at every grid time of ``path`` (K, 2n+1, n) in one numpy call each: (K, n), (K, n, n). The
    per-time loop of ``unscented_transform`` was two thirds of a 2-s prediction's 10 ms."""
    means = np.einsum("j,tjk->tk", Wm, path)
    spread = path - means[:, None, :]
    return means, np.einsum("tja,j,tjb->tab", spread, Wc, spread)


class _BatchUKF(UnscentedKalmanFilter):
    """filterpy's UKF with its process step vectorised: ``fx`` maps all sigma points (2n+1, 7) at
    once (the base class calls it once per point, 15 Python calls per step)."""

    def compute_process_sigmas(self, dt, fx=None, **fx_args):
        sigmas = self.points_fn.sigma_points(self.x, self.P)
        self.sigmas_f = (fx or self.fx)(sigmas, dt, **fx_args)


class BallEstimator:
    """Feed :class:`~aerialswing.perception.tracker.BallObservation` s (or ``(stamp, position)``)
    with :meth:`add`; read :attr:`state`, :meth:`predict`."""

    def __init__(self, config: BallFilterConfig | None = None, *, record: bool = False):
        self.config = config or BallFilterConfig()
        self.rejections = RejectionCounts()
        self.accepted = 0
        self.record = EstimatorRecord() if record else None
        cfg = self.config
        self._gate = float(chi2.ppf(cfg.gate_probability, 3))
        self._points = MerweScaledSigmaPoints(7, alpha=0.5, beta=2.0, kappa=0.0)
        self._time = -math.inf
        self._restart()

    # -- state -----------------------------------------------------------------------------------
    def _restart(self) -> None:
        self._ukf = None
        self._buffer: list[tuple[float, np.ndarray]] = []
        self._misses = 0

    @property
    def initialized(self) -> bool:
        return self._ukf is not None

    @property
    def stamp(self) -> float:
        """Time (s) of the last observation processed."""
        return self._time

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(mean (7,), covariance (7, 7)) at :attr:`stamp`: [p, v, C_d]. Raises if not started."""
        if self._ukf is None:
            raise RuntimeError("BallEstimator.state: the filter has not started (too few observations)")
        return self._ukf.x.copy(), self._ukf.P.copy()

    # -- observations ------------------------------------------------------------------------------
    def add(self, observation, position=None) -> str:
        """Process one observation; returns ``"accepted"``, ``"buffered"`` (before the start) or
        the rejection reason (``"nan"``, ``"out_of_order"``, ``"jump"``)."""
        stamp, z = (observation, position) if position is not None else (observation.stamp, observation.position)
        try:
            stamp = float(stamp)
            z = np.asarray(z, dtype=float).reshape(3)
        except (TypeError, ValueError):
            self.rejections.nan += 1
            return "nan"
        if not math.isfinite(stamp) or not np.all(np.isfinite(z)):
            self.rejections.nan += 1
            return "nan"
        if stamp <= self._time:
            self.rejections.out_of_order += 1
            return "out_of_order"
        if self._ukf is None:
            return self._add_before_start(stamp, z)
        return self._update(stamp, z)

    def _reject_jump(self) -> str:
        self.rejections.jump += 1
        self._misses += 1
        if self._misses >= self.config.reset_after:
            self.rejections.restarts += 1
            self._restart()
        return "jump"

    def _add_before_start(self, stamp: float, z: np.ndarray) -> str:
        if self._buffer:
            t0, z0 = self._buffer[-1]
            if np.linalg.norm(z - z0) > self.config.max_speed * (stamp - t0) + 6.0 * self.config.noise_m:
                if len(self._buffer) > 1:       # two consistent points outvote the new one
                    return self._reject_jump()
                self.rejections.jump += 1       # one against one: the older is dropped
                self._buffer = []
        self._buffer.append((stamp, z))
        self._time = stamp
        self._misses = 0
        if len(self._buffer) >= self.config.init_observations:
            self.accepted += len(self._buffer)
            self._start()
            self._log(float("nan"))
            return "accepted"
        return "buffered"

    def _start(self) -> None:
        """Least-squares start (module docstring) at the last buffered stamp."""
        cfg = self.config
        t = np.array([s for s, _ in self._buffer])
        zs = np.array([p for _, p in self._buffer])
        tau = t - t[-1]
        A = np.column_stack([np.ones_like(tau), tau])
        g = np.array([0.0, 0.0, -cfg.gravity])
        accel = g
        for _ in range(2):      # second pass: with the prior's drag at the first pass's velocity
            sol = np.linalg.lstsq(A, zs - 0.5 * np.outer(tau**2, accel), rcond=None)[0]
            v = sol[1]
            accel = g - cfg.drag_gain * cfg.drag_prior_mean * np.linalg.norm(v) * v - cfg.viscous_rate * v
        cov2 = cfg.noise_m**2 * np.linalg.inv(A.T @ A)      # per axis, [p, v]
        P = np.zeros((7, 7))
        for i in range(3):
            P[np.ix_([i, i + 3], [i, i + 3])] = cov2
        P[6, 6] = cfg.drag_prior_std**2
        ukf = _BatchUKF(dim_x=7, dim_z=3, dt=1.0 / 120.0, hx=lambda x: x[0:3],
                                    fx=lambda x, dt: flow(x, dt, cfg), points=self._points)
        ukf.x = np.concatenate([sol[0], sol[1], [cfg.drag_prior_mean]])
        ukf.P = P
        ukf.R = cfg.noise_m**2 * np.eye(3)
        self._ukf = ukf
        self._buffer = []

    def _update(self, stamp: float, z: np.ndarray) -> str:
        ukf, cfg = self._ukf, self.config
        saved = (ukf.x.copy(), ukf.P.copy())
        dt = stamp - self._time
        ukf.Q = process_noise(dt, cfg)
        ukf.predict(dt=dt)
        y = z - ukf.x[0:3]
        S = ukf.P[0:3, 0:3] + ukf.R
        d2 = float(y @ np.linalg.solve(S, y))
        if np.linalg.norm(y) > cfg.max_jump_m or d2 > self._gate:
            ukf.x, ukf.P = saved            # the filter stays at its last accepted estimate
            return self._reject_jump()
        ukf.update(z)
        self._time = stamp
        self._misses = 0
        self.accepted += 1
        self._log(d2)
        return "accepted"

    def _log(self, nis: float) -> None:
        if self.record is not None:
            self.record.stamps.append(self._time)
            self.record.means.append(self._ukf.x.copy())
            self.record.covariances.append(self._ukf.P.copy())
            self.record.nis.append(nis)

    # -- prediction --------------------------------------------------------------------------------
    def predict(self, horizon: float | None = None, step: float | None = None) -> BallPrediction:
        """The path from :attr:`stamp` over ``horizon`` s (default 2 s) on a ``step`` grid: the
        sigma points of the current estimate carried through the model's flow, their unscented
        transform at every grid time, plus the process noise accumulated since the stamp."""
        if self._ukf is None:
            raise RuntimeError("BallEstimator.predict: the filter has not started (too few observations)")
        cfg = self.config
        horizon = cfg.horizon_s if horizon is None else real_number("horizon", horizon, finite=False)
        step = cfg.prediction_step_s if step is None else real_number("step", step, finite=False)
        if not (math.isfinite(horizon) and horizon > 0 and math.isfinite(step) and 0 < step <= horizon):
            raise ValueError(f"horizon, step: must satisfy 0 < step <= horizon, got {horizon!r}, {step!r}")
        if horizon / step > MAX_PREDICTION_STEPS * (1 + 1e-9):
            raise ValueError(f"horizon, step: at most {MAX_PREDICTION_STEPS} grid steps (horizon / step), "
                             f"got {horizon!r} / {step!r}")
        n = int(math.ceil(horizon / step - 1e-9))
        taus = np.linspace(0.0, n * step, n + 1)
        path = np.empty((n + 1, 2 * _STATE + 1, _STATE))     # the sigma points at every grid time
        h, steps = _steps(step, cfg)
        _core.ball_flow_path(np.ascontiguousarray(self._points.sigma_points(self._ukf.x, self._ukf.P)),
                             h, steps, path, *_model(cfg))
        means, covs = _unscented_path(path, self._points.Wm, self._points.Wc)
        covs[1:] += process_noise_path(taus[1:], cfg)
        return BallPrediction(stamp=self._time, times=self._time + taus, positions=means[:, 0:3],
                              velocities=means[:, 3:6], position_covariances=covs[:, 0:3, 0:3],
                              velocity_covariances=covs[:, 3:6, 3:6])

    def copy(self) -> "BallEstimator":
        return copy.deepcopy(self)
