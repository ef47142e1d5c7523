"""Attitude and body rate of the multirotor from the CoG trajectory (differential flatness).

Why here and not only in the robot model: the planner needs the attitude along its trajectories
(the racket–ball test, ``SwingPlan.sample``) in vectorised numpy; the per-candidate attitude at the
hit is computed by the same formulas in the C++ core (``candidates.hpp``). All rotors of the planar Hydrus thrust along the base link's z, so
R·e₃ = n = (a − g)/‖a − g‖, and with the yaw ψ held fixed the attitude is R = Rz(ψ)·Ry(θ)·Rx(φ)
(ZYX Euler angles, the model's state convention). A test checks these against
``model.inverse_dynamics``.

With n' = Rz(−ψ)·n = (cos φ sin θ, −sin φ, cos φ cos θ): φ = −asin(n'_y), θ = atan2(n'_x, n'_z).
Rates: ṅ = (j − (j·n)n)/‖a − g‖, φ̇ = −ṅ'_y / cos φ, θ̇ = (n'_z ṅ'_x − n'_x ṅ'_z)/(n'_x² + n'_z²), and
with ψ̇ = 0 the body-frame rate is (φ̇, θ̇ cos φ, −θ̇ sin φ).
"""

from __future__ import annotations

import numpy as np

from .problem import GRAVITY


def _rotated_thrust_direction(acceleration, yaw, gravity):
    a = np.asarray(acceleration, dtype=float)
    thrust = a - np.asarray(gravity, dtype=float)
    magnitude = np.linalg.norm(thrust, axis=-1)
    n = thrust / magnitude[..., None]
    c, s = np.cos(yaw), np.sin(yaw)
    c = np.broadcast_to(c, n.shape[:-1])
    s = np.broadcast_to(s, n.shape[:-1])
    n_local = np.stack([c * n[..., 0] + s * n[..., 1], -s * n[..., 0] + c * n[..., 1], n[..., 2]],
                       axis=-1)
    return n, n_local, magnitude, c, s


def euler_from_acceleration(acceleration, yaw, gravity=GRAVITY):
    """Roll φ and pitch θ (…,) for CoG accelerations (…, 3) at fixed yaw."""
    _, n_local, _, _, _ = _rotated_thrust_direction(acceleration, yaw, gravity)
    roll = -np.arcsin(np.clip(n_local[..., 1], -1.0, 1.0))
    pitch = np.arctan2(n_local[..., 0], n_local[..., 2])
    return roll, pitch


def attitude_from_acceleration(acceleration, yaw, gravity=GRAVITY) -> np.ndarray:
    """Base-link rotation (…, 3, 3) in the world for CoG accelerations (…, 3) and yaw ψ."""
    roll, pitch = euler_from_acceleration(acceleration, yaw, gravity)
    yaw = np.broadcast_to(np.asarray(yaw, dtype=float), roll.shape)
    return rotation_zyx(roll, pitch, yaw)


def rotation_zyx(roll, pitch, yaw) -> np.ndarray:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll), (…, 3, 3)."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    R = np.empty(np.shape(roll) + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def body_rate_from_jerk(acceleration, jerk, yaw, gravity=GRAVITY) -> np.ndarray:
    """Body-frame angular velocity (…, 3) at fixed yaw, from CoG acceleration and jerk."""
    n, n_local, magnitude, c, s = _rotated_thrust_direction(acceleration, yaw, gravity)
    j = np.asarray(jerk, dtype=float)
    n_dot = (j - np.sum(j * n, axis=-1)[..., None] * n) / magnitude[..., None]
    nd_local = np.stack([c * n_dot[..., 0] + s * n_dot[..., 1],
                         -s * n_dot[..., 0] + c * n_dot[..., 1], n_dot[..., 2]], axis=-1)
    roll = -np.arcsin(np.clip(n_local[..., 1], -1.0, 1.0))
    roll_rate = -nd_local[..., 1] / np.cos(roll)
    pitch_rate = ((n_local[..., 2] * nd_local[..., 0] - n_local[..., 0] * nd_local[..., 2])
                  / (n_local[..., 0] ** 2 + n_local[..., 2] ** 2))
    return np.stack([roll_rate, pitch_rate * np.cos(roll), -pitch_rate * np.sin(roll)], axis=-1)


def attitude_columns(acceleration, yaw: float, gravity=GRAVITY):
    """The columns b₁, b₂, b₃ (each (N, 3)) of the attitude R of each acceleration (N, 3) at yaw ψ.

    Same rotation as ``attitude_from_acceleration``, built column-wise: b₃ = n,
    b₁ = (y_c × b₃)/‖y_c × b₃‖ with y_c = (−sin ψ, cos ψ, 0), b₂ = b₃ × b₁ — the ZYX construction
    (b₁ lies in the vertical plane of the heading, so the ZYX yaw is exactly ψ). Rᵀx of a world
    vector x is (b₁·x, b₂·x, b₃·x).
    """
    a = np.asarray(acceleration, dtype=float)
    g = np.asarray(gravity, dtype=float)
    nx, ny, nz = a[:, 0] - g[0], a[:, 1] - g[1], a[:, 2] - g[2]
    inv = 1.0 / np.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx * inv, ny * inv, nz * inv
    c, s = np.cos(yaw), np.sin(yaw)
    b1x, b1y, b1z = c * nz, s * nz, -s * ny - c * nx
    inv = 1.0 / np.sqrt(b1x * b1x + b1y * b1y + b1z * b1z)
    b1x, b1y, b1z = b1x * inv, b1y * inv, b1z * inv
    b2x, b2y, b2z = ny * b1z - nz * b1y, nz * b1x - nx * b1z, nx * b1y - ny * b1x
    return (b1x, b1y, b1z), (b2x, b2y, b2z), (nx, ny, nz)


def rotate_by_attitude(acceleration, yaw: float, vectors, gravity=GRAVITY):
    """R·v for each base-frame vector in ``vectors`` ((3,) or (N, 3) each), R the attitude of each
    acceleration (N, 3): list of (N, 3) arrays, without forming the (N, 3, 3) matrices
    (columns from ``attitude_columns``)."""
    (b1x, b1y, b1z), (b2x, b2y, b2z), (nx, ny, nz) = attitude_columns(acceleration, yaw, gravity)
    count = len(nx)
    out = []
    for v in vectors:
        v = np.asarray(v, dtype=float)
        v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
        r = np.empty((count, 3))
        r[:, 0] = b1x * v0 + b2x * v1 + nx * v2
        r[:, 1] = b1y * v0 + b2y * v1 + ny * v2
        r[:, 2] = b1z * v0 + b2z * v1 + nz * v2
        out.append(r)
    return out
