"""Robots as data: :class:`QuadrupedSpec` describes a quadruped's legs (segments, joint axes, signs,
limits, efforts), foot, base and masses; :func:`table3` is the paper's Table 3 robot (:func:`table3_3d`
with an ab/adduction joint per leg). The controller, the sensors and the kinematics read a spec, never
the model's constants; a scenario names its robot by a key of :data:`ROBOTS`."""

from .spec import AbductionSpec, LegSpec, QuadrupedSpec
from .table3 import table3, table3_3d

#: the robots a scenario's ``robot`` key names (the planar closed loop builds these models)
ROBOTS = {"table3": table3}
#: the robots with ab/adduction joints a scenario's ``robot`` key also names: the 3-D stack builds these models
#: (drake_gait.control.build3d; scenario ``controller: !Stack3d``, free base)
ROBOTS_3D = {"table3_3d": table3_3d}

__all__ = ["ROBOTS", "ROBOTS_3D", "AbductionSpec", "LegSpec", "QuadrupedSpec", "table3", "table3_3d"]
