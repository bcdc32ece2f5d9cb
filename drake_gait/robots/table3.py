"""The paper's Table 3 robot (docs/model.md) as a :class:`~drake_gait.robots.QuadrupedSpec`."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

from ..core.params import LEGS, leg_is_front, leg_joints
from ..model import BODY_LENGTH, EFFORT_LIMITS, FOOT_RADIUS, JOINT_SIGN, LEG_Y, PAPER_LIMITS, TOTAL_MASS, foot_link_names, leg_lengths
from .spec import AbductionSpec, LegSpec, QuadrupedSpec


def _leg(leg: str) -> LegSpec:
    front = leg_is_front(leg)
    names = leg_joints(leg)
    sign = tuple(JOINT_SIGN[j] for j in names)
    lims = [sorted((s * PAPER_LIMITS[j][0], s * PAPER_LIMITS[j][1])) for j, s in zip(names, sign)]
    return LegSpec(
        name=leg, front=front, hip_x=BODY_LENGTH / 2.0 if front else -BODY_LENGTH / 2.0,
        hip_y=LEG_Y if leg.startswith("l") else -LEG_Y, segments=tuple(leg_lengths(leg)),
        joints=tuple(f"{leg}_{j}" for j in names), sign=sign,
        lower=tuple(lo for lo, _ in lims), upper=tuple(hi for _, hi in lims),
        effort=tuple(EFFORT_LIMITS[j] for j in names), foot=foot_link_names()[LEGS.index(leg)])


@cache
def table3() -> QuadrupedSpec:
    """The Table 3 quadruped: 21 kg, 0.6 m body, three-segment legs of 0.5 m.

    ``com_x`` and ``pitch_inertia`` are those of the planar model in its standing pose (all joints
    at zero), computed once from the MultibodyPlant so they stay the model's own numbers."""
    from pydrake.multibody.plant import MultibodyPlant

    from ..model import add_quadruped

    plant = MultibodyPlant(0.001)
    model = add_quadruped(plant, base="planar")
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    com = plant.CalcCenterOfMassPositionInWorld(ctx, [model])
    inertia = plant.CalcSpatialInertia(ctx, plant.world_frame(), plant.GetBodyIndices(model))
    i_com = inertia.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
    return QuadrupedSpec(
        name="table3", legs=tuple(_leg(leg) for leg in LEGS), foot_radius=FOOT_RADIUS, mass=TOTAL_MASS,
        trunk="trunk", base_joint="planar_base", com_x=float(com[0]), pitch_inertia=float(i_com[1, 1]),
        body_length=BODY_LENGTH)


@cache
def table3_3d() -> QuadrupedSpec:
    """The 3-D Table 3 quadruped (docs/model.md, "The 3-D model"): :func:`table3`'s legs with a hip
    ab/adduction joint each (beyond the paper), on the free base; 21.4 kg.

    ``com``, ``inertia`` (3 x 3 about the COM) and the planar fields ``com_x``/``pitch_inertia`` are the
    3-D model's own at the standing pose (all 16 joints at zero), from its MultibodyPlant."""
    from pydrake.multibody.plant import MultibodyPlant

    from ..model import (
        ABDUCTION_EFFORT,
        ABDUCTION_LIMITS,
        ABDUCTION_LINK_INERTIA,
        ABDUCTION_LINK_MASS,
        TOTAL_MASS_3D,
        abduction_link_name,
        add_quadruped,
    )

    plant = MultibodyPlant(0.001)
    model = add_quadruped(plant, base="free", abduction=True)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    com = plant.CalcCenterOfMassPositionInWorld(ctx, [model])
    inertia = plant.CalcSpatialInertia(ctx, plant.world_frame(), plant.GetBodyIndices(model))
    i_com = inertia.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
    legs = tuple(replace(_leg(leg), abduction=AbductionSpec(
        joint=f"{leg}_abduction", lower=ABDUCTION_LIMITS[0], upper=ABDUCTION_LIMITS[1], effort=ABDUCTION_EFFORT,
        link=abduction_link_name(leg), link_mass=ABDUCTION_LINK_MASS, link_inertia=ABDUCTION_LINK_INERTIA))
        for leg in LEGS)
    return QuadrupedSpec(
        name="table3_3d", legs=legs, foot_radius=FOOT_RADIUS, mass=TOTAL_MASS_3D,
        # Drake names the floating joint it adds at Finalize after the body
        trunk="trunk", base_joint="trunk", com_x=float(com[0]), pitch_inertia=float(i_com[1, 1]),
        body_length=BODY_LENGTH, inertia=tuple(tuple(float(v) for v in row) for row in i_com),
        com=tuple(float(v) for v in com))
