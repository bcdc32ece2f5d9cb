"""The quadruped model: the committed SDF, Table 3's masses and lengths, actuators, bases, and
the joint map from the paper's convention (checked by forward kinematics at known phases)."""

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import RevoluteJoint
from pydrake.systems.framework import DiagramBuilder

from drake_gait.core.params import JOINT_NAMES, LEGS, GaitParams
from drake_gait.model import (
    FOOT_RADIUS,
    MODEL_PATH,
    QUADRUPED_JOINT_MAP,
    TABLE3,
    TOTAL_MASS,
    add_quadruped,
    foot_positions,
    link_name,
    quadruped_sdf,
    segment_names,
    set_base_pose,
    set_leg_positions,
    standing_height,
)


def _plant(base="planar"):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001), builder)
    model = add_quadruped(plant, base)
    plant.Finalize()
    return plant, model, plant.CreateDefaultContext()


def paper_angles(phi, speed=0.0, params=None):
    """eqs (2)-(9) evaluated directly from the parameter set, in JOINT_NAMES order."""
    p = params or GaitParams()
    out = []
    for name in JOINT_NAMES:
        leg, joint = name.split("_", 1)
        s = (p.q_front if leg.endswith("f") else p.q_hind) * speed + 1.0
        b = p.basis[joint]
        out.append(b.offset + s * (b.scaled_offset + b.a1 * np.cos(phi + b.phase1) + b.a2 * np.cos(2 * phi + b.phase2)))
    return np.array(out)


def _iyy_about_com(body):
    m = body.default_spatial_inertia()
    return m.Shift(m.get_com()).CalcRotationalInertia().get_moments()[1]


def test_committed_sdf_is_the_rendered_template():
    assert MODEL_PATH.read_text() == quadruped_sdf(), "run `.venv/bin/python -m drake_gait.model` to regenerate"


def test_committed_sdf_parses_on_its_own():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001), builder)
    (model,) = Parser(plant).AddModels(str(MODEL_PATH))
    plant.Finalize()
    assert plant.num_actuators() == 12
    assert plant.HasBodyNamed("trunk", model)


def test_twelve_actuated_lateral_revolute_joints_in_joint_names_order():
    plant, model, _ = _plant()
    names = [plant.get_joint_actuator(i).name() for i in plant.GetJointActuatorIndices(model)]
    assert names == list(JOINT_NAMES)
    for i in plant.GetJointActuatorIndices(model):
        act = plant.get_joint_actuator(i)
        joint = act.joint()
        assert isinstance(joint, RevoluteJoint)
        np.testing.assert_allclose(joint.revolute_axis(), [0.0, 1.0, 0.0])
        assert 50.0 <= act.effort_limit() <= 400.0
        assert joint.position_lower_limits()[0] < joint.position_upper_limits()[0]


def test_masses_and_inertias_are_table3():
    plant, model, ctx = _plant()
    assert plant.CalcTotalMass(ctx) == pytest.approx(TOTAL_MASS)
    assert TOTAL_MASS == pytest.approx(21.0)
    rows = {name: (length, mass, inertia) for name, length, mass, inertia in TABLE3}
    for body_name in ("head", "trunk", "trunk_hind"):
        body = plant.GetBodyByName(body_name, model)
        assert body.default_mass() == pytest.approx(rows[body_name][1])
        assert _iyy_about_com(body) == pytest.approx(rows[body_name][2])
    for leg in LEGS:
        for seg in segment_names(leg):
            body = plant.GetBodyByName(link_name(leg, seg), model)
            assert body.default_mass() == pytest.approx(rows[seg][1])
            assert _iyy_about_com(body) == pytest.approx(rows[seg][2])


def test_segment_lengths_and_body_length():
    plant, model, ctx = _plant()
    rows = {name: length for name, length, _, _ in TABLE3}
    set_base_pose(plant, ctx, model, "planar", 0.0, 1.0)
    for leg in LEGS:
        segs = segment_names(leg)
        origins = [plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName(link_name(leg, s), model)).translation()
                   for s in segs]
        foot = foot_positions(plant, ctx, model)[LEGS.index(leg)]
        points = origins + [foot]
        for k, seg in enumerate(segs):
            assert np.linalg.norm(points[k + 1] - points[k]) == pytest.approx(rows[seg])
    shoulder = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName("lf_upper_arm", model)).translation()
    hip = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName("lh_thigh", model)).translation()
    assert shoulder[0] - hip[0] == pytest.approx(0.6)  # the paper's body length


def test_planar_and_free_bases():
    plant, model, _ = _plant("planar")
    assert plant.num_positions() == 15 and plant.num_velocities() == 15
    plant, model, _ = _plant("free")
    assert plant.num_positions() == 19 and plant.num_velocities() == 18
    with pytest.raises(ValueError, match="planar"):
        _plant("fixed")


def test_joint_map_signs():
    # model angles turn about +y (distal segment backward); see docs/model.md
    expected = {"shoulder": -1, "elbow": -1, "wrist": 1, "hip": -1, "knee": 1, "hock": -1}
    np.testing.assert_array_equal(QUADRUPED_JOINT_MAP.sign, [expected[n.split("_", 1)[1]] for n in JOINT_NAMES])
    np.testing.assert_array_equal(QUADRUPED_JOINT_MAP.offset, np.zeros(12))
    q = paper_angles(1.0)
    np.testing.assert_allclose(QUADRUPED_JOINT_MAP.to_paper(QUADRUPED_JOINT_MAP.to_model(q)), q)


@pytest.mark.parametrize("speed", [1.19, 2.69, 4.34])
def test_foot_forward_at_touchdown_and_back_at_lift_off(speed):
    plant, model, ctx = _plant()
    set_base_pose(plant, ctx, model, "planar", 0.0, 1.0)
    joints = {leg: plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName(link_name(leg, segment_names(leg)[0]), model))
              .translation()[0] for leg in LEGS}
    set_leg_positions(plant, ctx, model, QUADRUPED_JOINT_MAP.to_model(paper_angles(0.0, speed)))
    touchdown = foot_positions(plant, ctx, model)
    set_leg_positions(plant, ctx, model, QUADRUPED_JOINT_MAP.to_model(paper_angles(np.pi, speed)))
    lift_off = foot_positions(plant, ctx, model)
    for i, leg in enumerate(LEGS):
        # the stance stroke sweeps the foot backward by 0.25 to 0.5 m
        assert touchdown[i, 0] - lift_off[i, 0] > 0.2, leg
        assert lift_off[i, 0] < joints[leg] - 0.15, leg
    # front feet land ahead of the shoulder (the pendulum of eq 2 starts at +0.18 rad)
    assert touchdown[0, 0] > joints["lf"] + 0.15


def test_elbow_flexes_most_in_swing_and_lifts_the_front_foot():
    plant, model, ctx = _plant()
    set_base_pose(plant, ctx, model, "planar", 0.0, 1.0)
    phis = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    elbow = np.array([paper_angles(phi)[JOINT_NAMES.index("lf_elbow")] for phi in phis])
    assert phis[np.argmax(elbow)] > np.pi  # major flexion in swing (section 2.2)
    heights = []
    for phi in phis:
        set_leg_positions(plant, ctx, model, QUADRUPED_JOINT_MAP.to_model(paper_angles(phi)))
        heights.append(foot_positions(plant, ctx, model)[0, 2])
    heights = np.array(heights)
    stance, swing = phis < np.pi, phis >= np.pi
    assert heights[swing].max() > heights[stance].min() + 0.05


def test_standing_height_puts_the_lowest_foot_on_the_ground():
    plant, model, ctx = _plant()
    set_leg_positions(plant, ctx, model, QUADRUPED_JOINT_MAP.to_model(paper_angles(np.pi / 2)))
    set_base_pose(plant, ctx, model, "planar", 0.0, 1.0)
    z = standing_height(plant, ctx, model)
    set_base_pose(plant, ctx, model, "planar", 0.0, z)
    assert foot_positions(plant, ctx, model)[:, 2].min() == pytest.approx(FOOT_RADIUS)
    assert 0.4 < z < 0.55

