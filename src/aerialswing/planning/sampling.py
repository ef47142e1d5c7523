"""End-state sampling (paper §2.2): hit velocities, hit accelerations and durations, vectorised.

Why sampling: the ball is fixed, so the hit *position* is fixed by geometry (``hit_geometry``) and
only the end velocity, end acceleration and traverse time remain free. Each is drawn from a
seeded ``numpy.random.Generator`` (reproducible plans; the seed is in the plan), in one vectorised
pass, so 10⁶ candidates cost a few tens of milliseconds of numpy and nothing per candidate in
Python.

- Velocity directions are uniform on the spherical cap of half-angle ``velocity_cone`` about the
  desired ball direction (uniform in cos θ): the robot moves *into* the ball, which adds the body's
  speed to the racket's. Magnitudes are uniform in ``hit_speed``.
- Accelerations are uniform in a ball (radius ``hit_acceleration_max``): the paper samples them in
  the workspace; a ball keeps the hit tilt bounded, and the tilt is what moves the face normal.
- Durations: the paper's rule, path length / average speed. The path length is the straight-line
  distance times ``path_stretch``; average speeds are uniform in ``average_speed``; the result is
  clipped to the duration range (whose lower end also covers the racket's swing time).
"""

from __future__ import annotations

import numpy as np


def orthonormal_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``axis`` to a right-handed orthonormal basis."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(helper, axis)
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)
    return axis, u, w


def sample_cone(rng: np.random.Generator, axis, half_angle: float, count: int) -> np.ndarray:
    """``count`` unit vectors uniform on the cap {x : angle(x, axis) ≤ half_angle}; (count, 3)."""
    axis, u, w = orthonormal_basis(axis)
    cos_theta = rng.uniform(np.cos(half_angle), 1.0, count)
    sin_theta = np.sqrt(np.maximum(0.0, 1.0 - cos_theta * cos_theta))
    phi = rng.uniform(0.0, 2.0 * np.pi, count)
    return (cos_theta[:, None] * axis + (sin_theta * np.cos(phi))[:, None] * u
            + (sin_theta * np.sin(phi))[:, None] * w)


def sample_ball(rng: np.random.Generator, radius: float, count: int) -> np.ndarray:
    """``count`` points uniform in the ball of ``radius`` about 0; (count, 3)."""
    direction = rng.standard_normal((count, 3))
    norm = np.linalg.norm(direction, axis=1)
    norm[norm == 0.0] = 1.0
    scale = radius * rng.uniform(0.0, 1.0, count) ** (1.0 / 3.0) / norm
    return direction * scale[:, None]


def sample_hit_states(rng: np.random.Generator, settings, direction, count: int):
    """End velocity (count, 3), end acceleration (count, 3) and average speed (count,)."""
    speeds = rng.uniform(settings.hit_speed[0], settings.hit_speed[1], count)
    velocity = sample_cone(rng, direction, settings.velocity_cone, count) * speeds[:, None]
    acceleration = sample_ball(rng, settings.hit_acceleration_max, count)
    average_speed = rng.uniform(settings.average_speed[0], settings.average_speed[1], count)
    return velocity, acceleration, average_speed


def durations(start_position, end_positions, average_speed, settings, duration_min: float):
    """Traverse time = stretched straight-line distance / average speed, clipped; (count,)."""
    distance = np.linalg.norm(np.asarray(end_positions) - np.asarray(start_position), axis=1)
    lo = max(settings.duration[0], duration_min)
    hi = max(settings.duration[1], lo)
    return np.clip(settings.path_stretch * distance / average_speed, lo, hi)
