"""The swing supervisor: abort to a safe hover when the flight says the swing will fail.

A robot that misses the ball is acceptable; one that crashes is not. Every control tick the
:class:`Supervisor` looks at what the controller sees and trips when

* the tracking error (the controller's CoG estimate against the reference's CoG) exceeds
  ``tracking_error_max`` (default 0.25 m) for ``persistence_s`` (20 ms), or
* the estimated tilt exceeds ``tilt_max_deg`` (default 35°) for ``persistence_s``, or
* the allocation has had to give up collective or roll/pitch thrust (``allocation``'s
  ``SATURATION_COLLECTIVE`` or worse: yaw alone does not count, its drag authority is exceeded by
  the ball's kick in every nominal swing) without a break for ``saturation_time_max`` (0.3 s), or
* the attitude error -- the angle between the desired and the estimated thrust axis (body z;
  the yaw error is left out: the ball's kick turns the robot about z in every swing, and the yaw
  loop is slow by design) -- exceeds ``attitude_error_max_deg`` (12°) for
  ``attitude_error_time`` (60 ms): a slow motor with a noisy estimate first shows as a roll/pitch
  loop that no longer follows.

Defaults, against the nominal swings (``aerialswing sweep``'s balls, seed 0; the campaign's
nominal row records each signal's largest value in the metrics, ``supervisor_max_*``): tracking
error ≤ 0.07 m, tilt ≤ 17°, attitude error ≤ 15° for at most 40 ms (at the hit), saturation of
collective or roll/pitch ≤ 0.15 s at a time. The thresholds sit 1.5-4x above those, and below
what the controller can still recover from (its position error clamp is 0.6 m, its feedback
tilt limit 40°).

Once tripped (it never un-trips), :meth:`hover_reference` gives the controller a hover at the
current CoG position (raised to at least ``safe_height``, default 1.0 m), the current yaw, level
(the hover reference has no acceleration: the controller levels the robot) and the joints held
where they are (the racket at rest), and the controller switches to ``safe_gains``
(:func:`safe_gains`: a softer attitude loop, and a horizontal position loop five times slower
than it: the two are one cascade, and with a faster position loop the hover rang for seconds
after an abort, ±20° at 3.4 rad/s). The reason and time go into the metrics (``aborted``,
``abort_reason``, ``abort_time_s``), with the largest value of each signal.

It lives in the control layer: it sees the state estimate, the reference and the controller's
outputs, never MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aerialswing.control.controller import ControllerGains
from aerialswing.control.reference import HoverReference
from aerialswing.primitives._validate import check_ranges, ranges_doc, real_in


def safe_gains() -> ControllerGains:
    """The abort hover's gains. Roll/pitch attitude ω_n = 6.3 rad/s (K_R 40, K_ω 11, ζ 0.87)
    instead of the swing's 12, yaw K_R 6, K_ω 4; vertical 3.5 rad/s (K_p 12, K_d 6) instead of
    5; horizontal position K_p 1.5, K_d 2.25, K_i 0.5 (ω_n 1.2 rad/s, ζ 0.92 on its own).

    Why the soft attitude loop: the swing's gains amplify the estimate's noise (position and
    velocity through K_p and K_d into 100 Hz steps of the desired tilt), and with a slow motor
    (60 ms) the stiff attitude loop turns them into a limit cycle at the thrust limits.

    Why the horizontal loop is five times slower than the attitude loop: the position loop sets
    the tilt the attitude loop must follow, and the hover reference has no jerk, so the desired
    body rate is zero and the attitude loop lags a moving desired tilt by ≈ 50° at 3 rad/s. The
    two loops are one 4th-order system (one axis, linearised: ÿ = g θ,
    θ̈ = K_R (θ_d − θ) − K_ω θ̇, θ_d = (K_p e + K_d ė + K_i ∫e) / g, with the motor lag).
    The earlier horizontal gains (K_p 6, K_d 3.5, K_i 2: ω_n 2.4 rad/s, ζ 0.71 taken on their
    own) put a pair of its poles at 3.4 rad/s with ζ 0.13: after an abort the hover rolled ±20°
    with a 1.9 s period and took ≈ 4 s to damp (``throw_jobs(20, 0)[18]``, docs/replanning.md
    §4 item 7). These gains put every pole at ζ ≥ 0.57, at a 20 ms and a 60 ms motor lag
    (``tests/control/test_control_supervisor.py``). K_i falls with K_p: with K_i 2 the integral's
    zero (K_i / K_p) sits inside the loop's bandwidth and rings on its own (ζ 0.12).

    Measured: that throw's abort hover is under 4.1° of tilt 1.5 s after the abort (19.7°
    before), and settles within 1.4° peak to peak (19°); under 5x the noise and 3x the lag the
    campaign's ball 5 hovers after its abort (as before), and with the attitude damping it had
    before (K_ω 9) it now does too (it fell with the earlier horizontal gains). The price: the
    robot drifts further before it stops (0.6 m against 0.44 m in that throw) and holds its
    point more softly (the integral removes a steady bias)."""
    return ControllerGains(position_p=np.array([1.5, 1.5, 12.0]), position_d=np.array([2.25, 2.25, 6.0]),
                           position_i=np.array([0.5, 0.5, 4.0]),
                           attitude_p=np.array([40.0, 40.0, 6.0]), attitude_d=np.array([11.0, 11.0, 4.0]))


@dataclass(frozen=True)
class SupervisorSettings:
    """Thresholds (module docstring); ``enabled=False`` only records the signals; ``safe_gains``
    the controller's gains in the abort hover (:func:`safe_gains`)."""

    enabled: bool = True
    tracking_error_max: float = 0.25     # m
    tilt_max_deg: float = 35.0           # deg
    saturation_time_max: float = 0.3     # s of uninterrupted saturation
    attitude_error_max_deg: float = 12.0  # deg between the desired and the estimated thrust axis
    attitude_error_time: float = 0.06    # s it must last
    # after the hit (the reference's phase is no longer "approach"): the ball's kick is expected
    recovery_attitude_error_max_deg: float = 20.0
    recovery_attitude_error_time: float = 0.1
    recovery_saturation_time_max: float = 0.6
    persistence_s: float = 0.02          # s a signal must stay beyond its threshold
    safe_height: float = 1.0             # m, lowest CoG height of the abort hover
    safe_gains: ControllerGains = field(default_factory=safe_gains)

    def __post_init__(self):
        if not isinstance(self.enabled, (bool, np.bool_)):   # "no" would be truthy: supervising
            raise ValueError(f"enabled must be True or False, got {self.enabled!r}")
        if not isinstance(self.safe_gains, ControllerGains):
            raise ValueError(f"safe_gains must be a ControllerGains, got {self.safe_gains!r}")
        for name in ("tracking_error_max", "tilt_max_deg", "saturation_time_max", "safe_height",
                     "attitude_error_max_deg", "attitude_error_time", "recovery_attitude_error_max_deg",
                     "recovery_attitude_error_time", "recovery_saturation_time_max"):
            real_in(name, getattr(self, name), "{name} must be a finite number > 0, got {value}",
                    low=0.0, low_open=True)
        real_in("persistence_s", self.persistence_s, "{name} must be a finite number >= 0, got {value}",
                low=0.0)
        if not 0 < self.tilt_max_deg < 90:
            raise ValueError(f"tilt_max_deg must be in (0, 90), got {self.tilt_max_deg!r}")
        check_ranges(self, SUPERVISOR_RANGES)


#: SupervisorSettings' plausible ranges (field: low, high, unit, reason); a threshold beyond them
#: never fires (``enabled=False`` says that)
_RUN = (0.0, 3600.0, "s", "longer than a run")
SUPERVISOR_RANGES = {
    "tracking_error_max": (0.0, 100.0, "m", "default 0.25 m"),
    "saturation_time_max": _RUN, "attitude_error_time": _RUN, "recovery_attitude_error_time": _RUN,
    "recovery_saturation_time_max": _RUN, "persistence_s": _RUN,
    "attitude_error_max_deg": (0.0, 180.0, "deg", "no two axes are further apart"),
    "recovery_attitude_error_max_deg": (0.0, 180.0, "deg", "no two axes are further apart"),
    "safe_height": (0.0, 1000.0, "m", "the abort hover's CoG height; default 1 m"),
}
SupervisorSettings.__doc__ += ranges_doc(SUPERVISOR_RANGES)


class Supervisor:
    """Watches one run (module docstring). Call :meth:`update` once per control tick."""

    def __init__(self, settings: SupervisorSettings | None = None, *, rate_hz: float = 500.0):
        self.settings = settings or SupervisorSettings()
        self.dt = 1.0 / float(rate_hz)
        self._cos_tilt = math.cos(math.radians(self.settings.tilt_max_deg))
        self.reset()

    def reset(self) -> None:
        self.aborted = False
        self.abort_reason: str | None = None
        self.abort_time: float | None = None
        self._over = {"tracking_error": 0.0, "tilt": 0.0}
        self._saturated_for = 0.0
        self._attitude_for = 0.0
        self.max_attitude_error_deg = 0.0
        self.max_attitude_run = 0.0
        self.max_tracking_error = 0.0
        self.max_tilt_deg = 0.0
        self.max_saturation_run = 0.0

    def update(self, time: float, cog_position, reference_cog, rotation, saturated: bool,
               desired_rotation=None, phase: str = "approach") -> bool:
        """Feed one tick: the controller's CoG estimate, the reference's CoG, the estimated
        rotation (3x3, body to world, or its row-major 9 floats), the saturation flag, the
        controller's desired rotation (the same forms; None: no attitude check) and the
        reference's phase (after "approach" the ``recovery_*`` thresholds apply). Returns True on
        the tick that trips it."""
        s = self.settings
        px, py, pz = (float(x) for x in cog_position)
        rx, ry, rz = (float(x) for x in reference_cog)
        error = math.sqrt((px - rx) ** 2 + (py - ry) ** 2 + (pz - rz) ** 2)
        r = np.asarray(rotation, dtype=float).reshape(-1)
        r22 = float(r[8])
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, r22))))
        self._saturated_for = self._saturated_for + self.dt if saturated else 0.0
        att = 0.0
        if desired_rotation is not None:   # the thrust axes' angle: z_d . z (the third columns)
            rd = np.asarray(desired_rotation, dtype=float).reshape(-1)
            c = float(rd[2] * r[2] + rd[5] * r[5] + rd[8] * r[8])
            att = math.degrees(math.acos(max(-1.0, min(1.0, c))))
        before_hit = phase == "approach"
        att_max = s.attitude_error_max_deg if before_hit else s.recovery_attitude_error_max_deg
        att_time = s.attitude_error_time if before_hit else s.recovery_attitude_error_time
        sat_time = s.saturation_time_max if before_hit else s.recovery_saturation_time_max
        self._attitude_for = self._attitude_for + self.dt if att > att_max else 0.0
        self.max_attitude_error_deg = max(self.max_attitude_error_deg, att)
        self.max_attitude_run = max(self.max_attitude_run, self._attitude_for)
        self.max_tracking_error = max(self.max_tracking_error, error)
        self.max_tilt_deg = max(self.max_tilt_deg, tilt)
        self.max_saturation_run = max(self.max_saturation_run, self._saturated_for)
        if self.aborted or not s.enabled:
            return False
        reason = None
        for key, beyond in (("tracking_error", error > s.tracking_error_max), ("tilt", r22 < self._cos_tilt)):
            self._over[key] = self._over[key] + self.dt if beyond else 0.0
            if beyond and self._over[key] >= s.persistence_s - 1e-12 and reason is None:
                reason = key
        if reason is None and self._saturated_for >= sat_time - 1e-12:
            reason = "saturation"
        if reason is None and self._attitude_for >= att_time - 1e-12:
            reason = "attitude_error"
        if reason is None:
            return False
        self.aborted, self.abort_reason, self.abort_time = True, reason, float(time)
        return True

    def hover_reference(self, model, cog_position, yaw: float, q) -> HoverReference:
        """The safe hover: the current CoG raised to ``safe_height``, yaw held, joints held at
        ``q`` (clamped to the model's limits when it has them), the model's hover thrusts as
        feed-forward."""
        target = np.array(cog_position, dtype=float).reshape(3)
        target[2] = max(target[2], self.settings.safe_height)
        q = np.asarray(q, dtype=float)
        lo, hi = getattr(model, "joint_position_min", None), getattr(model, "joint_position_max", None)
        if lo is not None and hi is not None:
            q = np.clip(q, lo, hi)
        return HoverReference(model, target, float(yaw), q)

    def metrics(self) -> dict:
        return {"aborted": bool(self.aborted), "abort_reason": self.abort_reason,
                "abort_time_s": self.abort_time,
                "supervisor_max_tracking_error_m": float(self.max_tracking_error),
                "supervisor_max_tilt_deg": float(self.max_tilt_deg),
                "supervisor_max_saturation_run_s": float(self.max_saturation_run),
                "supervisor_max_attitude_error_deg": float(self.max_attitude_error_deg),
                "supervisor_max_attitude_error_run_s": float(self.max_attitude_run)}
