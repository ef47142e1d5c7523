"""The real robot's limits (issue 14 §4): thrust from the battery, the real stack's flyability
measures, the rotor guard's collision cylinder and gravity.

The battery table, the 0.1 m guard, 9.80665 m/s² and the ≈ 0.16 rad flyability edge are the
public description's numbers (shared/reference/hydrus_parameters.md), not the code's. The
flyability measures are checked against their geometric meaning: support functions of the
feasible-torque zonotope, by enumerating its vertices and by sampling directions.
"""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from aerialswing import robot
from aerialswing.robot import feasible_control

# MotorInfo.yaml of default_mode_201907, via hydrus_parameters.md: (V, N)
MOTOR_TABLE = ((25.2, 20.0), (24.2, 19.0), (23.2, 18.0), (22.2, 16.8))


@pytest.mark.parametrize("volts, thrust", MOTOR_TABLE)
def test_thrust_max_follows_the_motor_table(volts, thrust):
    m = robot.load_hydrus(battery_voltage=volts)
    assert m.battery_voltage == volts
    assert np.allclose(m.thrust_max, thrust, rtol=0, atol=1e-12)
    assert m.params["rotor"]["thrust_max"] == pytest.approx(thrust, abs=1e-12)


def test_thrust_max_is_linear_between_table_rows_and_full_by_default():
    assert np.allclose(robot.load_hydrus().thrust_max, 20.0)
    assert robot.load_hydrus().battery_voltage == 25.2
    assert np.allclose(robot.load_hydrus(battery_voltage=22.7).thrust_max, (16.8 + 18.0) / 2)
    assert np.allclose(robot.load_hydrus(battery_voltage=24.95).thrust_max, 19.0 + 0.75 * 1.0)


@pytest.mark.parametrize("bad", [22.1, 25.3, 0.0, -24.0, math.nan, math.inf, "24", True, None, 10**400],
                         ids=lambda v: "bigint" if isinstance(v, int) and v > 10**300 else repr(v))
def test_battery_voltage_outside_the_table_is_refused(bad):
    with pytest.raises(ValueError, match="battery_voltage"):
        robot.load_hydrus(battery_voltage=bad)


def test_battery_voltage_and_thrust_max_are_not_both_given():
    with pytest.raises(ValueError, match="battery_voltage.*thrust_max"):
        robot.load_hydrus(battery_voltage=23.0, thrust_max=18.0)
    m = robot.load_hydrus(thrust_max=18.0)          # an explicit thrust_max replaces the table
    assert np.allclose(m.thrust_max, 18.0) and m.battery_voltage is None


def test_a_parameter_file_whose_thrust_max_disagrees_with_its_battery_is_refused(tmp_path):
    from aerialswing.robot import params as P

    raw = P.read_params(robot.model.HYDRUS_DIR / "hydrus.toml")
    raw["rotor"]["thrust_max"] = 20.0
    raw["battery"]["voltage"] = 23.2
    urdf = robot.model.HYDRUS_DIR / "hydrus.urdf"
    joints = robot.load_hydrus().joint_names
    with pytest.raises(ValueError, match=r"thrust_max.*disagrees.*23.2 V"):
        P.validate(raw, joints, P.urdf_joint_limits(urdf))
    raw["battery"]["table_voltage"] = [25.2, 22.2, 23.2, 24.2]
    with pytest.raises(ValueError, match="strictly increasing"):
        P.validate(raw, joints, P.urdf_joint_limits(urdf))


def test_the_simulator_and_the_planner_get_the_battery_s_thrust():
    from aerialswing.planning import plan_swing
    from aerialswing.sim.build import build

    low = robot.load_hydrus(battery_voltage=22.2)
    sim = build(low)
    assert np.allclose(sim.model.actuator_ctrlrange[sim.rotor_actuators, 1], 16.8)
    plan = plan_swing(low, (0.0, 0.0, 1.5), (1.8, 0.6, 1.6), seed=0, candidates=1500)
    assert plan.status == "ok", plan.message
    assert plan.thrust_max == [16.8] * 4
    assert np.max(plan.feedforward_rotor_thrusts) <= 16.8


def test_a_plan_certified_on_a_full_battery_is_not_flown_on_an_empty_one():
    from aerialswing.planning import plan_swing
    from aerialswing.sim.scenario import simulate_swing

    plan = plan_swing(robot.load_hydrus(), (0.0, 0.0, 1.5), (1.8, 0.6, 1.6), seed=0, candidates=1500)
    assert plan.status == "ok"
    with pytest.raises(ValueError, match=r"certified for rotor thrusts up to.*20.*16.8.*battery 22.2 V"):
        simulate_swing((1.8, 0.6, 1.6), robot_model=robot.load_hydrus(battery_voltage=22.2), plan=plan)


# ---- flyability: the real stack's measures ----------------------------------------------------
def _support_by_vertices(V: np.ndarray, f_max: np.ndarray, n: np.ndarray) -> float:
    """max over thrusts f in the box [0, f_max]^N of n . (V f): at a vertex of the box."""
    return max(float(n @ (V @ (f_max * np.array(c)))) for c in itertools.product((0.0, 1.0), repeat=V.shape[1]))


def _measures_by_vertices(V: np.ndarray, f_max: np.ndarray) -> tuple[float, float]:
    N = V.shape[1]
    t = []
    for i, j in itertools.permutations(range(N), 2):
        c = np.cross(V[:, i], V[:, j])
        t.append(0.0 if np.linalg.norm(c) < 1e-5 else _support_by_vertices(V, f_max, c / np.linalg.norm(c)))
    W = V[:2]
    rp = []
    for i in range(N):
        w = W[:, i] / np.linalg.norm(W[:, i])
        rp.append(_support_by_vertices(W, f_max, np.array([w[1], -w[0]])))
    return min(rp), min(t)


SHAPES = [(math.pi / 2,) * 3 + (0.0,), (0.3, 0.3, 0.3, 0.0), (1.2, -0.4, 0.9, 1.0), (0.1, 0.1, 0.1, -2.0),
          (math.pi / 2, -math.pi / 2, math.pi / 2, 0.0)]


@pytest.mark.parametrize("q", SHAPES)
def test_flyability_measures_are_support_functions_of_the_torque_zonotope(q):
    m = robot.load_hydrus()
    V = np.asarray(m.allocation(np.array(q)))[1:4]
    fc = m.feasible_control(np.array(q))
    rp, t = _measures_by_vertices(V, m.thrust_max)
    assert float(fc.rp_min) == pytest.approx(rp, abs=1e-9)
    assert float(fc.t_min) == pytest.approx(t, abs=1e-9)


def test_fc_t_min_is_the_distance_from_zero_torque_to_the_zonotope_boundary():
    # for a zonotope around the origin, that distance is the least support function over unit
    # directions; dense directions bound it from above and close in on it
    m = robot.load_hydrus()
    q = np.array(SHAPES[0])
    V = np.asarray(m.allocation(q))[1:4]
    def support(d):
        return np.maximum(0.0, (d @ V) * m.thrust_max).sum(axis=1)

    k = np.arange(40000) + 0.5
    phi, z = math.pi * (1 + 5**0.5) * k, 1 - 2 * k / k.size
    d = np.column_stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z])
    best = d[np.argmin(support(d))]
    # the zonotope is flat (yaw torques are ~1/20 of roll/pitch): refine around the best direction
    local = best + 0.05 * np.random.default_rng(0).uniform(-1.0, 1.0, (40000, 3))
    d = np.vstack([d, local / np.linalg.norm(local, axis=1, keepdims=True)])
    h = support(d)
    t_min = float(m.feasible_control(q).t_min)
    assert t_min <= h.min() + 1e-12
    assert h.min() - t_min < 0.005 * t_min


def test_measures_scale_with_thrust_max_and_batches_match_single_shapes():
    full, low = robot.load_hydrus(), robot.load_hydrus(battery_voltage=22.2)
    qs = np.array(SHAPES)
    a, b = full.feasible_control(qs), low.feasible_control(qs)
    assert np.allclose(b.rp_min, a.rp_min * 16.8 / 20.0) and np.allclose(b.t_min, a.t_min * 16.8 / 20.0)
    for k, q in enumerate(qs):
        one = full.feasible_control(q)
        assert float(one.rp_min) == a.rp_min[k] and float(one.t_min) == a.t_min[k]
    V = np.asarray(full.allocation(qs[0]))[1:4]
    assert float(feasible_control(V, 20.0).rp_min) == pytest.approx(float(a.rp_min[0]))


def test_collinear_rotors_have_no_torque_margin():
    m = robot.load_hydrus()
    fc = m.feasible_control(np.array([0.0, 0.0, 0.0, 0.0]))
    assert float(fc.rp_min) < 1e-9 and not m.flyable(np.zeros(4))


def test_the_flyability_edge_of_equal_bends_is_where_the_real_stack_puts_it():
    # hydrus_parameters.md: without the racket, equal bends of all joints below ≈ 0.16 rad are refused
    m = robot.load_hydrus(racket=False)
    bends = np.linspace(0.10, 0.25, 151)
    ok = m.flyable(np.repeat(bends[:, None], 3, axis=1))
    edge = bends[np.argmax(ok)]
    assert not ok[0] and ok[-1] and np.all(ok[np.argmax(ok):])
    assert 0.15 <= edge <= 0.17
    assert m.flyable(np.full(3, math.pi / 2))


def test_the_planner_refuses_a_shape_the_real_stack_refuses():
    from aerialswing.planning import plan_swing

    m = robot.load_hydrus()
    q = np.array([0.2, 0.2, 0.2, 0.0])
    assert m.allocation_condition(q) > m.singular_tolerance      # invertible: the old test passed it
    plan = plan_swing(m, (0.0, 0.0, 1.5), (1.8, 0.6, 1.6), seed=0, candidates=500, joint_angles=q)
    assert plan.status == "unflyable_shape"
    assert "fc_rp_min" in plan.message


# ---- geometry and gravity --------------------------------------------------------------------
def test_the_rotor_guard_collision_cylinder_is_the_real_robot_s():
    from aerialswing.sim.build import build

    root = ET.parse(robot.model.HYDRUS_DIR / "hydrus.urdf").getroot()
    for i in range(1, 5):
        link = next(l for l in root.iter("link") if l.get("name") == f"rotor{i}")
        cyl = link.find("collision/geometry/cylinder")
        assert float(cyl.get("length")) == 0.1 and float(cyl.get("radius")) == 0.2025
    sim = build(robot.load_hydrus())
    cylinders = [g for g in range(sim.model.ngeom) if sim.model.geom_type[g] == 5 and
                 math.isclose(sim.model.geom_size[g, 0], 0.2025)]
    assert len(cylinders) >= 4
    assert all(math.isclose(sim.model.geom_size[g, 1], 0.05) for g in cylinders)


@pytest.mark.parametrize("g", [None, 9.0])
def test_gravity_is_the_description_s_everywhere(g):
    from aerialswing.control import Controller, ServoModel
    from aerialswing.sim.build import build

    m = robot.load_hydrus() if g is None else robot.load_hydrus(gravity=g)
    expected = 9.80665 if g is None else g
    assert m.gravity == expected
    assert np.allclose(build(m).model.opt.gravity, [0.0, 0.0, -expected])
    servo = ServoModel(stiffness=1.0, damping=0.1, velocity_max=np.ones(4), angle_min=-np.ones(4),
                       angle_max=np.ones(4))
    assert Controller(m, None, servo).gravity == expected
    w = np.asarray(m.hover_thrusts(m.default_q)).sum()
    assert w == pytest.approx(m.mass * expected, rel=1e-9)


def test_the_measures_of_eight_rotors_agree_with_the_pairwise_loops():
    """Any rotor count (a URDF may have eight): the vectorised measures against the definitions'
    loops over rotor pairs, written out."""
    rng = np.random.default_rng(3)
    for _ in range(40):
        V = rng.normal(size=(3, 8)) * np.array([[1.0], [1.0], [0.05]])
        f = rng.uniform(10.0, 20.0, 8)
        fc = feasible_control(V, f)
        W = V.T
        t_min = math.inf
        for i, j in itertools.permutations(range(8), 2):
            c = np.cross(W[i], W[j])
            norm = np.linalg.norm(c)
            if norm < 1e-5:
                t_min = min(t_min, 0.0)
                continue
            u = c / norm
            t_min = min(t_min, sum(max(0.0, f[k] * float(u @ W[k]))
                                   for k in range(8) if k not in (i, j)))
        rp = math.inf
        for i in range(8):
            wi = W[i, :2] / np.linalg.norm(W[i, :2])
            rp = min(rp, sum(max(0.0, f[j] * (W[j, 0] * wi[1] - W[j, 1] * wi[0]))
                             for j in range(8) if j != i))
        assert float(fc.t_min) == pytest.approx(t_min, rel=1e-12)
        assert float(fc.rp_min) == pytest.approx(rp, rel=1e-12)


def test_an_override_out_of_range_is_named_as_the_keyword():
    """``load_hydrus``'s overrides go through the parameter file's checks; the error names the
    call's keywords, not the derived file it writes in the temporary directory."""
    with pytest.raises(ValueError, match=r"^load_hydrus\(gravity=\.\.\.\) \[model\] gravity: .* got 1e\+20") as info:
        robot.load_hydrus(gravity=1e20)
    assert "/tmp" not in str(info.value)
