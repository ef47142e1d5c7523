"""End-state sampling (paper §2.2): hit velocities, hit accelerations and durations.

Why sampling: the ball is fixed, so the hit *position* is fixed by geometry (``hit_geometry``) and
only the end velocity, end acceleration and traverse time remain free. The uniforms come from a
seeded ``numpy.random.Generator`` (reproducible plans; the seed is in the plan); their transform
into candidates is the C++ kernel ``aerialswing/candidates.hpp`` (``_core.CandidateSampler``),
which holds the formulas:

- Velocity directions are uniform on the spherical cap of half-angle ``velocity_cone`` about the
  desired ball direction (uniform in cos θ): the robot moves *into* the ball, which adds the body's
  speed to the racket's. Magnitudes are uniform in ``hit_speed``.
- Accelerations are uniform in a ball (radius ``hit_acceleration_max``): the paper samples them in
  the workspace; a ball keeps the hit tilt bounded, and the tilt is what moves the face normal.
- The hit attitude follows from the acceleration at the fixed yaw (``flatness``); it places the CoG
  so that the sweet spot is on the ball and turns the face normal (``normal_ok``: within the
  tolerance of the desired direction).
- Durations: the paper's rule, path length / average speed. The path length is the straight-line
  distance times ``path_stretch``; average speeds are uniform in ``average_speed``; the result is
  clipped to the duration range (whose lower end also covers the racket's swing time).

Streams: candidates come in chunks of ``CHUNK``; chunk k draws ``rng.random((7, m))`` (m ≤ CHUNK
candidates, row r = the r-th uniform of each) from the k-th child of ``SeedSequence(seed)``. The
chunking is fixed, so a seed gives the same candidates for any thread count; the kernel computes
cos/sin and the cube root itself (within about 1 ulp of numpy's; the same bits on every machine).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .. import _core

#: candidates per chunk: each chunk's uniforms (7 × 64 KB) stay in cache between the generator
#: and the kernel, and chunks run on threads (both release the GIL). Fixed, so a seed gives the
#: same candidates for any thread count.
CHUNK = 8192


def sample_candidates(seed: int, settings, direction, yaw: float, gravity, offset, normal, ball,
                      start_position, duration_min: float, cos_tolerance: float,
                      threads: int | None = None) -> dict:
    """All candidates' hit states, in chunks of ``CHUNK`` (one child generator of
    ``SeedSequence(seed)`` per chunk), on ``threads`` threads (None: all cores).

    For each candidate: velocity and acceleration at the hit, the hit attitude from the
    acceleration and yaw, the CoG position that puts the sweet spot (``offset`` = sweet spot −
    CoG, base frame) on the ball, the face normal's alignment with ``direction`` (``normal_ok``:
    cos ≥ ``cos_tolerance``), and the duration (clipped to [max(duration[0], duration_min),
    duration[1]]). Returns a dict of arrays ``hit_position``, ``hit_velocity``,
    ``hit_acceleration`` (N, 3), ``duration`` (N,), ``normal_ok`` (N,) bool.
    """
    count = settings.candidates
    out = {"hit_position": np.empty((count, 3)), "hit_velocity": np.empty((count, 3)),
           "hit_acceleration": np.empty((count, 3)), "duration": np.empty(count),
           "normal_ok": np.empty(count, dtype=bool)}
    lo = max(settings.duration[0], duration_min)
    sampler = _core.CandidateSampler(
        direction=tuple(direction), yaw=float(yaw), gravity=tuple(gravity), offset=tuple(offset),
        normal=tuple(normal), ball=tuple(ball), start=tuple(start_position),
        hit_speed=settings.hit_speed, velocity_cone=settings.velocity_cone,
        hit_acceleration_max=settings.hit_acceleration_max,
        average_speed=settings.average_speed, path_stretch=settings.path_stretch,
        duration=(lo, max(settings.duration[1], lo)), cos_tolerance=float(cos_tolerance))
    starts = range(0, count, CHUNK)

    def fill(chunks) -> None:
        buffer = np.empty(7 * min(CHUNK, count))
        for k in chunks:
            a = starts[k]
            b = min(a + CHUNK, count)
            uniforms = buffer[:7 * (b - a)].reshape(7, b - a)
            # the k-th child of SeedSequence(seed), built directly (what spawn() builds)
            child = np.random.SeedSequence(seed, spawn_key=(k,))
            np.random.Generator(np.random.PCG64(child)).random(out=uniforms)
            sampler.sample(uniforms, out["hit_position"][a:b], out["hit_velocity"][a:b],
                           out["hit_acceleration"][a:b], out["duration"][a:b],
                           out["normal_ok"][a:b], threads=1)

    workers = min(threads if threads is not None else (os.cpu_count() or 1), len(starts))
    if workers <= 1:
        fill(range(len(starts)))
    else:
        # contiguous runs of chunks, one per worker (fewer tasks: less pool overhead)
        bounds = np.linspace(0, len(starts), workers + 1).astype(int)
        with ThreadPoolExecutor(max_workers=workers) as pool:
            list(pool.map(fill, [range(bounds[w], bounds[w + 1]) for w in range(workers)]))
    return out
