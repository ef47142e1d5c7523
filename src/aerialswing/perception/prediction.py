"""The ball's predicted path with its uncertainty: the data the planner reads (plain data).

A :class:`BallPrediction` is made by the ball estimator (``perception.estimator``) from the
estimate at ``stamp`` (s, the clock of the observations) and sampled on an increasing grid of
absolute times ``times`` covering the next ~2 s. The planner reads it through :meth:`at` only; it
knows nothing of how the prediction was made. Positions in m (world frame, z up), velocities in
m/s, covariances in m² (position) and (m/s)² (velocity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..primitives._validate import as_float_array, first_bad, real_number

#: A covariance is symmetric when |P[i, j] - P[j, i]| <= COVARIANCE_TOLERANCE * max |P| and
#: positive semi-definite when its least eigenvalue is >= -COVARIANCE_TOLERANCE * its largest
#: (each grid time's matrix on its own scale). The estimator's unscented transform gives
#: asymmetries of ~3e-16 relative and no negative eigenvalue; 1e-9 leaves room for rounding in
#: other producers while refusing anything that is not a covariance (a negative eigenvalue reads
#: as an imaginary σ along some direction: a better-than-perfect prediction).
COVARIANCE_TOLERANCE = 1e-9


def _array(name: str, value) -> np.ndarray:
    """``value`` as a read-only float64 private copy, or ValueError naming ``name``."""
    a = np.array(as_float_array(name, value), dtype=float)
    a.flags.writeable = False
    return a


def _check_covariances(name: str, a: np.ndarray) -> None:
    """ValueError naming ``name[k]`` unless every (3, 3) matrix of ``a`` (finite, (K, 3, 3)) has
    variances >= 0 and is symmetric and positive semi-definite (:data:`COVARIANCE_TOLERANCE`)."""
    diagonal = np.diagonal(a, axis1=1, axis2=2)
    if np.any(diagonal < 0.0):
        i, j = np.argwhere(diagonal < 0.0)[0]
        raise ValueError(f"{name}[{i}, {j}, {j}]: a variance must be >= 0, got {float(a[i, j, j])!r}")
    scale = np.abs(a).max(axis=(1, 2))
    gap = np.abs(a - a.transpose(0, 2, 1))
    bad = gap.max(axis=(1, 2)) > COVARIANCE_TOLERANCE * scale
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        i, j = np.unravel_index(int(np.argmax(gap[k])), (3, 3))
        raise ValueError(f"{name}[{k}]: a covariance must be symmetric (within {COVARIANCE_TOLERANCE!r} "
                         f"relative), got [{i}, {j}] = {float(a[k, i, j])!r} but [{j}, {i}] = "
                         f"{float(a[k, j, i])!r}")
    eig = np.linalg.eigvalsh(0.5 * (a + a.transpose(0, 2, 1)))
    bad = eig[:, 0] < -COVARIANCE_TOLERANCE * np.maximum(eig[:, -1], 0.0)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name}[{k}]: a covariance must be positive semi-definite, got the "
                         f"eigenvalue {float(eig[k, 0])!r} (largest {float(eig[k, -1])!r})")


@dataclass(frozen=True)
class BallPrediction:
    stamp: float                  # s: time of the estimate the prediction starts from
    times: np.ndarray             # (K,) s, absolute, strictly increasing, times[0] >= stamp
    positions: np.ndarray         # (K, 3) m
    velocities: np.ndarray        # (K, 3) m/s
    position_covariances: np.ndarray   # (K, 3, 3) m²
    velocity_covariances: np.ndarray   # (K, 3, 3) (m/s)²

    def __post_init__(self):
        """Checked, and kept as read-only private copies (the caller's arrays may change after;
        the planner relies on the order of ``times``). Numbers by the package's rules
        (``primitives._validate``: no strings, booleans, complex or None entries); a variance
        (a covariance's diagonal) is >= 0 (a negative one read as σ = 0, a perfect prediction);
        each covariance is symmetric and positive semi-definite within
        :data:`COVARIANCE_TOLERANCE` (the hit window reads σ off the diagonal, the planner's
        interpolation assumes covariances)."""
        t = _array("times", self.times)
        k = t.shape[0] if t.ndim == 1 else -1
        if k < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
            raise ValueError(f"times: must be a finite, strictly increasing (K>=2,) array, got shape {t.shape}")
        shapes = {"positions": (k, 3), "velocities": (k, 3),
                  "position_covariances": (k, 3, 3), "velocity_covariances": (k, 3, 3)}
        for name, shape in shapes.items():
            a = _array(name, getattr(self, name))
            if a.shape != shape:
                raise ValueError(f"{name}: must be a finite array of shape {shape}, got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name}: must be a finite array of shape {shape}, got "
                                 f"{first_bad(name, a, ~np.isfinite(a))}")
            if a.ndim == 3:
                _check_covariances(name, a)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "times", t)
        stamp = real_number("stamp", self.stamp, finite=False)
        if not np.isfinite(stamp) or stamp > t[0] + 1e-12:
            raise ValueError(f"stamp: must be finite and <= times[0] ({t[0]}), got {self.stamp}")
        object.__setattr__(self, "stamp", stamp)

    @property
    def horizon(self) -> float:
        """Last predicted time (s, absolute)."""
        return float(self.times[-1])

    def at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position (…, 3), velocity (…, 3), position covariance (…, 3, 3)) at absolute time(s)
        ``t`` inside [times[0], times[-1]], by cubic Hermite interpolation of the position (from
        positions and velocities), linear interpolation of the velocity and covariance."""
        t = as_float_array("t", t)
        if not np.all(np.isfinite(t)) or np.any(t < self.times[0] - 1e-12) or np.any(t > self.times[-1] + 1e-12):
            raise ValueError(f"t: must lie in [{self.times[0]}, {self.times[-1]}], got {t}")
        tt = np.clip(t, self.times[0], self.times[-1])
        i = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, len(self.times) - 2)
        t0, t1 = self.times[i], self.times[i + 1]
        h = (t1 - t0)
        s = ((tt - t0) / h)[..., None]
        p0, p1 = self.positions[i], self.positions[i + 1]
        v0, v1 = self.velocities[i], self.velocities[i + 1]
        hh = h[..., None]
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        pos = h00 * p0 + h10 * hh * v0 + h01 * p1 + h11 * hh * v1
        vel = (1 - s) * v0 + s * v1
        c = (1 - s[..., None]) * self.position_covariances[i] + s[..., None] * self.position_covariances[i + 1]
        return pos, vel, c
