"""The flight controller: CoG position/velocity loop, geometric attitude loop, allocation, servos.

It sees only a :class:`StateEstimate` and a reference (a ``SwingPlan`` or anything with the
same ``sample(t)``), and writes an :class:`ActuatorCommand`; it never touches MuJoCo.

Structure (one call of :meth:`Controller.update`, run at ``rate_hz``, default 500 Hz):

1. CoG state from the base-link estimate: ``p = p_b + R c(q)``,
   ``v = v_b + (R omega_b) x (R c) + R (dc/dq) q_dot`` (``c(q) = model.cog(q)``, ``dc/dq`` by
   central differences).
2. Position/velocity loop (PID, gains per axis) on the reference with its acceleration
   feed-forward: ``a_cmd = a_ref + Kp e_p + Kd e_v + Ki int e_p``; errors are clamped
   (``position_error_max``, ``acceleration_max``) so a large disturbance (the hit) is recovered
   with bounded tilt. Force ``F = m (a_cmd + g e_z)``; desired thrust axis ``F/|F|`` and yaw give
   ``R_des``; collective thrust ``T = F . z_b``.
3. Attitude loop (geometric, Lee et al. 2010) with the body-rate feed-forward from the jerk
   (``h = m/T (j - (z.j) z)``, ``omega_des = (-h.y_d, h.x_d, 0)``, or the plan's ``body_rate``),
   scaled by the inertia about the CoG for the *current* joint angles:
   ``tau = tau_ff + I(q) (-K_R e_R - K_w e_w)``; ``tau_ff`` is the torque the plan's feed-forward
   rotor thrusts make through ``A(q)`` -- it contains the swing's reaction torques from the
   whole-body inverse dynamics -- or ``omega x I omega`` when the reference has none.
4. Allocation with ``model.allocation(q)`` and saturation priorities (``allocation.allocate``).
5. Joint servos: each joint follows the reference shaped to its velocity limit
   (``q_s`` moves toward the clamped reference by at most ``v_max dt`` per tick), and the position
   target carries the velocity and inertia feed-forward through the servo's own PD law:
   ``q_target = q_s + (k_v q_dot_ref + J q_ddot_ref) / k_p``, which makes the servo torque
   ``k_p (q_s - q) + k_v (q_dot_ref - q_dot) + J q_ddot_ref``. ``J`` is the joint's diagonal entry of
   the model's mass matrix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aerialswing.control.allocation import allocate_floats
from aerialswing.control.state import ActuatorCommand, StateEstimate
from aerialswing.primitives._validate import as_float_array, check_ranges, ranges_doc

GRAVITY = 9.80665   # m/s²: standard gravity, the default when the model states none
_ZERO3 = np.zeros(3)


def _vee(m: np.ndarray) -> np.ndarray:
    return np.array([m[2, 1], m[0, 2], m[1, 0]])


def _hat(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _cross(a, b) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _norm(v) -> float:
    return math.sqrt(float(v @ v))


def yaw_of(rotation: np.ndarray) -> float:
    """ZYX yaw of a rotation matrix."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def desired_rotation(thrust_axis: np.ndarray, yaw: float) -> np.ndarray:
    """Rotation with body z along ``thrust_axis`` and ZYX yaw ``yaw`` (the robot model's and the
    planner's convention): body x lies in the vertical plane of heading ``yaw``,
    ``x = normalize(y_c x z)`` with ``y_c = (-sin yaw, cos yaw, 0)``, ``y = z x x``."""
    zx, zy, zz = (float(v) for v in thrust_axis)
    return np.array(_desired_rotation_t(zx, zy, zz, float(yaw))).reshape(3, 3)


def body_rate_from_jerk(acceleration, jerk, yaw: float, gravity: float = GRAVITY) -> np.ndarray:
    """Body rates of ``desired_rotation(a + g e_z, yaw)`` along a trajectory with constant yaw:
    ``omega = (-z_dot . y, z_dot . x, y . x_dot)`` with ``z_dot = (j - (z.j) z) / |a + g|`` and
    ``x_dot`` from ``u = y_c x z``: ``y . x_dot = y . (y_c x z_dot) / |u|``."""
    fx, fy, fz = (float(v) for v in acceleration)
    jx, jy, jz = (float(v) for v in jerk)
    return np.array(_body_rate_t(fx, fy, fz, jx, jy, jz, float(yaw), float(gravity)))


def _desired_rotation_t(zx: float, zy: float, zz: float, yaw: float):
    """desired_rotation as a row-major 9-tuple of floats (the control loop's path: no arrays)."""
    n = math.sqrt(zx * zx + zy * zy + zz * zz)
    zx, zy, zz = zx / n, zy / n, zz / n
    c, s = math.cos(yaw), math.sin(yaw)
    ux, uy, uz = c * zz, s * zz, -s * zy - c * zx
    nu = math.sqrt(ux * ux + uy * uy + uz * uz)
    if nu < 1e-6:
        ux, uy, uz, nu = c, s, 0.0, 1.0
    xx, xy, xz = ux / nu, uy / nu, uz / nu
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    return xx, yx, zx, xy, yy, zy, xz, yz, zz


def _body_rate_t(fx: float, fy: float, fz: float, jx: float, jy: float, jz: float, yaw: float,
                 gravity: float):
    """body_rate_from_jerk for acceleration (fx, fy, fz) and jerk (jx, jy, jz), as a 3-tuple."""
    fz += gravity
    nf = math.sqrt(fx * fx + fy * fy + fz * fz)
    xx, yx, zx, xy, yy, zy, xz, yz, zz = _desired_rotation_t(fx, fy, fz, yaw)
    zj = zx * jx + zy * jy + zz * jz
    dzx, dzy, dzz = (jx - zj * zx) / nf, (jy - zj * zy) / nf, (jz - zj * zz) / nf
    c, s = math.cos(yaw), math.sin(yaw)
    ux, uy, uz = c * zz, s * zz, -s * zy - c * zx
    udx, udy, udz = c * dzz, s * dzz, -s * dzy - c * dzx
    nu = math.sqrt(ux * ux + uy * uy + uz * uz)
    return (-(dzx * yx + dzy * yy + dzz * yz), dzx * xx + dzy * xy + dzz * xz,
            (yx * udx + yy * udy + yz * udz) / nu)


@dataclass
class ControllerGains:
    """Gains in acceleration units (s^-2, s^-1, s^-3), i.e. independent of mass and inertia."""

    position_p: np.ndarray = field(default_factory=lambda: np.array([16.0, 16.0, 25.0]))
    position_d: np.ndarray = field(default_factory=lambda: np.array([7.2, 7.2, 9.0]))
    position_i: np.ndarray = field(default_factory=lambda: np.array([2.0, 2.0, 4.0]))
    integral_max: float = 1.0          # m/s^2 contribution of the integral term, per axis
    position_error_max: float = 0.6    # m, error clamp (bounded response to large errors)
    acceleration_max: float = 8.0      # m/s^2, horizontal feedback acceleration clamp
    attitude_p: np.ndarray = field(default_factory=lambda: np.array([150.0, 150.0, 9.0]))
    attitude_d: np.ndarray = field(default_factory=lambda: np.array([20.0, 20.0, 5.4]))
    tilt_max: float = np.deg2rad(40.0)  # limit of the commanded tilt from feedback

    def __post_init__(self) -> None:
        """The gains as (3,) float arrays, every number inside ``GAIN_RANGES`` (a gain of 1e308
        or a negative one made NaN thrusts mid-flight, a string a TypeError)."""
        for name in ("position_p", "position_d", "position_i", "attitude_p", "attitude_d"):
            gains = np.array(as_float_array(name, getattr(self, name)), dtype=float)
            if gains.shape != (3,):
                raise ValueError(f"{name}: must be 3 gains (x, y, z), got shape {gains.shape}")
            setattr(self, name, gains)
        check_ranges(self, GAIN_RANGES)


#: ControllerGains' plausible ranges (field: low, high, unit, reason): the defaults' loops close at
#: a few to ~12 rad/s; these bounds are loops of ~100 rad/s and more, beyond a 500 Hz controller
GAIN_RANGES = {
    "position_p": (0.0, 1e4, "1/s^2", "a 100 rad/s position loop"),
    "position_d": (0.0, 1e3, "1/s", "a 100 rad/s position loop"),
    "position_i": (0.0, 1e5, "1/s^3", "a 100 rad/s position loop"),
    "attitude_p": (0.0, 1e5, "1/s^2", "a 300 rad/s attitude loop"),
    "attitude_d": (0.0, 1e3, "1/s", "a 300 rad/s attitude loop"),
    "integral_max": (0.0, 100.0, "m/s^2", "about 10 g"),
    "position_error_max": (0.0, 100.0, "m", "default 0.6 m"),
    "acceleration_max": (0.0, 100.0, "m/s^2", "about 10 g"),
    "tilt_max": (0.0, math.pi / 2, "rad", "beyond 90 degrees the thrust points down"),
}
ControllerGains.__doc__ += ranges_doc(GAIN_RANGES)


@dataclass
class ServoModel:
    """The joint servos' PD law as the simulator (or real servo) implements it:
    ``torque = k_p (target - q) - k_v q_dot``, clipped to the torque limit."""

    stiffness: np.ndarray
    damping: np.ndarray
    velocity_max: np.ndarray
    angle_min: np.ndarray
    angle_max: np.ndarray


class Controller:
    def __init__(self, model, reference, servo: ServoModel, *, gains: ControllerGains | None = None,
                 rate_hz: float = 500.0, thrust_range: tuple[float, float] | None = None,
                 motor_time_constant: float = 0.0, use_feedforward: bool = True,
                 model_update_tolerance: float = 0.03):
        self.model = model
        self.reference = reference
        self.servo = servo
        self.gains = gains or ControllerGains()
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.mass = float(model.mass)
        self.gravity = float(getattr(model, "gravity", GRAVITY))   # the model's (9.80665 for Hydrus)
        if thrust_range is None:
            params = getattr(model, "params", {})
            rotor = params.get("rotor", {}) if isinstance(params, dict) else {}
            thrust_range = (rotor.get("thrust_min", 1.0), rotor.get("thrust_max", 20.0))
        self.thrust_min, self.thrust_max = float(thrust_range[0]), float(thrust_range[1])
        self.motor_time_constant = float(motor_time_constant)
        self.use_feedforward = use_feedforward
        self.n_joints = int(model.n_joints)
        self.model_update_tolerance = float(model_update_tolerance)
        self._cache = None
        self._set_gains()
        self._q_shaped: list | None = None      # rate-limited joint references (floats)
        self._servo_t = None                      # servo constants as float tuples
        self._joint_inertia = self._joint_inertias()
        self.last_cog = None
        self.last_reference = None
        self.last_saturation_level = 0

    def _joint_inertias(self) -> np.ndarray:
        try:
            s = np.zeros(6 + self.n_joints)
            D = np.asarray(self.model.mass_matrix(s), dtype=float)
            return np.diag(D)[6:].copy()
        except Exception:  # model without a mass matrix: no inertia feed-forward
            return np.zeros(self.n_joints)

    def use_gains(self, gains: ControllerGains) -> None:
        """Switch to ``gains`` in flight (the supervisor's safe hover), keeping what the integral
        has learnt: its contribution K_i ∫e (the steady bias, m/s²), not its state, which is
        rescaled to the new K_i and clamped to the new limit (the safe hover's K_i is a quarter
        of the swing's: the state kept as it was would drop three quarters of the bias)."""
        old = self._ki
        integral = self._integral
        self.gains = gains
        self._set_gains()
        self._integral = tuple(min(max(i * k0 / max(k1, 1e-9), -lim), lim) if k1 > 0 else 0.0
                               for i, k0, k1, lim in zip(integral, old, self._ki, self._integral_limit_t))

    def _set_gains(self) -> None:
        g = self.gains
        self._kp = tuple(float(x) for x in g.position_p)
        self._kd = tuple(float(x) for x in g.position_d)
        self._ki = tuple(float(x) for x in g.position_i)
        self._integral_limit_t = tuple(float(g.integral_max / max(float(x), 1e-9)) for x in g.position_i)
        self._cos_tilt_max = math.cos(g.tilt_max)
        self._kR = tuple(float(x) for x in np.broadcast_to(g.attitude_p, 3))
        self._kw = tuple(float(x) for x in np.broadcast_to(g.attitude_d, 3))
        self._integral = (0.0, 0.0, 0.0)

    def reset(self) -> None:
        self._set_gains()
        self._q_shaped = None

    # -- estimate helpers ------------------------------------------------------------------
    def _quantities(self, q: np.ndarray):
        """cog(q), dcog/dq, inertia_cog(q), allocation(q) and its inverse, recomputed when q moved
        by more than ``model_update_tolerance`` (rad, default 0.03) since the last evaluation; the
        CoG is corrected to first order in between (``c + dc/dq (q - q_eval)``), so its error is
        O(0.03^2 * |d2c/dq2|) < 0.1 mm, and I(q), A(q) change by < 1 % over 0.03 rad."""
        c = self._cache
        if c is not None:
            ql, q0 = q.tolist(), self._scalars[0]
            if max([abs(a - b) for a, b in zip(ql, q0)]) <= self.model_update_tolerance:
                return c[1:]
        model = self.model
        n = self.n_joints
        eps = 1e-5
        fast = getattr(model, "control_quantities", None)
        if fast is not None and np.all(np.isfinite(q)):
            # the robot model's one-call path: the same numbers as cog / inertia_cog / allocation
            cs, inertia, A = fast(q, eps)
        else:
            qs = np.repeat(q[None, :], 2 * n + 1, axis=0)
            for k in range(n):
                qs[2 * k, k] += eps
                qs[2 * k + 1, k] -= eps
            try:
                cs = np.asarray(model.cog(qs), dtype=float).reshape(2 * n + 1, 3)
            except Exception:
                cs = np.array([model.cog(x) for x in qs], dtype=float)
            inertia = np.asarray(model.inertia_cog(q), dtype=float)
            A = np.asarray(model.allocation(q), dtype=float)
        J = ((cs[0:2 * n:2] - cs[1:2 * n:2]) / (2 * eps)).T  # 3 x n
        inverse = np.linalg.pinv(A) if A.shape[0] != A.shape[1] else np.linalg.inv(A)
        self._cache = (q.copy(), cs[-1].copy(), J, inertia, A, inverse)
        # the same numbers as Python floats for the scalar arithmetic of update()
        self._scalars = (tuple(q.tolist()), tuple(cs[-1].tolist()), tuple(tuple(r) for r in J.tolist()),
                         tuple(inertia.ravel().tolist()), tuple(tuple(r) for r in A[1:4].tolist()),
                         tuple(tuple(r) for r in inverse.tolist()))
        self._inv_cols = tuple(tuple(c) for c in inverse.T.tolist())
        return self._cache[1:]

    def _cog_state_t(self, pb, Rt, vb, wb, q, qd):
        """cog_state with floats: p, v as 3-tuples (R row-major 9-tuple; q, qd float arrays)."""
        _, c0, J, _, _, _ = self._cache
        cx, cy, cz = (c0 + J @ (q - self._cache[0])).tolist()   # first-order update between evaluations
        jx, jy, jz = (J @ qd).tolist()
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = Rt
        rcx = r00 * cx + r01 * cy + r02 * cz
        rcy = r10 * cx + r11 * cy + r12 * cz
        rcz = r20 * cx + r21 * cy + r22 * cz
        w0, w1, w2 = wb
        owx = r00 * w0 + r01 * w1 + r02 * w2
        owy = r10 * w0 + r11 * w1 + r12 * w2
        owz = r20 * w0 + r21 * w1 + r22 * w2
        p = (pb[0] + rcx, pb[1] + rcy, pb[2] + rcz)
        v = (vb[0] + (owy * rcz - owz * rcy) + (r00 * jx + r01 * jy + r02 * jz),
             vb[1] + (owz * rcx - owx * rcz) + (r10 * jx + r11 * jy + r12 * jz),
             vb[2] + (owx * rcy - owy * rcx) + (r20 * jx + r21 * jy + r22 * jz))
        return p, v

    # -- the loop --------------------------------------------------------------------------
    def update(self, est: StateEstimate) -> ActuatorCommand:
        """One control tick. Written with Python floats (3-vectors and 3x3 matrices as tuples):
        at these sizes each numpy call costs more than the arithmetic it does."""
        t = est.time
        ref = self.reference.sample(t)
        self.last_reference = ref
        q = np.asarray(est.joint_positions, dtype=float)
        self._quantities(q)
        Rt = tuple(np.asarray(est.base_orientation, dtype=float).ravel().tolist())
        omega = np.asarray(est.base_angular_velocity, dtype=float).tolist()
        pb = np.asarray(est.base_position, dtype=float).tolist()
        vb = np.asarray(est.base_linear_velocity, dtype=float).tolist()
        p, v = self._cog_state_t(pb, Rt, vb, omega, q, np.asarray(est.joint_velocities, dtype=float))
        p_arr, v_arr = np.array(p), np.array(v)
        self.last_cog = (p_arr, v_arr)

        Fx, Fy, Fz, zdx, zdy, zdz = self._thrust_vector(ref, p, v)
        yaw, yaw_shift_rate = self._yaw_reference(ref, q, est)
        Rd = _desired_rotation_t(zdx, zdy, zdz, yaw)
        T = max(Fx * Rt[2] + Fy * Rt[5] + Fz * Rt[8], 0.0)
        od = self._rate_feedforward(ref, yaw, yaw_shift_rate, Rd)
        eR, tau = self._attitude_torque(ref, Rt, Rd, omega, od)
        wrench = np.array((T, *tau))
        thrusts, saturated = self._allocate((T, *tau))
        joint_targets = self._servo_targets(ref)
        return ActuatorCommand(thrusts, joint_targets, saturated,
                               {"cog_position": p_arr, "cog_velocity": v_arr,
                                "attitude_error": np.array(eR),
                                "desired_rotation": np.array(Rd).reshape(3, 3), "wrench": wrench})

    def _thrust_vector(self, ref, p, v) -> tuple:
        """The position/velocity loop (PID, saturated error and acceleration) on the reference's
        acceleration: the force to ask for (Fx, Fy, Fz) N and its direction, the desired body z,
        tilted at most ``tilt_max`` beyond the reference's own tilt."""
        g = self.gains
        kp, kd, ki = self._kp, self._kd, self._ki
        rp = ref.cog_position.tolist()
        ex, ey, ez = rp[0] - p[0], rp[1] - p[1], rp[2] - p[2]
        n_e = math.sqrt(ex * ex + ey * ey + ez * ez)
        if n_e > g.position_error_max:
            k = g.position_error_max / n_e
            ex, ey, ez = ex * k, ey * k, ez * k
        rv = ref.cog_velocity.tolist()
        evx, evy, evz = rv[0] - v[0], rv[1] - v[1], rv[2] - v[2]
        ix, iy, iz = self._integral
        lx, ly, lz = self._integral_limit_t
        dt = self.dt
        ix, iy, iz = ix + ex * dt, iy + ey * dt, iz + ez * dt
        ix = -lx if -lx > ix else (lx if lx < ix else ix)          # min(max(i, -l), l)
        iy = -ly if -ly > iy else (ly if ly < iy else iy)
        iz = -lz if -lz > iz else (lz if lz < iz else iz)
        self._integral = (ix, iy, iz)
        fx = kp[0] * ex + kd[0] * evx + ki[0] * ix
        fy = kp[1] * ey + kd[1] * evy + ki[1] * iy
        fz = kp[2] * ez + kd[2] * evz + ki[2] * iz
        h = math.sqrt(fx * fx + fy * fy)
        if h > g.acceleration_max:
            fx, fy = fx * g.acceleration_max / h, fy * g.acceleration_max / h
        gz = self.gravity
        fz = min(max(fz, -0.7 * gz), 1.2 * gz)
        ar0, ar1, ar2 = ref.cog_acceleration.tolist()
        arx, ary, arz = ar0, ar1, ar2 + gz
        m = self.mass
        Fx, Fy, Fz = m * (arx + fx), m * (ary + fy), m * (arz + fz)
        # limit the tilt that feedback can ask for beyond the reference's own tilt
        nr = math.sqrt(arx * arx + ary * ary + arz * arz)
        zrx, zry, zrz = arx / nr, ary / nr, arz / nr
        nF = math.sqrt(Fx * Fx + Fy * Fy + Fz * Fz)
        zdx, zdy, zdz = Fx / nF, Fy / nF, Fz / nF
        if zdx * zrx + zdy * zry + zdz * zrz < self._cos_tilt_max:
            ax_, ay_, az_ = zry * zdz - zrz * zdy, zrz * zdx - zrx * zdz, zrx * zdy - zry * zdx
            na = max(math.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_), 1e-12)
            ax_, ay_, az_ = ax_ / na, ay_ / na, az_ / na
            c_, s_ = math.cos(g.tilt_max), math.sin(g.tilt_max)
            cx, cy, cz = ay_ * zrz - az_ * zry, az_ * zrx - ax_ * zrz, ax_ * zry - ay_ * zrx
            zdx, zdy, zdz = c_ * zrx + s_ * cx, c_ * zry + s_ * cy, c_ * zrz + s_ * cz
        return Fx, Fy, Fz, zdx, zdy, zdz

    def _rate_feedforward(self, ref, yaw: float, yaw_shift_rate: float, Rd) -> tuple:
        """The desired body rate: the plan's (with its yaw shift), else from the jerk; plus the
        yaw's turn ψ̇ ẑ in the desired body frame (Rdᵀ ẑ: Rd's last row)."""
        if getattr(ref, "body_rate", None) is not None and self.use_feedforward:
            od0, od1, od2 = np.asarray(ref.body_rate, dtype=float).tolist()
            turn = yaw_shift_rate
        else:
            jx, jy, jz = ref.cog_jerk.tolist()
            if jx == 0.0 and jy == 0.0 and jz == 0.0:
                od0 = od1 = od2 = 0.0
            else:
                ar0, ar1, ar2 = ref.cog_acceleration.tolist()
                od0, od1, od2 = _body_rate_t(ar0, ar1, ar2, jx, jy, jz, yaw, self.gravity)
            turn = float(getattr(ref, "yaw_rate", 0.0)) + yaw_shift_rate
        if turn != 0.0:
            od0, od1, od2 = od0 + turn * Rd[6], od1 + turn * Rd[7], od2 + turn * Rd[8]
        return od0, od1, od2

    def _attitude_torque(self, ref, Rt, Rd, omega, od) -> tuple:
        """The attitude loop about the CoG with I(q), E = R_desᵀ R: (the attitude error, the
        body torque) — the feed-forward torque from the plan's rotor thrusts, else ω × Iω."""
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = Rt
        d00, d01, d02, d10, d11, d12, d20, d21, d22 = Rd
        od0, od1, od2 = od
        E00 = d00 * r00 + d10 * r10 + d20 * r20
        E01 = d00 * r01 + d10 * r11 + d20 * r21
        E02 = d00 * r02 + d10 * r12 + d20 * r22
        E10 = d01 * r00 + d11 * r10 + d21 * r20
        E11 = d01 * r01 + d11 * r11 + d21 * r21
        E12 = d01 * r02 + d11 * r12 + d21 * r22
        E20 = d02 * r00 + d12 * r10 + d22 * r20
        E21 = d02 * r01 + d12 * r11 + d22 * r21
        E22 = d02 * r02 + d12 * r12 + d22 * r22
        eR0, eR1, eR2 = 0.5 * (E21 - E12), 0.5 * (E02 - E20), 0.5 * (E10 - E01)
        w0, w1, w2 = omega
        ew0 = w0 - (E00 * od0 + E10 * od1 + E20 * od2)
        ew1 = w1 - (E01 * od0 + E11 * od1 + E21 * od2)
        ew2 = w2 - (E02 * od0 + E12 * od1 + E22 * od2)
        kR, kw = self._kR, self._kw
        al0 = -kR[0] * eR0 - kw[0] * ew0
        al1 = -kR[1] * eR1 - kw[1] * ew1
        al2 = -kR[2] * eR2 - kw[2] * ew2
        _, _, _, I, _, _ = self._scalars
        i00, i01, i02, i10, i11, i12, i20, i21, i22 = I
        ff = getattr(ref, "rotor_thrusts", None)
        if ff is not None and self.use_feedforward:
            tf0, tf1, tf2 = (self._cache[4][1:4] @ np.asarray(ff, dtype=float)).tolist()
        else:
            Iw0 = i00 * w0 + i01 * w1 + i02 * w2
            Iw1 = i10 * w0 + i11 * w1 + i12 * w2
            Iw2 = i20 * w0 + i21 * w1 + i22 * w2
            tf0, tf1, tf2 = w1 * Iw2 - w2 * Iw1, w2 * Iw0 - w0 * Iw2, w0 * Iw1 - w1 * Iw0
        tau = (tf0 + (i00 * al0 + i01 * al1 + i02 * al2),
               tf1 + (i10 * al0 + i11 * al1 + i12 * al2),
               tf2 + (i20 * al0 + i21 * al1 + i22 * al2))
        return (eR0, eR1, eR2), tau

    def _allocate(self, wr) -> tuple:
        """Rotor thrusts for the wrench (T, τ): the exact inverse when it is within the rotors'
        range, else the saturating allocation (``allocate_floats``); (thrusts, saturated)."""
        T, tau0, tau1, tau2 = wr
        Ainv = self._scalars[5]
        f = [r[0] * T + r[1] * tau0 + r[2] * tau1 + r[3] * tau2 for r in Ainv]
        lo, hi = self.thrust_min, self.thrust_max
        if min(f) >= lo - 1e-9 and max(f) <= hi + 1e-9:
            self.last_saturation_level = 0     # allocation.SATURATION_*: what had to give way
            return np.array(f), False
        f, level = allocate_floats(self._inv_cols, wr, f, lo, hi, with_level=True)
        self.last_saturation_level = level
        return np.array(f), level > 0

    def _yaw_reference(self, ref, q, est):
        """The yaw to track and the change of its rate against the plan's (rad, rad/s).

        A plan whose body turns against the racket (``planning/yaw.py``: ψ = ψ_free − Φ(q_r))
        is tracked with the *measured* racket angle, ψ_free − Φ(q_r,measured): the momentum
        exchange follows the racket the servo really gives (it lags its reference), and the yaw
        loop does not fight it; the rate likewise (added to the body-z rate feed-forward: the
        tilt is small where the racket moves fast)."""
        yaw_plan = getattr(self.reference, "yaw_plan", None)
        if yaw_plan is None or not getattr(self.reference, "feasible", False):
            return float(ref.yaw), 0.0
        r = self.reference.racket_joint
        value = yaw_plan.coupling.value_scalar
        planned, planned_rate, _ = value(float(ref.q[r]))
        measured, measured_rate, _ = value(float(q[r]))
        q_dot = float(est.joint_velocities[r])
        return (float(ref.yaw) + planned - measured,
                planned_rate * float(ref.q_dot[r]) - measured_rate * q_dot)

    def cog_state(self, est: StateEstimate):
        """CoG position and velocity (world) from the base-link estimate (module docstring, 1.)."""
        q = np.asarray(est.joint_positions, dtype=float)
        self._quantities(q)
        p, v = self._cog_state_t(np.asarray(est.base_position, dtype=float).tolist(),
                                 tuple(np.asarray(est.base_orientation, dtype=float).ravel().tolist()),
                                 np.asarray(est.base_linear_velocity, dtype=float).tolist(),
                                 np.asarray(est.base_angular_velocity, dtype=float).tolist(), q,
                                 np.asarray(est.joint_velocities, dtype=float))
        return np.array(p), np.array(v)

    def _servo_targets(self, ref) -> np.ndarray:
        """Joint position targets (module docstring, 5.), per joint with Python floats."""
        sv = self._servo_t
        if sv is None:
            s = self.servo
            n = self.n_joints
            sv = tuple(tuple(float(x) for x in np.broadcast_to(np.asarray(a, dtype=float), n))
                       for a in (s.angle_min, s.angle_max, s.velocity_max, s.damping, s.stiffness,
                                 self._joint_inertia, np.asarray(s.velocity_max, dtype=float) * self.dt))
            self._servo_t = sv
        amin, amax, vmax, kv, kp, J, steps = sv
        q_ref = np.asarray(ref.q, dtype=float).tolist()
        qd_ref = np.asarray(ref.q_dot, dtype=float).tolist()
        qdd_ref = np.asarray(ref.q_ddot, dtype=float).tolist()
        shaped = self._q_shaped
        first = shaped is None
        out, new = [], []
        # clamps as conditionals: min(max(x, lo), hi) without the builtin calls (floats, no NaN)
        for k in range(len(q_ref)):
            lo, hi = amin[k], amax[k]
            qr = q_ref[k]
            qr = lo if lo > qr else qr
            qr = hi if hi < qr else qr
            vm = vmax[k]
            qdr = qd_ref[k]
            qdr = -vm if -vm > qdr else qdr
            qdr = vm if vm < qdr else qdr
            qs = qr if first else shaped[k]
            step = steps[k]
            d = qr - qs
            d = -step if -step > d else d
            d = step if step < d else d
            qs = qs + d
            new.append(qs)
            out.append(qs + (kv[k] * qdr + J[k] * qdd_ref[k]) / kp[k])
        self._q_shaped = new
        return np.array(out)
