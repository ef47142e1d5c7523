"""Thrown balls (issue 13 §1): the throw envelope and the launch velocity that makes a throw pass
its target point at its target time, with drag.

:func:`sample_throws` draws :class:`Throw` s (plain data):

* the launcher stands ``launcher_distance`` (7-10 m, horizontal, uniform) from the robot's start,
  at a uniform bearing, ``launcher_height`` (1.0-2.0 m) high;
* the target point lies ``target_distance`` (1.0-2.5 m, horizontal) from the start at its own
  uniform bearing, ``target_height`` (0.8-2.2 m) high; the ball passes it ``flight_time``
  (1.0-1.8 s, rounded to the 0.5 ms physics step) after the launch;
* the true drag coefficient (``C_d``, see :mod:`aerialswing.sim.ball`) is uniform in
  ``drag_range`` (0.45-0.65); the robot's estimator does not know it;
* the launch happens at ``launch_time`` (0.5 s of hover first; on the 0.5 ms physics grid); the
  robot knows nothing of the throw before it.

:func:`solve_launch_velocity` shoots: SciPy's ``root`` (MINPACK's hybrid Powell method) on the
launch velocity, each residual one DOP853 integration (:func:`aerialswing.sim.ball.reference_flight`)
of the force law MuJoCo applies, from the drag-free ballistic velocity. The throws pass their
targets in MuJoCo within its integrator's error (tests/sim/test_throws.py measures it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerialswing.sizes import MAX_SWEEP as MAX_SAMPLES   # what a sweep flies at most
from aerialswing.sim.ball import AIR_DENSITY, AIR_VISCOSITY, GRAVITY, check_drag_coefficient, reference_flight

LAUNCHER_DISTANCE = (7.0, 10.0)
LAUNCHER_HEIGHT = (1.0, 2.0)
TARGET_DISTANCE = (1.0, 2.5)
TARGET_HEIGHT = (0.8, 2.2)
FLIGHT_TIME = (1.0, 1.8)
DRAG_RANGE = (0.45, 0.65)
DEFAULT_START = (0.0, 0.0, 1.5)
LAUNCH_TIME = 0.5
TIME_GRID = 0.0005
#: the longest flight (s) :func:`solve_launch_velocity` shoots for: a 60 m/s throw straight up is
#: back down after about 12 s; each shot integrates the whole flight, so a longer one only costs
#: time (100 s took 10 s to fail to converge, 1e300 s never ended)
MAX_FLIGHT_TIME = 30.0


@dataclass(frozen=True)
class Throw:
    """One throw: where and when the ball leaves the launcher, how fast, where it is aimed and
    the true drag coefficient of the air it flies through (SI units, world frame)."""

    launch_position: np.ndarray     # (3,) m
    launch_velocity: np.ndarray     # (3,) m/s
    target_position: np.ndarray     # (3,) m: the ball passes here ...
    flight_time: float              # s: ... this long after the launch
    drag_coefficient: float         # true C_d
    launch_time: float = LAUNCH_TIME   # s, simulation clock

    @property
    def target_time(self) -> float:
        """Absolute time (simulation clock) at which the ball passes the target point."""
        return self.launch_time + self.flight_time


def _finite3(name, value) -> np.ndarray:
    """3 finite numbers (``planning.problem.vector3``: no strings, None or booleans)."""
    from aerialswing.planning.problem import vector3

    return vector3(name, value)


def solve_launch_velocity(launch_position, target_position, flight_time: float, drag_coefficient: float, *,
                          density: float = AIR_DENSITY, viscosity: float = AIR_VISCOSITY,
                          gravity: float = GRAVITY, tol: float = 1e-7) -> np.ndarray:
    """The launch velocity (3,) that carries the ball from ``launch_position`` through
    ``target_position`` after ``flight_time`` s under gravity and drag (``C_d`` =
    ``drag_coefficient``). Raises ValueError for bad input, RuntimeError if shooting fails."""
    from scipy.optimize import root

    from aerialswing.primitives._validate import real_number

    p0 = _finite3("launch_position", launch_position)
    target = _finite3("target_position", target_position)
    T = real_number("flight_time", flight_time, finite=False)
    if not math.isfinite(T) or not 0.0 < T <= MAX_FLIGHT_TIME:
        raise ValueError(f"flight_time: must be a finite number in (0, {MAX_FLIGHT_TIME:g}] s, got "
                         f"{flight_time!r}")
    drag_coefficient = check_drag_coefficient(drag_coefficient)
    g = np.array([0.0, 0.0, -gravity])
    v_guess = (target - p0) / T - 0.5 * g * T

    def miss(v0):
        f = reference_flight(p0, v0, [0.0, T], drag_coefficient=drag_coefficient, density=density,
                             viscosity=viscosity, gravity=gravity)
        return f.positions[-1] - target

    sol = root(miss, v_guess, method="hybr", options={"xtol": 1e-13})
    if not sol.success or np.linalg.norm(miss(sol.x)) > tol:
        raise RuntimeError(f"solve_launch_velocity: shooting did not converge ({sol.message})")
    return np.asarray(sol.x, dtype=float)


def _ring(rng, n, distance, height, centre):
    r = rng.uniform(*distance, n)
    bearing = rng.uniform(-math.pi, math.pi, n)
    z = rng.uniform(*height, n)
    return np.column_stack([centre[0] + r * np.cos(bearing), centre[1] + r * np.sin(bearing), z])


def sample_throws(n: int, seed: int, *, start_position=DEFAULT_START, launch_time: float = LAUNCH_TIME,
                  drag_range=DRAG_RANGE) -> list[Throw]:
    """``n`` throws drawn from the envelope (module docstring) with numpy's generator seeded with
    ``seed``; each launch velocity solved with drag (:func:`solve_launch_velocity`)."""
    from aerialswing.planning.problem import interval
    from aerialswing.primitives._validate import integer, real_number

    n = integer("n", n, minimum=0, maximum=MAX_SAMPLES)   # each throw is a solved launch
    seed = integer("seed", seed, minimum=0)
    start = _finite3("start_position", start_position)
    lt = real_number("launch_time", launch_time, finite=False)
    if not math.isfinite(lt) or lt < 0.0 or abs(lt / TIME_GRID - round(lt / TIME_GRID)) > 1e-6:
        raise ValueError(f"launch_time: must be >= 0 and a multiple of {TIME_GRID} s, got {launch_time!r}")
    lo, hi = interval("drag_range", drag_range)
    if not (0.0 < lo <= hi <= 5.0):
        raise ValueError(f"drag_range: must be 0 < low <= high <= 5, got {drag_range!r}")
    rng = np.random.default_rng(seed)
    launchers = _ring(rng, n, LAUNCHER_DISTANCE, LAUNCHER_HEIGHT, start)
    targets = _ring(rng, n, TARGET_DISTANCE, TARGET_HEIGHT, start)
    flight = np.round(rng.uniform(*FLIGHT_TIME, n) / TIME_GRID) * TIME_GRID   # on the physics grid
    drag = rng.uniform(lo, hi, n)
    throws = []
    for p0, target, T, c in zip(launchers, targets, flight, drag):
        v0 = solve_launch_velocity(p0, target, float(T), float(c))
        throws.append(Throw(p0, v0, target, float(T), float(c), lt))
    return throws


def throw_config(throw: Throw, **fields):
    """The :class:`~aerialswing.sim.build.SimConfig` of a thrown-ball run: the ball held at the
    launcher (gravity compensated) in air with the throw's true drag coefficient; ``fields`` are
    the other SimConfig fields. ``Simulation(..., throw=throw)`` releases it at its launch time."""
    from aerialswing.sim.build import SimConfig

    return SimConfig(ball_position=tuple(float(x) for x in throw.launch_position),
                     ball_drag_coefficient=float(throw.drag_coefficient), **fields)
