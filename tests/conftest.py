"""Fixtures shared by every layer's tests."""

import os

# Headless offscreen rendering, set before anything imports mujoco (else it may try GLFW/X11).
os.environ.setdefault("MUJOCO_GL", "egl")

import xml.etree.ElementTree as ET  # noqa: E402

import pytest  # noqa: E402

from aerialswing.robot.model import HYDRUS_DIR  # noqa: E402
from aerialswing.sim.build import SimConfig, build  # noqa: E402


@pytest.fixture(scope="session")
def sim_with_ball():
    """The MuJoCo scene (robot from the shipped description, ball at (1.2, 0.8, 1.6))."""
    return build(config=SimConfig(ball_position=(1.2, 0.8, 1.6)))


@pytest.fixture(scope="session")
def robot_model():
    """The controller's and planner's model: aerialswing.robot (Pinocchio)."""
    from aerialswing.robot import load_hydrus

    return load_hydrus()


@pytest.fixture
def five_rotor_files(tmp_path):
    """Another multilink shape from files only: the Hydrus description with a fifth rotor on
    link3 at (0.1, 0.05, 0.013). Returns (urdf_path, params_path) in tmp_path."""
    root = ET.parse(HYDRUS_DIR / "hydrus.urdf").getroot()
    link = ET.SubElement(root, "link", name="rotor5")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "mass", value="0.0001")
    ET.SubElement(inertial, "inertia", ixx="1e-5", iyy="1e-5", izz="2e-5", ixy="0", ixz="0", iyz="0")
    joint = ET.SubElement(root, "joint", name="rotor5_mount", type="fixed")
    ET.SubElement(joint, "parent", link="link3")
    ET.SubElement(joint, "child", link="rotor5")
    ET.SubElement(joint, "origin", xyz="0.1 0.05 0.013", rpy="0 0 0")
    urdf = tmp_path / "five.urdf"
    urdf.write_text(ET.tostring(root, encoding="unicode"))
    text = (HYDRUS_DIR / "hydrus.toml").read_text()
    text += '\n[[rotors]]\nframe = "rotor5"\nlink = "link3"\nposition = [0.1, 0.05, 0.013]\naxis = [0.0, 0.0, 1.0]\nspin = 1\n'
    text = text.replace('urdf = "hydrus.urdf"', 'urdf = "five.urdf"')
    params = tmp_path / "five.toml"
    params.write_text(text)
    return urdf, params
