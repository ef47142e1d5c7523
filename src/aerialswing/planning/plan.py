"""``SwingPlan``: the planner's output as plain data, and ``sample(t)`` for the controller.

Why plain data: the plan crosses process and language boundaries (JSON files, a ROS 2 node, the
simulator), so it holds only numbers and strings, round-trips through JSON exactly, and needs no
robot model to be sampled:

- the CoG trajectory is two minimum-jerk quintics (approach, recovery) kept by their coefficients,
  so position … snap are exact at any t;
- the racket joint is a piecewise polynomial (``swing_joint``), exact at any t;
- the yaw is ``yaw_plan`` (``planning/yaw.py``: the body turns against the racket), exact at any t;
- attitude and body rate follow exactly from acceleration/jerk, the yaw and its rate;
- the feed-forward rotor thrusts come from the robot model's whole-body inverse dynamics, evaluated
  on the same time grid the whole-body check certified, and are interpolated linearly in between
  (the grid step is ``feedforward_dt``; thrusts are smooth, so the error is O(dt²·f̈)).

An infeasible plan (``status != "ok"``) carries no motion: ``sample`` holds the start position at
hover. The controller must look at ``status`` before flying it.
"""

from __future__ import annotations

import bisect
import json
import math
from dataclasses import asdict, dataclass, field
from typing import NamedTuple

import numpy as np

from ..primitives._validate import as_float_array, real_number, show
from .problem import GRAVITY
from .swing_joint import JointTrajectory
from .yaw import YawPlan


def _flat_scalar(acc, jerk, yaw: float, gravity, yaw_rate: float = 0.0):
    """Scalar twin of ``flatness.attitude_from_acceleration`` and ``body_rate_from_jerk``:
    the attitude (3, 3) and body rate (3,) as arrays."""
    R, w = _flat_scalar_rows(acc, jerk, yaw, gravity, yaw_rate)
    return np.array(R), np.array(w)


def _flat_scalar_rows(acc, jerk, yaw: float, gravity, yaw_rate: float = 0.0):
    """``_flat_scalar`` as Python floats: the attitude's rows (three 3-tuples) and the body rate
    (a 3-tuple), for callers that go on in scalar code (no arrays built and read back).

    ZYX angles (roll φ, pitch θ, yaw ψ) from the thrust direction n in the yaw frame
    n' = Rz(ψ)ᵀn; with the yaw turning, ṅ' = Rz(ψ)ᵀṅ − ψ̇ ẑ × n', and the body rate is
    (φ̇ − ψ̇ sin θ, θ̇ cos φ + ψ̇ sin φ cos θ, −θ̇ sin φ + ψ̇ cos φ cos θ) (the C++ twin:
    ``predict_hit_speed`` in candidates.hpp)."""
    tx, ty, tz = acc[0] - gravity[0], acc[1] - gravity[1], acc[2] - gravity[2]
    f = math.sqrt(tx * tx + ty * ty + tz * tz)
    nx, ny, nz = tx / f, ty / f, tz / f
    c, s = math.cos(yaw), math.sin(yaw)
    lx, ly, lz = c * nx + s * ny, -s * nx + c * ny, nz
    roll = -math.asin(max(-1.0, min(1.0, ly)))
    pitch = math.atan2(lx, lz)
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    R = ((c * cp, c * sp * sr - s * cr, c * sp * cr + s * sr),
         (s * cp, s * sp * sr + c * cr, s * sp * cr - c * sr),
         (-sp, cp * sr, cp * cr))
    jn = jerk[0] * nx + jerk[1] * ny + jerk[2] * nz
    dx, dy, dz = (jerk[0] - jn * nx) / f, (jerk[1] - jn * ny) / f, (jerk[2] - jn * nz) / f
    ldx, ldy, ldz = c * dx + s * dy + yaw_rate * ly, -s * dx + c * dy - yaw_rate * lx, dz
    roll_rate = -ldy / cr
    pitch_rate = (lz * ldx - lx * ldz) / (lx * lx + lz * lz)
    if yaw_rate == 0.0:
        return R, (roll_rate, pitch_rate * cr, -pitch_rate * sr)
    return R, (roll_rate - yaw_rate * sp, pitch_rate * cr + yaw_rate * sr * cp,
               -pitch_rate * sr + yaw_rate * cr * cp)


def powers(tau, degree: int = 5) -> np.ndarray:
    """[1, τ, τ², …, τ^degree] for times τ (K,): (K, degree + 1), built row-wise (contiguous
    rows of τ^k, one multiply each: cheaper than ``np.power`` or ``np.cumprod`` for small K)."""
    tau = np.asarray(tau, dtype=float)
    out = np.empty((degree + 1, tau.shape[0]))
    out[0] = 1.0
    if degree >= 1:
        out[1] = tau
    for k in range(2, degree + 1):
        np.multiply(out[k - 1], tau, out=out[k])
    return out.T


# the power-basis coefficient of τ^k in derivative d (``Polynomial.power_table``) is
# c[_POWER_SOURCE[k, d]] / _POWER_DIVISOR[k, d] with c = (p0, v0, a0, γ, β, α, 0)
_POWER_SOURCE = np.array([[0, 1, 2, 3, 4],      # τ⁰: p0, v0, a0, γ, β
                          [1, 2, 3, 4, 5],      # τ¹: v0, a0, γ, β, α
                          [2, 3, 4, 5, 6],      # τ²: a0/2, γ/2, β/2, α/2, 0
                          [3, 4, 5, 6, 6],      # τ³: γ/6, β/6, α/6
                          [4, 5, 6, 6, 6],      # τ⁴: β/24, α/24
                          [5, 6, 6, 6, 6]])     # τ⁵: α/120
_POWER_DIVISOR = np.array([[1.0, 1.0, 1.0, 1.0, 1.0],
                           [1.0, 1.0, 1.0, 1.0, 1.0],
                           [2.0, 2.0, 2.0, 2.0, 1.0],
                           [6.0, 6.0, 6.0, 1.0, 1.0],
                           [24.0, 24.0, 1.0, 1.0, 1.0],
                           [120.0, 1.0, 1.0, 1.0, 1.0]])[:, :, None]


def _finite_or_none(value):
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


class PlanSample(NamedTuple):
    """Everything the controller needs at one time (see docs/CONTRACTS.md)."""

    cog_position: np.ndarray      # (3,)
    cog_velocity: np.ndarray
    cog_acceleration: np.ndarray
    cog_jerk: np.ndarray
    cog_snap: np.ndarray
    yaw: float
    q: np.ndarray                 # (n_joints,)
    q_dot: np.ndarray
    q_ddot: np.ndarray
    rotor_thrusts: np.ndarray     # (n_rotors,) feed-forward, N
    attitude: np.ndarray          # (3, 3) base link in the world
    body_rate: np.ndarray         # (3,) base-link frame, rad/s
    phase: str                    # "approach" | "recovery" | "hover"
    yaw_rate: float = 0.0         # rad/s, rad/s² (the body turning against the racket)
    yaw_acceleration: float = 0.0


@dataclass
class Polynomial:
    """One minimum-jerk primitive in the core's form: jerk(t) = γ + βt + αt²/2, t ∈ [0, duration].

    Plain data (lists, for JSON); treat as immutable (``evaluate`` caches numpy copies)."""

    p0: list
    v0: list
    a0: list
    alpha: list
    beta: list
    gamma: list
    duration: float
    cost: float = 0.0

    @classmethod
    def from_primitive(cls, batch, index: int) -> "Polynomial":
        return cls(p0=batch.p0[index].tolist(), v0=batch.v0[index].tolist(),
                   a0=batch.a0[index].tolist(), alpha=batch.alpha[index].tolist(),
                   beta=batch.beta[index].tolist(), gamma=batch.gamma[index].tolist(),
                   duration=float(batch.duration[index]), cost=float(batch.cost[index]))

    @classmethod
    def from_primitives(cls, batch, indices) -> list:
        """``from_primitive`` for several indices, reading each batch array once."""
        index = np.asarray(indices, dtype=np.int64)
        rows = [np.asarray(getattr(batch, name))[index].tolist()
                for name in ("p0", "v0", "a0", "alpha", "beta", "gamma")]
        duration = np.asarray(batch.duration)[index].tolist()
        cost = np.asarray(batch.cost)[index].tolist()
        return [cls(p0=rows[0][k], v0=rows[1][k], a0=rows[2][k], alpha=rows[3][k],
                    beta=rows[4][k], gamma=rows[5][k], duration=duration[k], cost=cost[k])
                for k in range(len(index))]

    @classmethod
    def hold(cls, position, duration: float = 0.0) -> "Polynomial":
        zero = [0.0, 0.0, 0.0]
        return cls(list(map(float, position)), zero, zero, zero, zero, zero, float(duration), 0.0)

    def evaluate_scalar(self, t: float):
        """``evaluate`` at one time, in Python floats: five 3-tuples."""
        t = min(max(float(t), 0.0), self.duration)
        out = ([], [], [], [], [])
        for k in range(3):
            p0, v0, a0 = self.p0[k], self.v0[k], self.a0[k]
            al, be, ga = self.alpha[k], self.beta[k], self.gamma[k]
            out[0].append(p0 + t * (v0 + t * (a0 / 2.0 + t * (ga / 6.0 + t * (be / 24.0 + t * al / 120.0)))))
            out[1].append(v0 + t * (a0 + t * (ga / 2.0 + t * (be / 6.0 + t * al / 24.0))))
            out[2].append(a0 + t * (ga + t * (be / 2.0 + t * al / 6.0)))
            out[3].append(ga + t * (be + t * al / 2.0))
            out[4].append(be + al * t)
        return tuple(tuple(x) for x in out)

    def _coefficients(self):
        """The coefficients as arrays and the constant quotients of the Horner forms (cached)."""
        key = (id(self.p0), id(self.v0), id(self.a0), id(self.alpha), id(self.beta), id(self.gamma))
        cache = self.__dict__.get("_arrays")
        if cache is None or cache[0] != key:  # lists are the data; arrays only a cache of them
            p0, v0, a0, al, be, ga = (np.asarray(x, dtype=float) for x in
                                      (self.p0, self.v0, self.a0, self.alpha, self.beta, self.gamma))
            cache = (key, (p0, v0, a0, al, be, ga, a0 / 2.0, ga / 6.0, be / 24.0, ga / 2.0,
                           be / 6.0, be / 2.0))
            self.__dict__["_arrays"] = cache
        return cache[1]

    def power_table(self) -> np.ndarray:
        """(6, 15) M with [1, τ, τ², …, τ⁵]·M = [position, velocity, acceleration, jerk, snap]
        (each 3 columns): the five polynomials in the power basis (cached, like ``evaluate``'s
        arrays). ``powers(τ) @ M`` evaluates all of them at K times in one matrix product; it
        agrees with the Horner forms of ``evaluate`` to rounding (≈ 1e-15 relative). (The
        planner's verification samples its pieces in the C++ core instead: ``core_row``.)"""
        key = self._table_key()
        cache = self.__dict__.get("_power_table")
        if cache is None or cache[0] != key:
            rows = np.array([[self.p0, self.v0, self.a0, self.gamma, self.beta, self.alpha,
                              (0.0, 0.0, 0.0)]], dtype=float)
            cache = (key, (rows[:, _POWER_SOURCE] / _POWER_DIVISOR).reshape(6, 15))
            self.__dict__["_power_table"] = cache
        return cache[1]

    def core_row(self) -> np.ndarray:
        """(18,) float64: p0, v0, a0, α, β, γ in a row, the layout the C++ verification kernels
        take (``_core.RacketBallTest``, ``_core.sample_pieces``); cached like ``power_table``."""
        key = self._table_key()
        cache = self.__dict__.get("_core_row")
        if cache is None or cache[0] != key:
            cache = (key, np.array([*self.p0, *self.v0, *self.a0, *self.alpha, *self.beta,
                                    *self.gamma], dtype=float))
            if cache[1].shape != (18,):
                raise ValueError(f"coefficients: expected 3 per vector, got {self!r}")
            self.__dict__["_core_row"] = cache
        return cache[1]

    def _table_key(self):
        """The identity of the coefficient lists (the data; the cached arrays derive from them)."""
        return (id(self.p0), id(self.v0), id(self.a0), id(self.alpha), id(self.beta), id(self.gamma))

    def acceleration(self, t):
        """``evaluate(t, 3)[2]`` alone (the same operations: the same values)."""
        t = np.asarray(t, dtype=float)
        t = np.minimum(np.maximum(t, 0.0), self.duration)[:, None]
        p0, v0, a0, al, be, ga, a0_2, ga_6, be_24, ga_2, be_6, be_2 = self._coefficients()
        x = t * al
        x /= 6.0
        x += be_2
        x *= t
        x += ga
        x *= t
        x += a0
        return x

    def evaluate(self, t, count: int = 5):
        """Position, velocity, acceleration, jerk, snap at local times t (K,) → each (K, 3); only
        the first ``count`` of them (position first).

        Times are clipped to [0, duration] (``SwingPlan.sample`` zeroes the derivatives in hover)."""
        t = np.asarray(t, dtype=float)
        t = np.minimum(np.maximum(t, 0.0), self.duration)[:, None]
        p0, v0, a0, al, be, ga, a0_2, ga_6, be_24, ga_2, be_6, be_2 = self._coefficients()
        # the same operations as p0 + t·(v0 + t·(a0/2 + t·(γ/6 + t·(β/24 + t·α/120)))) etc.,
        # in place (bit-identical: the same roundings in the same order)
        ta = t * al
        x = ta / 120.0
        x += be_24
        x *= t
        x += ga_6
        x *= t
        x += a0_2
        x *= t
        x += v0
        x *= t
        x += p0
        out = [x]
        if count > 1:
            x = ta / 24.0
            x += be_6
            x *= t
            x += ga_2
            x *= t
            x += a0
            x *= t
            x += v0
            out.append(x)
        if count > 2:
            x = ta / 6.0
            x += be_2
            x *= t
            x += ga
            x *= t
            x += a0
            out.append(x)
        if count > 3:
            x = ta / 2.0
            x += be
            x *= t
            x += ga
            out.append(x)
        if count > 4:
            out.append(be + ta)
        return tuple(out)


@dataclass
class SwingPlan:
    """A planned tennis swing. Times are seconds from the planning instant (t = 0 = start state)."""

    status: str                          # "ok" or the limit that blocked most candidates
    hit_time: float
    duration: float                      # end of the recovery; hover afterwards
    yaw: float                           # at the start (the hover yaw the plan starts from)
    joint_angles: list                   # start joint angles (racket last); all but the racket stay
    racket_joint: int                    # index of the racket joint in q
    approach: Polynomial
    recovery: Polynomial
    racket: JointTrajectory
    sweet_spot_at_hit: tuple             # (position, velocity, normal), world frame, from the model
    ball_position: list
    hit_direction: list
    rejections: dict                     # status name → number of candidates it rejected
    candidates: int
    feasible_candidates: int             # passed the certified batch checks
    selected: int                        # index of the selected candidate (-1 if none)
    cost: float                          # ∫‖jerk‖² of the approach
    planning_time: float                 # s, wall clock of plan_swing
    seed: int
    feedforward_time: list               # (K,) s
    feedforward_rotor_thrusts: list      # (K, n_rotors) N
    hover_rotor_thrusts: list = field(default_factory=list)  # (n_rotors,) after the end
    gravity: list = field(default_factory=lambda: list(GRAVITY))
    message: str = ""                    # human-readable detail (why infeasible, what was relaxed)
    hit_speed: float = math.nan          # sweet-spot speed along hit_direction at the hit (m/s),
                                         # from the model (NaN when infeasible)
    hit_speed_target: float = 0.0        # what the selection asked for (m/s; 0: cheapest only)
    details: dict = field(default_factory=dict)   # diagnostics: swing numbers, clearances, …
    robot_mass: float = math.nan         # kg, of the model planned for (NaN: not recorded)
    joint_names: list = field(default_factory=list)  # the model's joints, in q's order
    thrust_max: list = field(default_factory=list)   # N per rotor the plan was certified for
                                                     # (the battery's; empty: not recorded)
    # the yaw through the plan (planning/yaw.py: the body turns against the racket); None: held
    # at ``yaw``. ``hit_yaw`` and ``final_yaw``: at the hit and in the final hover
    yaw_plan: YawPlan | None = None
    hit_yaw: float = math.nan
    final_yaw: float = math.nan

    @property
    def feasible(self) -> bool:
        return self.status == "ok"

    # ---- sampling -------------------------------------------------------------------------
    def sample(self, t: float) -> PlanSample:
        """The reference at time ``t`` (s from the start). Beyond the end: the final hover.

        Scalar code throughout (the controller calls this every control step): the same
        formulas as the vectorised ``Polynomial.evaluate``, ``JointTrajectory.evaluate`` and
        ``flatness`` (the tests compare them with the robot model's inverse dynamics)."""
        # a float (numpy's float64 is one) as is; anything else by the package's rules (no
        # strings, booleans, None or arrays read as a time)
        t = float(t) if isinstance(t, float) else real_number("t", t, finite=False)
        if not math.isfinite(t):
            raise ValueError(f"t: must be finite, got {t!r}")
        cache = self._sample_cache()
        feasible = self.status == "ok"
        if feasible and t < self.hit_time:
            phase, poly, local = "approach", self.approach, t
        elif feasible and t < self.duration:
            phase, poly, local = "recovery", self.recovery, t - self.hit_time
        else:
            phase = "hover"
            poly = self.recovery if feasible else self.approach
            local = poly.duration if feasible else 0.0
        pos, vel, acc, jerk, snap = poly.evaluate_scalar(local)
        if phase == "hover":  # holding still: the end's jerk and snap are not part of the hover
            vel = acc = jerk = snap = (0.0, 0.0, 0.0)
        q = cache["q"].copy()
        q_dot = np.zeros_like(q)
        q_ddot = np.zeros_like(q)
        yaw, yaw_rate, yaw_acc = self.yaw, 0.0, 0.0
        if feasible:
            r = self.racket_joint
            q[r], q_dot[r], q_ddot[r] = self.racket.evaluate_scalar(t)
            if self.yaw_plan is not None:
                yaw, yaw_rate, yaw_acc = self.yaw_plan.state(t, q[r], q_dot[r], q_ddot[r])
        attitude, body_rate = _flat_scalar(acc, jerk, yaw, self.gravity, yaw_rate)
        times, table = cache["times"], cache["table"]
        if phase == "hover" and cache["hover"] is not None:
            thrusts = cache["hover"].copy()
        elif len(times) == 1 or t <= times[0]:
            thrusts = table[0].copy()
        elif t >= times[-1]:
            thrusts = table[-1].copy()
        else:
            k = bisect.bisect_right(cache["time_list"], t) - 1
            w = (t - times[k]) / (times[k + 1] - times[k])
            thrusts = (1.0 - w) * table[k] + w * table[k + 1]
        return PlanSample(np.array(pos), np.array(vel), np.array(acc), np.array(jerk),
                          np.array(snap), float(yaw), q, q_dot, q_ddot, thrusts, attitude,
                          body_rate, phase, float(yaw_rate), float(yaw_acc))

    def _sample_cache(self) -> dict:
        key = (id(self.feedforward_time), id(self.feedforward_rotor_thrusts),
               id(self.hover_rotor_thrusts), id(self.joint_angles))
        cache = self.__dict__.get("_cache")
        if cache is None or cache["key"] != key:
            times = np.asarray(self.feedforward_time, dtype=float)
            cache = {"key": key, "times": times, "time_list": times.tolist(),
                     "table": np.asarray(self.feedforward_rotor_thrusts, dtype=float),
                     "hover": (np.asarray(self.hover_rotor_thrusts, dtype=float)
                               if len(self.hover_rotor_thrusts) else None),
                     "q": np.asarray(self.joint_angles, dtype=float)}
            self.__dict__["_cache"] = cache
        return cache

    def sample_many(self, times):
        """Vectorised CoG position/velocity/acceleration/jerk/snap and q for plotting: dict of arrays.
        ``times``: (K,) finite (NaN fell in no phase and came back as NaN rows, silently)."""
        times = as_float_array("times", times)
        if times.ndim != 1 or not np.all(np.isfinite(times)):
            raise ValueError(f"times: must be a (K,) array of finite times, got {show(times)}")
        before = times < self.hit_time
        out = {key: np.empty((len(times), 3)) for key in
               ("cog_position", "cog_velocity", "cog_acceleration", "cog_jerk", "cog_snap")}
        for mask, poly, offset in ((before, self.approach, 0.0),
                                   (~before, self.recovery, self.hit_time)):
            if mask.any():
                values = poly.evaluate(times[mask] - offset)
                for key, value in zip(out, values):
                    out[key][mask] = value
        hover = (times >= self.duration) if self.feasible else np.ones(len(times), dtype=bool)
        for key in ("cog_velocity", "cog_acceleration", "cog_jerk", "cog_snap"):
            out[key][hover] = 0.0
        q = np.tile(np.array(self.joint_angles, dtype=float), (len(times), 1))
        q_dot = np.zeros_like(q)
        q_ddot = np.zeros_like(q)
        yaw = np.full((len(times), 3), 0.0)
        yaw[:, 0] = self.yaw
        if self.feasible:
            r = self.racket_joint
            q[:, r], q_dot[:, r], q_ddot[:, r] = self.racket.evaluate(times)
            if self.yaw_plan is not None:
                yaw = self.yaw_plan.states(times, q[:, r], q_dot[:, r], q_ddot[:, r])
        out.update(q=q, q_dot=q_dot, q_ddot=q_ddot, yaw=yaw[:, 0], yaw_rate=yaw[:, 1],
                   yaw_acceleration=yaw[:, 2])
        return out

    # ---- JSON -----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain, strict-JSON data: non-finite numbers (an infeasible plan's NaN sweet spot and
        infinite cost) become None and come back from ``from_dict``."""
        data = asdict(self)
        data["racket"] = self.racket.to_dict()
        data["yaw_plan"] = None if self.yaw_plan is None else self.yaw_plan.to_dict()
        data["sweet_spot_at_hit"] = [list(map(float, v)) for v in self.sweet_spot_at_hit]
        return _finite_or_none(data)

    def to_json(self, **kwargs) -> str:
        return json.dumps(self.to_dict(), allow_nan=False, **kwargs)

    @classmethod
    def from_dict(cls, data: dict) -> "SwingPlan":
        """A plan from its ``to_dict`` form; every field is checked first (``plan_schema``):
        ValueError naming the field for anything the planner would not have written."""
        from .plan_schema import parse

        return cls(**parse(data))

    @classmethod
    def from_json(cls, text: str) -> "SwingPlan":
        if not isinstance(text, (str, bytes, bytearray)):
            raise ValueError(f"text: must be a JSON string, got {type(text).__name__}")
        try:
            data = json.loads(text)
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise ValueError(f"text: not valid JSON: {error}") from None
        return cls.from_dict(data)
