"""The stride plan (drake_gait.stride_plan) and its use by the torque mode, without the closed loop."""

import math

import numpy as np
import pytest

from drake_gait.stride_plan import GRAVITY, PlanWeights, StridePlanner, leg_schedule
from drake_gait.whole_body import PLAN_DISTURBANCE, PLAN_FZ, PLAN_NEXT, PLAN_STATE, PLAN_VALID, WholeBodyGains, distribute

MASS, INERTIA = 21.0, 5.58
WEIGHT = MASS * GRAVITY
LEVERS = np.array([0.38, -0.22, 0.38, -0.22])  # LF, LH, RF, RH ahead of the COM, m


def test_leg_schedule_holds_each_leg_in_stance_for_its_stance_time_then_in_swing_for_its_swing_time():
    t_st, t_sw = 0.25, 0.34
    times = np.arange(0.0, 1.2, 0.001)
    st, sigma = leg_schedule([0.0, math.pi, 0.5 * math.pi, 1.5 * math.pi], 1.0 / t_st, 1.0 / t_sw, times)
    cycle = t_st + t_sw

    def check(leg, start):  # ``start``: when the leg's first stance begins, s (samples on a boundary left out)
        u = (times - start) % cycle
        away = (np.abs(u) > 1e-6) & (np.abs(u - t_st) > 1e-6) & (np.abs(u - cycle) > 1e-6)
        np.testing.assert_array_equal(st[away, leg], u[away] < t_st)

    check(0, 0.0)  # from touchdown: stance over [0, t_st), swing for t_sw, stance again
    check(1, t_sw)  # from lift-off: swing first
    check(2, -0.5 * t_st)  # mid-stance
    check(3, 0.5 * t_sw)  # mid-swing
    # stance progress runs 0 -> 1 over the stance, linearly; 0 in swing
    k = np.flatnonzero(times < 0.5 * t_st)
    np.testing.assert_allclose(sigma[k, 2], 0.5 + times[k] / t_st, atol=1e-9)
    assert (sigma[~st] == 0.0).all()
    assert (sigma >= 0.0).all() and (sigma < 1.0).all()


def _steady(n_k, stance=(True, True, True, True)):
    st = np.tile(np.array(stance, bool), (n_k, 1))
    share = np.where(st, WEIGHT / st.sum(axis=1, keepdims=True), 0.0)
    return st, np.tile(LEVERS, (n_k, 1)), share


def test_standing_at_the_reference_the_plan_carries_the_weight_with_no_moment():
    w = PlanWeights()
    n_k = int(round(w.horizon / w.dt))
    st, levers, share = _steady(n_k)
    planner = StridePlanner(MASS, INERTIA)
    fz, fx, ok = planner.solve((0.44, 0.0, 0.0, 0.0), 0.44, st, levers, 0.44, share, np.full(4, 30.0), 3 * WEIGHT, w)
    assert ok
    # (the last knots' forces barely reach the states the cost weighs: they drift toward the shares'
    # ends of the horizon; the first knot is the one applied)
    np.testing.assert_allclose(fz[:n_k // 2].sum(axis=1), WEIGHT, rtol=2e-3)
    np.testing.assert_allclose(fz.sum(axis=1), WEIGHT, rtol=1e-2)
    moment = (levers * fz).sum(axis=1) + 0.44 * fx.sum(axis=1)
    np.testing.assert_allclose(moment[:n_k // 2], 0.0, atol=0.5)
    pred = planner.predict((0.44, 0.0, 0.0, 0.0), fz, fx, levers, 0.44, w.dt)
    assert np.abs(pred[:, 0] - 0.44).max() < 1e-3 and np.abs(pred[:, 1]).max() < 1e-3


def test_a_pitch_target_turns_the_trunk_toward_it_and_a_level_trunk_at_it_needs_no_moment():
    w = PlanWeights()
    n_k = int(round(w.horizon / w.dt))
    st, levers, share = _steady(n_k)
    planner = StridePlanner(MASS, INERTIA)
    args = (0.44, st, levers, 0.44, share, np.full(4, 30.0), 3 * WEIGHT, w)
    target = -0.05  # nose down
    fz, fx, ok = planner.solve((0.44, 0.0, 0.0, 0.0), *args, theta_ref=target)
    assert ok
    moment = (levers * fz).sum(axis=1) + 0.44 * fx.sum(axis=1)
    assert moment[0] < -1.0  # a nose-down moment first
    pred = planner.predict((0.44, 0.0, 0.0, 0.0), fz, fx, levers, 0.44, w.dt)
    assert pred[-1, 1] < 0.5 * target  # more than half way there within the horizon
    # already there: the weight with no moment, as at a level target
    fz, fx, _ = planner.solve((0.44, target, 0.0, 0.0), *args, theta_ref=target)
    moment = (levers * fz).sum(axis=1) + 0.44 * fx.sum(axis=1)
    np.testing.assert_allclose(moment[:n_k // 2], 0.0, atol=0.5)


def test_every_planned_force_keeps_its_bounds_and_the_friction_budget():
    w = PlanWeights(friction=0.3)
    n_k = 15
    rng = np.random.default_rng(3)
    st = rng.random((n_k, 4)) < 0.5
    st[:, 0] |= ~st.any(axis=1)  # at least one foot down at every knot
    levers = np.tile(LEVERS, (n_k, 1)) + rng.normal(0.0, 0.05, (n_k, 4))
    share = np.where(st, WEIGHT / st.sum(axis=1, keepdims=True), 0.0)
    floor = np.array([15.0, 30.0, 15.0, 30.0])
    fz, fx, ok = StridePlanner(MASS, INERTIA).solve((0.42, 0.15, -0.2, 1.0), 0.44, st, levers, 0.44, share, floor,
                                                    3 * WEIGHT, w)
    assert ok
    assert (fz[~st] == 0.0).all() and (fx[~st] == 0.0).all()  # no force from a leg in swing
    tol = 1e-3 * WEIGHT  # OSQP's tolerances
    assert (fz[st] >= np.broadcast_to(floor, st.shape)[st] - tol).all() and (fz <= 3 * WEIGHT + tol).all()
    assert (np.abs(fx) <= 0.3 * fz + tol).all()


def test_the_plan_sets_the_trunk_up_before_a_front_feet_only_phase_better_than_the_per_step_split():
    """Four feet down for 0.1 s, then the front pair alone for 0.12 s (as in a gallop's front-foot phase):
    their vertical forces ahead of the COM lift the nose whatever their split. The per-step split
    (distribute, with the ramp scenario's pitch PD) meets it only when it comes; the plan, which sees
    it coming, pitches the trunk nose-down first and ends the horizon with a smaller pitch error."""
    w = PlanWeights(horizon=0.3, dt=0.01, friction=0.0)  # vertical forces only, as the split
    n_k = 30
    st, levers, _ = _steady(n_k)
    st[10:22, [1, 3]] = False
    share = np.where(st, WEIGHT / st.sum(axis=1, keepdims=True), 0.0)
    floor = np.full(4, 10.0)
    planner = StridePlanner(MASS, INERTIA)
    s0 = (0.44, 0.0, 0.0, 0.0)
    fz, fx, ok = planner.solve(s0, 0.44, st, levers, 0.44, share, floor, 3 * WEIGHT, w)
    assert ok
    planned = planner.predict(s0, fz, fx, levers, 0.44, w.dt)
    # the split, knot by knot, with the slow height and pitch PD of finding 20's ramp scenario
    kz, dz, kp, dp = 3440.0, 675.8, 999.7, 435.9
    s = np.array(s0)
    split = []
    for k in range(n_k):
        legs = np.flatnonzero(st[k])
        f = np.zeros(4)
        f[legs] = distribute(levers[k, legs], np.ones(len(legs)), WEIGHT + kz * (0.44 - s[0]) - dz * s[2],
                             -kp * s[1] - dp * s[3], floor[legs], 1.0e3)
        s = planner.predict(s, f[None], np.zeros((1, 4)), levers[k:k + 1], 0.44, w.dt)[0]
        split.append(s)
    split = np.array(split)
    assert planned[9, 1] < -0.002  # nose-down before the phase
    assert split[9, 1] == pytest.approx(0.0, abs=1e-4)  # the split sees nothing to do
    assert np.abs(planned[:, 1]).max() < 0.6 * np.abs(split[:, 1]).max()
    assert abs(planned[-1, 1]) < abs(split[-1, 1])


def test_the_reach_weight_holds_the_front_joints_height_where_a_front_foot_is_down():
    """``w_reach`` weighs the front joints' height ``z + x theta`` (x: their lever ahead of the COM) at
    the knots with a front foot down: over a hind-feet-only phase followed by four feet, the plan with it
    keeps that height nearer its target once the front feet are down than the plan without it."""
    n_k = 30
    st, levers, _ = _steady(n_k)
    st[5:15, [0, 2]] = False  # the hind pair alone: its push lifts the nose until the front feet land
    share = np.where(st, WEIGHT / st.sum(axis=1, keepdims=True), 0.0)
    front = st[:, [0, 2]].any(axis=1)
    s0 = (0.44, 0.03, 0.0, 0.3)  # nose up and rising
    planner = StridePlanner(MASS, INERTIA)
    errors = {}
    for w_reach in (0.0, 2.0e4):
        w = PlanWeights(horizon=0.3, dt=0.01, w_reach=w_reach)
        fz, fx, ok = planner.solve(s0, 0.44, st, levers, 0.44, share, np.full(4, 10.0), 3 * WEIGHT, w,
                                   reach=(front, 0.38))
        assert ok
        pred = planner.predict(s0, fz, fx, levers, 0.44, w.dt)
        # from the front feet's touchdown on (before it, the start's error is the same for both)
        errors[w_reach] = np.abs(pred[15:, 0] + 0.38 * pred[15:, 1] - 0.44)
    assert errors[2.0e4].max() < 0.5 * errors[0.0].max()


def test_plan_options_name_their_limits():
    with pytest.raises(ValueError, match=r"WholeBodyGains.plan = 1.5 must be in \[0, 1\]"):
        WholeBodyGains(plan=1.5).validate()
    with pytest.raises(ValueError, match=r"WholeBodyGains.plan_dt = 0.0 must be > 0 s"):
        WholeBodyGains(plan_dt=0.0).validate()
    with pytest.raises(ValueError, match=r"WholeBodyGains.plan_horizon = 0.01 must be at least plan_dt = 0.02"):
        WholeBodyGains(plan_horizon=0.01).validate()
    with pytest.raises(ValueError, match=r"WholeBodyGains.plan_w_pitch = -1.0 must be a finite number >= 0"):
        WholeBodyGains(plan_w_pitch=-1.0).validate()
    with pytest.raises(ValueError, match="mass > 0 and inertia > 0"):
        StridePlanner(MASS, 0.0)


def test_the_controller_re_solves_every_period_and_learns_a_constant_disturbance():
    """``advance_plan`` on a standing robot: it solves on its first step and then every ``plan_period``;
    a trunk that keeps pitching nose-up faster than the plan predicts (an unmodelled moment) moves the
    disturbance estimate nose-up, bounded."""
    from pydrake.systems.framework import DiagramBuilder

    from drake_gait.closed_loop import PlantConfig, build_closed_loop, trajectory_generator
    from drake_gait.controllers import WholeBody
    from drake_gait.core.generator import generate

    wb = WholeBodyGains(plan=1.0, plan_period=0.005, plan_disturbance=0.3)
    loop = build_closed_loop(DiagramBuilder(), PlantConfig(), trajectory_generator(generate(np.full(10, 1.19))),
                             controller=WholeBody(joints=wb))
    layer, plant = loop.stance_layer, loop.plant
    ctx = plant.CreateDefaultContext()
    base = plant.GetJointByName("planar_base", loop.model)
    q = plant.GetPositions(ctx)
    q[base.position_start() + 1] = 0.44
    plant.SetPositions(ctx, q)
    x = plant.GetPositionsAndVelocities(ctx)
    phases = np.array([0.5, 0.5, 0.5, 0.5]) * math.pi
    stance = np.ones(4, bool)
    plan = layer.advance_plan(np.zeros(PLAN_STATE), wb, 1.19, phases, stance, x)
    assert plan[PLAN_NEXT] == pytest.approx(0.005) and plan[PLAN_VALID] == 1.0
    assert plan[PLAN_FZ].sum() == pytest.approx(layer._mass * GRAVITY, rel=0.05)
    solved = plan.copy()
    for _ in range(4):  # no solve inside the period: the forces stay
        plan = layer.advance_plan(plan, wb, 1.19, phases, stance, x)
        np.testing.assert_array_equal(plan[1:PLAN_VALID], solved[1:PLAN_VALID])
    x_up = x.copy()
    x_up[plant.num_positions() + base.velocity_start() + 2] = 0.5  # pitch rate nose up, not predicted
    plan = layer.advance_plan(plan, wb, 1.19, phases, stance, x_up)
    assert plan[PLAN_NEXT] == pytest.approx(0.005)
    assert plan[PLAN_DISTURBANCE][1] > 0.0  # a nose-up disturbance
    for _ in range(200):
        plan[PLAN_NEXT] = 0.0
        plan = layer.advance_plan(plan, wb, 1.19, phases, stance, x_up)
    assert plan[PLAN_DISTURBANCE][1] <= 0.5 * layer._mass * GRAVITY * 0.6 + 1e-9  # PLAN_DISTURBANCE_LIMIT
    assert np.isfinite(plan).all()
