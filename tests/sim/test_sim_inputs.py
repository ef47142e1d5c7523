"""simulate_swing's input contract (issue 14 §1, §2): bad arguments are ValueErrors naming
themselves, and a plan is flown only in the scenario it was made for (ball, start, robot)."""

import copy
import shutil

import pytest

from aerialswing.planning import plan_swing
from aerialswing.robot import load_hydrus
from aerialswing.robot.model import HYDRUS_DIR, load
from aerialswing.sim.scenario import NoFeasibleSwing, ScenarioError, simulate_swing

BALL = (1.8, 0.6, 1.6)
START = (0.0, 0.0, 1.5)


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


@pytest.fixture(scope="module")
def plan(model):
    plan = plan_swing(model, START, BALL, start_yaw=None, candidates=600, seed=0, threads=1)
    assert plan.feasible
    return plan


@pytest.mark.parametrize("kwargs, match", [
    (dict(plan="x"), r"^plan: expected an aerialswing.planning.SwingPlan, got 'x'"),
    (dict(plan={"status": "ok"}), r"^plan: expected an aerialswing.planning.SwingPlan"),
    (dict(robot_model="x"), r"^robot_model: expected an aerialswing.robot.RobotModel"),
    (dict(seed="x"), r"^seed must be an integer, got 'x'"),
    (dict(seed=-1), r"^seed must be an integer >= 0"),
    (dict(seed=1.0), r"^seed must be an integer, got 1.0"),
    (dict(ball_position=(10**400, 0.6, 1.6)), r"^ball_position.*too large for a float"),
    (dict(ball_position=("1.8", 0.6, 1.6)), r"^ball_position.*string"),
    (dict(ball_position=(1.8, None, 1.6)), r"^ball_position.*None"),
    (dict(ball_position=(1.8, 0.6, 0.01)), r"inside the floor"),
    (dict(start_position=(0, 0, 10**400)), r"^start_position.*too large"),
])
def test_bad_arguments_name_themselves(kwargs, match):
    args = dict(ball_position=BALL)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate_swing(**args)


def test_a_plan_for_another_ball_is_refused(model, plan):
    """The case of the issue: a plan for (1.8, 0.6, 1.6) flown against (-1.8, -0.6, 1.2)."""
    with pytest.raises(ValueError, match=r"^plan: made for the ball at \[1.8, 0.6, 1.6\], not at "
                                          r"\[-1.8, -0.6, 1.2\]"):
        simulate_swing((-1.8, -0.6, 1.2), plan=plan, robot_model=model)


def test_a_plan_for_another_start_is_refused(model, plan):
    with pytest.raises(ValueError, match=r"^plan: starts at \[0.0, 0.0, 1.5\], not at the start"):
        simulate_swing(BALL, plan=plan, robot_model=model, start_position=(0.0, 0.2, 1.5))


def test_a_plan_with_scaled_coefficients_is_refused(model, plan):
    """The other case of the issue: scaled coefficients flew into a crash."""
    bad = copy.deepcopy(plan)
    bad.approach.alpha = [a * 1.05 for a in bad.approach.alpha]
    with pytest.raises(ValueError, match=r"^approach: its coefficients end at"):
        simulate_swing(BALL, plan=bad, robot_model=model)


def test_a_plan_for_another_robot_is_refused(model, plan, tmp_path):
    """Another model from files: the racket removed (other joints), or a heavier link1."""
    with pytest.raises(ValueError, match=r"^plan: made for the joints \['joint1', 'joint2', "
                                          r"'joint3', 'racket_joint'\], this model has"):
        simulate_swing(BALL, plan=plan, robot_model=load_hydrus(racket=False))
    folder = tmp_path / "heavy"
    shutil.copytree(HYDRUS_DIR, folder)
    urdf = folder / "hydrus.urdf"
    text = urdf.read_text()
    assert text.count('<mass value="0.58712"/>') == 1
    urdf.write_text(text.replace('<mass value="0.58712"/>', '<mass value="0.68712"/>'))
    heavy = load(urdf, folder / "hydrus.toml")
    assert abs(heavy.mass - model.mass - 0.1) < 1e-9
    with pytest.raises(ValueError, match=r"^plan: made for a robot of 4.02\d* kg, this model "
                                          r"weighs 4.12\d* kg"):
        simulate_swing(BALL, plan=plan, robot_model=heavy)
    with pytest.raises(ValueError, match=r"^plan: made for gravity"):
        simulate_swing(BALL, plan=plan, robot_model=load_hydrus(gravity=9.81))


def test_a_plan_with_joints_outside_the_model_is_refused(model, plan):
    """A plan file's link joints (not the racket) were taken at any value (1e308 too) and flown."""
    for value in (2.0, 1e308):
        bad = copy.deepcopy(plan)
        bad.joint_angles = [value] + list(bad.joint_angles[1:])
        with pytest.raises(ValueError, match=r"^joint_angles\[0\]: .* rad is outside joint1's range"):
            simulate_swing(BALL, plan=bad, robot_model=model)


def test_an_infeasible_plan_is_no_feasible_swing(model):
    """Valid input, no plan: its own exception type (the CLI's exit 3), still a ScenarioError."""
    far = plan_swing(model, START, (40.0, 0.0, 1.6), candidates=200, threads=1)
    with pytest.raises(NoFeasibleSwing, match="out of reach") as info:
        simulate_swing((40.0, 0.0, 1.6), plan=far, robot_model=model)
    assert isinstance(info.value, ScenarioError)


def test_no_feasible_swing_names_the_ball_in_plain_numbers():
    """The message of a valid ball without a feasible swing prints the ball as numbers (issue 14
    §1: never np.float64(...)): the campaign's ball 46 at 22.2 V, whose swing needs more than
    the table's 16.8 N."""
    from aerialswing.robot import load_hydrus
    from aerialswing.sim.scenario import NoFeasibleSwing, simulate_swing

    import numpy as np

    ball = np.array([-0.8639362891115003, -1.1698917692202444, 0.8732137105659471])
    with pytest.raises(NoFeasibleSwing) as error:
        simulate_swing(ball, seed=46, robot_model=load_hydrus(battery_voltage=22.2))
    text = str(error.value)
    assert "np.float64" not in text and "(-0.8639, -1.1699, 0.8732)" in text


@pytest.mark.parametrize("kwargs, match", [
    ({"n": 2.0}, "^n"), ({"n": -1}, "^n"), ({"n": "2"}, "^n"),        # a TypeError or numpy's ValueError
    ({"n": 10**9}, "^n must be an integer >= 0 and <= 100000"),         # 24 GB of balls
    ({"seed": -1}, "^seed"), ({"seed": 1.5}, "^seed"),
    ({"start_position": [0.0, None, 1.5]}, "start_position"),           # None was read as NaN
    ({"start_position": "abc"}, "start_position"), ({"start_position": [0.0, 1.5]}, "start_position"),
])
def test_sample_envelope_names_its_bad_arguments(kwargs, match):
    from aerialswing.sim.scenario import sample_envelope

    with pytest.raises(ValueError, match=match):
        sample_envelope(**{"n": 2, "seed": 0, **kwargs})


@pytest.mark.parametrize("kwargs, name", [
    ({"control_rate_hz": 0.0}, "control_rate_hz"),       # ZeroDivisionError
    ({"control_rate_hz": float("nan")}, "control_rate_hz"),   # "arange: cannot compute length"
    ({"control_rate_hz": 1e9}, "control_rate_hz"),       # a 54 GB reference table: MemoryError
    ({"control_rate_hz": "500"}, "control_rate_hz"),     # TypeError
    ({"settle_time": -5.0}, "settle_time"),              # IndexError
    ({"duration": 1e9}, "duration"), ({"duration": float("nan")}, "duration"),
    ({"seed": 1.5}, "seed"), ({"log_every": 0}, "log_every"),   # TypeError, ZeroDivisionError
    ({"log_every": -1}, "log_every"), ({"frame_rate": float("nan")}, "frame_rate"),
    ({"slow_motion_window": (5.0, 1.0)}, "slow_motion_window"), ({"slow_motion_rate": 0.0}, "slow_motion_rate"),
    ({"stop_on_crash": "no"}, "stop_on_crash"),          # a non-empty string was True
    ({"gains": None}, "gains"), ({"perturbation": None}, "perturbation"),   # AttributeErrors mid-run
])
def test_run_config_names_its_bad_fields(kwargs, name):
    from aerialswing.sim import RunConfig

    with pytest.raises(ValueError, match=f"^{name}"):
        RunConfig(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    ({"motor_time_constant": 1e308}, r"motor_time_constant: must be in \[0, 1\] s"),
    ({"link_servo_time_constant": 10**30}, r"link_servo_time_constant: must be in \[0, 1\] s"),
    ({"racket_servo_time_constant": 5.0}, r"racket_servo_time_constant: must be in \[0, 1\] s"),
    ({"servo_target_margin": 1e308}, r"servo_target_margin: must be in \[0, 6\.28319\] rad"),
    ({"start_cog_position": (0.0, 0.0, 1e308)}, r"start_cog_position\[2\]: must be in \[-1000, 1000\] m"),
    ({"ball_position": (1e20, 0.5, 1.4)}, r"ball_position\[0\]: must be in \[-1000, 1000\] m"),
    ({"start_yaw": 1e308}, r"start_yaw: \|yaw\| must be at most 1e\+06 rad"),
])
def test_sim_config_refuses_absurd_values_by_name(kwargs, match):
    """Each was 'finite' and reached MuJoCo (a servo of 1e308 s, a start 1e308 m up, a yaw whose
    sine is noise)."""
    from aerialswing.sim import SimConfig

    with pytest.raises(ValueError, match=rf"^{match}.*got "):
        SimConfig(**kwargs)
    assert SimConfig(motor_time_constant=1.0, servo_target_margin=6.2, start_cog_position=(999.0, 0, 1)).timestep


@pytest.mark.parametrize("kwargs, match", [
    ({"candidates": 10**30}, r"^candidates must be an integer >= 1 and <= 10000000"),
    ({"candidates": 0}, r"^candidates must be an integer >= 1"),
    ({"tracker": "mocap"}, r"^tracker: must be a TrackerConfig or None, got 'mocap'"),
    ({"ball_filter": {"ball_mass": 0.057}}, r"^ball_filter: must be a BallFilterConfig or None"),
    ({"replan": None}, r"^replan: must be a ReplanSettings, got None"),
    ({"planner": 5}, r"^planner: must be a PlannerSettings or None, got 5"),
])
def test_throw_settings_name_a_wrong_part(kwargs, match):
    """ThrowSettings checked nothing: a dict filter failed in the estimator as AttributeError,
    10**30 candidates in the planner's settings, replan=None as an AttributeError mid-run."""
    from aerialswing.sim import ThrowSettings

    with pytest.raises(ValueError, match=match):
        ThrowSettings(**kwargs)


def test_a_frame_rate_beyond_the_physics_is_refused():
    from aerialswing.sim import RunConfig

    assert RunConfig(frame_rate=10_000.0).frame_rate == 10_000.0
    with pytest.raises(ValueError, match=r"^frame_rate: must be at most 10000, got 1e\+308$"):
        RunConfig(frame_rate=1e308)


@pytest.mark.parametrize("edit, match", [
    (("thrust_min = 1.0 ", "thrust_maxx = 25.0\nthrust_min = 1.0 "), r"\[rotor\]: unknown key 'thrust_maxx'"),
    (("gravity = 9.80665", "gravity = 1e20"), r"\[model\] gravity: must be in \[0\.1, 100\] m/s\^2"),
    (("drag_ratio = 0.0172", 'drag_ratio = "x"'), r"\[rotor\] drag_ratio: expected a number, got 'x'"),
])
def test_the_simulator_reads_a_description_as_the_robot_loader_checks_it(tmp_path, edit, match):
    """RobotDescription.load read the TOML raw: a misspelt key, gravity 1e20 or a string drag
    ratio went into the MuJoCo model (the string as a TypeError at build) unchecked."""
    from aerialswing.sim import RobotDescription

    shutil.copy(HYDRUS_DIR / "hydrus.urdf", tmp_path / "hydrus.urdf")
    text = (HYDRUS_DIR / "hydrus.toml").read_text()
    assert edit[0] in text
    (tmp_path / "hydrus.toml").write_text(text.replace(*edit, 1))
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*{match}"):
        RobotDescription.load(tmp_path / "hydrus.urdf", tmp_path / "hydrus.toml")
    assert RobotDescription.load().gravity == 9.80665
