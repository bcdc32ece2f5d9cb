"""Robots as data: :class:`QuadrupedSpec` describes a quadruped's legs (segments, joint axes, signs,
limits, efforts), foot, base and masses; :func:`table3` is the paper's Table 3 robot. The controller
and the kinematics read a spec, never the model's constants."""

from .spec import LegSpec, QuadrupedSpec
from .table3 import table3

__all__ = ["LegSpec", "QuadrupedSpec", "table3"]
