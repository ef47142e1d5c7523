"""The simulator integrates the same robot the controller and planner see: MuJoCo's quantities of
the generated model equal the Pinocchio model's (aerialswing.robot) for random joint angles."""

import numpy as np

from aerialswing.sim.mjrobot import MujocoRobotModel


def test_cog_inertia_allocation_hover_agree(sim_with_ball, robot_model):
    mj = MujocoRobotModel(sim_with_ball)
    assert np.isclose(mj.mass, robot_model.mass, rtol=1e-12)
    rng = np.random.default_rng(3)
    lo = np.array([-1.5, -1.5, -1.5, -3.0])
    for _ in range(5):
        q = rng.uniform(lo, -lo)
        assert np.allclose(mj.cog(q), robot_model.cog(q), atol=1e-12)
        assert np.allclose(mj.inertia_cog(q), robot_model.inertia_cog(q), atol=1e-12)
        # includes the sign of each rotor's drag torque (tau_z row)
        assert np.allclose(mj.allocation(q), robot_model.allocation(q), atol=1e-12)
    q = np.array([np.pi / 2, np.pi / 2, np.pi / 2, 0.0])
    assert np.allclose(mj.hover_thrusts(q), robot_model.hover_thrusts(q), atol=1e-9)
