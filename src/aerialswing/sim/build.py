"""Generate the MuJoCo model from the robot description (URDF + parameter TOML).

There is no hand-kept MJCF: :func:`build_spec` loads the package's URDF with ``mujoco.MjSpec``
(fixed links are fused at compile time, visuals kept), reads the parameter file and adds what
URDF cannot say, following MuJoCo Menagerie's conventions:

* a free joint on the root link (the base link, ``link1``);
* rotor sites ``thrust1..N`` (at each rotor's hub, +z along its thrust axis) with thrust actuators
  ``thrust1..N``: site transmission, gear ``(0, 0, 1, 0, 0, -drag_ratio * spin)`` -- force along
  the site's z and the propeller's yaw reaction torque ``-drag_ratio * spin * f`` about it --
  ``ctrlrange`` = the thrust range, and a first-order motor lag (``dyntype=filterexact``,
  ``dynprm[0]`` = the time constant, default 20 ms as issue 5 asks; the TOML's 10 ms is available
  with ``motor_time_constant=None``);
* position servos named after the joints: ``torque = k_p (target - q) - k_v q_dot`` clipped to the
  joint's torque limit (``forcerange``); the joint's angle range is the URDF's (hard limit), the
  target range is that range widened by ``servo_target_margin`` (room for the controller's
  velocity/inertia lead, see ``aerialswing.control``). Velocity limits are enforced by the
  controller's target shaping, not by MuJoCo. Gains: ``k_p = J w^2``, ``k_v = 2 J w`` with
  ``w = 1 / servo_time_constant`` and ``J`` the joint's own inertia (diagonal of the mass matrix);
* an ``imu`` site on the flight controller's link (``model.imu_link``) with gyro, accelerometer
  and framequat sensors, plus a ``sweet_spot`` site on the racket;
* a floor, a light, a tracking camera and a tennis ball (57 g, 6.7 cm, ``aerialswing.sim.ball``)
  with its own contact parameters (``priority=1`` so its ``solref``/``solimp`` rule every contact
  it makes); the ball carries ``gravcomp=1`` so it hangs still until struck (the runner sets it to
  0 at first contact) or launched (``sim.ball.launch``); with ``ball_drag_coefficient`` set, air is
  on (MuJoCo's fluid model on the ball only, the robot shielded: see ``aerialswing.sim.ball``);
* a ``hover`` keyframe: CoG at the start point, default joint angles, hover thrusts as controls and
  motor states.

Contacts: robot-floor, robot-ball and ball-floor; the robot's own parts do not collide with each
other (contype/conaffinity bits): the planner keeps the shape valid, and the simplified collision
primitives of neighbouring links would otherwise touch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from aerialswing.primitives._validate import ranges_doc
from aerialswing.robot.params import battery_thrust_max
from aerialswing.sim.ball import (BALL_BITS, BALL_FRICTION, BALL_MASS, BALL_RADIUS, BALL_SOLIMP,  # noqa: F401
                                  BALL_SOLREF, add_ball, set_air, shield_bodies)

DEFAULT_URDF = Path(__file__).resolve().parents[1] / "robot" / "data" / "hydrus" / "hydrus.urdf"
DEFAULT_PARAMS = DEFAULT_URDF.with_suffix(".toml")

# contype / conaffinity bits: robot = 2 / 1, floor = 1 / 2, ball = 1 / 3
ROBOT_BITS = (2, 1)
#: the physics timestep a SimConfig takes (s): 10 us .. 10 ms (default 0.5 ms); below, a swing's
#: few seconds are millions of steps, above, the rotors' 20 ms lag and the contacts are not resolved
MIN_TIMESTEP, MAX_TIMESTEP = 1e-5, 0.01
FLOOR_BITS = (1, 2)


@dataclass
class RobotDescription:
    """The parts of the URDF + TOML the simulator needs (read here so the simulator depends only
    on the two files, like every other layer), as the robot loader checked them (``load``: a
    file with an unknown key or an implausible number is refused here too, not built)."""

    urdf_path: Path
    params_path: Path
    base_link: str
    imu_link: str
    default_q: np.ndarray
    joint_names: list
    thrust_min: float
    thrust_max: float
    drag_ratio: float
    motor_time_constant: float
    rotors: list  # dicts: frame, link, position, axis, spin
    joints: dict  # name -> dict(position_min, position_max, velocity_max, torque_max, ...)
    racket: dict
    raw: dict = field(repr=False, default_factory=dict)
    gravity: float = 9.80665     # m/s², along world −z ([model] gravity)
    battery_voltage: float | None = None   # V ([battery] voltage; it set thrust_max)

    @classmethod
    def load(cls, urdf_path=None, params_path=None) -> "RobotDescription":
        urdf_path = Path(urdf_path or DEFAULT_URDF)
        params_path = Path(params_path or urdf_path.with_suffix(".toml"))
        for p, what in ((urdf_path, "urdf_path"), (params_path, "params_path")):
            if not p.is_file():
                raise ValueError(f"{what}: no such file {str(p)!r}")
        from aerialswing.robot.model import RobotModel

        robot = RobotModel(urdf_path, params_path)   # the robot loader's checks: a file is input too
        raw = robot.params
        try:
            rotor = raw["rotor"]
            joints = raw["joints"]
            model = {"base_link": robot.base_link, **raw["model"]}
            battery = raw.get("battery")
            thrust_max = (float(rotor["thrust_max"]) if battery is None
                          else battery_thrust_max(battery, f"params_path {str(params_path)!r} [battery]"))
            desc = cls(urdf_path, params_path, model["base_link"], model.get("imu_link", model["base_link"]),
                       np.asarray(model["default_q"], dtype=float), list(joints.keys()),
                       float(rotor["thrust_min"]), thrust_max, float(rotor["drag_ratio"]),
                       float(rotor["motor_time_constant"]), list(raw["rotors"]), dict(joints),
                       dict(raw["racket"]), raw, float(model.get("gravity", 9.80665)),
                       None if battery is None else float(battery["voltage"]))
        except KeyError as e:
            raise ValueError(f"params_path {str(params_path)!r}: missing parameter {e}") from None
        return desc

    @classmethod
    def from_model(cls, model) -> "RobotDescription":
        return cls.load(getattr(model, "urdf_path", None), getattr(model, "params_path", None))


def _quat_z_to(axis) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, a)
    c = float(z @ a)
    if np.linalg.norm(v) < 1e-12:
        return np.array([1.0, 0, 0, 0]) if c > 0 else np.array([0.0, 1, 0, 0])
    q = np.array([1.0 + c, *v])
    return q / np.linalg.norm(q)


@dataclass
class SimConfig:
    timestep: float = 0.0005
    motor_time_constant: float | None = 0.02   # None: the parameter file's value
    link_servo_time_constant: float = 0.05
    racket_servo_time_constant: float | None = None  # None: the parameter file's (or 0.02 s)
    servo_target_margin: float = 0.6
    ball_position: tuple | None = None
    start_cog_position: tuple = (0.0, 0.0, 1.5)
    start_yaw: float = 0.0
    start_q: tuple | None = None       # joint angles of the hover keyframe (default: default_q)
    # None: no air (the hanging ball of the fixed-ball task); a number: the ball's true drag
    # coefficient C_d, MuJoCo's fluid model on (opt.density 1.2, opt.viscosity 1.8e-5, see sim.ball)
    ball_drag_coefficient: float | None = None

    def __post_init__(self) -> None:
        """Every field checked by name, the values kept as given (a zero or NaN timestep failed
        deep in a run, 1e-9 s is 1e9 steps a simulated second; strings and NaN reached the model)."""
        from aerialswing.planning.problem import positive, vector3, yaw
        from aerialswing.primitives._validate import as_float_array, check_ranges, show

        step = positive("timestep", self.timestep)
        if not MIN_TIMESTEP <= step <= MAX_TIMESTEP:
            raise ValueError(f"timestep: must be in [{MIN_TIMESTEP:g}, {MAX_TIMESTEP:g}] s, got {show(self.timestep)}")
        for name in ("motor_time_constant", "link_servo_time_constant", "racket_servo_time_constant"):
            if getattr(self, name) is not None or name == "link_servo_time_constant":
                positive(name, getattr(self, name))
        positive("servo_target_margin", self.servo_target_margin, allow_zero=True)
        vector3("ball_position", self.ball_position, allow_none=True)
        vector3("start_cog_position", self.start_cog_position)
        yaw("start_yaw", self.start_yaw)
        if self.start_q is not None and not np.all(np.isfinite(as_float_array("start_q", self.start_q))):
            raise ValueError(f"start_q: must be finite, got {show(self.start_q)}")
        if self.ball_drag_coefficient is not None:
            from aerialswing.sim.ball import check_drag_coefficient

            check_drag_coefficient(self.ball_drag_coefficient)
        check_ranges(self, SIM_RANGES)


#: SimConfig's plausible ranges (field: low, high, unit, reason); the checks above give each
#: field's type and sign, and start_yaw is at most 1e6 rad (``planning.problem.MAX_YAW``)
SIM_RANGES = {
    "motor_time_constant": (0.0, 1.0, "s", "a lag of a second cannot fly a multirotor; default 0.02 s"),
    "link_servo_time_constant": (0.0, 1.0, "s", "slower than the 0.3-s stroke; default 0.05 s"),
    "racket_servo_time_constant": (0.0, 1.0, "s", "slower than the 0.3-s stroke; default 0.02 s"),
    "servo_target_margin": (0.0, 2 * math.pi, "rad", "a full turn beyond the joint range"),
    "ball_position": (-1000.0, 1000.0, "m", "a kilometre from the world origin is a frame slip"),
    "start_cog_position": (-1000.0, 1000.0, "m", "a kilometre from the world origin is a frame slip"),
}
SimConfig.__doc__ = ("How the MuJoCo model is built: physics step, actuator lags, start and ball."
                     + ranges_doc(SIM_RANGES))


@dataclass
class SimModel:
    """A compiled model and the ids the runner needs."""

    model: mujoco.MjModel
    description: RobotDescription
    config: SimConfig
    rotor_actuators: np.ndarray
    joint_actuators: np.ndarray
    joint_qpos: np.ndarray
    joint_dof: np.ndarray
    servo_stiffness: np.ndarray
    servo_damping: np.ndarray
    base_body: int
    racket_body: int
    ball_body: int | None
    ball_geom: int | None
    racket_head_geoms: np.ndarray
    robot_geoms: np.ndarray
    robot_bodies: np.ndarray
    sweet_spot_site: int
    imu_site: int
    hover_qpos: np.ndarray
    hover_ctrl: np.ndarray
    spec: mujoco.MjSpec = field(repr=False, default=None)


def _load_urdf_spec(urdf_path: Path) -> mujoco.MjSpec:
    text = urdf_path.read_text()
    i = text.find("<robot")
    j = text.find(">", i)
    if i < 0 or j < 0:
        raise ValueError(f"urdf_path {str(urdf_path)!r}: no <robot> element")
    # keep every link at parse time (the root link must not be fused into the world before it
    # gets its free joint); fixed links are fused into their parents when compiling
    ext = '<mujoco><compiler fusestatic="false" discardvisual="false" strippath="false"/></mujoco>'
    text = text[: j + 1] + ext + text[j + 1:]
    spec = mujoco.MjSpec.from_string(text)
    spec.modelfiledir = str(urdf_path.parent)
    return spec


def mujoco_allocation(model, data, rotor_actuators, about, frame=None) -> np.ndarray:
    """4 x N map thrusts -> [total thrust, tau_x, tau_y, tau_z] about ``about`` from the compiled
    model's site poses and gears, in the frame ``frame`` (3x3 rotation, world from frame; default:
    the first rotor's body frame... use the base body for comparisons)."""
    cols = []
    for a in rotor_actuators:
        site = model.actuator_trnid[a, 0]
        R = data.site_xmat[site].reshape(3, 3)
        gear = model.actuator_gear[a]
        force = R @ gear[:3]
        moment = R @ gear[3:] + np.cross(data.site_xpos[site] - about, force)
        cols.append(np.concatenate([force, moment]))
    W = np.array(cols).T  # 6 x N world
    if frame is None:
        frame = np.eye(3)
    f_b = frame.T @ W[:3]
    m_b = frame.T @ W[3:]
    return np.vstack([f_b[2], m_b])


def build_spec(description: RobotDescription, config: SimConfig | None = None):
    cfg = config or SimConfig()
    d = description
    spec = _load_urdf_spec(d.urdf_path)
    spec.modelname = "hydrus_racket"
    spec.compiler.fusestatic = True
    spec.option.timestep = cfg.timestep
    spec.option.gravity = [0.0, 0.0, -d.gravity]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC

    base = spec.body(d.base_link)
    if base is None:
        raise ValueError(f"params: base_link {d.base_link!r} is not a link of {str(d.urdf_path)!r}")
    base.add_freejoint(name="root")

    # geoms from the URDF: visuals to group 2, collisions to group 3 (Menagerie classes)
    racket_link = d.racket["link"]
    head_center = np.asarray(d.racket["head_center"], dtype=float)
    for g in spec.geoms:
        if g.contype == 0 and g.conaffinity == 0:
            g.group = 2
        else:
            g.group = 3
            g.contype, g.conaffinity = ROBOT_BITS
            g.rgba = [0.5, 0.5, 0.5, 0.3]
        if g.parent.name == racket_link and np.linalg.norm(np.asarray(g.pos) - head_center) < 1e-6:
            g.name = "strings" if g.group == 3 else "strings_visual"

    _add_rotors(spec, d, cfg)
    _add_sensors(spec, d)
    _add_scene(spec)

    # tennis ball: hanging still (gravity compensated) until struck or launched; with a drag
    # coefficient MuJoCo's fluid model flies it through air and the robot is shielded from it
    if cfg.ball_position is not None:
        if cfg.ball_drag_coefficient is not None:
            shield_bodies([b for b in spec.bodies if b.name != "world"])
            set_air(spec)
        add_ball(spec.worldbody, cfg.ball_position, drag_coefficient=cfg.ball_drag_coefficient)
    return spec


def _add_rotors(spec, d: RobotDescription, cfg: SimConfig) -> None:
    """A site per rotor and its thrust actuator (drag torque on the gear, first-order motor lag)."""
    tau_m = d.motor_time_constant if cfg.motor_time_constant is None else float(cfg.motor_time_constant)
    for i, r in enumerate(d.rotors, start=1):
        body = spec.body(r["link"])
        if body is None:
            raise ValueError(f"params: rotor {i} link {r['link']!r} is not in the URDF")
        body.add_site(name=f"thrust{i}", pos=list(map(float, r["position"])), quat=_quat_z_to(r["axis"]),
                      size=[0.01, 0.01, 0.01], group=4)
        act = spec.add_actuator(name=f"thrust{i}", target=f"thrust{i}")
        act.trntype = mujoco.mjtTrn.mjTRN_SITE
        act.gear = [0.0, 0.0, 1.0, 0.0, 0.0, -d.drag_ratio * float(r["spin"])]
        act.ctrllimited = True
        act.ctrlrange = [d.thrust_min, d.thrust_max]
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = 1.0
        act.biastype = mujoco.mjtBias.mjBIAS_NONE
        if tau_m > 0:
            act.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
            act.dynprm[0] = tau_m


def _add_sensors(spec, d: RobotDescription) -> None:
    """The imu site where the flight controller is (fused into its link at compile: placed via the
    URDF joint) with gyro, accelerometer and orientation sensors, and the racket's sweet spot."""
    imu_body, imu_pos = _fixed_link_pose(spec, d.imu_link)
    imu_body.add_site(name="imu", pos=imu_pos, size=[0.01, 0.01, 0.01], group=4)
    for kind, name in ((mujoco.mjtSensor.mjSENS_GYRO, "body_gyro"),
                       (mujoco.mjtSensor.mjSENS_ACCELEROMETER, "body_linacc"),
                       (mujoco.mjtSensor.mjSENS_FRAMEQUAT, "body_quat")):
        s = spec.add_sensor(name=name, type=kind, objname="imu")
        s.objtype = mujoco.mjtObj.mjOBJ_SITE

    racket = spec.body(d.racket["link"])
    racket.add_site(name="sweet_spot", pos=list(map(float, d.racket["sweet_spot"])),
                    size=[0.01, 0.01, 0.01], rgba=[1, 1, 0, 1], group=4)


def _add_scene(spec) -> None:
    """Floor, light, headlight and the offscreen buffer's size."""
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.2, 0.3, 0.4], rgb2=[0.1, 0.2, 0.3], width=300, height=300)
    spec.add_texture(name="skybox", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     rgb1=[0.3, 0.5, 0.7], rgb2=[0.0, 0.0, 0.0], width=512, height=3072)
    mat = spec.add_material(name="grid", texrepeat=[10, 10], reflectance=0.1)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    floor = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.05],
                                    material="grid")
    floor.contype, floor.conaffinity = FLOOR_BITS
    spec.worldbody.add_light(name="sun", pos=[0, 0, 6], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             diffuse=[0.7, 0.7, 0.7], specular=[0.2, 0.2, 0.2])
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720


def _fixed_link_pose(spec: mujoco.MjSpec, link: str):
    """(moving parent body, position in it) of a URDF link that compile-time fusing merges into
    its nearest ancestor with a joint (only translations supported; rotations are ignored, fine for
    the IMU site's placement)."""
    body = spec.body(link)
    if body is None:
        raise ValueError(f"params: link {link!r} not in the URDF")
    pos = np.zeros(3)
    while body.parent is not None and len(body.joints) == 0 and body.parent.name != "world":
        pos = pos + np.asarray(body.pos)
        body = body.parent
    return body, pos


def build(model=None, config: SimConfig | None = None, *, description: RobotDescription | None = None) -> SimModel:
    """Compile the MuJoCo model for the robot ``model`` (anything with ``urdf_path`` and
    ``params_path``; default: the package's Hydrus) and return a :class:`SimModel`."""
    cfg = config or SimConfig()
    _check_ball(cfg)
    desc = description or (RobotDescription.from_model(model) if model is not None else RobotDescription.load())
    spec = build_spec(desc, cfg)
    kps, kvs = _add_servos(spec, desc, cfg)
    ctrl = _add_hover_key(spec, desc, cfg)
    # camera: fixed position looking at the robot
    look = np.asarray(cfg.start_cog_position, dtype=float)
    spec.worldbody.add_camera(name="side", mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM,
                              targetbody=desc.base_link, pos=look + np.array([-1.0, -5.5, 1.6]), fovy=55)
    m = spec.compile()
    base_body = m.body(desc.base_link).id
    robot_bodies = np.array([b for b in range(m.nbody) if m.body_rootid[b] == base_body])
    robot_geoms = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] in set(robot_bodies)
                            and m.geom_contype[g] != 0])
    head_center = np.asarray(desc.racket["head_center"], dtype=float)
    racket_body = m.body(desc.racket["link"]).id
    head_geoms = np.array([g for g in robot_geoms if m.geom_bodyid[g] == racket_body
                           and np.linalg.norm(m.geom_pos[g] - head_center) < 1e-6])
    has_ball = cfg.ball_position is not None
    return SimModel(
        model=m, description=desc, config=cfg,
        rotor_actuators=np.array([m.actuator(f"thrust{i}").id for i in range(1, len(desc.rotors) + 1)]),
        joint_actuators=np.array([m.actuator(n).id for n in desc.joint_names]),
        joint_qpos=np.array([m.jnt_qposadr[m.joint(n).id] for n in desc.joint_names]),
        joint_dof=np.array([m.jnt_dofadr[m.joint(n).id] for n in desc.joint_names]),
        servo_stiffness=np.array(kps), servo_damping=np.array(kvs), base_body=base_body,
        racket_body=racket_body, ball_body=m.body("ball").id if has_ball else None,
        ball_geom=m.geom("ball").id if has_ball else None, racket_head_geoms=head_geoms,
        robot_geoms=robot_geoms, robot_bodies=robot_bodies, sweet_spot_site=m.site("sweet_spot").id,
        imu_site=m.site("imu").id, hover_qpos=m.key("hover").qpos.copy(), hover_ctrl=ctrl, spec=spec)


def _check_ball(cfg: SimConfig) -> None:
    if cfg.ball_position is not None:
        bp = np.asarray(cfg.ball_position, dtype=float)
        if bp.shape != (3,) or not np.all(np.isfinite(bp)):
            raise ValueError(f"ball_position must be 3 finite numbers, got {cfg.ball_position!r}")
        if bp[2] < BALL_RADIUS:
            raise ValueError(f"ball_position {tuple(bp)} is inside the floor (z < ball radius {BALL_RADIUS} m)")


def _add_servos(spec, desc: RobotDescription, cfg: SimConfig) -> tuple[list, list]:
    """A position servo per joint (stiffness J w², damping 2 J w, J the joint's inertia at the
    default shape: the spec is compiled once to read it) and the joints' ranges; (kp, kv) lists."""
    m0 = spec.compile()
    d0 = mujoco.MjData(m0)
    qadr = np.array([m0.jnt_qposadr[m0.joint(n).id] for n in desc.joint_names])
    dadr = np.array([m0.jnt_dofadr[m0.joint(n).id] for n in desc.joint_names])
    d0.qpos[qadr] = desc.default_q
    mujoco.mj_forward(m0, d0)
    M = np.zeros((m0.nv, m0.nv))
    mujoco.mj_fullM(m0, d0, M)
    J = np.diag(M)[dadr]
    racket_joint = desc.racket.get("joint", desc.joint_names[-1])
    kps, kvs = [], []
    for name, Jk in zip(desc.joint_names, J):
        lim = desc.joints[name]
        if name == racket_joint:
            tc = cfg.racket_servo_time_constant or lim.get("servo_time_constant", 0.02)
        else:
            tc = lim.get("servo_time_constant", cfg.link_servo_time_constant)
        w = 1.0 / tc
        kp, kv = Jk * w * w, 2.0 * Jk * w
        kps.append(kp)
        kvs.append(kv)
        act = spec.add_actuator(name=name, target=name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = kp
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[0:3] = [0.0, -kp, -kv]
        act.ctrllimited = True
        act.ctrlrange = [lim["position_min"] - cfg.servo_target_margin, lim["position_max"] + cfg.servo_target_margin]
        act.forcelimited = True
        act.forcerange = [-lim["torque_max"], lim["torque_max"]]
        jnt = spec.joint(name)
        jnt.range = [lim["position_min"], lim["position_max"]]
        jnt.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        jnt.armature = 1e-4
        jnt.damping = [1e-3, 0.0, 0.0]
    return kps, kvs


def _add_hover_key(spec, desc: RobotDescription, cfg: SimConfig) -> np.ndarray:
    """The ``hover`` keyframe: the CoG at the start point and yaw, the start joint angles, the
    hover thrusts as controls and motor states; returns its controls."""
    m = spec.compile()
    data = mujoco.MjData(m)
    rotor_act = np.array([m.actuator(f"thrust{i}").id for i in range(1, len(desc.rotors) + 1)])
    joint_act = np.array([m.actuator(n).id for n in desc.joint_names])
    qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in desc.joint_names])
    base_body = m.body(desc.base_link).id
    data.qpos[:] = m.qpos0
    q_start = desc.default_q if cfg.start_q is None else np.asarray(cfg.start_q, dtype=float)
    data.qpos[qadr] = q_start
    data.qpos[3:7] = [np.cos(cfg.start_yaw / 2), 0, 0, np.sin(cfg.start_yaw / 2)]
    mujoco.mj_forward(m, data)
    com = data.subtree_com[base_body].copy()
    data.qpos[0:3] += np.asarray(cfg.start_cog_position) - com
    mujoco.mj_forward(m, data)
    A = mujoco_allocation(m, data, rotor_act, data.subtree_com[base_body])
    weight = m.body_subtreemass[base_body] * -m.opt.gravity[2]
    hover = np.linalg.lstsq(A, np.array([weight, 0.0, 0.0, 0.0]), rcond=None)[0]
    ctrl = np.zeros(m.nu)
    ctrl[rotor_act] = hover
    ctrl[joint_act] = q_start
    act_state = np.zeros(m.na)
    for k, a in enumerate(rotor_act):
        if m.actuator_dyntype[a] != mujoco.mjtDyn.mjDYN_NONE:
            act_state[m.actuator_actadr[a]] = hover[k]
    spec.add_key(name="hover", qpos=data.qpos.copy(), ctrl=ctrl, act=act_state)
    return ctrl
