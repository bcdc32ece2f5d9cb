"""Leg kinematics over the robot spec (drake_gait.control.kinematics) against the MultibodyPlant, and the
retargeting step's contract (drake_gait.control.retarget)."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from drake_gait.control.kinematics import foot_jacobian, foot_position, nearest_ik, two_link_ik
from drake_gait.control.retarget import RetargetConfig, retarget_offline
from drake_gait.core import GaitParams, generate
from drake_gait.core.profiles import parse_profile
from drake_gait.model import add_quadruped, foot_positions, set_base_pose, set_leg_positions
from drake_gait.robots import table3

SPEC = table3()


def _poses(n=20, seed=3):
    """Model-angle poses within the joint limits, leg by leg (n, 12)."""
    rng = np.random.default_rng(seed)
    lo, hi = SPEC.lower, SPEC.upper
    return lo + (hi - lo) * (0.2 + 0.6 * rng.random((n, 12)))


def test_spec_is_the_models_table3_robot():
    plant = MultibodyPlant(0.001)
    model = add_quadruped(plant, base="planar")
    plant.Finalize()
    assert SPEC.joint_names == tuple(plant.get_joint(plant.get_joint_actuator(a).joint().index()).name()
                                     for a in plant.GetJointActuatorIndices(model))
    for name, lo, hi in zip(SPEC.joint_names, SPEC.lower, SPEC.upper):
        j = plant.GetJointByName(name, model)
        assert (j.position_lower_limits()[0], j.position_upper_limits()[0]) == pytest.approx((lo, hi))
    assert SPEC.mass == pytest.approx(plant.CalcTotalMass(plant.CreateDefaultContext(), [model]))


def test_foot_position_equals_the_plants_foot_spheres():
    plant = MultibodyPlant(0.001)
    model = add_quadruped(plant, base="planar")
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    for q in _poses(5):
        set_leg_positions(plant, ctx, model, q)
        set_base_pose(plant, ctx, model, "planar", 0.0, 1.0)
        world = foot_positions(plant, ctx, model)
        for i, leg in enumerate(SPEC.legs):
            fx, fz = foot_position(leg, q[3 * i:3 * i + 3])
            assert world[i, 0] == pytest.approx(fx, abs=1e-9)
            assert world[i, 2] - 1.0 == pytest.approx(fz, abs=1e-9)


def test_jacobian_is_the_derivative_of_foot_position():
    q = _poses(6)
    eps = 1e-6
    for i, leg in enumerate(SPEC.legs):
        ql = q[:, 3 * i:3 * i + 3]
        numeric = np.stack([(foot_position(leg, ql + eps * np.eye(3)[k]) - foot_position(leg, ql - eps * np.eye(3)[k]))
                            / (2 * eps) for k in range(3)], axis=-1)
        assert np.abs(foot_jacobian(leg, ql) - numeric).max() < 1e-8


def _generator_poses(n=40):
    """Model-angle poses of the generator over a trot stride (n, 12)."""
    p = GaitParams()
    t, v = parse_profile("constant:2.69", 1.0, p.body_length).sample(p.sample_period, 1.0)
    return generate(v, p).q[:: max(1, len(t) // n)] * SPEC.sign


@pytest.mark.parametrize("solver", [two_link_ik, nearest_ik])
def test_ik_keeps_a_reachable_foot_exactly_and_moves_the_joints_little(solver):
    q = _generator_poses()
    rng = np.random.default_rng(5)
    for i, leg in enumerate(SPEC.legs):
        q0 = q[:, 3 * i:3 * i + 3]
        out = solver(leg, q0, foot_position(leg, q0))
        q_same = out[0] if isinstance(out, tuple) else out
        assert np.abs(q_same - q0).max() < 1e-6  # the generator's own foot: no change
        target = foot_position(leg, q0) + rng.uniform(-0.01, 0.01, (len(q0), 2))
        out = solver(leg, q0, target)
        q1 = out[0] if isinstance(out, tuple) else out
        ok = np.linalg.norm(foot_position(leg, q0) - [leg.hip_x, 0.0], axis=-1) < 0.47  # inside the reach
        assert ok.sum() >= 8  # (the generator keeps its legs near full extension much of the cycle)
        assert np.linalg.norm(foot_position(leg, q1) - target, axis=-1)[ok].max() < 1e-6
        # a centimetre of foot needs at most a few tenths of a radian on these 0.5 m legs
        assert np.abs(q1 - q0)[ok].max() < 0.3


def _trot_retarget():
    p = GaitParams(sample_period=0.005, stance_stride=0.48)
    t, v = parse_profile("constant:2.69", 2.0, p.body_length).sample(p.sample_period, 2.0)
    traj = generate(v, p)
    return traj, retarget_offline(traj, SPEC, RetargetConfig())


def test_retarget_keeps_timing_and_swing_clearance():
    traj, rt = _trot_retarget()
    assert rt.q.shape == traj.q.shape and np.isfinite(rt.q).all()
    keep = slice(100, None)  # past the first stride
    assert rt.swing_clearance[keep].min() > -1e-3  # no swing foot below the ground
    # a swing foot lands where the stance begins: the retargeted joints are continuous (no jump at
    # a stance flag's change beyond what 5 ms of the generator's own motion makes)
    step = np.abs(np.diff(rt.q, axis=0))[keep].max()
    gen_step = np.abs(np.diff(traj.q, axis=0))[keep].max()
    assert step < 10 * gen_step


@pytest.mark.xfail(strict=True, reason="at 5 ms samples the central difference across lift-off sees the swing's first "
                                       "step: the 2.69 m/s trot (stance_stride 0.48 m) has its stance feet within 0.4 mm of "
                                       "the ground by this small-angle formula (0.0001 mm by the exact rotation) but a slip "
                                       "peak of 0.53 m/s at the last stance sample (0.03 m/s at the generator's 1 ms sample, "
                                       "tests/test_retarget.py; measured on this revision, experiments/retarget/README.md)")
def test_retarget_puts_every_stance_foot_on_the_ground_without_slip():
    traj, rt = _trot_retarget()
    keep = slice(100, None)
    st = traj.stance[keep].astype(bool)
    f = rt.feet[keep]
    height = rt.body_z[keep, None] + rt.body_pitch[keep, None] * f[:, :, 0] + f[:, :, 1] - SPEC.foot_radius
    world_x = rt.body_x[keep, None] + f[:, :, 0] - rt.body_pitch[keep, None] * f[:, :, 1]
    slip = np.abs(np.gradient(world_x, traj.t[keep], axis=0))
    print(f"stance foot height off the ground up to {np.abs(height[st]).max() * 1000:.1f} mm, slip up to "
          f"{slip[st].max():.2f} m/s")
    assert np.abs(height[st]).max() < 0.005
    assert slip[st].max() < 0.05
