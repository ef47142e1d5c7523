"""Closed-loop simulation: reference (plan) -> controller -> MuJoCo, with contact events and metrics.

:class:`Simulation` steps the MuJoCo model at its timestep (0.5 ms), runs the estimator and the
controller at ``control_rate_hz`` (500 Hz) and writes their commands (zero-order hold). Every step
it looks for contacts of the ball: the first one switches the ball's gravity compensation off
(it hangs still until then) and is recorded; it is a *hit* when the other geom is the racket head
(strings). Metrics (see docs/simulation.md for the exact definitions) are computed by
:func:`compute_metrics` from the recorded log.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from aerialswing.control import (Controller, ControllerGains, EstimatorConfig, NoisyEstimator,
                                 ServoModel, StateEstimate, TabulatedReference, yaw_of)
from aerialswing.control.allocation import SATURATION_COLLECTIVE
from aerialswing.control.supervisor import Supervisor, SupervisorSettings
from aerialswing.sim.ball import launch
from aerialswing.sim.build import SimModel
from aerialswing.sim.perturbation import Perturbation, apply_to_model, scaled_estimator
from aerialswing.sim.wind import DrydenGust, LinkDrag

CRASH_HEIGHT = 0.05          # m: any robot part this close to the floor is a crash
CRASH_TILT_DEG = 80.0
RECOVERY_RADIUS = 0.10       # m
RECOVERY_SPEED = 0.10        # m/s
BALL_EXIT_DELAY = 0.10       # s after contact for the ball's exit velocity
NEAR_RADIUS = 0.4            # m: sweet spot this close to the untouched ball -> single steps
#: the fastest control (and slow-motion frame) rate a run takes: 5x the physics' 2 kHz, which
#: steps the controller at most once a physics step anyway (the reference is tabulated at it)
MAX_CONTROL_RATE_HZ = 10_000.0
#: the longest simulated run (s): the logs and the tabulated reference grow with it
MAX_RUN_DURATION_S = 3600.0


@dataclass
class RunConfig:
    control_rate_hz: float = 500.0
    settle_time: float = 2.5            # s of simulated hover after the reference's end
    duration: float | None = None       # total simulated time (default: reference end + settle)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    gains: ControllerGains = field(default_factory=ControllerGains)
    seed: int = 0
    log_every: int = 5                  # control ticks between log rows (5 -> 100 Hz at 500 Hz)
    stop_on_crash: bool = True
    frame_rate: float = 0.0             # > 0: keep qpos snapshots at this rate for a video
    slow_motion_window: tuple | None = None  # (t0, t1): frames at slow_motion_rate in it
    slow_motion_rate: float = 120.0
    tabulate_reference: bool = True     # sample the reference once on the control grid (faster)
    use_feedforward: bool = True        # the plan's feed-forward rotor thrusts (reaction torques)
    # the simulated robot's and world's mismatch with the nominal model (sim.perturbation); the
    # planner and the controller keep the nominal model
    perturbation: Perturbation = field(default_factory=Perturbation)
    supervisor: SupervisorSettings = field(default_factory=SupervisorSettings)

    def __post_init__(self) -> None:
        """Every field checked by name (a NaN or zero rate was a ZeroDivisionError or numpy's
        "arange: cannot compute length", a rate of 1e9 Hz or a duration of 1e9 s a MemoryError)."""
        from aerialswing.planning.problem import positive
        from aerialswing.primitives._validate import integer, show

        for name in ("control_rate_hz", "slow_motion_rate", "frame_rate"):   # frame_rate 0: no video
            value = positive(name, getattr(self, name), allow_zero=name == "frame_rate")
            if value > MAX_CONTROL_RATE_HZ:
                raise ValueError(f"{name}: must be at most {MAX_CONTROL_RATE_HZ:g}, "
                                 f"got {show(getattr(self, name))}")
            setattr(self, name, value)
        for name in ("settle_time", "duration"):
            value = getattr(self, name)
            if value is not None or name != "duration":
                value = positive(name, value, allow_zero=name == "settle_time")
                if value > MAX_RUN_DURATION_S:
                    raise ValueError(f"{name}: must be at most {MAX_RUN_DURATION_S:g} s, got {show(value)}")
            setattr(self, name, value)
        self.seed = integer("seed", self.seed, minimum=0)
        self.log_every = integer("log_every", self.log_every, minimum=1)
        for name in ("stop_on_crash", "tabulate_reference", "use_feedforward"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ValueError(f"{name}: must be True or False, got {show(getattr(self, name))}")
        _check_window(self.slow_motion_window)
        for name, kind, optional in (("estimator", EstimatorConfig, True), ("gains", ControllerGains, False),
                                     ("perturbation", Perturbation, False), ("supervisor", SupervisorSettings, False)):
            value = getattr(self, name)
            if not (isinstance(value, kind) or (optional and value is None)):
                raise ValueError(f"{name}: must be a {kind.__name__}, got {show(value)}")


def _check_window(window) -> None:
    """``slow_motion_window``: None or (t0, t1), finite, t0 <= t1."""
    from aerialswing.planning.problem import interval

    if window is not None:
        interval("slow_motion_window", window)


@dataclass
class ContactEvent:
    time: float
    position: np.ndarray
    geom: int
    racket_head: bool
    sweet_spot_position: np.ndarray
    sweet_spot_velocity: np.ndarray
    ball_velocity_before: np.ndarray


@dataclass
class SimLog:
    time: list = field(default_factory=list)
    cog: list = field(default_factory=list)
    cog_ref: list = field(default_factory=list)
    cog_velocity: list = field(default_factory=list)
    rpy: list = field(default_factory=list)
    rpy_ref: list = field(default_factory=list)
    tilt: list = field(default_factory=list)
    yaw_error: list = field(default_factory=list)
    thrust_cmd: list = field(default_factory=list)
    thrust: list = field(default_factory=list)
    q: list = field(default_factory=list)
    q_ref: list = field(default_factory=list)
    ball: list = field(default_factory=list)
    min_height: list = field(default_factory=list)

    def arrays(self) -> dict:
        return {k: np.asarray(v) for k, v in self.__dict__.items()}


@dataclass
class SimResult:
    metrics: dict
    log: dict
    contact: ContactEvent | None
    frames: list                   # (time, qpos) snapshots for rendering
    thrust_range: tuple
    hit_time_planned: float | None


def _as_slice(index):
    """An increasing, evenly spaced index array as the equivalent slice (else the array itself):
    basic slicing is cheaper than fancy indexing."""
    idx = np.asarray(index)
    if idx.ndim != 1 or not idx.size or idx.dtype.kind not in "iu":
        return index
    start = int(idx[0])
    step = int(idx[1] - idx[0]) if idx.size > 1 else 1
    if step >= 1 and np.array_equal(idx, start + step * np.arange(idx.size)):
        return slice(start, start + step * (idx.size - 1) + 1, step)
    return index


def rpy_of(R: np.ndarray) -> np.ndarray:
    """ZYX Euler angles (roll, pitch, yaw)."""
    pitch = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    return np.array([math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])])


def _rpy9(r):
    """rpy_of for a row-major 9-sequence of floats, as a tuple (the same arithmetic)."""
    pitch = -math.asin(max(-1.0, min(1.0, r[6])))
    return math.atan2(r[7], r[8]), pitch, math.atan2(r[3], r[0])


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class _ContactProbe:
    """The sweet spot's position and velocity and the ball's velocity before the last physics
    step near the ball (the state a contact event reports), and a scratch 6-vector."""

    def __init__(self):
        self.spot_position = np.zeros(3)
        self.spot_velocity = np.zeros(3)
        self.ball_velocity = np.zeros(3)
        self.vel6 = np.zeros(6)


@dataclass(frozen=True, slots=True)
class _Loop:
    """A run's fixed quantities (``Simulation._loop``)."""
    n_ticks: int                  # control ticks to the end
    steps_per_tick: int           # physics steps per control tick
    frame_dt: float | None        # s between video frames (None: no frames)
    head: set                     # the racket head's geoms (a contact with one is a hit)
    rotor_act_adr: object         # the rotors' actuator states (slice or index array)
    ball_dof: int | None          # the ball's first velocity index (None: no ball)
    wind: np.ndarray              # the steady wind (m/s)
    gust: DrydenGust | None       # the run's turbulence
    probe: _ContactProbe          # the state before the last physics step near the ball


@dataclass(slots=True)
class _Flight:
    """What a run's ticks accumulate (``Simulation._tick``): the log and the frames, the ball's
    contact and velocities, and the figures the metrics read."""
    launched: bool = True                      # the thrown ball released (True: no throw)
    log: SimLog = field(default_factory=SimLog)
    frames: list = field(default_factory=list)
    next_frame: float = 0.0                    # s: the next video frame's time
    contact: ContactEvent | None = None
    ball_launch: tuple | None = None           # (time, velocity): the first tick off the strings
    ball_exit: np.ndarray | None = None        # velocity BALL_EXIT_DELAY after the contact
    crashed: bool = False
    max_tilt: float = 0.0                      # deg
    max_yaw_err: float = 0.0                   # rad
    saturated_ticks: int = 0
    sq_err: float = 0.0                        # sum of squared CoG tracking errors (m²)
    n_err: int = 0


class Simulation:
    """One closed-loop run. ``robot_model`` is the controller's model (``aerialswing.robot``);
    ``reference`` is a ``SwingPlan`` or any object with its ``sample(t)``."""

    def __init__(self, sim: SimModel, robot_model, reference, *, config: RunConfig | None = None,
                 ball_direction=None, recovery_point=None, hit_time: float | None = None, throw=None):
        self.sim = sim
        # a thrown ball (sim.throws.Throw): held at the launcher until its launch time, then released
        # with its launch velocity (the model must be built with sim.throws.throw_config(throw))
        self.throw = throw
        if throw is not None and sim.ball_body is None:
            raise ValueError("throw: the model has no ball (build it with sim.throws.throw_config(throw))")
        self.robot_model = robot_model
        self.reference = reference
        self.config = config or RunConfig()
        self.perturbation = self.config.perturbation
        # the controller keeps the nominal motor time constant: read before the perturbation
        tau_m = float(sim.model.actuator_dynprm[sim.rotor_actuators[0], 0])
        self.m = sim.model if self.perturbation.is_nominal else apply_to_model(
            sim.model, self.perturbation, robot_bodies=sim.robot_bodies, base_body=sim.base_body,
            rotor_actuators=sim.rotor_actuators)
        self.d = mujoco.MjData(self.m)
        desc = sim.description
        limits = [desc.joints[n] for n in desc.joint_names]
        self.servo = ServoModel(stiffness=sim.servo_stiffness, damping=sim.servo_damping,
                                velocity_max=np.array([l["velocity_max"] for l in limits]),
                                angle_min=np.array([l["position_min"] for l in limits]),
                                angle_max=np.array([l["position_max"] for l in limits]))
        self.thrust_range = (desc.thrust_min, desc.thrust_max)
        ref_end = float(getattr(reference, "duration", 0.0) or 0.0)
        self.total_time = self.config.duration if self.config.duration is not None else ref_end + self.config.settle_time
        if self.config.tabulate_reference:
            reference = TabulatedReference(reference, 1.0 / self.config.control_rate_hz, self.total_time + 0.01)
        self.controller = Controller(robot_model, reference, self.servo, gains=self.config.gains,
                                     rate_hz=self.config.control_rate_hz, thrust_range=self.thrust_range,
                                     motor_time_constant=tau_m, use_feedforward=self.config.use_feedforward)
        self._controller_reference = self.controller.reference
        self.estimator_config = scaled_estimator(self.config.estimator, self.perturbation)
        self.estimator = NoisyEstimator(self.estimator_config, seed=self.config.seed)
        self.supervisor = Supervisor(self.config.supervisor, rate_hz=self.config.control_rate_hz)
        self.drag = LinkDrag(self.m, sim.robot_bodies) if self.perturbation.has_wind else None
        self.ball_direction = None if ball_direction is None else np.asarray(ball_direction, float) / np.linalg.norm(ball_direction)
        self.recovery_point = recovery_point
        self.hit_time = hit_time
        # called as tick_hook(t, touched) at every control tick, before the controller: the robot's
        # onboard loop beside the controller (sim.throw: the ball tracker and the replanner);
        # ``touched``: the ball has met the robot
        self.tick_hook = None
        self._robot_geom_set = frozenset(int(x) for x in sim.robot_geoms)
        # geometry for the floor-clearance check (local AABBs of the robot's collision geoms)
        g = sim.robot_geoms
        self._aabb_c = self.m.geom_aabb[g, :3]
        self._aabb_h = self.m.geom_aabb[g, 3:]
        # index arrays that are contiguous ranges as slices (a slice is cheaper than fancy indexing)
        self._geoms = _as_slice(g)
        self._rotor_ctrl = _as_slice(sim.rotor_actuators)
        self._joint_ctrl = _as_slice(sim.joint_actuators)
        self._joint_qpos = _as_slice(sim.joint_qpos)
        self._joint_dof = _as_slice(sim.joint_dof)

    # -- state -------------------------------------------------------------------------------
    def truth(self) -> StateEstimate:
        d = self.d
        # from qpos (the state after the last step), not xmat (computed before its integration);
        # one copy of qpos and of qvel, the fields are views into them
        qpos, qvel = d.qpos.copy(), d.qvel.copy()
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, qpos[3:7])
        return StateEstimate(d.time, qpos[0:3], mat.reshape(3, 3), qvel[0:3], qvel[3:6], qpos[self._joint_qpos],
                             qvel[self._joint_dof])

    def cog(self):
        """The robot's CoG position and velocity (world). ``mj_step`` computes ``subtree_com``
        but not ``subtree_linvel`` (MuJoCo fills it on demand, in ``mj_subtreeVel``): without
        that call the velocity read 0 on every step, and the recovery's speed test (below
        ``RECOVERY_SPEED``) passed whatever the robot did."""
        b = self.sim.base_body
        mujoco.mj_subtreeVel(self.m, self.d)
        return self.d.subtree_com[b].copy(), self.d.subtree_linvel[b].copy()

    def min_robot_height(self) -> float:
        d, g = self.d, self._geoms
        z_row = d.geom_xmat[g, 6:9]                      # third row of each geom's rotation
        zc = d.geom_xpos[g, 2] + (z_row * self._aabb_c).sum(1)
        zh = (np.abs(z_row) * self._aabb_h).sum(1)
        return float((zc - zh).min())

    def _ball_touching(self) -> bool:
        bg = self.sim.ball_geom
        return any(bg == c.geom1 or bg == c.geom2 for c in self.d.contact[: self.d.ncon])

    def _first_contact(self, head, ss_pos, ss_vel, ball_vel_prev):
        """The ball's first contact with the robot in ``d.contact`` (the collision of the step just
        taken), or None; a thrown ball that falls to the floor has met no robot. Switches the
        ball's gravity compensation off."""
        m, d = self.m, self.d
        ball_geom = self.sim.ball_geom
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if ball_geom in (g1, g2):
                other = g2 if g1 == ball_geom else g1
                if other not in self._robot_geom_set:
                    continue
                m.body_gravcomp[self.sim.ball_body] = 0.0
                return ContactEvent(d.time - m.opt.timestep, np.array(c.pos), other, other in head,
                                    ss_pos, ss_vel, ball_vel_prev)
        return None

    def _gust(self):
        """The run's Dryden turbulence (seeded from the run's seed, its own stream), or None."""
        p = self.perturbation
        if p.gust_sigma <= 0:
            return None
        altitude = float(self.sim.config.start_cog_position[2])
        return DrydenGust(p.gust_sigma, p.wind, dt=1.0 / self.config.control_rate_hz, altitude_m=altitude,
                          seed=[int(self.config.seed), 14])

    def _supervise(self, est: StateEstimate, cmd) -> None:
        """Feed the supervisor; on its trip, the controller flies its safe hover from the next tick."""
        cog = self.controller.last_cog[0]
        ref = self.controller.last_reference
        # saturation that matters: the collective or roll/pitch had to give way (not yaw alone,
        # whose drag authority the ball's kick exceeds in every nominal swing)
        lost = self.controller.last_saturation_level >= SATURATION_COLLECTIVE
        if self.supervisor.update(est.time, cog, ref.cog_position, est.base_orientation, lost,
                                  cmd.diagnostics["desired_rotation"], getattr(ref, "phase", "approach")):
            self.controller.reference = self.supervisor.hover_reference(
                self.robot_model, cog, yaw_of(est.base_orientation), est.joint_positions)
            self.controller.use_gains(self.supervisor.settings.safe_gains)

    def _reset(self) -> None:
        """The hover keyframe, and the controller, estimator and supervisor as new."""
        m, d = self.m, self.d
        mujoco.mj_resetDataKeyframe(m, d, m.key("hover").id)
        mujoco.mj_forward(m, d)
        self.controller.gains = self.config.gains
        self.controller.reset()
        self.controller.reference = self._controller_reference   # an earlier run's abort hover undone
        self.estimator = NoisyEstimator(self.estimator_config, seed=self.config.seed)
        self.supervisor.reset()

    def _record_frame(self, frames: list, frame_dt: float) -> float:
        """Append (time, qpos) to ``frames``; returns the time to the next frame (shorter in the
        slow-motion window)."""
        d, cfg = self.d, self.config
        frames.append((d.time, d.qpos.copy()))
        w = cfg.slow_motion_window
        slow = w is not None and w[0] <= d.time < w[1]
        return 1.0 / cfg.slow_motion_rate if slow else frame_dt

    def _log_row(self, log, ref, cmd, xl, tilt: float, yaw_err: float, rotor_act_adr) -> float:
        """Append this tick's row to ``log``; returns the robot's lowest point (m)."""
        m, d, s = self.m, self.d, self.sim
        hmin = self.min_robot_height()
        cog, cogv = self.cog()
        log.time.append(d.time)
        log.cog.append(cog)
        log.cog_ref.append(np.asarray(ref.cog_position, dtype=float))
        log.cog_velocity.append(cogv)
        log.rpy.append(_rpy9(xl))          # rows as float tuples: the same arrays at the end
        log.rpy_ref.append(_rpy9(np.asarray(cmd.diagnostics["desired_rotation"]).ravel().tolist()))
        log.tilt.append(tilt)
        log.yaw_error.append(math.degrees(yaw_err))
        log.thrust_cmd.append(np.asarray(cmd.rotor_thrusts).copy())
        log.thrust.append(d.act[rotor_act_adr].copy() if m.na else d.ctrl[self._rotor_ctrl].copy())
        log.q.append(d.qpos[self._joint_qpos].copy())
        log.q_ref.append(np.asarray(ref.q, dtype=float).copy())
        log.ball.append(d.xpos[s.ball_body].copy() if s.ball_body is not None else np.full(3, np.nan))
        log.min_height.append(hmin)
        return hmin

    def _step_tick(self, steps_per_tick: int, contact, head, probe: "_ContactProbe"):
        """One control period of physics; returns the ball's first contact (``contact`` if it
        already happened). Near the ball (``NEAR_RADIUS``) it steps one physics step at a time and
        records the sweet spot's and the ball's state before each (``probe``), so that the contact
        event carries the state just before the strings met the ball."""
        m, d, s = self.m, self.d, self.sim
        near = False
        if s.ball_geom is not None and contact is None:
            sx, sy, sz = d.site_xpos[s.sweet_spot_site].tolist()
            bx, by, bz = d.xpos[s.ball_body].tolist()
            dx, dy, dz = sx - bx, sy - by, sz - bz
            near = dx * dx + dy * dy + dz * dz < NEAR_RADIUS**2
        if not near:
            mujoco.mj_step(m, d, nstep=steps_per_tick)
            if s.ball_geom is not None and contact is None and d.ncon:
                contact = self._first_contact(head, probe.spot_position, probe.spot_velocity,
                                              probe.ball_velocity)
            return contact
        ball_dof = m.jnt_dofadr[m.body_jntadr[s.ball_body]]
        for _ in range(steps_per_tick):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, s.sweet_spot_site, probe.vel6, 0)
            probe.spot_velocity = probe.vel6[3:].copy()
            probe.spot_position = d.site_xpos[s.sweet_spot_site].copy()
            probe.ball_velocity = d.qvel[ball_dof:ball_dof + 3].copy()
            mujoco.mj_step(m, d)
            if d.ncon:
                contact = self._first_contact(head, probe.spot_position, probe.spot_velocity,
                                              probe.ball_velocity)
                if contact is not None:
                    break
        return contact

    # -- the loop ----------------------------------------------------------------------------
    def run(self, progress=None) -> SimResult:
        """Simulate from the hover keyframe; ``progress(t, total)`` is called every 0.1 s."""
        try:
            return self._run(progress)
        finally:
            if self.sim.ball_body is not None:
                self.m.body_gravcomp[self.sim.ball_body] = 1.0   # leave the model as it was built

    def _run(self, progress=None) -> SimResult:
        """The loop: set-up (``_loop``), one ``_tick`` per control period until the end or a
        crash (with ``stop_on_crash``), then the metrics (``_result``)."""
        self._reset()
        loop, flight = self._loop(), _Flight(launched=self.throw is None)
        wall0 = _time.perf_counter()
        for tick in range(loop.n_ticks):
            if not self._tick(loop, flight, tick, progress):
                break
        return self._result(flight, _time.perf_counter() - wall0)

    def _loop(self) -> _Loop:
        """The run's fixed quantities (after ``_reset``: the gust starts its stream here)."""
        m, s, cfg = self.m, self.sim, self.config
        n_steps = int(round(self.total_time / m.opt.timestep))
        steps_per_tick = max(1, int(round(1.0 / (cfg.control_rate_hz * m.opt.timestep))))
        ball_body = s.ball_body
        return _Loop(
            n_ticks=int(math.ceil(n_steps / steps_per_tick)), steps_per_tick=steps_per_tick,
            frame_dt=1.0 / cfg.frame_rate if cfg.frame_rate > 0 else None,
            head=set(int(x) for x in s.racket_head_geoms),
            rotor_act_adr=_as_slice(m.actuator_actadr[s.rotor_actuators]),
            ball_dof=m.jnt_dofadr[m.body_jntadr[ball_body]] if ball_body is not None else None,
            wind=np.asarray(self.perturbation.wind, dtype=float), gust=self._gust(),
            probe=_ContactProbe())

    def _tick(self, loop: _Loop, flight: _Flight, tick: int, progress) -> bool:
        """One control period: the throw's release and the hook, the control, the tracking
        figures, the log row (every ``log_every`` ticks), the crash check, a video frame when
        due, the physics; False when the run stops here (a crash, with ``stop_on_crash``)."""
        d, cfg = self.d, self.config
        self._before_control(flight)
        cmd = self._control(loop)
        flight.saturated_ticks += int(cmd.saturated)
        ref = self.controller.last_reference
        xl, tilt, yaw_err = self._track(flight, ref)
        if tilt > CRASH_TILT_DEG:
            flight.crashed = True
        if tick % cfg.log_every == 0:
            if self._log_row(flight.log, ref, cmd, xl, tilt, yaw_err,
                             loop.rotor_act_adr) < CRASH_HEIGHT:
                flight.crashed = True
            if progress is not None and tick % (10 * cfg.log_every) == 0:
                progress(d.time, self.total_time)
        if flight.crashed and cfg.stop_on_crash:
            return False
        if loop.frame_dt is not None and d.time >= flight.next_frame - 1e-9:
            flight.next_frame += self._record_frame(flight.frames, loop.frame_dt)
        self._physics(loop, flight)
        return True

    def _before_control(self, flight: _Flight) -> None:
        """Release the thrown ball when its launch time has come; call the tick hook."""
        d = self.d
        if not flight.launched and d.time >= self.throw.launch_time - 1e-9:
            launch(self.m, d, self.throw.launch_velocity, position=self.throw.launch_position)
            flight.launched = True
        if self.tick_hook is not None:
            self.tick_hook(d.time, flight.contact is not None)

    def _control(self, loop: _Loop):
        """Estimate, control, write the commands (and the wind's drag), feed the supervisor;
        returns the controller's command."""
        d = self.d
        est = self.estimator.update(self.truth())
        cmd = self.controller.update(est)
        d.ctrl[self._rotor_ctrl] = cmd.rotor_thrusts
        d.ctrl[self._joint_ctrl] = cmd.joint_targets
        if self.drag is not None:
            gust = loop.gust
            self.drag.apply(d, loop.wind + gust.step() if gust is not None else loop.wind)
        self._supervise(est, cmd)
        return cmd

    def _track(self, flight: _Flight, ref) -> tuple:
        """This tick's tilt (deg) and yaw error (rad) against ``ref`` into the run's maxima, the
        CoG's squared tracking error into its sum; returns (base rotation as a row-major
        9-list, tilt, yaw error)."""
        d, base = self.d, self.sim.base_body
        xl = d.xmat[base].tolist()
        xm0, _, _, xm3, _, _, _, _, xm8 = xl
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, xm8))))
        yaw_err = abs((math.atan2(xm3, xm0) - float(ref.yaw) + math.pi) % (2 * math.pi) - math.pi)
        flight.max_tilt = max(flight.max_tilt, tilt)
        flight.max_yaw_err = max(flight.max_yaw_err, yaw_err)
        cx, cy, cz = d.subtree_com[base].tolist()
        rx, ry, rz = ref.cog_position.tolist()
        ex, ey, ez = cx - rx, cy - ry, cz - rz
        flight.sq_err += ex * ex + ey * ey + ez * ez
        flight.n_err += 1
        return xl, tilt, yaw_err

    def _physics(self, loop: _Loop, flight: _Flight) -> None:
        """One control period of physics (``_step_tick``); the ball's velocity as it leaves the
        strings and ``BALL_EXIT_DELAY`` after the contact."""
        d, dof = self.d, loop.ball_dof
        contact = flight.contact = self._step_tick(loop.steps_per_tick, flight.contact, loop.head,
                                                   loop.probe)
        if contact is not None and flight.ball_launch is None and not self._ball_touching():
            flight.ball_launch = (d.time, d.qvel[dof:dof + 3].copy())
        if (contact is not None and flight.ball_exit is None
                and d.time >= contact.time + BALL_EXIT_DELAY - 1e-9):
            flight.ball_exit = d.qvel[dof:dof + 3].copy()

    def _result(self, flight: _Flight, wall: float) -> SimResult:
        """The run's log, metrics (with the supervisor's) and frames."""
        logs = flight.log.arrays()
        metrics = compute_metrics(self, logs, self._summary(flight, wall))
        metrics.update(self.supervisor.metrics())
        return SimResult(metrics, logs, flight.contact, flight.frames, self.thrust_range,
                         self.hit_time)

    def _summary(self, flight: _Flight, wall: float) -> FlightSummary:
        """The loop's figures as ``compute_metrics`` reads them (``wall``: s of the loop)."""
        rms = math.sqrt(flight.sq_err / flight.n_err) if flight.n_err else float("nan")
        return FlightSummary(
            contact=flight.contact, ball_exit=flight.ball_exit, ball_launch=flight.ball_launch,
            crashed=flight.crashed, max_tilt=flight.max_tilt, max_yaw_err=flight.max_yaw_err,
            saturated_s=flight.saturated_ticks / self.config.control_rate_hz, tracking_rms=rms,
            sim_time=self.d.time, wall=wall)


def _wrap(angle):
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def swing_metrics(plan, log: dict, contact: ContactEvent | None) -> dict:
    """How compact the swing was (issue 12), from the flown log and the plan's own data:
    ``time_to_hit_s`` (plan start to contact), ``excursion_m`` (the CoG's largest distance
    outside the box spanned by the start and the ball, over the whole flight),
    ``racket_joint_speed_radps`` (|q̇| of the racket joint at contact, central differences of the
    logged angle), ``max_yaw_excursion_deg`` (the yaw's largest deviation from the start yaw) and
    ``final_yaw_error_deg`` (the last logged yaw against the plan's final hover yaw)."""
    out = {"time_to_hit_s": None if contact is None else float(contact.time)}
    t = np.asarray(log["time"], dtype=float)
    ball = getattr(plan, "ball_position", None)
    approach = getattr(plan, "approach", None)
    if ball is None or approach is None or not len(t):
        return out
    start = np.asarray(approach.p0, dtype=float)
    lo, hi = np.minimum(start, ball), np.maximum(start, ball)
    cog = np.asarray(log["cog"], dtype=float)
    outside = np.maximum(np.maximum(lo - cog, cog - hi), 0.0)
    out["excursion_m"] = float(np.linalg.norm(outside, axis=1).max())
    yaw = np.asarray(log["rpy"], dtype=float)[:, 2]
    out["max_yaw_excursion_deg"] = float(np.degrees(np.abs(_wrap(yaw - plan.yaw)).max()))
    final = getattr(plan, "final_yaw", math.nan)
    final = plan.yaw if not math.isfinite(final) else final
    out["final_yaw_error_deg"] = float(np.degrees(abs(_wrap(yaw[-1] - final))))
    r = getattr(plan, "racket_joint", None)
    if contact is not None and r is not None and len(t) > 2:
        rate = np.gradient(np.asarray(log["q"], dtype=float)[:, r], t)
        out["racket_joint_speed_radps"] = float(abs(np.interp(contact.time, t, rate)))
    else:
        out["racket_joint_speed_radps"] = None
    return out


@dataclass(frozen=True)
class FlightSummary:
    """What ``compute_metrics`` reads of a run besides its log (``Simulation._summary``)."""
    contact: ContactEvent | None   # the ball's first contact with the robot
    ball_exit: np.ndarray | None   # the ball's velocity BALL_EXIT_DELAY after the contact
    ball_launch: tuple | None      # (time, velocity) at the first tick the ball is off the strings
    crashed: bool
    max_tilt: float                # deg
    max_yaw_err: float             # rad
    saturated_s: float             # s of rotor saturation
    tracking_rms: float            # m: the CoG's RMS tracking error over the control ticks
    sim_time: float                # s simulated
    wall: float                    # s of wall time of the loop


def compute_metrics(simulation: Simulation, log: dict, flight: FlightSummary) -> dict:
    """The run's metrics (docs/simulation.md) from its log (``SimLog.arrays()``) and
    ``flight``; the simulation gives the ball direction, recovery point, planned hit time and
    reference (a tick hook may have changed them during the run)."""
    contact = flight.contact
    out = {"hit": bool(contact is not None and contact.racket_head)}
    out.update(_contact_metrics(contact))
    out.update(_ball_metrics(flight.ball_exit, simulation.ball_direction))
    if flight.ball_launch is not None:
        out.update(_launch_metrics(flight.ball_launch, contact, simulation.ball_direction))
    if contact is not None:
        out["racket_velocity"] = [float(x) for x in contact.sweet_spot_velocity]
    out["crashed"] = bool(flight.crashed)
    out.update(_recovery_metrics(simulation, log, contact, flight.crashed))
    out["max_tilt_deg"] = float(flight.max_tilt)
    out["max_yaw_error_deg"] = math.degrees(flight.max_yaw_err)
    out["rotor_saturation_s"] = float(flight.saturated_s)
    out.update(swing_metrics(simulation.reference, log, contact))
    out["tracking_rms_m"] = float(flight.tracking_rms)
    out["sim_time_s"] = float(flight.sim_time)
    out["sim_realtime_factor"] = float(flight.sim_time / flight.wall) if flight.wall > 0 else None
    return out


def _contact_metrics(contact: ContactEvent | None) -> dict:
    """The contact's time, its offset from the sweet spot and the racket's speed (None each
    without a contact)."""
    if contact is None:
        return {"contact_time_s": None, "contact_offset_m": None, "racket_speed_mps": None}
    return {"contact_time_s": float(contact.time),
            "contact_offset_m": float(np.linalg.norm(contact.position - contact.sweet_spot_position)),
            "racket_speed_mps": float(np.linalg.norm(contact.sweet_spot_velocity))}


def _direction_error_deg(velocity, direction) -> float | None:
    """The angle (deg) of ``velocity`` to the unit ``direction``; None without a direction or
    for a zero (or NaN) velocity."""
    speed = np.linalg.norm(velocity)
    if direction is None or not speed > 1e-9:
        return None
    c = float(velocity @ direction / speed)
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _ball_metrics(ball_exit, direction) -> dict:
    """The ball's speed and direction error ``BALL_EXIT_DELAY`` after the contact."""
    if ball_exit is None:
        return {"ball_speed_mps": None, "ball_direction_error_deg": None}
    return {"ball_speed_mps": float(np.linalg.norm(ball_exit)),
            "ball_direction_error_deg": _direction_error_deg(ball_exit, direction)}


def _launch_metrics(ball_launch, contact: ContactEvent, direction) -> dict:
    """The ball as it leaves the strings (first control tick without contact), free of
    gravity's 0.1 s of bending: the momentum exchange itself. The direction error only where
    it is defined."""
    t_l, v_l = ball_launch
    out = {"contact_duration_s": float(t_l - contact.time),
           "ball_launch_velocity": [float(x) for x in v_l],
           "ball_launch_speed_mps": float(np.linalg.norm(v_l))}
    error = _direction_error_deg(v_l, direction)
    if error is not None:
        out["ball_launch_direction_error_deg"] = error
    return out


def _recovery_metrics(sim: Simulation, log: dict, contact: ContactEvent | None,
                      crashed: bool) -> dict:
    """Recovery: from the contact (or the planned hit time), the first time after which the CoG
    stays within RECOVERY_RADIUS of the recovery point and below RECOVERY_SPEED to the end."""
    t = log["time"]
    rec_t0 = contact.time if contact is not None else (sim.hit_time or 0.0)
    recovered, rec_time = False, None
    if sim.recovery_point is not None and len(t) and not crashed:
        err = np.linalg.norm(log["cog"] - np.asarray(sim.recovery_point), axis=1)
        speed = np.linalg.norm(log["cog_velocity"], axis=1)
        ok = (err < RECOVERY_RADIUS) & (speed < RECOVERY_SPEED) & (t >= rec_t0)
        if ok[-1]:
            bad = np.nonzero(~ok)[0]
            first = bad[-1] + 1 if len(bad) else 0
            recovered = True
            rec_time = float(t[first] - rec_t0)
    return {"recovered": recovered, "recovery_time_s": rec_time}
