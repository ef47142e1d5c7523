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
candidates, row r = the r-th uniform of each) from ``Generator(PCG64(SeedSequence(seed,
spawn_key=(k,))))``, the k-th child of ``SeedSequence(seed)``. The chunking is fixed, so a seed
gives the same candidates for any thread count; the kernel computes cos/sin and the cube root
itself (within about 1 ulp of numpy's; the same bits on every machine).

One C++ call (``_core.CandidateSampler.draw``, ``draw_and_solve_range`` of candidates.hpp), GIL
released, on its own threads: numpy's uniforms, reproduced bit for bit in C++ (``rng.hpp``: PCG64
and numpy's SeedSequence mixing, both published algorithms; the tests compare the streams with
numpy's), the hit states, and the approach primitives from the start state to them (jerk
coefficients and cost: batch.hpp's ``solve_fixed_range``, the planner's batch solve), written
straight into the arrays the planner's ``primitives.Batch`` holds. Why in C++: the numpy
generator, the per-chunk ``SeedSequence`` (≈ 13 µs each) and a Python thread pool cost more than
the arithmetic, and the separate solve read the hit states back from memory. The seeding is done
in C++ too (a few hundred integer operations per chunk) rather than by passing each chunk's
``PCG64(...).state`` from Python: 123 chunks for 10⁶ candidates would cost ≈ 1.7 ms of Python.
Each thread starts its rows' streams where its range begins (``pcg64_advance``, O(log n)), so the
work splits over candidates, not chunks: a single chunk runs on several threads too.

Workspace (``candidate_workspace``): the planner's per-candidate buffers (the draw's outputs, the
check's status and witness, the census's indices, the predicted speeds: 162 bytes per candidate,
≈ 162 MB for 10⁶) are views of one slab per candidate count, kept between plans. Why: fresh
arrays of that size are fresh mmap'd pages, and zeroing them on first touch cost 30–56 ms of
system time per 10⁶-candidate plan (≈ 4,000 page faults). Every buffer is fully written by its
kernel before it is read (the draw, the check), or read only where written (the census's first
``found`` indices, the speeds of the ranked candidates), so a reused slab gives the same plan.

The reuse rule: a slab is handed out again only when nothing outside the cache references it —
numpy views keep their base alive, so any array the planner gave out (``diagnostics["batch"]``,
a view of it, a ``Primitive`` row of it) holds a reference to the slab, and
``sys.getrefcount(slab)`` is then above what a free slab shows (that number is measured at import
on the same code path, not assumed, since interpreters count differently). A busy slab is never
written: the plan gets a new slab, which replaces the old one in the cache (the old one lives on
as long as the caller holds it). The look-up and the check happen under a lock, and the plan
holds the slab in a local from the check on, so two threads never get the same slab. Raw
pointers taken out of numpy (``ctypes``, C extensions keeping ``data`` pointers without a
reference) are not seen: do not keep those past a plan. At most ``WORKSPACE_SIZES`` candidate
counts are kept (the most recent); ``Planner.clear_workspaces()`` frees them. The slabs belong
to a ``Workspaces`` object that the planner owns (no module-level state).
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..primitives._validate import threads_arg
from ..primitives.core import Batch

#: candidates per chunk (8192, the C++ kernel's ``kDrawChunk``): chunk k's uniforms come from the
#: k-th child of ``SeedSequence(seed)``. Fixed, so a seed gives the same candidates for any thread
#: count.
CHUNK = int(_core.DRAW_CHUNK)

_MASK32 = 0xFFFFFFFF

#: the workspace's buffers: name, dtype, values per candidate (float64 first: 64-byte aligned)
_LAYOUT = (("alpha", np.float64, 3), ("beta", np.float64, 3), ("gamma", np.float64, 3),
           ("hit_velocity", np.float64, 3), ("hit_acceleration", np.float64, 3),
           ("duration", np.float64, 1), ("cost", np.float64, 1), ("witness", np.float64, 1),
           ("speed", np.float64, 1), ("index", np.int64, 1), ("status", np.int8, 1),
           ("normal_ok", np.bool_, 1))
#: how many candidate counts keep a workspace (the most recently used)
WORKSPACE_SIZES = 2


def _offsets(count: int):
    """(name, shape, dtype, byte offset) of each buffer, and the slab's size in bytes."""
    layout, offset = [], 0
    for name, dtype, width in _LAYOUT:
        dtype = np.dtype(dtype)
        layout.append((name, (count, width) if width > 1 else (count,), dtype, offset))
        offset += -(-count * width * dtype.itemsize // 64) * 64
    return tuple(layout), max(offset, 64)


def _take(cache: dict, key):
    """``cache[key]`` if nothing outside the cache references it, else None (the same code path
    measures ``_FREE_REFS``)."""
    slab = cache.get(key)
    if slab is not None and sys.getrefcount(slab) <= _FREE_REFS:
        return slab
    return None


def _free_refs() -> int:
    """The reference count ``_take`` sees for an object only a dict holds (its own code path)."""
    probe = {0: object()}
    slab = probe.get(0)
    return sys.getrefcount(slab)


_FREE_REFS = _free_refs()


class Workspaces:
    """The per-candidate buffers of one planner (``planning.Planner`` owns one; see the module
    docstring): a slab per candidate count, ``WORKSPACE_SIZES`` counts at most (the most
    recently used), handed out again only when nothing outside references it."""

    def __init__(self):
        self.slabs: dict = {}        # candidate count -> slab (uint8), in use order (last: newest)
        self._layouts: dict = {}     # candidate count -> ``_offsets(count)``
        self._lock = threading.Lock()

    def take(self, count: int) -> dict:
        """Buffers for ``count`` candidates: a dict of fresh, writable views (``_LAYOUT``) of a
        kept slab that nothing else references, or of a new one."""
        count = int(count)
        layout = self._layouts.get(count)
        if layout is None:
            if len(self._layouts) > 16:
                self._layouts.clear()
            layout = self._layouts[count] = _offsets(count)
        layout, size = layout
        with self._lock:
            slab = _take(self.slabs, count)
            if slab is None:
                slab = np.empty(size + 64, dtype=np.uint8)   # room to start at a 64-byte boundary
            self.slabs.pop(count, None)
            self.slabs[count] = slab                 # the newest last
            while len(self.slabs) > WORKSPACE_SIZES:
                del self.slabs[next(iter(self.slabs))]
        return _views(slab, layout)

    def clear(self) -> None:
        """Drop the kept slabs (their memory is freed once no plan's arrays use it)."""
        with self._lock:
            self.slabs.clear()


def _views(slab, layout) -> dict:
    # views whose base is the slab (np.ndarray over its buffer: ≈ 0.5 µs each), 64-byte aligned
    shift = -slab.ctypes.data % 64
    return {name: np.ndarray(shape, dtype, slab, shift + offset)
            for name, shape, dtype, offset in layout}


def candidate_workspace(count: int, workspaces: Workspaces | None = None) -> dict:
    """Buffers for ``count`` candidates: from ``workspaces`` (kept between plans), or, without
    one, a fresh slab."""
    if workspaces is not None:
        return workspaces.take(count)
    layout, size = _offsets(int(count))
    return _views(np.empty(size + 64, dtype=np.uint8), layout)


def seed_words(seed: int) -> np.ndarray:
    """``seed`` as numpy's ``SeedSequence`` takes an int: its little-endian 32-bit words ([0] for
    0). ValueError for a negative seed (numpy's rule)."""
    seed = int(seed)
    if seed < 0:
        raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")
    words = [seed & _MASK32]
    seed >>= 32
    while seed:
        words.append(seed & _MASK32)
        seed >>= 32
    return np.array(words, dtype=np.uint32)


@dataclass(frozen=True)
class HitRequest:
    """What the candidates are drawn for (the caller's geometry and start state; the sampling
    settings give the ranges). Vectors are 3-sequences (tuples or (3,) arrays), world frame
    unless said otherwise.

    ``direction``: the desired ball direction (unit); ``yaw``: the fixed hit yaw (rad);
    ``gravity``: the gravity vector (m/s²); ``offset``: sweet spot − CoG in the base frame;
    ``normal``: the racket face normal in the base frame; ``ball``: the ball's position;
    ``start_position``, ``start_velocity``, ``start_acceleration``: the CoG's start state (the
    approach primitives start there); ``duration_min``: the lower end of the duration clip
    besides ``settings.duration[0]`` (s: the racket's swing time); ``cos_tolerance``: the cosine
    of the face normal's allowed angle to ``direction`` (``normal_ok``)."""

    direction: Sequence[float]
    yaw: float
    gravity: Sequence[float]
    offset: Sequence[float]
    normal: Sequence[float]
    ball: Sequence[float]
    start_position: Sequence[float]
    duration_min: float
    cos_tolerance: float
    start_velocity: Sequence[float] = (0.0, 0.0, 0.0)
    start_acceleration: Sequence[float] = (0.0, 0.0, 0.0)


def _sampler(settings, request: HitRequest):
    """The C++ sampler of ``request`` with the ranges of ``settings`` (the duration clipped to
    [max(duration[0], duration_min), duration[1]], never an empty range)."""
    lo = max(settings.duration[0], request.duration_min)
    return _core.CandidateSampler(
        direction=tuple(request.direction), yaw=float(request.yaw),
        gravity=tuple(request.gravity), offset=tuple(request.offset),
        normal=tuple(request.normal), ball=tuple(request.ball),
        start=tuple(request.start_position), hit_speed=settings.hit_speed,
        velocity_cone=settings.velocity_cone,
        hit_acceleration_max=settings.hit_acceleration_max,
        average_speed=settings.average_speed, path_stretch=settings.path_stretch,
        duration=(lo, max(settings.duration[1], lo)),
        cos_tolerance=float(request.cos_tolerance))


_DRAWN = ("hit_velocity", "hit_acceleration", "duration", "normal_ok", "alpha", "beta", "gamma",
          "cost")


def _draw_outputs(count: int, hit_positions: bool, out: dict | None) -> dict:
    """The arrays the draw writes: ``out``'s (a ``candidate_workspace``) or fresh ones, and a
    fresh ``hit_position`` if asked for."""
    if out is None:
        alpha, beta, gamma = np.empty((3, count, 3))    # one allocation, three C-contiguous blocks
        out = {"hit_velocity": np.empty((count, 3)), "hit_acceleration": np.empty((count, 3)),
               "duration": np.empty(count), "normal_ok": np.empty(count, dtype=bool),
               "alpha": alpha, "beta": beta, "gamma": gamma, "cost": np.empty(count)}
    else:
        out = {name: out[name] for name in _DRAWN}
    if hit_positions:
        out["hit_position"] = np.empty((count, 3))
    return out


def sample_candidates(seed: int, settings, request: HitRequest, threads: int | None = None,
                      hit_positions: bool = True, out: dict | None = None) -> dict:
    """All ``settings.candidates`` candidates of ``seed`` for ``request``, in chunks of
    ``CHUNK`` (chunk k from the k-th child of ``SeedSequence(seed)``), on ``threads`` threads
    (None: all cores).

    For each candidate: velocity and acceleration at the hit, the hit attitude from the
    acceleration and ``request.yaw``, the CoG position that puts the sweet spot
    (``request.offset`` = sweet spot − CoG, base frame) on the ball, the face normal's alignment
    with ``request.direction`` (``normal_ok``: cos ≥ ``request.cos_tolerance``), the duration
    (clipped to [max(duration[0], request.duration_min), duration[1]]), and the approach
    primitive from the request's start state to the hit state in that duration. Returns a dict
    of arrays ``hit_position``, ``hit_velocity``, ``hit_acceleration`` (N, 3), ``duration``
    (N,), ``normal_ok`` (N,) bool, the primitives' jerk coefficients ``alpha``, ``beta``,
    ``gamma`` (N, 3) and ``cost`` (N,). ``hit_positions=False`` leaves ``hit_position`` out
    (the planner needs it only for the solve: 24 of the 161 bytes per candidate less to
    write). ``out``: a ``candidate_workspace`` to write into (its arrays are returned, fully
    overwritten) instead of fresh arrays.
    """
    words = seed_words(seed)
    sampler = _sampler(settings, request)
    out = _draw_outputs(settings.candidates, hit_positions, out)
    sampler.draw(words, tuple(request.start_velocity), tuple(request.start_acceleration),
                 out.get("hit_position"), out["hit_velocity"], out["hit_acceleration"],
                 out["duration"], out["normal_ok"], out["alpha"], out["beta"], out["gamma"],
                 out["cost"], threads=threads_arg(threads))
    return out


def candidate_batch(drawn: dict, p0, v0, a0, gravity) -> Batch:
    """The approach primitives of ``sample_candidates``' output as a ``primitives.Batch`` that
    holds its arrays (no copies; made read-only): ``p0``, ``v0``, ``a0`` the start state as
    C-contiguous (1, 3) rows, ``gravity`` (3,) float64 (``primitives.core._gravity``'s form)."""
    arrays = (p0, v0, a0, drawn["duration"], drawn["alpha"], drawn["beta"], drawn["gamma"],
              drawn["cost"])
    for a in arrays:
        a.flags.writeable = False
    T = drawn["duration"]
    return Batch._new(p0, v0, a0, drawn["alpha"], drawn["beta"], drawn["gamma"], T, T.shape[0],
                      drawn["cost"], gravity)
