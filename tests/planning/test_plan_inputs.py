"""plan_swing's input contract (issue 14 §1): a ValueError naming the argument and its value for
anything that is not a valid number, vector or model, and a plain message for balls far away."""

import math

import numpy as np
import pytest

from aerialswing.planning import PlannerLimits, PlannerSettings, SamplingSettings, plan_swing
from aerialswing.planning.reach import OUT_OF_REACH
from aerialswing.robot import load_hydrus

START = (0.0, 0.0, 1.5)
BALL = (1.8, 0.6, 1.6)
BIG = 10**400


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


@pytest.mark.parametrize("kwargs, match", [
    (dict(ball_position=(BIG, 0, 1)), r"^ball_position.*too large for a float.*401 digits"),
    (dict(start_position=(0, 0, BIG)), r"^start_position.*too large"),
    (dict(start_yaw=BIG), r"^start_yaw.*too large for a float"),
    (dict(normal_tolerance=BIG), r"^normal_tolerance.*too large"),
    (dict(ball_clearance=BIG), r"^ball_clearance.*too large"),
    (dict(ball_radius=-BIG), r"^ball_radius.*too large"),
    (dict(hit_speed_target=BIG), r"^hit_speed_target.*too large"),
    (dict(threads=2**31), r"threads must be None or an integer in \[1, \d+\], got 2147483648"),
    (dict(start_yaw="x"), r"^start_yaw.*string 'x'"),
    (dict(start_yaw="1.0"), r"^start_yaw.*string '1.0'"),
    (dict(start_yaw=True), r"^start_yaw.*boolean"),
    (dict(start_yaw=1j), r"^start_yaw.*complex"),
    (dict(joint_angles="abc"), r"^joint_angles.*string 'abc'"),
    (dict(joint_angles=[1.57, 1.57, None, 0.0]), r"^joint_angles.*None"),
    (dict(ball_position=["1.8", "0.6", "1.6"]), r"^ball_position.*string"),
    (dict(ball_position=np.array([1.8, 0.6, 1.6 + 0j])), r"^ball_position.*complex"),
    (dict(ball_position=[1.8, None, 1.6]), r"^ball_position.*None"),
    (dict(start_velocity=np.array(["2020-01-01"] * 3, dtype="datetime64[D]")),
     r"^start_velocity.*datetime64"),
    (dict(hit_direction=[1, True, 0]), r"^hit_direction.*True"),
    (dict(ball_radius=np.float64(-30.0)), r"^ball_radius: must be finite and >= 0, got -30.0$"),
    (dict(seed=-1), r"^seed: seed must be an integer >= 0, got -1"),
    (dict(candidates=np.int64(0)), r"^candidates: .*got 0$"),
    # more than the memory holds: 10**12 asked numpy for 147 TB (a MemoryError, or the OOM killer)
    (dict(candidates=10**12), r"^candidates: .*<= 10000000, got 1000000000000$"),
])
def test_bad_arguments_name_themselves(model, kwargs, match):
    args = dict(model=model, start_position=START, ball_position=BALL, candidates=200, threads=1)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        plan_swing(**args)


@pytest.mark.parametrize("bad", [None, "hydrus", object()])
def test_model_must_be_a_robot_model(bad):
    with pytest.raises(ValueError, match=r"^model: expected an aerialswing.robot.RobotModel"):
        plan_swing(bad, START, BALL)


@pytest.mark.parametrize("kwargs, match", [
    (dict(floor_height="0"), r"^limits.floor_height.*string"),
    (dict(thrust_margin=BIG), r"^limits.thrust_margin.*too large"),
    (dict(acceleration_z=("-3", 5)), r"^limits.acceleration_z"),
    (dict(body_rate_max=True), r"^limits.body_rate_max.*boolean"),
])
def test_planner_limits_refuse_strings_and_huge_numbers(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PlannerLimits(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    (dict(threads=2**31), r"threads must be None or an integer in \[1"),
    (dict(velocity_cone="0.5"), r"^velocity_cone.*string"),
    (dict(duration=(0.8, BIG)), r"^duration"),
    (dict(seed=-3), r"^seed"),
])
def test_sampling_settings_refuse_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SamplingSettings(**kwargs)


def test_numpy_numbers_are_accepted_and_give_the_same_plan(model):
    """The strict conversion must not refuse what is a number: numpy scalars and int arrays."""
    a = plan_swing(model, START, BALL, start_yaw=0.3, candidates=300, seed=1, threads=1)
    b = plan_swing(model, np.array([0, 0, 1.5]), [np.float64(1.8), np.float64(0.6), 1.6],
                   start_yaw=np.float64(0.3), candidates=np.int64(300), seed=np.int32(1),
                   threads=np.int8(1))
    assert a.status == b.status and a.selected == b.selected and a.cost == b.cost


def test_joint_angles_are_copied(model):
    q = np.array(model.params["model"]["default_q"], dtype=float)
    plan = plan_swing(model, START, BALL, joint_angles=q, candidates=300, threads=1)
    q[:] = 0.0
    assert plan.joint_angles == model.params["model"]["default_q"]


@pytest.mark.parametrize("ball", [(1e300, 0.6, 1.6), (-1e308, 0.6, 1.6), (40.0, 0.0, 1.6),
                                  (0.5, 0.0, 1e200)])
def test_ball_beyond_reach_is_out_of_reach(model, ball):
    """A ball no approach can reach: the plan says so (not "direction: must be a nonzero vector",
    not the name of whichever limit rejected the hopeless candidates), and it round-trips."""
    from aerialswing.planning import SwingPlan

    plan = plan_swing(model, START, ball, start_yaw=None, candidates=200, threads=1)
    assert plan.status == OUT_OF_REACH and not plan.feasible
    assert plan.message.startswith("out of reach: the ball is")
    assert plan.rejections == {OUT_OF_REACH: 200}
    assert SwingPlan.from_json(plan.to_json()).status == OUT_OF_REACH


def test_reach_bound_is_necessary_not_tighter(model):
    """First principles: the CoG of any approach moves at most v_max·T_max per axis (both
    certified) and the racket is within the robot's radius of the CoG. A feasible plan respects
    that bound with room; a ball just inside the bound is not called out of reach (the planner's
    own limits reject it), one just outside is."""
    limits, sampling = PlannerLimits(), SamplingSettings()
    plan = plan_swing(model, START, (2.9, 0.4, 1.6), start_yaw=None, candidates=2000, threads=1)
    assert plan.feasible
    end = np.asarray(plan.approach.evaluate_scalar(plan.hit_time)[0])
    travel = np.asarray(limits.velocity_max) * sampling.duration[1]
    assert np.all(np.abs(end - START) <= travel)
    from aerialswing.planning.hit_geometry import RobotGeometry

    q = np.asarray(plan.joint_angles)
    joint = model.params["joints"]["racket_joint"]
    radius = RobotGeometry(model, q, plan.racket_joint).reach(
        (joint["position_min"], joint["position_max"]), limits.body_depth)[2]
    assert math.dist(plan.sweet_spot_at_hit[0], end) <= radius
    edge = travel[0] + radius
    inside = plan_swing(model, START, (edge - 0.01, 0.0, 1.5), candidates=200, threads=1)
    outside = plan_swing(model, START, (edge + 0.01, 0.0, 1.5), candidates=200, threads=1)
    assert inside.status != OUT_OF_REACH and not inside.feasible
    assert outside.status == OUT_OF_REACH


def test_the_candidate_bound_is_the_clis(capsys):
    """One bound, defined once (``aerialswing.sizes``): the planner refuses one candidate more
    than it, and so does the CLI at parse time (exit 2, before any planning), naming the bound."""
    from cli_helpers import cli

    from aerialswing.planning.problem import MAX_CANDIDATES

    with pytest.raises(ValueError, match=rf"^candidates: .*<= {MAX_CANDIDATES}, got {MAX_CANDIDATES + 1}$"):
        SamplingSettings(candidates=MAX_CANDIDATES + 1)
    assert cli(["plan", "--candidates", str(MAX_CANDIDATES + 1)]) == 2
    assert f"in [1, {MAX_CANDIDATES}], got {MAX_CANDIDATES + 1}" in capsys.readouterr().err


def test_no_library_module_imports_the_cli():
    """The layers below the command line own their bounds (``aerialswing.sizes``): sim's
    sweeps took MAX_SWEEP from ``cli_support``, the planner kept its own copy of the CLI's
    MAX_CANDIDATES. Only the CLI itself and the commands (``command.py``, ``*_command.py``)
    may import ``aerialswing.cli`` or ``aerialswing.cli_support``."""
    import ast
    from pathlib import Path

    import aerialswing

    root = Path(aerialswing.__file__).parent
    offenders = []
    for path in root.rglob("*.py"):
        if path.name in ("cli.py", "cli_support.py", "__main__.py", "command.py") or path.name.endswith("_command.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            offenders += [f"{path.relative_to(root)}: {n}" for n in names
                          if n in ("aerialswing.cli", "aerialswing.cli_support") or n.endswith("cli_support")]
    assert offenders == []


def test_a_huge_verify_best_is_every_candidate(model):
    """verify_best = 10**40 (a valid integer >= 1) overflowed the selection kernel's size_t:
    TypeError from _core.select_order. Keeping the best 10**40 of n is keeping all n."""
    def plan(verify_best):
        sampling = SamplingSettings(candidates=300, seed=3, threads=1, verify_best=verify_best)
        return plan_swing(model, START, BALL, start_yaw=None, sampling=sampling)

    huge, every = plan(10**40), plan(300)
    assert (huge.status, huge.selected, huge.cost) == (every.status, every.selected, every.cost)


def test_a_long_halfspace_normal_keeps_its_direction():
    """A normal too long to square (1e200, 0, 0) became the zero vector and offset 0 with an
    overflow warning only (np.linalg.norm was inf); the core later refused "halfspaces[1]:
    zero normal", naming no obstacle. Its unit vector is (1, 0, 0), its offset 1/1e200."""
    import warnings

    from aerialswing.planning import Obstacles

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (normal, offset), = Obstacles(halfspaces=[((1e200, 0.0, 0.0), 1.0)]).halfspaces
    assert normal.tolist() == [1.0, 0.0, 0.0] and offset == 1e-200
    (normal, offset), = Obstacles(halfspaces=[((0.0, 3.0, 4.0), 2.0)]).halfspaces
    assert normal.tolist() == [0.0, 0.6, 0.8] and offset == 0.4


def test_a_yaw_too_large_to_hold_an_angle_is_refused(model, tmp_path, capsys):
    """--yaw 1e300 was 'finite', and planned to a 'racket_angle' failure (exit 3): sin and cos of
    1e300 are rounding noise. A double keeps 1e-10 rad of resolution up to MAX_YAW = 1e6 rad."""
    from aerialswing.cli import main
    from aerialswing.planning import PlannerState
    from aerialswing.planning.problem import MAX_YAW

    assert math.ulp(MAX_YAW) < 1e-9                          # the angle is still an angle there
    with pytest.raises(ValueError, match=r"^start_yaw: \|yaw\| must be at most 1e\+06 rad"):
        plan_swing(model, (0, 0, 1.5), (1.8, 0.6, 1.6), start_yaw=1e300, candidates=50)
    with pytest.raises(ValueError, match=r"^state\.yaw: \|yaw\| must be at most"):
        PlannerState((0.0, 0.0, 1.5), yaw=-2e6)
    assert PlannerState((0.0, 0.0, 1.5), yaw=MAX_YAW).yaw == MAX_YAW
    with pytest.raises(SystemExit) as exit_info:
        main(["plan", "--ball", "1.8", "0.6", "1.6", "--yaw", "1e300", "--out", str(tmp_path / "p")])
    assert exit_info.value.code == 2
    assert "argument --yaw: |yaw| must be at most 1e+06 rad, got 1e300" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()


# field, the largest plausible value (accepted), the first refused one, the range's text in the message
_P, _S, _L = PlannerSettings, SamplingSettings, PlannerLimits
RANGE_CASES = [
    (_P, "ball_mass", 1.0, 1.0 + 1e-9, r"ball_mass: must be in \[0, 1\] kg"),
    (_P, "ball_radius", 0.5, 0.5001, r"ball_radius: must be in \[0, 0\.5\] m"),
    (_P, "ball_clearance", 1.0, 1.0001, r"ball_clearance: must be in \[0, 1\] m"),
    (_P, "normal_tolerance", math.pi, 3.1416, r"normal_tolerance: must be in \[0, 3\.14159\] rad"),
    (_P, "hit_speed_target", 100.0, 100.5, r"hit_speed_target: must be in \[0, 100\] m/s"),
    (_P, "hit_speed_band", 100.0, 1e308, r"hit_speed_band: must be in \[0, 100\] m/s"),
    (_P, "max_yaw_excursion", 2 * math.pi, 6.3, r"max_yaw_excursion: must be in \[0, 6\.28319\] rad"),
    (_P, "ball_sigma_fraction", 10.0, 10.5, r"ball_sigma_fraction: must be in \[0, 10\] \("),
    (_P, "hit_time_step", 1.0, 1.5, r"hit_time_step: must be in \[0\.001, 1\] s"),
    (_P, "max_time_to_hit", 60.0, 60.5, r"max_time_to_hit: must be in \[0, 60\] s"),
    (_P, "swing_torque_fraction", 1e-3, 1e-308, r"swing_torque_fraction: must be in \[0\.001, 1\] \("),
    (_S, "hit_speed", (0.2, 50.0), (0.2, 1e308), r"hit_speed\[1\]: must be in \[0, 50\] m/s"),
    (_S, "average_speed", (0.6, 50.0), (0.6, 51.0), r"average_speed\[1\]: must be in \[0, 50\] m/s"),
    (_S, "hit_acceleration_max", 100.0, 101.0, r"hit_acceleration_max: must be in \[0, 100\] m/s\^2"),
    (_S, "path_stretch", 1.0, 0.99, r"path_stretch: must be in \[1, 10\] \("),
    (_S, "duration", (0.6, 60.0), (1e307, 1e308), r"duration\[0\]: must be in \[0, 60\] s"),
    (_S, "check_dt", 1e-4, 1e-308, r"check_dt: must be in \[0\.0001, 0\.1\] s"),
    (_S, "check_dt", 0.1, 1e308, r"check_dt: must be in \[0\.0001, 0\.1\] s"),
    (_L, "body_rate_max", 100.0, 10**30, r"limits\.body_rate_max: must be in \[0, 100\] rad/s"),
    (_L, "velocity_max", (50.0, 4.5, 2.0), (4.5, 4.5, 1e308), r"limits\.velocity_max\[2\]: must be in \[0, 50\]"),
    (_L, "acceleration_z", (-100.0, 100.0), (-1e308, 5.0), r"limits\.acceleration_z\[0\]: must be in \[-100, 100\]"),
    (_L, "thrust", (0.0, 1000.0), (3.0, 1e20), r"limits\.thrust\[1\]: must be in \[0, 1000\] m/s\^2"),
    (_L, "floor_height", -1000.0, 1e308, r"limits\.floor_height: must be in \[-1000, 1000\] m"),
    (_L, "body_depth", 10.0, 10.5, r"limits\.body_depth: must be in \[0, 10\] m"),
    (_L, "whole_body_thrust_margin", 1000.0, 1e308, r"limits\.whole_body_thrust_margin: must be in \[0, 1000\] N"),
    (_P, "recovery_position", (999.0, 0.0, 1.0), (0.0, 0.0, 1e308),
     r"recovery_position\[2\]: must be in \[-1000, 1000\] m"),      # planned whole_body_recovery_not_finite
]


@pytest.mark.parametrize("cls, field, largest, refused, match", RANGE_CASES,
                         ids=[f"{c.__name__}.{f}" for c, f, *_ in RANGE_CASES])
def test_an_absurd_setting_is_refused_where_it_is_given(cls, field, largest, refused, match):
    """Each was accepted and failed deep in a plan under an internal name (ball_mass 1e308:
    "brake_per_speed: must be finite", check_dt 1e-308: "dt: ... too small", floor_height 1e308:
    "arena: need lower + 2·margin < upper"), or planned "not_finite" (duration 1e307, hit speed
    1e308, swing_torque_fraction 1e-308) or against a limit no robot has. The documented bound
    itself is accepted."""
    assert getattr(cls(**{field: largest}), field) == (pytest.approx(largest) if isinstance(largest, tuple)
                                                       else largest)
    with pytest.raises(ValueError, match=rf"^{match}.* got "):
        cls(**{field: refused})


def test_the_ball_mass_that_broke_the_yaw_brake_names_itself(model):
    with pytest.raises(ValueError, match=r"^ball_mass: must be in \[0, 1\] kg \(.*\), got 1e\+308$"):
        plan_swing(model, START, BALL, ball_mass=1e308, candidates=200, threads=1)
    with pytest.raises(ValueError, match=r"^max_hit_slots: must be at most 100000 .*got an integer of 41 digits"):
        PlannerSettings(max_hit_slots=10**40)
    assert "Plausible ranges" in PlannerSettings.__doc__ and "``ball_mass``: [0, 1] kg" in PlannerSettings.__doc__


@pytest.mark.parametrize("kwargs, match", [
    (dict(start_position=(0.0, 0.0, 1e308)), r"^start_position\[2\]: must be in \[-1000, 1000\] m"),
    (dict(start_velocity=(1e308, 0.0, 0.0)), r"^start_velocity\[0\]: must be in \[-50, 50\] m/s"),  # not_finite
    (dict(start_acceleration=(0.0, -1e20, 0.0)), r"^start_acceleration\[1\]: must be in \[-100, 100\]"),
    (dict(start_yaw=0.0, start_yaw_rate=1e308), r"^start_yaw_rate: must be in \[-10000, 10000\] rad/s"),
])
def test_an_absurd_start_names_the_argument(model, kwargs, match):
    """plan_swing's own argument names, not the PlannerState's they feed (a start velocity of
    1e308 m/s planned every candidate "not_finite"). A ball however far stays a valid
    "out_of_reach" (test_ball_beyond_reach_is_out_of_reach)."""
    args = dict(model=model, start_position=START, ball_position=BALL, candidates=200, threads=1)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        plan_swing(**args)


def test_an_absurd_state_or_arena_margin_is_refused():
    from aerialswing.planning import Arena, PlannerState

    with pytest.raises(ValueError, match=r"^state\.racket_rate: must be in \[-10000, 10000\] rad/s"):
        PlannerState((0.0, 0.0, 1.5), racket_rate=1e308)
    with pytest.raises(ValueError, match=r"^arena\.margin: must be in \[0, 10\] m .*got 1e\+300$"):
        Arena((-1e308, -1e308, 0.0), (1e308, 1e308, 1e308), margin=1e300)
    assert Arena((-1e308, -1e308, 0.0), (1e308, 1e308, 1e308)).upper[0] == 1e308   # walls anywhere finite


def test_an_arena_with_walls_at_the_double_range_plans_without_overflow(model):
    """Walls at ±1e308 (anywhere finite is a valid arena) overflowed the recovery's wall room
    (0.25 (hi - lo) = inf, a RuntimeWarning on the CLI's stderr); 0.25 hi - 0.25 lo is the same
    number bit for bit for any other arena (scaling by 0.25 is exact)."""
    import warnings

    from aerialswing.planning import Arena

    huge = Arena((-1e308, -1e308, 0.0), (1e308, 1e308, 1e308))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan = plan_swing(model, START, BALL, arena=huge, candidates=300, threads=1)
    assert plan.feasible


def test_a_tiny_hit_direction_is_a_direction_not_zero(model):
    """(1e-308, 0, 0) is not the zero vector: it squares to 0 (underflow), but its direction is
    +x, so it plans as (1, 0, 0) does; (0, 0, 0) is refused."""
    kw = dict(candidates=500, seed=3, threads=1)
    tiny = plan_swing(model, START, BALL, hit_direction=(1e-308, 0.0, 0.0), **kw)
    unit = plan_swing(model, START, BALL, hit_direction=(1.0, 0.0, 0.0), **kw)
    assert np.array_equal(tiny.hit_direction, [1.0, 0.0, 0.0])
    assert np.array_equal(unit.hit_direction, [1.0, 0.0, 0.0])
    assert tiny.status == unit.status and tiny.hit_time == unit.hit_time
    with pytest.raises(ValueError, match="^hit_direction: zero vector"):
        plan_swing(model, START, BALL, hit_direction=(0.0, 0.0, 0.0), **kw)
