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

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .flatness import rotate_by_attitude

#: candidates per chunk: each chunk's temporaries (64 KB per array) stay in cache and on the heap
#: (no page faults from fresh large allocations), and chunks run on threads (numpy releases the
#: GIL). Fixed, so a seed gives the same candidates for any thread count.
CHUNK = 8192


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
    """End velocity (count, 3), end acceleration (count, 3) and average speed (count,).

    One draw of 7 uniforms per candidate (one generator call: the cost at 10⁶ candidates is the
    arithmetic, not the calls), transformed exactly as ``sample_cone`` (velocity direction),
    uniform speed, uniform-in-ball acceleration (direction uniform on the sphere: cos θ uniform in
    [−1, 1]; radius R·u^(1/3)), and uniform average speed.
    """
    return hit_states_from_uniforms(rng.random((7, count)), settings, orthonormal_basis(direction))


def _circle(u):
    """cos and sin of 2π·u for u in [0, 1)."""
    c = u * (2.0 * np.pi)
    np.cos(c, out=c)
    s = c * c
    np.subtract(1.0, s, out=s)
    np.maximum(0.0, s, out=s)
    np.sqrt(s, out=s)
    np.copysign(s, 0.5 - u, out=s)
    return c, s


def hit_states_from_uniforms(u: np.ndarray, settings, basis):
    """The transform of ``sample_hit_states`` for given uniforms ``u`` (7, count).

    In-place arithmetic (fewer temporaries), each value computed with the same operations in the
    same order as the plain formulas in the comments (the same bits)."""
    count = u.shape[1]
    axis, e1, e2 = basis
    lo, hi = settings.hit_speed
    speed = u[0] * (hi - lo)                 # lo + (hi − lo)·u₀
    speed += lo
    cos_cone = u[1] * (1.0 - np.cos(settings.velocity_cone))
    np.subtract(1.0, cos_cone, out=cos_cone)  # 1 − (1 − cos cone)·u₁
    sin_cone = cos_cone * cos_cone            # √max(0, 1 − cos²)
    np.subtract(1.0, sin_cone, out=sin_cone)
    np.maximum(0.0, sin_cone, out=sin_cone)
    np.sqrt(sin_cone, out=sin_cone)
    # azimuth φ = 2π·u: cos φ, and sin φ = ±√(1 − cos²φ) with the sign of π − φ (one
    # transcendental call instead of two)
    cos_phi, sin_phi = _circle(u[2])
    a = speed * cos_cone
    sin_cone *= speed                         # speed·sin(cone)
    b = sin_cone * cos_phi
    c = sin_phi
    c *= sin_cone
    velocity = np.empty((count, 3))
    t1 = np.empty(count)
    t2 = np.empty(count)
    for k in range(3):                        # a·axis + b·e₁ + c·e₂
        np.multiply(a, axis[k], out=t1)
        np.multiply(b, e1[k], out=t2)
        t1 += t2
        np.multiply(c, e2[k], out=t2)
        t1 += t2
        velocity[:, k] = t1
    cos_t = u[3] * 2.0                        # 2·u₃ − 1
    cos_t -= 1.0
    radius = np.cbrt(u[4])                    # R·∛u₄
    radius *= settings.hit_acceleration_max
    rho = cos_t * cos_t                       # radius·√max(0, 1 − cos²θ)
    np.subtract(1.0, rho, out=rho)
    np.maximum(0.0, rho, out=rho)
    np.sqrt(rho, out=rho)
    rho *= radius
    cos_psi, sin_psi = _circle(u[5])
    acceleration = np.empty((count, 3))
    np.multiply(rho, cos_psi, out=acceleration[:, 0])
    np.multiply(rho, sin_psi, out=acceleration[:, 1])
    np.multiply(radius, cos_t, out=acceleration[:, 2])
    lo, hi = settings.average_speed
    average_speed = u[6] * (hi - lo)          # lo + (hi − lo)·u₆
    average_speed += lo
    return velocity, acceleration, average_speed


def durations(start_position, end_positions, average_speed, settings, duration_min: float):
    """Traverse time = stretched straight-line distance / average speed, clipped; (count,)."""
    d = np.asarray(end_positions) - np.asarray(start_position)
    distance = np.sqrt(np.einsum("ij,ij->i", d, d))
    lo = max(settings.duration[0], duration_min)
    hi = max(settings.duration[1], lo)
    return np.clip(settings.path_stretch * distance / average_speed, lo, hi)


def sample_candidates(seed: int, settings, direction, yaw: float, gravity, offset, normal, ball,
                      start_position, duration_min: float, cos_tolerance: float,
                      threads: int | None = None) -> dict:
    """All candidates' hit states, in chunks of ``CHUNK`` (one child generator of
    ``SeedSequence(seed)`` per chunk), on ``threads`` threads (None: all cores).

    For each candidate: velocity and acceleration at the hit (``sample_hit_states``), the hit
    attitude from the acceleration and yaw, the CoG position that puts the sweet spot
    (``offset`` = sweet spot − CoG, base frame) on the ball, the face normal's alignment with
    ``direction`` (``normal_ok``), and the duration (``durations``). Returns a dict of arrays
    ``hit_position``, ``hit_velocity``, ``hit_acceleration`` (N, 3), ``duration`` (N,),
    ``normal_ok`` (N,) bool.
    """
    count = settings.candidates
    out = {"hit_position": np.empty((count, 3)), "hit_velocity": np.empty((count, 3)),
           "hit_acceleration": np.empty((count, 3)), "duration": np.empty(count),
           "normal_ok": np.empty(count, dtype=bool)}
    basis = orthonormal_basis(direction)
    ball = np.asarray(ball, dtype=float)
    direction = np.asarray(direction, dtype=float)
    chunks = [slice(k, min(k + CHUNK, count)) for k in range(0, count, CHUNK)]
    children = np.random.SeedSequence(seed).spawn(len(chunks))

    def fill(k: int) -> None:
        part = chunks[k]
        rng = np.random.default_rng(children[k])
        velocity, acceleration, average_speed = hit_states_from_uniforms(
            rng.random((7, part.stop - part.start)), settings, basis)
        offset_world, normal_world = rotate_by_attitude(acceleration, yaw, [offset, normal], gravity)
        np.subtract(ball, offset_world, out=out["hit_position"][part])
        out["hit_velocity"][part] = velocity
        out["hit_acceleration"][part] = acceleration
        out["duration"][part] = durations(start_position, out["hit_position"][part], average_speed,
                                          settings, duration_min)
        np.greater_equal(normal_world @ direction, cos_tolerance, out=out["normal_ok"][part])

    workers = threads if threads is not None else (os.cpu_count() or 1)
    if workers <= 1 or len(chunks) == 1:
        for k in range(len(chunks)):
            fill(k)
    else:
        with ThreadPoolExecutor(max_workers=min(workers, len(chunks))) as pool:
            list(pool.map(fill, range(len(chunks))))
    return out
