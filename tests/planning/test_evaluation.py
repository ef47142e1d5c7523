"""The vectorised evaluations on the planner's hot path against their scalar Horner twins:
``powers(τ) @ Polynomial.power_table()`` against ``Polynomial.evaluate_scalar`` (position … snap),
``JointTrajectory.evaluate`` (power-basis table, any ``count``) against ``evaluate_scalar``, and
the derivatives against central differences of the angle."""

import numpy as np

from aerialswing.planning import JointLimits, plan_swing_joint
from aerialswing.planning.plan import Polynomial, powers


def test_power_table_matches_horner():
    rng = np.random.default_rng(4)
    for _ in range(20):
        c = [rng.normal(scale=s, size=3).tolist() for s in (1.0, 2.0, 3.0, 20.0, 20.0, 20.0)]
        poly = Polynomial(*c, duration=float(rng.uniform(0.5, 4.0)))
        t = np.sort(rng.uniform(0.0, poly.duration, 50))
        states = powers(t) @ poly.power_table()
        for k, time in enumerate(t):
            want = np.concatenate(poly.evaluate_scalar(time))
            assert np.allclose(states[k], want, rtol=1e-12, atol=1e-11)


def test_racket_table_matches_horner_and_differences():
    limits = JointLimits((-1.5, 1.5), 8.0, 60.0, 1200.0)
    for hit_time, direction in ((0.6, 1.0), (2.0, -1.0), (3.5, 1.0)):
        traj = plan_swing_joint(0.1, 0.4 * direction, hit_time, direction, limits).trajectory
        t = np.sort(np.random.default_rng(1).uniform(-0.5, hit_time + 1.0, 400))
        q, qd, qdd = traj.evaluate(t)
        (angle,) = traj.evaluate(t, 1)
        assert np.array_equal(angle, q)
        want = np.array([traj.evaluate_scalar(x) for x in t])
        assert np.allclose(np.stack([q, qd, qdd], 1), want, rtol=1e-12, atol=1e-10)
        h = 1e-6
        inside = (t > h) & (t < traj.end_time - h)
        qp, qdp, _ = traj.evaluate(t + h)
        qm, qdm, _ = traj.evaluate(t - h)
        assert np.allclose(qd[inside], ((qp - qm) / (2 * h))[inside], atol=1e-5)
        assert np.allclose(qdd[inside], ((qdp - qdm) / (2 * h))[inside], atol=2e-2)
        grid = np.array([[0.2, 0.3], [hit_time, hit_time + 5.0]])
        assert traj.evaluate(grid)[0].shape == (2, 2)
