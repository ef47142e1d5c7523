"""The motion-capture-like ball tracker: rate, noise, latency and dropped frames as configured
(checked statistically with bounds from the binomial and chi-square laws), seeded, plain data."""

import math
import signal

import numpy as np
import pytest
from scipy.stats import binom, chi2

from aerialswing.perception import BallObservation, MocapBallTracker, TrackerConfig


def path(t):
    """A smooth truth to sample: position (3,) at time t."""
    return np.array([1.0 + 2.0 * t, -0.5 * t, 1.5 + 3.0 * t - 4.9 * t * t])


def feed(tracker, duration, dt=0.0005):
    times = np.arange(0.0, duration + 1e-12, dt)
    out = []
    for t in times:
        out.extend(tracker.update(t, path(t)))
    return out


def test_defaults_are_the_issue_s():
    c = TrackerConfig()
    assert (c.rate_hz, c.noise_m, c.latency_s, c.drop_probability) == (120.0, 0.003, 0.010, 0.02)


def test_rate_latency_and_stamps():
    tr = MocapBallTracker(TrackerConfig(drop_probability=0.0), seed=1)
    obs = feed(tr, 2.0)
    stamps = np.array([o.stamp for o in obs])
    # a frame at the first fed time (0.5 ms grid) on or after each 1/120 s tick
    ticks = np.arange(len(stamps)) / 120.0
    assert np.all(stamps >= ticks - 1e-12) and np.all(stamps - ticks < 0.0005 + 1e-12)
    assert all(math.isclose(o.received - o.stamp, 0.010, abs_tol=1e-12) for o in obs)
    assert 0 <= tr.captured - len(obs) <= 2 and tr.dropped == 0     # the last frames still in flight
    assert len(obs) >= 2.0 * 120 - 2
    assert all(isinstance(o, BallObservation) for o in obs)


def test_nothing_is_delivered_before_its_latency():
    tr = MocapBallTracker(TrackerConfig(drop_probability=0.0, latency_s=0.02), seed=0)
    for t in np.arange(0.0, 0.5, 0.001):
        for o in tr.update(t, path(t)):
            assert o.received <= t + 1e-12 and o.received > t - 0.001 - 1e-12


def test_noise_is_white_gaussian_3_mm_per_axis():
    tr = MocapBallTracker(TrackerConfig(drop_probability=0.0), seed=2)
    obs = feed(tr, 10.0, dt=0.001)
    err = np.array([o.position - path(o.stamp) for o in obs])
    n = err.shape[0]
    for axis in range(3):
        s2 = (err[:, axis] ** 2).sum() / 0.003**2
        assert chi2.ppf(0.001, n) < s2 < chi2.ppf(0.999, n)
        assert abs(err[:, axis].mean()) < 4 * 0.003 / math.sqrt(n)
    assert abs(np.corrcoef(err[:-1, 0], err[1:, 0])[0, 1]) < 4 / math.sqrt(n)


def test_two_percent_of_frames_are_dropped():
    tr = MocapBallTracker(seed=3)
    obs = feed(tr, 60.0, dt=0.002)
    n, k = tr.captured, tr.dropped
    assert 0 <= n - k - len(obs) <= 2       # the last frames still in flight
    assert binom.ppf(0.0005, n, 0.02) <= k <= binom.ppf(0.9995, n, 0.02)


def test_seeded():
    a = feed(MocapBallTracker(seed=5), 0.5)
    b = feed(MocapBallTracker(seed=5), 0.5)
    c = feed(MocapBallTracker(seed=6), 0.5)
    assert [o.stamp for o in a] == [o.stamp for o in b]
    assert all(np.array_equal(x.position, y.position) for x, y in zip(a, b))
    assert not all(np.array_equal(x.position, y.position) for x, y in zip(a, c))


@pytest.mark.parametrize("field, value", [("rate_hz", 0.0), ("rate_hz", float("nan")), ("noise_m", -0.001),
                                          ("latency_s", float("inf")), ("drop_probability", 1.5)])
def test_bad_settings_are_value_errors_naming_them(field, value):
    with pytest.raises(ValueError, match=field):
        TrackerConfig(**{field: value})


@pytest.mark.parametrize("field, value", [("rate_hz", "120"), ("noise_m", None), ("latency_s", True),
                                          ("drop_probability", [0.1])])
def test_settings_that_are_not_numbers_are_value_errors(field, value):
    """Strings, None, booleans and lists are refused by name, not parsed or a TypeError."""
    with pytest.raises(ValueError, match=field):
        TrackerConfig(**{field: value})


def _hang(*_):
    raise TimeoutError("update() did not return within 20 s")


@pytest.mark.parametrize("time", [float("inf"), 1e300, float("nan"), "0.1", None])
def test_a_bad_time_is_a_value_error_not_a_hang(time):
    """The tick grid advances by additions: an infinite or huge time never ended the loop (a hang),
    a NaN was silently ignored. Both are refused by name; a long but valid gap is one jump."""
    previous = signal.signal(signal.SIGALRM, _hang)
    signal.alarm(20)
    try:
        with pytest.raises(ValueError, match="time"):
            MocapBallTracker(seed=1).update(time, [1.0, 0.0, 1.5])
        tr = MocapBallTracker(seed=1)
        tr.update(0.0, [1.0, 0.0, 1.5])
        tr.update(1e8, [1.0, 0.0, 1.5])                 # 1.2e10 ticks: jumped, not looped
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert 1e8 < tr._next <= 1e8 + tr._period + 1e-6


def test_time_going_back_and_bad_positions_are_refused():
    tr = MocapBallTracker(seed=1)
    tr.update(1.0, [1.0, 0.0, 1.5])
    with pytest.raises(ValueError, match="non-decreasing"):
        tr.update(0.5, [1.0, 0.0, 1.5])
    for bad in ("1", [1.0, 2.0], [float("nan")] * 3):   # a string was broadcast to (3,)
        with pytest.raises(ValueError, match="true_position"):
            MocapBallTracker(seed=1).update(0.0, bad)
    for kw, name in (({"config": {}}, "config"), ({"seed": 1.5}, "seed"), ({"start_time": float("nan")}, "start_time")):
        with pytest.raises(ValueError, match=name):
            MocapBallTracker(**kw)


@pytest.mark.parametrize("times, positions, name", [
    (0.5, [1.0, 0.0, 1.5], "times, positions"),                     # a TypeError (0-d iteration)
    ([0.0, 0.1], [[1.0, 0.0, 1.5]], "times, positions"),            # one position short: zip dropped a time
    ([0.0, 0.1], [[1.0, 0.0], [1.0, 0.0]], "times, positions"),
    (["0.0", "0.1"], [[1.0, 0.0, 1.5]] * 2, "times"),
    ([0.0, float("nan")], [[1.0, 0.0, 1.5]] * 2, "time"),
])
def test_track_refuses_mismatched_or_bad_recordings(times, positions, name):
    with pytest.raises(ValueError, match=name):
        MocapBallTracker(seed=1).track(times, positions)
