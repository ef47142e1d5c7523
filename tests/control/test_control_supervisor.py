"""The swing supervisor (issue 14 §5): its triggers tick by tick, and in closed loop a swing that
crashes without it ends hovering with it; a nominal swing is never aborted."""

import math

import numpy as np
import pytest

from aerialswing.control.supervisor import Supervisor, SupervisorSettings

LEVEL = np.eye(3)
#: the abort hover's gains before they were chosen for the cascade (2026-12-22): position loop
#: ω_n 2.4 rad/s (K_p 6, K_d 3.5, K_i 2 by default), attitude 6.3 rad/s (K_R 40, K_ω 11)
_OLD_SAFE = dict(position_p=np.array([6.0, 6.0, 12.0]), position_d=np.array([3.5, 3.5, 6.0]),
                 position_i=np.array([2.0, 2.0, 4.0]))


def _tilted(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def _feed(sup, ticks, *, error=0.0, tilt=0.0, saturated=False, attitude_deg=0.0, t0=0.0):
    desired = _tilted(tilt + attitude_deg)       # the thrust axes attitude_deg apart
    tripped = []
    for k in range(ticks):
        t = t0 + k * sup.dt
        if sup.update(t, (error, 0.0, 1.5), (0.0, 0.0, 1.5), _tilted(tilt), saturated, desired):
            tripped.append(t)
    return tripped


@pytest.mark.parametrize("field, value", [("tracking_error_max", 0.0), ("tilt_max_deg", 95.0),
                                          ("saturation_time_max", float("nan")), ("persistence_s", -1.0),
                                          ("safe_height", "1"), ("attitude_error_time", True)])
def test_settings_refuse_bad_thresholds_naming_them(field, value):
    with pytest.raises(ValueError, match=field):
        SupervisorSettings(**{field: value})


@pytest.mark.parametrize("field, value", [("enabled", "no"), ("enabled", None), ("safe_gains", None),
                                          ("tracking_error_max", 10**400)], ids=["enabled-str", "enabled-none",
                                                                                 "gains-none", "bigint"])
def test_settings_refuse_non_flags_and_non_gains(field, value):
    """enabled="no" was truthy (the supervisor ran), safe_gains=None failed at the first abort, an
    int too large for a float was an OverflowError."""
    with pytest.raises(ValueError, match=field):
        SupervisorSettings(**{field: value})


def test_a_short_spike_does_not_trip_it_a_lasting_one_does():
    s = SupervisorSettings()
    sup = Supervisor(s, rate_hz=500.0)
    assert _feed(sup, 5, tilt=s.tilt_max_deg + 10) == []          # 10 ms < persistence 20 ms
    assert _feed(sup, 5) == [] and not sup.aborted
    tripped = _feed(sup, 20, tilt=s.tilt_max_deg + 10, t0=1.0)
    assert tripped == [pytest.approx(1.0 + 9 * sup.dt)]               # the 10th tick: 20 ms
    assert sup.aborted and sup.abort_reason == "tilt" and sup.abort_time == pytest.approx(1.018)
    assert _feed(sup, 50, error=5.0) == []                            # trips once, stays tripped
    assert sup.metrics()["aborted"] is True and sup.metrics()["abort_reason"] == "tilt"


@pytest.mark.parametrize("kwargs, reason, seconds", [
    ({"error": 0.4}, "tracking_error", 0.02),
    ({"saturated": True}, "saturation", 0.3),
    ({"attitude_deg": 20.0}, "attitude_error", 0.06),
])
def test_each_signal_trips_after_its_time(kwargs, reason, seconds):
    sup = Supervisor(SupervisorSettings(), rate_hz=500.0)
    ticks = int(round(seconds * 500))
    assert _feed(sup, ticks - 1, **kwargs) == []
    sup.reset()
    tripped = _feed(sup, ticks + 5, **kwargs)
    assert len(tripped) == 1 and sup.abort_reason == reason
    assert tripped[0] == pytest.approx((ticks - 1) / 500.0)


def test_after_the_hit_the_kick_is_given_more_room():
    """In the recovery phase 18° of attitude error for 80 ms (the ball's kick) or 0.4 s of
    saturation do not trip it; 25° for 0.1 s does. Before the hit the same 18° trips at 60 ms."""
    s = SupervisorSettings()

    def feed(phase, ticks, att=0.0, saturated=False):
        sup = Supervisor(s, rate_hz=500.0)
        for k in range(ticks):
            if sup.update(k * sup.dt, (0, 0, 1.5), (0, 0, 1.5), LEVEL, saturated, _tilted(att), phase):
                return sup, k
        return sup, None

    assert feed("recovery", 40, att=18.0)[1] is None
    assert feed("recovery", 200, saturated=True)[1] is None
    sup, k = feed("recovery", 100, att=25.0)
    assert sup.abort_reason == "attitude_error" and k == 49            # 0.1 s: the 50th tick
    sup, k = feed("approach", 40, att=18.0)
    assert sup.abort_reason == "attitude_error" and k == 29            # 60 ms


def test_below_the_thresholds_or_disabled_it_only_records():
    s = SupervisorSettings()
    sup = Supervisor(s)
    assert _feed(sup, 1000, error=0.2, tilt=30.0, attitude_deg=10.0) == [] and not sup.aborted
    m = sup.metrics()
    assert m["supervisor_max_tracking_error_m"] == pytest.approx(0.2)
    assert m["supervisor_max_tilt_deg"] == pytest.approx(30.0)
    assert m["supervisor_max_attitude_error_deg"] == pytest.approx(10.0)
    off = Supervisor(SupervisorSettings(enabled=False))
    assert _feed(off, 1000, tilt=80.0, saturated=True) == [] and not off.aborted
    assert off.metrics()["supervisor_max_saturation_run_s"] == pytest.approx(2.0)


def test_the_safe_hover_holds_the_point_above_the_safe_height_and_the_joints(robot_model):
    sup = Supervisor(SupervisorSettings(safe_height=1.0))
    q = np.array([1.5, 1.4, 1.2, 0.7])
    ref = sup.hover_reference(robot_model, (0.4, -0.2, 0.6), 0.3, q)
    s = ref.sample(3.0)
    np.testing.assert_allclose(s.cog_position, (0.4, -0.2, 1.0))
    np.testing.assert_allclose(s.q, q)
    assert s.yaw == 0.3 and not np.any(s.cog_acceleration) and not np.any(s.q_dot)
    high = sup.hover_reference(robot_model, (0.4, -0.2, 2.2), 0.3, q).sample(0.0)
    assert high.cog_position[2] == 2.2
    # a joint measured past its limit (noise) is held at the limit
    beyond = sup.hover_reference(robot_model, (0, 0, 1.5), 0.0, q + [0, 0, 0.5, 0]).sample(0.0)
    assert beyond.q[2] == pytest.approx(robot_model.joint_position_max[2])


# ---- closed loop ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def swing():
    """The ball of ``sweep --n 1 --seed 0`` and its plan."""
    from aerialswing.campaign.jobs import sweep_jobs
    from aerialswing.planning import plan_swing
    from aerialswing.robot import load_hydrus

    model = load_hydrus()
    job = sweep_jobs(1, 0)[0]
    plan = plan_swing(model, job.start, job.ball, seed=job.seed, start_yaw=None, threads=1)
    assert plan.status == "ok"
    return model, job, plan


def _fly(swing, perturbation, settings):
    from aerialswing.sim.runner import RunConfig
    from aerialswing.sim.scenario import simulate_swing

    model, job, plan = swing
    return simulate_swing(job.ball, seed=job.seed, start_position=job.start, robot_model=model, plan=plan,
                          run_config=RunConfig(seed=job.seed, perturbation=perturbation, supervisor=settings))


def test_the_supervisor_turns_a_crash_into_a_hover(swing):
    """5x the estimator noise and 3x the motor lag: without the supervisor the swing ends on the
    floor; with it the run aborts and ends hovering (no crash, above 0.5 m, slow and level)."""
    from aerialswing.sim.perturbation import Perturbation

    bad = Perturbation(noise_scale=5.0, motor_lag=0.06)
    crash = _fly(swing, bad, SupervisorSettings(enabled=False)).result
    assert crash.metrics["crashed"] and not crash.metrics["aborted"]
    saved = _fly(swing, bad, SupervisorSettings()).result
    m, log = saved.metrics, saved.log
    assert m["aborted"] and not m["crashed"]
    assert m["abort_reason"] in ("tracking_error", "tilt", "saturation", "attitude_error")
    assert 0.0 < m["abort_time_s"] < log["time"][-1] - 2.0
    tail = log["time"] > log["time"][-1] - 0.5
    assert log["cog"][tail, 2].min() > 0.5
    assert np.linalg.norm(log["cog_velocity"][tail], axis=1).max() < 0.5
    assert log["tilt"][tail].max() < 20.0


def test_a_nominal_swing_is_not_aborted(swing):
    from aerialswing.sim.perturbation import Perturbation

    m = _fly(swing, Perturbation(), SupervisorSettings()).metrics
    assert m["hit"] and not m["crashed"] and not m["aborted"] and m["abort_reason"] is None
    s = SupervisorSettings()
    # the margins: the nominal swing stays well inside every threshold
    assert m["supervisor_max_tracking_error_m"] < 0.5 * s.tracking_error_max
    assert m["supervisor_max_tilt_deg"] < 0.6 * s.tilt_max_deg


def test_the_abort_hover_holds_where_a_less_damped_one_fell():
    """Ball 5 of ``sweep --n 50 --seed 0`` under 5x the noise and 3x the lag: the supervisor
    aborts at ≈ 0.55 s. With the campaign's first abort gains (horizontal K_p 6, K_d 3.5 on an
    attitude loop with K_ω 9) the hover then rolled into a growing oscillation and fell (the
    campaign's one crash); with the safe gains it holds, and settles under 10° of tilt."""
    from dataclasses import replace

    from aerialswing.campaign.jobs import sweep_jobs
    from aerialswing.control.supervisor import safe_gains
    from aerialswing.planning import plan_swing
    from aerialswing.robot import load_hydrus
    from aerialswing.sim.perturbation import Perturbation

    model = load_hydrus()
    job = sweep_jobs(50, 0)[5]
    plan = plan_swing(model, job.start, job.ball, seed=job.seed, start_yaw=None, threads=1)
    bad = Perturbation(noise_scale=5.0, motor_lag=0.06)
    held = _fly((model, job, plan), bad, SupervisorSettings())
    m = held.metrics
    assert m["aborted"] and 0.3 < m["abort_time_s"] < 1.0 and not m["crashed"]
    log = held.result.log
    tail = log["time"] > log["time"][-1] - 0.5
    assert log["cog"][tail, 2].min() > 0.5 and log["tilt"][tail].max() < 10.0   # hovering at the end
    weak = replace(safe_gains(), attitude_d=np.array([9.0, 9.0, 4.0]), **_OLD_SAFE)
    fell = _fly((model, job, plan), bad, SupervisorSettings(safe_gains=weak)).metrics
    assert fell["aborted"] and fell["crashed"]


# ---- the abort hover's settling -----------------------------------------------------------------
def _cascade_zeta(gains, motor_lag: float, gravity: float = 9.80665) -> float:
    """The least damping ratio of the closed-loop poles of one horizontal axis of the hover,
    linearised about level: states (∫e, y, ẏ, θ, θ̇, α) with ÿ = g θ, θ̈ = α and the motor lag
    τ α̇ = α_cmd − α; the controller's laws in acceleration units, e = −y,
    θ_d = (K_p e + K_d ė + K_i ∫e) / g, α_cmd = K_R (θ_d − θ) − K_ω θ̇ (the hover reference has
    no jerk: no rate feed-forward)."""
    kp, kd, ki = (float(np.asarray(x)[0]) for x in (gains.position_p, gains.position_d, gains.position_i))
    kr, kw = float(np.asarray(gains.attitude_p)[0]), float(np.asarray(gains.attitude_d)[0])
    a = np.zeros((6, 6))
    a[0, 1], a[1, 2], a[2, 3], a[3, 4], a[4, 5] = -1.0, 1.0, gravity, 1.0, 1.0
    a[5] = np.array([kr * ki / gravity, -kr * kp / gravity, -kr * kd / gravity, -kr, -kw, -1.0]) / motor_lag
    poles = np.linalg.eigvals(a)
    assert np.all(poles.real < 0)
    return float(min(-p.real / abs(p) for p in poles))


@pytest.mark.parametrize("motor_lag", [0.02, 0.06])
def test_the_abort_hovers_cascade_is_damped(motor_lag):
    """The position loop sets the attitude the attitude loop must follow; with too little
    separation between their bandwidths the pair rings. At the simulator's 20 ms motor lag and
    at 3x it, every pole of the safe gains' cascade has ζ >= 0.5; the gains it replaced had a
    pair at 3.4 rad/s with ζ 0.13 (the abort hover's ±20°, 1.8 s roll)."""
    from dataclasses import replace

    from aerialswing.control.supervisor import safe_gains

    assert _cascade_zeta(safe_gains(), motor_lag) >= 0.5
    assert _cascade_zeta(replace(safe_gains(), **_OLD_SAFE), motor_lag) < 0.2


def test_an_aborted_throw_settles_to_a_level_hover():
    """``throw_jobs(20, 0)[18]`` (docs/replanning.md §4 item 7): a replanned swing at the rotor
    limits aborts at 1.03 s on the attitude error, rolling at ≈ 100°/s. The abort hover must
    then settle: from 1.5 s after the abort the tilt stays under 6° and the roll and pitch rates
    under 30°/s; over the run's last 2 s roll and pitch vary by under 4° and the CoG moves
    slower than 0.2 m/s, at the hover's height. With the gains it replaced: tilt 19.7°, rates
    57°/s, roll 19° peak to peak in the last 2 s, 0.6 m/s."""
    from aerialswing.robot import load_hydrus
    from aerialswing.sim.throw import simulate_throw
    from aerialswing.sim.throw_command import throw_jobs

    job = throw_jobs(20, 0)[18]
    run = simulate_throw(job.launch_position, job.launch_velocity, seed=job.seed, drag_coefficient=job.drag_coefficient,
                         aim_time=job.flight_time, robot_model=load_hydrus())
    m, log = run.metrics, run.log
    assert m["aborted"] and m["abort_reason"] == "attitude_error" and not m["crashed"]
    t, ta = log["time"], m["abort_time_s"]
    assert 0.9 < ta < 1.2 and t[-1] > ta + 4.0
    rpy = np.degrees(log["rpy"][:, :2])
    rate = np.linalg.norm(np.gradient(rpy, t, axis=0), axis=1)
    late, last = t >= ta + 1.5, t >= t[-1] - 2.0
    assert log["tilt"][late].max() < 6.0
    assert rate[late].max() < 30.0
    assert np.ptp(rpy[last], axis=0).max() < 4.0
    # the CoG's speed from its logged positions (100 Hz)
    cog = log["cog"]
    speed = np.linalg.norm(np.diff(cog, axis=0), axis=1) / np.diff(t)
    assert speed[last[1:]].max() < 0.2
    assert abs(cog[last, 2] - cog[np.searchsorted(t, ta), 2]).max() < 0.1


def test_the_switch_to_the_safe_gains_keeps_the_integrals_bias(robot_model):
    """The integral's contribution K_i ∫e (the bias it has learnt, m/s²) is the same before and
    after the switch; the state is rescaled to the new K_i, within its new limit."""
    from aerialswing.control import Controller, HoverReference, ServoModel
    from aerialswing.control.controller import ControllerGains
    from aerialswing.control.supervisor import safe_gains

    n = robot_model.n_joints
    servo = ServoModel(np.ones(n), np.ones(n), np.ones(n), -np.ones(n), np.ones(n))
    ref = HoverReference(robot_model, (0.0, 0.0, 1.5), 0.0, robot_model.default_q)
    c = Controller(robot_model, ref, servo, gains=ControllerGains())
    c._integral = (0.1, -0.2, 0.05)
    before = [k * i for k, i in zip(c._ki, c._integral)]
    c.use_gains(safe_gains())
    np.testing.assert_allclose([k * i for k, i in zip(c._ki, c._integral)], before, rtol=1e-12)
    c = Controller(robot_model, ref, servo, gains=ControllerGains())
    c._integral = (0.4, -0.4, 0.2)                    # 0.8 m/s² of bias on each axis (K_i 2, 2, 4)
    c.use_gains(ControllerGains(position_i=np.array([0.5, 0.5, 4.0]), integral_max=0.3))
    np.testing.assert_allclose([k * i for k, i in zip(c._ki, c._integral)], (0.3, -0.3, 0.3), rtol=1e-12)


@pytest.mark.parametrize("name, largest, refused, match", [
    ("tracking_error_max", 100.0, 1e308, r"tracking_error_max: must be in \[0, 100\] m"),
    ("saturation_time_max", 3600.0, 10**30, r"saturation_time_max: must be in \[0, 3600\] s"),
    ("persistence_s", 3600.0, 1e308, r"persistence_s: must be in \[0, 3600\] s"),
    ("attitude_error_max_deg", 180.0, 181.0, r"attitude_error_max_deg: must be in \[0, 180\] deg"),
    ("safe_height", 1000.0, 1e308, r"safe_height: must be in \[0, 1000\] m"),
])
def test_a_threshold_that_can_never_fire_is_refused(name, largest, refused, match):
    """1e308 m of tracking error or an angle of 181° was accepted: a supervisor that never aborts
    while it says it is enabled (``enabled=False`` is the way to say that)."""
    assert getattr(SupervisorSettings(**{name: largest}), name) == largest
    with pytest.raises(ValueError, match=rf"^{match}.* got "):
        SupervisorSettings(**{name: refused})
