"""The retargeting step's contract (drake_gait.control.retarget) at the generator's own 1 ms sample: stance
feet on the ground without slip, swing feet clear, the phases kept, the result's fields consistent with
each other, and the deviation from the generator bounded."""

import dataclasses

import numpy as np
import pytest

from drake_gait.control.kinematics import foot_position, projected_ik
from drake_gait.control.retarget import RetargetConfig, consistency, retarget_offline, to_world
from drake_gait.core import GaitParams, generate
from drake_gait.core.profiles import parse_profile
from drake_gait.robots import table3

SPEC = table3()


def _retarget(speed: float, duration: float = 2.0, cfg: RetargetConfig | None = None):
    p = GaitParams(stance_stride=0.48)  # the 1 ms sample
    t, v = parse_profile(f"constant:{speed}", duration, p.body_length).sample(p.sample_period, duration)
    traj = generate(v, p)
    return traj, retarget_offline(traj, SPEC, cfg)


@pytest.fixture(scope="module")
def trot():
    return _retarget(2.69)


@pytest.fixture(scope="module")
def walk():
    return _retarget(1.19, 3.0)


@pytest.mark.parametrize("case", ["walk", "trot"])
def test_stance_feet_on_the_ground_without_slip_and_swing_clear(case, request):
    traj, rt = request.getfixturevalue(case)
    c = consistency(rt, traj, SPEC)
    keep = traj.t >= 0.5  # past the start's first stride
    s = c.select(keep)
    print(case, {k: round(v, 5) for k, v in s.items()})
    assert s["height_max"] < 0.002  # every stance foot within 2 mm of the ground
    assert s["slip_rms_max"] < 0.05 and s["slip_peak"] < 0.2  # m/s, over each stance, its ends included
    assert s["swing_min"] >= -1e-4  # swing feet above the ground (0.1 mm: the lift's tolerance)
    assert s["midswing_min"] >= 0.005  # and clear of it in mid-swing


def test_deviation_from_the_generator_is_bounded(walk, trot):
    for traj, rt in (walk, trot):
        keep = traj.t >= 0.5
        dq = (rt.q - traj.q)[keep]
        assert np.sqrt(np.mean(dq ** 2)) < 0.15


def test_result_fields_agree_with_each_other(trot):
    traj, rt = trot
    n = len(traj.t)
    for name in ("body_x", "body_z", "body_pitch", "body_xdot", "body_zdot", "body_pitchdot", "swing_clearance"):
        assert getattr(rt, name).shape == (n,), name
    assert rt.feet.shape == rt.feet_world.shape == (n, 4, 2) and rt.footholds.shape == rt.stance_miss.shape == (n, 4)
    qm = rt.q * SPEC.sign
    fk = np.stack([foot_position(leg, qm[:, 3 * i:3 * i + 3]) for i, leg in enumerate(SPEC.legs)], axis=1)
    assert np.abs(fk - rt.feet).max() < 1e-12
    assert np.abs(to_world(rt.body_x, rt.body_z, rt.body_pitch, rt.feet) - rt.feet_world).max() < 1e-12
    st = traj.stance.astype(bool)
    assert np.isnan(rt.footholds[~st]).all() and np.isfinite(rt.footholds[st]).all()
    assert np.abs(rt.feet_world[..., 0][st] - rt.footholds[st]).max() < 1e-6  # a stance foot is on its foothold
    assert rt.stance_miss.max() < 1e-6 and (rt.stance_miss[~st] == 0).all()
    # the velocities are the trajectory's derivatives (the spline's, against central differences)
    for pos, vel in (("body_x", "body_xdot"), ("body_z", "body_zdot"), ("body_pitch", "body_pitchdot")):
        num = np.gradient(getattr(rt, pos), traj.t)[1:-1]
        assert np.abs(num - getattr(rt, vel)[1:-1]).max() < 1e-2 * (1.0 + np.abs(num).max())
    assert np.abs(rt.qdot - np.gradient(rt.q, traj.t, axis=0)).max() < 1e-9


def test_phases_and_timing_are_the_generators(trot):
    traj, rt = trot
    c = consistency(rt, traj, SPEC)
    assert (c.stance == traj.stance.astype(bool)).all()
    assert rt.q.shape == traj.q.shape
    # the retargeted joints are continuous: no step across a stance flag's change beyond a few times the
    # generator's own largest step per sample
    assert np.abs(np.diff(rt.q, axis=0)).max() < 5 * np.abs(np.diff(traj.q, axis=0)).max()


def test_projected_ik_is_the_nearest_connected_solution():
    p = GaitParams()
    t, v = parse_profile("constant:2.69", 0.5, p.body_length).sample(p.sample_period, 0.5)
    q = generate(v, p).q[::10] * SPEC.sign
    rng = np.random.default_rng(7)
    for i, leg in enumerate(SPEC.legs):
        q0 = q[:, 3 * i:3 * i + 3]
        target = foot_position(leg, q0) + rng.uniform(-0.01, 0.01, (len(q0), 2))
        near = np.linalg.norm(target - [leg.hip_x, 0.0], axis=-1) < 0.97 * leg.length
        q1, miss = projected_ik(leg, q0, target)
        assert miss[near].max() < 1e-6  # a micrometre
        # first-order optimality: the change is orthogonal to the leg's self-motion (the Jacobian's null space)
        from drake_gait.control.kinematics import foot_jacobian
        j = foot_jacobian(leg, q1)
        null = np.cross(j[:, 0], j[:, 1])
        null /= np.linalg.norm(null, axis=-1, keepdims=True)
        assert np.abs(np.sum(null * (q1 - q0), axis=-1))[near].max() < 1e-6


@pytest.mark.parametrize("field,value", [("corner_frequency", 0.0), ("reach", 1.5), ("iterations", -1),
                                         ("clearance", -0.01), ("solve_period", float("nan"))])
def test_bad_config_is_one_clear_value_error(field, value):
    cfg = dataclasses.replace(RetargetConfig(), **{field: value})
    with pytest.raises(ValueError, match=rf"retarget\.{field} = .* is invalid: must be"):
        cfg.validate()


def test_bad_clearance_shape_is_one_clear_value_error():
    with pytest.raises(ValueError, match=r"retarget\.clearance_shape = 'flat' is invalid: must be 'sin2' or 'late'"):
        RetargetConfig(clearance_shape="flat").validate()


def _late_swing_heights(traj, rt, lo: float = 0.75, hi: float = 0.9):
    """Per hind swing (not cut by the trajectory's ends): its feet's height over the ground at swing fractions in
    [lo, hi] (the fraction as the retargeting counts it), and those fractions."""
    heights, fractions = [], []
    for i in (1, 3):
        swing = ~np.asarray(traj.stance[:, i], dtype=bool)
        edges = np.flatnonzero(np.diff(np.r_[0, swing.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            if a == 0 or b == len(swing) or traj.t[a] < 0.5:
                continue
            u = (np.arange(a, b) - a + 1) / (b - a + 1)
            sel = (u >= lo) & (u <= hi)
            heights.append(rt.feet_world[a:b, i, 1][sel] - SPEC.foot_radius)
            fractions.append(u[sel])
    return np.concatenate(heights), np.concatenate(fractions)


def test_late_clearance_keeps_the_hind_swing_off_the_ground_until_its_last_tenth(trot):
    """``clearance_shape: late``: the floor ``clearance (1 - (2u - 1)^4)`` holds a swing foot near its full clearance
    until the swing's last tenth; the default ``sin^2`` floor lets the generator's hind swing skim the ground there
    (experiments/stack/README.md: the swing foot touches down early and lands 5 cm short)."""
    traj, rt_sin2 = trot
    _, rt_late = _retarget(2.69, cfg=RetargetConfig(clearance=0.02, clearance_shape="late"))
    h_sin2, _ = _late_swing_heights(traj, rt_sin2)
    h_late, u = _late_swing_heights(traj, rt_late)
    floor = 0.02 * (1.0 - (2.0 * u - 1.0) ** 4)
    print(f"hind feet at 75-90 % of their swing: sin2 floor min {1000 * h_sin2.min():.1f} mm, "
          f"late floor min {1000 * h_late.min():.1f} mm (its floor >= {1000 * floor.min():.1f} mm)")
    assert np.all(h_late >= floor - 1e-4)
    assert h_late.min() > h_sin2.min() + 0.005


def _second_derivative(y, t):
    return np.gradient(np.gradient(y, t), t)


def test_ground_limits_make_the_trunk_acceleration_one_the_ground_can_give(trot):
    """With ``force_weight`` the trunk's planned acceleration needs no pull from the ground, stays within friction
    and within ``max_support`` body weights while a foot is down, and is ballistic in flight (measured on the 2 s
    trot: without the rows 24 % of its samples ask the ground to pull, z'' down to -33 m/s^2)."""
    traj0, rt0 = trot
    cfg = RetargetConfig(forward_corner_frequency=1.0, force_weight=0.1, iterations=80)
    traj, rt = _retarget(2.69, cfg=cfg)
    keep = traj.t >= 0.5
    down = np.asarray(traj.stance).any(axis=1)
    for label, r in (("without", rt0), ("with", rt)):
        zdd = _second_derivative(r.body_z, traj.t)[keep]
        xdd = _second_derivative(r.body_x, traj.t)[keep]
        support = (zdd + 9.81)[down[keep]]
        pull = float(np.mean(support < -0.5))
        slip = float(np.mean(np.abs(xdd[down[keep]]) > cfg.friction * np.maximum(support, 0.0) + 0.5))
        print(label, f"pull {pull:.3f}, beyond friction {slip:.3f}, z'' min {zdd.min():.1f}, max {zdd.max():.1f} m/s^2")
    assert pull < 0.02 and slip < 0.05  # within 0.5 m/s^2 of the limits (the rows hold at 10 ms knots)
    assert zdd.max() <= cfg.max_support * 9.81 - 9.81 + 2.0
    # ballistic where the knots on both sides (10 ms apart) are in flight: z'' is linear between knots
    inner = np.convolve((~down).astype(float), np.ones(21) / 21.0, mode="same") > 1.0 - 1e-9
    flight = inner[keep]
    assert flight.any() and np.all(np.abs(zdd[flight] + 9.81) < 1.0)
    c = consistency(rt, traj, SPEC).select(keep)
    assert c["height_max"] < 0.002 and c["slip_rms_max"] < 0.05  # still on the ground, without slip
    assert np.sqrt(np.mean((rt.q - traj.q)[keep] ** 2)) < 0.15


def test_speed_rows_hold_the_trunk_to_the_command():
    """``speed_weight`` trades joint deviation for the commanded speed (2 s walk at 1.19 m/s)."""
    traj, rt0 = _retarget(1.19, 2.0, RetargetConfig(forward_corner_frequency=1.0))
    _, rt = _retarget(1.19, 2.0, RetargetConfig(forward_corner_frequency=1.0, speed_weight=1.0))
    keep = traj.t >= 0.5

    def ratio(r):
        return float(np.mean(r.body_xdot[keep]) / np.mean(traj.speed[keep]))

    print(f"speed / command: without {ratio(rt0):.3f}, with {ratio(rt):.3f}")
    assert ratio(rt) > ratio(rt0) + 0.05 and abs(ratio(rt) - 1.0) < abs(ratio(rt0) - 1.0)
