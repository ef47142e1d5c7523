"""``PlannerState``: the robot's reference state at the moment a plan takes effect (plain data).

What the planner starts a plan from (issue 13 §3-4): the CoG's position, velocity and
acceleration (the approach primitive is a minimum-jerk quintic, so its start fixes these three;
the jerk is free at the start and so is not part of the state), the yaw with its rate and
acceleration, and the joints (angles, and the racket's rate; every other joint stays at rest in
its angle through the plan, the robot does not transform during a swing). ``time`` is the
absolute time (s, the clock of the ball's ``BallPrediction``) at which the plan starts; a plan's
own times run from 0 there.

For replanning, the state is sampled from the plan being flown at the moment the new plan takes
effect (``from_plan``): the new plan then starts exactly where the old one was, so the switch is
continuous in every quantity above.

Validation: every field is checked when the state is made; a bad one is a ``ValueError`` naming
the field (``state.position: ...``) and its value. ``yaw`` None lets the planner choose the start
yaw (a resting robot only: the rates must then be 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..primitives._validate import check_ranges, ranges_doc
from .problem import FASTEST, HARDEST, WORLD_RANGE, finite, vector3
from .problem import yaw as yaw_angle

_RATE = (-1e4, 1e4, "rad/s", "no servo or body turns 1600 times a second; the racket's 8 rad/s")
_SPIN_UP = (-1e6, 1e6, "rad/s^2", "1e4 rad/s within 10 ms")
#: PlannerState's plausible ranges (field: low, high, unit, reason); ``time`` is any finite clock
STATE_RANGES = {
    "position": WORLD_RANGE,
    "velocity": (-FASTEST, FASTEST, "m/s", "faster than a multirotor flies"),
    "acceleration": (-HARDEST, HARDEST, "m/s^2", "about 10 g"),
    "yaw_rate": _RATE, "racket_rate": _RATE, "yaw_acceleration": _SPIN_UP, "racket_acceleration": _SPIN_UP,
}


@dataclass(frozen=True)
class PlannerState:
    position: np.ndarray                                  # (3,) m, CoG
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))       # (3,) m/s
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))   # (3,) m/s²
    yaw: float | None = 0.0                               # rad (None: the planner chooses)
    yaw_rate: float = 0.0                                 # rad/s
    yaw_acceleration: float = 0.0                         # rad/s²
    joint_angles: np.ndarray | None = None                # (n,) rad; None: the model's default_q
    racket_rate: float = 0.0                              # rad/s, the racket joint's rate
    racket_acceleration: float = 0.0                      # rad/s²
    time: float = 0.0                                     # s, absolute start time of the plan

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "position", vector3("state.position", self.position))
        put(self, "velocity", vector3("state.velocity", self.velocity))
        put(self, "acceleration", vector3("state.acceleration", self.acceleration))
        if self.yaw is not None:
            put(self, "yaw", yaw_angle("state.yaw", self.yaw))
        for name in ("yaw_rate", "yaw_acceleration", "racket_rate", "racket_acceleration",
                     "time"):
            put(self, name, finite(f"state.{name}", getattr(self, name)))
        if self.yaw is None and (self.yaw_rate != 0.0 or self.yaw_acceleration != 0.0):
            raise ValueError("state.yaw: must be given with a nonzero yaw_rate or "
                             "yaw_acceleration (the planner chooses only a resting start yaw), "
                             "got None")
        if self.joint_angles is not None:
            from ..primitives._validate import as_float_array
            try:
                q = np.array(as_float_array("state.joint_angles", self.joint_angles),
                             dtype=float).reshape(-1)
            except ValueError as error:
                raise ValueError(f"state.joint_angles: {error}") from None
            if q.size == 0 or not np.all(np.isfinite(q)):
                raise ValueError(f"state.joint_angles: need finite angles, got {q.tolist()!r}")
            q.flags.writeable = False
            put(self, "joint_angles", q)
        check_ranges(self, STATE_RANGES, "state.")
        for name in ("position", "velocity", "acceleration"):
            getattr(self, name).flags.writeable = False

    @property
    def moving_racket(self) -> bool:
        return self.racket_rate != 0.0 or self.racket_acceleration != 0.0

    @classmethod
    def from_plan(cls, plan, t: float, start_time: float = 0.0) -> "PlannerState":
        """The reference state of ``plan`` (a feasible ``SwingPlan``) at its local time ``t``:
        CoG position, velocity and acceleration, yaw with rate and acceleration, the joint
        angles with the racket's, its rate and acceleration; ``time`` = ``start_time + t``
        (``start_time``: the absolute time at which ``plan`` started)."""
        t = finite("t", t)
        s = plan.sample(t)
        q = np.array(s.q, dtype=float)
        r = plan.racket_joint
        return cls(position=s.cog_position, velocity=s.cog_velocity,
                   acceleration=s.cog_acceleration, yaw=float(s.yaw),
                   yaw_rate=float(s.yaw_rate), yaw_acceleration=float(s.yaw_acceleration),
                   joint_angles=q, racket_rate=float(np.asarray(s.q_dot)[r]),
                   racket_acceleration=float(np.asarray(s.q_ddot)[r]),
                   time=finite("start_time", start_time) + t)


PlannerState.__doc__ = ("The start of a plan: CoG, yaw, joints and clock (module docstring)."
                        + ranges_doc(STATE_RANGES))
