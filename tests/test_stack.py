"""The sagittal locomotion stack's parts (drake_gait.control.stack, sagittal_mpc; issue 12), without a
simulation; the robot in the loop is tests/test_locomotion_stack.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_gait.control.kinematics import (
    foot_jacobian,
    foot_position,
    foot_position_and_jacobian,
    leg_jacobian,
    leg_position,
    leg_trig,
    projected_ik,
)
from drake_gait.control.sagittal_mpc import GRAVITY, MpcWeights, SagittalMpc
from drake_gait.control.stack import StackGains, leg_torques, smooth, world_feet
from drake_gait.robots import table3

MASS, INERTIA = 21.0, 5.58


def _four_down(knots=12):
    down = np.ones((knots, 4), bool)
    levers = np.tile([0.3, -0.3, 0.3, -0.3], (knots, 1))
    heights = np.full((knots, 4), 0.45)
    return down, levers, heights


def test_mpc_holds_the_weight_when_standing():
    mpc = SagittalMpc(MASS, INERTIA)
    down, levers, heights = _four_down()
    s0 = np.array([0.0, 0.45, 0.0, 0.0, 0.0, 0.0])
    p_ref = np.tile([0.0, 0.45, 0.0], (12, 1))
    plan = mpc.solve(s0, p_ref, np.zeros((12, 3)), down, levers, heights)
    assert plan.success
    assert plan.fz[0].sum() == pytest.approx(MASS * GRAVITY, rel=0.02)
    assert np.abs(plan.fx[0]).max() < 1.0
    np.testing.assert_allclose(plan.fz[0], MASS * GRAVITY / 4, rtol=0.05)


def test_mpc_answers_a_nose_up_error_with_the_hind_feet_and_keeps_friction():
    mpc = SagittalMpc(MASS, INERTIA)
    down, levers, heights = _four_down()
    s0 = np.array([0.0, 0.45, 0.1, 0.0, 0.0, 0.0])  # 0.1 rad nose up
    plan = mpc.solve(s0, np.tile([0.0, 0.45, 0.0], (12, 1)), np.zeros((12, 3)), down, levers, heights)
    hind, front = plan.fz[0, [1, 3]].sum(), plan.fz[0, [0, 2]].sum()
    assert hind > front + 20.0
    w = mpc.weights
    assert np.all(np.abs(plan.fx) <= w.friction * plan.fz + 0.1)  # OSQP's tolerance
    assert np.all(plan.fz[down] >= w.f_min - 0.1) and np.all(plan.fz <= w.f_max + 0.1)  # OSQP's tolerance
    # the model's prediction moves the pitch toward the reference
    assert mpc.predict(s0, plan, levers, heights)[-1, 2] < 0.1


def test_mpc_flight_knots_and_bad_weights():
    mpc = SagittalMpc(MASS, INERTIA)
    down, levers, heights = _four_down()
    down[3:6] = False  # a flight
    plan = mpc.solve(np.array([0.0, 0.45, 0.0, 1.0, 0.0, 0.0]), np.tile([0.0, 0.45, 0.0], (12, 1)),
                     np.tile([1.0, 0.0, 0.0], (12, 1)), down, levers, heights)
    assert plan.success and np.all(plan.fz[3:6] == 0.0)
    with pytest.raises(ValueError, match=r"^MpcWeights.f_min = 500 must be in \[0, f_max = 400.0\] N$"):
        MpcWeights(f_min=500).validate()
    with pytest.raises(ValueError, match="w_position"):
        MpcWeights(w_position=[1.0, 2.0]).validate()
    with pytest.raises(ValueError, match=r"^controller.gains.swing_frequency = -1 must be a finite number > 0$"):
        StackGains(swing_frequency=-1).validate("controller.gains")


def test_stance_torques_make_the_planned_foot_force_and_the_posture_term_makes_none():
    leg = table3().legs[1]
    q = np.array([0.3, -0.6, 0.4])
    pitch = 0.1
    f = np.array([-30.0, 150.0])
    tau = leg_torques(leg, q, np.zeros(3), q, np.zeros(3), np.zeros(3), np.zeros(3), pitch, f)
    j = foot_jacobian(leg, q)
    c, s = math.cos(pitch), math.sin(pitch)
    j_world = np.array([[c, -s], [s, c]]) @ j
    # static: the foot pushes the ground with -f, so the ground pushes it with f
    np.testing.assert_allclose(tau, -j_world.T @ f, atol=1e-9)
    m = np.diag([0.5, 0.2, 0.01])
    q_ref = q + np.array([0.05, -0.02, 0.1])
    with_posture = leg_torques(leg, q, np.zeros(3), q_ref, np.zeros(3), np.zeros(3), np.zeros(3), pitch, f,
                               posture=(m, 50.0, 0.7))
    extra = with_posture - tau
    # the posture torque lies along the leg's internal motion: it changes no foot force ((J J^T)^-1 J tau)
    np.testing.assert_allclose(np.linalg.solve(j @ j.T, j @ extra), 0.0, atol=1e-9)
    assert np.linalg.norm(extra) > 0.0


def test_smooth_keeps_a_trend_and_removes_the_half_stride_swing():
    t = np.arange(0.0, 4.0, 0.001)
    trend = 0.5 * t + 0.1 * t * t
    out = smooth(trend + 0.05 * np.sin(2 * np.pi * 2.8 * t), 0.12, 0.001)
    inner = slice(500, -500)
    # a Gaussian of sigma passes exp(-(2 pi f sigma)^2 / 2) of a sine (11 % at 2.8 Hz, 0.12 s) and adds
    # a sigma^2 to a t^2 trend
    assert np.abs(out - trend)[inner].max() < 0.05 * 0.11 + 0.1 * 0.12 ** 2 + 5e-4
    np.testing.assert_allclose(smooth(0.5 * t, 0.12, 0.001), 0.5 * t, atol=1e-9)


def test_stack_needs_the_planar_base():
    from drake_gait.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match="planar"):
        load_scenario("diagrams/walk_stack.yaml", {"plant.base": "free"})
    with pytest.raises(ScenarioError, match="controller.gains.mpc.f_min"):
        load_scenario("diagrams/walk_stack.yaml", {"controller.gains.mpc.f_min": -1.0})
    with pytest.raises(ScenarioError,
                       match=r"controller.gains.touchdown_correction' \(from override\) = 1.5 must be a fraction"):
        load_scenario("diagrams/walk_stack.yaml", {"controller.gains.touchdown_correction": 1.5})
    with pytest.raises(ScenarioError,
                       match=r"controller.gains.feedforward_smoothing' \(from override\) = -0.01 must be"):
        load_scenario("diagrams/walk_stack.yaml", {"controller.gains.feedforward_smoothing": -0.01})


def test_the_hot_paths_scalar_kinematics_and_one_sample_ik_agree_with_the_array_functions():
    # the closed loop and the retargeting's re-solves use the scalar forms: the same sines, cosines and sums
    # in the same order as the array functions, so the same values (the loops are chaotic: roundoff matters)
    spec = table3()
    rng = np.random.default_rng(0)
    for leg in spec.legs:
        q = rng.uniform(-2.0, 2.0, (50, 3))
        for qk in q:
            s, c = leg_trig(qk)
            np.testing.assert_array_equal(leg_position(leg, s, c), foot_position(leg, qk))
            np.testing.assert_array_equal(np.array(leg_jacobian(leg, s, c)), foot_jacobian(leg, qk))
        p, j = foot_position_and_jacobian(leg, q)
        np.testing.assert_array_equal(p, foot_position(leg, q))
        np.testing.assert_array_equal(j, foot_jacobian(leg, q))
        target = foot_position(leg, q) + rng.uniform(-0.01, 0.01, (len(q), 2))
        batch, miss = projected_ik(leg, q, target, iterations=40, tol=1e-11)
        for k in range(len(q)):
            one, miss_one = projected_ik(leg, q[k], target[k], iterations=40, tol=1e-11)
            np.testing.assert_allclose(one, batch[k], atol=1e-9)
            assert abs(miss_one - miss[k]) < 1e-9
    q12, trunk = rng.uniform(-1.0, 1.0, 12), np.array([0.3, 0.5, 0.1])
    feet = world_feet(spec, q12, trunk)
    for i, leg in enumerate(spec.legs):
        fx, fz = foot_position(leg, q12[3 * i:3 * i + 3])
        c, s = math.cos(trunk[2]), math.sin(trunk[2])
        np.testing.assert_array_equal(feet[i], [trunk[0] + c * fx - s * fz, trunk[1] + s * fx + c * fz])


def test_the_swing_feedforward_stays_within_the_joints_effort():
    """The swing's computed torque ``M_leg qdd_ref`` from the smoothed rate: the generator's kinks put 10^3-10^4
    rad/s^2 into the plan's second difference (on the paper ramp beyond the effort limit in 1-5 % of the swing
    samples, up to 18 kN m); smoothed over 10 ms it stays within the limits (0-1.4 %, the largest 301 N m at a
    250 N m hip). Measured on this 2 s trot: 0.93 % raw, 0.03 % smoothed."""
    from drake_gait.control.stack import leg_mass_blocks
    from drake_gait.run import build
    from drake_gait.scenario import load_scenario

    built = build(load_scenario("diagrams/trot_stack.yaml", {"duration": 2.0, "meshcat.record": False}))
    stack = built.diagram.GetSubsystemByName("stack")
    plan, spec = stack.plan, stack.spec
    blocks = leg_mass_blocks(stack._plant, stack._model, spec, stack.joint_map.to_model(plan.q[0]))
    raw = stack.joint_map.sign * np.asarray(plan.qddot)

    def beyond(qdd):
        out = []
        for i, leg in enumerate(spec.legs):
            swing = ~plan.stance[:, i]
            ff = np.abs(qdd[swing, 3 * i:3 * i + 3] @ blocks[i].T)
            out.append(float(np.mean(ff > np.asarray(leg.effort))))
        return max(out)

    assert stack.gains.feedforward_smoothing == pytest.approx(0.01)
    assert beyond(stack._qdd_ref_model) < 0.02
    assert beyond(raw) > 5.0 * beyond(stack._qdd_ref_model)


def test_the_touchdown_correction_puts_the_swing_foot_at_its_planned_world_height():
    """A swing leg's reference moved so its foot meets the plan's world height under the trunk as measured:
    fully at weight 1, not at weight 0, by at most ``reach``; the least-norm joint step."""
    from drake_gait.control.kinematics import foot_position
    from drake_gait.control.stack import touchdown_target

    spec = table3()
    for leg, q in ((spec.legs[0], [0.5, -1.2, 0.9]), (spec.legs[1], [-0.5, 1.2, -0.9])):  # bent legs
        f = foot_position(leg, np.array(q))
        trunk = [0.3, 0.49, 0.03]  # pitched 30 mrad nose up: the front foot is held up, the hind one down
        z_now = trunk[1] + math.sin(trunk[2]) * f[0] + math.cos(trunk[2]) * f[1]
        z_plan = z_now - 0.006
        moved = touchdown_target(leg, q, trunk, z_plan, 1.0, 0.01)
        g = foot_position(leg, np.array(moved))
        z_new = trunk[1] + math.sin(trunk[2]) * g[0] + math.cos(trunk[2]) * g[1]
        # one linear step of 6 mm (first order: on a nearly straight leg, where the vertical row of J is short, it
        # is off by a tenth of the step)
        assert z_new == pytest.approx(z_plan, abs=2e-4)
        # the world-horizontal position barely moves (the step is world-vertical)
        x_now = math.cos(trunk[2]) * f[0] - math.sin(trunk[2]) * f[1]
        x_new = math.cos(trunk[2]) * g[0] - math.sin(trunk[2]) * g[1]
        assert abs(x_new - x_now) < 2e-4
        assert touchdown_target(leg, q, trunk, z_plan, 0.0, 0.01) == pytest.approx(q)
        far = touchdown_target(leg, q, trunk, z_now - 0.05, 1.0, 0.01)
        h = foot_position(leg, np.array(far))
        assert trunk[1] + math.sin(trunk[2]) * h[0] + math.cos(trunk[2]) * h[1] == pytest.approx(z_now - 0.01, abs=5e-4)


def _flight_com_acceleration(whole_body: bool) -> float:
    """The mean COM z'' over the flights of the stack's plan of a 3 s trot at 2.69 m/s."""
    from drake_gait.run import build
    from drake_gait.scenario import load_scenario

    loaded = load_scenario("diagrams/trot_stack.yaml", {"duration": 3.0, "meshcat.record": False,
                                                        "controller.retarget.whole_body_rows": whole_body})
    plan = build(loaded).diagram.GetSubsystemByName("stack").plan
    dt = plan.dt
    com = smooth(plan.com, 0.005, dt)
    acc_com = np.gradient(np.gradient(com[:, 1], dt), dt)
    flight = ~plan.stance.any(axis=1) & (np.arange(len(com)) * dt > 0.5)
    return float(acc_com[flight].mean())


def test_whole_body_rows_make_the_trots_flights_nearer_ballistic():
    """``RetargetConfig.whole_body_rows``: the flight rows hold the whole robot's COM (legs 62 % of Table 3's
    mass), not the trunk's. Measured on a 3 s trot: the COM's mean z'' over its flights -5.4 m/s^2 with the
    trunk's rows, -8.2 with the whole body's (ballistic: -9.81)."""
    trunk_only = _flight_com_acceleration(False)
    whole = _flight_com_acceleration(True)
    print(f"COM z'' in flight: trunk rows {trunk_only:.2f}, whole-body rows {whole:.2f} m/s^2")
    assert abs(whole + GRAVITY) < 0.6 * abs(trunk_only + GRAVITY)
    assert abs(whole + GRAVITY) < 2.5


def test_whole_body_rows_need_the_legs_share_of_one_row_per_sample():
    from drake_gait.control.retarget import RetargetConfig, retarget_offline
    from drake_gait.core import GaitParams, generate
    from drake_gait.core.profiles import parse_profile

    p = GaitParams(stance_stride=0.48)
    _, v = parse_profile("constant:2.69", 0.5, p.body_length).sample(p.sample_period, 0.5)
    traj = generate(v, p)
    with pytest.raises(ValueError, match=r"legs has shape \(3, 3\): it must be \(501, 3\)"):
        retarget_offline(traj, table3(), RetargetConfig(whole_body_rows=True), legs=np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"retarget\.whole_body_rows = True with legs not given"):
        retarget_offline(traj, table3(), RetargetConfig(whole_body_rows=True))
    with pytest.raises(ValueError, match=r"retarget\.whole_body_rows = False with legs given"):
        retarget_offline(traj, table3(), RetargetConfig(), legs=np.zeros((501, 3)))
    with pytest.raises(ValueError, match=r"retarget\.whole_body_rows = 1 is invalid: must be true or false"):
        RetargetConfig(whole_body_rows=1).validate()
