"""What a robot parameter file may hold (docs/robot.md, "How it is verified"): the tables and keys
the loader knows, and the plausible range of each physical number.

Keys: every table's keys are listed here; one the loader does not know is refused with the known
ones, since a typo (``thrust_maxx``) would otherwise leave the default in place without a word.

Ranges: type and sign are checked where a number is read (``params._number``); these bounds
catch numbers that are finite and of the right sign but no multilink aerial robot's, most often
a unit slip (grams as kilograms, millimetres as metres, mV as V). Each bound is wide (a decade
or more beyond any multirotor of Hydrus's class: 0.6 m links, 4 kg, 20 N rotors) and has its
reason beside it; a bound is an error, not a clamp.
"""

from __future__ import annotations

import difflib

from ..primitives._validate import in_range

ROTOR_SHARED = ("thrust_min", "thrust_max", "drag_ratio", "motor_time_constant")
ROTOR_FIELDS = ("frame", "link", "position", "axis", "spin")
JOINT_FIELDS = ("position_min", "position_max", "velocity_max", "torque_max")

#: Each table's known keys ("rotors": each [[rotors]] table; "joints.*": each [joints.NAME]).
TABLE_KEYS = {
    "model": ("urdf", "base_link", "imu_link", "gravity", "default_q", "allocation_length",
              "singular_tolerance"),
    "rotor": ROTOR_SHARED,
    "battery": ("voltage", "table_voltage", "table_thrust_max"),
    "flyable": ("fc_rp_min", "fc_t_min"),
    "rotors": ROTOR_FIELDS + ("thrust_min", "thrust_max"),
    "joints": (),            # its keys are the URDF's movable joints (checked by the loader)
    "joints.*": JOINT_FIELDS + ("servo_time_constant",),
    "racket": ("link", "joint", "length", "head_center", "head_radius", "sweet_spot", "face_normal"),
    "contact": ("exclude",),
}

#: kind -> (lowest, highest, unit, why). The lower bounds of lengths, thrusts and times are the
#: sign checks of the reader (> 0 or >= 0); only gravity has a plausible floor of its own.
RANGES = {
    # Earth 9.81; the Moon 1.62, Jupiter 24.8: outside [0.1, 100] is a unit slip (cm/s² is 980.7)
    "gravity": (0.1, 100.0, "m/s^2", "no body a multirotor flies on"),
    # per rotor: Hydrus 20 N; the largest multirotor propellers lift a few hundred N each
    "thrust": (0.0, 1000.0, "N", "no multirotor rotor lifts 100 kg; grams-force as N?"),
    # yaw torque per newton of thrust: drag/lift (< 0.1) times the propeller radius (< 1 m)
    "drag_ratio": (0.0, 1.0, "m", "no propeller's drag torque per thrust"),
    # a first-order lag of a second or more cannot stabilise a multirotor (ms as s?)
    "time_constant": (0.0, 1.0, "s", "too slow to fly a swing of ~1 s"),
    # lengths and coordinates in a link frame: Hydrus's links are 0.6 m, the racket 0.68 m
    "length": (0.0, 10.0, "m", "no link or racket of a flying robot; millimetres as metres?"),
    "coordinate": (-10.0, 10.0, "m", "no link or racket of a flying robot; millimetres as metres?"),
    # LiPo packs: 3.7 V a cell, flying robots carry 1 to ~30 cells
    "voltage": (0.0, 1000.0, "V", "no flying robot's battery; mV as V?"),
    # URDF link masses: Hydrus's are 0.06 to 0.6 kg, the whole robot 4 kg
    "mass": (0.0, 100.0, "kg", "no link of a flying robot; grams as kilograms?"),
    # principal moments: at most mass 100 kg times (5 m)^2 by the bounds above
    "inertia": (0.0, 2500.0, "kg m^2", "beyond a 100 kg link 10 m long"),
}


def check_range(kind: str, value: float, where: str) -> float:
    """``value`` when it lies in ``RANGES[kind]``, else a ValueError naming ``where`` (the field),
    the range with its reason and the value (``primitives._validate.in_range``, the settings'
    rule)."""
    return in_range(where, value, RANGES[kind])


def _unknown(keys, known, where: str, what: str) -> None:
    extra = [k for k in keys if k not in known]
    if extra:
        close = difflib.get_close_matches(extra[0], known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"{where}: unknown {what} {extra[0]!r} (known: {', '.join(known)}){hint}")


def check_keys(p: dict, where: str) -> None:
    """ValueError naming the first table or key of ``p`` that :data:`TABLE_KEYS` does not list
    (``p``: a parameter dict whose known tables have been checked to be tables)."""
    _unknown(p, [k for k in TABLE_KEYS if "." not in k], where, "top-level table or key")
    for name in ("model", "rotor", "battery", "flyable", "racket", "contact"):
        _unknown(p.get(name) or {}, TABLE_KEYS[name], f"{where} [{name}]", "key")
    for i, rotor in enumerate(p.get("rotors", [])):
        _unknown(rotor, TABLE_KEYS["rotors"], f"{where} [[rotors]] #{i + 1}", "key")
    for name, joint in p.get("joints", {}).items():
        _unknown(joint, TABLE_KEYS["joints.*"], f"{where} [joints.{name}]", "key")
