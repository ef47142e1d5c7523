"""Another multilink from files only: a fifth rotor on link3. The simulator builds it with five
thrust actuators, and the controller (pseudo-inverse allocation) hovers it."""

import math

import numpy as np

from aerialswing.control import HoverReference
from aerialswing.sim.build import SimConfig, build
from aerialswing.sim.runner import RunConfig, Simulation


def test_five_rotor_variant_builds_and_hovers(five_rotor_files):
    from aerialswing import robot

    model = robot.load(*five_rotor_files)
    sim = build(model, SimConfig())
    assert len(sim.rotor_actuators) == 5 and sim.model.site("thrust5").id >= 0
    q = np.array([math.pi / 2] * 3 + [0.0])
    # the keyframe's thrusts are the model's (minimum-norm) hover thrusts
    assert np.allclose(sim.hover_ctrl[sim.rotor_actuators], model.hover_thrusts(q), atol=1e-9)
    ref = HoverReference(model, (0.0, 0.0, 1.5), 0.0, q)
    r = Simulation(sim, model, ref, config=RunConfig(duration=3.0)).run()
    assert not r.metrics["crashed"]
    assert np.linalg.norm(r.log["cog"][-1] - [0, 0, 1.5]) < 0.02
