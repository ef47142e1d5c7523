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
            parent_full=np.maximum(parent, 0), tau_full=np.r_[0.0, tau[1:, 0] + 1j * tau[1:, 1]],
            ones=np.ones(nb), Gz=float((oz + lever[:, 2]) @ mass / mass.sum()),
            p_in=0.5 * (Ic[:, 0, 0] + Ic[:, 1, 1]), kappa=0.5 * (Ic[:, 0, 0] - Ic[:, 1, 1]) + 1j * Ic[:, 0, 1],
            gamma=Ic[:, 0, 2] + 1j * Ic[:, 1, 2], c_in=Ic[:, 2, 2],
            # fast-path constants (see _fast): [q | q_dot | q_ddot] -> [theta - alpha | theta_dot | theta_ddot]
            q3_to_theta=np.kron(np.eye(3), q_to_theta), rotor_sign_t=np.array(rotor_sign),
            dz=oz + lever[:, 2] - float((oz + lever[:, 2]) @ mass / mass.sum()),
            m_icz=-1j * (oz + lever[:, 2]), conj_gamma=np.conj(Ic[:, 0, 2] + 1j * Ic[:, 1, 2]),
            allocation_cache={},
            # O = (D e) @ parent_path: joint origins from the parents' e^{i theta} (and derivatives)
            parent_path=sum(np.outer(np.eye(nb)[max(parent[b], 0)], (tau[b, 0] + 1j * tau[b, 1]) * path[b])
                            for b in range(1, nb)) + np.zeros((nb, nb), complex),
            drag_to_joint=(model.drag_ratio * model.rotor_spin * np.array(rotor_sign))[:, None] * rotor_in_sub
            * sign[None, 1:],                               # (N, n): rotor drag moments on the joints
        )


# ---------------------------------------------------------------------------------- inputs
def _as(x, name, K=None, width=3):
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 1 and arr.shape[0] == width and K in (None, 1):
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != width or (K is not None and arr.shape[0] != K):
        want = f"({K if K is not None else 'K'}, {width})"
        raise ValueError(f"{name}: expected shape {want}, got shape {arr.shape}")
    return arr


def _scalar_series(x, name, K):
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        arr = np.full(K, float(arr))
    if arr.shape != (K,):
        raise ValueError(f"{name}: expected a scalar or shape ({K},), got shape {arr.shape}")
    return arr


_NAMES = ("cog_position", "cog_velocity", "cog_acceleration", "cog_jerk", "cog_snap", "yaw", "q", "q_dot",
          "q_ddot", "yaw_rate", "yaw_acceleration")


def _inputs(model, p, v, a, j, s, yaw, q, qd, qdd, yaw_rate, yaw_acc):
    p = _as(p, "cog_position")
    K = p.shape[0]
    v, a = _as(v, "cog_velocity", K), _as(a, "cog_acceleration", K)
    j, s = _as(j, "cog_jerk", K), _as(s, "cog_snap", K)
    n = model.n_joints
    q, qd, qdd = _as(q, "q", K, n), _as(qd, "q_dot", K, n), _as(qdd, "q_ddot", K, n)
    out = (p, v, a, j, s, _scalar_series(yaw, "yaw", K), q, qd, qdd, _scalar_series(yaw_rate, "yaw_rate", K),
           _scalar_series(yaw_acc, "yaw_acceleration", K))
    # one check for all: a sum is finite only if every term is (huge finite values overflowing to inf
    # are rejected too, which is fine for physical trajectories)
    with np.errstate(over="ignore", invalid="ignore"):
        total = sum(x.sum() for x in out)
    if not np.isfinite(total):
        for name, x in zip(_NAMES, out):
            bad = ~np.isfinite(x)
            if bad.any():
                first = int(np.argmax(bad.reshape(K, -1).any(1)))
                raise ValueError(f"{name}: contains NaN or inf (first bad sample {first})")
        raise ValueError("trajectory values too large (their sum overflows)")
    return out


# ---------------------------------------------------------------------------------- flatness (3, K) arrays
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


_ONES3 = np.ones(3)


def _dot(a, b):
    return _ONES3 @ (a * b)      # one ufunc + one BLAS call: 3x faster than the explicit sum at K ~ 200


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

    Inputs (K, 3) / (K,); returns R (K,3,3), omega (3,K), omega_dot (3,K), thrust |t| (K,) and the
    columns b1, b2, b3 as (3, K) arrays. b3 = t/|t| and its derivatives come from the thrust vector
    t = m (a + g e3); then b3_dot = R (omega x e3) and b3_ddot = R (omega x (omega x e3) + omega_dot x e3)
    give the roll/pitch rates and accelerations, and the yaw convention y_c . b1 = 0 differentiated
    once and twice gives the z components.
    """
    t = mass * acc.T
    t[2] += mass * gravity
    b3, b3d, b3dd, thrust = _normalize(t, mass * jerk.T, mass * snap.T)
    cy, sy = np.cos(yaw), np.sin(yaw)
    zero = np.zeros_like(yaw)
    yc = np.array([-sy, cy, zero])
    w = _cross(yc, b3)
    b1 = w / np.sqrt(_dot(w, w))
    b2 = _cross(b3, b1)
    wx = -_dot(b2, b3d)
    wy = _dot(b1, b3d)
    yb2, yb3 = _dot(yc, b2), _dot(yc, b3)
    moving_yaw = bool(np.any(yaw_rate) or np.any(yaw_acc))
    if moving_yaw:
        ycd = np.array([-cy, -sy, zero]) * yaw_rate
        ycdd = np.array([sy, -cy, zero]) * yaw_rate ** 2 + np.array([-cy, -sy, zero]) * yaw_acc
        wz = (wy * yb3 - _dot(ycd, b1)) / yb2
    else:
        wz = wy * yb3 / yb2
    ax = -_dot(b2, b3dd) + wy * wz
    ay = _dot(b1, b3dd) - wx * wz
    num = ay * yb3 - wx * (wy * yb2 + wz * yb3)
    if moving_yaw:
        num = num - _dot(ycdd, b1) - 2.0 * (wz * _dot(ycd, b2) - wy * _dot(ycd, b3))
    az = num / yb2
    R = np.stack([b1.T, b2.T, b3.T], axis=-1)
    return R, np.array([wx, wy, wz]), np.array([ax, ay, az]), thrust, (b1, b2, b3)


# ---------------------------------------------------------------------------------- fast (planar) path
def _fast(model, fk: PlanarKinematics, acc_b, omega, omega_dot, q, qd, qdd):
    """Torque about the CoG, CoG offset, rotor positions and the joint-torque pieces, vectorised.

    acc_b (3, K): specific force a - g of the CoG in base axes; omega, omega_dot (3, K) base axes.
    Planar vectors are held as complex numbers x + iy (base-frame xy) plus a real z, so that
    (a x b)_xy = i (a_z b_xy - b_z a_xy), (a x b)_z = Im(conj(a_xy) b_xy), and a body rotated by the
    yaw theta has base-frame inertia I_b with I_b u = p u + kappa e^{2i theta} conj(u_xy) + gamma
    e^{i theta} u_z (xy) and Re(conj(gamma e^{i theta}) u_xy) + c u_z (z), where p = (Ixx+Iyy)/2,
    kappa = (Ixx-Iyy)/2 + i Ixy, gamma = Ixz + i Iyz, c = Izz of the body-frame central inertia.
    """
    th = fk.alpha_cum + q @ fk.q_to_theta                # (K, nb) body yaw angles
    thd = qd @ fk.q_to_theta
    thdd = qdd @ fk.q_to_theta
    K = q.shape[0]
    e = np.exp(1j * th)
    ithd = 1j * thd                                      # d/dt e^{i theta} = i theta_dot e^{i theta}
    rot2 = 1j * thdd - thd * thd                         # d2/dt2 e^{i theta} = (i theta_ddot - theta_dot^2) e^{i theta}
    par = fk.parent_full
    X = e[:, par] * fk.tau_full                          # joint-origin increments (K, nb), base column 0
    O = np.concatenate([X, ithd[:, par] * X, rot2[:, par] * X]) @ fk.path
    o_b, od_b, odd_b = O[:K], O[K:2 * K], O[2 * K:]      # body joint-frame origins and their derivatives
    Y = e * fk.lever_xy
    c = o_b + Y                                          # body CoGs, xy (complex)
    cd = od_b + ithd * Y
    cdd = odd_b + rot2 * Y
    m, M, cz = fk.mass, fk.total_mass, fk.cz
    G = (c @ m) / M                                      # CoG xy (K,)
    Gz = fk.Gz
    wxy = (omega[0] + 1j * omega[1])[:, None]
    wz = omega[2][:, None]
    axy = (omega_dot[0] + 1j * omega_dot[1])[:, None]
    az = omega_dot[2][:, None]
    w2 = (omega * omega).sum(0)[:, None]
    # body CoG accelerations relative to the base origin's: wd x c + w (w.c) - c |w|^2 + 2 w x cd + cdd
    wdotc = (np.conj(wxy) * c).real + wz * cz
    Axy = 1j * (az * c - cz * axy) + wxy * wdotc - c * w2 + 2j * wz * cd + cdd
    Az = (np.conj(axy) * c).imag + wz * wdotc - cz * w2 + 2.0 * (np.conj(wxy) * cd).imag
    # body inertia terms in base axes: I_b Wd + W x I_b W, W = w + thd e_z
    kap = fk.kappa * (e * e)
    gam = fk.gamma * e
    Wz = wz + thd
    Dxy = axy - ithd * wxy
    Dz = az + thdd
    cw = np.conj(wxy)
    LWxy = fk.p_in * wxy + kap * cw
    LWxy += gam * Wz
    LWz = (np.conj(gam) * wxy).real + fk.c_in * Wz
    nxy = fk.p_in * Dxy + kap * np.conj(Dxy)
    nxy += gam * Dz
    nxy += 1j * (Wz * LWxy - LWz * wxy)
    nz = (np.conj(gam) * Dxy).real + fk.c_in * Dz + (cw * LWxy).imag
    # rate of change of angular momentum about the CoG (base axes): sum m d x A + n
    dxy = c - G[:, None]
    dz = cz - Gz
    mAxy, mAz = m * Axy, m * Az
    ones = fk.ones
    txy = (1j * (dz * mAxy - mAz * dxy) + nxy) @ ones
    tz = ((np.conj(dxy) * mAxy).imag + nz) @ ones
    torque = np.array([txy.real, txy.imag, tz])
    # true accelerations: base origin acceleration chosen so the CoG has the requested one (includes -g)
    A0xy = (acc_b[0] + 1j * acc_b[1]) - (mAxy @ ones) / M
    Fxy = mAxy + m * A0xy[:, None]
    Lzb = (np.conj(c) * Fxy).imag + nz                   # z-moment of each body about the base origin
    o = o_b[:, 1:]
    joint_moment = Lzb @ fk.sub - (np.conj(o) * (Fxy @ fk.sub)).imag    # (K, n), before rotors
    rb = fk.rotor_body
    rotors = o_b[:, rb] + e[:, rb] * fk.rotor_xy          # (K, N) rotor hubs xy, base frame
    return torque, np.stack([G.real, G.imag, np.full(K, Gz)], 1), rotors, joint_moment


def _solve_allocation(model, fk, rotors_xy, G, thrust, torque):
    """Rotor thrusts from [thrust, torque about the CoG] (planar model, vectorised over K).

    A(q) = L A_r with A_r the allocation about the base origin and L unit lower-triangular (it only
    adds G x thrust to the torque rows), so A f = w <=> A_r f = L^-1 w, det(A A^T) = det(A_r A_r^T),
    and when the rotor hubs do not move in the base frame (link joints still, only the racket
    swinging) one solve with K right-hand sides serves the whole grid.
    """
    K = thrust.shape[0]
    N = model.n_rotors
    sign = fk.rotor_sign
    drag = -model.drag_ratio * model.rotor_spin * sign
    Gx, Gy = G[:, 0], G[:, 1]
    w = np.stack([thrust, torque[0] + Gy * thrust, torque[1] - Gx * thrust, torque[2]])   # (4, K) = L^-1 w
    rx, ry = rotors_xy.real, rotors_xy.imag
    f = np.full((K, N), np.nan)
    ell, c = model.allocation_length, (model.drag_ratio if model.drag_ratio > 0 else model.allocation_length)
    if np.abs(rotors_xy - rotors_xy[0]).max() < 1e-12:
        # rotors still in the base frame: kappa in closed form (see model.allocation_condition), with
        # G = D L S L^T D, S = A_r A_r^T: tr G from the CoG-centred row norms, and
        # tr G^-1 = u^T S^-1 u + l^2 (S^-1_11 + S^-1_22) + c^2 S^-1_33, u = (1, Gy, -Gx, 0)
        x0, y0 = rx[0], ry[0]
        Ar = np.vstack([sign, y0 * sign, -x0 * sign, drag])
        S = Ar @ Ar.T
        n1 = (y0 * y0).sum() - 2.0 * Gy * y0.sum() + N * Gy * Gy          # |row 1 of A|^2
        n2 = (x0 * x0).sum() - 2.0 * Gx * x0.sum() + N * Gx * Gx
        trG = N + (n1 + n2) / ell**2 + (drag @ drag) / c**2
        scale = np.array([1.0, ell, ell, c])
        Ds = S / np.outer(scale, scale)                                     # D S D, D = diag(1, 1/l, 1/l, 1/c)
        if np.linalg.det(Ds) <= 1e-24 * (np.trace(Ds) / 4.0) ** 4:       # collinear: singular all along
            return f, np.zeros(K)
        H = np.linalg.inv(S)
        uHu = H[0, 0] + Gy * Gy * H[1, 1] + Gx * Gx * H[2, 2] + 2.0 * Gy * H[0, 1] - 2.0 * Gx * H[0, 2] \
            - 2.0 * Gx * Gy * H[1, 2]
        trGi = uHu + ell**2 * (H[1, 1] + H[2, 2]) + c**2 * H[3, 3]
        cond = 4.0 / np.sqrt(trG * trGi)
        ok = cond >= model.singular_tolerance
        if ok.all():
            f = (Ar.T @ np.linalg.solve(S, w)).T if N != 4 else np.linalg.solve(Ar, w).T
        elif ok.any():
            f[ok] = ((Ar.T @ np.linalg.solve(S, w[:, ok])).T if N != 4 else np.linalg.solve(Ar, w[:, ok]).T)
        return f, cond
    A = np.empty((K, 4, N))
    A[:, 0] = sign
    A[:, 1] = (ry - Gy[:, None]) * sign
    A[:, 2] = -(rx - Gx[:, None]) * sign
    A[:, 3] = drag
    cond = allocation_condition(A, ell, model.drag_ratio)
    ok = cond >= model.singular_tolerance
    if ok.any():
        Ar = np.empty((int(ok.sum()), 4, N))
        Ar[:, 0] = sign
        Ar[:, 1] = ry[ok] * sign
        Ar[:, 2] = -rx[ok] * sign
        Ar[:, 3] = drag
        rhs = w.T[ok][:, :, None]
        if N == 4:
            f[ok] = np.linalg.solve(Ar, rhs)[:, :, 0]
        else:
            ArT = np.swapaxes(Ar, 1, 2)
            f[ok] = (ArT @ np.linalg.solve(Ar @ ArT, rhs))[:, :, 0]
    return f, cond


# ---------------------------------------------------------------------------------- lean fast path
# The functions below are the default path. They compute what flatness / _fast / _solve_allocation
# compute, with fewer and larger numpy operations: per call the cost is dominated by numpy's
# per-operation overhead (a few microseconds each), not by the K samples. Results agree with the
# general functions above to rounding (tests/robot/test_robot_wholebody_fast.py).
def _packed_inputs(model, p, v, a, j, s, yaw, q, qd, qdd, yaw_rate, yaw_acc):
    """Validated inputs as one (K, 15 + 3n) array [a | j | s | p | v | q | q_dot | q_ddot] and the
    yaw arguments (float when scalar, else (K,) arrays). Bad input raises the same ValueError as
    :func:`_inputs` (which it falls back to)."""
    n = model.n_joints
    xs = [x if type(x) is np.ndarray and x.dtype == np.float64 else np.asarray(x, dtype=float)
          for x in (a, j, s, p, v, q, qd, qdd)]
    K = xs[3].shape[0] if xs[3].ndim == 2 else -1
    ok = K >= 1
    if ok:
        for i, x in enumerate(xs):
            if x.ndim != 2 or x.shape[0] != K or x.shape[1] != (3 if i < 5 else n):
                ok = False
                break
    ys = []
    for y in (yaw, yaw_rate, yaw_acc):
        if type(y) is float or type(y) is int or np.ndim(y) == 0:
            ys.append(float(y))
        else:
            y = np.asarray(y, dtype=float)
            ok = ok and y.shape == (K,)
            ys.append(y)
    if ok:
        packed = np.concatenate(xs, axis=1)
        with np.errstate(over="ignore", invalid="ignore"):
            total = float(packed.sum())
            for y in ys:
                total += float(np.sum(y)) if type(y) is not float else y
        if math.isfinite(total):
            return K, packed, ys[0], ys[1], ys[2]
    # not the plain layout, or not finite: the general validation raises the precise error or
    # normalises (e.g. (3,) vectors for K = 1)
    p, v, a, j, s, yaw_, q, qd, qdd, yr, ya = _inputs(model, p, v, a, j, s, yaw, q, qd, qdd, yaw_rate, yaw_acc)
    packed = np.concatenate([a, j, s, p, v, q, qd, qdd], axis=1)
    return p.shape[0], packed, ys[0] if type(ys[0]) is float else yaw_, \
        ys[1] if type(ys[1]) is float else yr, ys[2] if type(ys[2]) is float else ya


def _flatness_rows(mass, gravity, T, yaw):
    """flatness() for a constant yaw with zero yaw rate and acceleration, in base axes.

    T: rows 0-2 acceleration, 3-5 jerk, 6-8 snap ((>= 9, K), contiguous). With t = m (a + g e3),
    n = |t|, b3 = t/n, r = m/n: R^T b3_dot = r (b1.j, b2.j, 0) and
    R^T b3_ddot = (r b1.s - 2 w_y r b3.j, r b2.s + 2 w_x r b3.j, .) (derivatives of t/|t|, using
    b1.b3 = b2.b3 = 0), so w_x = -r b2.j, w_y = r b1.j; b1 = normalize(y_c x b3),
    b2 = b3 x b1 = (y_c - b3 (b3.y_c)) / |y_c x b3|. Returns B (3, 3, K) = [b1, b2, b3] (rows of
    R^T), the body rate and angular acceleration components (K,) and the thrust n (K,).
    """
    t = mass * T[0:3]
    t[2] += mass * gravity
    n = np.sqrt(_ONES3 @ (t * t))
    b3 = t / n
    cy, sy = math.cos(yaw), math.sin(yaw)
    yc = np.array([-sy, cy, 0.0])
    w = np.array([[0.0, 0.0, cy], [0.0, 0.0, sy], [-cy, -sy, 0.0]]) @ b3     # y_c x b3
    nw = np.sqrt(_ONES3 @ (w * w))
    yb3 = yc @ b3
    B = np.empty((3, 3, t.shape[1]))
    np.divide(w, nw, out=B[0])
    np.divide(yc[:, None] - b3 * yb3, nw, out=B[1])
    B[2] = b3
    yb2 = yc @ B[1]
    W = (B[:, None] * T[3:9].reshape(2, 3, -1)[None]).sum(2) * (mass / n)  # (3, 2, K): r b_i.j, r b_i.s
    wx = -W[1, 0]
    wy = W[0, 0]
    ndp = W[2, 0]
    wz = wy * (yb3 / yb2)
    two_nd = 2.0 * ndp
    ax = wy * wz - (W[1, 1] + wx * two_nd)
    ay = W[0, 1] - wy * two_nd - wx * wz
    az = (ay * yb3 - wx * (wy * yb2 + wz * yb3)) / yb2
    return B, wx, wy, wz, ax, ay, az, n


def _fast_rows(fk, K, Q, wx, wy, wz, ax, ay, az):
    """_fast with the joint rows packed (Q = [q | q_dot | q_ddot], (K, 3n)) and the base specific
    force along base z (its x, y components are 0: b1 and b2 are orthogonal to a + g e3).
    Returns the torque about the CoG (txy complex, tz), G xy (complex), rotor hubs, joint moments."""
    nb = fk.nb
    TH = Q @ fk.q3_to_theta
    th = TH[:, :nb] + fk.alpha_cum
    e = np.empty((K, nb), complex)                # e^{i theta}: cos/sin on reals, 2x faster than np.exp
    np.cos(th, out=e.real)
    np.sin(th, out=e.imag)
    thd = TH[:, nb:2 * nb]
    thdd = TH[:, 2 * nb:]
    D = np.empty((3, K, nb), complex)             # 1, d/dt, d2/dt2 of e^{i theta} over e^{i theta}
    D[0] = 1.0
    np.multiply(thd, 1j, out=D[1])
    np.multiply(thdd, 1j, out=D[2])
    D[2] -= thd * thd
    De = D * e                                    # e^{i theta} and its two time derivatives
    O = De @ fk.parent_path                       # joint origins and derivatives
    C = O + De * fk.lever_xy                      # body CoGs xy and derivatives
    c, cd, cdd = C[0], C[1], C[2]
    m, M, cz = fk.mass, fk.total_mass, fk.cz
    G = (c @ m) / M
    wxy = (wx + 1j * wy)[:, None]
    axy = (ax + 1j * ay)[:, None]
    wzc = wz[:, None]
    azc = az[:, None]
    w2 = (wx * wx + wy * wy + wz * wz)[:, None]
    cw = np.conj(wxy)
    wdotc = (cw * c).real + wzc * cz
    Axy = c * (1j * azc - w2)                     # accumulated in place (the same order of sums)
    Axy += axy * fk.m_icz
    Axy += wxy * wdotc
    Axy += cd * (2j * wzc)
    Axy += cdd
    Az = (np.conj(axy) * c).imag + wzc * wdotc - cz * w2 + 2.0 * (cw * cd).imag
    kap = fk.kappa * (e * e)
    gam = fk.gamma * e
    cgam = np.conj(gam)
    Wz = wzc + thd
    Dxy = axy - D[1] * wxy
    Dz = azc + thdd
    LWxy = fk.p_in * wxy + kap * cw
    LWxy += gam * Wz
    LWz = (cgam * wxy).real + fk.c_in * Wz
    nxy = fk.p_in * Dxy + kap * np.conj(Dxy)
    nxy += gam * Dz
    nxy += 1j * (Wz * LWxy - LWz * wxy)
    nz = (cgam * Dxy).real + fk.c_in * Dz + (cw * LWxy).imag
    dxy = c - G[:, None]
    mAxy = m * Axy
    ones = fk.ones
    txy = (1j * (fk.dz * mAxy - (m * Az) * dxy) + nxy) @ ones
    tz = ((np.conj(dxy) * mAxy).imag + nz) @ ones
    Fxy = mAxy - m * ((mAxy @ ones) / M)[:, None]
    Lzb = (np.conj(c) * Fxy).imag + nz
    joint_moment = Lzb @ fk.sub - (np.conj(O[0, :, 1:]) * (Fxy @ fk.sub)).imag
    rb = fk.rotor_body
    rotors = O[0][:, rb] + e[:, rb] * fk.rotor_xy
    return txy, tz, G, rotors, joint_moment


def _static_allocation(model, fk, rotors0):
    """Per rotor layout (hubs fixed in the base frame) constants of _solve_allocation's closed form,
    cached: the inverse (N = 4) or min-norm map, and trG, trG^-1 as quadratics in the CoG (Gx, Gy)."""
    key = rotors0.tobytes()
    hit = fk.allocation_cache.get(key)
    if hit is not None:
        return hit
    N = model.n_rotors
    sign = fk.rotor_sign
    drag = -model.drag_ratio * model.rotor_spin * sign
    ell, c = model.allocation_length, (model.drag_ratio if model.drag_ratio > 0 else model.allocation_length)
    x0, y0 = rotors0.real, rotors0.imag
    Ar = np.vstack([sign, y0 * sign, -x0 * sign, drag])
    S = Ar @ Ar.T
    scale = np.array([1.0, ell, ell, c])
    Ds = S / np.outer(scale, scale)
    if np.linalg.det(Ds) <= 1e-24 * (np.trace(Ds) / 4.0) ** 4:
        out = None
    else:
        H = np.linalg.inv(S)
        solve = np.linalg.inv(Ar) if N == 4 else Ar.T @ H
        # monomials [1, Gx, Gy, Gx^2, Gy^2, Gx Gy] -> trG, trG^-1
        coef = np.zeros((6, 2))
        coef[:, 0] = [N + ((y0 * y0).sum() + (x0 * x0).sum()) / ell**2 + (drag @ drag) / c**2,
                      -2.0 * x0.sum() / ell**2, -2.0 * y0.sum() / ell**2, N / ell**2, N / ell**2, 0.0]
        coef[:, 1] = [H[0, 0] + ell**2 * (H[1, 1] + H[2, 2]) + c**2 * H[3, 3], -2.0 * H[0, 2], 2.0 * H[0, 1],
                      H[2, 2], H[1, 1], -2.0 * H[1, 2]]
        out = (solve, coef)
    if len(fk.allocation_cache) > 64:
        fk.allocation_cache.clear()
    fk.allocation_cache[key] = out
    return out


def _allocate_rows(model, fk, K, rotors, G, thrust, txy, tz):
    """_solve_allocation with the static-layout constants cached (see _static_allocation)."""
    Gx, Gy = G.real, G.imag
    if K == 1 or np.abs(rotors - rotors[0]).max() < 1e-12:
        st = _static_allocation(model, fk, rotors[0])
        if st is None:                                # collinear: singular all along
            return np.full((K, model.n_rotors), np.nan), np.zeros(K)
        solve, coef = st
        mono = np.empty((K, 6))
        mono[:, 0] = 1.0
        mono[:, 1] = Gx
        mono[:, 2] = Gy
        np.multiply(Gx, Gx, out=mono[:, 3])
        np.multiply(Gy, Gy, out=mono[:, 4])
        np.multiply(Gx, Gy, out=mono[:, 5])
        tr = mono @ coef
        cond = 4.0 / np.sqrt(tr[:, 0] * tr[:, 1])
        w = np.empty((4, K))
        w[0] = thrust
        np.add(txy.real, Gy * thrust, out=w[1])
        np.subtract(txy.imag, Gx * thrust, out=w[2])
        w[3] = tz
        f = (solve @ w).T
        if not (cond >= model.singular_tolerance).all():
            f = f.copy()
            f[~(cond >= model.singular_tolerance)] = np.nan
        return f, cond
    torque = np.array([txy.real, txy.imag, tz])
    return _solve_allocation(model, fk, rotors, np.stack([Gx, Gy], 1), thrust, torque)


def _inverse_fast(model, fk, K, packed, yaw, yr, ya) -> InverseDynamics:
    T = np.ascontiguousarray(packed[:, :9].T)
    with np.errstate(invalid="ignore", divide="ignore"):
        if type(yaw) is float and type(yr) is float and type(ya) is float and yr == 0.0 and ya == 0.0:
            B, wx, wy, wz, ax, ay, az, thrust = _flatness_rows(model.mass, model.gravity, T, yaw)
            R = np.ascontiguousarray(B.transpose(2, 1, 0))
        else:
            yaw_, yr_, ya_ = (np.full(K, y) if type(y) is float else y for y in (yaw, yr, ya))
            R, omega, omega_dot, thrust, bs = flatness(model.mass, model.gravity, packed[:, 0:3], packed[:, 3:6],
                                                       packed[:, 6:9], yaw_, yr_, ya_)
            B = np.stack(bs)
            wx, wy, wz = omega
            ax, ay, az = omega_dot
        txy, tz, G, rotors, joint_moment = _fast_rows(fk, K, packed[:, 15:], wx, wy, wz, ax, ay, az)
        f, cond = _allocate_rows(model, fk, K, rotors, G, thrust, txy, tz)
        joint_torques = joint_moment * fk.sign[1:] + f @ fk.drag_to_joint
    Gxyz = np.empty((3, K))
    Gxyz[0] = G.real
    Gxyz[1] = G.imag
    Gxyz[2] = fk.Gz
    base_position = packed[:, 9:12] - (B * Gxyz[:, None, :]).sum(0).T
    return InverseDynamics(attitude=R, body_rate=np.stack([wx, wy, wz], 1),
                           angular_acceleration=np.stack([ax, ay, az], 1), total_thrust=thrust,
                           torque=np.stack([txy.real, txy.imag, tz], 1), rotor_thrusts=f,
                           joint_torques=joint_torques, allocation_condition=cond, base_position=base_position)


def inverse_dynamics(model, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q, q_dot,
                     q_ddot, *, yaw_rate=0.0, yaw_acceleration=0.0, method="fast") -> InverseDynamics:
    """Whole-body inverse dynamics over K samples (module docstring: method, grid, conventions).

    Inputs: cog_* (K, 3) world frame; yaw scalar or (K,) (ZYX yaw of the base link; yaw_rate and
    yaw_acceleration default to 0, the paper's fixed yaw); q, q_dot, q_ddot (K, n_joints).
    """
    if method == "fast" and model._fast is not None:
        return _inverse_fast(model, model._fast, *_packed_inputs(model, cog_position, cog_velocity, cog_acceleration,
                                                                 cog_jerk, cog_snap, yaw, q, q_dot, q_ddot,
                                                                 yaw_rate, yaw_acceleration))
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
        cond[k] = allocation_condition(A, model.allocation_length, model.drag_ratio)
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
def _check_times(times):
    """``times`` as a float array, validated (finite, 1-D, strictly increasing)."""
    t = times if type(times) is np.ndarray and times.dtype == np.float64 else np.asarray(times, dtype=float)
    if t.ndim == 1 and t.shape[0] >= 1 and math.isfinite(t[0]) and math.isfinite(t[-1]) \
            and (t.shape[0] == 1 or float(np.diff(t).min()) > 0):
        return t          # finite ends and positive steps (NaN fails the min): all finite, increasing
    if t.ndim != 1 or t.shape[0] < 1 or not np.all(np.isfinite(t)):
        raise ValueError(f"times: expected a finite 1-D array, got shape {t.shape}")
    raise ValueError("times: must be strictly increasing")


def _check_margin(thrust_margin) -> float:
    margin = float(thrust_margin)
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
    t = _check_times(times)
    margin = _check_margin(thrust_margin)
    ids = inverse_dynamics(model, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q, q_dot,
                           q_ddot, yaw_rate=yaw_rate, yaw_acceleration=yaw_acceleration, method=method)
    K = t.shape[0]
    if ids.total_thrust.shape[0] != K:
        raise ValueError(f"times: {K} samples but the trajectory arguments have {ids.total_thrust.shape[0]}")
    qa = q if type(q) is np.ndarray and q.ndim == 2 else np.atleast_2d(np.asarray(q, dtype=float))
    qda = q_dot if type(q_dot) is np.ndarray and q_dot.ndim == 2 else np.atleast_2d(np.asarray(q_dot, dtype=float))
    return _evaluate(model, t, ids, qa, qda, margin)


def check_whole_body_pieces(model, pieces, thrust_margin=0.0, *, method="fast") -> list:
    """:func:`check_whole_body` on several trajectory pieces with one inverse-dynamics evaluation.

    ``pieces``: a sequence of tuples ``(times, cog_position, cog_velocity, cog_acceleration, cog_jerk,
    cog_snap, yaw, q, q_dot, q_ddot)`` laid out as the arguments of ``check_whole_body`` (fixed yaw:
    yaw rate and acceleration 0). Returns one :class:`WholeBodyCheck` per piece, equal to calling
    ``check_whole_body`` on each piece alone (same sampling error per piece, same first limit and
    time; the inverse-dynamics fields are views into the joint evaluation): the pieces are
    concatenated, evaluated once (numpy's per-call overhead, not the samples, dominates the cost),
    and checked one by one. The pieces' times need not continue one another.
    """
    pieces = list(pieces)
    if method not in ("fast", "pinocchio"):
        raise ValueError(f"method: expected 'fast' or 'pinocchio', got {method!r}")
    if not pieces:
        return []
    margin = _check_margin(thrust_margin)
    times, packs, yaws = [], [], []
    for k, piece in enumerate(pieces):
        if len(piece) != 10:
            raise ValueError(f"pieces[{k}]: expected (times, cog_position, cog_velocity, cog_acceleration, cog_jerk, "
                             f"cog_snap, yaw, q, q_dot, q_ddot), got {len(piece)} items")
        t = _check_times(piece[0])
        K, packed, yaw, _, _ = _packed_inputs(model, *piece[1:], 0.0, 0.0)
        if K != t.shape[0]:
            raise ValueError(f"pieces[{k}] times: {t.shape[0]} samples but the trajectory arguments have {K}")
        times.append(t)
        packs.append(packed)
        yaws.append(yaw)
    P = packs[0] if len(packs) == 1 else np.concatenate(packs)
    Ktot = P.shape[0]
    if all(type(y) is float and y == yaws[0] for y in yaws):
        yaw = yaws[0]                               # one fixed yaw: the scalar (fast) flatness path
    else:
        yaw = np.concatenate([np.full(t.shape[0], y) if type(y) is float else y for t, y in zip(times, yaws)])
    n = model.n_joints
    if method == "fast" and model._fast is not None:
        ids = _inverse_fast(model, model._fast, Ktot, P, yaw, 0.0, 0.0)
    else:
        ids = inverse_dynamics(model, P[:, 9:12], P[:, 12:15], P[:, 0:3], P[:, 3:6], P[:, 6:9], yaw,
                               P[:, 15:15 + n], P[:, 15 + n:15 + 2 * n], P[:, 15 + 2 * n:], method=method)
    out = []
    start = 0
    for t in times:
        K = t.shape[0]
        sl = slice(start, start + K)
        start += K
        part = ids if len(packs) == 1 else InverseDynamics(**{f: getattr(ids, f)[sl] for f in _ID_FIELDS})
        out.append(_evaluate(model, t, part, P[sl, 15:15 + n], P[sl, 15 + n:15 + 2 * n], margin))
    return out


_ID_FIELDS = tuple(InverseDynamics.__dataclass_fields__)


def _sampling_error(t, f, good) -> float:
    K = t.shape[0]
    err = 0.0
    if K >= 3:
        dt = np.diff(t)
        if dt.max() - dt.min() <= 1e-9 * dt.max():     # uniform grid: h^2 f'' ~ second difference
            e = np.abs(f[2:] - 2.0 * f[1:-1] + f[:-2])
        else:
            h1, h2 = dt[:-1, None], dt[1:, None]
            # h^2 f'' from the second divided difference, h the larger neighbouring step
            e = np.abs(2.0 * ((f[2:] - f[1:-1]) / h2 - (f[1:-1] - f[:-2]) / h1) / (h1 + h2)) * np.maximum(h1, h2) ** 2
        if good is None:                                # every sample's thrusts computed (/8 is exact)
            return float(e.max()) / 8.0
        e = np.max(e, axis=1) / 8.0
        mask = good[2:] & good[1:-1] & good[:-2]
        if mask.any():
            err = float(np.max(e[mask]))
    return err


def _evaluate(model, t, ids, qa, qda, margin) -> WholeBodyCheck:
    """The limits of check_whole_body on computed inverse dynamics (first binding one, its time)."""
    f = ids.rotor_thrusts
    tau = ids.joint_torques
    tol = 1e-9
    with np.errstate(over="ignore", invalid="ignore"):
        total = float(f.sum()) + float(tau.sum()) + float(ids.total_thrust.sum()) + float(ids.torque.sum()) \
            + float(ids.attitude.sum())
    if math.isfinite(total):
        # fast path: every sample finite and not singular (singular samples have NaN thrusts), so
        # only the limits remain; if none is crossed anywhere the trajectory is feasible
        err = _sampling_error(t, f, None)
        lo = model.thrust_min + margin + err
        hi = model.thrust_max - margin - err
        if not ((qa < model.joint_position_min - tol).any() or (qa > model.joint_position_max + tol).any()
                or (np.abs(qda) > model.joint_velocity_max + tol).any() or (f < lo).any() or (f > hi).any()
                or (np.abs(tau) > model.joint_torque_max).any()):
            return WholeBodyCheck(feasible=True, reason="ok", time=None, index=None, sampling_error=err,
                                  inverse_dynamics=ids)
    # a row sum is finite only if every entry is (physical magnitudes never overflow)
    finite_state = np.isfinite(ids.total_thrust + ids.attitude[:, :, 0] @ _ONES3 + ids.torque @ _ONES3)
    good = np.isfinite(f.sum(1))                       # thrusts computed (not singular, not NaN)
    good_tau = np.isfinite(tau.sum(1))
    singular = finite_state & (ids.allocation_condition < model.singular_tolerance)
    nonfinite = ~finite_state | (finite_state & ~singular & ~(good & good_tau))
    err = _sampling_error(t, f, good)
    lo = model.thrust_min + margin + err
    hi = model.thrust_max - margin - err
    flags = {
        "non_finite": nonfinite,
        "singular_allocation": singular,
        "joint_angle": ((qa < model.joint_position_min - tol) | (qa > model.joint_position_max + tol)).any(1),
        "joint_velocity": (np.abs(qda) > model.joint_velocity_max + tol).any(1),
        "rotor_low": good & (f < lo).any(1),
        "rotor_high": good & (f > hi).any(1),
        "joint_torque": good_tau & (np.abs(tau) > model.joint_torque_max).any(1),
    }
    first, reason = None, "ok"
    for name in _REASONS:
        idx = np.flatnonzero(flags[name])
        if idx.size and (first is None or idx[0] < first):
            first, reason = int(idx[0]), name
    return WholeBodyCheck(feasible=first is None, reason=reason, time=None if first is None else float(t[first]),
                          index=first, sampling_error=err, inverse_dynamics=ids)
