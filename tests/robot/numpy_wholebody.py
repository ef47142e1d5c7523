"""The numpy implementation of the whole-body fast path that preceded the C++ kernels
(aerialswing/wholebody.hpp), kept here as a test oracle: the previous implementation's outputs
recomputed independently (vectorised complex-array code, a different arrangement of the same
published maths). Moved from ``src/aerialswing/robot/wholebody.py``: ``PlanarKinematics`` (the constant tables,
built from the structure the package reads off the Pinocchio model, ``planar_structure``),
``flatness``, ``_fast``, ``_solve_allocation`` and
``_sampling_error``. Not used by the package.
"""

import numpy as np

from aerialswing.robot.model import allocation_condition
from aerialswing.robot.wholebody import planar_structure


class PlanarKinematics:
    """Constant tables of a planar multilink extracted from its Pinocchio model (see module doc)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    @classmethod
    def from_model(cls, model) -> "PlanarKinematics | None":
        st = planar_structure(model)         # the structure as the package reads it
        if st is None:
            return None
        parent, alpha, tau, sign = st["parent"], st["alpha"], st["offset"], st["axis_sign"]
        nb = len(parent)                     # bodies: base (free flyer) and one per movable joint
        n = model.n_joints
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
        mass, lever = st["body_mass"], st["lever"]
        Ic = st["inertia"].reshape(nb, 3, 3)
        rotor_rho, rotor_sign = st["rotor_hub"], st["rotor_axis"]
        rotor_body = st["rotor_body"]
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
