"""Batches of minimum-jerk primitives: ``solve``, ``Batch``, ``Primitive``, ``Status``, ``Sample``."""

from __future__ import annotations

import enum
from collections import namedtuple

import numpy as np

from .. import _core
from ._validate import as_float_array, broadcast_count, durations, threads_arg, vec3_rows
from .limits import Limits, _fmt, _fmt3

__all__ = ["Status", "Sample", "Batch", "Primitive", "solve", "DEFAULT_GRAVITY"]

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


class Status(enum.IntEnum):
    """Result of ``check``; equal to the C++ ``aerialswing::Status`` member for member."""

    FEASIBLE = 0
    THRUST_HIGH = 1
    THRUST_LOW = 2
    BODY_RATE = 3
    VELOCITY = 4
    ACCELERATION = 5
    HALFSPACE = 6
    SPHERE = 7
    BOX = 8
    INDETERMINATE = 9
    NOT_FINITE = 10


Sample = namedtuple("Sample", ["position", "velocity", "acceleration", "jerk"])
Sample.__doc__ = "State of primitives at given times: position, velocity, acceleration, jerk."


_DEFAULT_G = np.array(DEFAULT_GRAVITY)
_DEFAULT_G.flags.writeable = False


def _gravity(value) -> np.ndarray:
    if value is DEFAULT_GRAVITY:
        return _DEFAULT_G
    g = as_float_array("gravity", value)
    if g.shape != (3,):
        raise ValueError(f"gravity must have shape (3,), got shape {g.shape}")
    if not np.isfinite(g).all():
        raise ValueError(f"gravity must be finite, got {tuple(g.tolist())!r}")
    return np.ascontiguousarray(g)


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _own(a: np.ndarray) -> np.ndarray:
    """A read-only private copy (the caller may change its own array afterwards)."""
    return _readonly(np.array(a, dtype=np.float64, order="C", copy=True))


class Batch:
    """N primitives: start states, jerk coefficients per axis, durations.

    Built by :func:`solve`; ``Batch(p0, v0, a0, alpha, beta, gamma, duration, gravity)`` rebuilds
    one from its coefficients. All array attributes are read-only (N, 3) or (N,) float64 arrays.
    """

    __slots__ = ("_p0", "_v0", "_a0", "_alpha", "_beta", "_gamma", "_T", "_n", "_cost",
                 "_gravity", "__weakref__")

    def __init__(self, p0, v0, a0, alpha, beta, gamma, duration, gravity=DEFAULT_GRAVITY):
        rows = {}
        for name, value in (("p0", p0), ("v0", v0), ("a0", a0), ("alpha", alpha),
                            ("beta", beta), ("gamma", gamma)):
            rows[name] = vec3_rows(name, value)
        T = durations("duration", duration)
        n = broadcast_count([(k, v.shape[0]) for k, v in rows.items()] + [("duration", T.shape[0])])
        own = {k: _own(v) for k, v in rows.items()}
        self._init(own["p0"], own["v0"], own["a0"], own["alpha"], own["beta"], own["gamma"],
                   _own(T), n, None, _gravity(gravity))

    def _init(self, p0, v0, a0, alpha, beta, gamma, T, n, cost, gravity):
        self._p0, self._v0, self._a0 = p0, v0, a0
        self._alpha, self._beta, self._gamma = alpha, beta, gamma
        self._T, self._n, self._gravity = T, n, gravity
        self._cost = cost

    @classmethod
    def _new(cls, *args):
        obj = cls.__new__(cls)
        obj._init(*args)
        return obj

    # ---- attributes -------------------------------------------------------------------------
    def _full(self, a: np.ndarray, shape) -> np.ndarray:
        if a.shape[0] == self._n:
            return _readonly(a.view())
        return np.broadcast_to(a, shape)

    def __len__(self) -> int:
        return self._n

    @property
    def p0(self) -> np.ndarray:
        """Start positions (N, 3)."""
        return self._full(self._p0, (self._n, 3))

    @property
    def v0(self) -> np.ndarray:
        """Start velocities (N, 3)."""
        return self._full(self._v0, (self._n, 3))

    @property
    def a0(self) -> np.ndarray:
        """Start accelerations (N, 3)."""
        return self._full(self._a0, (self._n, 3))

    @property
    def alpha(self) -> np.ndarray:
        """Jerk coefficient alpha (N, 3): j(t) = gamma + beta t + alpha t^2 / 2."""
        return self._full(self._alpha, (self._n, 3))

    @property
    def beta(self) -> np.ndarray:
        """Jerk coefficient beta (N, 3)."""
        return self._full(self._beta, (self._n, 3))

    @property
    def gamma(self) -> np.ndarray:
        """Jerk coefficient gamma (N, 3)."""
        return self._full(self._gamma, (self._n, 3))

    @property
    def duration(self) -> np.ndarray:
        """Durations T (N,)."""
        return self._full(self._T, (self._n,))

    @property
    def gravity(self) -> np.ndarray:
        """Gravity (3,) used by the thrust and body-rate checks."""
        return _readonly(self._gravity.copy())

    @property
    def cost(self) -> np.ndarray:
        """J = integral_0^T |j(t)|^2 dt (N,), summed over the axes (not the time average)."""
        if self._cost is None:
            out = np.empty(self._n)
            _core.cost(self._p0, self._v0, self._a0, self._alpha, self._beta, self._gamma,
                       self._T, out, 0)
            self._cost = _readonly(out)
        return self._cost

    # ---- evaluation -------------------------------------------------------------------------
    def _times(self, t) -> tuple[np.ndarray, tuple]:
        """Times as an (M, K) array and the output shape (without the trailing 3)."""
        arr = as_float_array("t", t)
        if not np.isfinite(arr).all():
            raise ValueError(f"t must be finite, got {t!r}")
        n = self._n
        if arr.ndim == 0:
            return arr.reshape(1, 1), (n,)
        if arr.ndim == 1:
            if arr.shape[0] != n:
                raise ValueError(
                    f"t of shape {arr.shape} does not match the batch: use a scalar, (N,) or "
                    f"(N, K) with N = {n}")
            return np.ascontiguousarray(arr.reshape(n, 1)), (n,)
        if arr.ndim == 2 and arr.shape[0] in (n, 1):
            return np.ascontiguousarray(arr), (n, arr.shape[1])
        raise ValueError(f"t must be a scalar, (N,) or (N, K) with N = {n}, got shape {arr.shape}")

    def _evaluate(self, t, threads):
        times, shape = self._times(t)
        k = times.shape[1]
        outs = [np.empty((self._n, k, 3)) for _ in range(5)]
        _core.sample(self._p0, self._v0, self._a0, self._alpha, self._beta, self._gamma,
                     self._T, times, *outs, threads_arg(threads))
        return [o.reshape(shape + (3,)) for o in outs]

    def sample(self, t, threads=None) -> Sample:
        """Position, velocity, acceleration, jerk at times t.

        ``t``: scalar (all primitives at the same time) or (N,) (one time each) -> (N, 3) arrays;
        (N, K) -> (N, K, 3). Times outside [0, T] evaluate the polynomials' extension.
        """
        p, v, a, j, _ = self._evaluate(t, threads)
        return Sample(p, v, a, j)

    def snap(self, t, threads=None) -> np.ndarray:
        """Snap s(t) = beta + alpha t, same shapes as :meth:`sample`."""
        return self._evaluate(t, threads)[4]

    def check(self, limits: Limits, threads=None, *, _fast_path: bool = True, _block_isa: int = 0,
              _exact_witness: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Certified feasibility on [0, T]: ``(status, witness_time)``, both (N,).

        ``status`` holds :class:`Status` codes (int8); ``witness_time`` is a time at which the
        reported violation holds (NaN for FEASIBLE). ``_fast_path=False`` (internal, for tests)
        checks every primitive with the scalar kernel instead of the block fast path first; the
        results are the same. ``_block_isa`` (internal, for tests) picks the block path's compiled
        version: 0 the best this CPU runs, 1 baseline x86-64, 2 AVX2, 3 AVX-512VL
        (``_core.block_isa_supported``). ``_exact_witness=False`` (internal: the planner's mode,
        for tests) gives the same statuses, but the witness of an ACCELERATION violation that the
        block path decides on its own is its violation time, not always the one reported here.
        """
        if not isinstance(limits, Limits):
            raise ValueError(f"limits must be an aerialswing.primitives.Limits, got {limits!r}")
        status = np.empty(self._n, dtype=np.int8)
        witness = np.empty(self._n)
        _core.check(self._p0, self._v0, self._a0, self._alpha, self._beta, self._gamma, self._T,
                    self._gravity, **limits._pack(), status=status, witness=witness,
                    threads=threads_arg(threads), fast_path=bool(_fast_path),
                    block_isa=int(_block_isa), exact_witness=bool(_exact_witness))
        return status, witness

    # ---- indexing ---------------------------------------------------------------------------
    def _row(self, a: np.ndarray, idx):
        return a if a.shape[0] == 1 else np.ascontiguousarray(a[idx])

    def __getitem__(self, idx):
        if isinstance(idx, (int, np.integer)) and not isinstance(idx, bool):
            i = int(idx)
            if not -self._n <= i < self._n:
                raise IndexError(f"index {i} out of range for a batch of {self._n}")
            i %= self._n
            row = lambda a: a[0 if a.shape[0] == 1 else i]  # noqa: E731
            return Primitive(row(self._p0), row(self._v0), row(self._a0), row(self._alpha),
                             row(self._beta), row(self._gamma), float(row(self._T)),
                             self._gravity)
        # slices, integer arrays and boolean masks give a sub-batch
        sel = np.arange(self._n)[idx]
        if sel.ndim != 1:
            raise IndexError(f"unsupported batch index {idx!r}")
        n = sel.shape[0]
        pick = lambda a: (a if a.shape[0] == 1 else np.ascontiguousarray(a[sel]))  # noqa: E731
        cost = None if self._cost is None else _readonly(self._cost[sel])
        return Batch._new(pick(self._p0), pick(self._v0), pick(self._a0), pick(self._alpha),
                          pick(self._beta), pick(self._gamma), pick(self._T), n, cost,
                          self._gravity)

    def __iter__(self):
        for i in range(self._n):
            yield self[i]

    def __repr__(self) -> str:
        return (f"<aerialswing.primitives.Batch of {self._n} primitives, duration "
                f"{self.duration.min():.3g}..{self.duration.max():.3g} s>") if self._n else \
            "<aerialswing.primitives.Batch of 0 primitives>"


class Primitive:
    """One primitive: the same methods as :class:`Batch` with scalar shapes.

    ``repr`` is runnable Python (after ``import aerialswing.primitives``) that rebuilds it exactly.
    """

    __slots__ = ("_batch",)

    def __init__(self, p0, v0, a0, alpha, beta, gamma, duration, gravity=DEFAULT_GRAVITY):
        for name, value in (("p0", p0), ("v0", v0), ("a0", a0), ("alpha", alpha),
                            ("beta", beta), ("gamma", gamma)):
            if np.shape(value) != (3,):
                raise ValueError(f"{name} must have shape (3,), got shape {np.shape(value)}")
        if np.ndim(duration) != 0:
            raise ValueError(f"duration must be a scalar, got shape {np.shape(duration)}")
        self._batch = Batch(p0, v0, a0, alpha, beta, gamma, duration, gravity)

    p0 = property(lambda self: self._batch.p0[0], doc="start position (3,)")
    v0 = property(lambda self: self._batch.v0[0], doc="start velocity (3,)")
    a0 = property(lambda self: self._batch.a0[0], doc="start acceleration (3,)")
    alpha = property(lambda self: self._batch.alpha[0], doc="alpha (3,)")
    beta = property(lambda self: self._batch.beta[0], doc="beta (3,)")
    gamma = property(lambda self: self._batch.gamma[0], doc="gamma (3,)")
    gravity = property(lambda self: self._batch.gravity, doc="gravity (3,)")

    @property
    def duration(self) -> float:
        return float(self._batch.duration[0])

    @property
    def cost(self) -> float:
        return float(self._batch.cost[0])

    def _times(self, t):
        arr = as_float_array("t", t)
        if arr.ndim > 1:
            raise ValueError(f"t must be a scalar or (K,), got shape {arr.shape}")
        return arr

    def sample(self, t) -> Sample:
        """State at t: scalar -> (3,) arrays, (K,) -> (K, 3)."""
        arr = self._times(t)
        s = self._batch.sample(arr.reshape(1, -1), threads=1)
        if arr.ndim == 0:
            return Sample(*(x[0, 0] for x in s))
        return Sample(*(x[0] for x in s))

    def snap(self, t) -> np.ndarray:
        arr = self._times(t)
        s = self._batch.snap(arr.reshape(1, -1), threads=1)
        return s[0, 0] if arr.ndim == 0 else s[0]

    def check(self, limits: Limits) -> tuple[Status, float]:
        """``(Status, witness_time)`` (witness NaN when FEASIBLE)."""
        status, witness = self._batch.check(limits, threads=1)
        return Status(int(status[0])), float(witness[0])

    def __eq__(self, other):
        if not isinstance(other, Primitive):
            return NotImplemented
        return repr(self) == repr(other)

    def __hash__(self):
        return hash(repr(self))

    def __repr__(self) -> str:
        b = self._batch
        fields = [f"{name}={_fmt3(getattr(b, name)[0])}"
                  for name in ("p0", "v0", "a0", "alpha", "beta", "gamma")]
        fields.append(f"duration={_fmt(b.duration[0])}")
        if tuple(b.gravity) != DEFAULT_GRAVITY:
            fields.append(f"gravity={_fmt3(b.gravity)}")
        return "aerialswing.primitives.Primitive(" + ", ".join(fields) + ")"


def _end(name: str, value):
    if value is None:
        return None
    return vec3_rows(name, value, free_nan=True)


_ALL_FREE = np.full((1, 3), np.nan)
_ALL_FREE.flags.writeable = False


def solve(p0, v0, a0, T, pf=None, vf=None, af=None, gravity=DEFAULT_GRAVITY, threads=None) -> Batch:
    """Minimum-jerk primitives from (p0, v0, a0) over T to the (partly) given end state.

    Vectors: (3,) or (N, 3); ``T``: scalar or (N,); they broadcast. ``pf``/``vf``/``af``:
    ``None`` leaves that end quantity free on every axis, a NaN entry frees it on that axis.
    Free ends satisfy the optimality conditions (free a: j(T) = 0; free v: beta + alpha T = 0;
    free p: alpha = 0). ``gravity`` is kept for the thrust and body-rate checks only.
    """
    rows = {"p0": vec3_rows("p0", p0), "v0": vec3_rows("v0", v0), "a0": vec3_rows("a0", a0)}
    ends = {"pf": _end("pf", pf), "vf": _end("vf", vf), "af": _end("af", af)}
    dur = durations("T", T)
    named = [(k, v.shape[0]) for k, v in rows.items()]
    named += [(k, v.shape[0]) for k, v in ends.items() if v is not None]
    named.append(("T", dur.shape[0]))
    n = broadcast_count(named)
    g = _gravity(gravity)
    nt = threads_arg(threads)
    alpha = np.empty((n, 3))
    beta = np.empty((n, 3))
    gamma = np.empty((n, 3))
    cost = np.empty(n)
    e = {k: (_ALL_FREE if v is None else v) for k, v in ends.items()}
    _core.solve(rows["p0"], rows["v0"], rows["a0"], e["pf"], e["vf"], e["af"], dur,
                alpha, beta, gamma, cost, nt)
    for a in (alpha, beta, gamma, cost):
        a.flags.writeable = False
    return Batch._new(_own(rows["p0"]), _own(rows["v0"]), _own(rows["a0"]), alpha, beta, gamma,
                      _own(dur), n, cost, g)

