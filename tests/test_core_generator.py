"""The stateful generator and the offline generator (issue: the gait generator core)."""

import warnings

import numpy as np
import pytest

from drake_gait.core import GAITS, LEGS, GaitParams, GeneratorState, SpeedInputError, TrajectoryGenerator, generate, paper_ramp
from drake_gait.core import equations as E

P = GaitParams()
T = P.sample_period
RAMP_T, RAMP_V = paper_ramp().sample(T)  # 20 s, 0 -> 4.5 m/s, the paper's Figure 11


def step_all(speeds, params=P, gen=None):
    gen = gen or TrajectoryGenerator(params)
    rows = [gen.step(v) for v in speeds]
    return gen, {k: np.array([getattr(r, k) for r in rows]) for k in
                 ("q", "qdot", "likelihoods", "offsets", "phases", "stance", "t_cycle", "duty", "speed", "t")}


VARIANTS = [
    GaitParams(),
    GaitParams(circular_blend=True),
    GaitParams(smooth_kernel=True),
    GaitParams(speed_filter_time_constant=0.2),
    GaitParams(circular_blend=True, smooth_kernel=True, speed_filter_time_constant=0.05, q_front=0.1),
]


@pytest.mark.parametrize("params", VARIANTS, ids=["paper", "circular", "smooth", "smoother", "all"])
def test_stepping_equals_offline(params):
    rng = np.random.default_rng(7)
    speeds = np.concatenate([RAMP_V[::4][:2500], np.repeat(rng.uniform(0, 4.5, 10), 150), np.zeros(200)])
    _, st = step_all(speeds, params)
    tr = generate(speeds, params)
    for k in ("q", "qdot", "likelihoods", "offsets", "phases", "duty", "speed", "t"):
        # 1e-12 absolute, or relative for the qdot spikes (1e3 rad/s) of un-smoothed speed steps
        np.testing.assert_allclose(st[k], getattr(tr, k), rtol=1e-12, atol=1e-12, err_msg=k)
    np.testing.assert_array_equal(st["stance"], tr.stance)
    np.testing.assert_array_equal(st["t_cycle"], tr.t_cycle)


def test_offline_continues_from_a_state():
    speeds = RAMP_V[:6000]
    whole = generate(speeds)
    first = generate(speeds[:2500])
    second = generate(speeds[2500:], state=first.final_state)
    np.testing.assert_allclose(np.vstack([first.q, second.q]), whole.q, atol=1e-12)
    np.testing.assert_allclose(np.concatenate([first.t, second.t]), whole.t)


def test_save_and_restore_state_mid_run():
    gen = TrajectoryGenerator(GaitParams(speed_filter_time_constant=0.1))
    for v in RAMP_V[:3000]:
        gen.step(v)
    saved = gen.state
    restored = GeneratorState.from_array(saved.as_array())
    assert restored == saved
    a = [gen.step(v).q for v in RAMP_V[3000:4000]]
    gen.state = restored
    b = [gen.step(v).q for v in RAMP_V[3000:4000]]
    np.testing.assert_array_equal(a, b)
    other = TrajectoryGenerator(GaitParams(speed_filter_time_constant=0.1), restored)
    np.testing.assert_array_equal(a, [other.step(v).q for v in RAMP_V[3000:4000]])


def test_invalid_state_is_refused():
    gen = TrajectoryGenerator()
    with pytest.raises(ValueError, match="phase must be in"):
        gen.state = GeneratorState(phase=1.5)


def test_two_generators_are_independent():
    a, b = TrajectoryGenerator(), TrajectoryGenerator()
    ref, _ = step_all([1.0] * 500)
    for _ in range(500):
        a.step(1.0)
        b.step(3.0)
    assert a.state == ref.state
    assert a.state != b.state
    c = a.clone()
    c.step(2.0)
    assert a.state == ref.state


def test_peek_does_not_advance():
    gen = TrajectoryGenerator()
    s0 = gen.peek(2.0)
    assert gen.state.step == 0
    np.testing.assert_array_equal(s0.q, gen.step(2.0).q)
    assert gen.state.step == 1


def five_point_derivative(q):
    """4th-order central difference, so its own error (~1e-6 rad/s here) cannot hide a defect."""
    return (-q[4:] + 8 * q[3:-1] - 8 * q[1:-3] + q[:-4]) / (12 * T)


def near_events(stance, speeds, params, width=2):
    """(n, 12) mask of samples within `width` of a kernel bend (stance switch) of the joint's leg
    or of a crossing of an eq-13 kink speed (v_iS, v_iE)."""
    n = len(speeds)
    leg_switch = np.zeros((n, 4), bool)
    for leg in range(4):
        k = np.flatnonzero(np.diff(stance[:, leg].astype(int)) != 0)
        for d in range(-width, width + 2):
            leg_switch[np.clip(k + d, 0, n - 1), leg] = True
    c = E.CompiledParams.build(params)
    kinks = np.concatenate([c.v_start_bl[1:], c.v_end_bl[:-1]]) * params.body_length
    crossing = np.zeros(n, bool)
    for vk in kinks:
        k = np.flatnonzero(np.diff(np.sign(speeds - vk)) != 0)
        for d in range(-width, width + 2):
            crossing[np.clip(k + d, 0, n - 1)] = True
    return leg_switch[:, np.repeat(np.arange(4), 3)], crossing


def test_paper_ramp_continuity_and_velocity():
    tr = generate(RAMP_V)
    assert len(tr) == 20001 and tr.t[-1] == pytest.approx(20.0)  # the ramp's stated duration
    assert np.all(np.isfinite(tr.q)) and np.all(np.isfinite(tr.qdot))
    dq = np.abs(np.diff(tr.q, axis=0))
    # continuity: no sample-to-sample change larger than the fastest joint could move in 2 samples
    assert dq.max() < 2 * T * np.abs(tr.qdot).max()
    err = np.abs(five_point_derivative(tr.q) - tr.qdot[2:-2])
    bend, crossing = near_events(tr.stance, RAMP_V, P)
    bend, crossing = bend[2:-2], crossing[2:-2]
    # eq (13)'s memberships have kinks at v_iS and v_iE; eq (14)'s tanh flattens them (slope factor
    # sech^2(s/2) ~ 0.01) but the offsets' speed derivative still steps there, and with it qdot
    smooth_part = ~bend & ~crossing[:, None]
    assert smooth_part.mean() > 0.95
    # the residual (2.1e-3 rad/s at most, on ~5 rad/s) is the forward-Euler phase update's
    # half-sample lag under acceleration, T/2 d(rate)/dt, largest at low speed in swing
    assert err[smooth_part].max() < 3e-3
    # the piecewise-linear kernel (eq 22) bends at touchdown and lift-off: qdot jumps there
    assert err[bend].max() > 0.1
    assert err[crossing & ~bend.any(axis=1)].max() < 0.1  # the kinks' steps are small


def test_kernel_velocity_jump_quantified_and_removed_by_smooth_kernel():
    v = np.full(3000, 2.69)  # trot
    paper = generate(v)
    smooth = generate(v, GaitParams(smooth_kernel=True))
    bend, _ = near_events(paper.stance, v, P, width=1)
    bend = bend[1:]
    d_paper = np.abs(np.diff(paper.qdot, axis=0))
    d_smooth = np.abs(np.diff(smooth.qdot, axis=0))
    # expected size of the jump in d phi/dt at the bends: pi rate |1/swing - 1/duty|
    rate, duty, swing, _, _ = E.timing(np.array(2.69), P)
    dphi_jump = np.pi * rate * abs(1 / swing - 1 / duty)
    assert dphi_jump > 3.0  # rad/s of phase: at a trot the rate drops by 40 % at lift-off
    assert d_paper[bend].max() > 2.0  # rad/s of joint velocity within one sample
    assert d_paper[bend].max() > 5 * d_paper[~bend].max()  # a spike, not the motion's own variation
    assert d_smooth[bend].max() <= d_smooth[~bend].max()  # gone with the smooth kernel
    # stance still on [0, pi), swing on [pi, 2 pi)
    assert np.all(smooth.phases[smooth.stance] < np.pi) and np.all(smooth.phases[~smooth.stance] >= np.pi - 1e-12)
    np.testing.assert_array_equal(smooth.stance, paper.stance)
    # C1, not C2: q'' still steps at a bend, so a stencil straddling one errs by O(T dq2): 3e-3 rad/s
    assert np.abs(five_point_derivative(smooth.q) - smooth.qdot[2:-2]).max() < 5e-3  # bends included


def test_linear_blend_runs_a_leg_backwards_circular_does_not():
    lin = generate(RAMP_V)
    circ = generate(RAMP_V, GaitParams(circular_blend=True))
    d_lin = np.diff(np.unwrap(lin.phases, axis=0), axis=0)
    d_circ = np.diff(np.unwrap(circ.phases, axis=0), axis=0)
    k = np.argmin(d_lin.min(axis=1))
    assert d_lin[k, LEGS.index("rh")] < 0  # RH's offset sweeps 0 -> 0.8 faster than its phase advances
    v_bl = RAMP_V[k] / P.body_length
    c = E.CompiledParams.build(P)
    assert c.v_end_bl[2] < v_bl < c.v_start_bl[3]  # in the canter -> transverse gallop transition
    assert d_circ.min() >= 0.0  # never backwards


def test_standstill():
    _, st = step_all(np.zeros(500))
    assert np.all(np.isfinite(st["q"])) and np.all(st["qdot"] == 0)
    assert np.all(st["stance"]) and np.all(st["t_cycle"] == np.inf) and np.all(st["duty"] == 1)
    assert np.all(st["phases"] == st["phases"][0])


def test_stop_and_go_has_no_phase_jump():
    v = np.concatenate([np.linspace(2, 0, 1000), np.zeros(500), np.linspace(0, 2, 1000)])
    tr = generate(v, GaitParams(speed_filter_time_constant=0.05))
    assert np.abs(np.diff(tr.q, axis=0)).max() < 0.05


def test_speed_smoother_makes_a_step_continuous():
    v = np.concatenate([np.full(1000, 1.19), np.full(2000, 2.69)])
    raw = generate(v)
    smooth = generate(v, GaitParams(speed_filter_time_constant=0.1))
    step_raw = np.abs(np.diff(raw.q, axis=0))[999].max()
    step_smooth = np.abs(np.diff(smooth.q, axis=0))[990:1010].max()
    assert step_raw > 5 * step_smooth
    assert np.abs(np.diff(smooth.speed)).max() < 0.01  # m/s per sample
    assert smooth.speed[-1] == pytest.approx(2.69, abs=1e-6)  # settles (critically damped)
    assert smooth.speed.max() <= 2.69 + 1e-9  # no overshoot from rest


def test_beyond_last_characteristic_speed_saturates():
    v_top = P.characteristic_speeds()[-1]
    _, st = step_all(np.full(100, v_top * 1.2))
    assert np.argmax(st["likelihoods"][-1]) == GAITS.index("rotary_gallop")
    np.testing.assert_allclose(st["offsets"][-1], P.footfall_offsets["rotary_gallop"], atol=0.02)
    with pytest.warns(UserWarning, match="above max_speed = 6.0 m/s"):
        s = TrajectoryGenerator().step(9.0)
    assert s.speed == 6.0 and np.all(np.isfinite(s.q))


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_bad_speed_raises(bad):
    gen = TrajectoryGenerator()
    gen.step(1.0)
    with pytest.raises(SpeedInputError, match=r"speed command at sample 1 = .* must be a finite number"):
        gen.step(bad)
    assert gen.state.step == 1  # nothing advanced
    with pytest.raises(SpeedInputError, match="at sample 2"):
        generate([1.0, 1.0, bad])


def test_negative_speed_clamps_with_warning():
    gen = TrajectoryGenerator()
    with pytest.warns(UserWarning, match="negative speed command -0.5 m/s clamped to 0"):
        s = gen.step(-0.5)
    assert s.speed == 0.0
    with pytest.warns(UserWarning, match="negative speed"):
        tr = generate([-1.0, 1.0])
    assert tr.speed[0] == 0.0


def test_one_hour_at_1khz_keeps_phases_in_range():
    n = 3_600_000
    t = np.arange(n) * T
    v = 2.25 + 2.25 * np.sin(2 * np.pi * t / 600.0)  # every gait, many times
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tr = generate(v)
    assert np.all((tr.phases >= 0) & (tr.phases < 2 * np.pi))
    assert 0.0 <= tr.final_state.phase < 1.0
    assert np.all(np.isfinite(tr.q[-1000:]))
    # the last samples equal stepping from the state 1000 samples before the end
    gen = TrajectoryGenerator(state=GeneratorState(n - 1000, float(tr.master_phase[-1000]), float(tr.speed[-1001])))
    np.testing.assert_allclose([gen.step(x).q for x in v[-1000:]], tr.q[-1000:], atol=1e-12)


def test_footfall_order_at_each_characteristic_speed_matches_table_2():
    for gait, v_bl in zip(GAITS, P.characteristic_speeds_bl, strict=True):
        v = v_bl * P.body_length
        tr = generate(np.full(6000, v))
        starts = {}
        for i, leg in enumerate(LEGS):
            k = np.flatnonzero(np.diff(tr.stance[:, i].astype(int)) == 1) + 1
            starts[leg] = tr.t[k]
        t_cycle = tr.t_cycle[0]
        t_lf = starts["lf"][2]  # a touchdown of LF well inside the run
        measured = []
        for leg in LEGS:
            after = starts[leg][starts[leg] >= t_lf - 1e-9]
            measured.append((after[0] - t_lf) / t_cycle)
        # touchdown delays after LF, in cycles, equal Table 2's column (the leakage of eq 14 < 0.02)
        np.testing.assert_allclose(measured, P.footfall_offsets[gait], atol=0.02, err_msg=gait)
        expected_order = [LEGS[i] for i in np.argsort(P.footfall_offsets[gait], kind="stable")]
        measured_order = [LEGS[i] for i in np.argsort(np.round(measured, 2), kind="stable")]
        assert measured_order == expected_order, gait


def test_swing_time_is_constant_across_speeds():
    for v in (1.19, 2.69, 4.34):
        tr = generate(np.full(5000, v))
        s = tr.stance[:, 0].astype(int)
        up = np.flatnonzero(np.diff(s) == -1)
        down = np.flatnonzero(np.diff(s) == 1)
        down = down[down > up[0]]
        swing = (down[0] - up[0]) * T
        assert swing == pytest.approx(P.swing_time, abs=2 * T)
