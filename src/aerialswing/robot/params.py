"""The robot's parameter file (TOML beside the URDF): reading, validation, overrides.

The parameter file carries what URDF has no element for (rotor thrust range, yaw drag ratio, spin
signs, motor time constant, servo limits, racket sweet spot and face normal); the layout is the
commented ``data/hydrus/hydrus.toml``. :func:`read_params` reads the file; :func:`validate` returns
plain data (dicts, lists, floats) with every field present and checked, no key unknown and every
physical number in its plausible range (``params_schema``); :func:`apply_overrides` applies the
keyword overrides of :func:`aerialswing.robot.load_hydrus`.
"""

from __future__ import annotations

import copy
import hashlib
import math
import os
import tempfile
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from ..primitives._validate import real_scalar, show
from .params_schema import JOINT_FIELDS, ROTOR_FIELDS, ROTOR_SHARED, check_keys, check_range

#: Keyword overrides accepted by ``load_hydrus`` (besides ``racket`` and ``joints``): name -> (section, key)
OVERRIDES = {
    "thrust_min": ("rotor", "thrust_min"),
    "thrust_max": ("rotor", "thrust_max"),
    "drag_ratio": ("rotor", "drag_ratio"),
    "motor_time_constant": ("rotor", "motor_time_constant"),
    "gravity": ("model", "gravity"),
    "battery_voltage": ("battery", "voltage"),
    "default_q": ("model", "default_q"),
    "sweet_spot": ("racket", "sweet_spot"),
    "face_normal": ("racket", "face_normal"),
    "racket_position_min": ("joints.racket_joint", "position_min"),
    "racket_position_max": ("joints.racket_joint", "position_max"),
    "racket_velocity_max": ("joints.racket_joint", "velocity_max"),
    "racket_torque_max": ("joints.racket_joint", "torque_max"),
}


def _bad(where: str, what: str) -> ValueError:
    return ValueError(f"{where}: {what}")


def _number(value: Any, where: str, *, positive: bool = False, nonneg: bool = False,
            plausible: str | None = None) -> float:
    """A finite number (> 0 with ``positive``, >= 0 with ``nonneg``, inside
    ``params_schema.RANGES[plausible]``), or ValueError naming ``where``."""
    x = real_scalar(value)   # TOML integers are unbounded: one too large for a float is inf here
    if x is None:
        raise _bad(where, f"expected a number, got {value!r}")
    if not math.isfinite(x):
        raise _bad(where, f"expected a finite number, got {show(value)}")
    if positive and not x > 0:
        raise _bad(where, f"expected a positive number, got {value!r}")
    if nonneg and x < 0:
        raise _bad(where, f"expected a number >= 0, got {value!r}")
    return x if plausible is None else check_range(plausible, x, where)


def _vector(value: Any, where: str, n: int = 3, plausible: str | None = None) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise _bad(where, f"expected a list of {n} numbers, got {value!r}")
    return [_number(x, f"{where}[{i}]", plausible=plausible) for i, x in enumerate(value)]


def read_params(params_path: str | Path) -> dict:
    """Read a parameter TOML file into plain data (not yet checked against a URDF)."""
    path = Path(params_path)
    if not path.is_file():
        raise ValueError(f"params_path: no such file {str(path)!r}")
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:   # TOML is UTF-8 text
        raise ValueError(f"params_path: {str(path)!r} is not valid TOML: {exc}") from exc


def read_urdf(urdf_path: str | Path) -> ET.Element:
    """The URDF's root element; ValueError naming the file when it is no well-formed XML."""
    try:
        return ET.parse(urdf_path).getroot()
    except (ET.ParseError, UnicodeDecodeError) as exc:
        raise ValueError(f"urdf_path: {str(urdf_path)!r} is not well-formed XML: {exc}") from exc


def _urdf_number(element: ET.Element, attr: str, where: str, default: str | None = None) -> float:
    text = element.get(attr, default)
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{where} {attr}: expected a number, got {text!r}") from None


def _urdf_triple(element: ET.Element | None, attr: str, where: str) -> list[float]:
    """Three finite numbers from ``attr`` (absent element or attribute: zeros, URDF's default)."""
    text = "0 0 0" if element is None else element.get(attr, "0 0 0")
    try:
        values = [float(x) for x in text.split()]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(x) for x in values):
        raise ValueError(f"{where} {attr}: expected three finite numbers, got {text!r}")
    return values


def urdf_joint_limits(urdf_path: str | Path) -> dict[str, dict[str, float]]:
    """The <limit> of every revolute/prismatic joint of a URDF, in the parameter file's field names
    (checked: lower below upper, velocity and effort >= 0, none NaN)."""
    root = read_urdf(urdf_path)
    out = {}
    for joint in root.iter("joint"):
        if joint.get("type") in ("revolute", "prismatic"):
            w = f"urdf_path {str(urdf_path)!r} joint {joint.get('name')!r}"
            axis_el = joint.find("axis")   # absent: URDF's default (1, 0, 0)
            if axis_el is not None and not any(_urdf_triple(axis_el, "xyz", f"{w} <axis>")):
                raise ValueError(f"{w} <axis> xyz: must not be zero, got {axis_el.get('xyz')!r}")
            lim = joint.find("limit")
            if lim is None:
                continue
            w = f"{w} <limit>"
            got = {key: _urdf_number(lim, attr, w, default) for key, attr, default in (
                ("position_min", "lower", "-inf"), ("position_max", "upper", "inf"),
                ("velocity_max", "velocity", "inf"), ("torque_max", "effort", "inf"))}
            if not got["position_min"] < got["position_max"]:
                raise ValueError(f"{w}: lower {got['position_min']!r} must be below upper {got['position_max']!r}")
            for key, attr in (("velocity_max", "velocity"), ("torque_max", "effort")):
                if not got[key] >= 0:
                    raise ValueError(f"{w} {attr}: expected a number >= 0, got {got[key]!r}")
            out[joint.get("name")] = got
    return out


def check_urdf_inertials(urdf_path: str | Path) -> None:
    """Every link's <inertial>: a finite mass >= 0 and a finite, symmetric positive definite
    inertia whose principal moments satisfy the triangle inequality (A + B >= C, what a rigid
    body has; MuJoCo refuses the others). A link with mass and inertia all zero (a massless
    frame) passes. Needed because the URDF reader drops an unreadable <inertial> silently (a mass
    of "nan" made the link massless) and takes any inertia matrix."""
    for link in read_urdf(urdf_path).iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        w = f"urdf_path {str(urdf_path)!r} link {link.get('name')!r}"
        mass_el, inertia_el = inertial.find("mass"), inertial.find("inertia")
        if mass_el is None or inertia_el is None:
            raise ValueError(f"{w} <inertial>: needs a <mass> and an <inertia>")
        for attr in ("xyz", "rpy"):   # an unreadable <origin> made the reader drop the inertial too
            _urdf_triple(inertial.find("origin"), attr, f"{w} <inertial> <origin>")
        mass = _urdf_number(mass_el, "value", f"{w} <mass>")
        if not (math.isfinite(mass) and mass >= 0):
            raise ValueError(f"{w} <mass> value: expected a finite number >= 0, got {mass!r}")
        check_range("mass", mass, f"{w} <mass> value")
        i = {a: _urdf_number(inertia_el, a, f"{w} <inertia>") for a in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        text = " ".join(f"{a}={v!r}" for a, v in i.items())
        if not all(math.isfinite(v) for v in i.values()):
            raise ValueError(f"{w} <inertia>: expected finite numbers, got {text}")
        if mass == 0 and not any(i.values()):
            continue
        matrix = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                           [i["ixz"], i["iyz"], i["izz"]]])
        moments = np.linalg.eigvalsh(matrix)
        if not (moments[0] > 0 and moments[0] + moments[1] >= moments[2] * (1 - 1e-9)):
            raise ValueError(f"{w} <inertia>: not a rigid body's inertia (principal moments "
                             f"{moments.tolist()}: need all > 0 and A + B >= C), got {text}")
        check_range("inertia", float(moments[2]), f"{w} <inertia> largest principal moment")


def validate(raw: dict, joint_names: list[str], urdf_limits: dict, where: str = "params") -> dict:
    """Check a parameter dict and fill defaults; return a normalised deep copy.

    ``joint_names``: the model's movable joints (URDF order); ``urdf_limits``: their URDF limits,
    used where the parameter file gives none for a joint.
    """
    p = copy.deepcopy(raw)
    for name in ("model", "joints", "racket", "contact"):   # optional tables; a value there is no table
        if name in p and not isinstance(p[name], dict):
            raise _bad(where, f"[{name}] must be a table, got {p[name]!r}")
    model = p.setdefault("model", {})
    model["gravity"] = _number(model.get("gravity", 9.80665), f"{where} [model] gravity", positive=True,
                               plausible="gravity")
    rotor = _rotor_table(p, where)
    _rotors_tables(p, rotor, where)
    _joints_tables(p, joint_names, urdf_limits, where)
    _model_options(model, where)
    q0 = model.get("default_q", [0.0] * len(joint_names))
    model["default_q"] = _vector(q0, f"{where} [model] default_q", len(joint_names))
    _racket_table(p, joint_names, where)
    _contact_table(p, where)
    check_keys(p, where)   # last: the other checks' messages are the more specific ones
    return p


def _contact_table(p: dict, where: str) -> None:
    """``[contact] exclude``: link pairs whose contacts the simulator would drop. It has none to
    drop — the robot's geoms do not collide with each other (``contype`` 2 / ``conaffinity`` 1,
    ``sim.ball``) — so a non-empty list would be silently ignored: it is refused instead."""
    contact = p.setdefault("contact", {})
    if not isinstance(contact, dict):
        raise _bad(f"{where} [contact]", f"must be a table, got {contact!r:.60}")
    exclude = contact.setdefault("exclude", [])
    if exclude != []:
        raise _bad(f"{where} [contact] exclude", f"must be empty: the simulator has no contacts "
                   f"between the robot's own links to exclude, got {exclude!r:.80}")


def _model_options(model: dict, where: str) -> None:
    """[model]'s optional names and numbers, checked in place (the model applies their defaults)."""
    for key in ("base_link", "imu_link", "urdf"):
        if key in model and (not isinstance(model[key], str) or not model[key]):
            raise _bad(f"{where} [model] {key}", f"expected a name, got {model[key]!r}")
    if "allocation_length" in model:
        model["allocation_length"] = _number(model["allocation_length"], f"{where} [model] allocation_length",
                                             positive=True, plausible="length")
    if "singular_tolerance" in model:   # allocation conditions lie in [0, 1]: 1 or more refuses every shape
        tol = _number(model["singular_tolerance"], f"{where} [model] singular_tolerance", nonneg=True)
        if not tol < 1:
            raise _bad(f"{where} [model] singular_tolerance", f"expected a number below 1, got {tol!r}")
        model["singular_tolerance"] = tol


def _rotor_table(p: dict, where: str) -> dict:
    """[rotor] (shared rotor parameters), [battery] and [flyable], checked in place; the [rotor] table."""
    rotor = p.get("rotor")
    if not isinstance(rotor, dict):
        raise _bad(where, "missing table [rotor] (thrust_min, thrust_max, drag_ratio, motor_time_constant)")
    _battery(p, where)
    flyable = p.setdefault("flyable", {})
    if not isinstance(flyable, dict):
        raise _bad(where, f"[flyable] must be a table, got {flyable!r}")
    for key in ("fc_rp_min", "fc_t_min"):   # absent: that measure is not tested
        flyable[key] = _number(flyable.get(key, 0.0), f"{where} [flyable] {key}", nonneg=True)
    for key in ROTOR_SHARED:
        if key not in rotor:
            raise _bad(f"{where} [rotor]", f"missing rotor parameter {key!r}")
    rotor["thrust_min"] = _number(rotor["thrust_min"], f"{where} [rotor] thrust_min", nonneg=True,
                                  plausible="thrust")
    rotor["thrust_max"] = _number(rotor["thrust_max"], f"{where} [rotor] thrust_max", positive=True,
                                  plausible="thrust")
    if rotor["thrust_max"] <= rotor["thrust_min"]:
        raise _bad(f"{where} [rotor]", f"thrust_max {rotor['thrust_max']} must exceed thrust_min {rotor['thrust_min']}")
    # positive: with no drag torque the rotors cannot yaw the robot (every shape's allocation is singular)
    rotor["drag_ratio"] = _number(rotor["drag_ratio"], f"{where} [rotor] drag_ratio", positive=True,
                                  plausible="drag_ratio")
    rotor["motor_time_constant"] = _number(rotor["motor_time_constant"], f"{where} [rotor] motor_time_constant",
                                           nonneg=True, plausible="time_constant")
    return rotor


def _rotors_tables(p: dict, rotor: dict, where: str) -> None:
    """[[rotors]]: one table per rotor, checked in place (per-rotor thrust range from [rotor])."""
    rotors = p.get("rotors")
    if not isinstance(rotors, list) or not rotors:
        raise _bad(where, "missing [[rotors]] tables (one per rotor: frame, link, position, axis, spin)")
    if len(rotors) < 4:   # the allocation (thrust, 3 torques) x N has rank <= N: no hover with fewer
        raise _bad(where, f"{len(rotors)} [[rotors]] tables: a multirotor needs at least 4 to control "
                          "its thrust and three torques")
    for i, r in enumerate(rotors):
        w = f"{where} [[rotors]] #{i + 1}"
        if not isinstance(r, dict):
            raise _bad(w, f"expected a table, got {r!r}")
        for key in ROTOR_FIELDS:
            if key not in r:
                raise _bad(w, f"missing rotor parameter {key!r}")
        for key in ("frame", "link"):
            if not isinstance(r[key], str) or not r[key]:
                raise _bad(w, f"{key} must be a link name, got {r[key]!r}")
        r["position"] = _vector(r["position"], f"{w} position", plausible="coordinate")
        r["axis"] = _vector(r["axis"], f"{w} axis")
        norm = math.sqrt(sum(x * x for x in r["axis"]))
        if abs(norm - 1.0) > 1e-9:
            raise _bad(f"{w} axis", f"must be a unit vector, has norm {norm}")
        if r["spin"] not in (-1, 1) or isinstance(r["spin"], bool):
            raise _bad(f"{w} spin", f"must be +1 or -1, got {r['spin']!r}")
        r["spin"] = int(r["spin"])
        for key in ("thrust_min", "thrust_max"):  # optional per-rotor range, defaults to [rotor]
            r[key] = _number(r.get(key, rotor[key]), f"{w} {key}", nonneg=True, plausible="thrust")
        if not r["thrust_max"] > r["thrust_min"]:
            raise _bad(w, f"thrust_max {r['thrust_max']} must exceed thrust_min {r['thrust_min']}")
    frames = [r["frame"] for r in rotors]
    twice = sorted({f for f in frames if frames.count(f) > 1})
    if twice:   # two thrusts at one hub would be a different robot from the URDF's
        raise _bad(f"{where} [[rotors]]", f"frame {twice[0]!r} is named by more than one rotor")


def _joints_tables(p: dict, joint_names: list[str], urdf_limits: dict, where: str) -> None:
    """[joints.NAME] for every movable joint, the URDF's limits where the file gives none."""
    joints = p.setdefault("joints", {})
    for name in joints:
        if name not in joint_names:
            raise _bad(f"{where} [joints.{name}]", f"no such movable joint in the URDF (joints: {joint_names})")
    for name in joint_names:
        j = joints.setdefault(name, {})
        w = f"{where} [joints.{name}]"
        if not isinstance(j, dict):
            raise _bad(w, f"must be a table, got {j!r}")
        for key in JOINT_FIELDS:
            if key not in j:
                if name in urdf_limits:
                    j[key] = urdf_limits[name][key]
                else:
                    raise _bad(w, f"missing {key!r} and the URDF gives no <limit>")
            x = real_scalar(j[key])   # +-inf allowed: an unlimited joint (the URDF's default)
            if x is None or math.isnan(x) or (isinstance(j[key], int) and math.isinf(x)):
                raise _bad(w, f"{key}: expected a number, got {show(j[key])}")
            j[key] = x
            _agrees_with_urdf(j[key], urdf_limits.get(name, {}).get(key), f"{w} {key}")
        if not j["position_min"] < j["position_max"]:
            raise _bad(w, f"position_min {j['position_min']} must be below position_max {j['position_max']}")
        if not (j["velocity_max"] > 0 and j["torque_max"] > 0):
            raise _bad(w, "velocity_max and torque_max must be positive")
        if "servo_time_constant" in j:   # optional: the simulator's first-order servo (w = 1 / tau)
            j["servo_time_constant"] = _number(j["servo_time_constant"], f"{w} servo_time_constant", positive=True,
                                               plausible="time_constant")


def _agrees_with_urdf(value: float, urdf_value: float | None, where: str) -> None:
    """A parameter-file limit must be the URDF's <limit> (the simulator's joint range is the
    URDF's; the planner's is this file's), up to the URDF's 10 printed digits."""
    if urdf_value is not None and not abs(value - urdf_value) <= 1e-8 * max(1.0, abs(urdf_value)):
        raise _bad(where, f"{value!r} disagrees with the URDF's <limit> ({urdf_value!r}); give the same value")


def _racket_table(p: dict, joint_names: list[str], where: str) -> None:
    """[racket] (optional): link, joint, sweet spot, unit face normal."""
    racket = p.get("racket")
    if racket is not None:
        w = f"{where} [racket]"
        for key in ("link", "joint", "sweet_spot", "face_normal"):
            if key not in racket:
                raise _bad(w, f"missing racket parameter {key!r}")
        if not isinstance(racket["link"], str) or not racket["link"]:
            raise _bad(w, f"link must be a link name, got {racket['link']!r}")
        if racket["joint"] not in joint_names:
            raise _bad(w, f"joint {racket['joint']!r} is not a movable joint of the URDF")
        racket["sweet_spot"] = _vector(racket["sweet_spot"], f"{w} sweet_spot", plausible="coordinate")
        _racket_geometry(racket, w)
        racket["face_normal"] = _vector(racket["face_normal"], f"{w} face_normal")
        norm = math.sqrt(sum(x * x for x in racket["face_normal"]))
        if abs(norm - 1.0) > 1e-9:
            raise _bad(f"{w} face_normal", f"must be a unit vector, has norm {norm}")


def _racket_geometry(racket: dict, w: str) -> None:
    """[racket] length and head_center (the planner's reach and the simulator's strings need
    them), head_radius (optional, 0: the strings are the sweet spot alone), checked in place."""
    for key in ("length", "head_center"):
        if key not in racket:
            raise _bad(w, f"missing racket parameter {key!r}")
    racket["length"] = _number(racket["length"], f"{w} length", positive=True, plausible="length")
    racket["head_center"] = _vector(racket["head_center"], f"{w} head_center", plausible="coordinate")
    if "head_radius" in racket:
        racket["head_radius"] = _number(racket["head_radius"], f"{w} head_radius", nonneg=True,
                                        plausible="length")


def battery_thrust_max(battery: dict, where: str = "params [battery]") -> float:
    """The rotors' largest thrust at ``battery["voltage"]``: linear interpolation of the motor
    table (``table_voltage`` V, increasing, against ``table_thrust_max`` N). A voltage outside the
    table is refused, never extrapolated: the table is all that is known of the motors."""
    volts = battery.get("table_voltage")
    thrust = battery.get("table_thrust_max")
    if not isinstance(volts, list) or not isinstance(thrust, list) or len(volts) != len(thrust) or len(volts) < 2:
        raise _bad(where, "table_voltage and table_thrust_max must be lists of the same length (>= 2), "
                          f"got {volts!r} and {thrust!r}")
    volts = [_number(v, f"{where} table_voltage[{i}]", positive=True, plausible="voltage")
             for i, v in enumerate(volts)]
    thrust = [_number(f, f"{where} table_thrust_max[{i}]", positive=True, plausible="thrust")
              for i, f in enumerate(thrust)]
    if any(b <= a for a, b in zip(volts, volts[1:])):
        raise _bad(where, f"table_voltage must be strictly increasing, got {volts}")
    v = battery.get("voltage")
    name = "battery_voltage" if where.endswith("[battery]") else f"{where} voltage"
    volts_given = real_scalar(v)   # an int too large for a float is not a voltage either
    if volts_given is None or not math.isfinite(volts_given):
        raise ValueError(f"{name}: expected a finite number of volts, got {show(v)}")
    v = volts_given
    if not volts[0] <= v <= volts[-1]:
        raise ValueError(f"{name}: {v!r} V is outside the motor table's {volts[0]!r} .. {volts[-1]!r} V")
    k = 0
    while k < len(volts) - 2 and v > volts[k + 1]:
        k += 1
    s = (v - volts[k]) / (volts[k + 1] - volts[k])
    return thrust[k] + s * (thrust[k + 1] - thrust[k])


def _battery(p: dict, where: str) -> None:
    """[battery] (optional): sets [rotor] thrust_max from the motor table at ``voltage``; a
    thrust_max also given in [rotor] must agree with it."""
    battery = p.get("battery")
    if battery is None:
        return
    if not isinstance(battery, dict):
        raise _bad(where, f"[battery] must be a table, got {battery!r}")
    f_max = battery_thrust_max(battery, f"{where} [battery]")
    battery["voltage"] = float(battery["voltage"])
    rotor = p["rotor"]
    given = rotor.get("thrust_max")
    if given is not None and not (isinstance(given, (int, float)) and abs(float(given) - f_max) <= 1e-9 * f_max):
        raise _bad(f"{where} [rotor] thrust_max",
                   f"{given!r} N disagrees with the motor table at {battery['voltage']!r} V ({f_max!r} N); "
                   "give one of them")
    rotor["thrust_max"] = f_max


def apply_overrides(raw: dict, overrides: dict) -> tuple[dict, bool]:
    """Apply ``load_hydrus`` keyword overrides to raw parameters; return (params, racket_kept).

    ``racket=False`` drops the racket; ``joints={name: {field: value}}`` changes servo limits; the
    names of :data:`OVERRIDES` change single fields.
    """
    p = copy.deepcopy(raw)
    racket = overrides.pop("racket", True)
    if not isinstance(racket, bool):
        raise ValueError(f"racket: expected True or False, got {racket!r}")
    joints = overrides.pop("joints", None)
    if joints is not None:
        if not isinstance(joints, dict):
            raise ValueError(f"joints: expected {{joint name: {{field: value}}}}, got {joints!r}")
        for name, fields in joints.items():
            if not isinstance(fields, dict) or any(k not in JOINT_FIELDS for k in fields):
                raise ValueError(f"joints[{name!r}]: expected fields among {JOINT_FIELDS}, got {fields!r}")
            p.setdefault("joints", {}).setdefault(name, {}).update(fields)
    if "thrust_max" in overrides and "battery_voltage" in overrides:
        raise ValueError("battery_voltage: give it or thrust_max, not both (the battery sets thrust_max)")
    if "thrust_max" in overrides:        # an explicit thrust_max replaces the motor table
        p.pop("battery", None)
    for key, value in overrides.items():
        if key not in OVERRIDES:
            raise ValueError(f"{key}: unknown override (known: racket, joints, {', '.join(OVERRIDES)})")
        section, field = OVERRIDES[key]
        table = p
        for part in section.split("."):
            table = table.setdefault(part, {})
        table[field] = list(value) if isinstance(value, tuple) else value
    if "battery_voltage" in overrides and isinstance(p.get("battery"), dict):
        p["rotor"]["thrust_max"] = battery_thrust_max(p["battery"])
    if not racket:
        rk = p.pop("racket", None)
        if rk is not None:
            p.get("joints", {}).pop(rk.get("joint", "racket_joint"), None)
            q0 = p.get("model", {}).get("default_q")
            if isinstance(q0, list) and q0:
                p["model"]["default_q"] = q0[:-1]
    return p, racket


def write_derived(urdf_path: Path, params: dict, drop_racket: dict | None, params_name: str) -> tuple[Path, Path]:
    """A URDF and parameter file consistent with ``params``: joint limits rewritten, racket removed.

    Written once per content into the temporary directory (``aerialswing-robot/<hash>/``), so that
    ``model.urdf_path`` and ``model.params_path`` always describe the model they came with.
    """
    root = read_urdf(urdf_path)
    if drop_racket is not None:
        for joint in list(root.findall("joint")):
            if joint.get("name") == drop_racket.get("joint", "racket_joint"):
                child = joint.find("child").get("link")
                root.remove(joint)
                _remove_subtree(root, child)
    for joint in root.findall("joint"):
        lim = params.get("joints", {}).get(joint.get("name"))
        el = joint.find("limit")
        if lim is not None and el is not None:
            for key, attr in (("position_min", "lower"), ("position_max", "upper"),
                              ("velocity_max", "velocity"), ("torque_max", "effort")):
                if key in lim:
                    el.set(attr, repr(float(lim[key])))
    urdf_text = '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    params = copy.deepcopy(params)
    params.setdefault("model", {})["urdf"] = urdf_path.name
    params_text = dump_toml(params)
    digest = hashlib.sha256((urdf_text + params_text).encode()).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / "aerialswing-robot" / digest
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, text in ((urdf_path.name, urdf_text), (params_name, params_text)):
        path = folder / name
        if not path.exists() or path.read_text() != text:
            tmp = folder / f"{name}.{os.getpid()}.tmp"
            tmp.write_text(text)
            tmp.replace(path)
        out.append(path)
    return out[0], out[1]


def _remove_subtree(root: ET.Element, link_name: str) -> None:
    for link in list(root.findall("link")):
        if link.get("name") == link_name:
            root.remove(link)
    for joint in list(root.findall("joint")):
        if joint.find("parent").get("link") == link_name:
            child = joint.find("child").get("link")
            root.remove(joint)
            _remove_subtree(root, child)


def dump_toml(data: dict) -> str:
    """Serialise the parameter dict back to TOML (tables, arrays of tables, numbers, strings, lists)."""
    lines: list[str] = []

    def scalar(x):
        if isinstance(x, bool):
            return "true" if x else "false"
        if isinstance(x, (int, float)):
            return repr(x) if not (isinstance(x, float) and math.isinf(x)) else ("inf" if x > 0 else "-inf")
        if isinstance(x, str):
            return '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(x, (list, tuple)):
            return "[" + ", ".join(scalar(y) for y in x) + "]"
        raise TypeError(f"cannot write {x!r} to TOML")

    def table(prefix: str, d: dict):
        plain = {k: v for k, v in d.items() if not isinstance(v, dict) and not _is_table_array(v)}
        if prefix:
            lines.append(f"[{prefix}]")
        for k, v in plain.items():
            lines.append(f"{k} = {scalar(v)}")
        lines.append("")
        for k, v in d.items():
            key = f"{prefix}.{k}" if prefix else k
            if isinstance(v, dict):
                table(key, v)
            elif _is_table_array(v):
                for item in v:
                    lines.append(f"[[{key}]]")
                    for kk, vv in item.items():
                        lines.append(f"{kk} = {scalar(vv)}")
                    lines.append("")

    table("", data)
    return "\n".join(lines)


def _is_table_array(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)
