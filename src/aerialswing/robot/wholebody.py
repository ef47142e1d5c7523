"""Whole-body inverse dynamics and the differential-flatness map (issue 3, section 4).

Given the CoG trajectory (position ... snap), the yaw (held fixed, as in the paper, unless
``yaw_rate``/``yaw_acceleration`` are given) and the joint trajectory (q, q_dot, q_ddot), over K
samples at once:

1. Flatness (translational eq. 40): the rotors' total force is m (a + g e3) along the base z axis,
   so b3 = t/|t| with t = m (a + g e3); b1 = normalize(y_c x b3), y_c = (-sin yaw, cos yaw, 0),
   b2 = b3 x b1 gives R = [b1 b2 b3] with exactly the requested ZYX yaw. Differentiating this
   construction analytically with the jerk and snap gives R_dot and R_ddot, hence the body rate
   omega (R^T R_dot = [omega]x) and the angular acceleration (skew part of R^T R_ddot).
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

* ``method="fast"`` (default): hand-written numpy, vectorised over the K samples and over the
  bodies, for *planar* multilinks (all movable joints rotate about axes parallel to the base z
  axis, rotor axes along it: Hydrus and any other yaw-jointed shape). Written by hand, not with
  Pinocchio, because Pinocchio's Python API evaluates one configuration per call (tens of
  microseconds each, so milliseconds for one swing) while the planner needs a whole swing in well
  under a millisecond; the planar structure makes every body's rotation a yaw e^{i theta}, so the
  kinematics are a few complex array operations per time grid.
* ``method="pinocchio"``: per sample with Pinocchio's centroidal dynamics
  (``computeCentroidalMomentumTimeVariation``) and RNEA with the rotor forces as external forces.
  Slow; the reference the tests compare the fast path to, and the path for non-planar models.

Time grid (see ``check_whole_body``): the rotor thrusts are smooth (C^2 wherever the trajectory is
C^4), so between samples h apart they leave the straight line through the samples by at most
h^2 max|f''| / 8. The check estimates max|f''| h^2 from the samples' second differences and shrinks
the rotor limits by that amount; on the 2 s bench swing at h = 10 ms (201 samples) the estimate is
about 0.01 N (see ``bench/robot.py``), so a 10 ms grid is trustworthy to ~0.01 N, far below the
1-20 N range and the thrust margin a planner keeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .model import allocation_condition

_REASONS = ("non_finite", "singular_allocation", "joint_angle", "joint_velocity", "rotor_low", "rotor_high",
            "joint_torque")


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


# ---------------------------------------------------------------------------------- planar kinematics
class PlanarKinematics:
    """Constant tables of a planar multilink extracted from its Pinocchio model (see module doc)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    @classmethod
    def from_model(cls, model) -> "PlanarKinematics | None":
        pm = model._pin
        nb = pm.njoints - 1                  # bodies: base (free flyer) and one per movable joint
        n = model.n_joints
        parent = np.array([pm.parents[j] - 1 for j in range(1, pm.njoints)])
        alpha = np.zeros(nb)                 # constant yaw of each joint placement
        tau = np.zeros((nb, 3))              # joint placement translation in the parent body frame
        sign = np.zeros(nb)                  # joint axis = sign * e_z
        for b in range(1, nb):
            jid = b + 1
            M = pm.jointPlacements[jid]
            R = M.rotation
            a = np.arctan2(R[1, 0], R[0, 0])
            c, s = np.cos(a), np.sin(a)
            if not np.allclose(R, [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12):
                return None
            alpha[b], tau[b] = a, M.translation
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
        # path[b', b] = 1 if body b' is on the chain from the base to body b (b' != base)
        path = np.zeros((nb, nb))
        for b in range(nb):
            k = b
            while k > 0:
                path[k, b] = 1.0
                k = parent[k]
        q_to_theta = sign[1:, None] * path[1:, :]          # (n, nb): theta_b = alpha_cum_b + q @ this
        alpha_cum = alpha @ path
        oz = tau[:, 2] @ path
        inertias = [pm.inertias[b + 1] for b in range(nb)]
        mass = np.array([I.mass for I in inertias])
        lever = np.array([I.lever for I in inertias])
        Ic = np.array([I.inertia for I in inertias])
        rotor_body, rotor_rho, rotor_sign = [], [], []
        for fid in model._rotor_fid:
            f = pm.frames[fid]
            rotor_body.append(f.parentJoint - 1)
            rotor_rho.append(f.placement.translation)
            axis = f.placement.rotation[:, 2]
            if not np.allclose(np.abs(axis), [0, 0, 1], atol=1e-12):
                return None
            rotor_sign.append(np.sign(axis[2]))
        rotor_body = np.array(rotor_body)
        rotor_in_sub = np.array([[path[b, rotor_body[i]] for b in range(1, nb)] for i in range(len(rotor_body))])
        return cls(
            nb=nb, n=n, parent=parent, tau_xy=tau[:, 0] + 1j * tau[:, 1], sign=sign, path=path,
            q_to_theta=q_to_theta, alpha_cum=alpha_cum, oz=oz, mass=mass, total_mass=mass.sum(),
            lever_xy=lever[:, 0] + 1j * lever[:, 1], cz=oz + lever[:, 2], Ic=Ic,
            path_joints=path[1:, 1:],                       # (n, n) between movable-joint bodies
            sub=path[1:, :].T,                              # (nb, n): body in the subtree of joint
            rotor_body=rotor_body, rotor_xy=np.array(rotor_rho)[:, 0] + 1j * np.array(rotor_rho)[:, 1],
            rotor_sign=np.array(rotor_sign), rotor_in_sub=rotor_in_sub,  # (N, n)
        )


# ---------------------------------------------------------------------------------- inputs
def _as(x, name, K=None, width=3):
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 1 and arr.shape[0] == width and K in (None, 1):
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != width or (K is not None and arr.shape[0] != K):
        want = f"({K if K is not None else 'K'}, {width})"
        raise ValueError(f"{name}: expected shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or inf (first bad sample {int(np.argmax(~np.isfinite(arr).all(1)))})")
    return arr


def _scalar_series(x, name, K):
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        arr = np.full(K, float(arr))
    if arr.shape != (K,):
        raise ValueError(f"{name}: expected a scalar or shape ({K},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or inf")
    return arr


def _inputs(model, p, v, a, j, s, yaw, q, qd, qdd, yaw_rate, yaw_acc):
    p = _as(p, "cog_position")
    K = p.shape[0]
    v, a = _as(v, "cog_velocity", K), _as(a, "cog_acceleration", K)
    j, s = _as(j, "cog_jerk", K), _as(s, "cog_snap", K)
    n = model.n_joints
    q, qd, qdd = _as(q, "q", K, n), _as(qd, "q_dot", K, n), _as(qdd, "q_ddot", K, n)
    yaw = _scalar_series(yaw, "yaw", K)
    return p, v, a, j, s, yaw, q, qd, qdd, _scalar_series(yaw_rate, "yaw_rate", K), \
        _scalar_series(yaw_acc, "yaw_acceleration", K)


# ---------------------------------------------------------------------------------- flatness (3, K) arrays
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _normalize(v, vd, vdd):
    """u = v/|v| and its first two time derivatives (u|v| = v differentiated twice)."""
    n = np.sqrt(_dot(v, v))
    u = v / n
    nd = _dot(u, vd)
    ud = (vd - u * nd) / n
    ndd = _dot(ud, vd) + _dot(u, vdd)
    udd = (vdd - 2.0 * ud * nd - u * ndd) / n
    return u, ud, udd, n


def flatness(mass, gravity, acc, jerk, snap, yaw, yaw_rate, yaw_acc):
    """Attitude, body rate and angular acceleration from the CoG's acceleration, jerk, snap and yaw.

    Inputs (K, 3) / (K,); returns R (K,3,3), omega (K,3), omega_dot (K,3), thrust |t| (K,) and the
    columns b1, b2, b3 as (3, K) arrays.
    """
    t = mass * acc.T
    t[2] += mass * gravity
    b3, b3d, b3dd, thrust = _normalize(t, mass * jerk.T, mass * snap.T)
    cy, sy = np.cos(yaw), np.sin(yaw)
    zero = np.zeros_like(yaw)
    yc = np.array([-sy, cy, zero])
    w = _cross(yc, b3)
    wd = _cross(yc, b3d)
    wdd = _cross(yc, b3dd)
    if np.any(yaw_rate) or np.any(yaw_acc):
        ycd = np.array([-cy, -sy, zero]) * yaw_rate
        ycdd = np.array([sy, -cy, zero]) * yaw_rate ** 2 + np.array([-cy, -sy, zero]) * yaw_acc
        wd = wd + _cross(ycd, b3)
        wdd = wdd + _cross(ycdd, b3) + 2.0 * _cross(ycd, b3d)
    b1, b1d, b1dd, _ = _normalize(w, wd, wdd)
    b2 = _cross(b3, b1)
    b2d = _cross(b3d, b1) + _cross(b3, b1d)
    b2dd = _cross(b3dd, b1) + 2.0 * _cross(b3d, b1d) + _cross(b3, b1dd)
    omega = np.array([_dot(b3, b2d), _dot(b1, b3d), _dot(b2, b1d)])
    omega_dot = 0.5 * np.array([_dot(b3, b2dd) - _dot(b2, b3dd), _dot(b1, b3dd) - _dot(b3, b1dd),
                                _dot(b2, b1dd) - _dot(b1, b2dd)])
    R = np.stack([b1.T, b2.T, b3.T], axis=-1)
    return R, omega, omega_dot, thrust, (b1, b2, b3)


# ---------------------------------------------------------------------------------- fast (planar) path
def _fast(model, fk: PlanarKinematics, acc_b, omega, omega_dot, q, qd, qdd):
    """Torque about the CoG, CoG offset, rotor positions and the joint-torque pieces, vectorised.

    acc_b (3, K): CoG acceleration minus gravity in base axes (a - g, i.e. the specific force);
    omega, omega_dot (3, K) in base axes.
    """
    th = fk.alpha_cum + q @ fk.q_to_theta                # (K, nb) body yaw angles
    thd = qd @ fk.q_to_theta
    thdd = qdd @ fk.q_to_theta
    e = np.exp(1j * th)
    par = fk.parent[1:]
    X = e[:, par] * fk.tau_xy[1:]                        # joint-origin increments (K, n)
    Xd = 1j * thd[:, par] * X
    Xdd = (1j * thdd[:, par] - thd[:, par] ** 2) * X
    o = X @ fk.path_joints                               # joint origins (K, n) complex xy
    od = Xd @ fk.path_joints
    odd = Xdd @ fk.path_joints
    zeros = np.zeros((q.shape[0], 1), dtype=complex)
    o_b = np.concatenate([zeros, o], axis=1)             # body joint-frame origins (K, nb)
    od_b = np.concatenate([zeros, od], axis=1)
    odd_b = np.concatenate([zeros, odd], axis=1)
    Y = e * fk.lever_xy
    c = o_b + Y                                          # body CoGs
    cd = od_b + 1j * thd * Y
    cdd = odd_b + (1j * thdd - thd ** 2) * Y
    m, M = fk.mass, fk.total_mass
    G = (c * m).sum(1) / M                               # CoG xy (K,)
    Gz = float(fk.cz @ m / M)

    wx, wy, wz = (x[:, None] for x in omega)
    ax, ay, az = (x[:, None] for x in omega_dot)
    cx, cy, cz = c.real, c.imag, fk.cz
    cdx, cdy = cd.real, cd.imag
    wdotc = wx * cx + wy * cy + wz * cz
    w2 = wx * wx + wy * wy + wz * wz
    # body CoG accelerations relative to the base origin's acceleration (base axes)
    Ax = ay * cz - az * cy + wx * wdotc - cx * w2 - 2.0 * wz * cdy + cdd.real
    Ay = az * cx - ax * cz + wy * wdotc - cy * w2 + 2.0 * wz * cdx + cdd.imag
    Az = ax * cy - ay * cx + wz * wdotc - cz * w2 + 2.0 * (wx * cdy - wy * cdx)
    # body angular velocity / acceleration, expressed in each body's own frame
    einv = np.conj(e)
    Wxy = (wx + 1j * wy) * einv
    Wz = wz + thd
    Dxy = ((ax + 1j * ay) - 1j * thd * (wx + 1j * wy)) * einv
    Dz = az + thdd
    I = fk.Ic
    Wx_, Wy_ = Wxy.real, Wxy.imag
    Dx_, Dy_ = Dxy.real, Dxy.imag
    Lx = I[:, 0, 0] * Wx_ + I[:, 0, 1] * Wy_ + I[:, 0, 2] * Wz
    Ly = I[:, 1, 0] * Wx_ + I[:, 1, 1] * Wy_ + I[:, 1, 2] * Wz
    Lz = I[:, 2, 0] * Wx_ + I[:, 2, 1] * Wy_ + I[:, 2, 2] * Wz
    nx = I[:, 0, 0] * Dx_ + I[:, 0, 1] * Dy_ + I[:, 0, 2] * Dz + Wy_ * Lz - Wz * Ly
    ny = I[:, 1, 0] * Dx_ + I[:, 1, 1] * Dy_ + I[:, 1, 2] * Dz + Wz * Lx - Wx_ * Lz
    nz = I[:, 2, 0] * Dx_ + I[:, 2, 1] * Dy_ + I[:, 2, 2] * Dz + Wx_ * Ly - Wy_ * Lx
    nxy = (nx + 1j * ny) * e                             # back to base axes
    # rate of change of angular momentum about the CoG (base axes)
    dx, dy, dz = cx - G.real[:, None], cy - G.imag[:, None], cz - Gz
    mAx, mAy, mAz = m * Ax, m * Ay, m * Az
    torque = np.array([(dy * mAz - dz * mAy).sum(1) + nxy.real.sum(1),
                       (dz * mAx - dx * mAz).sum(1) + nxy.imag.sum(1),
                       (dx * mAy - dy * mAx).sum(1) + nz.sum(1)])
    # true accelerations: base origin acceleration chosen so the CoG has the requested one
    A0 = acc_b - np.array([mAx.sum(1), mAy.sum(1), mAz.sum(1)]) / M     # (3, K), includes -g
    Fx = mAx + m * A0[0][:, None]
    Fy = mAy + m * A0[1][:, None]
    Lzb = cx * Fy - cy * Fx + nz                          # z-moment of each body about the base origin
    sub = fk.sub
    joint_moment = Lzb @ sub - o.real * (Fy @ sub) + o.imag * (Fx @ sub)   # (K, n), before rotors
    rotors = o_b[:, fk.rotor_body] + e[:, fk.rotor_body] * fk.rotor_xy     # (K, N) rotor xy, base frame
    return torque, np.stack([G.real, G.imag, np.full_like(G.real, Gz)], 1), rotors, joint_moment


def _solve_allocation(model, fk, rotors_xy, G, thrust, torque):
    """Rotor thrusts from [thrust, torque about the CoG] (planar model, vectorised over K)."""
    K = thrust.shape[0]
    sign = fk.rotor_sign
    drag = -model.drag_ratio * model.rotor_spin * sign
    # A = L A_r: A_r uses positions from the base origin, L only shifts the torque rows by G x thrust
    w = np.stack([thrust, torque[0] + G[:, 1] * thrust, torque[1] - G[:, 0] * thrust, torque[2]], 1)  # (K, 4)
    rx = rotors_xy.real
    ry = rotors_xy.imag
    A = np.empty((K, 4, model.n_rotors))
    A[:, 0] = sign
    A[:, 1] = (ry - G[:, 1:2]) * sign
    A[:, 2] = -(rx - G[:, 0:1]) * sign
    A[:, 3] = drag
    cond = allocation_condition(A)
    ok = cond >= model.singular_tolerance
    f = np.full((K, model.n_rotors), np.nan)
    constant = np.ptp(rx, axis=0).max() < 1e-12 and np.ptp(ry, axis=0).max() < 1e-12
    if constant:
        Ar = np.vstack([sign, ry[0] * sign, -rx[0] * sign, drag])
        if ok.any():
            f[ok] = w[ok] @ np.linalg.pinv(Ar).T
    elif ok.any():
        Ar = np.empty((int(ok.sum()), 4, model.n_rotors))
        Ar[:, 0] = sign
        Ar[:, 1] = ry[ok] * sign
        Ar[:, 2] = -rx[ok] * sign
        Ar[:, 3] = drag
        if model.n_rotors == 4:
            f[ok] = np.linalg.solve(Ar, w[ok][:, :, None])[:, :, 0]
        else:
            ArT = np.swapaxes(Ar, 1, 2)
            f[ok] = (ArT @ np.linalg.solve(Ar @ ArT, w[ok][:, :, None]))[:, :, 0]
    return f, cond


def inverse_dynamics(model, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q, q_dot,
                     q_ddot, *, yaw_rate=0.0, yaw_acceleration=0.0, method="fast") -> InverseDynamics:
    """Whole-body inverse dynamics over K samples (module docstring: method, grid, conventions).

    Inputs: cog_* (K, 3) world frame; yaw scalar or (K,) (ZYX yaw of the base link; yaw_rate and
    yaw_acceleration default to 0, the paper's fixed yaw); q, q_dot, q_ddot (K, n_joints).
    """
    p, v, a, j, s, yaw, q, qd, qdd, yr, ya = _inputs(model, cog_position, cog_velocity, cog_acceleration,
                                                     cog_jerk, cog_snap, yaw, q, q_dot, q_ddot, yaw_rate,
                                                     yaw_acceleration)
    if method not in ("fast", "pinocchio"):
        raise ValueError(f"method: expected 'fast' or 'pinocchio', got {method!r}")
    fk = model._fast
    if method == "fast" and fk is None:
        method = "pinocchio"
    with np.errstate(invalid="ignore", divide="ignore"):
        R, omega, omega_dot, thrust, (b1, b2, b3) = flatness(model.mass, model.gravity, a, j, s, yaw, yr, ya)
        if method == "fast":
            # specific force a - g in base axes
            ag = a.T.copy()
            ag[2] += model.gravity
            acc_b = np.array([_dot(b1, ag), _dot(b2, ag), _dot(b3, ag)])
            torque, G, rotors, joint_moment = _fast(model, fk, acc_b, omega, omega_dot, q, qd, qdd)
            f, cond = _solve_allocation(model, fk, rotors, G, thrust, torque)
            drag = model.drag_ratio * model.rotor_spin * fk.rotor_sign
            joint_torques = fk.sign[1:] * (joint_moment + (f * drag) @ fk.rotor_in_sub)
            torque = torque.T
        else:
            torque, f, cond, joint_torques, G = _pinocchio_path(model, p, v, a, R, omega.T, omega_dot.T, q, qd, qdd,
                                                                thrust)
    base_position = p - np.einsum("kij,kj->ki", R, G)
    return InverseDynamics(attitude=R, body_rate=omega.T.copy(), angular_acceleration=omega_dot.T.copy(),
                           total_thrust=thrust, torque=torque, rotor_thrusts=f, joint_torques=joint_torques,
                           allocation_condition=cond, base_position=base_position)


def _pinocchio_path(model, p, v, a, R, omega, omega_dot, q, qd, qdd, thrust):
    """Reference implementation, one sample at a time with Pinocchio (see module docstring)."""
    pm, data = model._pin, model._data
    K, n = q.shape
    torque = np.full((K, 3), np.nan)
    f = np.full((K, model.n_rotors), np.nan)
    cond = np.zeros(K)
    joint_torques = np.full((K, n), np.nan)
    G = np.full((K, 3), np.nan)
    for k in range(K):
        if not (np.all(np.isfinite(R[k])) and np.isfinite(thrust[k])):
            continue
        Rk = R[k]
        qf = model._full_q(q[k], np.zeros(3), Rk)
        c_b = pin.centerOfMass(pm, data, qf, False).copy()
        G[k] = Rk.T @ c_b                       # base at the origin: CoG offset in base axes
        qf[:3] = p[k] - c_b
        # base velocity so that the CoG moves with v[k]: start from zero base linear velocity
        vf = np.concatenate([np.zeros(3), omega[k], qd[k]])
        pin.centerOfMass(pm, data, qf, vf, False)
        vf[:3] = Rk.T @ (v[k] - data.vcom[0])
        af = np.concatenate([np.zeros(3), omega_dot[k], qdd[k]])
        pin.centerOfMass(pm, data, qf, vf, af, False)
        af[:3] = Rk.T @ (a[k] - data.acom[0])
        dhg = pin.computeCentroidalMomentumTimeVariation(pm, data, qf, vf, af)
        torque[k] = Rk.T @ dhg.angular
        A = model.allocation(q[k])
        cond[k] = allocation_condition(A)
        if cond[k] < model.singular_tolerance:
            continue
        f[k] = np.linalg.lstsq(A, np.concatenate([[thrust[k]], torque[k]]), rcond=None)[0]
        # joint torques: RNEA with the rotor wrenches as external forces (local joint frames)
        pin.framesForwardKinematics(pm, data, qf)
        fext = pin.StdVec_Force()
        for _ in range(pm.njoints):
            fext.append(pin.Force.Zero())
        for i, fid in enumerate(model._rotor_fid):
            frame = pm.frames[fid]
            local = pin.Force(np.array([0, 0, f[k, i]]), np.array([0, 0, -model.drag_ratio * model.rotor_spin[i]
                                                                   * f[k, i]]))
            fext[frame.parentJoint] += frame.placement.act(local)
        tau = pin.rnea(pm, data, qf, vf, af, fext)
        joint_torques[k] = tau[6:]
    return torque, f, cond, joint_torques, G


# ---------------------------------------------------------------------------------- feasibility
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
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.shape[0] < 1 or not np.all(np.isfinite(t)):
        raise ValueError(f"times: expected a finite 1-D array, got shape {t.shape}")
    if t.shape[0] > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("times: must be strictly increasing")
    margin = float(thrust_margin)
    if not np.isfinite(margin) or margin < 0:
        raise ValueError(f"thrust_margin: expected a finite number >= 0, got {thrust_margin!r}")
    ids = inverse_dynamics(model, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q, q_dot,
                           q_ddot, yaw_rate=yaw_rate, yaw_acceleration=yaw_acceleration, method=method)
    K = t.shape[0]
    if ids.total_thrust.shape[0] != K:
        raise ValueError(f"times: {K} samples but the trajectory arguments have {ids.total_thrust.shape[0]}")
    f = ids.rotor_thrusts
    qa = np.atleast_2d(np.asarray(q, dtype=float))
    qda = np.atleast_2d(np.asarray(q_dot, dtype=float))
    finite_state = np.isfinite(ids.attitude).all((1, 2)) & np.isfinite(ids.total_thrust) & \
        np.isfinite(ids.torque).all(1)
    singular = finite_state & (ids.allocation_condition < model.singular_tolerance)
    ok_rotor = finite_state & ~singular
    nonfinite = ~finite_state | (ok_rotor & ~(np.isfinite(f).all(1) & np.isfinite(ids.joint_torques).all(1)))
    err = 0.0
    good = np.isfinite(f).all(1)
    if K >= 3:
        h1, h2 = np.diff(t)[:-1], np.diff(t)[1:]
        # second divided difference * 2 = f''; error bound uses the larger neighbouring step
        dd = 2.0 * ((f[2:] - f[1:-1]) / h2[:, None] - (f[1:-1] - f[:-2]) / h1[:, None]) / (h1 + h2)[:, None]
        hmax = np.maximum(h1, h2)[:, None]
        e = np.abs(dd) * hmax ** 2 / 8.0
        mask = good[2:] & good[1:-1] & good[:-2]
        if mask.any():
            err = float(np.max(e[mask]))
    lo = model.thrust_min + margin + err
    hi = model.thrust_max - margin - err
    tol = 1e-9
    flags = {
        "non_finite": nonfinite,
        "singular_allocation": singular,
        "joint_angle": ((qa < model.joint_position_min - tol) | (qa > model.joint_position_max + tol)).any(1),
        "joint_velocity": (np.abs(qda) > model.joint_velocity_max + tol).any(1),
        "rotor_low": good & (f < lo).any(1),
        "rotor_high": good & (f > hi).any(1),
        "joint_torque": np.isfinite(ids.joint_torques).all(1) & (np.abs(ids.joint_torques)
                                                                 > model.joint_torque_max).any(1),
    }
    first, reason = None, "ok"
    for name in _REASONS:
        idx = np.flatnonzero(flags[name])
        if idx.size and (first is None or idx[0] < first):
            first, reason = int(idx[0]), name
    return WholeBodyCheck(feasible=first is None, reason=reason, time=None if first is None else float(t[first]),
                          index=first, sampling_error=err, inverse_dynamics=ids)
