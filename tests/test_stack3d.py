"""The 3-D stack (issue 13, items 2-3): its pure parts (schedule, torques, footholds, path) and short closed loops on the
free-floating 3-D model (drake_gait.control.build3d, through drake_gait.run.simulate). Issue 13's targets the stack does
not reach yet are strict xfails carrying the measured number (experiments/stack3d/README.md has the longer runs)."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RollPitchYaw

from drake_gait import metrics
from drake_gait.control.build3d import build3d, loaded_3d
from drake_gait.control.leg3d import foot_jacobian_3d, foot_position_3d, stance_torques
from drake_gait.control.stack3d import (
    Stack3dGains,
    _pinv,
    _stance_leg_torques_floats,
    _swing_foot_target_floats,
    _swing_joint_targets_floats,
    abduction_reference,
    body_state,
    leg_kinematics,
    quat_to_rotation,
    rpy_from_rotation,
    schedule_from_generator,
    stance_leg_torques,
    swing_foot_target,
    swing_joint_targets,
    track_path,
)
from drake_gait.core.params import GaitParams
from drake_gait.robots.table3 import table3_3d
from drake_gait.run import simulate
from drake_gait.scenario import ScenarioError, load_scenario

SPEC = table3_3d()
PARAMS = GaitParams()


# ------------------------------------------------------------------------------------------------
# pure parts
# ------------------------------------------------------------------------------------------------


def test_schedule_follows_the_generator_phases_and_timing():
    dt, h = 0.03, 10
    v = 2.69  # T_st = 0.66 / 2.69 = 0.245 s, T_sw = 0.34 s
    # LF and RH a third into stance, LH and RF half-way through swing
    phases = [math.pi / 3, 1.5 * math.pi, 1.5 * math.pi, math.pi / 3]
    sched = schedule_from_generator(phases, [1, 0, 0, 1], v, PARAMS, h, dt)
    assert sched.shape == (h, 4) and sched.dtype == bool
    t = dt * np.arange(h)
    t_st = PARAMS.stance_stride / v
    # a stance leg lifts off after the rest of its stance, a swing leg lands after the rest of its swing
    np.testing.assert_array_equal(sched[:, 0], t < (2.0 / 3.0) * t_st)
    np.testing.assert_array_equal(sched[:, 1], t >= 0.5 * PARAMS.swing_time)
    np.testing.assert_array_equal(sched[:, 0], sched[:, 3])
    # the first knot is the generator's own flags (its kernel may differ from the bare phase at a transition)
    assert schedule_from_generator(phases, [0, 0, 0, 1], v, PARAMS, h, dt)[0].tolist() == [False, False, False, True]
    # at standstill a stance leg stays in stance and a swing leg still lands
    still = schedule_from_generator([0.5, 1.9 * math.pi, 0.5, 0.5], [1, 0, 1, 1], 0.0, PARAMS, h, dt)
    assert still[:, [0, 2, 3]].all() and not still[0, 1] and still[-1, 1]


def test_scalar_leg_kinematics_equal_leg3d():
    rng = np.random.default_rng(3)
    for leg in SPEC.legs:
        for q in rng.uniform(-0.5, 0.5, (5, 4)):
            p, j = leg_kinematics(leg, q)
            np.testing.assert_allclose(p, foot_position_3d(leg, q), atol=1e-14)
            np.testing.assert_allclose(j, foot_jacobian_3d(leg, q), atol=1e-14)



def test_the_float_hot_path_equals_the_array_functions():
    # the closed loop's per-step path (Python floats in numpy's operation order): equal to the array functions to
    # a rounding anywhere, and bit for bit on this project's machine (the 3-D logs are checked unchanged there)
    rng = np.random.default_rng(13)
    for n in range(200):
        leg = SPEC.legs[n % 4]
        q, qd, f = rng.uniform(-0.8, 0.8, 4), rng.standard_normal(4), 100.0 * rng.standard_normal(3)
        quat = np.array([1.0, 0.0, 0.0, 0.0]) + 0.3 * rng.standard_normal(4)
        w, x, y, z = quat / np.linalg.norm(quat)
        rot = quat_to_rotation(quat)
        np.testing.assert_allclose(rot, [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]], atol=1e-15)
        q_ref, qd_ref = rng.uniform(-0.8, 0.8, 3), rng.standard_normal(3)
        fast = _stance_leg_torques_floats(leg, q.tolist(), qd.tolist(), f.tolist(), rot.tolist(), q_ref.tolist(),
                                          qd_ref.tolist(), 300.0, 10.0, 1.0, 20.0)
        np.testing.assert_allclose(fast, stance_leg_torques(leg, q, qd, f, rot, q_ref, qd_ref, 300.0, 10.0, 1.0, 20.0),
                                   rtol=1e-12, atol=1e-9)
        j = rng.standard_normal((3, 4))
        np.testing.assert_allclose(_pinv(j), np.linalg.pinv(j), atol=1e-14)
        ab, sigma, dx, z_trunk = rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 1.2), rng.uniform(-0.15, 0.15), rng.uniform(0.2, 0.5)
        target = swing_foot_target(leg, q_ref, ab, rot, np.array([0.3, 0.1, z_trunk]), sigma, 0.06, dx, 0.02)
        fast_target = _swing_foot_target_floats(leg, q_ref.tolist(), ab, rot, z_trunk, sigma, 0.06, dx, 0.02)
        np.testing.assert_allclose(fast_target, target, atol=1e-15)
        lo, hi = [leg.abduction.lower, *leg.lower], [leg.abduction.upper, *leg.upper]
        np.testing.assert_allclose(_swing_joint_targets_floats(leg, q_ref.tolist(), ab, target.tolist(), lo, hi),
                                   swing_joint_targets(leg, q_ref, ab, target), atol=1e-12)
    # an SVD that does not converge raises numpy's own error, as np.linalg.pinv does (after numpy's warning)
    with pytest.raises(np.linalg.LinAlgError), pytest.warns(RuntimeWarning):
        _pinv(np.full((3, 4), np.nan))

def test_stance_torques_are_minus_j_transpose_f_and_the_posture_term_moves_no_force():
    rng = np.random.default_rng(4)
    rot = RollPitchYaw(0.1, -0.05, 0.4).ToRotationMatrix().matrix()
    for leg in SPEC.legs:
        q = rng.uniform(-0.4, 0.4, 4)
        f = np.array([20.0, -10.0, 80.0])
        bare = stance_leg_torques(leg, q, np.zeros(4), f, rot, np.zeros(3), np.zeros(3), 0.0, 0.0, 0.0, 0.0)
        # leg3d.stance_torques is tested against Drake's inverse dynamics (tests/test_centroidal_mpc.py)
        np.testing.assert_allclose(bare, stance_torques(leg, q, f, rot), atol=1e-12)
        q_ref = q[1:] + rng.uniform(-0.3, 0.3, 3)
        full = stance_leg_torques(leg, q, np.zeros(4), f, rot, q_ref, np.zeros(3), 300.0, 10.0, 0.0, 0.0)
        posture = full - bare
        assert np.linalg.norm(posture) > 1.0
        # the static foot force of the posture torques, (J^T)^+ tau, is zero: they only reshape the leg
        np.testing.assert_allclose(np.linalg.pinv(foot_jacobian_3d(leg, q).T) @ posture, 0.0, atol=1e-9)
        # damping opposes the joint rates
        damped = stance_leg_torques(leg, q, np.ones(4), f, rot, q[1:], np.zeros(3), 0.0, 0.0, 2.0, 5.0)
        np.testing.assert_allclose(damped - bare, [-5.0, -2.0, -2.0, -2.0], atol=1e-12)


def test_abduction_reference_puts_the_leg_plane_over_the_foothold():
    p_trunk = np.array([0.3, -0.2, 0.46])
    for leg in SPEC.legs:
        hip = p_trunk + np.array([leg.hip_x, leg.hip_y, 0.0])
        below = hip - np.array([0.0, 0.0, 0.44])
        assert abduction_reference(leg, np.eye(3), p_trunk, below) == pytest.approx(0.0, abs=1e-12)
        # a foothold 5 cm to the left of the hip, 0.44 m below it
        assert abduction_reference(leg, np.eye(3), p_trunk, below + [0.0, 0.05, 0.0]) == pytest.approx(math.atan2(0.05, 0.44))
        # the trunk rolled by +0.1 rad (left side up): the joint turns the leg back by the roll
        rot = RollPitchYaw(0.1, 0.0, 0.0).ToRotationMatrix().matrix()
        hip_r = p_trunk + rot @ [leg.hip_x, leg.hip_y, 0.0]
        assert abduction_reference(leg, rot, p_trunk, hip_r - [0.0, 0.0, 0.44]) == pytest.approx(-0.1, abs=1e-9)
        # far outside: the joint's limit
        assert abduction_reference(leg, np.eye(3), p_trunk, below + [0.0, 1.0, 0.0]) == leg.abduction.upper


def test_swing_target_lifts_a_scraping_reference_to_the_clearance_and_the_joints_reach_it():
    leg = SPEC.legs[1]  # LH: the paper's hind swing is the lowest
    q_ref = np.array([0.06, 0.38, -0.59])
    p_trunk = np.array([0.0, 0.0, 0.45])
    low = foot_position_3d(leg, np.concatenate([[0.0], q_ref]))
    assert low[2] + p_trunk[2] < 0.0  # the reference at this height is under the ground
    for sigma in (0.25, 0.5, 0.75):
        p_des = swing_foot_target(leg, q_ref, 0.0, np.eye(3), p_trunk, sigma, 0.06, 0.0, 0.02)
        assert p_des[2] + p_trunk[2] == pytest.approx(0.02 + 0.06 * math.sin(math.pi * sigma))
        q = swing_joint_targets(leg, q_ref, 0.0, p_des)
        np.testing.assert_allclose(foot_position_3d(leg, q), p_des, atol=2e-3)
        assert np.all(q[1:] >= np.array(leg.lower) - 1e-12) and np.all(q[1:] <= np.array(leg.upper) + 1e-12)
    # high enough already: only the Raibert shift moves it
    high = np.array([0.0, 0.0, 0.6])
    p_des = swing_foot_target(leg, q_ref, 0.0, np.eye(3), high, 0.5, 0.06, 0.05, 0.02)
    np.testing.assert_allclose(p_des, low + [0.05, 0.0, 0.0], atol=1e-12)


def test_track_path_feeds_back_the_sideways_offset_and_keeps_the_heading():
    # on the path's left by 0.1 m: plan to move right at k e
    heading, path, vy, yaw_ref = track_path(0.0, [0.0, 0.0], 0.05, [0.3, 0.1], 1.0, 0.0, 0.0, 0.03, 1.0, 0.3)
    assert vy == pytest.approx(-0.1)
    np.testing.assert_allclose(path, [0.3, 0.0])  # slid to the robot's longitudinal position
    assert yaw_ref == pytest.approx(0.0) and heading == 0.0
    # the correction is bounded
    assert track_path(0.0, [0.0, 0.0], 0.0, [0.0, 2.0], 1.0, 0.0, 0.0, 0.03, 1.0, 0.3)[2] == pytest.approx(-0.3)
    # a turn: the heading advances at the command; unwrapped next to a yaw across +-pi
    heading, _, _, yaw_ref = track_path(math.pi - 0.01, [0.0, 0.0], -math.pi + 0.02, [0.0, 0.0], 1.0, 0.0, 0.5, 0.04, 1.0, 0.3)
    assert heading == pytest.approx(math.pi + 0.01)
    assert yaw_ref == pytest.approx(-math.pi + 0.01)


def test_body_state_and_rotations_match_drake():
    rpy = RollPitchYaw(0.2, -0.3, 1.1)
    q = rpy.ToQuaternion()
    rot = quat_to_rotation([q.w(), q.x(), q.y(), q.z()])
    np.testing.assert_allclose(rot, rpy.ToRotationMatrix().matrix(), atol=1e-14)
    np.testing.assert_allclose(rpy_from_rotation(rot), rpy.vector(), atol=1e-14)
    w = np.array([0.0, 0.0, 1.0])
    state, com = body_state(np.eye(3), [1.0, 0.0, 0.5], w, [0.5, 0.0, 0.0], SPEC.com)
    np.testing.assert_allclose(com, np.array([1.0, 0.0, 0.5]) + SPEC.com)
    # the COM moves with the trunk plus omega x r
    np.testing.assert_allclose(state.velocity, np.array([0.5, 0.0, 0.0]) + np.cross(w, SPEC.com))


def test_bad_gains_are_one_line_value_errors():
    for bad in (Stack3dGains(mpc_period=0.0), Stack3dGains(kp_swing=(1.0, 2.0, 3.0)), Stack3dGains(clearance=-0.1),
                Stack3dGains(height=0.0)):
        with pytest.raises(ValueError) as err:
            bad.validate()
        assert "\n" not in str(err.value) and "Stack3dGains" in str(err.value)
    with pytest.raises(ScenarioError, match="yaw_rate") as err:
        loaded_3d("constant:1.0", 1.0, overrides={"yaw_rate": math.nan})
    assert "\n" not in str(err.value)
    with pytest.raises(ScenarioError, match="must be 'free' under controller !Stack3d"):
        loaded_3d("constant:1.0", 1.0, overrides={"plant.base": "planar"})


# ------------------------------------------------------------------------------------------------
# closed loops on the free-floating 3-D model
# ------------------------------------------------------------------------------------------------


def test_the_diagram_wires_every_stack_input_and_unconnected_commands_read_as_zero():
    built = build3d(loaded_3d("constant:1.0", 1.0, overrides={"yaw_rate": 0.3}))
    stack = built.stack
    assert {stack.get_input_port(i).get_name() for i in range(stack.num_input_ports())} == {
        "q_desired", "qdot_desired", "leg_phases", "stance", "speed", "yaw_rate", "lateral_speed", "plant_state"}
    assert stack.GetOutputPort("actuation").size() == 16
    root = built.diagram.CreateDefaultContext()
    sctx = stack.GetMyContextFromRoot(root)
    assert stack.GetInputPort("yaw_rate").Eval(sctx)[0] == pytest.approx(0.3)
    # the stack alone, its inputs fixed to the diagram's values but for the two commands
    alone = stack.CreateDefaultContext()
    for name in ("q_desired", "qdot_desired", "leg_phases", "stance", "speed", "plant_state"):
        stack.GetInputPort(name).FixValue(alone, stack.GetInputPort(name).Eval(sctx))
    zero = stack.CreateDefaultContext()
    zero.SetTimeStateAndParametersFrom(alone)
    for name in ("q_desired", "qdot_desired", "leg_phases", "stance", "speed", "plant_state"):
        stack.GetInputPort(name).FixValue(zero, stack.GetInputPort(name).Eval(sctx))
    stack.GetInputPort("yaw_rate").FixValue(zero, [0.0])
    stack.GetInputPort("lateral_speed").FixValue(zero, [0.0])
    a = stack.EvalUniquePeriodicDiscreteUpdate(alone)
    b = stack.EvalUniquePeriodicDiscreteUpdate(zero)
    for group in stack.groups.values():
        np.testing.assert_array_equal(a.get_vector(group).CopyToVector(), b.get_vector(group).CopyToVector())
    assert np.abs(a.get_vector(stack.groups["forces"]).CopyToVector()).max() > 1.0


@pytest.fixture(scope="module")
def standing():
    return simulate(loaded_3d("constant:0", 2.0, name="stand_3d"))


@pytest.fixture(scope="module")
def walk():
    return simulate(loaded_3d("constant:1.19", 4.0, name="walk_3d"))


@pytest.fixture(scope="module")
def turn():
    # the first 3 s of diagrams/turn_3d.yaml: its yaw_rate key (0.5 rad/s) into the stack's input
    loaded = load_scenario(Path(__file__).resolve().parent.parent / "diagrams" / "turn_3d.yaml")
    return simulate(dataclasses.replace(loaded, duration=3.0), record=False)


def test_stands_two_seconds_on_the_free_base(standing):
    r = standing
    assert not r.fall.fallen, r.fall.reason
    assert np.abs(r.trunk[:, 3:5]).max() < 0.05  # roll and pitch
    late = r.t > 1.0
    # at the plan's height: COM 0.34 m, the trunk 0.124 m above it by the straight-leg COM offset
    # (table3_3d().com); measured 0.474-0.478 m (the standing pose's bent legs move the real COM, which the
    # plan's fixed offset does not see)
    assert np.all(np.abs(r.trunk[late, 2] - (0.34 - SPEC.com[2])) < 0.02)
    assert np.hypot(*(r.trunk[-1, :2] - r.trunk[0, :2])) < 0.02  # measured 0.012 m
    # LF starts 4 cm up (the paper's standstill pose is not ground-consistent) and is down within 1 s
    assert r.contact[late].all(axis=1).mean() > 0.95
    assert r.extras["mpc_failures"] == 0


def test_walks_four_seconds_without_a_fall_holding_its_heading(walk):
    r = walk
    assert not r.fall.fallen, r.fall.reason
    assert r.trunk[-1, 0] - r.trunk[0, 0] > 1.5
    assert abs(math.degrees(np.unwrap(r.trunk[:, 5])[-1] - r.trunk[0, 5])) < 10.0  # issue 13: heading < 10 deg


@pytest.mark.xfail(strict=True, reason="measured 0.63-0.70 per foot on this 4 s walk (issue 13 asks >= 0.9 per foot)")
def test_walk_contact_agreement_per_foot(walk):
    assert min(metrics.contact_agreement(walk.contact, walk.stance)["per_foot"].values()) >= 0.9


@pytest.mark.xfail(strict=True, reason="measured 0.35 rad on this 4 s walk (issue 13 asks <= 0.2 rad): the swing is lifted "
                   "to clear the ground and the trunk is held lower than the references' straight legs")
def test_walk_sagittal_joints_within_0_2_rad_rms(walk):
    assert metrics.joint_rms(walk.q_measured, walk.q_desired)["overall"] <= 0.2


def test_walk_lateral_drift_under_5_percent(walk):
    # issue 13's bound; measured 0.13 m over 2.86 m (4.6 %) since the stance ab/adduction damping is 20 N m s/rad
    # (0.48 m over 2.2 m, 22 %, at 5)
    assert abs(walk.trunk[-1, 1] - walk.trunk[0, 1]) < 0.05 * abs(walk.trunk[-1, 0] - walk.trunk[0, 0])


@pytest.mark.xfail(strict=True, reason="measured 0.60 of the command on this 4 s walk (issue 13 asks >= 0.8)")
def test_walk_speed_at_least_0_8_of_the_command(walk):
    speed = (walk.trunk[-1, 0] - walk.trunk[0, 0]) / (walk.t[-1] - walk.t[0])
    assert speed >= 0.8 * 1.19


def test_the_turn_files_yaw_rate_turns_the_trunk_left(turn):
    r = turn
    assert not r.fall.fallen, r.fall.reason
    np.testing.assert_allclose(r.extras["yaw_rate_command"], 0.5)
    # commanded 1.5 rad over the 3 s; measured 1.0 rad, always turning left after the first second
    yaw = np.unwrap(r.trunk[:, 5])
    assert yaw[-1] - yaw[0] > 0.7
    assert np.all(np.diff(yaw[r.t >= 1.0][::250]) > 0.0)
