"""The 3-D quadruped (issue 13): the Table 3 robot with a hip ab/adduction joint per leg on the free base,
its committed SDF and URDF, its robot spec, and a standing PD hold (docs/model.md, "The 3-D model")."""

import numpy as np
import pytest
from pydrake.geometry import HalfSpace, ProximityProperties, Role
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains, RevoluteJoint
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_gait.core.params import JOINT_NAMES, LEGS
from drake_gait.model import (
    ABDUCTION_EFFORT,
    ABDUCTION_JOINT_NAMES,
    ABDUCTION_LIMITS,
    ABDUCTION_LINK_MASS,
    BODY_LENGTH,
    FOOT_RADIUS,
    JOINT_NAMES_3D,
    LEG_Y,
    MODEL_3D_NAME,
    MODEL_3D_PATH,
    MODEL_PATH,
    TABLE3,
    TOTAL_MASS,
    TOTAL_MASS_3D,
    abduction_link_name,
    add_quadruped,
    foot_positions,
    leg_lengths,
    link_name,
    quadruped_sdf,
    segment_names,
    standing_height,
)
from drake_gait.robots.table3 import table3, table3_3d
from drake_gait.urdf import URDF_3D_PATH, quadruped_urdf


def _plant(base="free", time_step=0.001):
    plant = MultibodyPlant(time_step)
    model = add_quadruped(plant, base, abduction=True)
    plant.Finalize()
    return plant, model, plant.CreateDefaultContext()


def _parsed(path):
    plant = MultibodyPlant(0.001)
    (model,) = Parser(plant).AddModels(str(path))
    plant.Finalize()
    return plant, model, plant.CreateDefaultContext()


def _actuators(plant, model):
    return [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(model)]


def test_committed_3d_sdf_and_urdf_are_their_renderings_and_the_planar_model_is_untouched():
    assert MODEL_3D_PATH.read_text() == quadruped_sdf(abduction=True), "run `.venv/bin/python -m drake_gait.model`"
    assert URDF_3D_PATH.read_text() == quadruped_urdf(), "run `.venv/bin/python -m drake_gait.model`"
    assert MODEL_PATH.read_text() == quadruped_sdf()
    assert "abduction" not in quadruped_sdf()


def test_sixteen_actuators_sagittal_in_joint_names_order_then_abduction():
    plant, model, _ = _plant()
    acts = _actuators(plant, model)
    assert plant.GetModelInstanceName(model) == MODEL_3D_NAME
    assert [a.name() for a in acts] == list(JOINT_NAMES_3D)
    assert [a.name() for a in acts[:12]] == list(JOINT_NAMES)
    assert [a.name() for a in acts[12:]] == [f"{leg}_abduction" for leg in LEGS]
    for a in acts:
        joint = a.joint()
        assert isinstance(joint, RevoluteJoint)
        axis = [1.0, 0.0, 0.0] if a.name() in ABDUCTION_JOINT_NAMES else [0.0, 1.0, 0.0]
        np.testing.assert_allclose(joint.revolute_axis(), axis)
    for leg in LEGS:
        ab = plant.GetJointByName(f"{leg}_abduction", model)
        assert ab.parent_body().name() == "trunk" and ab.child_body().name() == abduction_link_name(leg)
        assert ab.position_lower_limits()[0] == ABDUCTION_LIMITS[0] and ab.position_upper_limits()[0] == ABDUCTION_LIMITS[1]
        assert plant.get_joint_actuator(plant.GetJointActuatorIndices(model)[12 + LEGS.index(leg)]).effort_limit() == ABDUCTION_EFFORT
        proximal = plant.GetJointByName(JOINT_NAMES[3 * LEGS.index(leg)], model)
        assert proximal.parent_body().name() == abduction_link_name(leg)
    # the sagittal joints keep the planar model's limits and efforts
    planar = MultibodyPlant(0.001)
    pm = add_quadruped(planar, "planar")
    planar.Finalize()
    for a, b in zip(acts[:12], _actuators(planar, pm)):
        assert a.effort_limit() == b.effort_limit()
        assert a.joint().position_lower_limits()[0] == b.joint().position_lower_limits()[0]
        assert a.joint().position_upper_limits()[0] == b.joint().position_upper_limits()[0]
    # free-floating base: 7 + 16 positions
    assert plant.num_positions() == 23 and plant.num_velocities() == 22
    assert plant.GetBodyByName("trunk", model).is_floating_base_body()


def test_the_3d_model_also_takes_the_planar_base():
    # the planar base is a special case of the 3-D stack (issue 13): the abduction joints stay actuated
    plant = MultibodyPlant(0.001)
    model = add_quadruped(plant, "planar", abduction=True, name="q3")
    plant.Finalize()
    assert plant.GetModelInstanceName(model) == "q3"
    assert [a.name() for a in _actuators(plant, model)] == list(JOINT_NAMES_3D)
    assert plant.num_positions() == 3 + 16


def test_masses_are_table3_plus_the_four_hip_roll_links():
    plant, model, _ = _plant()
    masses = {plant.get_body(b).name(): plant.get_body(b).default_mass() for b in plant.GetBodyIndices(model)}
    assert sum(masses.values()) == pytest.approx(TOTAL_MASS_3D)
    assert TOTAL_MASS_3D == pytest.approx(21.0 + 4 * ABDUCTION_LINK_MASS) and TOTAL_MASS == pytest.approx(21.0)
    row = {name: mass for name, _, mass, _ in TABLE3}
    for name in ("head", "trunk", "trunk_hind"):
        assert masses[name] == row[name]
    for leg in LEGS:
        for seg in segment_names(leg):
            assert masses[link_name(leg, seg)] == row[seg]
        assert masses[abduction_link_name(leg)] == ABDUCTION_LINK_MASS


def test_segment_lengths_and_joint_placement_are_table3():
    plant, model, ctx = _plant()
    for leg in LEGS:
        hip = np.array([BODY_LENGTH / 2 if leg.endswith("f") else -BODY_LENGTH / 2, LEG_Y if leg[0] == "l" else -LEG_Y, 0.0])
        # the roll joint and the proximal pitch joint share the hip point: Table 3's lengths are untouched
        roll = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName(abduction_link_name(leg), model)).translation()
        np.testing.assert_allclose(roll, hip, atol=1e-12)
        frames = [plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName(link_name(leg, s), model)).translation()
                  for s in segment_names(leg)]
        np.testing.assert_allclose(frames[0], hip, atol=1e-12)
        foot = foot_positions(plant, ctx, model)[LEGS.index(leg)]
        lengths = np.linalg.norm(np.diff(np.vstack(frames + [foot]), axis=0), axis=1)
        np.testing.assert_allclose(lengths, leg_lengths(leg), atol=1e-12)


def test_positive_abduction_swings_the_foot_to_plus_y():
    plant, model, ctx = _plant()
    length = {leg: sum(leg_lengths(leg)) for leg in LEGS}
    for leg in LEGS:
        q = 0.3
        plant.GetJointByName(f"{leg}_abduction", model).set_angle(ctx, q)
        foot = foot_positions(plant, ctx, model)[LEGS.index(leg)]
        y0 = LEG_Y if leg[0] == "l" else -LEG_Y
        np.testing.assert_allclose(foot[1:], [y0 + length[leg] * np.sin(q), -length[leg] * np.cos(q)], atol=1e-12)
        plant.GetJointByName(f"{leg}_abduction", model).set_angle(ctx, 0.0)


def test_urdf_loads_in_drake_with_the_same_bodies_joints_limits_and_kinematics():
    sdf, sm, sctx = _parsed(MODEL_3D_PATH)
    urdf, um, uctx = _parsed(URDF_3D_PATH)
    bodies = [sdf.get_body(b).name() for b in sdf.GetBodyIndices(sm)]
    assert sorted(bodies) == sorted(urdf.get_body(b).name() for b in urdf.GetBodyIndices(um))
    for name in bodies:
        a, b = sdf.GetBodyByName(name, sm), urdf.GetBodyByName(name, um)
        assert a.default_mass() == b.default_mass()
        np.testing.assert_allclose(a.default_spatial_inertia().CopyToFullMatrix6(),
                                   b.default_spatial_inertia().CopyToFullMatrix6(), atol=1e-15)
        ga = sdf.GetCollisionGeometriesForBody(a)
        assert len(ga) == len(urdf.GetCollisionGeometriesForBody(b))
    sa, ua = _actuators(sdf, sm), _actuators(urdf, um)
    assert [a.name() for a in ua] == [a.name() for a in sa] == list(JOINT_NAMES_3D)
    for a, b in zip(sa, ua):
        ja, jb = a.joint(), b.joint()
        assert a.effort_limit() == b.effort_limit()
        assert (ja.name(), ja.parent_body().name(), ja.child_body().name()) == (jb.name(), jb.parent_body().name(), jb.child_body().name())
        np.testing.assert_array_equal(ja.revolute_axis(), jb.revolute_axis())
        for f in ("position_lower_limits", "position_upper_limits", "velocity_upper_limits"):
            np.testing.assert_array_equal(getattr(ja, f)(), getattr(jb, f)())
    # the same forward kinematics at a non-trivial pose
    for ctx, plant, model in ((sctx, sdf, sm), (uctx, urdf, um)):
        for k, name in enumerate(JOINT_NAMES_3D):
            plant.GetJointByName(name, model).set_angle(ctx, 0.3 * np.sin(1.0 + 2.7 * k))
    for name in bodies:
        np.testing.assert_allclose(sdf.EvalBodyPoseInWorld(sctx, sdf.GetBodyByName(name, sm)).GetAsMatrix4(),
                                   urdf.EvalBodyPoseInWorld(uctx, urdf.GetBodyByName(name, um)).GetAsMatrix4(), atol=1e-12)
    assert sdf.CalcTotalMass(sctx) == pytest.approx(urdf.CalcTotalMass(uctx))


def _contact_data(path):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001), builder)
    Parser(plant).AddModels(str(path))
    plant.Finalize()
    inspector = scene_graph.model_inspector()

    def name(g):
        return plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name() + "/" + inspector.GetName(g).split("::")[-1]

    props = {}
    for g in inspector.GetAllGeometryIds(Role.kProximity):
        p = inspector.GetProximityProperties(g)
        props[name(g)] = (p.GetProperty("material", "point_contact_stiffness"),
                          p.GetProperty("material", "coulomb_friction").static_friction(),
                          p.GetProperty("material", "relaxation_time"))
    candidates = {tuple(sorted((name(a), name(b)))) for a, b in inspector.GetCollisionCandidates()}
    return props, candidates


def test_urdf_keeps_the_contact_properties_and_the_self_collision_filter():
    sdf_props, sdf_pairs = _contact_data(MODEL_3D_PATH)
    urdf_props, urdf_pairs = _contact_data(URDF_3D_PATH)
    assert sdf_props == urdf_props and len(sdf_props) == 4 + 4 + 3  # feet, elbow/knee spheres, trunk halves and head
    assert sdf_pairs == urdf_pairs == set()  # the robot never collides with itself


def test_3d_spec_matches_the_model_and_table3_is_unchanged():
    spec = table3_3d()
    plant, model, ctx = _plant()
    acts = _actuators(plant, model)
    assert spec.actuated_joint_names == tuple(a.name() for a in acts)
    np.testing.assert_array_equal(spec.actuated_effort, [a.effort_limit() for a in acts])
    np.testing.assert_array_equal(spec.actuated_lower, [a.joint().position_lower_limits()[0] for a in acts])
    np.testing.assert_array_equal(spec.actuated_upper, [a.joint().position_upper_limits()[0] for a in acts])
    assert spec.mass == pytest.approx(plant.CalcTotalMass(ctx))
    assert spec.has_abduction and spec.abduction_joint_names == ABDUCTION_JOINT_NAMES
    com = plant.CalcCenterOfMassPositionInWorld(ctx, [model])
    np.testing.assert_allclose(spec.com, com)
    inertia = np.array(spec.inertia)
    np.testing.assert_allclose(inertia, inertia.T)
    assert np.all(np.linalg.eigvalsh(inertia) > 0.0)
    assert spec.joint_names == JOINT_NAMES
    planar = table3()
    assert planar.joint_names == JOINT_NAMES and planar.actuated_joint_names == JOINT_NAMES
    assert not planar.has_abduction and planar.inertia is None and planar.base_joint == "planar_base"
    assert [leg.segments for leg in planar.legs] == [leg.segments for leg in spec.legs]


def _ground(plant):
    props = ProximityProperties()
    props.AddProperty("material", "point_contact_stiffness", 5.0e6)
    props.AddProperty("material", "hunt_crossley_dissipation", 2.0)
    props.AddProperty("material", "relaxation_time", 0.01)
    props.AddProperty("material", "coulomb_friction", CoulombFriction(1.0, 1.0))
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(), HalfSpace(), "ground", props)


def test_standing_pd_hold_on_the_free_base_does_not_fall_after_a_roll_kick():
    # the closed loop's implicit PD (SAP), holding the zero pose of all 16 joints; a roll rate and a
    # sideways velocity at the start that the planar-legged free model could not resist (issue 13)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001, discrete_contact_approximation="sap",
                                                      contact_model="point"), builder)
    model = add_quadruped(plant, "free", abduction=True)
    _ground(plant)
    for i in range(plant.num_actuators()):
        plant.get_joint_actuator(JointActuatorIndex(i)).set_controller_gains(PdControllerGains(p=15000.0, d=2500.0))
    plant.Finalize()
    hold = builder.AddSystem(ConstantVectorSource(np.zeros(2 * len(JOINT_NAMES_3D))))
    builder.Connect(hold.get_output_port(), plant.get_desired_state_input_port(model))
    diagram = builder.Build()
    sim = Simulator(diagram)
    pc = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    trunk = plant.GetBodyByName("trunk", model)
    h = standing_height(plant, pc, model)
    assert h == pytest.approx(0.5 + FOOT_RADIUS)
    plant.SetFreeBodyPose(pc, trunk, RigidTransform([0.0, 0.0, h + 0.005]))
    plant.SetFreeBodySpatialVelocity(pc, trunk, SpatialVelocity([0.5, 0.0, 0.0], [0.0, 0.2, 0.0]))
    sim.AdvanceTo(1.0)
    x_wt = plant.EvalBodyPoseInWorld(pc, trunk)
    rpy = RollPitchYaw(x_wt.rotation()).vector()
    assert np.all(np.abs(rpy) < 0.05), rpy
    assert abs(x_wt.translation()[2] - h) < 0.02
    feet = foot_positions(plant, pc, model)
    assert np.all(np.abs(feet[:, 2] - FOOT_RADIUS) < 0.01)
    contacts = plant.get_contact_results_output_port().Eval(pc)
    touching = set()
    for i in range(contacts.num_point_pair_contacts()):
        info = contacts.point_pair_contact_info(i)
        touching |= {plant.get_body(info.bodyA_index()).name(), plant.get_body(info.bodyB_index()).name()}
    assert touching - {"world"} == {link_name(leg, segment_names(leg)[-1]) for leg in LEGS}
    v = plant.EvalBodySpatialVelocityInWorld(pc, trunk)
    assert np.linalg.norm(v.rotational()) < 0.05 and np.linalg.norm(v.translational()) < 0.05
