"""Robots as data: :class:`QuadrupedSpec` describes a quadruped's legs (segments, joint axes, signs,
limits, efforts), foot, base and masses; :func:`table3` is the paper's Table 3 robot (:func:`table3_3d` with an ab/adduction joint per leg). The controller
and the kinematics read a spec, never the model's constants."""

from .spec import AbductionSpec, LegSpec, QuadrupedSpec
from .table3 import table3, table3_3d

__all__ = ["AbductionSpec", "LegSpec", "QuadrupedSpec", "table3", "table3_3d"]
