"""``SetupStore``: what one ``Planner`` builds once and keeps between its plans (issue 13 §4).

A plan needs, before it samples, pieces that depend only on the robot model, its shape and the
planner's settings: the robot geometry (forward kinematics at a reference racket angle), the
yaw coupling Φ, the racket's acceleration budget, the certified limit sets, the hit-speed table,
the candidate verifier, the set-up of a (direction, yaw, ball) and the candidates' workspaces.
Building them takes a few milliseconds; a planner that replans at 50 Hz must not rebuild them.

They used to be module-level caches keyed by argument values (``_GEOMETRY_CACHE`` …); now one
``SetupStore`` belongs to one ``Planner`` (an engine object owns its set-up): its memory is the
planner's, freed with it, and two planners never share state. Each table is bounded (a planner
sees few shapes, directions and balls): the tables of the robot's pieces (geometry, coupling,
racket budget, flyability, hit-speed tables, levers) drop their least recently used entry when
full (a replanning robot adds a start shape every plan, and the racket range's entries must stay);
the limit sets, set-ups and verifiers are cleared when they outgrow their size. The values are
exact functions of their keys, so a kept value gives the same plan as a fresh one, bit for bit
(the selection oracle checks this).

A store is not meant to be shared by threads that plan at once: its tables are updated in
several steps (a hit is moved to the end, a full table drops its oldest entry) without a lock;
only the workspaces have their own. One planner per planning thread.
"""

from __future__ import annotations

import math
import pickle

import numpy as np

from .hit_geometry import RobotGeometry
from .hit_speed import cog_rate
from .sampling import Workspaces
from .swing_joint import HitSpeedTable
from .yaw import YawCoupling


def _bounded(table: dict, size: int) -> dict:
    """``table`` with room for one more entry: the least recently used ones go (``_recent``
    keeps a used entry last). A replanning robot adds a new start shape to some tables every
    20 ms; clearing a full table instead dropped, every 64 plans, the racket range's shapes
    that every plan reads, and that plan took 5 ms more."""
    while len(table) >= size:
        del table[next(iter(table))]
    return table


def _recent(table: dict, key):
    """``table[key]`` (None if absent), moved to the end: the most recently used."""
    value = table.pop(key, None)
    if value is not None:
        table[key] = value
    return value


def racket_acceleration_budget(model, q, racket_joint, torque_fraction: float,
                               yaw_per_racket: float = 0.0) -> dict:
    """Largest racket acceleration the servo allows at hover, with the numbers behind it.

    The body turns against the racket (``planning/yaw.py``): with the racket accelerating at q̈
    from rest, the yaw accelerates at ψ̈ = ``yaw_per_racket``·q̈ (−Φ'(q)), so the rotors need no
    yaw torque for it and the racket servo's torque I_j·q̈ (inverse dynamics with that yaw
    acceleration) is the limit: ``torque_fraction`` of the servo's torque, the rest left to its
    feedback. ``yaw_inertia`` is the yaw torque per unit racket acceleration a *fixed* yaw would
    need (what the rotors' authority ``yaw_authority``, the largest τ_z for which
    f = f_hover + τ_z·A⁺e₄ stays within the rotor range, would have to give: ``by_rotor_yaw_torque``
    is that old budget, reported for comparison). The whole-body check verifies the actual plan.
    """
    n = len(q)
    q_ddot = np.zeros((1, n))
    q_ddot[0, racket_joint] = 1.0
    zero = np.zeros((1, 3))
    shape = np.asarray(q)[None, :]
    result = model.inverse_dynamics(zero, zero, zero, zero, zero, 0.0, shape, np.zeros((1, n)),
                                    q_ddot)
    turning = model.inverse_dynamics(zero, zero, zero, zero, zero, 0.0, shape, np.zeros((1, n)),
                                     q_ddot, yaw_acceleration=float(yaw_per_racket))
    base = model.inverse_dynamics(zero, zero, zero, zero, zero, 0.0, shape, np.zeros((1, n)),
                                  np.zeros((1, n)))
    joint_inertia = abs(float(result.joint_torques[0, racket_joint]
                              - base.joint_torques[0, racket_joint]))
    yaw_inertia = abs(float(result.torque[0, 2] - base.torque[0, 2]))
    hover = np.asarray(model.hover_thrusts(q), dtype=float)
    yaw_authority = _yaw_authority(model, q, hover)
    joint = model.params["joints"][model.joint_names[racket_joint]]
    turning_inertia = abs(float(turning.joint_torques[0, racket_joint]
                                - base.joint_torques[0, racket_joint]))
    by_servo = (torque_fraction * float(joint["torque_max"]) / turning_inertia
                if turning_inertia > 0 else math.inf)
    by_rotors = 0.5 * yaw_authority / yaw_inertia if yaw_inertia > 0 else math.inf
    return {"acceleration": by_servo, "by_servo_torque": by_servo, "hover": hover,
            "by_rotor_yaw_torque": by_rotors, "joint_inertia": joint_inertia,
            "joint_inertia_turning": turning_inertia, "yaw_inertia": yaw_inertia,
            "yaw_authority": yaw_authority}


def _yaw_authority(model, q, hover) -> float:
    """The largest yaw torque τ_z for which f_hover + τ_z·A⁺e₄ stays inside the rotor range (read
    from ``model.params["rotor"]`` at each call: the model's thrust range may change)."""
    rotor = model.params["rotor"]
    f_min, f_max = float(rotor["thrust_min"]), float(rotor["thrust_max"])
    allocation = np.asarray(model.allocation(q), dtype=float)
    per_yaw = np.linalg.pinv(allocation)[:, 3]      # thrust change per N·m of yaw torque
    with np.errstate(divide="ignore"):
        up = np.where(per_yaw > 0, (f_max - hover) / per_yaw,
                      np.where(per_yaw < 0, (hover - f_min) / -per_yaw, np.inf))
        down = np.where(per_yaw > 0, (hover - f_min) / per_yaw,
                        np.where(per_yaw < 0, (f_max - hover) / -per_yaw, np.inf))
    return float(min(up.min(), down.min()))


class SetupStore:
    """The set-up one ``Planner`` keeps for its model (see the module docstring)."""

    def __init__(self, model):
        self.model = model
        self.workspaces = Workspaces()
        self._geometry: dict = {}
        self._coupling: dict = {}
        self._budget: dict = {}
        self._limits: dict = {}
        self._repr: dict = {}
        self._tables: dict = {}
        self._spot: dict = {}
        self._flyable: dict = {}
        self.setups: dict = {}       # ``selection._setup_key`` -> ``selection.Setup``
        self.base_setups: dict = {}  # the same key less the ball's position -> a ``Setup``
        self.verifiers: dict = {}    # id(recovery limits) -> (limits, racket–ball, model, values, verifier)
        self.status_names = None     # the census's (code, name) list, built on first use
        self.kernels: dict = {}      # ``hit_speed._kernel``'s hit-speed kernels
        self.swing_grids: dict = {}  # ``plan_swing_joint``'s speed grids

    def _thrust_range(self) -> tuple:
        rotor = self.model.params["rotor"]
        return float(rotor["thrust_min"]), float(rotor["thrust_max"])

    def geometry(self, q, racket_joint) -> RobotGeometry:
        """The shape's ``RobotGeometry``. Its closed forms turn the racket rigidly about its joint,
        so they hold for every racket angle: it is built at the model's default racket angle
        (one geometry per shape, whatever angle the racket starts at — a replanning robot's
        racket moves), and kept by the other joints' angles."""
        reference = np.array(q, dtype=float)
        default = self.model.params["model"].get("default_q")
        if default is not None and len(default) == len(reference):
            reference[racket_joint] = float(default[racket_joint])
        key = (tuple(np.round(reference, 12)), racket_joint)
        geometry = _recent(self._geometry, key)
        if geometry is None:
            geometry = RobotGeometry(self.model, reference, racket_joint)
            _bounded(self._geometry, 32)[key] = geometry
        return geometry

    def flyable(self, shapes: np.ndarray) -> np.ndarray:
        """``model.flyable(shapes)`` (booleans), kept per set of shapes and rotor thrust range."""
        key = (shapes.shape, tuple(shapes.ravel().tolist()), self._thrust_range())
        ok = _recent(self._flyable, key)
        if ok is None:
            ok = _bounded(self._flyable, 64)[key] = np.asarray(self.model.flyable(shapes))
        return ok

    def coupling(self, q, racket_joint) -> YawCoupling:
        """Φ of the shape (``planning/yaw.py``): it does not depend on the racket angle."""
        key = (tuple(np.round(q[np.arange(len(q)) != racket_joint], 12)), racket_joint)
        coupling = _recent(self._coupling, key)
        if coupling is None:
            coupling = YawCoupling.from_model(self.model, q, racket_joint)
            _bounded(self._coupling, 32)[key] = coupling
        return coupling

    def budget(self, q, racket_joint, torque_fraction: float, yaw_per_racket: float = 0.0) -> dict:
        """``racket_acceleration_budget``, kept per shape and rotor thrust range."""
        key = (tuple(np.round(q, 12)), racket_joint, float(torque_fraction),
               round(float(yaw_per_racket), 12), self._thrust_range())
        budget = _recent(self._budget, key)
        if budget is None:
            budget = racket_acceleration_budget(self.model, q, racket_joint, torque_fraction,
                                                yaw_per_racket)
            _bounded(self._budget, 64)[key] = budget
        return budget

    def limits(self, prim, **arguments):
        """``prim.Limits(**arguments)``, kept by the exact argument values (``Limits`` is
        immutable data)."""
        # the exact values as bytes (pickle is exact for floats and tells tuples from lists;
        # ≈ 20× faster than walking the nested tuples for the planner's dozen half-spaces)
        key = pickle.dumps(sorted(arguments.items()), protocol=5)
        limits = self._limits.get(key)
        if limits is None:
            if len(self._limits) > 64:
                self._limits.clear()
                self._repr.clear()
            limits = self._limits[key] = prim.Limits(**arguments)
        return limits

    def limits_repr(self, limits) -> str:
        text = self._repr.get(id(limits))
        if text is None or text[0] is not limits:
            text = _bounded(self._repr, 128)[id(limits)] = (limits, repr(limits))
        return text[1]

    def speed_table(self, q0_racket, pose, racket_limits, delay: float = 0.0) -> HitSpeedTable:
        """The racket's hit-speed table from rest at ``q0_racket``; ``delay`` (s): the swing
        starts that late (a moving racket braked first, ``racket_start``), so every needed time
        is that much longer."""
        key = (float(q0_racket), pose.hit_angle, pose.swing_direction, racket_limits, delay)
        table = _recent(self._tables, key)
        if table is None:
            table = HitSpeedTable(q0_racket, pose.hit_angle, pose.swing_direction, racket_limits)
            if delay:
                table.needed = np.ascontiguousarray(table.needed + delay)
            _bounded(self._tables, 64)[key] = table
        return table

    def spot_lever(self, geometry, pose) -> list:
        """∂s/∂q − ∂c/∂q at the pose's hit angle (``selection._sweet_spot_at_hit``) as a list."""
        key = (id(geometry), pose.hit_angle, *pose.lever.tolist())
        entry = _recent(self._spot, key)
        if entry is None or entry[0] is not geometry:
            entry = _bounded(self._spot, 64)[key] = (
                geometry, (pose.lever - cog_rate(geometry, pose.hit_angle)).tolist())
        return entry[1]

    def clear(self) -> None:
        """Forget everything (the next plan builds its set-up afresh)."""
        for table in (self._geometry, self._coupling, self._budget, self._limits, self._repr,
                      self._flyable,
                      self._tables, self._spot, self.setups, self.base_setups, self.verifiers,
                      self.kernels,
                      self.swing_grids):
            table.clear()
        self.workspaces.clear()
