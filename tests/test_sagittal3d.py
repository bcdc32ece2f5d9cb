"""The planar stack on the free-floating 3-D robot (drake_gait.control.sagittal3d; issue 13): the heading frame, the
projection of the 3-D state onto the planar model's, the frontal balance's torques and their signs, its config's
errors, and a short closed loop."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant

from drake_gait.control.sagittal3d import FrontalBalance, FrontalGains, SagittalProjection, heading_frame_state
from drake_gait.core.params import JOINT_NAMES
from drake_gait.model import ABDUCTION_JOINT_NAMES, add_quadruped, foot_positions, set_leg_positions
from drake_gait.scenario import ScenarioError, parse_scenario

#: the frontal balance without its five defaults-on options (the upright-rod stance, no integral, no blend, no yaw
#: feedforward), so that a test of one term sees that term alone
ROD = dict(lean_compensation=False, stance_friction=0.0, lateral_integral=0.0, swing_blend=0.0, yaw_feedforward=False)


def _rod(**values) -> FrontalGains:
    return FrontalGains(**{**ROD, **values})


def _plants():
    p3 = MultibodyPlant(0.001)
    m3 = add_quadruped(p3, "free", abduction=True)
    p3.Finalize()
    p2 = MultibodyPlant(0.001)
    m2 = add_quadruped(p2, "planar")
    p2.Finalize()
    return p3, m3, p2, m2


def _quat(rpy):
    return RollPitchYaw(*rpy).ToQuaternion().wxyz()


def test_heading_frame_of_a_level_trunk_and_of_a_nose_up_yawed_one():
    (r, p, y), w, v = heading_frame_state([1, 0, 0, 0], [0, 0, 0.5], [0, 0, 0], [1.0, 0.0, 0.0])
    assert (r, p, y) == (0.0, 0.0, 0.0) and v == (1.0, 0.0, 0.0)
    # nose up by 0.2 rad is a rotation of -0.2 about +y; yawed 0.5 rad, moving along the heading
    (r, p, y), w, v = heading_frame_state(_quat([0.0, -0.2, 0.5]), [0, 0, 0.5], [0, 0, 0.3],
                                          [2.0 * math.cos(0.5), 2.0 * math.sin(0.5), 0.1])
    assert r == pytest.approx(0.0, abs=1e-12) and p == pytest.approx(0.2) and y == pytest.approx(0.5)
    assert v == pytest.approx((2.0, 0.0, 0.1)) and w[2] == pytest.approx(0.3)
    # a pitch rate about the heading's -y (nose coming up)
    _, w, _ = heading_frame_state(_quat([0.0, 0.0, 0.5]), [0, 0, 0.5], [math.sin(0.5), -math.cos(0.5), 0.0], [0, 0, 0])
    assert w == pytest.approx((0.0, 1.0, 0.0))


def test_the_projection_is_the_planar_models_state_with_the_same_feet():
    p3, m3, p2, m2 = _plants()
    c3, c2 = p3.CreateDefaultContext(), p2.CreateDefaultContext()
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.4, 0.4, 12)
    qd = rng.uniform(-2, 2, 12)
    for plant, ctx, model in ((p3, c3, m3), (p2, c2, m2)):
        set_leg_positions(plant, ctx, model, q)
        for name, rate in zip(JOINT_NAMES, qd):
            plant.GetJointByName(name, model).set_angular_rate(ctx, float(rate))
    p3.SetFreeBodyPose(c3, p3.GetBodyByName("trunk", m3), RigidTransform(RollPitchYaw(0.0, -0.15, 0.0), [1.2, 0.0, 0.45]))
    p3.SetFreeBodySpatialVelocity(c3, p3.GetBodyByName("trunk", m3),
                                  SpatialVelocity(np.array([0.0, -0.7, 0.0]), np.array([1.5, 0.0, -0.2])))
    base = p2.GetJointByName("planar_base", m2)
    base.set_translation(c2, [1.2, 0.45])
    base.set_rotation(c2, 0.15)
    base.set_translational_velocity(c2, [1.5, -0.2])
    base.set_angular_velocity(c2, 0.7)
    proj = SagittalProjection(p3, m3, p2, m2, JOINT_NAMES)
    x2 = proj.project(p3.GetPositionsAndVelocities(c3))
    np.testing.assert_allclose(x2, p2.GetPositionsAndVelocities(c2), atol=1e-12)
    f3, f2 = foot_positions(p3, c3, m3), foot_positions(p2, c2, m2)
    np.testing.assert_allclose(f3[:, [0, 2]], f2[:, [0, 2]], atol=1e-12)


def _balance(gains=None):
    p3, m3, _, _ = _plants()
    return p3, m3, FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, gains or _rod(), 0.47)


def _state(p3, m3, rpy=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0), v=(0.0, 0.0, 0.0), ab=(0.0, 0.0, 0.0, 0.0)):
    ctx = p3.CreateDefaultContext()
    p3.SetFreeBodyPose(ctx, p3.GetBodyByName("trunk", m3), RigidTransform(RollPitchYaw(*rpy), [0.0, 0.0, 0.47]))
    p3.SetFreeBodySpatialVelocity(ctx, p3.GetBodyByName("trunk", m3), SpatialVelocity(np.array(w), np.array(v)))
    for name, a in zip(ABDUCTION_JOINT_NAMES, ab):
        p3.GetJointByName(name, m3).set_angle(ctx, a)
    return p3.GetPositionsAndVelocities(ctx)


def test_frontal_balance_rights_a_rolled_trunk_and_holds_the_heading():
    p3, m3, fb = _balance()
    down = [1, 1, 1, 1]
    assert np.allclose(fb.torques(_state(p3, m3), down, 0.0), 0.0)
    # rolled left side up, legs upright in the world (q = -roll): the stance legs turn the trunk back (their
    # torques' reaction on it is -sum tau), the lateral hold adds nothing
    tau = fb.torques(_state(p3, m3, rpy=(0.1, 0.0, 0.0), ab=(-0.1,) * 4), down, 0.0)
    assert tau.sum() == pytest.approx(fb._k_roll * 0.1, rel=1e-9)
    # yawed right of the command (yaw -0.1): the front feet push left, the hind right (tau = -L f_y), a turn left
    tau = fb.torques(_state(p3, m3, rpy=(0.0, 0.0, -0.1)), down, 0.0)
    front, hind = tau[[0, 2]], tau[[1, 3]]
    assert np.all(front < 0) and np.all(hind > 0) and tau.sum() == pytest.approx(0.0, abs=1e-9)
    # the trunk slid right of its feet (legs tilted left under it): the feet push it back left (tau < 0)
    tau = fb.torques(_state(p3, m3, ab=(0.1,) * 4), down, 0.0)
    assert np.all(tau < 0)
    # a swing leg steps across toward a sideways motion
    lf_swing = [0, 1, 1, 1]
    tau = fb.torques(_state(p3, m3, v=(0.0, -0.5, 0.0)), lf_swing, 0.0)
    assert tau[0] < 0  # to the right, with the motion
    assert fb.roll_inertia > 0 and fb.yaw_inertia > 0 and fb.mass == pytest.approx(21.4, rel=1e-6)


def test_a_swing_leg_held_to_the_trunk_does_not_turn_against_its_roll():
    # all four feet up (a flight), the trunk rolled left side up, the legs at the trunk's angle (q = 0)
    flight = [0, 0, 0, 0]
    p3, m3, upright = _balance(_rod(swing_upright=1.0))
    x = _state(p3, m3, rpy=(0.1, 0.0, 0.0))
    # upright in the world: every leg turns to -roll, and their reaction drives the trunk's roll on (-sum tau > 0)
    tau = upright.torques(x, flight, 0.0)
    assert np.all(tau < 0)
    p3, m3, held = _balance()  # (the default)
    np.testing.assert_allclose(held.torques(x, flight, 0.0), 0.0, atol=1e-9)


@pytest.mark.parametrize("key, value, needle", [
    ("roll_frequency", 0.0, "controller.frontal.roll_frequency = 0.0 is invalid: must be in (0, 50] Hz"),
    ("narrow", 1.5, "controller.frontal.narrow = 1.5 is invalid: must be in [0, 1]"),
    ("lateral_force", float("nan"), "controller.frontal.lateral_force = nan"),
])
def test_frontal_gains_out_of_range_are_one_line_errors(key, value, needle):
    with pytest.raises(ValueError) as err:
        FrontalGains(**{key: value}).validate("controller.frontal")
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_a_3d_scenario_selects_the_planar_stack_and_its_errors_name_the_key():
    text = ("profile: constant:2.69\nduration: 1.0\nrobot: table3_3d\nplant:\n  base: free\ncontroller: !Stack3d\n"
            "  sagittal:\n    dynamic_plan: {enabled: true}\n    receding: {enabled: true}\n")
    loaded = parse_scenario(text, "s.yaml")
    c = loaded.scenario.controller
    assert c.sagittal.receding.enabled and c.frontal == FrontalGains()
    with pytest.raises(ScenarioError, match="frontal.narrow"):
        parse_scenario(text + "  frontal: {narrow: 2.0}\n", "s.yaml")
    with pytest.raises(ScenarioError, match="receding"):
        parse_scenario(text.replace("dynamic_plan: {enabled: true}", "dynamic_plan: {enabled: false}"), "s.yaml")


TROT_3D = """description: a short trot, 3-D robot, the planar receding stack (test)
profile: constant:2.69
duration: 0.8
generator: python
params:
  stance_stride: 0.28
robot: table3_3d
plant:
  base: free
controller: !Stack3d
  sagittal:
    dynamic_plan: {enabled: true, speed_reference: 2.0, compliant_ground: true}
    receding: {enabled: true, lift_resolve: 0.002, swing_frequency: 12.0, every: 2}
meshcat:
  record: false
"""


def test_the_planar_stack_trots_the_free_3d_robot():
    from drake_gait.report import compute_metrics
    from drake_gait.run import simulate

    run = simulate(parse_scenario(TROT_3D, "trot_receding_3d.yaml"), record=False)
    m = compute_metrics(run)
    print(f"0.8 s trot, 3-D: fall {m['fall_time']}, distance {m['distance_m']:.2f} m, agreement "
          f"{m['contact_agreement']['per_foot']}, joints {m['joint_rms_error_rad']['overall']:.3f}, attitude "
          f"{ {k: round(v['max_abs'], 3) for k, v in m['three_d']['attitude_rad'].items()} }")
    assert not m["fell"] and run.sim_time == pytest.approx(0.8)
    att = m["three_d"]["attitude_rad"]
    # (roll 0.042 with the swing legs held to the trunk; 0.098 with them upright in the world)
    assert att["roll"]["max_abs"] < 0.1 and att["yaw"]["max_abs"] < 0.1
    assert m["joint_rms_error_rad"]["overall"] < 0.2
    assert m["mean_speed_mps"]["overall"]["ratio"] > 0.8
    assert abs(m["three_d"]["lateral_drift"]["lateral_m"]) < 0.1
    # the window's solves are counted, the ab/adduction torques logged
    assert m["three_d"]["mpc"]["solves"] >= 20
    assert run.extras["abduction_torque"].shape[1] == 4 and np.abs(run.extras["abduction_torque"]).max() > 0.0


def test_lean_compensation_carries_a_leaning_legs_planned_load_through_its_hip_roll():
    from drake_gait.control.leg3d import stance_torques
    from drake_gait.control.stack3d import quat_to_rotation
    from drake_gait.robots.table3 import table3_3d

    p3, m3, _, _ = _plants()
    spec = table3_3d()
    fb = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(lean_compensation=True), 0.47, legs=spec.legs)
    rod = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(), 0.47)
    x = _state(p3, m3, rpy=(0.0, 0.0, 0.3), ab=(0.1, 0.1, -0.05, -0.05))
    down = [1, 1, 1, 1]
    loads = np.array([10.0, 60.0] * 4)  # (fx, fz) per leg, heading frame
    with_loads = fb.torques(x, down, 0.0, forces=loads)
    bare = fb.torques(x, down, 0.0, forces=np.zeros(8))
    rot = quat_to_rotation(x[:4])
    c, s = np.cos(0.3), np.sin(0.3)
    for i, leg in enumerate(spec.legs):
        # the load's share of the hip roll is -J^T f of the planned force turned to the world by the heading
        carried = stance_torques(leg, x[fb._leg_q[i]], np.array([c * 10.0, s * 10.0, 60.0]), rot)[0]
        assert with_loads[i] - bare[i] == pytest.approx(carried, abs=1e-9)
        assert abs(carried) > 1.0  # a 0.05-0.1 rad lean under 60 N
    # with no load planned the lateral forces are the rod's, but at the leg's own length, not the standing height
    lever = 0.5 * np.cos(0.1)  # the straight leg's depth below its hip (0.5 m; the rod assumes 0.47)
    assert np.all(np.sign(bare) == np.sign(rod.torques(x, down, 0.0)))
    np.testing.assert_allclose(bare, rod.torques(x, down, 0.0) * lever / 0.47, rtol=0.1)
    with pytest.raises(ValueError, match=r"controller.frontal.stance_friction = 0.5 needs controller.frontal.lean_compensation"):
        FrontalGains(stance_friction=0.5, lean_compensation=False, yaw_feedforward=False).validate("controller.frontal")
    with pytest.raises(ValueError, match="lean_compensation needs the legs"):
        FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(lean_compensation=True), 0.47)


def test_stance_friction_bounds_a_foots_lateral_force_by_its_planned_load():
    from drake_gait.control.leg3d import stance_torques
    from drake_gait.control.stack3d import quat_to_rotation
    from drake_gait.robots.table3 import table3_3d

    p3, m3, _, _ = _plants()
    spec = table3_3d()
    gains = _rod(lean_compensation=True, stance_friction=0.5, stance_damping=0.0)
    fb = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, gains, 0.47, legs=spec.legs)
    x = _state(p3, m3, rpy=(0.0, 0.0, -1.0))  # far right of the heading: the hold asks more than the feet hold
    loads = np.array([0.0, 20.0, 0.0, 200.0] * 2)
    tau = fb.torques(x, [1, 1, 1, 1], 0.0, forces=loads)
    rot = quat_to_rotation(x[:4])
    c, s = np.cos(-1.0), np.sin(-1.0)
    for i, leg in enumerate(spec.legs):
        fz = loads[2 * i + 1]
        # turning left: the front feet push left, the hind right, each at half its planned load
        lateral = 0.5 * fz * (1.0 if fb._x[i] > 0 else -1.0)
        f = np.array([-s * lateral, c * lateral, fz])
        assert tau[i] == pytest.approx(stance_torques(leg, x[fb._leg_q[i]], f, rot)[0], abs=1e-9)
    # without it the same hold is bounded by lateral_force of the weight, shared
    unbounded = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(lean_compensation=True, stance_damping=0.0),
                               0.47, legs=spec.legs).torques(x, [1, 1, 1, 1], 0.0, forces=loads)
    assert not np.allclose(unbounded, tau)


def test_yaw_feedforward_cancels_the_planned_forward_forces_yaw_moment():
    from drake_gait.control.leg3d import stance_torques
    from drake_gait.control.stack3d import quat_to_rotation
    from drake_gait.robots.table3 import table3_3d

    p3, m3, _, _ = _plants()
    spec = table3_3d()
    plain = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(lean_compensation=True, stance_damping=0.0), 0.47,
                           legs=spec.legs)
    ff = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(lean_compensation=True, stance_damping=0.0,
                                                            yaw_feedforward=True), 0.47, legs=spec.legs)
    x = _state(p3, m3)
    loads = np.array([0.0, 50.0, 0.0, 50.0, 100.0, 50.0, 0.0, 50.0])  # RF pushes forward on the right of the trunk
    extra = ff.torques(x, [1, 1, 1, 1], 0.0, forces=loads) - plain.torques(x, [1, 1, 1, 1], 0.0, forces=loads)
    m_z = ff._y[2] * 100.0  # < 0: the hold turns right against RF's turn to the left
    xx = sum(v * v for v in ff._x)
    rot = quat_to_rotation(x[:4])
    for i, leg in enumerate(spec.legs):
        f = np.array([0.0, ff._x[i] * m_z / xx, 0.0])
        assert extra[i] == pytest.approx(stance_torques(leg, x[ff._leg_q[i]], f, rot)[0], abs=1e-9)
    assert m_z < 0 and np.abs(extra).max() > 0.1
    with pytest.raises(ValueError, match="yaw_feedforward = true needs controller.frontal.lean_compensation"):
        FrontalGains(yaw_feedforward=True, lean_compensation=False, stance_friction=0.0).validate("controller.frontal")


def test_one_sided_shares_are_the_coming_stances_share_without_a_foot_of_the_other_side():
    from drake_gait.control.sagittal3d import one_sided_shares

    # LF LH RF RH, left +: a diagonal, a flight, RF alone, LH alone then with RF, the diagonal again
    stance = np.array([[1, 0, 0, 1], [1, 0, 0, 1], [0, 0, 0, 0], [0, 0, 1, 0], [0, 0, 1, 0], [0, 1, 0, 0],
                       [0, 1, 1, 0], [1, 0, 0, 1]], dtype=bool)
    shares = one_sided_shares(stance, [0.13, 0.13, -0.13, -0.13])
    np.testing.assert_allclose(shares[:, 2], [1, 1, 1, 0, 0, 0, 0, 0])  # RF: alone in its first stance; then with LH
    np.testing.assert_allclose(shares[:, 1], [0.5] * 5 + [0, 0, 0])  # LH: half its stance alone
    np.testing.assert_allclose(shares[:, [0, 3]], 0.0)  # the diagonals span both sides (and after the last: 0)
    # alone: the same where a leg is the only one down; a lateral pair (LF with LH) is one-sided but not single
    np.testing.assert_allclose(one_sided_shares(stance, [0.13, 0.13, -0.13, -0.13], alone=True), shares)
    pair = np.array([[0, 0, 1, 1], [1, 1, 0, 0], [1, 1, 0, 0]], dtype=bool)
    np.testing.assert_allclose(one_sided_shares(pair, [0.13, 0.13, -0.13, -0.13])[0, :2], [1, 1])
    np.testing.assert_allclose(one_sided_shares(pair, [0.13, 0.13, -0.13, -0.13], alone=True)[0, :2], [0, 0])


def test_one_sided_step_puts_a_single_supports_swing_foot_under_the_trunk():
    p3, m3, _, _ = _plants()
    # RF swings now (t = 0) and lands alone; LF lands with RH
    stance = np.array([[0, 1, 0, 1], [0, 0, 1, 0], [1, 0, 0, 1]], dtype=bool)
    gains = _rod(one_sided_step=True, lateral_gain=0.0, yaw_step=0.0)
    fb = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, gains, 0.47, schedule=(0.01, stance))
    plain = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(lateral_gain=0.0, yaw_step=0.0), 0.47)
    x = _state(p3, m3)
    tau = fb.torques(x, stance[0], 0.0, time=0.0)
    # RF (hip on the right) turns its foot left by asin(y / L), to the mid-line; LF stays under its hip
    y_rf = fb._y[2]
    assert y_rf < 0 and tau[2] == pytest.approx(fb._kp[2] * math.asin(-y_rf / 0.47), rel=1e-9)
    assert tau[0] == pytest.approx(0.0, abs=1e-9) and plain.torques(x, stance[0], 0.0)[2] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="one_sided_step needs the schedule"):
        FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, gains, 0.47)
    with pytest.raises(ValueError, match="controller.frontal.one_sided_step = 1: must be true or false"):
        FrontalGains(one_sided_step=1).validate("controller.frontal")
    # single_step: RF lands alone, so it steps in the same; the schedule is needed as well
    single = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(single_step=True, lateral_gain=0.0, yaw_step=0.0),
                            0.47, schedule=(0.01, stance))
    np.testing.assert_allclose(single.torques(x, stance[0], 0.0, time=0.0), tau, rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError, match="single_step needs the schedule"):
        FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, _rod(single_step=True), 0.47)


def test_the_lateral_integral_steps_against_the_drift_from_the_commanded_path():
    p3, m3, fb = _balance(_rod(lateral_integral=0.5, yaw_step=0.0))
    k_i = 0.1 * 2.0 * math.pi * 0.5
    lf_swing = [0, 1, 1, 1]
    x = _state(p3, m3)
    # drifted 0.1 m left of the path: the swing foot steps left by k_i 0.1 (a PI on the lateral speed's error)
    tau = fb.torques(x, lf_swing, 0.0, drift=0.1)
    assert tau[0] == pytest.approx(fb._kp[0] * math.asin(k_i * 0.1 / 0.47), rel=1e-9)
    # the drift is the lateral speed's error integrated every 10 ms, bounded where the step reaches max_step
    ctx = fb.CreateDefaultContext()
    fb.GetInputPort("plant_state").FixValue(ctx, _state(p3, m3, v=(0.0, 0.5, 0.0)))
    fb.GetInputPort("stance").FixValue(ctx, np.array(lf_swing, dtype=float))
    fb.GetInputPort("lateral_speed").FixValue(ctx, [0.2])
    fb.GetInputPort("yaw_rate").FixValue(ctx, [0.0])
    values = fb.EvalUniquePeriodicDiscreteUpdate(ctx)
    assert values.get_vector(fb._drift).value()[0] == pytest.approx(0.01 * 0.3, rel=1e-9)
    ctx.SetDiscreteState(fb._drift, [10.0])
    values = fb.EvalUniquePeriodicDiscreteUpdate(ctx)
    assert values.get_vector(fb._drift).value()[0] == pytest.approx(0.1 / k_i, rel=1e-9)
    # off by default: no state moves the step
    p3, m3, plain = _balance(_rod(yaw_step=0.0))
    assert plain.torques(x, lf_swing, 0.0, drift=0.1)[0] == pytest.approx(0.0, abs=1e-9)


def test_swing_blend_moves_a_lifted_legs_target_from_its_lift_off_angle_to_its_step():
    from drake_gait.control.sagittal3d import swing_progress

    # LF down at sample 0, then a swing of 10 samples (10 ms each); the others down throughout
    stance = np.ones((12, 4), dtype=bool)
    stance[1:11, 0] = False
    progress, length = swing_progress(stance)
    np.testing.assert_allclose(progress[1:11, 0], np.arange(10) / 10)
    np.testing.assert_allclose(length[1:11, 0], 10)
    assert np.all(progress[:, 1:] == 0.0) and progress[0, 0] == 0.0 and length[11, 0] == 0.0
    p3, m3, _, _ = _plants()
    gains = _rod(swing_blend=0.5, lateral_gain=0.0, yaw_step=0.0)
    fb = FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, gains, 0.47, schedule=(0.01, stance))
    x = _state(p3, m3, ab=(0.3, 0.0, 0.0, 0.0))  # LF still at its lift-off lean, at rest
    lifted = [0.3, 0.0, 0.0, 0.0]
    # at lift-off the target is where the leg is: no kick
    assert fb.torques(x, stance[1], 0.0, time=0.01, lift_off=lifted)[0] == pytest.approx(0.0, abs=1e-9)
    # at sample 3 (progress 0.2, 0.4 of the blend) the target is the minimum-jerk blend's share of the way, and moving
    tau = fb.torques(x, stance[1], 0.0, time=0.03, lift_off=lifted)[0]
    sigma = 0.2 / 0.5
    h = sigma ** 3 * (10 - 15 * sigma + 6 * sigma ** 2)
    dh = 30 * sigma ** 2 * (1 - sigma) ** 2 / (0.5 * 10 * 0.01)
    assert tau == pytest.approx(fb._kp[0] * (0.3 - 0.3 * h - 0.3) + fb._kd[0] * (-0.3 * dh), rel=1e-9)
    # past the blend: the whole PD on the step (upright, the step 0 here)
    assert fb.torques(x, stance[1], 0.0, time=0.08, lift_off=lifted)[0] == pytest.approx(-fb._kp[0] * 0.3, rel=1e-9)
    # the lift-off angle is the leg's while the schedule has it down
    ctx = fb.CreateDefaultContext()
    fb.GetInputPort("plant_state").FixValue(ctx, x)
    fb.GetInputPort("stance").FixValue(ctx, np.ones(4))
    fb.GetInputPort("lateral_speed").FixValue(ctx, [0.0])
    fb.GetInputPort("yaw_rate").FixValue(ctx, [0.0])
    np.testing.assert_allclose(fb.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(fb._lift_off).value(), lifted)
    with pytest.raises(ValueError, match="swing_blend needs the schedule"):
        FrontalBalance(p3, m3, ABDUCTION_JOINT_NAMES, gains, 0.47)
