"""Robots as data: :class:`QuadrupedSpec` describes a quadruped's legs (segments, joint axes, signs,
limits, efforts), foot, base and masses; :func:`table3` is the paper's Table 3 robot (:func:`table3_3d`
with an ab/adduction joint per leg). The controller, the sensors and the kinematics read a spec, never
the model's constants; a scenario names its robot by a key of :data:`ROBOTS`."""

from .spec import AbductionSpec, LegSpec, QuadrupedSpec
from .table3 import table3, table3_3d

#: the robots a scenario's ``robot`` key names (the planar closed loop builds these models)
ROBOTS = {"table3": table3}

__all__ = ["ROBOTS", "AbductionSpec", "LegSpec", "QuadrupedSpec", "table3", "table3_3d"]
