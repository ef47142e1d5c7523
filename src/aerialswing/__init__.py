"""aerialswing: plan, check and fly a dynamic tennis swing with a multilink aerial robot.

Layers (one subpackage each): ``primitives`` (C++ core: minimum-jerk primitives and certified
feasibility), ``robot`` (Hydrus model, dynamics, whole-body checks), ``planning`` (the swing
planner), ``control`` (the flight controller), ``sim`` (MuJoCo), ``viz`` (plots, video) and
``cli`` (the ``aerialswing`` command).
"""

__version__ = "0.1.0"
