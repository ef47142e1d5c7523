"""Another multilink from files only: a fifth rotor on link3. The simulator builds it with five
thrust actuators, and the controller (pseudo-inverse allocation) hovers it."""

import math
import xml.etree.ElementTree as ET

import numpy as np

from aerialswing.control import HoverReference
from aerialswing.sim.build import DEFAULT_URDF, SimConfig, build
from aerialswing.sim.runner import RunConfig, Simulation


def test_five_rotor_variant_builds_and_hovers(tmp_path):
    from aerialswing import robot

    root = ET.parse(DEFAULT_URDF).getroot()
    link = ET.SubElement(root, "link", name="rotor5")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "mass", value="0.0001")
    ET.SubElement(inertial, "inertia", ixx="1e-5", iyy="1e-5", izz="2e-5", ixy="0", ixz="0", iyz="0")
    joint = ET.SubElement(root, "joint", name="rotor5_mount", type="fixed")
    ET.SubElement(joint, "parent", link="link3")
    ET.SubElement(joint, "child", link="rotor5")
    ET.SubElement(joint, "origin", xyz="0.1 0.05 0.013", rpy="0 0 0")
    (tmp_path / "five.urdf").write_text(ET.tostring(root, encoding="unicode"))
    text = DEFAULT_URDF.with_suffix(".toml").read_text()
    text += '\n[[rotors]]\nframe = "rotor5"\nlink = "link3"\nposition = [0.1, 0.05, 0.013]\naxis = [0.0, 0.0, 1.0]\nspin = 1\n'
    text = text.replace('urdf = "hydrus.urdf"', 'urdf = "five.urdf"')
    (tmp_path / "five.toml").write_text(text)
    model = robot.load(tmp_path / "five.urdf", tmp_path / "five.toml")
    sim = build(model, SimConfig())
    assert len(sim.rotor_actuators) == 5 and sim.model.site("thrust5").id >= 0
    q = np.array([math.pi / 2] * 3 + [0.0])
    # the keyframe's thrusts are the model's (minimum-norm) hover thrusts
    assert np.allclose(sim.hover_ctrl[sim.rotor_actuators], model.hover_thrusts(q), atol=1e-9)
    ref = HoverReference(model, (0.0, 0.0, 1.5), 0.0, q)
    r = Simulation(sim, model, ref, config=RunConfig(duration=3.0)).run()
    assert not r.metrics["crashed"]
    assert np.linalg.norm(r.log["cog"][-1] - [0, 0, 1.5]) < 0.02
