"""The tennis ball in MuJoCo: its body, MuJoCo's own fluid drag on it, and its flight (issue 13 §1).

**Drag convention.** The drag coefficient ``C_d`` (the "0.55" of issue 13) is the quadratic drag
coefficient of the usual law ``F = -1/2 rho C_d A |v| v`` with ``A = pi r^2`` the ball's
cross-section. The ball is not pushed by a force written here: MuJoCo's *ellipsoid fluid model*
(``fluidshape="ellipsoid"`` on the ball geom, ``opt.density``, ``opt.viscosity``) computes it. For
a sphere that model's quadratic ("blunt") term is ``f_D = -rho C_blunt A_proj |v| v`` with
``A_proj = A_max = pi r^2`` (the slender term ``C_slender (A_max - A_proj)`` vanishes and so does
the Kutta lift, MuJoCo docs "Fluid forces"), hence ``C_blunt = C_d / 2``. The model adds Stokes'
viscous resistance ``f_V = -6 pi r beta v`` with ``beta = opt.viscosity`` (1.8e-5, air's dynamic
viscosity in Pa s: ``f_V`` is 0.1 % of ``f_D`` at 10 m/s), Magnus lift ``C_M rho V omega x v`` (zero
for the thrown ball, which does not spin) and added-mass terms that vanish without spin. MuJoCo
has no buoyancy. tests/sim/test_ball_flight.py measures MuJoCo's deceleration against
``1/2 rho C_d A |v|^2 / m`` and its flights against the closed forms and a second engine.

**The robot is shielded.** With ``opt.density``/``opt.viscosity`` > 0 MuJoCo applies its
*inertia-box* fluid model to every body that has no geom with ``fluidshape="ellipsoid"``: the robot
would get drag it never had. :func:`shield_bodies` gives each robot body one massless,
non-colliding, invisible sphere of 1 um radius with ``fluidshape="ellipsoid"`` and all
coefficients 0: that switches the inertia-box model off for the body, and the ellipsoid terms of a
1 um sphere (added mass ~ r^3, viscous ~ r) are ~1e-10 N or less. The hover test in
tests/sim/test_ball_flight.py shows the robot's flight unchanged.

:func:`reference_flight` is the same force law integrated with SciPy's DOP853 at tight
tolerances: the second engine for the tests and the ODE that :mod:`aerialswing.sim.throws` shoots
with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

BALL_MASS = 0.057
BALL_RADIUS = 0.0335
BALL_AREA = math.pi * BALL_RADIUS**2
AIR_DENSITY = 1.2          # kg/m^3 (opt.density when the ball flies with drag)
AIR_VISCOSITY = 1.8e-5     # Pa s (opt.viscosity)
GRAVITY = 9.80665          # m/s², standard gravity, as the robot description ([model] gravity)
DEFAULT_DRAG_COEFFICIENT = 0.55
# Ball contact: solref = (time constant, damping ratio), solimp = (d0, dwidth, width, mid, power).
# Tuned (tests/sim/test_sim_model.py measures it) so the normal restitution against the strings is ~0.75.
BALL_SOLREF = (0.014, 0.088)
BALL_SOLIMP = (0.99, 0.99, 0.001, 0.5, 2.0)
BALL_FRICTION = (0.4, 0.005, 0.0001)
BALL_BITS = (1, 3)          # contype / conaffinity (robot 2/1, floor 1/2)
SHIELD_RADIUS = 1e-6
#: the longest flight (s) :func:`reference_flight` and :func:`fly_ball` take: far beyond any throw
#: (the cost grows with it: 1e5 s took 3 s to integrate, 1e300 s never ended)
MAX_FLIGHT_S = 3600.0


def check_drag_coefficient(value) -> float:
    """``value`` as a float in (0, 5] (the project's number rule: no strings, bools, NaN)."""
    from aerialswing.primitives._validate import real_number

    c = real_number("drag_coefficient", value)
    if c <= 0.0 or c > 5.0:
        raise ValueError(f"drag_coefficient: must be a finite number in (0, 5], got {value!r}")
    return c


def set_air(spec: mujoco.MjSpec, density: float = AIR_DENSITY, viscosity: float = AIR_VISCOSITY) -> None:
    """Switch MuJoCo's fluid forces on (the medium's density and viscosity)."""
    spec.option.density = float(density)
    spec.option.viscosity = float(viscosity)


def add_ball(parent, position, *, drag_coefficient: float | None = None, gravcomp: float = 1.0):
    """Add the ball body (free joint ``ball``, geom ``ball``) to ``parent`` (a spec body). With a
    ``drag_coefficient`` the geom uses MuJoCo's ellipsoid fluid model with ``C_blunt = C_d / 2``
    (module docstring); the fluid forces act only once the spec's air is on (:func:`set_air`)."""
    ball = parent.add_body(name="ball", pos=np.asarray(position, dtype=float), gravcomp=float(gravcomp))
    ball.add_freejoint(name="ball")
    inertia = 2.0 / 3.0 * BALL_MASS * BALL_RADIUS**2  # thin-walled sphere
    ball.mass = BALL_MASS
    ball.ipos = [0.0, 0.0, 0.0]
    ball.iquat = [1.0, 0.0, 0.0, 0.0]
    ball.inertia = [inertia, inertia, inertia]
    ball.explicitinertial = True
    bg = ball.add_geom(name="ball", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[BALL_RADIUS, 0, 0],
                       rgba=[0.85, 0.95, 0.2, 1.0], priority=1, condim=3,
                       solref=list(BALL_SOLREF), solimp=list(BALL_SOLIMP), friction=list(BALL_FRICTION))
    bg.contype, bg.conaffinity = BALL_BITS
    bg.mass = BALL_MASS
    if drag_coefficient is not None:
        c = check_drag_coefficient(drag_coefficient)
        bg.fluid_ellipsoid = 1.0     # fluidshape="ellipsoid"
        # blunt, slender (inactive for a sphere), angular drag, Kutta (zero for a sphere), Magnus
        bg.fluid_coefs = [0.5 * c, 0.25, 1.5, 1.0, 1.0]
    return ball


def shield_bodies(bodies) -> None:
    """Keep MuJoCo's inertia-box fluid model off ``bodies`` (spec bodies; module docstring)."""
    for body in bodies:
        g = body.add_geom(name=f"{body.name}_fluid_shield", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                          size=[SHIELD_RADIUS, 0, 0], contype=0, conaffinity=0, group=5,
                          rgba=[0, 0, 0, 0], mass=0.0, density=0.0)
        g.fluid_ellipsoid = 1.0     # fluidshape="ellipsoid"
        g.fluid_coefs = [0.0, 0.0, 0.0, 0.0, 0.0]


def build_ball_model(drag_coefficient: float | None = DEFAULT_DRAG_COEFFICIENT, *, timestep: float = 0.0005,
                     integrator=mujoco.mjtIntegrator.mjINT_IMPLICITFAST, density: float = AIR_DENSITY,
                     viscosity: float = AIR_VISCOSITY) -> mujoco.MjModel:
    """A model with only the ball (free joint, gravity, air; no floor): the ball's flight as the
    full simulator flies it (same body, same options) at a fraction of the cost."""
    spec = mujoco.MjSpec()
    spec.modelname = "ball"
    spec.option.timestep = float(timestep)
    spec.option.integrator = integrator
    spec.option.gravity = [0.0, 0.0, -GRAVITY]   # as the full simulator (the description's gravity)
    if drag_coefficient is not None:
        set_air(spec, density, viscosity)
    add_ball(spec.worldbody, (0.0, 0.0, 0.0), drag_coefficient=drag_coefficient, gravcomp=0.0)
    return spec.compile()


@dataclass(frozen=True)
class BallFlight:
    """A sampled ball flight: times (K,) s, positions (K, 3) m, velocities (K, 3) m/s."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray


def fly_ball(launch_position, launch_velocity, duration: float, *, drag_coefficient=DEFAULT_DRAG_COEFFICIENT,
             timestep: float = 0.0005, model: mujoco.MjModel | None = None, launch_time: float = 0.0) -> BallFlight:
    """Fly the ball in MuJoCo (``build_ball_model``) from ``launch_position`` with
    ``launch_velocity`` for ``duration`` s; every step is recorded (times from ``launch_time``)."""
    from aerialswing.planning.problem import finite, positive, vector3

    launch_position, launch_velocity = vector3("launch_position", launch_position), vector3("launch_velocity",
                                                                                           launch_velocity)
    duration = positive("duration", duration, allow_zero=True)
    if duration > MAX_FLIGHT_S:
        raise ValueError(f"duration: must be at most {MAX_FLIGHT_S:g} s, got {duration!r}")
    launch_time = finite("launch_time", launch_time)
    m = model if model is not None else build_ball_model(drag_coefficient, timestep=positive("timestep", timestep))
    d = mujoco.MjData(m)
    d.qpos[0:3] = launch_position
    d.qvel[0:3] = launch_velocity
    n = int(round(duration / m.opt.timestep))
    t = np.empty(n + 1)
    p = np.empty((n + 1, 3))
    v = np.empty((n + 1, 3))
    t[0], p[0], v[0] = 0.0, d.qpos[0:3], d.qvel[0:3]
    for k in range(1, n + 1):
        mujoco.mj_step(m, d)
        t[k], p[k], v[k] = d.time, d.qpos[0:3], d.qvel[0:3]
    return BallFlight(t + launch_time, p, v)


def drag_acceleration(velocity, drag_coefficient: float, *, density: float = AIR_DENSITY,
                      viscosity: float = AIR_VISCOSITY) -> np.ndarray:
    """The fluid acceleration MuJoCo's ellipsoid model gives the (non-spinning) ball:
    ``-(1/2 rho C_d A |v| v + 6 pi r beta v) / m``, for (…, 3) velocities."""
    v = np.asarray(velocity, dtype=float)
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    quad = 0.5 * density * drag_coefficient * BALL_AREA * speed * v
    return -(quad + 6.0 * math.pi * BALL_RADIUS * viscosity * v) / BALL_MASS


def _rhs(drag_coefficient, density, viscosity, gravity):
    g = np.array([0.0, 0.0, -gravity])

    def f(_t, y):
        v = y[3:6]
        return np.concatenate([v, g + drag_acceleration(v, drag_coefficient, density=density, viscosity=viscosity)])

    return f


def reference_flight(launch_position, launch_velocity, times, *, drag_coefficient=DEFAULT_DRAG_COEFFICIENT,
                     density: float = AIR_DENSITY, viscosity: float = AIR_VISCOSITY, gravity: float = GRAVITY,
                     rtol: float = 1e-12, atol: float = 1e-12) -> BallFlight:
    """The same force law as MuJoCo's (``drag_acceleration`` + gravity) integrated by SciPy's
    DOP853 (8th-order Runge-Kutta) at ``times`` (s after the launch, increasing, from 0)."""
    from scipy.integrate import solve_ivp

    from aerialswing.planning.problem import positive, vector3

    t = _flight_times(times)
    y0 = np.concatenate([vector3("launch_position", launch_position), vector3("launch_velocity", launch_velocity)])
    drag_coefficient = check_drag_coefficient(drag_coefficient)
    density, viscosity, gravity = (positive(name, value, allow_zero=True) for name, value in
                                   (("density", density), ("viscosity", viscosity), ("gravity", gravity)))
    rtol, atol = positive("rtol", rtol), positive("atol", atol)
    sol = solve_ivp(_rhs(drag_coefficient, density, viscosity, gravity), (0.0, float(t[-1])), y0,
                    method="DOP853", t_eval=t, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"reference_flight: the ODE solver failed: {sol.message}")
    return BallFlight(t, sol.y[0:3].T.copy(), sol.y[3:6].T.copy())


def _flight_times(times) -> np.ndarray:
    """``reference_flight``'s times: (K,) with K >= 1, finite, non-decreasing, in [0, MAX_FLIGHT_S]."""
    from aerialswing.primitives._validate import as_float_array

    t = np.array(as_float_array("times", times), dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"times: must be a non-empty list of times (s), got shape {t.shape}")
    if not (np.all(np.isfinite(t)) and t[0] >= 0.0 and t[-1] <= MAX_FLIGHT_S and np.all(np.diff(t) >= 0.0)):
        raise ValueError(f"times: must be finite, non-decreasing and in [0, {MAX_FLIGHT_S:g}] s, got "
                         f"{t[:4].tolist()}{' ...' if t.size > 4 else ''}")
    return t


def launch(model: mujoco.MjModel, data: mujoco.MjData, velocity, *, position=None, body: str = "ball") -> None:
    """Release the ball (``body``): gravity compensation off, its free joint at ``position``
    (default: where it is) with linear velocity ``velocity`` and no spin. Call between steps."""
    b = model.body(body).id
    j = model.body_jntadr[b]
    qa, va = model.jnt_qposadr[j], model.jnt_dofadr[j]
    if position is not None:
        data.qpos[qa:qa + 3] = np.asarray(position, dtype=float)
    data.qvel[va:va + 3] = np.asarray(velocity, dtype=float)
    data.qvel[va + 3:va + 6] = 0.0
    model.body_gravcomp[b] = 0.0
