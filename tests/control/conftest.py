import pytest

from aerialswing.sim.build import SimConfig, build


@pytest.fixture(scope="session")
def sim_with_ball():
    return build(config=SimConfig(ball_position=(1.2, 0.8, 1.6)))


@pytest.fixture(scope="session")
def robot_model(sim_with_ball):
    """The controller's model: aerialswing.robot (Pinocchio)."""
    from aerialswing.robot import load_hydrus

    return load_hydrus()
