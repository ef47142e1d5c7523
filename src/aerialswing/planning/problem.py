"""What the planner is asked to do, and with which limits: plain, validated input data.

Why a separate module: the planner's inputs are checked once, here, with errors that name the
argument (``ValueError("ball_position: ...")``), so the algorithm downstream can assume clean
arrays. Everything here is plain data; ``repr`` of each type is runnable Python so a failing case
can be pasted into a regression test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from ..primitives._validate import (as_float_array, check_ranges, integer, ranges_doc, real_number, show,
                                    threads_arg)
from ..sizes import MAX_CANDIDATES   # the most candidates a plan samples (defined there for the CLI too)
GRAVITY = (0.0, 0.0, -9.80665)   # standard gravity (the real Hydrus stack's); a model states its own
TENNIS_BALL_RADIUS = 0.0335  # m (Ø 6.7 cm)
TENNIS_BALL_MASS = 0.057     # kg
#: the longest time to the hit a plan samples (s; ``SamplingSettings.duration``,
#: ``PlannerSettings.max_time_to_hit``): a swing is planned seconds ahead (default 2 s), and
#: durations of 1e307 s overflowed the primitives (every candidate "not_finite")
MAX_DURATION = 60.0
#: speeds and accelerations no multirotor reaches (the bounds of the plausible ranges below)
FASTEST, HARDEST = 50.0, 100.0   # m/s, m/s² (about 10 g)


def vector3(name: str, value, *, allow_none: bool = False) -> np.ndarray | None:
    """A finite float64 (3,) array, or ValueError naming ``name`` (the rules of
    ``primitives._validate``: no strings, booleans, complex numbers, None entries)."""
    if value is None:
        if allow_none:
            return None
        raise ValueError(f"{name}: required, got None")
    if (type(value) is tuple or type(value) is list) and len(value) == 3 and all(
            type(v) is float or type(v) is int for v in value):
        # the common case, three Python numbers, without numpy's conversion machinery
        try:
            if math.isfinite(value[0]) and math.isfinite(value[1]) and math.isfinite(value[2]):
                return np.array(value, dtype=float)
        except OverflowError:   # an int too large for a float: the general path says so
            pass
    try:
        array = np.array(as_float_array(name, value), dtype=float).reshape(-1)  # a private copy
    except ValueError as error:
        raise ValueError(f"{name}: not a 3-vector of real numbers: {error}") from None
    if array.shape != (3,):
        raise ValueError(f"{name}: must have 3 entries, got shape {np.shape(value)}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: must be finite, got {array.tolist()!r}")
    return array


def positive(name: str, value, *, allow_zero: bool = False) -> float:
    try:
        number = real_number(name, value, finite=False)
    except ValueError as error:
        raise ValueError(f"{name}: not a number: {error}") from None
    if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        raise ValueError(f"{name}: must be finite and {'>=' if allow_zero else '>'} 0, "
                         f"got {show(value)}")
    return number


def _named(check, name, value, **keywords):
    """``check(name, value, ...)`` (``threads_arg(value)`` when name is None) with the message as
    ``name: ...`` (this module's style)."""
    try:
        return check(value, **keywords) if name is None else check(name, value, **keywords)
    except ValueError as error:
        if name is None:
            raise
        raise ValueError(f"{name}: {error}") from None


def finite(name: str, value) -> float:
    """A finite real number (``primitives._validate.real_number``), the message ``name: ...``."""
    try:
        return real_number(name, value)
    except ValueError as error:
        raise ValueError(f"{name}: {error}") from None


#: lowest ball the robot can reach without touching the floor (m): the racket sweeps below the
#: body, and the CoG keeps its floor clearance (``PlannerLimits.floor_margin``, ``body_depth``)
MIN_BALL_HEIGHT = 0.3
#: the lowest hover a command starts from (m): the body reaches 0.18 m below the CoG's link
#: plane (``PlannerLimits.body_depth``), so lower starts are in the floor's clearance already
MIN_START_HEIGHT = 0.3


def start_above_floor(name: str, value) -> np.ndarray:
    """A hover start a command takes: finite, at least ``MIN_START_HEIGHT`` above the floor
    (``aerialswing plan`` and ``simulate`` share it)."""
    start = vector3(name, value)
    if start[2] < MIN_START_HEIGHT:
        raise ValueError(f"{name} at z = {start[2]:.3f} m is too close to the floor "
                         f"(z >= {MIN_START_HEIGHT:g} m)")
    return start


def ball_above_floor(name: str, value, ball_radius: float = TENNIS_BALL_RADIUS) -> np.ndarray:
    """A ball position the robot can be asked to hit: finite, and high enough above the floor
    z = 0 (the check ``aerialswing plan`` and ``simulate`` share)."""
    ball = vector3(name, value)
    where = tuple(ball.tolist())
    if ball[2] < ball_radius:
        raise ValueError(f"{name} {where} is inside the floor (z must be >= the ball radius "
                         f"{ball_radius} m)")
    if ball[2] < MIN_BALL_HEIGHT:
        raise ValueError(f"{name}: a ball at z = {ball[2]:.3f} m is too close to the floor for the "
                         f"robot to reach without touching it (z >= {MIN_BALL_HEIGHT} m)")
    return ball


def robot_model(name: str, value):
    """``value`` if it is an ``aerialswing.robot.RobotModel``, else ValueError naming ``name``."""
    from aerialswing.robot import RobotModel  # Pinocchio: imported when a plan is made

    if not isinstance(value, RobotModel):
        raise ValueError(f"{name}: expected an aerialswing.robot.RobotModel (load_hydrus()), "
                         f"got {show(value)}")
    return value


#: the largest |yaw| taken (rad, ≈ 160,000 turns): a double keeps ≈ 1e-10 rad of resolution
#: there; at 1e300 rad sin and cos are noise (it planned to a 'racket_angle' failure)
MAX_YAW = 1e6


def yaw(name: str, value) -> float:
    """A finite yaw in rad, |yaw| <= ``MAX_YAW``."""
    angle = finite(name, value)
    if abs(angle) > MAX_YAW:
        raise ValueError(f"{name}: |yaw| must be at most {MAX_YAW:g} rad (its angle is lost to "
                         f"rounding beyond), got {angle!r}")
    return angle


def yaw_or_none(name: str, value) -> float | None:
    """A yaw (``yaw``) or None."""
    return None if value is None else yaw(name, value)


def joint_vector(name: str, value, joint_names) -> np.ndarray:
    """One finite angle per joint, as a float64 (n_joints,) array (a private copy)."""
    if (type(value) is list or type(value) is tuple) and len(value) == len(joint_names) and all(
            type(v) is float for v in value) and all(math.isfinite(v) for v in value):
        return np.array(value, dtype=float)   # the common case (the model's default_q)
    try:
        q = np.array(as_float_array(name, value), dtype=float).reshape(-1)  # a private copy
    except ValueError as error:
        raise ValueError(f"{name}: need {len(joint_names)} finite angles ({list(joint_names)}): "
                         f"{error}") from None
    if q.shape != (len(joint_names),) or not np.all(np.isfinite(q)):
        raise ValueError(f"{name}: need {len(joint_names)} finite angles ({list(joint_names)}), "
                         f"got {show(value)}")
    return q


def interval(name: str, value, *, strictly_positive: bool = False) -> tuple[float, float]:
    try:
        lo, hi = (real_number(name, x, finite=False) for x in value)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}: need (low, high), got {show(value)}") from error
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"{name}: need finite low <= high, got {show(value)}")
    if strictly_positive and lo <= 0:
        raise ValueError(f"{name}: low must be > 0, got {show(value)}")
    return lo, hi


def _repr(obj) -> str:
    parts = []
    for f in fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, np.ndarray):
            value = value.tolist()
        parts.append(f"{f.name}={value!r}")
    return f"{type(obj).__module__}.{type(obj).__name__}({', '.join(parts)})"


@dataclass
class Obstacles:
    """User obstacles for the *whole* robot (body and racket), in the world frame.

    The planner inflates each by the robot's bounding radius about its CoG (tilt-invariant, so it
    holds for every attitude) and checks the CoG trajectory against the inflated shapes, exactly
    (certified by the primitive core). Half-spaces are the free side: n·p > d.
    """

    spheres: list = field(default_factory=list)     # [(center (3,), radius)]
    boxes: list = field(default_factory=list)       # [(lower (3,), upper (3,))]
    halfspaces: list = field(default_factory=list)  # [(normal (3,), offset)]: free where n·p > d

    def __post_init__(self) -> None:
        spheres = []
        for i, item in enumerate(self.spheres):
            try:
                center, radius = item
            except (TypeError, ValueError) as error:
                raise ValueError(f"obstacles.spheres[{i}]: need (center, radius)") from error
            spheres.append((vector3(f"obstacles.spheres[{i}].center", center),
                            positive(f"obstacles.spheres[{i}].radius", radius, allow_zero=True)))
        boxes = []
        for i, item in enumerate(self.boxes):
            try:
                lower, upper = item
            except (TypeError, ValueError) as error:
                raise ValueError(f"obstacles.boxes[{i}]: need (lower, upper)") from error
            lower = vector3(f"obstacles.boxes[{i}].lower", lower)
            upper = vector3(f"obstacles.boxes[{i}].upper", upper)
            if np.any(lower > upper):
                raise ValueError(f"obstacles.boxes[{i}]: lower > upper: {lower}, {upper}")
            boxes.append((lower, upper))
        halfspaces = []
        for i, item in enumerate(self.halfspaces):
            try:
                normal, offset = item
            except (TypeError, ValueError) as error:
                raise ValueError(f"obstacles.halfspaces[{i}]: need (normal, offset)") from error
            normal = vector3(f"obstacles.halfspaces[{i}].normal", normal)
            from .selection import _norm   # (a normal too long to square: np.linalg.norm is inf,
            norm = _norm(normal)           # normal / norm zero, with an overflow warning only)
            if norm == 0.0:
                raise ValueError(f"obstacles.halfspaces[{i}].normal: zero vector")
            offset = finite(f"obstacles.halfspaces[{i}].offset", offset)
            halfspaces.append((normal / norm, offset / norm))
        self.spheres, self.boxes, self.halfspaces = spheres, boxes, halfspaces

    def to_dict(self) -> dict:
        return {"spheres": [(c.tolist(), r) for c, r in self.spheres],
                "boxes": [(lo.tolist(), hi.tolist()) for lo, hi in self.boxes],
                "halfspaces": [(n.tolist(), d) for n, d in self.halfspaces]}

    def __repr__(self) -> str:
        d = self.to_dict()
        return (f"aerialswing.planning.Obstacles(spheres={d['spheres']!r}, boxes={d['boxes']!r}, "
                f"halfspaces={d['halfspaces']!r})")


#: the default arena (``Arena.around``): the box spanned by the start and the ball, grown by this
#: much on each horizontal side (m) and reaching this far above the higher of the two
ARENA_HORIZONTAL_ROOM = 1.5
ARENA_HEADROOM = 1.0


@dataclass
class Arena:
    """The box the CoG stays in for the whole flight — approach, hit, recovery, hover —
    certified by the primitive core as six half-spaces on the CoG (``halfspaces``), ``margin``
    (m) inside the walls (room for the robot's reach beyond its CoG, default 0). The floor
    clearance for the whole robot is checked on top of it (``PlannerLimits``)."""

    lower: tuple
    upper: tuple
    margin: float = 0.0

    def __post_init__(self) -> None:
        lower = vector3("arena.lower", self.lower)
        upper = vector3("arena.upper", self.upper)
        margin = positive("arena.margin", self.margin, allow_zero=True)
        self.lower, self.upper, self.margin = tuple(lower.tolist()), tuple(upper.tolist()), margin
        check_ranges(self, ARENA_RANGES, "arena.")
        with np.errstate(over="ignore"):   # walls 1e308 apart are inf apart: still a box
            empty = np.any(upper - lower <= 2.0 * margin)
        if empty:
            raise ValueError(f"arena: need lower + 2·margin < upper on every axis, got lower "
                             f"{lower.tolist()}, upper {upper.tolist()}, margin {margin}")

    @classmethod
    def around(cls, start, ball, floor_height: float = 0.0) -> "Arena":
        """The default: the box of ``start`` and ``ball`` grown by ``ARENA_HORIZONTAL_ROOM`` on
        each horizontal side, from the floor to ``ARENA_HEADROOM`` above the higher of them."""
        start, ball = np.asarray(start, dtype=float), np.asarray(ball, dtype=float)
        lo, hi = np.minimum(start, ball), np.maximum(start, ball)
        lo[:2] -= ARENA_HORIZONTAL_ROOM
        hi[:2] += ARENA_HORIZONTAL_ROOM
        lo[2], hi[2] = float(floor_height), hi[2] + ARENA_HEADROOM
        return cls(tuple(lo.tolist()), tuple(hi.tolist()))

    @property
    def halfspaces(self) -> list:
        """The walls as the core's half-spaces n·p > d on the CoG, ``margin`` inside."""
        m = self.margin
        out = []
        for axis in range(3):
            normal = [0.0, 0.0, 0.0]
            normal[axis] = 1.0
            out.append((tuple(normal), self.lower[axis] + m))
            normal = [0.0, 0.0, 0.0]
            normal[axis] = -1.0
            out.append((tuple(normal), -(self.upper[axis] - m)))
        return out

    def contains(self, point, slack: float = 0.0) -> bool:
        p = np.asarray(point, dtype=float)
        m = self.margin - slack
        return bool(np.all(p > np.asarray(self.lower) + m) and np.all(p < np.asarray(self.upper) - m))

    def to_dict(self) -> dict:
        return {"lower": list(self.lower), "upper": list(self.upper), "margin": self.margin}

    def __repr__(self) -> str:
        return _repr(self)


@dataclass
class PlannerLimits:
    """Limits the base trajectory must satisfy (certified for all t by the primitive core).

    ``None`` for ``thrust`` derives the collective-thrust box from the rotors:
    [n·f_min, n·f_max]/m, shrunk by ``thrust_margin`` (a fraction of that range at each end) so
    that uneven rotor loads (the CoG is not at the rotor centroid) and the swing's reaction torque
    still fit; the whole-body check then verifies each rotor exactly.
    Velocity/acceleration boxes are symmetric magnitudes per axis (eq. 44), acceleration z may be
    asymmetric through ``acceleration_z``.
    """

    thrust: tuple[float, float] | None = None      # mass-normalised, m/s²
    thrust_margin: float = 0.15
    # Defaults (docs/planning.md §4 gives the derivation): with Hydrus' rotors (1–20 N, 4.02 kg) the
    # certified thrust box is [3.83, 17.05] m/s²; every corner of the acceleration box below has
    # ‖a − g‖ ≤ √(4² + 4² + (9.81 + 5)²) = 15.85 m/s², so the box lies inside the thrust box with
    # 1.2 m/s² to spare (and the lower end: 9.81 − 3 = 6.81 ≥ 3.83). The body rate (≈ 170°/s) is a
    # quarter of the attitude loop's bandwidth (≈ 12 rad/s); per-rotor thrusts, including the
    # angular accelerations and the racket's reaction, are the whole-body check's to judge.
    body_rate_max: float = 3.0                      # rad/s, roll/pitch rate
    # Velocity is not limited by the robot model's dynamics (it has no aerodynamic drag, nor has
    # the simulator): the box is a validated-envelope bound — the closed-loop sweeps were run with
    # it — and it keeps the stopping distance after the hit, v²/(2a) = 2.5 m, moderate.
    velocity_max: tuple[float, float, float] = (4.5, 4.5, 2.0)
    acceleration_max: tuple[float, float] = (4.0, 4.0)   # x, y
    acceleration_z: tuple[float, float] = (-3.0, 5.0)    # z (lower, upper)
    # A second, smaller acceleration box for trajectories near the floor: a candidate that the
    # floor rejects under the main box is certified again under this one, with the floor raised
    # only by the smaller tilt this box allows (25.8° instead of 39.7°: floor clearance 0.68 m
    # instead of 0.89 m for the square). Both are certified; None disables the second check.
    near_floor_acceleration_max: tuple[float, float] | None = (2.5, 2.5)
    near_floor_acceleration_z: tuple[float, float] = (-2.5, 4.0)
    floor_height: float = 0.0
    floor_margin: float = 0.05   # m kept free between the lowest robot point and the floor
    body_depth: float = 0.18     # m the robot reaches below its link plane (Hydrus legs: 0.17 m)
    whole_body_thrust_margin: float = 0.0  # N, passed to model.check_whole_body

    def __post_init__(self) -> None:
        if self.thrust is not None:
            lo, hi = interval("limits.thrust", self.thrust)
            if lo >= hi:
                raise ValueError(f"limits.thrust: need low < high, got {show(self.thrust)}")
            self.thrust = (lo, hi)
        self.thrust_margin = finite("limits.thrust_margin", self.thrust_margin)
        if not (0.0 <= self.thrust_margin < 0.5):
            raise ValueError(f"limits.thrust_margin: must be in [0, 0.5), got {show(self.thrust_margin)}")
        self.body_rate_max = positive("limits.body_rate_max", self.body_rate_max)
        velocity = vector3("limits.velocity_max", self.velocity_max)
        if np.any(velocity <= 0):
            raise ValueError(f"limits.velocity_max: must be > 0, got {show(self.velocity_max)}")
        self.velocity_max = tuple(velocity.tolist())
        try:
            ax, ay = (positive("limits.acceleration_max", v) for v in self.acceleration_max)
        except TypeError as error:
            raise ValueError(f"limits.acceleration_max: need (x, y), got {show(self.acceleration_max)}") from error
        self.acceleration_max = (ax, ay)
        lo, hi = interval("limits.acceleration_z", self.acceleration_z)
        if not (lo < 0 < hi):
            raise ValueError(f"limits.acceleration_z: need low < 0 < high, got {show(self.acceleration_z)}")
        self.acceleration_z = (lo, hi)
        if self.near_floor_acceleration_max is not None:
            try:
                nx, ny = (positive("limits.near_floor_acceleration_max", v)
                          for v in self.near_floor_acceleration_max)
            except TypeError as error:
                raise ValueError("limits.near_floor_acceleration_max: need (x, y) or None, got "
                                 f"{show(self.near_floor_acceleration_max)}") from error
            self.near_floor_acceleration_max = (nx, ny)
        lo, hi = interval("limits.near_floor_acceleration_z", self.near_floor_acceleration_z)
        if not (lo < 0 < hi):
            raise ValueError("limits.near_floor_acceleration_z: need low < 0 < high, got "
                             f"{show(self.near_floor_acceleration_z)}")
        self.near_floor_acceleration_z = (lo, hi)
        self.floor_height = finite("limits.floor_height", self.floor_height)
        self.floor_margin = positive("limits.floor_margin", self.floor_margin, allow_zero=True)
        self.body_depth = positive("limits.body_depth", self.body_depth, allow_zero=True)
        self.whole_body_thrust_margin = positive("limits.whole_body_thrust_margin",
                                                 self.whole_body_thrust_margin, allow_zero=True)
        check_ranges(self, LIMITS_RANGES, "limits.")

    def acceleration_box(self, near_floor: bool = False) -> tuple[np.ndarray, np.ndarray]:
        ax, ay = self.near_floor_acceleration_max if near_floor else self.acceleration_max
        lo, hi = self.near_floor_acceleration_z if near_floor else self.acceleration_z
        return np.array([-ax, -ay, lo]), np.array([ax, ay, hi])

    def velocity_box(self) -> tuple[np.ndarray, np.ndarray]:
        v = np.array(self.velocity_max)
        return -v, v

    def max_tilt(self, thrust_max: float, gravity: float = 9.80665, near_floor: bool = False) -> float:
        """Largest tilt any trajectory inside these boxes can have (rad).

        The thrust direction is n = (a − g)/‖a − g‖; with a_z ≥ a_z,min and ‖a − g‖ ≤ f_max,
        cos θ = (g + a_z)/‖a − g‖ ≥ (g + a_z,min)/f_max, and tan θ = ‖a_xy‖/(g + a_z) ≤
        ‖a_xy,max‖/(g + a_z,min). Both hold for all t because the boxes are certified; the
        smaller angle is the bound.
        """
        horizontal = self.near_floor_acceleration_max if near_floor else self.acceleration_max
        vertical = gravity + (self.near_floor_acceleration_z if near_floor else self.acceleration_z)[0]
        if vertical <= 0:
            return math.pi / 2
        by_thrust = math.acos(min(1.0, vertical / thrust_max))
        by_box = math.atan(math.hypot(*horizontal) / vertical)
        return min(by_thrust, by_box)

    def __repr__(self) -> str:
        return _repr(self)


#: a place in the world frame: a kilometre from its origin is a frame slip (MuJoCo's and the
#: planner's numbers are metres about the robot; 1e308 overflowed the arena's sizes)
WORLD_RANGE = (-1000.0, 1000.0, "m", "a kilometre from the world origin is a frame slip")
#: Arena's plausible ranges (field: low, high, unit, reason); its walls may be anywhere finite:
#: the default arena is built around the ball, and a ball however far is a valid "out_of_reach"
ARENA_RANGES = {"margin": (0.0, 10.0, "m", "the robot's reach beyond its CoG is under 1 m")}
Arena.__doc__ += ranges_doc(ARENA_RANGES)

#: PlannerLimits' plausible ranges (field: low, high, unit, reason)
LIMITS_RANGES = {
    "thrust": (0.0, 10 * HARDEST, "m/s^2", "mass-normalised thrust of 100 g"),
    "body_rate_max": (0.0, 100.0, "rad/s", "the attitude loop's bandwidth is about 12 rad/s"),
    "velocity_max": (0.0, FASTEST, "m/s", "faster than a multirotor flies"),
    "acceleration_max": (0.0, HARDEST, "m/s^2", "about 10 g"),
    "acceleration_z": (-HARDEST, HARDEST, "m/s^2", "about 10 g"),
    "near_floor_acceleration_max": (0.0, HARDEST, "m/s^2", "about 10 g"),
    "near_floor_acceleration_z": (-HARDEST, HARDEST, "m/s^2", "about 10 g"),
    "floor_height": (-1000.0, 1000.0, "m", "a floor a kilometre from the world origin is a frame slip"),
    "floor_margin": (0.0, 10.0, "m", "default 0.05 m"),
    "body_depth": (0.0, 10.0, "m", "Hydrus reaches 0.18 m below its links"),
    "whole_body_thrust_margin": (0.0, 1000.0, "N", "no rotor's thrust range; Hydrus 1-20 N"),
}
PlannerLimits.__doc__ += ranges_doc(LIMITS_RANGES)


@dataclass
class SamplingSettings:
    """How hit states and durations are sampled (paper §2.2) and how many are kept for checking.

    - ``hit_speed``: CoG speed at the hit (m/s), directions uniform in a cone of half-angle
      ``velocity_cone`` (rad) about the desired ball direction: the body moves into the ball.
    - ``hit_acceleration_max``: end accelerations uniform in a ball of this radius (m/s²); it also
      tilts the robot at the hit, which the face-normal tolerance then filters.
    - ``average_speed``: duration = path length / average speed (the paper's rule); the path length
      is the straight-line distance, stretched by ``path_stretch`` to allow for curved paths.
    - ``duration``: clip of the sampled durations (s).
    - ``verify_best``: how many of the cheapest certified candidates get the whole-body check.
    - ``check_all``: certify every candidate (complete rejection counts, the default) or only as
      many as needed, in cost order (same selected plan, counts of the checked ones only; the
      fast mode: the batch check is most of the planning time).
    """

    candidates: int = 5000
    seed: int = 0
    velocity_cone: float = math.radians(30.0)
    # up to 3 m/s: a faster body cannot stop within the compact swing's room after the hit (the
    # room test, docs/planning.md §5b, rejected nearly all of them: they only cost checking time)
    hit_speed: tuple[float, float] = (0.2, 3.0)
    hit_acceleration_max: float = 2.0
    # 0.6–2.5 m/s: traverses within the 2-s time to the hit (clipped by ``duration``), from ones
    # that back off first and come in fast to short, direct ones
    average_speed: tuple[float, float] = (0.6, 2.5)
    path_stretch: float = 1.2
    # the time to the hit: at most 2 s (``max_time_to_hit``), a swing a thrown ball can wait for;
    # the racket's servo-limited stroke needs ≈ 0.3 s, the backswing before it a little more
    duration: tuple[float, float] = (0.6, 2.0)
    verify_best: int = 5
    check_dt: float = 0.02
    threads: int | None = None
    check_all: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.check_all, (bool, np.bool_)):
            raise ValueError(f"check_all: must be True or False, got {show(self.check_all)}")
        self.check_all = bool(self.check_all)
        self.candidates = _named(integer, "candidates", self.candidates, minimum=1, maximum=MAX_CANDIDATES)
        self.seed = _named(integer, "seed", self.seed, minimum=0)
        cone = finite("velocity_cone", self.velocity_cone)
        if not (0.0 <= cone <= math.pi):
            raise ValueError(f"velocity_cone: must be in [0, pi], got {show(self.velocity_cone)}")
        self.velocity_cone = cone
        self.hit_speed = interval("hit_speed", self.hit_speed)
        if self.hit_speed[0] < 0:
            raise ValueError(f"hit_speed: must be >= 0, got {show(self.hit_speed)}")
        self.hit_acceleration_max = positive("hit_acceleration_max", self.hit_acceleration_max,
                                             allow_zero=True)
        self.average_speed = interval("average_speed", self.average_speed, strictly_positive=True)
        self.path_stretch = positive("path_stretch", self.path_stretch)
        self.duration = interval("duration", self.duration, strictly_positive=True)
        self.verify_best = _named(integer, "verify_best", self.verify_best, minimum=1)
        self.check_dt = positive("check_dt", self.check_dt)
        if self.threads is not None:
            self.threads = _named(threads_arg, None, self.threads)
        check_ranges(self, SAMPLING_RANGES)

    def __repr__(self) -> str:
        return _repr(self)


#: SamplingSettings' plausible ranges (field: low, high, unit, reason)
SAMPLING_RANGES = {
    "hit_speed": (0.0, FASTEST, "m/s", "faster than a multirotor flies"),
    "hit_acceleration_max": (0.0, HARDEST, "m/s^2", "about 10 g"),
    "average_speed": (0.0, FASTEST, "m/s", "faster than a multirotor flies"),
    "path_stretch": (1.0, 10.0, "", "a path is at least the straight line; default 1.2"),
    "duration": (0.0, MAX_DURATION, "s", "a swing is planned seconds ahead; default 2 s"),
    "check_dt": (1e-4, 0.1, "s", "coarser misses the 0.3-s stroke, finer passes 1e7 samples a plan"),
}
SamplingSettings.__doc__ += ranges_doc(SAMPLING_RANGES)
