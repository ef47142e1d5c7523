"""Model mismatch for robustness runs: what the *simulated* robot has that the planner and the
controller do not know (issue 14 §5).

:class:`Perturbation` is plain data, carried in ``RunConfig.perturbation``; the simulator applies
it to its own copy of the MuJoCo model (:func:`apply_to_model`), never to the robot model the
planner and the controller use, and to the estimator's noise (:func:`scaled_estimator`). The
mismatch is the point: the controller keeps the nominal mass, inertia, CoG, motor time constant
and thrust gains.

Fields (defaults: the nominal robot):

* ``mass_scale``: every robot body's mass *and* rotational inertia times the factor (a denser
  robot of the same shape), so the total mass changes by exactly the factor;
* ``inertia_scale``: every robot body's rotational inertia times the factor (masses unchanged);
* ``cog_offset`` (m, base-link frame): the base link's centre of mass moved by
  ``offset * M / m_base``, which moves the whole robot's CoG by exactly ``offset`` in the base
  link's frame (the other links' CoMs stay, so the inertia changes only by the parallel-axis
  terms of that one shift);
* ``motor_lag`` (s, None: nominal): the rotor actuators' first-order time constant
  (``dynprm[0]`` of the ``filterexact`` dynamics);
* ``thrust_scale`` (one factor per rotor, None: all 1): what each actuator delivers for a command
  (its gain: force and drag torque together, a weak motor/propeller); the commanded range stays;
* ``noise_scale``: every noise level of the estimator times the factor (rates and latencies
  unchanged);
* ``wind`` (m/s, world frame) and ``gust_sigma`` (m/s): mean wind and Dryden turbulence, applied
  as drag on the robot's links (``aerialswing.sim.wind``).

A new field (the lead's ``battery_voltage``) is one more dataclass field with its check in
:meth:`Perturbation.__post_init__`, its line in :func:`apply_to_model` (or where it acts), its
CLI option in ``cli.add_perturbation_args`` and its column in ``campaign.conditions``.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, fields, replace

import mujoco
import numpy as np

from aerialswing.control import EstimatorConfig
from aerialswing.primitives._validate import real_scalar, show

#: EstimatorConfig fields scaled by ``noise_scale``
NOISE_FIELDS = ("position_noise_m", "velocity_noise_mps", "attitude_noise_rad", "gyro_noise_radps",
                "joint_noise_rad", "joint_velocity_noise_radps")

_LIMITS = {"mass_scale": (0.2, 5.0), "inertia_scale": (0.2, 5.0), "noise_scale": (0.0, 100.0),
           "motor_lag": (0.001, 1.0), "gust_sigma": (0.0, 20.0)}


def _finite(name: str, value) -> float:
    x = real_scalar(value)
    if x is None:
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {show(value)}")
    return x


def _bounded(name: str, value) -> float:
    x = _finite(name, value)
    lo, hi = _LIMITS[name]
    if not lo <= x <= hi:
        raise ValueError(f"{name} must be in [{lo}, {hi}], got {value!r}")
    return x


def _vector(name: str, value, n: int | None = 3) -> tuple:
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of numbers, got {value!r}") from None
    if n is not None and len(items) != n:
        raise ValueError(f"{name} must have {n} numbers, got {value!r}")
    return tuple(_finite(f"{name}[{i}]", x) for i, x in enumerate(items))


@dataclass(frozen=True)
class Perturbation:
    """The simulated robot's and world's departures from the nominal model (module docstring).
    Invalid values raise ValueError naming the field and the value."""

    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    cog_offset: tuple = (0.0, 0.0, 0.0)
    motor_lag: float | None = None
    thrust_scale: tuple | None = None
    noise_scale: float = 1.0
    wind: tuple = (0.0, 0.0, 0.0)
    gust_sigma: float = 0.0

    def __post_init__(self):
        put = object.__setattr__
        for name in ("mass_scale", "inertia_scale", "noise_scale", "gust_sigma"):
            put(self, name, _bounded(name, getattr(self, name)))
        if self.motor_lag is not None:
            put(self, "motor_lag", _bounded("motor_lag", self.motor_lag))
        offset = _vector("cog_offset", self.cog_offset)
        if max(abs(x) for x in offset) > 0.2:
            raise ValueError(f"cog_offset must be within 0.2 m per axis, got {self.cog_offset!r}")
        put(self, "cog_offset", offset)
        if self.thrust_scale is not None:
            scale = _vector("thrust_scale", self.thrust_scale, None)
            if not scale or any(not 0.1 <= s <= 2.0 for s in scale):
                raise ValueError(f"thrust_scale must be factors in [0.1, 2], one per rotor, got {self.thrust_scale!r}")
            put(self, "thrust_scale", scale)
        wind = _vector("wind", self.wind)
        if math.hypot(*wind) > 20.0:
            raise ValueError(f"wind must be at most 20 m/s, got {self.wind!r}")
        put(self, "wind", wind)

    @property
    def is_nominal(self) -> bool:
        return self == Perturbation()

    @property
    def has_wind(self) -> bool:
        return any(self.wind) or self.gust_sigma > 0

    def as_dict(self) -> dict:
        """Plain JSON-able fields (None where nominal-by-default)."""
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v) for f in fields(self)}

    def describe(self) -> str:
        """A short text of the non-nominal fields ('nominal' if none)."""
        nominal = Perturbation()
        parts = [f"{f.name}={getattr(self, f.name)}" for f in fields(self)
                 if getattr(self, f.name) != getattr(nominal, f.name)]
        return ", ".join(parts) or "nominal"


def scaled_estimator(config: EstimatorConfig, perturbation: Perturbation) -> EstimatorConfig:
    """``config`` with every noise level of :data:`NOISE_FIELDS` times ``noise_scale``."""
    s = perturbation.noise_scale
    if s == 1.0:
        return config
    return replace(config, **{k: getattr(config, k) * s for k in NOISE_FIELDS})


def apply_to_model(model: mujoco.MjModel, perturbation: Perturbation, *, robot_bodies, base_body: int,
                   rotor_actuators) -> mujoco.MjModel:
    """A perturbed copy of ``model`` (``model`` itself is not changed): masses, inertias, the
    base link's CoM, the rotor actuators' time constant and gains, then ``mj_setConst`` (MuJoCo's
    derived constants: subtree masses, the actuators' and dofs' inverse weights, ...)."""
    p = perturbation
    m = copy.deepcopy(model)
    bodies = np.asarray(robot_bodies, dtype=int)
    if p.mass_scale != 1.0:
        m.body_mass[bodies] *= p.mass_scale
        m.body_inertia[bodies] *= p.mass_scale
    if p.inertia_scale != 1.0:
        m.body_inertia[bodies] *= p.inertia_scale
    if any(p.cog_offset):
        total = float(m.body_mass[bodies].sum())
        m.body_ipos[base_body] += np.asarray(p.cog_offset) * total / float(m.body_mass[base_body])
    rotors = np.asarray(rotor_actuators, dtype=int)
    if p.motor_lag is not None:
        m.actuator_dynprm[rotors, 0] = p.motor_lag
    if p.thrust_scale is not None:
        if len(p.thrust_scale) != rotors.size:
            raise ValueError(f"thrust_scale must have one factor per rotor ({rotors.size}), got {p.thrust_scale!r}")
        m.actuator_gainprm[rotors, 0] *= np.asarray(p.thrust_scale)
    mujoco.mj_setConst(m, mujoco.MjData(m))
    return m
