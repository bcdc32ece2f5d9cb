"""3-D stance-force planning (issue 13): the centroidal convex MPC (Di Carlo et al. 2018), the Raibert
foothold, and the four-joint leg's kinematics and -J^T f torques checked against MultibodyPlant."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces

from drake_gait.control.centroidal_mpc import (
    GRAVITY,
    BodyState,
    CentroidalMpc,
    MpcConfig,
    VelocityCommand,
    contact_schedule,
    raibert_foothold,
    reference_from_command,
    rot_z,
)
from drake_gait.control.leg3d import (
    abduction_angle,
    foot_jacobian_3d,
    foot_position_3d,
    from_actuator_order,
    leg_plane_target,
    stance_torques,
    to_actuator_order,
)
from drake_gait.core.params import LEGS
from drake_gait.model import JOINT_NAMES_3D, add_quadruped, foot_positions, link_name, segment_names
from drake_gait.robots.table3 import table3, table3_3d

SPEC = table3_3d()
HEIGHT = 0.52 + SPEC.com[2]  # COM height standing on straight legs (trunk at 0.52 m)


@pytest.fixture(scope="module")
def mpc():
    return CentroidalMpc(SPEC.mass, SPEC.inertia)


def _standing():
    """COM at the origin's height, feet under the hips (world), robot at rest."""
    com = np.array([0.0, 0.0, HEIGHT])
    feet = np.array([[leg.hip_x - SPEC.com[0], leg.hip_y, 0.0] for leg in SPEC.legs])
    return BodyState(position=tuple(com)), com, feet


def _moment(feet, com, forces):
    return np.cross(feet - com, forces).sum(axis=0)


def test_standing_all_feet_down_carries_the_weight_with_no_net_moment(mpc):
    state, com, feet = _standing()
    h = mpc.config.horizon
    ref = reference_from_command(state, VelocityCommand(height=HEIGHT), h, mpc.config.dt)
    plan = mpc.solve(state, ref, np.ones((h, 4), bool), feet)
    assert plan.success
    mg = SPEC.mass * GRAVITY
    for f in plan.forces:  # every knot, not only the first
        np.testing.assert_allclose(f.sum(axis=0), [0.0, 0.0, mg], atol=1e-3 * mg)
        np.testing.assert_allclose(_moment(feet, com, f), 0.0, atol=1e-2)
    # the COM is 8 cm behind the trunk's middle: the hind feet carry more
    assert plan.first[1, 2] > plan.first[0, 2] and plan.first[3, 2] > plan.first[2, 2]
    np.testing.assert_allclose(plan.states, ref, atol=1e-5)


def test_forward_and_lateral_commands_give_forces_that_way(mpc):
    state, com, feet = _standing()
    h, dt = mpc.config.horizon, mpc.config.dt
    mg = SPEC.mass * GRAVITY
    plan = mpc.solve(state, reference_from_command(state, VelocityCommand(vx=1.0, height=HEIGHT), h, dt), np.ones((h, 4), bool), feet)
    total = plan.first.sum(axis=0)
    assert total[0] > 0.2 * mg and abs(total[1]) < 1e-3 * mg  # the model is left-right symmetric
    assert plan.states[-1, 9] > 0.5  # the plan reaches most of the commanded 1 m/s within 0.3 s
    plan = mpc.solve(state, reference_from_command(state, VelocityCommand(vy=-0.5, height=HEIGHT), h, dt), np.ones((h, 4), bool), feet)
    total = plan.first.sum(axis=0)
    # mostly sideways: the fore-aft part only trims the moments of the off-centre COM and the trunk's I_xz
    assert total[1] < -0.1 * mg and abs(total[0]) < 0.05 * abs(total[1])


def test_a_yaw_rate_command_gives_a_yaw_moment_of_its_sign(mpc):
    state, com, feet = _standing()
    h, dt = mpc.config.horizon, mpc.config.dt
    moments = {}
    for rate in (0.5, -0.5):
        plan = mpc.solve(state, reference_from_command(state, VelocityCommand(yaw_rate=rate, height=HEIGHT), h, dt),
                         np.ones((h, 4), bool), feet)
        moments[rate] = _moment(feet, com, plan.first)
    assert moments[0.5][2] > 5.0 and moments[-0.5][2] < -5.0
    np.testing.assert_allclose(moments[0.5][2], -moments[-0.5][2], rtol=1e-3)


def test_friction_pyramid_and_force_bounds_hold_when_they_bind():
    cfg = MpcConfig(friction=0.4, f_min=10.0, f_max=90.0)
    mpc = CentroidalMpc(SPEC.mass, SPEC.inertia, cfg)
    _, com, feet = _standing()
    state = BodyState(rpy=(0.15, -0.1, 0.3), position=tuple(com), omega=(0.5, -0.3, 0.2), velocity=(-0.5, 0.4, -0.2))
    ref = reference_from_command(state, VelocityCommand(vx=3.0, vy=-1.0, yaw_rate=1.5, height=HEIGHT), cfg.horizon, cfg.dt)
    plan = mpc.solve(state, ref, np.ones((cfg.horizon, 4), bool), feet)
    assert plan.success
    f = plan.forces.reshape(-1, 3)
    tol = 1e-4 * cfg.f_max
    assert np.all(f[:, 2] >= cfg.f_min - tol) and np.all(f[:, 2] <= cfg.f_max + tol)
    assert np.all(np.abs(f[:, 0]) <= cfg.friction * f[:, 2] + tol)
    assert np.all(np.abs(f[:, 1]) <= cfg.friction * f[:, 2] + tol)
    # the command asks for more than the limits allow: the pyramid and the upper bound are active
    assert np.max(np.abs(f[:, :2]) / f[:, 2:]) > cfg.friction - 1e-3
    assert np.max(f[:, 2]) > cfg.f_max - 1e-2 * cfg.f_max


def test_a_trot_schedule_puts_no_force_on_swing_feet(mpc):
    state, com, feet = _standing()
    h, dt = mpc.config.horizon, mpc.config.dt
    # LF/RH half-way through stance, LH/RF half-way through swing: the pairs swap inside the horizon
    sched = contact_schedule([0.5 * math.pi, 1.5 * math.pi, 1.5 * math.pi, 0.5 * math.pi], 0.24, 0.24, h, dt)
    assert sched[0].tolist() == [True, False, False, True] and sched[-1].tolist() == [False, True, True, False]
    plan = mpc.solve(state, reference_from_command(state, VelocityCommand(vx=1.0, height=HEIGHT), h, dt), sched, feet)
    assert plan.success
    assert np.all(plan.forces[~sched] == 0.0)
    assert np.all(plan.forces[sched][:, 2] >= mpc.config.f_min - 1e-3)
    np.testing.assert_array_equal(plan.first[[1, 2]], 0.0)


def test_the_solve_is_reproducible(mpc):
    _, com, feet = _standing()
    state = BodyState(rpy=(0.05, 0.02, 0.1), position=tuple(com), omega=(0.1, 0.0, 0.2), velocity=(0.4, 0.1, 0.0))
    h, dt = mpc.config.horizon, mpc.config.dt
    ref = reference_from_command(state, VelocityCommand(vx=1.5, yaw_rate=0.5, height=HEIGHT), h, dt)
    sched = np.ones((h, 4), bool)
    sched[4:, 1] = False
    a = mpc.solve(state, ref, sched, feet)
    b = mpc.solve(state, ref, sched, feet)
    c = CentroidalMpc(SPEC.mass, SPEC.inertia).solve(state, ref, sched, feet)
    np.testing.assert_array_equal(a.forces, b.forces)
    np.testing.assert_array_equal(a.forces, c.forces)
    np.testing.assert_array_equal(a.states, c.states)


def test_the_zero_order_hold_is_exact():
    mpc = CentroidalMpc(SPEC.mass, SPEC.inertia)
    _, com, feet = _standing()
    a_d, b_d = mpc.discrete_model(0.7, feet - com)
    # the same exponential by a long Taylor series of the augmented matrix
    m = np.zeros((25, 25))
    a_c, b_c = np.zeros((13, 13)), np.zeros((13, 12))
    rz = rot_z(0.7)
    a_c[0:3, 6:9], a_c[3:6, 9:12], a_c[11, 12] = rz.T, np.eye(3), 1.0
    i_w = rz @ np.array(SPEC.inertia) @ rz.T
    for i in range(4):
        r = feet[i] - com
        skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        b_c[6:9, 3 * i:3 * i + 3] = np.linalg.solve(i_w, skew)
        b_c[9:12, 3 * i:3 * i + 3] = np.eye(3) / SPEC.mass
    m[:13, :13], m[:13, 13:] = a_c * mpc.config.dt, b_c * mpc.config.dt
    e, term = np.eye(25), np.eye(25)
    for k in range(1, 12):
        term = term @ m / k
        e = e + term
    np.testing.assert_allclose(a_d, e[:13, :13], atol=1e-14)
    np.testing.assert_allclose(b_d, e[:13, 13:], atol=1e-14)


def _rigid_body_step(x, forces, feet, dt):
    """One explicit step of the full single-rigid-body dynamics (rotation matrix, Euler's equations with
    the gyroscopic term): not the MPC's linearised model."""
    rot, p, w, v = x
    i_w = rot @ np.array(SPEC.inertia) @ rot.T
    torque = np.cross(feet - p, forces).sum(axis=0)
    w_dot = np.linalg.solve(i_w, torque - np.cross(w, i_w @ w))
    v_dot = forces.sum(axis=0) / SPEC.mass - np.array([0.0, 0.0, GRAVITY])
    wx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    u, _, vt = np.linalg.svd(rot + dt * wx @ rot)
    return u @ vt, p + dt * v, w + dt * w_dot, v + dt * v_dot


def test_receding_horizon_on_the_rigid_body_recovers_a_roll_and_tracks_a_turn(mpc):
    _, com, feet = _standing()
    h, dt = mpc.config.horizon, mpc.config.dt
    x = (RollPitchYaw(0.12, -0.05, 0.0).ToRotationMatrix().matrix(), com.copy(), np.array([0.4, 0.0, 0.0]), np.zeros(3))
    for _ in range(34):  # ~1 s, re-solved once per knot
        rpy = RollPitchYaw(x[0]).vector()
        state = BodyState(rpy=tuple(rpy), position=tuple(x[1]), omega=tuple(x[2]), velocity=tuple(x[3]))
        ref = reference_from_command(state, VelocityCommand(yaw_rate=0.3, height=HEIGHT), h, dt)
        f = mpc.solve(state, ref, np.ones((h, 4), bool), feet).first
        for _ in range(30):
            x = _rigid_body_step(x, f, feet, dt / 30)
    rpy = RollPitchYaw(x[0]).vector()
    assert abs(rpy[0]) < 0.02 and abs(rpy[1]) < 0.02
    assert x[2][2] == pytest.approx(0.3, abs=0.03)
    assert x[1][2] == pytest.approx(HEIGHT, abs=0.01)


def _trot_on_rigid_body(mpc, vx, yaw_rate, seconds, stance_time=0.24):
    """A trot (LF+RH, then RF+LH) of the rigid body under the receding-horizon plan, each swing foot landing
    at its Raibert foothold (from the hip at touchdown). Returns the (rpy, position, velocity, omega) history
    at the solves."""
    _, com, feet = _standing()
    feet = feet.copy()
    h, dt = mpc.config.horizon, mpc.config.dt
    hips = np.array([[leg.hip_x, leg.hip_y, 0.0] for leg in SPEC.legs]) - np.array(SPEC.com)
    x = (np.eye(3), com.copy(), np.zeros(3), np.zeros(3))
    history = []
    for step in range(round(seconds / dt)):
        phases = (np.array([0.0, math.pi, math.pi, 0.0]) + math.pi * step * dt / stance_time) % (2.0 * math.pi)
        sched = contact_schedule(phases, stance_time, stance_time, h, dt)
        rot, p, w, v = x
        rpy = RollPitchYaw(rot).vector()
        history.append((rpy, p, v, w))
        hips_w = p + hips @ rot.T
        v_des = rot_z(rpy[2]) @ [vx, 0.0, 0.0]
        feet_h = np.broadcast_to(feet, (h, 4, 3)).copy()
        for i in np.flatnonzero(~sched[0]):  # a swing foot: the MPC plans with (and it lands at) its foothold
            to_touchdown = (2.0 * math.pi - phases[i]) / math.pi * stance_time
            feet[i] = feet_h[:, i] = raibert_foothold(hips_w[i], v, v_des, stance_time, height=HEIGHT,
                                                      yaw_rate_des=yaw_rate, time_to_touchdown=to_touchdown)
        state = BodyState(rpy=tuple(rpy), position=tuple(p), omega=tuple(w), velocity=tuple(v))
        ref = reference_from_command(state, VelocityCommand(vx=vx, yaw_rate=yaw_rate, height=HEIGHT), h, dt)
        f = mpc.solve(state, ref, sched, feet_h).first
        for _ in range(15):
            x = _rigid_body_step(x, f, feet, dt / 15)
    return history


def test_trot_with_raibert_footholds_holds_still_and_tracks_a_turn(mpc):
    # in place: upright, level, and where it started
    hist = _trot_on_rigid_body(mpc, 0.0, 0.0, 2.0)
    assert max(np.abs(r[:2]).max() for r, *_ in hist) < 0.03
    assert max(abs(p[2] - HEIGHT) for _, p, *_ in hist) < 0.02
    assert np.linalg.norm(hist[-1][1][:2]) < 0.1
    # turn_3d's command (issue 13): trot at 1.5 m/s with a 0.5 rad/s yaw rate; after the first second the
    # yaw rate is within 15 % of the command and the speed within 10 %
    hist = _trot_on_rigid_body(mpc, 1.5, 0.5, 2.5)
    late = hist[len(hist) * 2 // 5:]
    assert max(np.abs(r[:2]).max() for r, *_ in hist) < 0.05
    yaw = np.unwrap([r[2] for r, *_ in late])
    rate = (yaw[-1] - yaw[0]) / (mpc.config.dt * (len(late) - 1))
    assert rate == pytest.approx(0.5, rel=0.15)
    assert np.mean([np.linalg.norm(v[:2]) for _, _, v, _ in late]) == pytest.approx(1.5, rel=0.1)


def test_raibert_foothold():
    hip = np.array([0.3, 0.13, 0.4])
    t_st = 0.3
    # at the commanded speed the foot lands at the neutral point, half a stance sweep ahead of the hip
    p = raibert_foothold(hip, [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], t_st)
    np.testing.assert_allclose(p, [0.3 + 0.15, 0.13, 0.0])
    # too fast: step further ahead (to brake), by gain * error
    p_fast = raibert_foothold(hip, [1.5, 0.0, 0.0], [1.0, 0.0, 0.0], t_st, gain=0.2)
    np.testing.assert_allclose(p_fast[0], 0.3 + 0.75 * t_st + 0.2 * 0.5)
    # the default gain is the trunk pendulum's sqrt(h / g)
    p_def = raibert_foothold(hip, [0.0, 0.2, 0.0], [0.0, 0.0, 0.0], t_st, height=0.5)
    np.testing.assert_allclose(p_def[1], 0.13 + 0.1 * t_st / 0.2 * 0.2 + math.sqrt(0.5 / GRAVITY) * 0.2)
    # a left turn (yaw rate > 0) at forward speed puts the feet to the right, so the ground pushes left
    p_turn = raibert_foothold(hip, [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], t_st, yaw_rate_des=0.5, height=0.5)
    assert p_turn[1] == pytest.approx(0.13 - 0.5 * 0.5 / GRAVITY * 1.0 * 0.5)
    # the hip moves on until touchdown; vertical velocity does not count
    p_later = raibert_foothold(hip, [1.0, 0.0, 0.3], [1.0, 0.0, 0.0], t_st, time_to_touchdown=0.1, ground_z=0.02)
    np.testing.assert_allclose(p_later, [0.3 + 0.1 + 0.15, 0.13, 0.02])
    with pytest.raises(ValueError, match="stance_time"):
        raibert_foothold(hip, [1, 0, 0], [1, 0, 0], 0.0)


def test_bad_input_is_a_one_line_value_error(mpc):
    state, _, feet = _standing()
    h = mpc.config.horizon
    ref = np.zeros((h, 12))
    for bad in (np.ones((h, 3), bool), np.ones((h, 4))):
        with pytest.raises(ValueError, match="schedule"):
            mpc.solve(state, ref, bad, feet)
    with pytest.raises(ValueError, match="reference"):
        mpc.solve(state, ref[:-1], np.ones((h, 4), bool), feet)
    with pytest.raises(ValueError, match="feet"):
        mpc.solve(state, ref, np.ones((h, 4), bool), feet[:3])
    with pytest.raises(ValueError, match="mass"):
        CentroidalMpc(0.0, SPEC.inertia)
    with pytest.raises(ValueError, match="inertia"):
        CentroidalMpc(SPEC.mass, np.diag([1.0, -1.0, 1.0]))
    for cfg in (MpcConfig(friction=0.0), MpcConfig(f_min=50.0, f_max=40.0), MpcConfig(horizon=0), MpcConfig(weights=(1.0,) * 11)):
        with pytest.raises(ValueError) as err:
            CentroidalMpc(SPEC.mass, SPEC.inertia, cfg)
        assert "\n" not in str(err.value)
    with pytest.raises(ValueError, match="BodyState"):
        mpc.solve(BodyState(position=(0.0, math.nan, 0.5)), ref, np.ones((h, 4), bool), feet)


# ------------------------------------------------------------------------------------------------
# the four-joint leg (drake_gait.control.leg3d) against MultibodyPlant
# ------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def plant3d():
    plant = MultibodyPlant(0.0)
    model = add_quadruped(plant, "free", abduction=True)
    plant.Finalize()
    return plant, model


def _pose(plant, model, ctx, rng):
    x_wb = RigidTransform(RollPitchYaw(rng.uniform(-0.4, 0.4, 3)), rng.uniform(-1.0, 1.0, 3))
    plant.SetFreeBodyPose(ctx, plant.GetBodyByName("trunk", model), x_wb)
    q16 = rng.uniform(-0.5, 0.5, 16)
    for name, q in zip(JOINT_NAMES_3D, q16):
        plant.GetJointByName(name, model).set_angle(ctx, q)
    return x_wb, from_actuator_order(q16)


def test_leg_kinematics_and_jacobian_match_multibody_plant(plant3d):
    plant, model = plant3d
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(7)
    for _ in range(3):
        x_wb, q = _pose(plant, model, ctx, rng)
        feet = foot_positions(plant, ctx, model)
        for i, leg in enumerate(SPEC.legs):
            np.testing.assert_allclose(x_wb.multiply(foot_position_3d(leg, q[i])), feet[i], atol=1e-12)
            body = plant.GetBodyByName(link_name(leg.name, segment_names(leg.name)[-1]), model)
            j_v = plant.CalcJacobianTranslationalVelocity(
                ctx, JacobianWrtVariable.kV, body.body_frame(), [0.0, 0.0, -leg.segments[-1]],
                plant.world_frame(), plant.world_frame())
            cols = [plant.GetJointByName(n, model).velocity_start() for n in (leg.abduction.joint,) + leg.joints]
            np.testing.assert_allclose(x_wb.rotation().matrix() @ foot_jacobian_3d(leg, q[i]), j_v[:, cols], atol=1e-12)


def test_stance_torques_are_minus_j_transpose_f_by_drakes_inverse_dynamics(plant3d):
    # tau(f) - tau(0) of inverse dynamics at rest with a ground force f on each foot is -J^T f
    plant, model = plant3d
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(11)
    x_wb, q = _pose(plant, model, ctx, rng)
    f_world = rng.uniform(-40.0, 40.0, (4, 3)) + np.array([0.0, 0.0, 60.0])
    forces = MultibodyForces(plant)
    for i, leg in enumerate(LEGS):
        body = plant.GetBodyByName(link_name(leg, segment_names(leg)[-1]), model)
        # the point's offset from the body origin, expressed in the force's frame (world)
        p_bq_w = plant.EvalBodyPoseInWorld(ctx, body).rotation().matrix() @ [0.0, 0.0, -SPEC.legs[i].segments[-1]]
        body.AddInForce(ctx, p_bq_w, _spatial_force(f_world[i]), plant.world_frame(), forces)
    vdot = np.zeros(plant.num_velocities())
    tau = plant.CalcInverseDynamics(ctx, vdot, forces) - plant.CalcInverseDynamics(ctx, vdot, MultibodyForces(plant))
    for i, leg in enumerate(SPEC.legs):
        cols = [plant.GetJointByName(n, model).velocity_start() for n in (leg.abduction.joint,) + leg.joints]
        np.testing.assert_allclose(stance_torques(leg, q[i], f_world[i], x_wb.rotation().matrix()), tau[cols], atol=1e-9)


def _spatial_force(f):
    from pydrake.multibody.math import SpatialForce

    return SpatialForce(np.zeros(3), np.asarray(f, dtype=float))


def test_abduction_angle_and_leg_plane_target_invert_the_kinematics():
    rng = np.random.default_rng(5)
    for leg in SPEC.legs:
        q = rng.uniform(-0.45, 0.45, (20, 4))
        foot = foot_position_3d(leg, q)
        np.testing.assert_allclose(abduction_angle(leg, foot, clip=False), q[:, 0], atol=1e-12)
        a = np.cumsum(q[:, 1:], axis=-1)
        sag = np.stack([leg.hip_x - np.sum(np.asarray(leg.segments) * np.sin(a), -1),
                        -np.sum(np.asarray(leg.segments) * np.cos(a), -1)], -1)
        np.testing.assert_allclose(leg_plane_target(leg, foot, q[:, 0]), sag, atol=1e-12)
        far = foot_position_3d(leg, [0.9, 0.0, 0.0, 0.0])
        assert abduction_angle(leg, far) == leg.abduction.upper
    with pytest.raises(ValueError, match="abduction"):
        foot_position_3d(table3().legs[0], np.zeros(4))


def test_actuator_order_round_trip():
    per_leg = np.arange(16.0).reshape(4, 4)
    vec = to_actuator_order(per_leg)
    names = np.array([[f"{leg.abduction.joint}"] + list(leg.joints) for leg in SPEC.legs])
    assert [names.ravel()[int(v)] for v in vec] == list(JOINT_NAMES_3D)
    np.testing.assert_array_equal(from_actuator_order(vec), per_leg)
