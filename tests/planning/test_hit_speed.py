"""The hit-speed objective: predicted sweet-spot speed against the robot model, the lexicographic
selection by brute force, the racket's speed table against the scalar swing planner."""

import math

import numpy as np
import pytest

from aerialswing import primitives as prim
from aerialswing.planning import JointLimits, PlannerLimits, SwingPlan, plan_swing, plan_swing_joint
from aerialswing.planning.hit_speed import select_order
from aerialswing.planning.swing_joint import HitSpeedTable
from aerialswing.robot import load_hydrus

START = np.array([0.0, 0.0, 1.5])
BALL = np.array([1.5, 0.5, 1.4])
#: the racket's speed table is a lower bound within ω_room/256 ≈ 0.01 rad/s of the scalar planner;
#: times the ≈ 0.5 m effective lever: ≤ 5 mm/s. Stated tolerance on the predicted speed:
SPEED_TOL = 0.01   # m/s
TARGET = 4.5       # m/s, met by the fixture's scenario


@pytest.fixture(scope="module")
def model():
    return load_hydrus()


def racket_limits(model, plan):
    d = plan.details
    budget = d["racket_budget"]["acceleration"] * d.get("racket_slowdown", 1.0)
    return JointLimits(tuple(d["racket_range"]), float(model.joint_velocity_max[plan.racket_joint]),
                       budget, budget / d["racket_ramp_time"])


def exact_speed(model, plan, batch, i):
    """Sweet-spot velocity along the desired direction at candidate i's hit, from the robot model
    (inverse dynamics for the attitude and body rate, ``model.sweet_spot`` for the velocity) and
    the scalar racket planner — independent of the planner's vectorised prediction."""
    d = plan.details
    T = float(batch.duration[i])
    p, v, a, j = (np.asarray(x).reshape(3) for x in batch[int(i)].sample(T))
    r = plan.racket_joint
    q = np.array(plan.joint_angles, dtype=float)
    swing = plan_swing_joint(q[r], d["hit_angle"], T, d["swing_direction"], racket_limits(model, plan))
    if not swing.feasible:
        return -math.inf
    q[r] = d["hit_angle"]
    q_dot = np.zeros_like(q)
    q_dot[r] = swing.hit_velocity
    # the body turns against the racket (planning/yaw.py; Φ' = h/I is checked against
    # Pinocchio's centroidal map in test_yaw.py): at the hit its yaw is the plan's hit yaw and
    # its rate −Φ'(q_hit)·q̇ (the free yaw at rest before the ball's kick)
    yaw_rate = -plan.yaw_plan.coupling.value(d["hit_angle"])[1] * swing.hit_velocity
    result = model.inverse_dynamics(p[None], v[None], a[None], j[None], np.zeros((1, 3)),
                                    plan.hit_yaw, q[None], q_dot[None], np.zeros((1, len(q))),
                                    yaw_rate=yaw_rate)
    R, omega = result.attitude[0], result.body_rate[0]
    c = np.asarray(model.cog(q))
    h = 1e-6
    qp, qm = q.copy(), q.copy()
    qp[r] += h
    qm[r] -= h
    c_rate = (np.asarray(model.cog(qp)) - np.asarray(model.cog(qm))) / (2 * h)
    v_base = v - R @ (np.cross(omega, c) + c_rate * swing.hit_velocity)
    _, velocity, _ = model.sweet_spot((p - R @ c, R), q, base_velocity=(v_base, R @ omega),
                                      q_dot=q_dot)
    return float(np.asarray(velocity) @ np.array(plan.hit_direction))


@pytest.fixture(scope="module")
def fast(model):
    diagnostics = {}
    # a target this scenario's compact swing meets (docs/planning.md §5b: ≈ 5.3 m/s at most)
    plan = plan_swing(model, START, BALL, start_yaw=None, candidates=3000, seed=3, threads=1,
                      hit_speed_target=TARGET, diagnostics=diagnostics)
    assert plan.status == "ok", plan.message
    return plan, diagnostics


def test_predicted_speed_agrees_with_the_model(model, fast):
    plan, diagnostics = fast
    feasible = np.flatnonzero(diagnostics["feasible"])
    rng = np.random.default_rng(0)
    # the fastest few, and a random sample of the rest
    predicted = diagnostics["predicted_speed"]
    fastest = feasible[np.argsort(-predicted[feasible])[:20]]
    chosen = np.unique(np.concatenate([fastest, rng.choice(feasible, 60, replace=False)]))
    for i in chosen:
        exact = exact_speed(model, plan, diagnostics["batch"], i)
        # a lower bound (the racket table rounds the racket's speed down), and a tight one
        assert predicted[i] <= exact + 1e-9, i
        assert exact - predicted[i] <= SPEED_TOL, (i, exact, predicted[i])


def test_plan_reports_the_speed_from_the_model(model, fast):
    plan, diagnostics = fast
    direction = np.array(plan.hit_direction)
    assert plan.hit_speed == pytest.approx(np.dot(plan.sweet_spot_at_hit[1], direction), abs=1e-12)
    assert plan.hit_speed == pytest.approx(exact_speed(model, plan, diagnostics["batch"],
                                                       plan.selected), abs=1e-9)
    assert plan.hit_speed_target == plan.details["hit_speed_target"] > 0
    assert plan.details["hit_speed"] == plan.hit_speed
    assert plan.details["hit_speed_predicted"] == pytest.approx(plan.hit_speed, abs=SPEED_TOL)
    again = SwingPlan.from_json(plan.to_json())
    assert again.hit_speed == plan.hit_speed and again.hit_speed_target == plan.hit_speed_target
    # the fast swing is what the objective is for
    assert plan.hit_speed >= plan.hit_speed_target and plan.details["hit_speed_met"]


def _whole_body_failures(plan):
    return sum(plan.details["whole_body_rejections"].values())


def test_selected_is_the_cheapest_meeting_the_target_by_brute_force(model, fast):
    """Brute force over every feasible candidate with the model's own speed: the selected one
    reaches the target, and every cheaper one that surely reaches it (by more than the prediction's
    tolerance) was verified and failed the whole-body check."""
    plan, diagnostics = fast
    target = plan.hit_speed_target
    batch, status, normal_ok = diagnostics["batch"], diagnostics["status"], diagnostics["normal_ok"]
    cost = np.asarray(batch.cost)
    assert status[plan.selected] == int(prim.Status.FEASIBLE) and normal_ok[plan.selected]
    assert plan.cost == pytest.approx(cost[plan.selected])
    assert plan.details["selection"] == "hit_speed" and plan.details["racket_slowdown"] == 1.0
    feasible = np.flatnonzero(diagnostics["feasible"])   # certified, normal ok, room to stop
    cheaper = feasible[cost[feasible] < cost[plan.selected]]
    exact = {int(i): exact_speed(model, plan, batch, i) for i in cheaper}
    assert exact_speed(model, plan, batch, plan.selected) >= target
    surely = [i for i, v in exact.items() if v >= target + SPEED_TOL]
    verified = set(int(i) for i in diagnostics["verified"])
    assert set(surely) <= verified
    # those that meet the target by the prediction are exactly the verified ones before it
    predicted = diagnostics["predicted_speed"]
    meeting = [i for i in cheaper if predicted[i] >= target]
    assert set(meeting) <= verified
    assert len(meeting) == _whole_body_failures(plan)
    # and the objective really changed the choice: the paper's cheapest is slower
    cheapest = cheaper[np.argsort(cost[cheaper])[:20]]
    assert len(cheaper) >= 3 and max(exact[int(i)] for i in cheapest) < target


def test_no_candidate_meets_the_target_takes_the_cheapest_of_the_fastest_band(model):
    """An unreachable target: the selection takes the feasible candidates within the band of the
    fastest (by the prediction, checked against the model), cheapest first."""
    diagnostics = {}
    band = 0.2
    plan = plan_swing(model, START, BALL, start_yaw=None, candidates=3000, seed=3, threads=1,
                      hit_speed_target=50.0, hit_speed_band=band, diagnostics=diagnostics)
    assert plan.status == "ok", plan.message
    assert not plan.details["hit_speed_met"] and plan.hit_speed_target == 50.0
    batch, feasible = diagnostics["batch"], np.flatnonzero(diagnostics["feasible"])
    predicted = diagnostics["predicted_speed"]
    cost = np.asarray(batch.cost)
    best = predicted[feasible].max()
    assert plan.details["hit_speed_best_predicted"] == best
    assert plan.details["hit_speed_threshold"] == pytest.approx(best - band)
    in_band = feasible[predicted[feasible] >= best - band]
    assert plan.selected in in_band
    cheaper = in_band[cost[in_band] < cost[plan.selected]]
    assert len(cheaper) == _whole_body_failures(plan)
    assert set(int(i) for i in cheaper) <= set(int(i) for i in diagnostics["verified"])
    # the band is what the model says: its members are within band + tolerance of the fastest
    fastest = feasible[np.argmax(predicted[feasible])]
    top = exact_speed(model, plan, batch, fastest)
    assert top >= best - 1e-9
    assert plan.hit_speed >= top - band - SPEED_TOL
    # the cheapest feasible candidate overall is much slower than the band
    cheapest = feasible[np.argmin(cost[feasible])]
    assert exact_speed(model, plan, batch, cheapest) < best - band


def test_zero_target_is_the_papers_selection(model):
    diagnostics = {}
    plan = plan_swing(model, START, BALL, start_yaw=None, candidates=2000, seed=4, threads=1,
                      hit_speed_target=0.0, diagnostics=diagnostics)
    feasible = np.flatnonzero(diagnostics["feasible"])
    cost = np.asarray(diagnostics["batch"].cost)
    order = feasible[np.argsort(cost[feasible], kind="stable")]
    assert plan.selected == order[_whole_body_failures(plan)]


def test_select_order_is_lexicographic_by_brute_force():
    rng = np.random.default_rng(5)
    for trial in range(200):
        n = int(rng.integers(1, 60))
        cost = rng.uniform(0, 10, n)
        speed = rng.uniform(0, 6, n)
        target = float(rng.uniform(0, 7))
        band = float(rng.uniform(0.05, 1.0))
        count = int(rng.integers(1, 8))
        order, threshold = select_order(cost, speed, target, band, count)
        best = speed.max()
        assert threshold == (target if best >= target else best - band)
        # brute force: class 0 at or above the threshold, then one class per band, cost within
        klass = [0 if s >= threshold else 1 + math.floor((threshold - s) / band) for s in speed]
        expected = sorted(range(n), key=lambda i: (klass[i], cost[i]))[:count]
        assert list(order) == expected, trial


def test_select_order_with_ties_and_many_candidates_by_brute_force():
    """Equal costs and equal speeds, and thousands of candidates of which only a few reach the
    first class: the selection takes a head of the lexicographic order (class, cost) of all of
    them — and, when the first class alone does not fill it (the sort over several classes), with
    ties in index order, as a stable sort of all of them gives."""
    rng = np.random.default_rng(6)
    for trial in range(60):
        n = int(rng.choice([5, 50, 3000]))
        cost = rng.integers(0, 20, n).astype(float)
        speed = np.round(rng.uniform(0, 6, n), 1)
        target = float(rng.choice([0.0, 5.8, 5.95, 9.0]))
        band = float(rng.choice([0.1, 0.2, 0.5]))
        count = int(rng.choice([1, 5, 40]))
        order, threshold = select_order(cost, speed, target, band, count)
        klass = [0 if s >= threshold else 1 + math.floor((threshold - s) / band) for s in speed]
        expected = sorted(range(n), key=lambda i: (klass[i], cost[i]))[:count]
        assert [(klass[i], cost[i]) for i in order] == [(klass[i], cost[i]) for i in expected]
        if klass.count(0) < count:
            assert list(order) == expected, trial


def test_hit_speed_table_is_a_tight_lower_bound_of_the_swing_planner():
    limits = JointLimits((-2.25, 0.68), 8.0, 2.41, 2.41 / 0.05)
    for q0, hit, direction in [(0.0, -0.785, 1.0), (0.0, -0.785, -1.0), (0.5, 0.0, 1.0),
                               (-2.0, -1.0, -1.0)]:
        table = HitSpeedTable(q0, hit, direction, limits)
        times = np.linspace(0.2, 4.5, 90)
        predicted = table(times)
        exact = np.array([abs(plan_swing_joint(q0, hit, T, direction, limits).hit_velocity)
                          for T in times])
        assert np.all(predicted <= exact + 1e-12)
        assert np.all(exact - predicted <= table.speed_max / 256 + 1e-12)
        assert np.all(np.diff(predicted) >= 0)        # more time never makes the racket slower


def test_near_floor_check_lets_a_low_ball_plan_and_keeps_the_robot_above_the_floor(model):
    """A low ball: the main box's tilt bound would keep the CoG too high to reach it; the near-floor
    check (smaller acceleration box, smaller tilt, lower floor clearance) certifies the swing. Dense
    check with the model: the whole robot stays above the floor, and wherever the CoG is below the
    main clearance the acceleration is inside the near-floor box."""
    ball = np.array([1.6, -0.8, 0.8])
    without = plan_swing(model, START, ball, start_yaw=None, candidates=3000, seed=1, threads=1,
                         limits=PlannerLimits(near_floor_acceleration_max=None))
    plan = plan_swing(model, START, ball, start_yaw=None, candidates=3000, seed=1, threads=1)
    assert plan.status == "ok", plan.message
    # the second chance never makes the plan slower (the compact swing's room, not the floor,
    # bounds this ball's speed now: docs/planning.md §5b)
    assert without.status != "ok" or without.hit_speed <= plan.hit_speed + SPEED_TOL
    d = plan.details
    assert d["floor_clearance_near_floor"] < d["floor_clearance"]
    limits = PlannerLimits()
    lo, hi = limits.acceleration_box(near_floor=True)
    low_samples = 0
    for t in np.linspace(0, plan.duration, 1500):
        s = plan.sample(t)
        R = s.attitude
        hubs = model.rotor_positions(s.q) @ R.T + s.cog_position
        tilt_drop = 0.2025 * math.sqrt(max(0.0, 1 - R[2, 2] ** 2))
        assert hubs[:, 2].min() - tilt_drop - 0.17 > 0.0, t
        p_base = s.cog_position - R @ model.cog(s.q)
        spot, _, _ = model.sweet_spot((p_base, R), s.q)
        assert spot[2] - 0.135 > 0.0, t
        if s.cog_position[2] <= d["floor_clearance"]:
            low_samples += 1
            assert np.all(s.cog_acceleration >= lo - 1e-9) and np.all(s.cog_acceleration <= hi + 1e-9)
    assert low_samples > 0      # the near-floor check was what made this plan possible


def test_prediction_kernel_rejects_bad_input():
    from aerialswing import _core
    needed, speeds = np.linspace(0.5, 2.0, 9), np.linspace(0.0, 8.0, 9)
    kernel = _core.HitSpeedModel(direction=(1.0, 0.0, 0.0), gravity=(0.0, 0.0, -9.81), yaw=0.0,
                                 offset=(0.3, 0.0, 0.0), lever=(0.0, 0.5, 0.0), needed=needed,
                                 speeds=speeds)
    n = 4
    arrays = [np.full(n, 1.0)] + [np.zeros((n, 3)) for _ in range(5)]
    out = np.empty(2)
    kernel.predict(np.array([0, 3]), *arrays, out)
    assert np.all(np.isfinite(out))
    with pytest.raises(ValueError, match=r"index\[1\] = 4"):
        kernel.predict(np.array([0, 4]), *arrays, out)
    with pytest.raises(ValueError, match=r"index\[0\] = -1"):
        kernel.predict(np.array([-1, 0]), *arrays, out)
    with pytest.raises(ValueError, match="alpha"):
        kernel.predict(np.array([0, 1]), arrays[0], np.zeros((3, 3)), *arrays[2:], out)
    with pytest.raises(ValueError, match="non-decreasing"):
        _core.HitSpeedModel(direction=(1.0, 0.0, 0.0), gravity=(0.0, 0.0, -9.81), yaw=0.0,
                            offset=(0.3, 0.0, 0.0), lever=(0.0, 0.5, 0.0), needed=needed[::-1].copy(),
                            speeds=speeds)
    with pytest.raises(ValueError, match="offset"):
        _core.HitSpeedModel(direction=(1.0, 0.0, 0.0), gravity=(0.0, 0.0, -9.81), yaw=0.0,
                            offset=(math.nan, 0.0, 0.0), lever=(0.0, 0.5, 0.0), needed=needed,
                            speeds=speeds)
    # the table lookup: the largest grid speed whose needed time fits, 0 if none does
    table_out = np.empty(4)
    _core.racket_speed(needed, speeds, np.array([0.1, 0.5, 1.3, 9.0]), table_out)
    assert table_out.tolist() == [0.0, 0.0, speeds[np.flatnonzero(needed <= 1.3)[-1]], 8.0]


def test_select_order_with_nan_speeds_as_numpy_orders_them():
    """A NaN predicted speed makes the threshold NaN (numpy's max) and every class NaN: the order
    is then by cost (numpy's lexsort with NaN keys equal and last); NaN costs come last too."""
    rng = np.random.default_rng(9)
    for trial in range(100):
        n = int(rng.integers(1, 40))
        cost = rng.choice([0.5, 1.0, 2.0, math.nan], n) if trial % 3 == 0 else rng.uniform(0, 5, n)
        speed = rng.uniform(0, 6, n)
        speed[rng.integers(0, n)] = math.nan
        count = int(rng.integers(1, 8))
        order, threshold = select_order(cost, speed, 5.5, 0.2, count)
        assert math.isnan(threshold)
        classes = np.full(n, math.nan)
        expected = np.lexsort((cost, classes))[:count]
        assert order.tolist() == expected.tolist()


def test_select_order_reads_costs_through_an_index():
    rng = np.random.default_rng(21)
    for trial in range(50):
        cost = rng.uniform(0, 5, 300)
        index = np.sort(rng.choice(300, int(rng.integers(1, 200)), replace=False)).astype(np.int64)
        speed = rng.uniform(0, 6, len(index))
        want = select_order(cost[index], speed, 5.5, 0.2, 5)
        got = select_order(cost, speed, 5.5, 0.2, 5, index)
        assert got[0].tolist() == want[0].tolist() and got[1] == want[1]
    with pytest.raises(ValueError, match="cost_index"):
        select_order(cost, speed, 5.5, 0.2, 5, np.full(len(speed), 300, dtype=np.int64))


def test_core_selection_kernels_refuse_outputs_they_would_fill_a_copy_of():
    """An int32 order or a float counts array was converted by nanobind to a temporary int64
    copy that the kernel filled: the call returned, the caller's array untouched. Now a
    TypeError (the bindings' outputs are noconvert); the right outputs still work."""
    from aerialswing import _core

    cost, speed = np.array([3.0, 1.0, 2.0]), np.ones(3)
    order = np.empty(2, dtype=np.int64)
    assert _core.select_order(cost, speed, 0.0, 0.2, 2, order, None, threads=1)[0] == 2
    assert order.tolist() == [1, 2]
    for bad in (np.zeros(2, dtype=np.int32), np.zeros(4, dtype=np.int64)[::2]):
        with pytest.raises(TypeError, match="incompatible function arguments"):
            _core.select_order(cost, speed, 0.0, 0.2, 2, bad, None, threads=1)
    status, ok = np.array([0, 1, 0], dtype=np.int8), np.ones(3, dtype=bool)
    counts, index = np.zeros(256, dtype=np.int64), np.empty(3, dtype=np.int64)
    assert _core.status_census(status, ok, 0, counts, index, threads=1) == 2
    assert counts[:2].tolist() == [2, 1] and index[:2].tolist() == [0, 2]
    with pytest.raises(TypeError, match="incompatible function arguments"):
        _core.status_census(status, ok, 0, np.zeros(256), index, threads=1)


def test_core_tiered_check_refuses_outputs_it_would_fill_a_copy_of():
    """The same for the planner's certified check: an int32 status array stayed unwritten."""
    from aerialswing import _core

    b = prim.solve(np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3)), np.ones(4),
                   pf=np.ones((4, 3)))
    main = _core.CertifiedLimits(**prim.Limits(thrust=(5.0, 30.0))._pack())
    ins = (b._p0, b._v0, b._a0, b._alpha, b._beta, b._gamma, b._T, b._gravity, main, None, 6)
    status, witness = np.full(4, 99, dtype=np.int8), np.empty(4)
    _core.tiered_check(*ins, status, witness, 1)
    assert status.tolist() == b.check(prim.Limits(thrust=(5.0, 30.0)))[0].tolist()
    for bad in ((np.zeros(4, dtype=np.int32), witness), (status, np.zeros(4, dtype=np.float32))):
        with pytest.raises(TypeError, match="incompatible function arguments"):
            _core.tiered_check(*ins, *bad, 1)
