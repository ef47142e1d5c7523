"""aerialswing.control: the flight controller (it sees a state estimate, writes actuator commands).

* :class:`StateEstimate`, :class:`ActuatorCommand` -- plain data in and out;
* :class:`Controller` (+ :class:`ControllerGains`, :class:`ServoModel`) -- position/velocity loop
  with the plan's feed-forward, geometric attitude loop with I(q), allocation with saturation
  priorities, servo target shaping;
* :class:`NoisyEstimator` (+ :class:`EstimatorConfig`) -- true state plus noise, rates, latency;
* :class:`HoverReference`, :class:`QuinticReference` -- references with a plan's ``sample(t)``.
"""

from aerialswing.control.allocation import allocate
from aerialswing.control.controller import (Controller, ControllerGains, ServoModel,
                                            desired_rotation, yaw_of)
from aerialswing.control.estimator import EstimatorConfig, NoisyEstimator
from aerialswing.control.reference import (HoverReference, QuinticReference, ReferenceSample,
                                           TabulatedReference)
from aerialswing.control.state import ActuatorCommand, StateEstimate

__all__ = ["ActuatorCommand", "Controller", "ControllerGains", "EstimatorConfig", "HoverReference",
           "NoisyEstimator", "QuinticReference", "ReferenceSample", "ServoModel", "StateEstimate",
           "TabulatedReference",
           "allocate", "desired_rotation", "yaw_of"]
