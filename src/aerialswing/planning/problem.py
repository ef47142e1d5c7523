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

GRAVITY = (0.0, 0.0, -9.81)
TENNIS_BALL_RADIUS = 0.0335  # m (Ø 6.7 cm)


def vector3(name: str, value, *, allow_none: bool = False) -> np.ndarray | None:
    """A finite float64 (3,) array, or ValueError naming ``name``."""
    if value is None:
        if allow_none:
            return None
        raise ValueError(f"{name}: required, got None")
    if (type(value) is tuple or type(value) is list) and len(value) == 3 and all(
            type(v) is float or type(v) is int for v in value):
        # the common case, three Python numbers, without numpy's conversion machinery
        if math.isfinite(value[0]) and math.isfinite(value[1]) and math.isfinite(value[2]):
            return np.array(value, dtype=float)
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}: not a 3-vector: {value!r}") from error
    if array.shape != (3,):
        raise ValueError(f"{name}: must have 3 entries, got shape {np.shape(value)}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: must be finite, got {array.tolist()!r}")
    return array


def positive(name: str, value, *, allow_zero: bool = False) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}: not a number: {value!r}") from error
    if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        raise ValueError(f"{name}: must be finite and {'>=' if allow_zero else '>'} 0, "
                         f"got {value!r}")
    return number


def interval(name: str, value, *, strictly_positive: bool = False) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}: need (low, high), got {value!r}") from error
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"{name}: need finite low <= high, got {value!r}")
    if strictly_positive and lo <= 0:
        raise ValueError(f"{name}: low must be > 0, got {value!r}")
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
            norm = float(np.linalg.norm(normal))
            if norm == 0.0:
                raise ValueError(f"obstacles.halfspaces[{i}].normal: zero vector")
            offset = float(offset)
            if not math.isfinite(offset):
                raise ValueError(f"obstacles.halfspaces[{i}].offset: must be finite")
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
                raise ValueError(f"limits.thrust: need low < high, got {self.thrust!r}")
            self.thrust = (lo, hi)
        if not (0.0 <= float(self.thrust_margin) < 0.5):
            raise ValueError(f"limits.thrust_margin: must be in [0, 0.5), got {self.thrust_margin!r}")
        self.body_rate_max = positive("limits.body_rate_max", self.body_rate_max)
        velocity = vector3("limits.velocity_max", self.velocity_max)
        if np.any(velocity <= 0):
            raise ValueError(f"limits.velocity_max: must be > 0, got {self.velocity_max!r}")
        self.velocity_max = tuple(velocity.tolist())
        try:
            ax, ay = (positive("limits.acceleration_max", v) for v in self.acceleration_max)
        except TypeError as error:
            raise ValueError(f"limits.acceleration_max: need (x, y), got {self.acceleration_max!r}") from error
        self.acceleration_max = (ax, ay)
        lo, hi = interval("limits.acceleration_z", self.acceleration_z)
        if not (lo < 0 < hi):
            raise ValueError(f"limits.acceleration_z: need low < 0 < high, got {self.acceleration_z!r}")
        self.acceleration_z = (lo, hi)
        if self.near_floor_acceleration_max is not None:
            try:
                nx, ny = (positive("limits.near_floor_acceleration_max", v)
                          for v in self.near_floor_acceleration_max)
            except TypeError as error:
                raise ValueError("limits.near_floor_acceleration_max: need (x, y) or None, got "
                                 f"{self.near_floor_acceleration_max!r}") from error
            self.near_floor_acceleration_max = (nx, ny)
        lo, hi = interval("limits.near_floor_acceleration_z", self.near_floor_acceleration_z)
        if not (lo < 0 < hi):
            raise ValueError("limits.near_floor_acceleration_z: need low < 0 < high, got "
                             f"{self.near_floor_acceleration_z!r}")
        self.near_floor_acceleration_z = (lo, hi)
        if not math.isfinite(float(self.floor_height)):
            raise ValueError(f"limits.floor_height: must be finite, got {self.floor_height!r}")
        self.floor_height = float(self.floor_height)
        self.floor_margin = positive("limits.floor_margin", self.floor_margin, allow_zero=True)
        self.body_depth = positive("limits.body_depth", self.body_depth, allow_zero=True)
        self.whole_body_thrust_margin = positive("limits.whole_body_thrust_margin",
                                                 self.whole_body_thrust_margin, allow_zero=True)

    def acceleration_box(self, near_floor: bool = False) -> tuple[np.ndarray, np.ndarray]:
        ax, ay = self.near_floor_acceleration_max if near_floor else self.acceleration_max
        lo, hi = self.near_floor_acceleration_z if near_floor else self.acceleration_z
        return np.array([-ax, -ay, lo]), np.array([ax, ay, hi])

    def velocity_box(self) -> tuple[np.ndarray, np.ndarray]:
        v = np.array(self.velocity_max)
        return -v, v

    def max_tilt(self, thrust_max: float, gravity: float = 9.81, near_floor: bool = False) -> float:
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
    # up to the horizontal velocity box (a faster end velocity only fails the certified check):
    # the body's speed into the ball is most of the racket's speed at the hit
    hit_speed: tuple[float, float] = (0.2, 4.5)
    hit_acceleration_max: float = 2.0
    # down to 0.3 m/s: long traverses for short distances, which leave room to back off first
    # and come in fast; up to 3 m/s: short, direct ones (clipped by ``duration``)
    average_speed: tuple[float, float] = (0.3, 3.0)
    path_stretch: float = 1.2
    duration: tuple[float, float] = (0.8, 4.0)
    verify_best: int = 5
    check_dt: float = 0.02
    threads: int | None = None
    check_all: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.check_all, (bool, np.bool_)):
            raise ValueError(f"check_all: must be True or False, got {self.check_all!r}")
        self.check_all = bool(self.check_all)
        if isinstance(self.candidates, bool) or not isinstance(self.candidates, (int, np.integer)):
            raise ValueError(f"candidates: must be an integer >= 1, got {self.candidates!r}")
        candidates = int(self.candidates)
        if candidates < 1:
            raise ValueError(f"candidates: must be an integer >= 1, got {self.candidates!r}")
        self.candidates = candidates
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ValueError(f"seed: must be an integer, got {self.seed!r}")
        self.seed = int(self.seed)
        cone = float(self.velocity_cone)
        if not (0.0 <= cone <= math.pi):
            raise ValueError(f"velocity_cone: must be in [0, pi], got {self.velocity_cone!r}")
        self.velocity_cone = cone
        self.hit_speed = interval("hit_speed", self.hit_speed)
        if self.hit_speed[0] < 0:
            raise ValueError(f"hit_speed: must be >= 0, got {self.hit_speed!r}")
        self.hit_acceleration_max = positive("hit_acceleration_max", self.hit_acceleration_max,
                                             allow_zero=True)
        self.average_speed = interval("average_speed", self.average_speed, strictly_positive=True)
        self.path_stretch = positive("path_stretch", self.path_stretch)
        self.duration = interval("duration", self.duration, strictly_positive=True)
        verify = self.verify_best
        if isinstance(verify, bool) or not isinstance(verify, (int, np.integer)) or verify < 1:
            raise ValueError(f"verify_best: must be >= 1, got {self.verify_best!r}")
        self.verify_best = int(verify)
        self.check_dt = positive("check_dt", self.check_dt)
        if self.threads is not None:
            if isinstance(self.threads, bool) or not isinstance(self.threads, (int, np.integer)):
                raise ValueError(f"threads: must be an integer >= 1 or None, got {self.threads!r}")
            threads = int(self.threads)
            if threads < 1:
                raise ValueError(f"threads: must be >= 1 or None, got {self.threads!r}")
            self.threads = threads

    def __repr__(self) -> str:
        return _repr(self)
