"""Shared fixtures for the robot-model tests."""

import mujoco
import pytest
from robot_helpers import mujoco_model

from aerialswing import robot


@pytest.fixture(scope="session")
def hydrus():
    return robot.load_hydrus()


@pytest.fixture(scope="session")
def hydrus_bare():
    return robot.load_hydrus(racket=False)


@pytest.fixture(scope="session")
def mj_hydrus(hydrus):
    m = mujoco_model(hydrus.urdf_path)
    return m, mujoco.MjData(m)


@pytest.fixture(scope="session")
def mj_bare(hydrus_bare):
    m = mujoco_model(hydrus_bare.urdf_path)
    return m, mujoco.MjData(m)
