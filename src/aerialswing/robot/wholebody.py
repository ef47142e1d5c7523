"""Whole-body inverse dynamics and the differential-flatness map (issue 3, section 4).

Given the CoG trajectory (position ... snap), the yaw (held fixed, as in the paper, unless
``yaw_rate``/``yaw_acceleration`` are given) and the joint trajectory (q, q_dot, q_ddot), over K
samples at once:

1. Flatness (translational eq. 40): the rotors' total force is m (a + g e3) along the base z axis,
   so b3 = t/|t| with t = m (a + g e3); b1 = normalize(y_c x b3), y_c = (-sin yaw, cos yaw, 0),
   b2 = b3 x b1 gives R = [b1 b2 b3] with exactly the requested ZYX yaw. The jerk and snap give
   b3_dot and b3_ddot (derivatives of t/|t|); b3_dot = R (omega x e3) and
   b3_ddot = R (omega x (omega x e3) + omega_dot x e3) give the roll/pitch parts of the body rate and
   angular acceleration, the yaw convention y_c . b1 = 0 differentiated once and twice their z parts.
2. Rotational dynamics including the moving joints (eq. 23-29, 34-35 about the CoG): the torque the
   rotors must supply about the CoG equals the rate of change of the multibody's angular momentum
   about its CoG, dh_G/dt = sum_b m_b (c_b - G) x a_b + I_b dOmega_b/dt + Omega_b x I_b Omega_b,
   with every body's absolute acceleration a_b and angular velocity Omega_b composed from the base
   motion (omega, omega_dot) and the joint motion (q, q_dot, q_ddot). Gravity exerts no torque
   about the CoG.
3. Rotor thrusts: allocation(q) f = [|t|, tau] (eq. 41 form), N = 4 solved exactly, N > 4 by
   minimum norm. Shapes whose allocation conditioning (``allocation_condition``) is below
   ``model.singular_tolerance`` are reported ``singular_allocation`` and not inverted (NaN thrusts).
4. Joint torques: for each joint, the axis component of the moment about the joint origin that the
   subtree beyond it needs (Newton-Euler over the subtree) minus the moment of the rotors mounted on
   that subtree (their yaw drag torque; thrusts are parallel to the yaw axes).

Two implementations:

* ``method="fast"`` (default): the C++ kernels of ``cpp/include/aerialswing/wholebody.hpp``
  (bound in ``cpp/python/bind_wholebody.cpp``), for *planar* multilinks (all movable joints
  rotate about axes parallel to the base z axis, rotor axes along it: Hydrus and any other
  yaw-jointed shape). The planar structure makes every body's rotation a yaw e^{i theta}, so each
  sample is a few complex operations per body; the model's description (bodies' masses, CoMs,
  inertias, joint tree, rotor placement, allocation constants, limits) is extracted from the
  Pinocchio model once (:func:`planar_model`) and cached on the model (``model._fast``). One call
  to C++ per ``inverse_dynamics`` / ``check_whole_body`` / ``check_whole_body_pieces``: the
  kernel validates every argument, computes flatness, dynamics, allocation, joint torques and
  the limit check, so the per-call cost is a few microseconds of Python around it.
  Inputs that are not already float64 arrays of the plain shapes (lists, (3,) vectors for one
  sample, ...) are normalised here first (:func:`_inputs`, on a ``_Trajectory``, which also
  words the errors).
* ``method="pinocchio"``: per sample with Pinocchio's centroidal dynamics
  (``computeCentroidalMomentumTimeVariation``) and RNEA with the rotor forces as external forces,
  after the same flatness map (``_core.wholebody_flatness``; the map is checked against finite
  differences in the tests). Slow; the reference the tests compare the fast path to, and the
  path for non-planar models. Its limit check is the same C++ ``evaluate``.

Time grid (see ``check_whole_body``): within one polynomial piece of the trajectory the rotor
thrusts are smooth, so between samples h apart they leave the straight line through the samples by
at most h^2 max|f''| / 8. The check estimates max|f''| h^2 from the samples' second differences and
shrinks the rotor limits by that amount; on the 2 s bench swing at h = 10 ms (201 samples) the
estimate is about 0.002 N and a 0.5 ms grid confirms it (``bench/robot.py``), so a 10 ms grid is
trustworthy to a few mN, far below the 1-20 N range and the margin a planner keeps. Where pieces
join (the snap or a joint acceleration jumps, e.g. at the hit) the thrusts jump too: the second
differences then inflate ``sampling_error`` (conservative); sample both sides of a junction to
check it exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .. import _core
from ..primitives._validate import as_float_array, real_number
from .model import allocation_condition

_REASONS = ("non_finite", "singular_allocation", "joint_angle", "joint_velocity", "rotor_low", "rotor_high",
            "joint_torque")
_CODES = _core.WHOLEBODY_REASONS        # reason code -> name, 0 = "ok", then _REASONS in order
assert _CODES[1:] == _REASONS


@dataclass
class InverseDynamics:
    """Whole-body inverse dynamics over K samples (arrays, batch first; base-link axes unless noted)."""
    attitude: np.ndarray              # (K, 3, 3) base-link (= CoG-frame) rotation in the world
    body_rate: np.ndarray             # (K, 3) angular velocity, base-link axes
    angular_acceleration: np.ndarray  # (K, 3) angular acceleration, base-link axes
    total_thrust: np.ndarray          # (K,) sum of rotor thrusts along the base z axis
    torque: np.ndarray                # (K, 3) torque the rotors supply about the CoG, base-link axes
    rotor_thrusts: np.ndarray         # (K, N); NaN where the allocation is singular
    joint_torques: np.ndarray         # (K, n) torque each joint servo applies (about its axis)
    allocation_condition: np.ndarray  # (K,) conditioning of the allocation, 0 = singular
    base_position: np.ndarray         # (K, 3) base-link origin in the world: p_cog - R @ cog(q)


@dataclass
class WholeBodyCheck:
    """Result of :meth:`RobotModel.check_whole_body`."""
    feasible: bool
    reason: str            # "ok", "rotor_low", "rotor_high", "joint_torque", "joint_velocity", "joint_angle",
                           # "singular_allocation" or "non_finite"
    time: float | None     # time of the first binding limit (None if feasible)
    index: int | None      # its sample index
    sampling_error: float  # estimated max deviation of the rotor thrusts between samples (N), h^2 |f''| / 8
    inverse_dynamics: InverseDynamics


_ID_FIELDS = tuple(InverseDynamics.__dataclass_fields__)


# ---------------------------------------------------------------------------------- model description
def planar_structure(model) -> dict | None:
    """The planar-multilink structure of ``model`` from its Pinocchio model, as plain arrays, or
    None if it is not a planar multilink (a joint or rotor axis not along the base z axis, a joint
    placement that is not a pure yaw, a joint type other than a revolute about z).

    Bodies: the base (free flyer) and one per movable joint, in Pinocchio's order (parents first):
    ``parent``, joint placement yaw ``alpha`` and translation ``offset`` in the parent body frame,
    joint ``axis_sign``, ``body_mass``, CoM ``lever`` and central ``inertia`` (row-major 3×3) in
    the body frame. Rotors: carrying ``rotor_body``, ``rotor_hub`` in its frame, ``rotor_axis``
    (thrust axis sign).
    """
    pm = model._pin
    nb = pm.njoints - 1
    parent = np.array([pm.parents[j] - 1 for j in range(1, pm.njoints)], dtype=np.int64)
    alpha, offset, sign = np.zeros(nb), np.zeros((nb, 3)), np.zeros(nb)
    for b in range(1, nb):
        jid = b + 1
        M = pm.jointPlacements[jid]
        R = M.rotation
        a = np.arctan2(R[1, 0], R[0, 0])
        c, s = np.cos(a), np.sin(a)
        if not np.allclose(R, [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12):
            return None
        alpha[b], offset[b] = a, M.translation
        name = pm.joints[jid].shortname()
        if name == "JointModelRZ":
            sign[b] = 1.0
        elif name == "JointModelRevoluteUnaligned":
            axis = pm.joints[jid].extract().axis
            if not np.allclose(np.abs(axis), [0, 0, 1], atol=1e-12):
                return None
            sign[b] = np.sign(axis[2])
        else:
            return None
    inertias = [pm.inertias[b + 1] for b in range(nb)]
    rotor_body, rotor_hub, rotor_axis = [], [], []
    for fid in model._rotor_fid:
        f = pm.frames[fid]
        axis = f.placement.rotation[:, 2]
        if not np.allclose(np.abs(axis), [0, 0, 1], atol=1e-12):
            return None
        rotor_body.append(f.parentJoint - 1)
        rotor_hub.append(f.placement.translation)
        rotor_axis.append(np.sign(axis[2]))
    return dict(parent=parent, alpha=alpha, offset=offset, axis_sign=sign,
                body_mass=np.array([I.mass for I in inertias]),
                lever=np.array([I.lever for I in inertias]),
                inertia=np.array([np.asarray(I.inertia).reshape(9) for I in inertias]),
                rotor_body=np.array(rotor_body, dtype=np.int64), rotor_hub=np.array(rotor_hub, float),
                rotor_axis=np.array(rotor_axis, float))


def planar_model(model):
    """The C++ kernels' description of ``model`` (``_core.WholeBodyModel``) built from
    ``planar_structure``, or None if the model is not a planar multilink."""
    structure = planar_structure(model)
    return None if structure is None else _description(model, **structure)


def _description(model, **planar):
    if not planar:       # limits only (non-planar models: the reference path's check)
        planar = dict(parent=np.zeros(0, np.int64), alpha=np.zeros(0), offset=np.zeros((0, 3)),
                      axis_sign=np.zeros(0), body_mass=np.zeros(0), lever=np.zeros((0, 3)),
                      inertia=np.zeros((0, 9)), rotor_body=np.zeros(0, np.int64), rotor_hub=np.zeros((0, 3)),
                      rotor_axis=np.zeros(0))
    f = lambda x: np.ascontiguousarray(x, dtype=float)  # noqa: E731
    return _core.WholeBodyModel(
        float(model.mass), float(model.gravity), f(model.thrust_min), f(model.thrust_max),
        f(model.joint_position_min), f(model.joint_position_max), f(model.joint_velocity_max),
        f(model.joint_torque_max), float(model.singular_tolerance), float(model.drag_ratio),
        float(model.allocation_length), f(model.rotor_spin), **{k: np.ascontiguousarray(v) for k, v in planar.items()})


def _limits_model(model):
    """model._fast, or (non-planar models) a limits-only description, cached on the model."""
    if model._fast is not None:
        return model._fast
    lim = getattr(model, "_wholebody_limits", None)
    if lim is None:
        lim = model._wholebody_limits = _description(model)
    return lim


# ---------------------------------------------------------------------------------- inputs
def _as(x, name, K=None, width=3):
    arr = as_float_array(name, x)   # no strings, booleans, None (np.asarray parsed them)
    if arr.ndim == 1 and arr.shape[0] == width and K in (None, 1):
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != width or (K is not None and arr.shape[0] != K):
        want = f"({K if K is not None else 'K'}, {width})"
        raise ValueError(f"{name}: expected shape {want}, got shape {arr.shape}")
    return arr


def _scalar_series(x, name, K):
    arr = as_float_array(name, x)
    if arr.ndim == 0:
        arr = np.full(K, float(arr))
    if arr.shape != (K,):
        raise ValueError(f"{name}: expected a scalar or shape ({K},), got shape {arr.shape}")
    return arr


class _Trajectory(NamedTuple):
    """The trajectory arguments of ``inverse_dynamics`` / ``check_whole_body`` (the public
    names: ``_inputs``' errors use them), as given or, from ``_inputs``, normalised: cog_* (K, 3)
    float64, yaw, yaw_rate, yaw_acceleration (K,), q, q_dot, q_ddot (K, n_joints)."""
    cog_position: np.ndarray
    cog_velocity: np.ndarray
    cog_acceleration: np.ndarray
    cog_jerk: np.ndarray
    cog_snap: np.ndarray
    yaw: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    yaw_rate: np.ndarray
    yaw_acceleration: np.ndarray


def _inputs(model, given: _Trajectory) -> _Trajectory:
    """``given`` as float64 arrays of the plain shapes, for ``model``'s joints; ValueError
    naming the argument for a wrong shape or a NaN/inf (the first bad sample)."""
    g = given
    p = _as(g.cog_position, "cog_position")
    K, n = p.shape[0], model.n_joints
    v, a = _as(g.cog_velocity, "cog_velocity", K), _as(g.cog_acceleration, "cog_acceleration", K)
    j, s = _as(g.cog_jerk, "cog_jerk", K), _as(g.cog_snap, "cog_snap", K)
    q, qd, qdd = _as(g.q, "q", K, n), _as(g.q_dot, "q_dot", K, n), _as(g.q_ddot, "q_ddot", K, n)
    out = _Trajectory(p, v, a, j, s, _scalar_series(g.yaw, "yaw", K), q, qd, qdd,
                      _scalar_series(g.yaw_rate, "yaw_rate", K),
                      _scalar_series(g.yaw_acceleration, "yaw_acceleration", K))
    _check_finite(out, K)
    return out


def _check_finite(trajectory: _Trajectory, K: int) -> None:
    """ValueError naming the first argument with a NaN or inf (and its first bad sample)."""
    # one check for all: a sum is finite only if every term is (huge finite values overflowing to inf
    # are rejected too, which is fine for physical trajectories)
    with np.errstate(over="ignore", invalid="ignore"):
        total = sum(x.sum() for x in trajectory)
    if not np.isfinite(total):
        for name, x in zip(_Trajectory._fields, trajectory):
            bad = ~np.isfinite(x)
            if bad.any():
                first = int(np.argmax(bad.reshape(K, -1).any(1)))
                raise ValueError(f"{name}: contains NaN or inf (first bad sample {first})")
        raise ValueError("trajectory values too large (their sum overflows)")


def _normalised(model, piece, items, check, where):
    """``piece`` validated and converted (the errors worded as the public API's), for the kernel."""
    t = _check_times(piece[0]) if check else None
    extra = piece[10:12] if items == 12 else (0.0, 0.0)
    clean = _inputs(model, _Trajectory(*piece[1:10], *extra))
    K = clean.cog_position.shape[0]
    if check and t.shape[0] != K:
        raise ValueError(f"{where}times: {t.shape[0]} samples but the trajectory arguments have {K}")
    return (t, *clean[:9]) + (tuple(clean[9:]) if items == 12 else ())


def _kernel(wm, pieces, items, check, margin):
    """One C++ call on the pieces: the 9 output arrays (all pieces' rows, InverseDynamics' field
    order) and, with check, one (reason code, index, time, sampling_error, K) per piece."""
    K = 0
    for piece in pieces:
        K += len(piece[1])
    out = (np.empty((K, 3, 3)), np.empty((K, 3)), np.empty((K, 3)), np.empty(K), np.empty((K, 3)),
           np.empty((K, wm.n_rotors)), np.empty((K, wm.n_joints)), np.empty(K), np.empty((K, 3)))
    return out, _core.wholebody_pieces(wm, pieces, items, check, margin, *out)


def _run(model, pieces, items, check, margin, where=None):
    """_kernel on the pieces as given (the common case: float64 arrays of the plain shapes), else
    on the pieces normalised by the Python validation (which raises the API's errors)."""
    for k, piece in enumerate(pieces):      # before anything indexes a piece
        if len(piece) != items:
            raise ValueError(f"pieces[{k}]: expected (times, cog_position, cog_velocity, cog_acceleration, cog_jerk, "
                             f"cog_snap, yaw, q, q_dot, q_ddot), got {len(piece)} items")
    if all(_numeric_yaws(piece) for piece in pieces):
        try:
            return _kernel(model._fast, pieces, items, check, margin)
        except (ValueError, TypeError, IndexError):
            pass
    clean = [_normalised(model, piece, items, check, f"pieces[{k}] " if where is None else where)
             for k, piece in enumerate(pieces)]
    return _kernel(model._fast, clean, items, check, margin)


def _numeric_yaws(piece) -> bool:
    """Whether the piece's yaw, yaw rate and yaw acceleration (items 6, 10, 11) are numbers or
    numeric arrays: the kernel's scalar conversion takes True and a 0-d string array ('0.5')
    as numbers, so anything else goes to the Python validation (which names it)."""
    for x in piece[6:7] + piece[10:12]:
        kind = np.asarray(x).dtype.kind if isinstance(x, (np.ndarray, np.generic)) else None
        if isinstance(x, (bool, str, bytes)) or (kind is not None and kind not in "fiu"):
            return False
    return True


def _check_result(code, index, time, err, ids) -> WholeBodyCheck:
    return WholeBodyCheck(code == 0, _CODES[code], time, index, err, ids)


# ---------------------------------------------------------------------------------- inverse dynamics
def inverse_dynamics(model, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q, q_dot,
                     q_ddot, *, yaw_rate=0.0, yaw_acceleration=0.0, method="fast") -> InverseDynamics:
    """Whole-body inverse dynamics over K samples (module docstring: method, grid, conventions).

    Inputs: cog_* (K, 3) world frame; yaw scalar or (K,) (ZYX yaw of the base link; yaw_rate and
    yaw_acceleration default to 0, the paper's fixed yaw); q, q_dot, q_ddot (K, n_joints).
    """
    if method == "fast" and model._fast is not None:
        out, _ = _run(model, [(None, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q,
                                  q_dot, q_ddot, yaw_rate, yaw_acceleration)], 12, False, 0.0, "")
        return InverseDynamics(*out)
    trajectory = _inputs(model, _Trajectory(cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap,
                                            yaw, q, q_dot, q_ddot, yaw_rate, yaw_acceleration))
    if method not in ("fast", "pinocchio"):
        raise ValueError(f"method: expected 'fast' or 'pinocchio', got {method!r}")
    flat = _flatness(model, trajectory)
    torque, f, cond, joint_torques, G = _pinocchio_path(model, trajectory, flat)
    base_position = trajectory.cog_position - np.einsum("kij,kj->ki", flat.attitude, G)
    return InverseDynamics(attitude=flat.attitude, body_rate=flat.body_rate,
                           angular_acceleration=flat.angular_acceleration, total_thrust=flat.thrust,
                           torque=torque, rotor_thrusts=f, joint_torques=joint_torques, allocation_condition=cond,
                           base_position=base_position)


class _Flatness(NamedTuple):
    """The flatness map over K samples (``_core.wholebody_flatness``; module docstring, step 1)."""
    attitude: np.ndarray              # (K, 3, 3) base-link rotation in the world
    body_rate: np.ndarray             # (K, 3) base-link axes
    angular_acceleration: np.ndarray  # (K, 3) base-link axes
    thrust: np.ndarray                # (K,) the rotors' total thrust


def _flatness(model, trajectory: _Trajectory) -> _Flatness:
    """The flatness map of a normalised ``trajectory`` (``_inputs``)."""
    K = trajectory.cog_position.shape[0]
    out = _Flatness(np.empty((K, 3, 3)), np.empty((K, 3)), np.empty((K, 3)), np.empty(K))
    _core.wholebody_flatness(model.mass, model.gravity, trajectory.cog_acceleration, trajectory.cog_jerk,
                             trajectory.cog_snap, trajectory.yaw, trajectory.yaw_rate, trajectory.yaw_acceleration,
                             *out)
    return out


def _pinocchio_path(model, trajectory: _Trajectory, flat: _Flatness):
    """Reference implementation, one sample at a time with Pinocchio (module docstring, steps
    2-4): (torque about the CoG (K, 3), rotor thrusts (K, N), allocation conditioning (K,), joint
    torques (K, n), CoG offset from the base in base axes (K, 3)). A sample whose attitude or
    thrust is not finite stays NaN (conditioning 0); a singular allocation leaves its thrusts and
    joint torques NaN."""
    K, n = trajectory.q.shape
    torque = np.full((K, 3), np.nan)
    f = np.full((K, model.n_rotors), np.nan)
    cond = np.zeros(K)
    joint_torques = np.full((K, n), np.nan)
    G = np.full((K, 3), np.nan)
    for k in range(K):
        Rk = flat.attitude[k]
        if not (np.all(np.isfinite(Rk)) and np.isfinite(flat.thrust[k])):
            continue
        qf, vf, af, G[k] = _full_motion(model, trajectory, flat, k)
        dhg = pin.computeCentroidalMomentumTimeVariation(model._pin, model._data, qf, vf, af)
        torque[k] = Rk.T @ dhg.angular
        A = model.allocation(trajectory.q[k])
        cond[k] = allocation_condition(A, model.allocation_length, model.drag_ratio)
        if cond[k] < model.singular_tolerance:
            continue
        f[k] = np.linalg.lstsq(A, np.concatenate([[flat.thrust[k]], torque[k]]), rcond=None)[0]
        joint_torques[k] = _joint_torques(model, qf, vf, af, f[k])
    return torque, f, cond, joint_torques, G


def _full_motion(model, trajectory: _Trajectory, flat: _Flatness, k: int):
    """Sample ``k``'s free-flyer configuration, velocity and acceleration (Pinocchio's order,
    ``model._data`` left at them) whose CoG moves as the trajectory's, and the CoG's offset from
    the base in base axes."""
    pm, data = model._pin, model._data
    Rk = flat.attitude[k]
    qf = model._full_q(trajectory.q[k], np.zeros(3), Rk)
    c_b = pin.centerOfMass(pm, data, qf, False).copy()
    G = Rk.T @ c_b                          # base at the origin: CoG offset in base axes
    qf[:3] = trajectory.cog_position[k] - c_b
    # base velocity so that the CoG moves with v[k]: start from zero base linear velocity
    vf = np.concatenate([np.zeros(3), flat.body_rate[k], trajectory.q_dot[k]])
    pin.centerOfMass(pm, data, qf, vf, False)
    vf[:3] = Rk.T @ (trajectory.cog_velocity[k] - data.vcom[0])
    af = np.concatenate([np.zeros(3), flat.angular_acceleration[k], trajectory.q_ddot[k]])
    pin.centerOfMass(pm, data, qf, vf, af, False)
    af[:3] = Rk.T @ (trajectory.cog_acceleration[k] - data.acom[0])
    return qf, vf, af, G


def _joint_torques(model, qf, vf, af, thrusts) -> np.ndarray:
    """The joint servos' torques: RNEA with the rotor wrenches (``thrusts`` along each rotor's
    axis, its drag torque about it) as external forces (local joint frames)."""
    pm, data = model._pin, model._data
    pin.framesForwardKinematics(pm, data, qf)
    fext = pin.StdVec_Force()
    for _ in range(pm.njoints):
        fext.append(pin.Force.Zero())
    for i, fid in enumerate(model._rotor_fid):
        frame = pm.frames[fid]
        local = pin.Force(np.array([0, 0, thrusts[i]]), np.array([0, 0, -model.drag_ratio * model.rotor_spin[i]
                                                                  * thrusts[i]]))
        fext[frame.parentJoint] += frame.placement.act(local)
    return pin.rnea(pm, data, qf, vf, af, fext)[6:]


# ---------------------------------------------------------------------------------- feasibility
def _check_times(times):
    """``times`` as a float array, validated (finite, 1-D, strictly increasing)."""
    t = times if type(times) is np.ndarray and times.dtype == np.float64 else as_float_array("times", times)
    if t.ndim == 1 and t.shape[0] >= 1 and math.isfinite(t[0]) and math.isfinite(t[-1]) \
            and (t.shape[0] == 1 or float(np.diff(t).min()) > 0):
        return t          # finite ends and positive steps (NaN fails the min): all finite, increasing
    if t.ndim != 1 or t.shape[0] < 1 or not np.all(np.isfinite(t)):
        raise ValueError(f"times: expected a finite 1-D array, got shape {t.shape}")
    raise ValueError("times: must be strictly increasing")


def _check_margin(thrust_margin) -> float:
    margin = real_number("thrust_margin", thrust_margin, finite=False)   # not float("1.0")
    if not math.isfinite(margin) or margin < 0:
        raise ValueError(f"thrust_margin: expected a finite number >= 0, got {thrust_margin!r}")
    return margin


def check_whole_body(model, times, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q,
                     q_dot, q_ddot, thrust_margin=0.0, *, yaw_rate=0.0, yaw_acceleration=0.0,
                     method="fast") -> WholeBodyCheck:
    """Check rotor thrusts, joint angles/velocities/torques and the allocation over a time grid.

    ``times`` (K,) increasing: the sample times of the other arguments (as in ``inverse_dynamics``).
    Rotor limits: thrust_min + thrust_margin + e <= f <= thrust_max - thrust_margin - e, where e
    (``sampling_error``) = max over rotors and samples of h^2 |f''| / 8 estimated from second
    differences: the bound on how far a C^2 thrust leaves its samples' chords (module docstring).
    Joint limits from the parameter file. Returns the first (earliest) binding limit and its time;
    at one sample the order is non_finite, singular_allocation, joint_angle, joint_velocity,
    rotor_low, rotor_high, joint_torque.
    """
    if method == "fast" and model._fast is not None:
        out, res = _run(model, [(times, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw,
                                    q, q_dot, q_ddot, yaw_rate, yaw_acceleration)], 12, True,
                           _check_margin(thrust_margin), "")
        return _check_result(*res[0][:4], InverseDynamics(*out))
    t = _check_times(times)
    margin = _check_margin(thrust_margin)
    ids = inverse_dynamics(model, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q, q_dot,
                           q_ddot, yaw_rate=yaw_rate, yaw_acceleration=yaw_acceleration, method=method)
    K = t.shape[0]
    if ids.total_thrust.shape[0] != K:
        raise ValueError(f"times: {K} samples but the trajectory arguments have {ids.total_thrust.shape[0]}")
    return _evaluate(model, t, ids, q, q_dot, margin)


def _evaluate(model, t, ids, q, q_dot, margin) -> WholeBodyCheck:
    """The C++ limit check on computed inverse dynamics (the reference path's)."""
    qa, qda = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, q_dot))
    code, index, time, err = _core.wholebody_evaluate(
        _limits_model(model), t, qa, qda, ids.total_thrust, ids.attitude, ids.torque, ids.rotor_thrusts,
        ids.joint_torques, ids.allocation_condition, margin)
    return _check_result(code, index, time, err, ids)


def check_whole_body_pieces(model, pieces, thrust_margin=0.0, *, method="fast") -> list:
    """:func:`check_whole_body` on several trajectory pieces with one inverse-dynamics evaluation.

    ``pieces``: a sequence of tuples ``(times, cog_position, cog_velocity, cog_acceleration, cog_jerk,
    cog_snap, yaw, q, q_dot, q_ddot)`` laid out as the arguments of ``check_whole_body`` (fixed yaw:
    yaw rate and acceleration 0), or with ``yaw_rate, yaw_acceleration`` after them (12 items,
    every piece alike). Returns one :class:`WholeBodyCheck` per piece, equal to calling
    ``check_whole_body`` on each piece alone (same sampling error per piece, same first limit and
    time; the inverse-dynamics fields are views into the joint evaluation): the pieces go to the
    C++ kernel in one call (the per-call overhead, not the samples, dominates the cost) and are
    checked one by one. The pieces' times need not continue one another.
    """
    if type(pieces) is not list:
        pieces = list(pieces)
    if method not in ("fast", "pinocchio"):
        raise ValueError(f"method: expected 'fast' or 'pinocchio', got {method!r}")
    if not pieces:
        return []
    margin = _check_margin(thrust_margin)
    for k, piece in enumerate(pieces):      # before anything takes a piece's length or items
        if not isinstance(piece, (tuple, list)):
            raise ValueError(f"pieces[{k}]: expected a tuple (times, cog_position, ..., q_ddot"
                             f"[, yaw_rate, yaw_acceleration]), got {type(piece).__name__}")
    items = 12 if len(pieces[0]) == 12 else 10
    if method == "pinocchio" or model._fast is None:
        for k, piece in enumerate(pieces):
            if len(piece) != items:
                raise ValueError(f"pieces[{k}]: expected (times, cog_position, cog_velocity, cog_acceleration, "
                                 f"cog_jerk, cog_snap, yaw, q, q_dot, q_ddot[, yaw_rate, yaw_acceleration]), "
                                 f"got {len(piece)} items")
        clean = [_normalised(model, piece, items, True, f"pieces[{k}] ") for k, piece in enumerate(pieces)]
        return [check_whole_body(model, *piece[:10], thrust_margin=margin, method="pinocchio",
                                 **({} if items == 10 else {"yaw_rate": piece[10], "yaw_acceleration": piece[11]}))
                for piece in clean]
    out, res = _run(model, pieces, items, True, margin)
    if len(res) == 1:
        return [_check_result(*res[0][:4], InverseDynamics(*out))]
    R, w, wd, th, tq, f, tau, cond, pb = out
    checks = []
    start = 0
    for code, index, time, err, K in res:
        sl = slice(start, start + K)       # views into the joint evaluation
        ids = InverseDynamics(R[sl], w[sl], wd[sl], th[sl], tq[sl], f[sl], tau[sl], cond[sl], pb[sl])
        checks.append(WholeBodyCheck(code == 0, _CODES[code], time, index, err, ids))
        start += K
    return checks
