"""A motion-capture-like ball tracker: true ball positions in, delayed, noisy, dropped,
time-stamped observations out (issue 13 §2).

:class:`MocapBallTracker` is fed the true ball position at the simulation's times (any rate at or
above its own) through :meth:`~MocapBallTracker.update`. It captures a frame at the first fed time
on or after each tick of its ``rate_hz`` grid (120 Hz), adds white Gaussian noise
(``noise_m`` = 3 mm per axis), drops the frame with probability ``drop_probability`` (2 %), and
delivers it ``latency_s`` (10 ms) after its capture: :meth:`update` returns the observations whose
delivery time has come. Each :class:`BallObservation` carries its capture time as ``stamp``
(mocap systems stamp frames with the exposure time). Seeded: the same seed gives the same frames.
It knows neither MuJoCo nor the robot.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from aerialswing.primitives._validate import integer, real_in, real_number, show

#: the largest time (s) the tracker takes: far beyond any flight, and small enough that one tick
#: (1/rate_hz) still moves a float of that size (at 1e14 s, 1/120 s is below its resolution)
MAX_TIME = 1e9
#: ticks skipped at once by a gap in the fed times beyond which the grid jumps there in one step
#: (a loop of this many additions takes about a second; never reached in a simulation)
_MAX_TICK_LOOP = 1_000_000


@dataclass(frozen=True)
class BallObservation:
    stamp: float            # s: capture time (the clock of the tracker)
    position: np.ndarray    # (3,) m, world frame
    received: float         # s: when it was delivered (stamp + latency)


#: the fastest tracker frame rate (Hz): motion capture runs at 100-1000 Hz; the tracker steps
#: frame by frame, and 1e308 Hz never finished a flight
MAX_RATE_HZ = 10_000.0


@dataclass(frozen=True)
class TrackerConfig:
    """The motion-capture tracker's frame rate, noise, latency and drop rate: rate_hz in
    (0, MAX_RATE_HZ = 10000] Hz, noise_m in [0, 1] m, latency_s in [0, 10] s, drop_probability in
    [0, 1]; a ValueError names a field outside them."""

    rate_hz: float = 120.0
    noise_m: float = 0.003            # per axis, standard deviation
    latency_s: float = 0.010
    drop_probability: float = 0.02

    def __post_init__(self):
        checks = (("rate_hz", self.rate_hz, 0.0, MAX_RATE_HZ, False), ("noise_m", self.noise_m, 0.0, 1.0, True),
                  ("latency_s", self.latency_s, 0.0, 10.0, True),
                  ("drop_probability", self.drop_probability, 0.0, 1.0, True))
        for name, value, lo, hi, closed in checks:
            real_in(name, value, f"{{name}}: must be a finite number in {'[' if closed else '('}{lo}, {hi}], "
                    "got {value}", low=lo, high=hi, low_open=not closed)


class MocapBallTracker:
    """Streaming tracker (module docstring). ``start_time`` is the first tick of its grid."""

    def __init__(self, config: TrackerConfig | None = None, *, seed: int = 0, start_time: float = 0.0):
        if config is not None and not isinstance(config, TrackerConfig):
            raise ValueError(f"config: must be a TrackerConfig or None, got {show(config)}")
        self.config = config or TrackerConfig()
        self._rng = np.random.default_rng(integer("seed", seed, minimum=0))
        self._period = 1.0 / self.config.rate_hz
        self._next = _time("start_time", start_time)
        self._last = -math.inf
        self._queue: deque[BallObservation] = deque()
        self.captured = 0
        self.dropped = 0

    def update(self, time: float, true_position) -> list[BallObservation]:
        """Feed the true position at ``time`` (non-decreasing); returns the observations
        delivered by ``time``, oldest first."""
        t = _time("time", time)
        if t < self._last:
            raise ValueError(f"time: must be non-decreasing, got {t!r} after {self._last!r}")
        self._last = t
        if t + 1e-12 >= self._next:
            self._capture(t, _position(true_position))
            skipped = math.floor((t - self._next) / self._period)
            if skipped > _MAX_TICK_LOOP:          # a long gap: the grid jumps (see _MAX_TICK_LOOP)
                self._next += skipped * self._period
            while self._next <= t + 1e-12:
                self._next += self._period
        out = []
        while self._queue and self._queue[0].received <= t + 1e-12:
            out.append(self._queue.popleft())
        return out

    def _capture(self, t: float, p: np.ndarray) -> None:
        """One frame at ``t`` of the true position ``p`` (finite (3,))."""
        cfg = self.config
        noise = self._rng.normal(0.0, cfg.noise_m, 3)   # drawn even for dropped frames: one stream
        drop = self._rng.uniform() < cfg.drop_probability
        self.captured += 1
        if drop:
            self.dropped += 1
            return
        self._queue.append(BallObservation(t, p + noise, t + cfg.latency_s))

    def track(self, times, positions) -> list[BallObservation]:
        """Feed a whole recorded flight (times (K,), positions (K, 3)); all delivered observations."""
        from aerialswing.primitives._validate import as_float_array

        t, p = as_float_array("times", times), as_float_array("positions", positions)
        if t.ndim != 1 or p.shape != (len(t), 3):
            raise ValueError(f"times, positions: need shapes (K,) and (K, 3), got {t.shape} and {p.shape}")
        out = []
        for ti, pi in zip(t.tolist(), p):
            out.extend(self.update(ti, pi))
        return out


def _time(name: str, value) -> float:
    """A finite time in s, |t| <= MAX_TIME (ValueError naming ``name``)."""
    t = value if type(value) is float else real_number(name, value, finite=False)
    if not (math.isfinite(t) and abs(t) <= MAX_TIME):
        raise ValueError(f"{name}: must be a finite time in s, |t| <= {MAX_TIME:g}, got {show(value)}")
    return t


def _position(value) -> np.ndarray:
    """The true ball position: a finite (3,) array (a scalar or a NaN is a caller's error)."""
    from aerialswing.planning.problem import vector3

    return vector3("true_position", value)
