"""The robot spec: what the controller, the kinematics and the sensors need to know about a quadruped.

Conventions (docs/model.md): trunk frame x forward, z up; each sagittal joint turns about +y and its
zero is the segment hanging straight down, so a positive *model* angle swings the distal segment
backward. ``sign`` maps the generator's (paper) convention to the model's: ``q_model = sign * q_paper``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AbductionSpec:
    """A leg's hip ab/adduction (roll) joint of the 3-D model, beyond the paper (docs/model.md, "The 3-D
    model"): it turns the whole sagittal leg about ``axis`` (trunk frame) through the proximal joint."""

    #: the model's joint name, ``<leg>_abduction``
    joint: str
    #: position limits, rad, and effort limit, N m
    lower: float
    upper: float
    effort: float
    #: rotation axis in the trunk frame (+x: positive swings the foot to +y)
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    #: the hip-roll link between the trunk and the proximal segment (at the joint, zero length)
    link: str = ""
    link_mass: float = 0.0
    link_inertia: float = 0.0


@dataclass(frozen=True)
class LegSpec:
    """One planar three-segment leg (shoulder/elbow/wrist or hip/knee/hock)."""

    #: leg name, "lf" | "lh" | "rf" | "rh"
    name: str
    #: a front leg (elbow points back) rather than a hind one (knee points forward)
    front: bool
    #: proximal joint position in the trunk frame (x forward, y left), m
    hip_x: float
    hip_y: float
    #: segment lengths proximal to distal, m
    segments: tuple[float, float, float]
    #: the model's joint names, proximal to distal
    joints: tuple[str, str, str]
    #: q_model = sign * q_paper, per joint
    sign: tuple[float, float, float]
    #: position limits, model convention, rad (lower, upper) per joint
    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    #: effort limits, N m
    effort: tuple[float, float, float]
    #: the 3-D model's hip ab/adduction joint, proximal to ``joints``; None on the planar-legged model
    abduction: AbductionSpec | None = None
    #: the model's body that carries the foot sphere (its centre ``segments[2]`` below the body's origin)
    foot: str = ""

    @property
    def length(self) -> float:
        """Total length of the leg, m."""
        return float(sum(self.segments))


@dataclass(frozen=True)
class QuadrupedSpec:
    """A quadruped: four legs in the generator's order (LF, LH, RF, RH) and its body."""

    name: str
    legs: tuple[LegSpec, LegSpec, LegSpec, LegSpec]
    #: radius of the foot sphere at each leg's distal end, m
    foot_radius: float
    #: total mass, kg
    mass: float
    #: the trunk body's name and the base joint's ("planar_base" on the planar base)
    trunk: str
    base_joint: str
    #: whole-body centre of mass in the trunk frame at the standing pose, m (x forward)
    com_x: float
    #: whole-body pitch inertia about the centre of mass at the standing pose, kg m^2
    pitch_inertia: float
    #: shoulder-to-hip distance, m
    body_length: float
    #: whole-body rotational inertia (3 x 3, trunk axes) about the centre of mass at the standing pose,
    #: kg m^2, and that centre of mass (trunk frame, m); given by the 3-D spec (the centroidal MPC's body)
    inertia: tuple[tuple[float, float, float], ...] | None = None
    com: tuple[float, float, float] | None = None

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The 12 sagittal joints, leg by leg (the generator's order)."""
        return tuple(j for leg in self.legs for j in leg.joints)

    @property
    def foot_names(self) -> tuple[str, ...]:
        """The bodies carrying the foot spheres, LEGS order."""
        return tuple(leg.foot for leg in self.legs)

    @property
    def has_abduction(self) -> bool:
        return all(leg.abduction is not None for leg in self.legs)

    @property
    def abduction_joint_names(self) -> tuple[str, ...]:
        """The abduction joints, LEGS order (empty on the planar-legged model)."""
        return tuple(leg.abduction.joint for leg in self.legs if leg.abduction is not None)

    @property
    def actuated_joint_names(self) -> tuple[str, ...]:
        """The actuators' joints in the model's actuator order: the 12 sagittal ones, then the abduction ones."""
        return self.joint_names + self.abduction_joint_names

    @property
    def actuated_effort(self) -> np.ndarray:
        """Effort limits (N m) in :attr:`actuated_joint_names` order."""
        return np.concatenate([self.effort, [leg.abduction.effort for leg in self.legs if leg.abduction is not None]])

    @property
    def actuated_lower(self) -> np.ndarray:
        return np.concatenate([self.lower, [leg.abduction.lower for leg in self.legs if leg.abduction is not None]])

    @property
    def actuated_upper(self) -> np.ndarray:
        return np.concatenate([self.upper, [leg.abduction.upper for leg in self.legs if leg.abduction is not None]])

    @property
    def sign(self) -> np.ndarray:
        return np.array([s for leg in self.legs for s in leg.sign])

    @property
    def lower(self) -> np.ndarray:
        return np.array([s for leg in self.legs for s in leg.lower])

    @property
    def upper(self) -> np.ndarray:
        return np.array([s for leg in self.legs for s in leg.upper])

    @property
    def effort(self) -> np.ndarray:
        return np.array([s for leg in self.legs for s in leg.effort])
