"""The whole-body torque mode's pieces (drake_gait.whole_body), without running the closed loop."""

import contextlib
import dataclasses
import math

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from drake_gait.balance import StanceBand, StanceBandGains, StanceGains
from drake_gait.closed_loop import PlantConfig, build_closed_loop, validate_controller
from drake_gait.controllers import WholeBody
from drake_gait.core.params import JOINT_NAMES, LEGS
from drake_gait.model import FOOT_RADIUS, foot_link_names, leg_lengths
from drake_gait.whole_body import WholeBodyBand, WholeBodyBandGains, WholeBodyController, WholeBodyGains, distribute


def test_distribute_meets_the_total_exactly_and_the_moment_as_far_as_the_floors_allow():
    x = np.array([0.38, -0.18, 0.38])  # two front feet and a hind one, lever arms from the COM
    w = np.ones(3)
    level = distribute(x, w, 206.0, 0.0, 30.0)
    assert level.sum() == pytest.approx(206.0)
    assert float(level @ x) == pytest.approx(0.0, abs=0.5)
    nose_up = distribute(x, w, 206.0, 20.0, 30.0)
    assert nose_up.sum() == pytest.approx(206.0)
    assert float(nose_up @ x) == pytest.approx(20.0, abs=0.5)
    # a nose-down moment beyond what positive loads can make: the floors hold, the weight still comes first
    f = distribute(x, w, 206.0, -300.0, 30.0)
    assert f.min() >= 30.0 - 1e-9 and f.sum() == pytest.approx(206.0)
    np.testing.assert_allclose(f[[0, 2]], [30.0, 30.0])


def test_distribute_gives_a_foot_that_has_just_landed_little_of_the_load():
    x = np.array([0.38, 0.38])
    f = distribute(x, np.array([1.0, 0.05]), 200.0, 0.0, 10.0)
    assert f.sum() == pytest.approx(200.0)
    assert f[1] < 0.1 * f[0]
    # floors that exceed the total: shared by weight, never more than asked
    g = distribute(x, np.array([1.0, 1.0]), 50.0, 0.0, 40.0)
    np.testing.assert_allclose(g, [25.0, 25.0])


def test_whole_body_gains_reject_negative_or_non_finite_values():
    with pytest.raises(ValueError, match=r"WholeBodyGains.kp_swing = -1"):
        WholeBodyGains(kp_swing=-1.0).validate()
    with pytest.raises(ValueError, match=r"WholeBodyGains.moment_weight = nan"):
        WholeBodyGains(moment_weight=math.nan).validate()


def test_whole_body_needs_the_planar_base_and_names_its_keys():
    with pytest.raises(ValueError, match=r"PlantConfig.base = 'free' must be 'planar' under controller !WholeBody"):
        validate_controller(WholeBody(), PlantConfig(base="free"))
    with pytest.raises(ValueError, match=r"controller.joints.kd_stance = -2.0 must be a finite number >= 0"):
        validate_controller(WholeBody(joints=WholeBodyGains(kd_stance=-2.0)), PlantConfig())


@pytest.fixture(scope="module")
def loop():
    builder = DiagramBuilder()
    from drake_gait.closed_loop import trajectory_generator
    from drake_gait.core.generator import generate

    gen = trajectory_generator(generate(np.full(10, 1.19)))
    lp = build_closed_loop(builder, PlantConfig(), gen, controller=WholeBody())
    return lp


def test_the_loop_drives_the_actuation_input_and_leaves_the_plant_without_pd(loop):
    assert isinstance(loop.stance_layer, WholeBodyController)
    plant = loop.plant
    for i in range(plant.num_actuators()):
        from pydrake.multibody.tree import JointActuatorIndex

        assert not plant.get_joint_actuator(JointActuatorIndex(i)).has_controller()
    assert loop.stance_layer.HasOutputPort("actuation")


def test_stance_torques_are_minus_j_transpose_f_with_the_plants_own_foot_jacobian(loop):
    """tau = -J^T f: checked against MultibodyPlant's translational Jacobian of the foot's contact point."""
    plant, layer = loop.plant, loop.stance_layer
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    base = plant.GetJointByName("planar_base", loop.model)
    q = plant.GetPositions(ctx)
    jq = [plant.GetJointByName(n, loop.model).position_start() for n in JOINT_NAMES]
    q[jq] = rng.uniform(-0.4, 0.4, 12)
    q[base.position_start() + 1] = 0.45
    q[base.position_start() + 2] = 0.07
    plant.SetPositions(ctx, q)
    x = plant.GetPositionsAndVelocities(ctx)
    forces = np.array([80.0, 120.0, 60.0, 0.0])
    stance = np.array([1.0, 1.0, 1.0, 0.0])
    desired = np.concatenate([x[jq], np.zeros(12)])  # no impedance error: only the force term remains
    tau = layer.torques(desired, forces, stance, x)
    nv = plant.num_velocities()
    jv = [plant.GetJointByName(n, loop.model).velocity_start() for n in JOINT_NAMES]
    for i, (leg, link) in enumerate(zip(LEGS, foot_link_names())):
        body = plant.GetBodyByName(link, loop.model)
        # the foot sphere's centre, l3 below the paw frame's origin (the contact point's lever is the same
        # for a vertical force)
        p = np.array([0.0, 0.0, -leg_lengths(leg)[2]])
        J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, body.body_frame(), p,
                                                    plant.world_frame(), plant.world_frame())
        assert J.shape == (3, nv)
        f_world = np.array([0.0, 0.0, forces[i]]) if stance[i] else np.zeros(3)
        expected = -(J[:, jv[3 * i:3 * i + 3]].T @ f_world)
        np.testing.assert_allclose(tau[3 * i:3 * i + 3], expected, atol=1e-9)
    assert FOOT_RADIUS > 0.0


def test_gallop_schedule_blends_every_float_linearly_in_the_commanded_speed_and_keeps_infinities():
    from drake_gait.balance import blend_gains

    slow = StanceGains(kz=1000.0, k_eff=math.inf)
    band = StanceBand(start=2.8, full=3.2, gains=StanceBandGains(kz=3000.0))
    fast = band.stance(slow)
    assert (fast.kz, fast.k_eff) == (3000.0, math.inf)
    assert band.blend(2.0) == 0.0 and band.blend(3.0) == pytest.approx(0.5)
    assert band.blend(5.0) == 1.0
    mid = blend_gains(slow, fast, band.blend(3.0))
    assert mid.kz == pytest.approx(2000.0)
    assert mid.k_eff == math.inf  # inf + 0.5 (inf - inf) would be nan

    @dataclasses.dataclass
    class Mixed:
        gain: float = 1.0
        kind: str = "slow"

    assert blend_gains(Mixed(), Mixed(3.0, "fast"), 0.5) == Mixed(2.0, "slow")  # non-floats stay the slow set's
    assert blend_gains(slow, fast, 0.0) is slow and blend_gains(slow, fast, 1.0) is fast
    assert blend_gains(slow, None, 0.7) is slow


def test_a_band_sets_only_the_values_it_names():
    base, joints = StanceGains(), WholeBodyGains()
    band = WholeBodyBand(gains=StanceBandGains(kz=5000.0), joints=WholeBodyBandGains(kp_swing=2000.0))
    assert (band.stance(base).kz, band.whole_body(joints).kp_swing) == (5000.0, 2000.0)
    assert band.stance(base).height == base.height and band.whole_body(joints).kd_swing == joints.kd_swing
    assert (base.kz, joints.kp_swing) == (4000.0, 3000.0)  # the base set is untouched
    # a band that names no gains but the sweep leaves one set of gains (and a sweep on its own schedule)
    sweep_only = WholeBodyBand(gains=StanceBandGains(sweep=0.3))
    assert sweep_only.stance(base) is None and sweep_only.whole_body(joints) is None
    assert sweep_only.sweep_at(base, 2.0) == base.sweep and sweep_only.sweep_at(base, 4.0) == pytest.approx(0.3)
    with pytest.raises(ValueError, match=r"controller.bands\[0\].gains.kz = inf must be a finite number >= 0"):
        validate_controller(WholeBody(bands=[WholeBodyBand(gains=StanceBandGains(kz=math.inf))]), PlantConfig())
    with pytest.raises(ValueError, match=r"controller.bands\[0\].joints.kp_swing = -1.0 must be a finite number >= 0"):
        validate_controller(WholeBody(bands=[WholeBodyBand(joints=WholeBodyBandGains(kp_swing=-1.0))]), PlantConfig())


def test_a_gallop_shift_moves_the_stance_feet_toward_the_com_only_at_gallop_speeds():
    from drake_gait.balance import _fk
    from drake_gait.closed_loop import trajectory_generator
    from drake_gait.core.generator import generate

    layers = []
    for gallop in ({}, {"shift": 0.1}, {"shift": 0.1, "shift_hind": 0.5}):
        builder = DiagramBuilder()
        gen = trajectory_generator(generate(np.full(10, 4.0)))
        band = WholeBodyBand(gains=StanceBandGains(sweep=0.34, **gallop))
        layers.append(build_closed_loop(builder, PlantConfig(), gen, controller=WholeBody(bands=[band])))
    plant = layers[0].plant
    x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
    base = plant.GetJointByName("planar_base", layers[0].model)
    x[base.position_start() + 1] = 0.44
    q_paper, qd_paper = np.zeros(12), np.zeros(12)
    stance, phases = np.ones(4), np.full(4, 0.5 * math.pi)  # every foot mid-stance
    mem = np.concatenate([np.ones(4), np.zeros(12), phases, [0.0]])
    feet = {}
    for v in (1.0, 4.0):
        for k, lp in enumerate(layers):
            out, _, _ = lp.stance_layer.compute(q_paper, qd_paper, stance, phases, v, x, mem)
            feet[v, k] = np.array([_fk(*out[3 * i:3 * i + 3], leg_lengths(leg))[0] for i, leg in enumerate(LEGS)])
    np.testing.assert_allclose(feet[1.0, 1], feet[1.0, 0], atol=1e-12)  # below the gallop: unchanged
    # at gallop speed: front feet (LF, RF) 0.1 m back, hind feet (LH, RH) 0.1 m forward, relative to their joints
    np.testing.assert_allclose(feet[4.0, 1] - feet[4.0, 0], [-0.1, 0.1, -0.1, 0.1], atol=2e-3)
    # shift_hind 0.5: the hind feet move half as far
    np.testing.assert_allclose(feet[4.0, 2] - feet[4.0, 0], [-0.1, 0.05, -0.1, 0.05], atol=2e-3)


def test_stance_options_name_their_limits():
    def check(**gains):
        validate_controller(WholeBody(gains=StanceGains(**gains)), PlantConfig())

    with pytest.raises(ValueError, match=r"controller.gains.landing = 1.2 must be in \[0, 1\)"):
        check(landing=1.2)
    with pytest.raises(ValueError, match=r"controller.bands\[0\].full = 2.0 must be > controller.bands\[0\].start = 2.8"):
        validate_controller(WholeBody(bands=[WholeBodyBand(full=2.0)]), PlantConfig())
    with pytest.raises(ValueError, match=r"controller.gains.kz = -1.0 must be a finite number >= 0"):
        check(kz=-1.0)
    with pytest.raises(ValueError, match=r"controller.gains.shift = nan must be a finite number"):
        check(shift=math.nan)
    with pytest.raises(ValueError, match=r"controller.gains.height = 0.0 must be > 0 m"):
        check(height=0.0)
    check(pitch=-0.05)  # a pitch target may be nose down
    with pytest.raises(ValueError, match=r"controller.gains.pitch = 0.5 must be within \+-0.3 rad"):
        check(pitch=0.5)
    with pytest.raises(ValueError, match=r"controller.bands\[0\].gains.pitch = 0.5 must be within"):
        validate_controller(WholeBody(bands=[WholeBodyBand(gains=StanceBandGains(pitch=0.5))]), PlantConfig())
    with pytest.raises(ValueError, match=r"controller.bands\[0\].gains.shift_hind = -1.0 must be a finite number >= 0"):
        validate_controller(WholeBody(bands=[WholeBodyBand(gains=StanceBandGains(shift_hind=-1.0))]), PlantConfig())
    with pytest.raises(ValueError, match=r"WholeBodyGains.paw_fold = 2.0 must be in \[0, 1\]"):
        WholeBodyGains(paw_fold=2.0).validate()


def test_landing_blend_brings_the_swing_foot_to_the_ground_at_rest_in_the_world():
    """At the end of the swing the paper's path still moves the foot over the ground; the landing
    blend (StanceGains.landing) meets the ground at the planned touchdown point with zero world velocity."""
    from drake_gait.balance import _fk
    from drake_gait.closed_loop import trajectory_generator
    from drake_gait.core.generator import generate

    v = 1.19
    traj = generate(np.full(2000, v))
    k = int(np.flatnonzero(traj.phases[:, 0] > 1.995 * math.pi)[0])  # LF at the very end of its swing
    results = {}
    for landing in (0.0, 0.1):
        builder = DiagramBuilder()
        # (no catch-up: the rate references are then the path's own, not a pull toward the measured joints)
        cfg = WholeBody(gains=StanceGains(landing=landing, catch_up=0.0))
        lp = build_closed_loop(builder, PlantConfig(), trajectory_generator(traj), controller=cfg)
        plant, layer = lp.plant, lp.stance_layer
        x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
        base = plant.GetJointByName("planar_base", lp.model)
        nq = plant.num_positions()
        x[base.position_start() + 1] = 0.44
        vx = 0.7
        x[nq + base.velocity_start()] = vx
        stance = traj.stance[k].astype(float)
        mem = np.concatenate([stance, np.zeros(12), traj.phases[k - 1], [0.0]])
        out, _, _ = layer.compute(traj.q[k], traj.qdot[k], stance, traj.phases[k], v, x, mem)
        q, qd = out[:3], out[12:15]
        fx, fz = _fk(*q, leg_lengths("lf"))
        eps = 1e-7  # the foot's trunk-frame velocity from the joint rates (finite-difference Jacobian of _fk)
        vfoot = (np.array(_fk(*(q + eps * qd), leg_lengths("lf"))) - np.array(_fk(*q, leg_lengths("lf")))) / eps
        results[landing] = (0.44 + fz, vx + vfoot[0])  # foot height and world forward speed (trunk level)
    height, speed = results[0.1]  # measured 0.0212 m, -0.007 m/s (without the blend: -0.34 m/s)
    assert height == pytest.approx(FOOT_RADIUS, abs=0.003)  # (the clearance floor is 1.3 mm here)
    assert abs(speed) < 0.2, results
    assert abs(results[0.0][1]) > 0.3, results  # without it the foot still moves over the ground


def _stance_configuration(loop, pitch):
    """A plant context with the legs where the layer puts stance feet (front and back of the sweep,
    mid-stance) at the trunk ``pitch``; returns (context, state vector, joint position indices)."""
    from drake_gait.core.generator import generate

    plant, layer = loop.plant, loop.stance_layer
    ctx = plant.CreateDefaultContext()
    base = plant.GetJointByName("planar_base", loop.model)
    q = plant.GetPositions(ctx)
    jq = [plant.GetJointByName(n, loop.model).position_start() for n in JOINT_NAMES]
    ref = generate(np.full(2, 1.19))
    pose, height = layer.initial_pose(ref.q[0], ref.qdot[0], np.ones(4), np.array([0.1, 0.5, 0.9, 0.3]) * math.pi, 1.19)
    q[jq] = pose
    q[base.position_start() + 1] = height
    q[base.position_start() + 2] = pitch
    plant.SetPositions(ctx, q)
    return ctx, plant.GetPositionsAndVelocities(ctx), jq


def _task_wrenches(loop, ctx, tau):
    """Per leg, the task wrench (world x force, world z force, paw moment) whose MultibodyPlant foot
    Jacobian transpose gives the leg's torques ``tau``."""
    plant = loop.plant
    jv = [plant.GetJointByName(n, loop.model).velocity_start() for n in JOINT_NAMES]
    out = []
    for i, link in enumerate(foot_link_names()):
        body = plant.GetBodyByName(link, loop.model)
        p = np.array([0.0, 0.0, -leg_lengths(LEGS[i])[2]])
        jt = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, body.body_frame(), p,
                                                     plant.world_frame(), plant.world_frame())
        jw = plant.CalcJacobianAngularVelocity(ctx, JacobianWrtVariable.kV, body.body_frame(), plant.world_frame(),
                                               plant.world_frame())
        cols = jv[3 * i:3 * i + 3]
        task = np.vstack([jt[0, cols], jt[2, cols], jw[1, cols]])  # world x, world z, pitch of the paw
        out.append(np.linalg.solve(task.T, tau[3 * i:3 * i + 3]))
    return out


@contextlib.contextmanager
def _whole_body(layer, **changes):
    """The layer with these WholeBodyGains changes (no band) inside the block, the defaults after."""
    layer._wb = dataclasses.replace(WholeBodyGains(), **changes)
    layer._wb_schedule = type(layer._wb_schedule)(layer._wb, None, layer.band.blend)
    try:
        yield layer
    finally:
        layer._wb = WholeBodyGains()
        layer._wb_schedule = type(layer._wb_schedule)(layer._wb, None, layer.band.blend)


def test_vertical_impedance_scales_only_the_vertical_force_the_stance_impedance_makes(loop):
    """With ``vertical_impedance`` = v the stance legs' torques are the impedance's fore-aft force and paw
    moment as they are, its world-vertical force times v, and -J^T f: checked in the task wrench of
    MultibodyPlant's own foot Jacobian (translational x, z and the paw's angular rate)."""
    layer = loop.stance_layer
    rng = np.random.default_rng(5)
    ctx, x, jq = _stance_configuration(loop, -0.05)
    forces = np.array([70.0, 0.0, 90.0, 40.0])
    stance = np.array([1.0, 0.0, 1.0, 1.0])
    desired = np.concatenate([x[jq] + rng.normal(0.0, 0.05, 12), rng.normal(0.0, 0.5, 12)])
    full = _task_wrenches(loop, ctx, layer.torques(desired, forces, stance, x))
    impedance = _task_wrenches(loop, ctx, layer.torques(desired, np.zeros(4), stance, x))
    for v in (0.0, 0.4):
        with _whole_body(layer, vertical_impedance=v):
            got = _task_wrenches(loop, ctx, layer.torques(desired, forces, stance, x))
        for i in range(4):
            if not stance[i]:
                np.testing.assert_allclose(got[i], full[i], atol=1e-9)  # a swing leg keeps its whole impedance
                continue
            # (the inverse's damping of 1e-4 m^2 leaves a few per cent of the impedance's vertical force)
            removed = abs((1.0 - v) * impedance[i][1])
            np.testing.assert_allclose(got[i][[0, 2]], impedance[i][[0, 2]], rtol=0.01, atol=0.05)
            assert abs(got[i][1] - (v * impedance[i][1] - forces[i])) <= 0.05 * removed + 0.1
    with pytest.raises(ValueError, match=r"WholeBodyGains.vertical_impedance = 1.5 must be in \[0, 1\]"):
        WholeBodyGains(vertical_impedance=1.5).validate()


def test_foot_height_sensor_reads_the_foot_spheres_lowest_points(loop):
    """FootHeightSensor against the model's own foot-sphere centres (drake_gait.model.foot_positions)."""
    from drake_gait.model import foot_positions

    plant = loop.plant
    sensor = loop.foot_height
    diagram_ctx = plant.CreateDefaultContext()
    q = plant.GetPositions(diagram_ctx)
    base = plant.GetJointByName("planar_base", loop.model)
    q[base.position_start() + 1] = 0.47
    q[base.position_start() + 2] = 0.1
    plant.SetPositions(diagram_ctx, q)
    poses = plant.get_body_poses_output_port().Eval(diagram_ctx)
    ctx = sensor.CreateDefaultContext()
    sensor.get_input_port(0).FixValue(ctx, poses)
    got = sensor.get_output_port().Eval(ctx)
    np.testing.assert_allclose(got, foot_positions(plant, diagram_ctx, loop.model)[:, 2] - FOOT_RADIUS, atol=1e-12)
    assert got[0] > got[1]  # nose up: the front feet higher


def test_traction_is_minus_j_transpose_of_a_world_fore_aft_force(loop):
    """The fore-aft force ``traction`` (world x) of a stance foot enters the torques as -J^T f with
    MultibodyPlant's own foot Jacobian: the task wrench's x force moves by exactly -traction, its
    vertical force and paw moment stay; a swing leg ignores it."""
    layer = loop.stance_layer
    ctx, x, jq = _stance_configuration(loop, 0.08)
    desired = np.concatenate([x[jq] + 0.02, np.zeros(12)])
    forces = np.array([80.0, 50.0, 0.0, 60.0])
    stance = np.array([1.0, 1.0, 0.0, 1.0])
    traction = np.array([-25.0, 18.0, 40.0, 7.0])
    without = layer.torques(desired, forces, stance, x)
    with_t = layer.torques(desired, forces, stance, x, traction=traction)
    for i, dw in enumerate(_task_wrenches(loop, ctx, with_t - without)):
        expected = [-traction[i], 0.0, 0.0] if stance[i] else [0.0, 0.0, 0.0]
        np.testing.assert_allclose(dw, expected, atol=1e-9)


def test_fore_aft_forces_make_the_pitch_moment_the_vertical_split_leaves_within_the_friction_budget(loop):
    """``traction_moment`` = a: the fore-aft forces make a times the moment the vertical forces leave
    unmade (a fore-aft force F_x at the ground makes height * F_x about the COM, nose up positive),
    shared by the feet's weights, each within ``traction_limit`` of its vertical force; 0 makes none.
    A lone front foot ahead of the COM (its vertical force lifts the nose) brakes, a lone hind foot pushes."""
    layer = loop.stance_layer
    h = 0.45

    def at(a, limit, x_feet, w, f, my):
        with _whole_body(layer, traction_moment=a, traction_limit=limit):
            return layer._fore_aft(np.array(x_feet), np.array(w), np.array(f), my, h, 1.0)

    np.testing.assert_array_equal(at(0.0, 0.4, [0.38], [1.0], [200.0], 0.0), [0.0])
    front = at(1.0, 1.0, [0.38], [1.0], [200.0], 0.0)
    assert front[0] < 0.0
    assert 0.38 * 200.0 + h * front[0] == pytest.approx(0.0, abs=1e-9)
    hind = at(1.0, 1.0, [-0.22], [1.0], [200.0], 0.0)
    assert hind[0] > 0.0
    assert -0.22 * 200.0 + h * hind[0] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(at(1.0, 0.4, [0.38], [1.0], [200.0], 0.0), [-80.0])  # the friction budget
    x_feet, w, f, my = [0.30, -0.25], [1.0, 0.5], [120.0, 100.0], 10.0
    fx = at(0.5, 1.0, x_feet, w, f, my)
    residual = my - float(np.dot(x_feet, f))
    assert h * fx.sum() == pytest.approx(0.5 * residual, rel=1e-12)
    assert fx[0] / fx[1] == pytest.approx(2.0, rel=1e-12)  # in proportion to the weights
    with pytest.raises(ValueError, match=r"WholeBodyGains.traction_moment = 1.2 must be in \[0, 1\]"):
        WholeBodyGains(traction_moment=1.2).validate()
    with pytest.raises(ValueError, match=r"WholeBodyGains.traction_limit = -0.1 must be a finite number >= 0"):
        WholeBodyGains(traction_limit=-0.1).validate()


def test_fold_paw_reaches_the_foot_point_with_the_knee_at_its_bound():
    from drake_gait.balance import _fk, _fold_paw, _ik, joint_limits
    from drake_gait.robots import table3

    lengths = leg_lengths("lh")
    lo, hi = joint_limits(table3())[4]  # LH knee
    x, z, a3 = -0.05, -0.30, 0.1
    assert _ik(x, z, a3, lengths, False)[1] > hi  # the paw's angle kept, the knee passes its limit
    a3_fold = _fold_paw(x, z, a3, lengths, hi)
    q = _ik(x, z, a3_fold, lengths, False)[:3]
    assert q[1] == pytest.approx(hi, abs=1e-9)
    assert np.allclose(_fk(*q, lengths), (x, z), atol=1e-9)
    assert _fold_paw(0.0, -0.01, a3, lengths, hi) is None  # no paw angle puts the hock that far out


def test_paw_fold_keeps_a_swing_foot_above_its_clearance_where_the_knee_limit_would_clip_it():
    """A hind swing that starts far ahead of the paper's path (its lift-off point near the COM, as the
    gallop's sweep shift puts it) asks the knee past its limit; clipped, the foot drops to the ground
    mid-swing (finding 22), with the paw turned it stays above the clearance."""
    from drake_gait.balance import _fk, joint_limits
    from drake_gait.closed_loop import trajectory_generator
    from drake_gait.core.generator import generate
    from drake_gait.robots import table3

    v, i, z, clearance = 3.3, 1, 0.40, 0.045
    traj = generate(np.full(3000, v))
    k = int(np.flatnonzero(traj.phases[:, i] > 1.4 * math.pi)[0])  # LH 40 % into its swing
    heights, knees = {}, {}
    for fold in (0.0, 1.0):
        cfg = WholeBody(gains=StanceGains(clearance=clearance), joints=WholeBodyGains(paw_fold=fold))
        lp = build_closed_loop(DiagramBuilder(), PlantConfig(), trajectory_generator(traj), controller=cfg)
        plant = lp.plant
        x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
        x[plant.GetJointByName("planar_base", lp.model).position_start() + 1] = z
        stance = traj.stance[k].astype(float)
        mem = np.concatenate([stance, np.zeros(12), traj.phases[k - 1], [0.0]])
        mem[8 + 2 * i] = 0.39  # its lift-off point 0.39 m ahead of the paper's
        out, _, _ = lp.stance_layer.compute(traj.q[k], traj.qdot[k], stance, traj.phases[k], v, x, mem)
        q = out[3 * i:3 * i + 3]
        heights[fold] = z + _fk(*q, leg_lengths("lh"))[1] - FOOT_RADIUS  # trunk level
        knees[fold] = q[1]
    hi = joint_limits(table3())[3 * i + 1][1]
    # measured 3.7 mm clipped, 57.5 mm with the paw turned (the hock then at its own limit)
    assert heights[0.0] < 0.5 * clearance and knees[0.0] == pytest.approx(hi)
    assert heights[1.0] >= clearance and knees[1.0] <= hi + 1e-9, heights


def test_the_layer_and_the_sensors_read_the_robot_spec(loop):
    """The robot is data: a spec with another foot radius, mass or centre of mass changes what the sensors
    and the layer compute by exactly that much, and the builder refuses a spec it has no model for."""
    from drake_gait.balance import GRAVITY, StanceLayer
    from drake_gait.closed_loop import FootHeightSensor
    from drake_gait.robots import table3

    plant, model, spec = loop.plant, loop.model, table3()
    ctx = plant.CreateDefaultContext()
    poses = plant.get_body_poses_output_port().Eval(ctx)
    heights = []
    for radius in (spec.foot_radius, spec.foot_radius + 0.01):
        sensor = FootHeightSensor(plant, model, dataclasses.replace(spec, foot_radius=radius))
        sctx = sensor.CreateDefaultContext()
        sensor.get_input_port(0).FixValue(sctx, poses)
        heights.append(sensor.get_output_port(0).Eval(sctx))
    np.testing.assert_allclose(heights[0] - heights[1], 0.01, atol=1e-12)

    x = plant.GetPositionsAndVelocities(ctx)
    base = plant.GetJointByName(spec.base_joint, model)
    x[base.position_start() + 1] = StanceGains().height  # at the height target, level, at rest: weight only
    stance, phases = np.ones(4), np.full(4, 0.5 * math.pi)
    mem = np.concatenate([np.ones(4), np.zeros(12), phases, [0.0]])
    totals = {}
    for mass in (spec.mass, spec.mass + 9.0):
        layer = StanceLayer(plant, model, robot=dataclasses.replace(spec, mass=mass))
        _, forces, _ = layer.compute(np.zeros(12), np.zeros(12), stance, phases, 1.0, x, mem)
        totals[mass] = forces.sum()
    assert totals[spec.mass] == pytest.approx(spec.mass * GRAVITY)
    assert totals[spec.mass + 9.0] - totals[spec.mass] == pytest.approx(9.0 * GRAVITY)

    with pytest.raises(ValueError, match=r"robot = 'table3' must be one of drake_gait.robots.ROBOTS \(table3\) as it stands"):
        build_closed_loop(DiagramBuilder(), PlantConfig(), robot=dataclasses.replace(spec, foot_radius=0.05))
