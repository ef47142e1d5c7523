"""The multilink robot model: one URDF + one parameter file -> kinematics, allocation, dynamics.

Conventions (see ``docs/robot.md``):

* Base link = the URDF root (``link1`` for Hydrus, the paper's base j_0). Every per-q quantity
  (``cog``, ``inertia_cog``, ``rotor_positions``, ``rotor_axes``, ``allocation``) is expressed in
  the base-link axes; positions of ``rotor_positions`` are CoG-centred. The CoG frame takes the base
  link's orientation, so a world pose of the CoG frame gives the base pose through
  ``p_base = p_cog - R @ model.cog(q)``.
* Joint angles ``q``: the movable joints in Pinocchio's (depth-first URDF) order, racket joint last.
* Paper state ``s = [x, y, z, roll, pitch, yaw, q1..qn]``: base-link origin in the world and ZYX
  Euler angles (R = Rz(yaw) Ry(pitch) Rx(roll)); ``s_dot`` holds their plain time derivatives.
* Rotor i pushes with thrust ``f_i`` along its axis ``a_i`` (the rotor frame's +z) and reacts with
  the yaw torque ``-drag_ratio * spin_i * f_i * a_i``.

Kinematics and dynamics come from Pinocchio models built from the URDF (a free-flyer root added).
Pinocchio workspaces (``pinocchio.Data``) are kept per thread, so one model may serve several
threads; the vectorised whole-body path does not touch them.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import params as _params

_E3 = np.array([0.0, 0.0, 1.0])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def euler_zyx_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def euler_rate_world(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """T_b of eq. 4: world angular velocity = T_b @ [roll_dot, pitch_dot, yaw_dot]."""
    cp, sp, cy, sy = np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def euler_rate_body(roll: float, pitch: float) -> np.ndarray:
    """E = R^T T_b: body angular velocity = E @ [roll_dot, pitch_dot, yaw_dot]."""
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    return np.array([[1.0, 0.0, -sp], [0.0, cr, sr * cp], [0.0, -sr, cr * cp]])


def _euler_rate_body_dot_times(roll, pitch, rates) -> np.ndarray:
    """(dE/dt) @ rates for the ZYX body-rate matrix E(roll, pitch)."""
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    rd, pd, yd = rates
    return np.array([
        -cp * pd * yd,
        -sr * rd * pd + (cr * cp * rd - sr * sp * pd) * yd,
        -cr * rd * pd + (-sr * cp * rd - cr * sp * pd) * yd,
    ])


@dataclass(frozen=True)
class Rotor:
    """One rotor as the model uses it (plain data, read from the parameter file, checked against the URDF)."""
    frame: str            # URDF link at the hub, +z = thrust axis
    link: str             # URDF link carrying it
    position: tuple       # hub in the carrying link's frame
    axis: tuple           # thrust axis in the carrying link's frame
    spin: int             # +1 counter-clockwise about the axis, -1 clockwise
    thrust_min: float
    thrust_max: float


def _movable_joints(pmodel) -> list[str]:
    """The URDF's movable joints (after the free flyer), each a 1-dof joint; ValueError otherwise."""
    names = []
    for jid in range(2, pmodel.njoints):
        j = pmodel.joints[jid]
        if j.nq != 1 or j.nv != 1:
            raise ValueError(f"urdf_path: joint {pmodel.names[jid]!r} ({j.shortname()}) is not a 1-dof "
                             "revolute/prismatic joint; only those are supported")
        names.append(pmodel.names[jid])
    return names


def _base_link(pmodel, base, where: str) -> str:
    """[model] base_link (default: the URDF's root link), which must be that root link."""
    root_frames = [f.name for f in pmodel.frames if f.parentJoint == 1 and f.type == pin.FrameType.BODY]
    if base is None:
        base = root_frames[0]
    if base not in root_frames or not pmodel.frames[pmodel.getFrameId(base)].placement.isIdentity(1e-12):
        raise ValueError(f"{where} [model] base_link: {base!r} is not the URDF root link (root: {root_frames[:1]})")
    return base


class RobotModel:
    """A multilink aerial robot built from a URDF and its parameter file (use :func:`load`)."""

    def __init__(self, urdf_path: str | Path, params_path: str | Path, raw_params: dict | None = None,
                 source: str | None = None):
        """``source``: how the parameters' errors name them (default ``params_path '…'``;
        ``load_hydrus`` names its keyword overrides, not the derived file it wrote)."""
        urdf_path = Path(urdf_path)
        if not urdf_path.is_file():
            raise ValueError(f"urdf_path: no such file {str(urdf_path)!r}")
        raw = _params.read_params(params_path) if raw_params is None else raw_params
        _params.check_urdf_inertials(urdf_path)   # first: Pinocchio takes (or drops, on stderr) any inertial
        try:
            pmodel = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
        except Exception as exc:  # Pinocchio raises its own types for malformed URDFs
            raise ValueError(f"urdf_path: Pinocchio cannot read {str(urdf_path)!r}: {exc}") from exc
        self._pin = pmodel
        self._local = threading.local()
        self.urdf_path = str(urdf_path)
        self.params_path = str(params_path)

        joint_names = _movable_joints(pmodel)
        self.joint_names: list[str] = joint_names
        self.n_joints = len(joint_names)
        where = source or f"params_path {str(params_path)!r}"
        self.params: dict = _params.validate(raw, joint_names, _params.urdf_joint_limits(urdf_path), where)
        p = self.params

        self.base_link = _base_link(pmodel, p["model"].get("base_link"), where)
        imu = p["model"].get("imu_link")
        if imu is not None and not pmodel.existFrame(imu):
            raise ValueError(f"{where} [model] imu_link: no link {imu!r} in the URDF")
        self.gravity = p["model"]["gravity"]
        pmodel.gravity.linear = np.array([0.0, 0.0, -self.gravity])   # Pinocchio's own default is 9.81
        self.mass = float(pin.computeTotalMass(pmodel))

        self.rotors, self._rotor_fid = self._rotors_from(p["rotors"], where)
        self.n_rotors = len(self.rotors)
        self.rotor_spin = np.array([r.spin for r in self.rotors], dtype=float)
        self.drag_ratio = p["rotor"]["drag_ratio"]
        self.thrust_min = np.array([r.thrust_min for r in self.rotors])
        self.thrust_max = np.array([r.thrust_max for r in self.rotors])
        self.motor_time_constant = p["rotor"]["motor_time_constant"]
        battery = p.get("battery")
        self.battery_voltage = None if battery is None else float(battery["voltage"])   # V (None: no table)
        self.fc_rp_min = float(p["flyable"]["fc_rp_min"])    # N m: the real stack's flyability thresholds
        self.fc_t_min = float(p["flyable"]["fc_t_min"])
        self.singular_tolerance = float(p["model"].get("singular_tolerance", 0.05))

        lim = p["joints"]
        self.joint_position_min = np.array([lim[n]["position_min"] for n in joint_names])
        self.joint_position_max = np.array([lim[n]["position_max"] for n in joint_names])
        self.joint_velocity_max = np.array([lim[n]["velocity_max"] for n in joint_names])
        self.joint_torque_max = np.array([lim[n]["torque_max"] for n in joint_names])
        self.default_q = np.array(p["model"]["default_q"])
        length = p["model"].get("allocation_length")
        if length is None:
            pos = np.asarray(self.rotor_positions(self.default_q))
            length = float(np.sqrt(np.mean(np.sum(pos[:, :2] ** 2, axis=1))))
        self.allocation_length = float(length)
        if not self.allocation_length > 0:
            raise ValueError(f"{where} [model] allocation_length: must be positive, got {length!r}")

        self.racket = p.get("racket")
        self._racket_fid = None
        if self.racket is not None:
            if not pmodel.existFrame(self.racket["link"]):
                raise ValueError(f"{where} [racket] link: no link {self.racket['link']!r} in the URDF")
            self._racket_fid = pmodel.getFrameId(self.racket["link"])
            moved_by = pmodel.names[pmodel.frames[self._racket_fid].parentJoint]
            if moved_by != self.racket["joint"]:   # the swing model turns the racket link about that joint
                raise ValueError(f"{where} [racket] link: {self.racket['link']!r} is carried by joint "
                                 f"{moved_by!r}, not by the racket joint {self.racket['joint']!r}")
            self.racket_joint_index = joint_names.index(self.racket["joint"])

        from . import wholebody  # noqa: PLC0415 (wholebody imports this module's helpers)
        self._fast = wholebody.planar_model(self)   # the C++ kernels' description, None if not planar

    def _rotors_from(self, table: list, where: str) -> tuple[list, list]:
        """The [[rotors]] tables checked against the URDF frames (frame and link exist, the link
        moves, position and axis agree at q = 0): (the ``Rotor`` s, their frame ids)."""
        pmodel = self._pin
        rotors: list[Rotor] = []
        frame_ids = []
        q0 = self._full_q(np.zeros(self.n_joints))
        pin.framesForwardKinematics(pmodel, self._data, q0)
        for i, r in enumerate(table):
            w = f"{where} [[rotors]] #{i + 1}"
            for key in ("frame", "link"):
                if not pmodel.existFrame(r[key]):
                    raise ValueError(f"{w} {key}: no link {r[key]!r} in the URDF")
            fid, lid = pmodel.getFrameId(r["frame"]), pmodel.getFrameId(r["link"])
            if pmodel.frames[pmodel.frames[lid].parentFrame].type != pin.FrameType.JOINT:
                raise ValueError(f"{w} link: {r['link']!r} hangs on a fixed joint; name the moving link that "
                                 "carries it (MuJoCo's URDF import fuses fixed links into it)")
            rel = self._data.oMf[lid].actInv(self._data.oMf[fid])
            if not np.allclose(rel.translation, r["position"], atol=1e-9):
                raise ValueError(f"{w} position {r['position']} disagrees with the URDF: rotor frame at "
                                 f"{rel.translation.tolist()} in {r['link']!r}")
            if not np.allclose(rel.rotation[:, 2], r["axis"], atol=1e-9):
                raise ValueError(f"{w} axis {r['axis']} disagrees with the URDF rotor frame's +z "
                                 f"{rel.rotation[:, 2].tolist()} in {r['link']!r}")
            rotors.append(Rotor(r["frame"], r["link"], tuple(r["position"]), tuple(r["axis"]), r["spin"],
                                r["thrust_min"], r["thrust_max"]))
            frame_ids.append(fid)
        return rotors, frame_ids

    def __repr__(self) -> str:
        return f"aerialswing.robot.load({self.urdf_path!r}, {self.params_path!r})"

    @property
    def _data(self):
        """This thread's Pinocchio workspace."""
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = self._pin.createData()
        return data

    # ----------------------------------------------------------------- input checks
    def _check_q(self, q, name: str = "q") -> tuple[np.ndarray, bool]:
        arr = np.asarray(q, dtype=float)
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.n_joints:
            raise ValueError(f"{name}: expected shape ({self.n_joints},) or (B, {self.n_joints}) "
                             f"(joints {self.joint_names}), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: contains NaN or inf: {arr.tolist()}")
        return np.atleast_2d(arr), arr.ndim == 1

    def _check_vec(self, x, n: int, name: str) -> np.ndarray:
        arr = np.asarray(x, dtype=float)
        if arr.shape != (n,):
            raise ValueError(f"{name}: expected shape ({n},), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: contains NaN or inf: {arr.tolist()}")
        return arr

    def _full_q(self, q: np.ndarray, position=None, rotation=None) -> np.ndarray:
        qf = np.zeros(self._pin.nq)
        qf[6] = 1.0
        if position is not None:
            qf[:3] = position
        if rotation is not None:
            qf[3:7] = pin.Quaternion(rotation).coeffs()
        qf[7:] = q
        return qf

    # ----------------------------------------------------------------- per-q quantities (Pinocchio)
    def _batch(self, q, fn, name="q"):
        qs, single = self._check_q(q, name)
        out = np.array([fn(self._full_q(qi)) for qi in qs])
        return out[0] if single else out

    def cog(self, q) -> np.ndarray:
        """Centre of gravity in the base-link frame, (3,) or (B, 3) for q of shape (n,) or (B, n)."""
        return self._batch(q, lambda qf: pin.centerOfMass(self._pin, self._data, qf, False).copy())

    def inertia_cog(self, q) -> np.ndarray:
        """3x3 rotational inertia of the whole robot about its CoG, base-link axes ((3,3) or (B,3,3))."""
        def one(qf):
            pin.ccrba(self._pin, self._data, qf, np.zeros(self._pin.nv))
            return self._data.Ig.inertia.copy()
        return self._batch(q, one)

    def _rotor_frames(self, qf):
        pin.framesForwardKinematics(self._pin, self._data, qf)
        com = pin.centerOfMass(self._pin, self._data, qf, False)
        pos = np.array([self._data.oMf[f].translation for f in self._rotor_fid]) - com
        axes = np.array([self._data.oMf[f].rotation[:, 2] for f in self._rotor_fid])
        return pos, axes

    def rotor_positions(self, q) -> np.ndarray:
        """Rotor hubs relative to the CoG, base-link axes: (N, 3) or (B, N, 3)."""
        return self._batch(q, lambda qf: self._rotor_frames(qf)[0])

    def rotor_axes(self, q) -> np.ndarray:
        """Unit thrust axes, base-link axes: (N, 3) or (B, N, 3)."""
        return self._batch(q, lambda qf: self._rotor_frames(qf)[1])

    def _allocation_from(self, pos, axes):
        # pos x axes written out per component: the same operations as np.cross (a1 b2 - a2 b1, ...),
        # without its ~50 us of per-call overhead (the controller re-evaluates this in its loop)
        px, py, pz = pos[:, 0], pos[:, 1], pos[:, 2]
        ax, ay, az = axes[:, 0], axes[:, 1], axes[:, 2]
        cross = np.column_stack([py * az - pz * ay, pz * ax - px * az, px * ay - py * ax])
        torque = cross - (self.drag_ratio * self.rotor_spin)[:, None] * axes
        return np.vstack([axes[:, 2], torque.T])

    def allocation(self, q) -> np.ndarray:
        """Allocation matrix (4, N) or (B, 4, N): thrusts -> [total thrust, tau_x, tau_y, tau_z] about the CoG.

        Column i = [a_i,z, (r_i - c) x a_i - drag_ratio spin_i a_i] (base-link axes): the paper's
        eq. 40-41 form, general in N (total thrust = the force along the base z axis).
        """
        return self._batch(q, lambda qf: self._allocation_from(*self._rotor_frames(qf)))

    def allocation_condition(self, q) -> np.ndarray:
        """Conditioning of the allocation at q in [0, 1] (see :func:`allocation_condition`); 0 = singular.

        Scales: ``model.allocation_length`` for roll/pitch (the rotors' RMS horizontal distance from
        the CoG at ``default_q`` unless ``[model] allocation_length`` is given; 0.30 m for Hydrus)
        and ``drag_ratio`` for yaw. Hydrus: square 0.94, all joints at 0.1 rad 0.15, straight line or
        (pi/2, -pi/2, pi/2) 0. Below ``model.singular_tolerance`` (0.05 unless ``[model]
        singular_tolerance`` is set: the weakest direction then has under ~1/20 of the square's
        authority) a shape counts as singular and is never inverted.
        """
        return allocation_condition(self.allocation(q), self.allocation_length, self.drag_ratio)

    def feasible_control(self, q) -> "FeasibleControl":
        """The real Hydrus stack's measures of a shape's control authority at q (see
        :func:`feasible_control`), with this model's ``thrust_max`` (so they fall with the battery)."""
        A = np.asarray(self.allocation(q))
        return feasible_control(A[..., 1:4, :], self.thrust_max)

    def flyable(self, q) -> np.ndarray:
        """Whether the real robot's stack would fly the shape q ((n,) -> bool, (B, n) -> (B,)):
        ``fc_rp_min`` and ``fc_t_min`` at least the parameter file's ``[flyable]`` thresholds
        (1.8 and 0.01 N m for Hydrus) and hover thrusts inside [thrust_min, thrust_max]. The
        allocation conditioning (``allocation_condition``) is this project's own, looser, test of
        invertibility; a shape must pass both to be planned for."""
        A = np.asarray(self.allocation(q))      # once for both measures (≈ 0.1 ms a shape)
        fc = feasible_control(A[..., 1:4, :], self.thrust_max)
        hover = self._hover_from_allocation(A)
        inside = np.all((hover >= self.thrust_min) & (hover <= self.thrust_max), axis=-1)
        return (fc.rp_min >= self.fc_rp_min) & (fc.t_min >= self.fc_t_min) & inside

    def hover_thrusts(self, q) -> np.ndarray:
        """Rotor thrusts that hold the robot level and still at joint angles q: (N,) or (B, N).

        Solves allocation(q) f = [m g, 0, 0, 0] (minimum-norm for N > 4). Singular shapes
        (``allocation_condition(q) < singular_tolerance``) are not inverted: their rows are NaN.
        """
        return self._hover_from_allocation(np.asarray(self.allocation(q)))

    def _hover_from_allocation(self, A) -> np.ndarray:
        """``hover_thrusts`` of the shapes whose allocation is ``A`` ((4, N) or (B, 4, N))."""
        single = A.ndim == 2
        A = A[None] if single else A
        cond = np.atleast_1d(allocation_condition(A, self.allocation_length, self.drag_ratio))
        w = np.array([self.mass * self.gravity, 0.0, 0.0, 0.0])
        out = np.full((A.shape[0], self.n_rotors), np.nan)
        for k in np.flatnonzero(cond >= self.singular_tolerance):
            out[k] = np.linalg.lstsq(A[k], w, rcond=None)[0]
        return out[0] if single else out

    def control_quantities(self, q, eps: float):
        """What a controller re-evaluates when the joints moved, in one call without input checks
        (``q`` a finite (n,) float array): ``cog`` at q + eps e_k, q - eps e_k (k = 0..n-1, in that
        order) and at q, as (2n + 1, 3); ``inertia_cog(q)``; ``allocation(q)``. The same Pinocchio
        calls as those methods, so the same numbers, at a fraction of their per-call overhead."""
        pm, data = self._pin, self._data
        n = self.n_joints
        qf = self._full_q(np.asarray(q, dtype=float))
        cs = np.empty((2 * n + 1, 3))
        for k in range(n):
            base = qf[7 + k]
            qf[7 + k] = base + eps
            cs[2 * k] = pin.centerOfMass(pm, data, qf, False)
            qf[7 + k] = base - eps
            cs[2 * k + 1] = pin.centerOfMass(pm, data, qf, False)
            qf[7 + k] = base
        cs[2 * n] = pin.centerOfMass(pm, data, qf, False)
        pin.ccrba(pm, data, qf, np.zeros(pm.nv))
        inertia = data.Ig.inertia.copy()
        return cs, inertia, self._allocation_from(*self._rotor_frames(qf))

    def sweet_spot(self, base_pose, q, base_velocity=None, q_dot=None):
        """Racket sweet-spot position, velocity and hitting-face normal in the world.

        base_pose: (position (3,), rotation (3, 3)) of the base link in the world;
        base_velocity: (linear (3,), angular (3,)) of the base link, world frame (default zero);
        q_dot: joint velocities (default zero). Returns (position (3,), velocity (3,), normal (3,)).
        """
        if self.racket is None:
            raise ValueError("sweet_spot: this model has no racket (loaded with racket=False or no [racket] table)")
        try:
            position, rotation = base_pose
        except (TypeError, ValueError) as exc:
            raise ValueError(f"base_pose: expected (position (3,), rotation (3,3)), got {base_pose!r}") from exc
        position = self._check_vec(position, 3, "base_pose position")
        rotation = np.asarray(rotation, dtype=float)
        if rotation.shape != (3, 3) or not np.all(np.isfinite(rotation)) or \
                not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6) or np.linalg.det(rotation) < 0:
            raise ValueError(f"base_pose rotation: expected a 3x3 rotation matrix, got {rotation.tolist()}")
        qv, single = self._check_q(q)
        if not single:
            raise ValueError(f"q: sweet_spot takes one configuration of shape ({self.n_joints},)")
        qd = np.zeros(self.n_joints) if q_dot is None else self._check_vec(q_dot, self.n_joints, "q_dot")
        if base_velocity is None:
            lin, ang = np.zeros(3), np.zeros(3)
        else:
            lin, ang = base_velocity
            lin = self._check_vec(lin, 3, "base_velocity linear")
            ang = self._check_vec(ang, 3, "base_velocity angular")
        qf = self._full_q(qv[0], position, rotation)
        v = np.concatenate([rotation.T @ lin, rotation.T @ ang, qd])
        pin.forwardKinematics(self._pin, self._data, qf, v)
        oMf = pin.updateFramePlacement(self._pin, self._data, self._racket_fid)
        vel = pin.getFrameVelocity(self._pin, self._data, self._racket_fid, pin.LOCAL_WORLD_ALIGNED)
        arm = oMf.rotation @ np.asarray(self.racket["sweet_spot"])
        pos = oMf.translation + arm
        velocity = vel.linear + np.cross(vel.angular, arm)
        normal = oMf.rotation @ np.asarray(self.racket["face_normal"])
        return pos, velocity, normal

    # ----------------------------------------------------------------- paper coordinates (section 3)
    def _check_state(self, s, name="s"):
        return self._check_vec(s, 6 + self.n_joints, name)

    def _state_parts(self, s):
        roll, pitch, yaw = s[3:6]
        if abs(np.cos(pitch)) < 1e-9:
            raise ValueError(f"s: pitch {pitch} is at +-pi/2, where ZYX Euler rates are undefined")
        R = euler_zyx_to_matrix(roll, pitch, yaw)
        return R, self._full_q(s[6:], s[:3], R)

    def _velocity_map(self, s, R):
        """J with Pinocchio's free-flyer velocity v = J s_dot."""
        J = np.eye(6 + self.n_joints)
        J[:3, :3] = R.T
        J[3:6, 3:6] = euler_rate_body(s[3], s[4])
        return J

    def _velocity_map_dot_times(self, s, s_dot, R):
        """dJ/dt @ s_dot."""
        out = np.zeros(6 + self.n_joints)
        E = euler_rate_body(s[3], s[4])
        omega_b = E @ s_dot[3:6]
        out[:3] = -np.cross(omega_b, R.T @ s_dot[:3])
        out[3:6] = _euler_rate_body_dot_times(s[3], s[4], s_dot[3:6])
        return out

    def mass_matrix(self, s) -> np.ndarray:
        """D(s), (6+n, 6+n), assembled term by term as in the paper's eq. 11-17.

        Per body (each URDF link with its fixed children merged, as Pinocchio does): mass m_i, CoG
        P_i in the base frame, rotation R_i (body -> base), central inertia H_i and the base-frame
        Jacobians J_p, J_w of P_i and of the body's rotation with respect to q (Pinocchio kinematics).
        """
        s = self._check_state(s)
        R, qf = self._state_parts(s)
        n = self.n_joints
        pm, data = self._pin, self._data
        qb = self._full_q(s[6:])          # base at identity: base-frame kinematics
        pin.computeJointJacobians(pm, data, qb)
        Tb = euler_rate_world(*s[3:6])
        D = np.zeros((6 + n, 6 + n))
        for jid in range(1, pm.njoints):
            I = pm.inertias[jid]
            m = I.mass
            oMi = data.oMi[jid]
            Ri = oMi.rotation
            P = oMi.act(I.lever)
            J6 = pin.getJointJacobian(pm, data, jid, pin.LOCAL_WORLD_ALIGNED)[:, 6:]
            Jw = J6[3:]
            Jp = J6[:3] - _skew(P - oMi.translation) @ Jw
            Hw = R @ Ri @ I.inertia @ Ri.T @ R.T          # world-axes central inertia
            S = _skew(R @ P)
            D[:3, :3] += m * np.eye(3)                                       # eq. 12
            D[:3, 3:6] += -m * S @ Tb                                        # eq. 13
            D[:3, 6:] += m * R @ Jp                                          # eq. 14
            D[3:6, 3:6] += m * Tb.T @ S.T @ S @ Tb + Tb.T @ Hw @ Tb          # eq. 15
            D[3:6, 6:] += Tb.T @ R @ Ri @ I.inertia @ Ri.T @ Jw - m * Tb.T @ S.T @ R @ Jp  # eq. 16
            D[6:, 6:] += m * Jp.T @ Jp + Jw.T @ Ri @ I.inertia @ Ri.T @ Jw    # eq. 17
        D[3:6, :3] = D[:3, 3:6].T
        D[6:, :3] = D[:3, 6:].T
        D[6:, 3:6] = D[3:6, 6:].T
        return D

    def bias_forces(self, s, s_dot) -> np.ndarray:
        """C(s, s_dot) s_dot + g(s), (6+n,): Pinocchio's RNEA terms mapped to the paper's coordinates.

        With v = J(s) s_dot (J: world velocity -> base-local, Euler rates -> body rates),
        D = J^T M J and the bias is J^T (M dJ/dt s_dot + nle(q, v)).
        """
        s = self._check_state(s)
        s_dot = self._check_vec(s_dot, 6 + self.n_joints, "s_dot")
        R, qf = self._state_parts(s)
        J = self._velocity_map(s, R)
        v = J @ s_dot
        M = pin.crba(self._pin, self._data, qf)
        M = np.triu(M) + np.triu(M, 1).T
        nle = pin.nonLinearEffects(self._pin, self._data, qf, v)
        return J.T @ (M @ self._velocity_map_dot_times(s, s_dot, R) + nle)

    def _input_map_pin(self, qf) -> np.ndarray:
        """Generalised forces in Pinocchio's coordinates per unit input, (6+n, N+n)."""
        pm, data = self._pin, self._data
        pin.computeJointJacobians(pm, data, qf)
        pin.updateFramePlacements(pm, data)
        B = np.zeros((pm.nv, self.n_rotors + self.n_joints))
        for i, fid in enumerate(self._rotor_fid):
            Jf = pin.getFrameJacobian(pm, data, fid, pin.LOCAL)
            wrench = np.array([0, 0, 1.0, 0, 0, -self.drag_ratio * self.rotor_spin[i]])
            B[:, i] = Jf.T @ wrench
        B[6:, self.n_rotors:] = np.eye(self.n_joints)
        return B

    def input_map(self, s) -> np.ndarray:
        """B(s), (6+n, N+n): D s_ddot + C s_dot + g = B u with u = [thrusts (N), joint torques (n)] (eq. 20-22)."""
        s = self._check_state(s)
        R, qf = self._state_parts(s)
        return self._velocity_map(s, R).T @ self._input_map_pin(qf)

    def forward_dynamics(self, s, s_dot, thrusts, joint_torques) -> np.ndarray:
        """s_ddot = f(s, s_dot, u), (6+n,), by Pinocchio's ABA mapped to the paper's coordinates."""
        s = self._check_state(s)
        s_dot = self._check_vec(s_dot, 6 + self.n_joints, "s_dot")
        f = self._check_vec(thrusts, self.n_rotors, "thrusts")
        tau = self._check_vec(joint_torques, self.n_joints, "joint_torques")
        R, qf = self._state_parts(s)
        J = self._velocity_map(s, R)
        v = J @ s_dot
        tau_pin = self._input_map_pin(qf) @ np.concatenate([f, tau])
        a = pin.aba(self._pin, self._data, qf, v, tau_pin)
        return np.linalg.solve(J, a - self._velocity_map_dot_times(s, s_dot, R))

    def kinetic_energy(self, s, s_dot) -> float:
        s = self._check_state(s)
        s_dot = self._check_vec(s_dot, 6 + self.n_joints, "s_dot")
        return float(0.5 * s_dot @ self.mass_matrix(s) @ s_dot)

    def potential_energy(self, s) -> float:
        """Gravity potential (eq. 18-19): g * sum m_i z_i of the body CoGs."""
        s = self._check_state(s)
        R, qf = self._state_parts(s)
        return float(self.mass * self.gravity * pin.centerOfMass(self._pin, self._data, qf, False)[2])

    # ----------------------------------------------------------------- whole-body (section 4)
    def inverse_dynamics(self, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q, q_dot,
                         q_ddot, *, yaw_rate=0.0, yaw_acceleration=0.0, method: str = "fast"):
        """Whole-body inverse dynamics over a time grid; see :mod:`aerialswing.robot.wholebody`."""
        from . import wholebody  # noqa: PLC0415
        return wholebody.inverse_dynamics(self, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap,
                                          yaw, q, q_dot, q_ddot, yaw_rate=yaw_rate,
                                          yaw_acceleration=yaw_acceleration, method=method)

    def check_whole_body(self, times, cog_position, cog_velocity, cog_acceleration, cog_jerk, cog_snap, yaw, q,
                         q_dot, q_ddot, thrust_margin: float = 0.0, *, yaw_rate=0.0, yaw_acceleration=0.0,
                         method: str = "fast"):
        """Feasibility of a whole-body trajectory on a time grid; see :mod:`aerialswing.robot.wholebody`."""
        from . import wholebody  # noqa: PLC0415
        return wholebody.check_whole_body(self, times, cog_position, cog_velocity, cog_acceleration, cog_jerk,
                                          cog_snap, yaw, q, q_dot, q_ddot, thrust_margin=thrust_margin,
                                          yaw_rate=yaw_rate, yaw_acceleration=yaw_acceleration, method=method)

    def check_whole_body_pieces(self, pieces, thrust_margin: float = 0.0, *, method: str = "fast"):
        """``check_whole_body`` on several pieces ``(times, cog_position, ..., q_ddot)`` in one evaluation:
        a list of results, one per piece, each equal to checking that piece alone; see
        :func:`aerialswing.robot.wholebody.check_whole_body_pieces`."""
        from . import wholebody  # noqa: PLC0415
        return wholebody.check_whole_body_pieces(self, pieces, thrust_margin=thrust_margin, method=method)


def allocation_condition(A: np.ndarray, length: float, drag_ratio: float) -> np.ndarray:
    """Conditioning of (4, N) or (K, 4, N) allocation matrices in [0, 1]; 0 = singular (collinear rotors).

    The rows are first brought to comparable units with fixed, model-wide scales (thrust row 1, roll
    and pitch rows 1/length, yaw row 1/drag_ratio), giving A~ = diag(1, 1/l, 1/l, 1/c) A; then
    kappa = 4 / sqrt(tr(A~ A~^T) tr((A~ A~^T)^-1)) = 4 / (|A~|_F |A~^+|_F), which is 1 when all four
    singular values are equal and falls linearly with the smallest one (kappa <= 4 s_min / |A~|_F).
    The scales are fixed (not per row), so a shrinking roll or pitch arm shows up as a shrinking kappa.
    """
    A = np.asarray(A, dtype=float)
    c = drag_ratio if drag_ratio > 0 else length
    D = np.array([1.0, 1.0 / length, 1.0 / length, 1.0 / c])
    At = D[:, None] * A
    G = At @ np.swapaxes(At, -1, -2)
    single = G.ndim == 2
    G = G[None] if single else G
    tr = np.trace(G, axis1=1, axis2=2)
    det = np.linalg.det(G)
    ok = det > 1e-24 * (tr / 4.0) ** 4
    out = np.zeros(G.shape[0])
    if ok.any():
        out[ok] = 4.0 / np.sqrt(tr[ok] * np.trace(np.linalg.inv(G[ok]), axis1=1, axis2=2))
    return out[0] if single else out


@dataclass(frozen=True)
class FeasibleControl:
    """Control-authority margins of a shape, the measures the real Hydrus stack tests (N m)."""
    rp_min: np.ndarray    # fc_rp_min: least roll/pitch torque margin, () or (B,)
    t_min: np.ndarray     # fc_t_min: least distance from zero torque to the feasible-torque faces


def feasible_control(V: np.ndarray, thrust_max: np.ndarray) -> FeasibleControl:
    """Margins of the torque a shape can make, from its rotors' torque-per-thrust columns.

    ``V`` (3, N) or (B, 3, N): column i is v_i = (p_i − c) × u_i − drag_ratio spin_i u_i, the torque
    about the CoG of one newton of rotor i (the allocation's torque rows). Each rotor gives
    0 .. f_max,i newtons, so the feasible torques form the zonotope Σ f_i v_i.
    * fc_t_min: for each ordered pair (i, j) the unit normal n = v_i × v_j / |v_i × v_j| of a face
      through the origin, and d_ij = Σ_{k≠i,j} max(0, f_max,k n·v_k), the distance of the opposite
      face; the least d_ij (0 when two columns are parallel, |v_i × v_j| < 1e-5).
    * fc_rp_min: roll and pitch only (v's z part dropped): for each rotor i,
      Σ_{j≠i} max(0, f_max,j (v_j × v̂_i)_z), the least over i.
    These are the definitions of jsk_aerial_robot's ``calcFeasibleControlTDists`` and Hydrus's
    ``calcFeasibleControlRollPitchDists`` (BSD-3-Clause; Hydrus refuses shapes below 0.01 and 1.8).
    """
    V = np.asarray(V, dtype=float)
    single = V.ndim == 2
    V = np.swapaxes(V[None] if single else V, 1, 2)          # (B, N, 3)
    f = np.broadcast_to(np.asarray(thrust_max, dtype=float), V.shape[:2])
    n = V.shape[1]
    # every ordered pair (i, j) and every rotor k at once (one shape's loops in numpy cost
    # ≈ 1.5 ms: a replanning robot tests its start shape every 20 ms)
    pair = ~np.eye(n, dtype=bool)
    c = np.cross(V[:, :, None, :], V[:, None, :, :])                       # (B, i, j, 3)
    norm = np.linalg.norm(c, axis=-1)
    ok = norm >= 1e-5
    unit = c / np.where(ok, norm, 1.0)[..., None]
    reach = np.maximum(0.0, f[:, None, None, :] * np.einsum("bijx,bkx->bijk", unit, V))
    others = pair[:, :, None] & pair[:, None, :] & pair[None, :, :]        # k not in (i, j)
    d = _sum_in_order(np.where(others, reach, 0.0))
    t_min = np.where(pair, np.where(ok, d, 0.0), np.inf).min(axis=(1, 2))
    W = V[:, :, :2]
    length = np.linalg.norm(W, axis=-1)                                      # (B, i)
    w = W / np.where(length > 0.0, length, 1.0)[..., None]
    cross_z = W[:, None, :, 0] * w[:, :, None, 1] - W[:, None, :, 1] * w[:, :, None, 0]
    d = _sum_in_order(np.where(pair, np.maximum(0.0, f[:, None, :] * cross_z), 0.0))
    rp_min = np.where(length > 0.0, d, 0.0).min(axis=1)
    if single:
        return FeasibleControl(rp_min[0], t_min[0])
    return FeasibleControl(rp_min, t_min)


def _sum_in_order(terms: np.ndarray) -> np.ndarray:
    """``terms`` summed over the last axis one term after the other (numpy's ``sum`` pairs the
    terms from eight on, which changes the last bit; the margins are compared with thresholds)."""
    total = terms[..., 0]
    for k in range(1, terms.shape[-1]):
        total = total + terms[..., k]
    return total


def load(urdf_path: str | Path, params_path: str | Path) -> RobotModel:
    """Load a multilink robot from a URDF and its parameter TOML (layout: ``data/hydrus/hydrus.toml``)."""
    return RobotModel(urdf_path, params_path)


HYDRUS_DIR = Path(__file__).resolve().parent / "data" / "hydrus"


def load_hydrus(**overrides) -> RobotModel:
    """The Hydrus quad with its racket, from the description shipped in the package.

    Overrides (all optional): ``racket=False`` drops the racket joint and link;
    ``battery_voltage`` (V, inside the motor table 22.2 .. 25.2 V; default the full 25.2 V) sets
    ``thrust_max`` from that table; ``thrust_min``, ``thrust_max`` (replaces the table), ``drag_ratio``, ``motor_time_constant``, ``gravity``, ``default_q``,
    ``sweet_spot``, ``face_normal``, ``racket_position_min``, ``racket_position_max``,
    ``racket_velocity_max``, ``racket_torque_max``; ``joints={name: {field: value}}`` for any
    joint's ``position_min/position_max/velocity_max/torque_max``. With overrides the model's
    ``urdf_path`` and ``params_path`` point at consistent derived copies in the temporary
    directory (limits rewritten, racket removed), so the simulator builds what the model describes.
    """
    urdf = HYDRUS_DIR / "hydrus.urdf"
    toml = HYDRUS_DIR / "hydrus.toml"
    if not overrides:
        return RobotModel(urdf, toml)
    raw = _params.read_params(toml)
    racket_table = raw.get("racket")
    new, keep_racket = _params.apply_overrides(raw, dict(overrides))
    derived, params_path = _params.write_derived(urdf, new, None if keep_racket else (racket_table or {}),
                                                 toml.name)
    named = ", ".join(f"{key}=..." for key in overrides)
    return RobotModel(derived, params_path, _params.read_params(params_path),
                      source=f"load_hydrus({named})")
