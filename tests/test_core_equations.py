"""The paper's equations as implemented by drake_gait.core.equations (eqs 2-25, Tables 1-2)."""

import numpy as np
import pytest

from drake_gait.core import GAITS, JOINT_NAMES, LEGS, GaitParams, generate
from drake_gait.core import equations as E

P = GaitParams()
C = E.CompiledParams.build(P)
RNG = np.random.default_rng(2021)

# eqs (2)-(7) typed straight from the paper, as an independent reference
PAPER_BASIS = {
    "shoulder": lambda f, s: -0.3 + s * (0.4 * np.cos(f) + 0.1 * np.cos(2 * f + 0.6)),
    "elbow": lambda f, s: 0.45 + s * (0.3 * np.cos(f + 1.1) + 0.2 * np.cos(2 * f + 2.9)),
    "wrist": lambda f, s: 0.1 + s * (0.6 * np.cos(f + 1.8) + 0.2 * np.cos(2 * f - 2.3)),
    "hip": lambda f, s: -0.2 + s * (0.24 * np.cos(f - 0.2) + 0.03 * np.cos(2 * f + 0.9)),
    "knee": lambda f, s: 0.4 + s * (0.1 * np.cos(f + 1.7) + 0.1 * np.cos(2 * f - 2.9)),
    "hock": lambda f, s: s * (0.35 + 0.15 * np.cos(f - 0.2) + 0.16 * np.cos(2 * f + 2.9)),
}
TABLE1_FRONT_DUTY = {1.19: 0.63, 2.69: 0.41, 4.34: 0.31}


def test_basis_equals_eqs_2_to_7():
    phi = RNG.uniform(0, 2 * np.pi, size=(200, 4))
    s = RNG.uniform(0.5, 2.5, size=(200, 4))
    q, _, _ = E.basis(phi, s, C)
    for j, name in enumerate(JOINT_NAMES):
        leg, joint = name.split("_")
        i = LEGS.index(leg)
        np.testing.assert_allclose(q[:, j], PAPER_BASIS[joint](phi[:, i], s[:, i]), rtol=0, atol=1e-14)


def test_basis_derivatives_match_finite_differences():
    phi = RNG.uniform(0, 2 * np.pi, size=(50, 4))
    s = RNG.uniform(0.5, 2.5, size=(50, 4))
    h = 1e-6
    _, dq_dphi, dq_ds = E.basis(phi, s, C)
    fd_phi = (E.basis(phi + h, s, C)[0] - E.basis(phi - h, s, C)[0]) / (2 * h)
    fd_s = (E.basis(phi, s + h, C)[0] - E.basis(phi, s - h, C)[0]) / (2 * h)
    np.testing.assert_allclose(dq_dphi, fd_phi, atol=1e-8)
    np.testing.assert_allclose(dq_ds, fd_s, atol=1e-8)


def test_scaling_factors_eqs_8_9():
    s_f, s_h = E.scaling_factors(np.array([0.0, 1.0, 4.5]), P)
    np.testing.assert_allclose(s_f, [1.0, 1.0, 1.0])  # q_F = 0
    np.testing.assert_allclose(s_h, [1.0, 1.3, 2.35])  # q_H = 0.3


def test_transition_bounds_eqs_11_12():
    v = np.array(P.characteristic_speeds_bl)
    vs, ve = E.transition_bounds(v, P.transition_ratio)
    r = P.transition_ratio
    assert vs[2] == pytest.approx(v[2] - r * (v[2] - v[1]))
    assert ve[2] == pytest.approx(v[2] + r * (v[3] - v[2]))
    assert np.all(ve[:-1] < vs[1:])  # a transition zone between every pair of plateaus


def test_memberships_eq_13_corrected_rise_from_zero_to_one():
    vs, ve = C.v_start_bl, C.v_end_bl
    for i in range(1, 5):
        mu, _ = E.memberships(np.array([ve[i - 1], 0.5 * (ve[i - 1] + vs[i]), vs[i]]), C)
        np.testing.assert_allclose(mu[:, i], [0.0, 0.5, 1.0], atol=1e-12)  # eq 13 as printed gives 1 -> 0
        np.testing.assert_allclose(mu[:, i - 1], [1.0, 0.5, 0.0], atol=1e-12)
    # the paper's worked example: 0.5 BL/s is pure walk
    mu, _ = E.memberships(np.array(0.5), C)
    np.testing.assert_allclose(mu, [1, 0, 0, 0, 0])


def test_membership_derivative_matches_finite_difference():
    v = RNG.uniform(0.0, 9.0, 400)
    h = 1e-7
    mu, dmu = E.memberships(v, C)
    fd = (E.memberships(v + h, C)[0] - E.memberships(v - h, C)[0]) / (2 * h)
    kinks = np.concatenate([C.v_start_bl, C.v_end_bl])
    away = np.min(np.abs(v[:, None] - kinks[None, :]), axis=1) > 1e-5
    np.testing.assert_allclose(dmu[away], fd[away], atol=1e-6)


def test_likelihoods_sum_to_one_and_derivative():
    v = np.linspace(0.0, 10.0, 5001)
    mu, dmu = E.memberships(v, C)
    m, dm = E.likelihoods(mu, dmu, P.sensitivity)
    np.testing.assert_allclose(m.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(dm.sum(axis=1), 0.0, atol=1e-12)
    assert np.all(m > 0) and np.all(m < 1)
    h = 1e-7
    fd = (E.likelihoods(*E.memberships(v + h, C), P.sensitivity)[0]
          - E.likelihoods(*E.memberships(v - h, C), P.sensitivity)[0]) / (2 * h)
    kinks = np.concatenate([C.v_start_bl, C.v_end_bl])
    away = np.min(np.abs(v[:, None] - kinks[None, :]), axis=1) > 1e-5
    np.testing.assert_allclose(dm[away], fd[away], atol=1e-5)


@pytest.mark.parametrize("circular", [False, True])
@pytest.mark.parametrize("i", range(5))
def test_winning_gait_offsets_at_characteristic_speed(i, circular):
    v_bl = np.array(P.characteristic_speeds_bl[i])
    m, dm = E.likelihoods(*E.memberships(v_bl, C), P.sensitivity)
    assert int(np.argmax(m)) == i
    r, _ = E.blend_offsets(m, dm, C, circular)
    np.testing.assert_allclose(r, P.footfall_offsets[GAITS[i]], atol=0.02)


@pytest.mark.parametrize("circular", [False, True])
def test_offset_derivative_matches_finite_difference(circular):
    v = np.linspace(0.1, 9.0, 3001)
    h = 1e-7

    def offs(x):
        m, dm = E.likelihoods(*E.memberships(x, C), P.sensitivity)
        return E.blend_offsets(m, dm, C, circular)

    r, dr = offs(v)
    fd = (offs(v + h)[0] - offs(v - h)[0]) / (2 * h)
    fd = (fd + 0.5 / h) % (1 / h) - 0.5 / h  # across the 0/1 seam of the circular mean
    kinks = np.concatenate([C.v_start_bl, C.v_end_bl])
    away = np.min(np.abs(v[:, None] - kinks[None, :]), axis=1) > 1e-5
    np.testing.assert_allclose(dr[away], fd[away], atol=1e-5)
    assert np.all((r >= 0) & (r < 1))


def test_circular_blend_takes_the_short_way():
    # canter -> transverse gallop moves RH from 0 to 0.8: linear sweeps through 0.4, circular through 0.9
    v_mid = 0.5 * (C.v_end_bl[2] + C.v_start_bl[3])
    m, dm = E.likelihoods(*E.memberships(np.array(v_mid), C), P.sensitivity)
    lin, _ = E.blend_offsets(m, dm, C, False)
    circ, _ = E.blend_offsets(m, dm, C, True)
    assert lin[3] == pytest.approx(0.4, abs=0.02)
    assert circ[3] == pytest.approx(0.9, abs=0.02)


@pytest.mark.parametrize("v", sorted(TABLE1_FRONT_DUTY))
def test_duty_factor_table_1(v):
    rate, duty, swing, _, t_cycle = E.timing(np.array(v), P)
    assert duty == pytest.approx(TABLE1_FRONT_DUTY[v], abs=0.03)
    assert t_cycle * swing == pytest.approx(P.swing_time)  # T_sw constant (eq 18)
    assert rate * t_cycle == pytest.approx(1.0)
    assert duty + swing == pytest.approx(1.0)


def test_timing_at_standstill_is_finite_where_it_must_be():
    rate, duty, swing, d_duty, t_cycle = E.timing(np.array([0.0]), P)
    assert rate[0] == 0.0 and duty[0] == 1.0 and swing[0] == 0.0 and np.isfinite(d_duty[0])
    assert t_cycle[0] == np.inf
    assert E.stance_time(np.array(0.0), P) == np.inf
    w_st, w_sw = E.phase_rates(np.array(1.0), P)
    _, duty1, swing1, _, tc1 = E.timing(np.array(1.0), P)
    assert w_st == pytest.approx(np.pi / (duty1 * tc1))  # eq 20
    assert w_sw == pytest.approx(np.pi / (swing1 * tc1))  # eq 21


@pytest.mark.parametrize("smooth", [False, True])
def test_phase_kernel_maps_stance_and_swing(smooth):
    x = np.linspace(0, 1, 2001, endpoint=False)[None, :]
    duty = np.array([0.3, 0.62, 0.9])[:, None]
    phi, dphi_dx, dphi_dd, stance = E.phase_kernel(x, duty[:, 0], 1 - duty[:, 0], smooth)
    assert np.all((phi >= 0) & (phi < 2 * np.pi))
    np.testing.assert_array_equal(stance, x < duty)
    assert np.all(phi[stance] < np.pi) and np.all(phi[~stance] >= np.pi - 1e-12)
    assert np.all(np.diff(phi, axis=1) > 0)  # monotone
    assert np.all(dphi_dx > 0)
    h = 1e-7
    fd_x = (E.phase_kernel(x + h, duty[:, 0], 1 - duty[:, 0], smooth)[0]
            - E.phase_kernel(x - h, duty[:, 0], 1 - duty[:, 0], smooth)[0]) / (2 * h)
    fd_d = (E.phase_kernel(x, duty[:, 0] + h, 1 - duty[:, 0] - h, smooth)[0]
            - E.phase_kernel(x, duty[:, 0] - h, 1 - duty[:, 0] + h, smooth)[0]) / (2 * h)
    away = (np.abs(x - duty) > 1e-5) & (x > 1e-5)
    away = np.broadcast_to(away, phi.shape)
    np.testing.assert_allclose(dphi_dx[away], fd_x[away], rtol=1e-5)
    np.testing.assert_allclose(dphi_dd[away], fd_d[away], rtol=1e-4, atol=1e-6)
    # the paper's kernel is linear on each piece (eq 22): slopes pi/duty and pi/(1-duty)
    if not smooth:
        np.testing.assert_allclose(dphi_dx, np.where(stance, np.pi / duty, np.pi / (1 - duty)))
    else:
        # C1: both one-sided slopes at the bends equal 2 pi
        at_bend, _, _, _ = E.phase_kernel(duty.T, duty[:, 0], 1 - duty[:, 0], True)
        slope = E.phase_kernel(np.array([[0.0]]), duty[:, 0], 1 - duty[:, 0], True)[1][:, 0]
        np.testing.assert_allclose(slope, 2 * np.pi)


def test_leg_phase_sign_gives_the_walk_footfall_order_of_the_text():
    # text under eq (10): LF first, then RH, RF, LH at 0.25 T_cycle intervals
    t, _ = np.linspace(0, 1, 4000, endpoint=False), None
    x = E.leg_cycle_phase(t, np.array(P.footfall_offsets["walk"]))
    touchdown = [t[np.argmin(x[:, i])] for i in range(4)]
    order = [LEGS[i] for i in np.argsort(touchdown)]
    assert order == ["lf", "rh", "rf", "lh"]


def test_evaluate_at_standstill_has_no_nan():
    out = E.evaluate(np.array([0.0, 0.3, 0.99]), np.zeros(3), np.array([0.0, 1.0, -1.0]), C)
    for k, a in out.items():
        if k != "t_cycle":
            assert np.all(np.isfinite(a)), k
    assert np.all(out["stance"])  # duty 1 at v = 0: every foot on the ground
    assert np.all(out["t_cycle"] == np.inf)


def test_table_2_offsets_are_the_defaults():
    assert P.footfall_offsets["walk"] == (0.0, 0.75, 0.5, 0.25)
    assert P.footfall_offsets["trot"] == (0.0, 0.5, 0.5, 0.0)
    assert P.footfall_offsets["canter"] == (0.0, 0.7, 0.3, 0.0)
    assert P.footfall_offsets["transverse_gallop"] == (0.0, 0.5, 0.2, 0.8)
    assert P.footfall_offsets["rotary_gallop"] == (0.0, 0.6, 0.1, 0.5)


def test_offline_generation_is_vectorised_evaluate():
    v = np.full(10, 2.0)
    tr = generate(v)
    out = E.evaluate(tr.master_phase, tr.speed, np.zeros(10), C)
    np.testing.assert_array_equal(out["q"], tr.q)
