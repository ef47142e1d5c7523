"""``Limits``: the checks a primitive must pass (validated plain data, runnable repr)."""

from __future__ import annotations

import math

import numpy as np

from ._validate import as_float_array, real_number, show

__all__ = ["Limits"]


def _fmt(x: float) -> str:
    if math.isnan(x):
        return "float('nan')"
    if math.isinf(x):
        return "float('inf')" if x > 0 else "-float('inf')"
    return repr(float(x))


def _fmt3(v) -> str:
    return "(" + ", ".join(_fmt(x) for x in v) + ")"


def _vec3(name: str, value, *, allow_inf: bool = False) -> tuple[float, float, float]:
    arr = as_float_array(name, value)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ValueError(f"{name} must be a scalar or have shape (3,), got shape {arr.shape}")
    bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
    if bad.any():
        what = "not NaN" if allow_inf else "finite"
        raise ValueError(f"{name} must be {what}, got {tuple(arr.tolist())!r}")
    return tuple(float(x) for x in arr)


def _pair(name: str, value, form: str = "(lo, hi)"):
    try:
        lo, hi = value
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a pair {form}, got {show(value)}") from exc
    return lo, hi


def _items(value):
    """A list argument's entries (None: none); not ``value or ()``, which an array refuses
    with numpy's "truth value ... is ambiguous", naming no argument."""
    return () if value is None else value


def _box_sides(name: str, value, *, allow_inf: bool):
    lo, hi = _pair(name, value)
    lo3 = _vec3(f"{name} lo", lo, allow_inf=allow_inf)
    hi3 = _vec3(f"{name} hi", hi, allow_inf=allow_inf)
    for k in range(3):
        if lo3[k] > hi3[k]:
            raise ValueError(f"{name}: lo > hi on axis {k} ({lo3[k]!r} > {hi3[k]!r})")
        if lo3[k] == math.inf or hi3[k] == -math.inf:
            raise ValueError(f"{name}: an empty range on axis {k} ({lo3[k]!r}, {hi3[k]!r})")
    return lo3, hi3


def _plain_sphere(sphere):
    """``sphere`` as validated ((x, y, z), r) when it already is plain floats — finite, r >= 0
    (the planner's own spheres) — else None (the constructor then checks it and names what is
    wrong)."""
    if type(sphere) is not tuple or len(sphere) != 2:
        return None
    center, radius = sphere
    if type(center) is not tuple or len(center) != 3:
        return None
    values = (*center, radius)
    if not all(isinstance(x, float) and math.isfinite(x) for x in values) or radius < 0.0:
        return None
    return (float(center[0]), float(center[1]), float(center[2])), float(radius)


class Limits:
    """Limits checked by ``Batch.check``; ``None`` (or an empty list) leaves a check off.

    Parameters
    ----------
    thrust : (f_min, f_max), mass-normalised thrust |a - g| in m/s^2, 0 <= f_min < f_max.
    body_rate : w_max in rad/s (roll/pitch rate |n x j| / f), >= 0.
    velocity, acceleration : (lo, hi), each a scalar or (3,) per axis (lo <= hi; -inf/inf allowed
        for an unbounded side).
    halfspaces : [(normal (3,), offset)], the trajectory must satisfy normal . p > offset
        strictly (the floor z > 0 is ((0, 0, 1), 0.0)); normal must be non-zero.
    spheres : [(center (3,), radius)], |p - center| >= radius, radius >= 0.
    boxes : [(lo (3,), hi (3,))], the trajectory must not enter the open box lo < p < hi.
    """

    __slots__ = (
        "_thrust", "_body_rate", "_velocity", "_acceleration",
        "_halfspaces", "_spheres", "_boxes", "_packed",
    )

    def __init__(self, thrust=None, body_rate=None, velocity=None, acceleration=None,
                 halfspaces=(), spheres=(), boxes=()):
        if thrust is not None:
            f_min, f_max = _pair("thrust", thrust)
            f_min = real_number("thrust f_min", f_min)
            f_max = real_number("thrust f_max", f_max)
            if f_min < 0:
                raise ValueError(f"thrust: f_min must be >= 0, got {f_min!r}")
            if f_min >= f_max:
                raise ValueError(f"thrust: f_min must be < f_max, got ({f_min!r}, {f_max!r})")
            thrust = (f_min, f_max)
        if body_rate is not None:
            body_rate = real_number("body_rate", body_rate)
            if body_rate < 0:
                raise ValueError(f"body_rate must be >= 0, got {body_rate!r}")
        if velocity is not None:
            velocity = _box_sides("velocity", velocity, allow_inf=True)
        if acceleration is not None:
            acceleration = _box_sides("acceleration", acceleration, allow_inf=True)
        hs = []
        for i, h in enumerate(_items(halfspaces)):
            normal, offset = _pair(f"halfspaces[{i}]", h, "(normal, offset)")
            normal = _vec3(f"halfspaces[{i}] normal", normal)
            if not any(normal):
                raise ValueError(f"halfspaces[{i}]: zero normal {normal!r}")
            hs.append((normal, real_number(f"halfspaces[{i}] offset", offset)))
        sp = []
        for i, s in enumerate(_items(spheres)):
            center, radius = _pair(f"spheres[{i}]", s, "(center, radius)")
            center = _vec3(f"spheres[{i}] center", center)
            radius = real_number(f"spheres[{i}] radius", radius)
            if radius < 0:
                raise ValueError(f"spheres[{i}]: negative radius {radius!r}")
            sp.append((center, radius))
        bx = []
        for i, b in enumerate(_items(boxes)):
            bx.append(_box_sides(f"boxes[{i}]", b, allow_inf=False))
        self._thrust = thrust
        self._body_rate = body_rate
        self._velocity = velocity
        self._acceleration = acceleration
        self._halfspaces = tuple(hs)
        self._spheres = tuple(sp)
        self._boxes = tuple(bx)
        self._packed = None

    def with_spheres(self, spheres) -> "Limits":
        """These limits with ``spheres`` in place of their own (validated as in the constructor;
        the other, already validated, values are shared): the planner's approach limits are its
        recovery's plus the ball's keep-out sphere, one per hit slot of a thrown ball, and the
        constructor's checks of the dozen unchanged entries cost ≈ 0.2 ms a time."""
        out = Limits.__new__(Limits)
        for name in Limits.__slots__:
            setattr(out, name, getattr(self, name))
        spheres = list(_items(spheres))
        plain = [_plain_sphere(s) for s in spheres]
        out._spheres = (tuple(plain) if None not in plain
                        else Limits(spheres=spheres)._spheres)
        if self._packed is not None:
            spheres = np.array([(*c, r) for c, r in out._spheres], dtype=np.float64).reshape(-1, 4)
            spheres.flags.writeable = False
            out._packed = dict(self._packed, spheres=spheres)
        return out

    # Read-only views of the validated values.
    thrust = property(lambda self: self._thrust, doc="(f_min, f_max) or None")
    body_rate = property(lambda self: self._body_rate, doc="w_max or None")
    velocity = property(lambda self: self._velocity, doc="(lo3, hi3) or None")
    acceleration = property(lambda self: self._acceleration, doc="(lo3, hi3) or None")
    halfspaces = property(lambda self: self._halfspaces, doc="((normal3, offset), ...)")
    spheres = property(lambda self: self._spheres, doc="((center3, radius), ...)")
    boxes = property(lambda self: self._boxes, doc="((lo3, hi3), ...)")

    def __eq__(self, other):
        if not isinstance(other, Limits):
            return NotImplemented
        return repr(self) == repr(other)

    def __hash__(self):
        return hash(repr(self))

    def __repr__(self) -> str:
        parts = []
        if self._thrust is not None:
            parts.append(f"thrust=({_fmt(self._thrust[0])}, {_fmt(self._thrust[1])})")
        if self._body_rate is not None:
            parts.append(f"body_rate={_fmt(self._body_rate)}")
        if self._velocity is not None:
            parts.append(f"velocity=({_fmt3(self._velocity[0])}, {_fmt3(self._velocity[1])})")
        if self._acceleration is not None:
            parts.append(
                f"acceleration=({_fmt3(self._acceleration[0])}, {_fmt3(self._acceleration[1])})")
        if self._halfspaces:
            parts.append("halfspaces=[" + ", ".join(
                f"({_fmt3(n)}, {_fmt(d)})" for n, d in self._halfspaces) + "]")
        if self._spheres:
            parts.append("spheres=[" + ", ".join(
                f"({_fmt3(c)}, {_fmt(r)})" for c, r in self._spheres) + "]")
        if self._boxes:
            parts.append("boxes=[" + ", ".join(
                f"({_fmt3(lo)}, {_fmt3(hi)})" for lo, hi in self._boxes) + "]")
        return "aerialswing.primitives.Limits(" + ", ".join(parts) + ")"

    def _pack(self) -> dict:
        """Arguments of ``_core.check`` (cached)."""
        if self._packed is None:
            empty23 = np.zeros((2, 3))
            self._packed = dict(
                use_thrust=self._thrust is not None,
                thrust_min=self._thrust[0] if self._thrust else 0.0,
                thrust_max=self._thrust[1] if self._thrust else 0.0,
                use_body_rate=self._body_rate is not None,
                body_rate_max=self._body_rate if self._body_rate is not None else 0.0,
                use_velocity=self._velocity is not None,
                velocity=np.array(self._velocity, dtype=np.float64) if self._velocity else empty23,
                use_acceleration=self._acceleration is not None,
                acceleration=(np.array(self._acceleration, dtype=np.float64)
                              if self._acceleration else empty23),
                halfspaces=np.array([(*n, d) for n, d in self._halfspaces],
                                    dtype=np.float64).reshape(-1, 4),
                spheres=np.array([(*c, r) for c, r in self._spheres],
                                 dtype=np.float64).reshape(-1, 4),
                boxes=np.array([(*lo, *hi) for lo, hi in self._boxes],
                               dtype=np.float64).reshape(-1, 6),
            )
            for value in self._packed.values():      # shared with ``with_spheres``' copies
                if isinstance(value, np.ndarray):
                    value.flags.writeable = False
        return self._packed
