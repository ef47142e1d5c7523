"""The racket-joint swing: backswing, swing through the hit angle at speed, follow through, stop.

Why this shape (paper §2.2, Fig. 2 (2)–(6)): the racket joint backswings in advance, waits, then
accelerates so that it passes the hit angle *exactly* at the hit time with its largest speed toward
the ball, and decelerates symmetrically afterwards. The base trajectory fixes the hit time; the
racket only has to fit inside it.

Segments (all closed form, position polynomials in local time):

1. hold the start angle ``q0`` (only when ``q0`` already equals the backswing angle);
2. backswing ``q0 → q_back``, rest to rest, the minimum-jerk quintic
   ``q = q0 + Δ(10s³ − 15s⁴ + 6s⁵)``; its peak speed is ``15/8·|Δ|/τ``, its peak
   acceleration ``10/√3·|Δ|/τ²`` and its peak jerk ``60|Δ|/τ³``, so the shortest admissible
   duration is known in closed form;
3. hold ``q_back`` until the swing starts;
4. swing ``q_back → q_hit``: jerk-limited, from rest to the hit speed ω with zero acceleration at
   the hit, so the speed peaks exactly there: acceleration ramps up at jerk J to a_p, holds a_p,
   ramps down at −J to 0 (three cubic/quadratic pieces). a_p = min(a_max, √(ωJ)) (a triangle when
   the speed is too small to reach a_max); ramp time τ_j = a_p/J, plateau τ_c = ω/a_p − τ_j,
   swing time τ_s = 2τ_j + τ_c, and, the acceleration profile being symmetric, swept angle ωτ_s/2;
5. follow-through: the mirror image back to rest;
6. hold ``q_end``.

Why jerk-limited rather than a smoothstep velocity ω(3s² − 2s³): for the same peak acceleration
the plateau sweeps less angle per speed (ω²/(2a) + ωa/(2J) against 0.75ω²/a), and the racket's
room is what limits its speed, so the same room gives up to √1.5 ≈ 1.22 × the hit speed. The jerk
limit keeps the acceleration — hence the reaction torque the rotors must cancel to hold yaw —
continuous: it ramps over τ_j (the planner uses five rotor time constants, ≥ 50 ms, so the rotors
can follow it).

The hit speed is maximised within the angle limits (``q_back`` and ``q_end`` must be inside),
the velocity limit (reached only at the hit), the acceleration limit (the smaller of the servo's,
torque/inertia, and what the rotors' yaw torque can cancel: see ``planning.selection``) and the
time available before the hit. The time constraint is not monotone in ω (a larger swing may start
closer to ``q0``), so the speed is chosen on a fine grid and then refined by bisection next to the
best grid point: the answer is the largest admissible speed to within ``1e-6`` relative.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..primitives._validate import integer, real_number, show

# peak |velocity| and |acceleration| of the unit rest-to-rest quintic 10s³ − 15s⁴ + 6s⁵, s ∈ [0, 1]
QUINTIC_PEAK_VELOCITY = 15.0 / 8.0
QUINTIC_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
QUINTIC_PEAK_JERK = 60.0  # at both ends
DEFAULT_RAMP_TIME = 0.05  # s: jerk = acceleration / ramp time when JointLimits.jerk is None


@dataclass(frozen=True)
class JointLimits:
    """Limits of one joint (rad, rad/s, rad/s², rad/s³). ``angle`` is (lower, upper); ``jerk``
    None means acceleration / ``DEFAULT_RAMP_TIME``."""

    angle: tuple[float, float]
    velocity: float
    acceleration: float
    jerk: float | None = None

    def __post_init__(self) -> None:
        try:
            lo, hi = (_real("angle", x) for x in self.angle)
        except (TypeError, ValueError):
            lo = hi = math.nan
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"angle: need finite lower < upper, got {show(self.angle)}")
        for name in ("velocity", "acceleration"):
            value = _real(name, getattr(self, name))
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be finite and > 0, got {value!r}")
        object.__setattr__(self, "angle", (lo, hi))
        object.__setattr__(self, "velocity", float(self.velocity))
        object.__setattr__(self, "acceleration", float(self.acceleration))
        jerk = self.acceleration / DEFAULT_RAMP_TIME if self.jerk is None else _real("jerk", self.jerk)
        if not (math.isfinite(jerk) and jerk > 0):
            raise ValueError(f"jerk: must be finite and > 0, got {self.jerk!r}")
        object.__setattr__(self, "jerk", jerk)


def _real(name: str, value) -> float:
    """A real number as a float (NaN and inf pass: the callers say why they are refused);
    strings, booleans, None: ValueError naming ``name``."""
    return value if type(value) is float else real_number(name, value, finite=False)


@dataclass
class Segment:
    """One polynomial piece: q(t) = Σ coefficients[k]·(t − start)^k for t in [start, end]."""

    start: float
    end: float
    coefficients: list[float]
    name: str

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = np.asarray(t, dtype=float) - self.start
        c = self.coefficients
        q = np.zeros_like(tau)
        qd = np.zeros_like(tau)
        qdd = np.zeros_like(tau)
        for k in range(len(c) - 1, -1, -1):  # Horner for q, q̇, q̈ together
            qdd = qdd * tau + 2.0 * qd
            qd = qd * tau + q
            q = q * tau + c[k]
        return q, qd, qdd


@dataclass
class JointTrajectory:
    """Piecewise-polynomial trajectory of one joint; holds its end value after the last segment."""

    segments: list[Segment] = field(default_factory=list)

    def evaluate(self, t, count: int = 3) -> tuple:
        """Angle, velocity and acceleration at times ``t`` (any shape); only the first ``count``
        of them (the angle first).

        One vectorised pass over all samples: each sample takes its segment and its time τ
        clipped to the segment (hold before the first and after the last: zero rates there),
        then q, q̇, q̈ = Σ_k c_k·τ^k with the power-basis coefficients of the segment's angle and
        of its two derivatives. Laid out as (degree + 1, 3, samples), gathered in one ``take``:
        a few large numpy operations instead of a Horner loop over small ones (the planner's
        whole-body check evaluates the racket at every grid point). Agrees with
        ``evaluate_scalar`` (Horner) to rounding."""
        t = np.asarray(t, dtype=float)
        shape = t.shape
        t = t.reshape(-1)
        starts, ends, table = self._tables()
        index = np.searchsorted(starts, t, side="right")
        index -= 1
        np.maximum(index, 0, out=index)
        lo, hi = starts.take(index), ends.take(index)
        tau = np.minimum(np.maximum(t, lo), hi)
        tau -= lo
        width = table.shape[0] // 3
        rows = 3 if count > 1 else 1
        if rows == 3:
            coefficients = table.take(index, axis=1).reshape(width, 3, -1)
        else:   # the angle's rows alone
            coefficients = self._angle_table().take(index, axis=1).reshape(width, 1, -1)
        power = tau                     # c_k·τ^k, row block by row block
        for k in range(1, width):
            coefficients[k] *= power
            if k + 1 < width:
                power = power * tau
        out = coefficients.sum(axis=0)
        if rows == 1:
            return (out[0].reshape(shape),)
        beyond = (t > hi) | (t < lo)
        if beyond.any():
            out[1:, beyond] = 0.0
        return tuple(out[d].reshape(shape) for d in range(min(count, 3)))

    def _angle_table(self):
        """The angle's rows of ``_tables``' coefficient table (cached with it)."""
        table = self._tables()[2]
        cache = self.__dict__.get("_angle_cache")
        if cache is None or cache[0] is not table:
            cache = self.__dict__["_angle_cache"] = (table, np.ascontiguousarray(table[0::3]))
        return cache[1]

    def _tables(self):
        """Segment starts, ends and the power-basis coefficient table (cached; the segments are
        treated as immutable once the trajectory is evaluated): row 3k + d holds, per segment,
        the τ^k coefficient of the d-th derivative of the angle (zero-padded)."""
        # by identity (like ``Polynomial``'s caches): the segments are plain data, not changed
        # in place once evaluated
        key = (id(self.segments), len(self.segments), *map(id, self.segments))
        cache = self.__dict__.get("_table_cache")
        if cache is None or cache[0] != key:
            width = max(len(s.coefficients) for s in self.segments)
            table = np.zeros((width, 3, len(self.segments)))
            for i, segment in enumerate(self.segments):
                for k, c in enumerate(segment.coefficients):
                    table[k, 0, i] = c
                    if k >= 1:
                        table[k - 1, 1, i] = k * c
                    if k >= 2:
                        table[k - 2, 2, i] = k * (k - 1) * c
            cache = (key, np.array([s.start for s in self.segments]),
                     np.array([s.end for s in self.segments]), table.reshape(3 * width, -1))
            self.__dict__["_table_cache"] = cache
        return cache[1], cache[2], cache[3]

    def segment_table(self):
        """Segment starts (S,), ends (S,) and angle coefficients (S, W) (zero-padded, row i:
        c_k of segment i), float64 and C-contiguous: the layout of the C++ joint kernels
        (``aerialswing/verify.hpp``). Cached by identity, like ``_tables``."""
        key = (id(self.segments), len(self.segments), *map(id, self.segments))
        cache = self.__dict__.get("_segment_cache")
        if cache is None or cache[0] != key:
            segments = self.segments
            width = max(len(s.coefficients) for s in segments)
            rows = [list(s.coefficients) + [0.0] * (width - len(s.coefficients)) for s in segments]
            cache = (key, np.array([s.start for s in segments], dtype=float),
                     np.array([s.end for s in segments], dtype=float), np.array(rows, dtype=float))
            self.__dict__["_segment_cache"] = cache
        return cache[1], cache[2], cache[3]

    def evaluate_scalar(self, t: float) -> tuple[float, float, float]:
        """``evaluate`` at one time, in Python floats."""
        t = float(t)
        segments = self.segments
        index = 0
        for i in range(len(segments) - 1, -1, -1):
            if segments[i].start <= t:
                index = i
                break
        segment = segments[index]
        if t > segment.end or t < segment.start:   # hold before the first / after the last
            tau, moving = min(max(t, segment.start), segment.end) - segment.start, False
        else:
            tau, moving = t - segment.start, True
        q = qd = qdd = 0.0
        for c in reversed(segment.coefficients):
            qdd = qdd * tau + 2.0 * qd
            qd = qd * tau + q
            q = q * tau + c
        return (q, qd, qdd) if moving else (q, 0.0, 0.0)

    @property
    def end_time(self) -> float:
        return self.segments[-1].end

    def to_dict(self) -> dict:
        return {"segments": [{"start": s.start, "end": s.end, "coefficients": list(s.coefficients),
                              "name": s.name} for s in self.segments]}

    @classmethod
    def from_dict(cls, data: dict) -> "JointTrajectory":
        return cls([Segment(float(s["start"]), float(s["end"]), [float(c) for c in s["coefficients"]],
                            str(s["name"])) for s in data["segments"]])

    @classmethod
    def hold(cls, angle: float, end: float = 0.0) -> "JointTrajectory":
        return cls([Segment(0.0, float(end), [float(angle)], "hold")])


@dataclass
class SwingProfile:
    """The planned racket swing and the numbers it was designed from."""

    trajectory: JointTrajectory
    hit_time: float
    hit_angle: float
    hit_velocity: float        # signed rad/s; its sign is the swing direction
    backswing_angle: float
    end_angle: float
    backswing_duration: float
    swing_duration: float
    follow_through_duration: float
    feasible: bool
    reason: str                # "ok", "racket_timing" (cannot reach the hit angle in time),
                               # "racket_angle" (start or hit angle outside the limits)
    # after the follow-through the racket may return to rest at ``rest_angle`` (its start angle:
    # the body, which turned against the racket, turns back with it — planning/yaw.py) over
    # ``return_duration``; without a return, ``rest_angle`` is ``end_angle`` and the duration 0
    rest_angle: float = math.nan
    return_duration: float = 0.0

    def __post_init__(self) -> None:
        if math.isnan(self.rest_angle):
            self.rest_angle = self.end_angle

    @property
    def settle_duration(self) -> float:
        """From the hit until the racket is at rest for good (follow-through and return)."""
        return self.follow_through_duration + self.return_duration


def backswing_duration(delta, limits: JointLimits):
    """Shortest rest-to-rest quintic duration for an angle change ``delta`` (array-friendly)."""
    d = np.abs(np.asarray(delta, dtype=float))
    return np.maximum(np.maximum(QUINTIC_PEAK_VELOCITY * d / limits.velocity,
                                 np.sqrt(QUINTIC_PEAK_ACCELERATION * d / limits.acceleration)),
                      np.cbrt(QUINTIC_PEAK_JERK * d / limits.jerk))


def ramp_times(speed, limits: JointLimits):
    """Peak acceleration a_p, ramp time τ_j, plateau τ_c and swing time τ_s of the jerk-limited
    rest → ω ramp, for unsigned speeds (array-friendly; zero speed gives zeros)."""
    speed = np.asarray(speed, dtype=float)
    peak = np.minimum(limits.acceleration, np.sqrt(speed * limits.jerk))
    ramp = peak / limits.jerk
    with np.errstate(divide="ignore", invalid="ignore"):
        plateau = np.where(peak > 0, np.maximum(speed / np.where(peak > 0, peak, 1.0) - ramp, 0.0), 0.0)
    return peak, ramp, plateau, 2.0 * ramp + plateau


def _ramp_times_scalar(speed: float, limits: JointLimits):
    """``ramp_times`` for one Python float, in scalar code (the same operations, hence the same
    values: ``build_swing`` runs for every verified candidate)."""
    peak = min(limits.acceleration, math.sqrt(speed * limits.jerk))
    ramp = peak / limits.jerk
    plateau = max(speed / peak - ramp, 0.0) if peak > 0 else 0.0
    return peak, ramp, plateau, 2.0 * ramp + plateau


def _backswing_duration_scalar(delta: float, limits: JointLimits) -> float:
    """``backswing_duration`` for one Python float (the same operations; numpy's cbrt, which
    differs from ``math.cbrt`` in the last bit for some arguments)."""
    d = abs(delta)
    return max(QUINTIC_PEAK_VELOCITY * d / limits.velocity,
               math.sqrt(QUINTIC_PEAK_ACCELERATION * d / limits.acceleration),
               float(np.cbrt(QUINTIC_PEAK_JERK * d / limits.jerk)))


def _layout(speed, q0, hit_angle, direction, limits: JointLimits):
    """For unsigned hit speeds (array): backswing angle, swept angle, swing time, time needed."""
    _, _, _, swing_time = ramp_times(speed, limits)
    swept = 0.5 * speed * swing_time
    back = hit_angle - direction * swept
    needed = backswing_duration(back - q0, limits) + swing_time
    return back, swept, swing_time, needed


_PEAKS = (QUINTIC_PEAK_VELOCITY, QUINTIC_PEAK_ACCELERATION, QUINTIC_PEAK_JERK)


def _scalar_layout(speed, q0, hit_angle, direction, limits: JointLimits):
    """Scalar twin of ``_layout`` (the C++ kernel ``swing_layout`` of ``aerialswing/verify.hpp``,
    whose bisection ``_fitting_speed`` runs): (swept angle, time needed)."""
    return _core.swing_layout(speed, q0, hit_angle, direction, limits.velocity,
                              limits.acceleration, limits.jerk, _PEAKS)


def _fitting_speed(low: float, high: float, iterations: int, q0, hit_angle, direction,
                   limits: JointLimits, hit_time: float) -> float:
    """``_bisect_speed`` of "the swing at this speed fits in ``hit_time``", in the C++ core
    (``swing_speed_fitting``: the bisection and ``_scalar_layout`` at each step)."""
    return _core.swing_speed_fitting(low, high, iterations, q0, hit_angle, direction,
                                     limits.velocity, limits.acceleration, limits.jerk, _PEAKS,
                                     hit_time)


def plan_swing_joint(q0: float, hit_angle: float, hit_time: float, direction: float,
                     limits: JointLimits, grid: int = 256, return_to_start: bool = False,
                     cache: dict | None = None) -> SwingProfile:
    """Plan the racket joint so that q(hit_time) = hit_angle with the largest speed toward the ball.

    ``direction`` (+1 or −1) is the sign of the joint velocity that moves the sweet spot along the
    desired ball direction. The racket starts at rest at ``q0`` at t = 0. With
    ``return_to_start`` it goes back to ``q0`` after the follow-through (``build_swing``). Never
    raises for a valid but impossible request: ``feasible`` is False and ``reason`` says why.
    ``cache``: a dict in which the caller keeps the speed grids of its swing setups (a planner's
    ``SetupStore``; they do not depend on the hit time).
    """
    q0, hit_angle, hit_time = _real("q0", q0), _real("hit_angle", hit_angle), _real("hit_time", hit_time)
    if not isinstance(limits, JointLimits):
        raise ValueError(f"limits: must be a JointLimits, got {show(limits)}")
    grid = integer("grid", grid, minimum=1)
    if (isinstance(direction, (bool, np.bool_)) or np.ndim(direction) != 0
            or direction not in (1, -1, 1.0, -1.0)):
        raise ValueError(f"direction: must be +1 or -1, got {direction!r}")
    if not (math.isfinite(hit_time) and hit_time > 0):
        raise ValueError(f"hit_time: must be finite and > 0, got {hit_time!r}")
    if not (math.isfinite(q0) and math.isfinite(hit_angle)):
        raise ValueError(f"q0/hit_angle: must be finite, got {q0!r}, {hit_angle!r}")
    direction = float(direction)
    lo, hi = limits.angle
    if not (lo <= q0 <= hi and lo <= hit_angle <= hi):
        return _infeasible(q0, hit_angle, hit_time, "racket_angle")
    if _room(hit_angle, direction, limits) <= 0.0:
        return _infeasible(q0, hit_angle, hit_time, "racket_angle")
    # the swept angle grows with the speed: the largest speed the room allows (by bisection), and
    # the time each grid speed needs — neither depends on the hit time: cached per swing setup
    key = (q0, hit_angle, direction, limits, grid)
    cached = None if cache is None else cache.get(key)
    if cached is None:
        speed_max = room_limited_speed(q0, hit_angle, direction, limits)
        speeds = np.linspace(0.0, speed_max, grid + 1)
        *_, needed = _layout(speeds, q0, hit_angle, direction, limits)
        # the last grid speed that fits in T, max{k: needed[k] <= T}, for any T by one bisection:
        # the needed times sorted, with the running maximum of their indices
        order = np.argsort(needed, kind="stable")
        cached = (speeds.tolist(), needed[order].tolist(),
                  np.maximum.accumulate(order).tolist(), float(needed[0]))
        if cache is not None:
            if len(cache) > 64:
                cache.clear()
            cache[key] = cached
    speeds, sorted_needed, last_index, needed_zero = cached
    fitting = bisect.bisect_right(sorted_needed, hit_time)   # how many grid speeds fit
    best = last_index[fitting - 1] if fitting else -1
    if best < 1:
        # even the first grid speed is too slow to set up; needed(ω) is continuous, so if a
        # vanishing swing fits (needed(0) < hit_time) a small one does: bisect below it
        if not needed_zero < hit_time:
            return _infeasible(q0, hit_angle, hit_time, "racket_timing")
        low = _fitting_speed(0.0, speeds[1], 60, q0, hit_angle, direction, limits, hit_time)
        if low <= 0.0:
            return _infeasible(q0, hit_angle, hit_time, "racket_timing")
        return build_swing(q0, hit_angle, hit_time, direction * low, limits, return_to_start)
    speed = speeds[best]
    if best < grid:  # the next grid point fails: bisect between them
        speed = _fitting_speed(speed, speeds[best + 1], 40, q0, hit_angle, direction, limits,
                               hit_time)
    return build_swing(q0, hit_angle, hit_time, direction * speed, limits, return_to_start)



#: the return to the start angle takes this many times the shortest rest-to-rest quintic (and at
#: least RETURN_MIN_DURATION): unhurried, it is no part of the stroke
RETURN_SLOWDOWN = 2.0
RETURN_MIN_DURATION = 0.3   # s


def build_swing(q0: float, hit_angle: float, hit_time: float, hit_velocity: float,
                limits: JointLimits, return_to_start: bool = False) -> SwingProfile:
    """The profile for a given signed hit velocity (which must fit: see ``plan_swing_joint``);
    with ``return_to_start``, a rest-to-rest quintic back to ``q0`` after the follow-through."""
    speed = abs(hit_velocity)
    direction = 1.0 if hit_velocity >= 0 else -1.0
    # ``_layout`` of this one speed, in scalar code
    peak, ramp, plateau, swing_time = _ramp_times_scalar(speed, limits)
    swept = 0.5 * speed * swing_time
    back = hit_angle - direction * swept
    back_time = _backswing_duration_scalar(back - q0, limits)
    segments: list[Segment] = []
    delta = back - q0
    if back_time > 0.0:
        segments.append(Segment(0.0, back_time,
                                [q0, 0.0, 0.0, 10.0 * delta / back_time**3,
                                 -15.0 * delta / back_time**4, 6.0 * delta / back_time**5],
                                "backswing"))
    swing_start = hit_time - swing_time
    segments.append(Segment(back_time, swing_start, [back], "hold_backswing"))
    if swing_time > 0.0:
        jerk = direction * limits.jerk
        acc = direction * peak
        segments += _ramp(swing_start, back, 0.0, acc, jerk, ramp, plateau, "swing")
        segments += _ramp(hit_time, hit_angle, hit_velocity, -acc, -jerk, ramp, plateau,
                          "follow_through")
    end_angle = hit_angle + direction * swept
    end_time = hit_time + swing_time
    rest, back_home = end_angle, 0.0
    if return_to_start and q0 != end_angle:
        delta = q0 - end_angle
        back_home = max(RETURN_MIN_DURATION,
                        RETURN_SLOWDOWN * _backswing_duration_scalar(delta, limits))
        segments.append(Segment(end_time, end_time + back_home,
                                [end_angle, 0.0, 0.0, 10.0 * delta / back_home**3,
                                 -15.0 * delta / back_home**4, 6.0 * delta / back_home**5],
                                "return"))
        rest, end_time = q0, end_time + back_home
    segments.append(Segment(end_time, end_time, [rest], "hold_end"))
    return SwingProfile(JointTrajectory(segments), hit_time, hit_angle, hit_velocity, back,
                        end_angle, back_time, swing_time, swing_time, True, "ok", rest, back_home)


def _ramp(start, q, v, acc, jerk, ramp, plateau, name) -> list[Segment]:
    """Jerk +``jerk`` for ``ramp``, constant ``acc`` for ``plateau``, jerk −``jerk`` for ``ramp``,
    from angle q and velocity v at rest acceleration: three polynomial pieces."""
    pieces = []
    t = start
    pieces.append(Segment(t, t + ramp, [q, v, 0.0, jerk / 6.0], name))
    q, v = q + v * ramp + jerk * ramp**3 / 6.0, v + jerk * ramp**2 / 2.0
    t += ramp
    pieces.append(Segment(t, t + plateau, [q, v, acc / 2.0], name + "_plateau"))
    q, v = q + v * plateau + acc * plateau**2 / 2.0, v + acc * plateau
    t += plateau
    pieces.append(Segment(t, t + ramp, [q, v, acc / 2.0, -jerk / 6.0], name + "_ramp_down"))
    return pieces


def _infeasible(q0, hit_angle, hit_time, reason) -> SwingProfile:
    return SwingProfile(JointTrajectory.hold(q0, hit_time), hit_time, hit_angle, 0.0, q0, q0,
                        0.0, 0.0, 0.0, False, reason)


def room_limited_speed(q0: float, hit_angle: float, direction: float, limits: JointLimits) -> float:
    """The largest unsigned hit speed whose swept angle fits the room on both sides of the hit
    angle (and the velocity limit): the bisection ``plan_swing_joint`` starts from."""
    room = _room(hit_angle, direction, limits)
    if room <= 0.0:
        return 0.0
    high = limits.velocity
    if _scalar_layout(high, q0, hit_angle, direction, limits)[0] > room:
        high = _bisect_speed(0.0, high, 60, lambda w: _scalar_layout(
            w, q0, hit_angle, direction, limits)[0] <= room)
    return high


def _room(hit_angle: float, direction: float, limits: JointLimits) -> float:
    """Angle room about the hit angle: the smaller of the backswing and follow-through sides
    (it bounds the swept angle on each side)."""
    lo, hi = limits.angle
    room_back = (hit_angle - lo) if direction > 0 else (hi - hit_angle)
    room_follow = (hi - hit_angle) if direction > 0 else (hit_angle - lo)
    return min(room_back, room_follow)


def _bisect_speed(low: float, high: float, iterations: int, fits) -> float:
    """Largest speed in [low, high] with ``fits(speed)`` (monotone: fits below, fails above), by
    ``iterations`` halvings; returns the last speed known to fit."""
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        if fits(mid):
            low = mid
        else:
            high = mid
    return low


class HitSpeedTable:
    """Lower bound of the racket's largest hit speed as a function of the hit time, vectorised.

    The planner needs the racket's hit speed for *every* candidate (its timing differs) to predict
    the sweet-spot speed, and ``plan_swing_joint`` is a scalar search. Two facts make a table exact
    up to its speed grid: a swing that fits in T also fits in any T' > T (hold longer at the
    backswing), so the best speed ω*(T) is non-decreasing in T; and for the speeds ω_k of a grid on
    [0, ω_room] the time a swing needs, ``needed(ω_k)``, is closed form (``_layout``). With the
    suffix minimum s_k = min_{j ≥ k} needed(ω_j) (non-decreasing in k), the largest grid speed that
    fits in T is ω_k for the largest k with s_k ≤ T: one ``searchsorted`` per candidate. The result
    is a lower bound of ``plan_swing_joint``'s speed within ω_room/grid (tests compare the two).
    """

    def __init__(self, q0: float, hit_angle: float, direction: float, limits: JointLimits,
                 grid: int = 256):
        self.speed_max = room_limited_speed(float(q0), float(hit_angle), float(direction), limits)
        self.speeds = np.linspace(0.0, self.speed_max, grid + 1)
        *_, needed = _layout(self.speeds, float(q0), float(hit_angle), float(direction), limits)
        # a vanishing swing (ω = 0) still has to get from q0 to the hit angle: needed(0) is finite
        self.needed = np.ascontiguousarray(np.minimum.accumulate(needed[::-1])[::-1])

    def __call__(self, hit_time) -> np.ndarray:
        """Unsigned racket speed at the hit for hit times ``hit_time`` (array); 0 where even the
        slowest swing does not fit (``plan_swing_joint`` then reports ``racket_timing``)."""
        times = np.asarray(hit_time, dtype=float)
        out = np.empty(times.size)
        # the lookup is the C++ kernel the hit-speed prediction uses (candidates.hpp)
        _core.racket_speed(self.needed, self.speeds, np.ascontiguousarray(times.reshape(-1)), out,
                           threads=1)
        return out.reshape(times.shape)
