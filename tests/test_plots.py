"""`drake-gait plot` and the pure helpers behind its figures (drake_gait/plots.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib import image as mpimg

from drake_gait import plots
from drake_gait.cli import main
from drake_gait.core import GAITS, JOINT_NAMES, LEGS, GaitParams, generate
from drake_gait.core.profiles import paper_ramp

ALL_FILES = (
    "fig04_basis.png", "fig05_basis_polar.png", "fig07_likelihoods.png", "fig11_speed.png", "fig12_offsets.png",
    "fig13_cycle.png", "fig14_time_offsets.png", "fig15_phases.png", "fig16_walk_to_canter.png",
    "fig17_canter_to_transverse.png", "fig18_transverse_to_rotary.png", "fig19_footfalls.png",
    "kernel_velocity_jump.png",
)
TRANSITION_FILES = ALL_FILES[6:11]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# Table 2 read with the text under eq (10): a leg with offset R touches down R cycles after LF.
TABLE2_ORDER = {
    "walk": {"lf": 1, "rh": 2, "rf": 3, "lh": 4},  # "LF first, then RH, RF and LH"
    "trot": {"lf": 1, "rh": 1, "lh": 2, "rf": 2},  # diagonal pairs together
    "canter": {"lf": 1, "rh": 1, "rf": 2, "lh": 3},
    "transverse_gallop": {"lf": 1, "rf": 2, "lh": 3, "rh": 4},
    "rotary_gallop": {"lf": 1, "rf": 2, "rh": 3, "lh": 4},
}


def _check_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, path.name
    assert len(data) > 20_000, f"{path.name} is only {len(data)} bytes"
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 500, (path.name, img.shape)
    rgb = (img[..., :3] * 255).astype(np.uint32)
    colours = np.unique(rgb[..., 0] << 16 | rgb[..., 1] << 8 | rgb[..., 2])
    assert len(colours) > 50, f"{path.name} looks blank ({len(colours)} colours)"
    # and not one colour with a few specks: at least 2 % of the pixels differ from the background
    assert np.mean(np.any(img[..., :3] < 0.97, axis=-1)) > 0.02, path.name


@pytest.fixture(scope="module")
def ramp():
    p = GaitParams()
    t, v = paper_ramp().sample(p.sample_period)
    return p, t, v, generate(v, p)


@pytest.fixture(scope="module")
def cli_ramp_run(tmp_path_factory):
    # the CLI prints progress to stderr; a spy on write_figures keeps the messages in order
    out = tmp_path_factory.mktemp("figs")
    messages = []
    real = plots.write_figures

    def spy(params, speeds, out_dir, progress):
        return real(params, speeds, out_dir, progress=lambda m: (messages.append(m), progress(m)))

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(plots, "write_figures", spy)
        rc = main(["plot", "--profile", "paper-ramp", "--out", str(out)])
    return rc, out, messages


# ---- end to end -----------------------------------------------------------------------------


def test_plot_paper_ramp_writes_every_figure(cli_ramp_run):
    rc, out, messages = cli_ramp_run
    assert rc == 0
    for name in ALL_FILES:
        _check_png(out / name)
    # one progress message per figure, naming it; nothing skipped on the paper's ramp
    assert [m.split(":", 1)[0] for m in messages] == list(ALL_FILES)
    assert not any("skipped" in m for m in messages)


def test_plot_paper_ramp_windows_in_messages(cli_ramp_run):
    _, _, messages = cli_ramp_run
    by_file = {m.split(":", 1)[0]: m for m in messages}
    assert "walk → canter via trot" in by_file["fig16_walk_to_canter.png"]
    assert "v1E = 2.60 → v3S = 5.17 BL/s" in by_file["fig16_walk_to_canter.png"]
    assert "v3E = 5.63 → v4S = 6.08 BL/s" in by_file["fig17_canter_to_transverse.png"]
    assert "v4E = 6.54 → v5S = 7.00 BL/s" in by_file["fig18_transverse_to_rotary.png"]
    assert "five cycles boxed" in by_file["fig19_footfalls.png"]


def test_plot_constant_profile_skips_transition_figures(tmp_path, capsys):
    rc = main(["plot", "--profile", "constant:1.5", "--duration", "2", "--out", str(tmp_path)])
    assert rc == 0
    err = capsys.readouterr().err
    for name in ALL_FILES:
        if name in TRANSITION_FILES:
            assert not (tmp_path / name).exists()
            line = next(m for m in err.splitlines() if m.startswith(name))
            assert "skipped" in line, line
        else:
            _check_png(tmp_path / name)
    # 1.5 m/s = 2.5 BL/s is inside the walk's plateau: Fig 19 boxes a walk cycle and says what is missing
    line = next(m for m in err.splitlines() if m.startswith("fig19_footfalls.png"))
    assert "no walk cycle" not in line and "no trot cycle" in line


def test_write_figures_at_standstill_and_one_sample(tmp_path):
    p = GaitParams()
    msgs = []
    paths = plots.write_figures(p, np.zeros(500), tmp_path / "zero", msgs.append)
    assert {q.name for q in paths} == set(ALL_FILES) - set(TRANSITION_FILES)
    assert "no walk cycle" in next(m for m in msgs if m.startswith("fig19"))
    paths = plots.write_figures(p, np.array([1.0]), tmp_path / "one", msgs.append)
    assert len(paths) == len(ALL_FILES) - len(TRANSITION_FILES)
    with pytest.raises(ValueError):
        plots.write_figures(p, np.array([]), tmp_path / "none")


def test_decelerating_profile_draws_the_reverse_transition(tmp_path):
    p = GaitParams()
    traj = generate(np.linspace(4.5, 0.0, 4001), p)  # 4 s at 1 ms
    w = plots._window(traj, p, 0, 2)
    assert not w.rising and w.t0 < w.t1
    assert plots._window_text(w, 0, 2, p.sample_period).startswith("canter → walk via trot: v3S = 5.17 → v1E = 2.60")
    _check_png(plots.fig_joints(traj, p, tmp_path, "fig16.png", 16, 0, 2, w))


# ---- pure helpers -----------------------------------------------------------------------------


def test_crossing_time_interpolates_between_samples():
    t = np.arange(11) * 0.1
    v = np.linspace(0.0, 1.0, 11)
    assert plots.crossing_time(t, v, 0.55) == pytest.approx(0.55)
    assert plots.crossing_time(t, v, 0.3) == pytest.approx(0.3)  # exactly on a sample
    assert plots.crossing_time(t, v[::-1], 0.25) == pytest.approx(0.75)  # falling
    assert plots.crossing_time(t, v, 2.0) is None
    assert plots.crossing_time(t[:0], v[:0], 0.5) is None


def _ramp_time(v_bl, p):
    # inverse of the paper ramp v(t) = v_top (1 - cos(pi t / T)) / 2, T = 20 s, v_top = 7.5 BL/s
    return 20.0 / math.pi * math.acos(1.0 - 2.0 * v_bl / 7.5)


def test_transition_windows_on_the_paper_ramp_match_eqs_11_12(ramp):
    p, t, _, traj = ramp
    vs, ve = plots.transition_levels(p)
    assert ve[0] == pytest.approx(1.98 + 0.25 * (4.48 - 1.98))
    assert vs[2] == pytest.approx(5.40 - 0.25 * (5.40 - 4.48))
    for i, j in ((0, 2), (2, 3), (3, 4), (0, 1), (1, 3)):
        w = plots._window(traj, p, i, j)
        assert w is not None and w.rising
        assert w.v_from == pytest.approx(ve[i]) and w.v_to == pytest.approx(vs[j])
        assert w.t0 == pytest.approx(_ramp_time(ve[i], p), abs=1e-6)
        assert w.t1 == pytest.approx(_ramp_time(vs[j], p), abs=1e-6)
    w16 = plots._window(traj, p, 0, 2)
    assert (w16.t0, w16.t1) == pytest.approx((8.02, 12.47), abs=0.01)


def test_passage_window_directions_and_absence():
    t = np.arange(0, 10.001, 0.01)
    up_down = np.interp(t, [0, 4, 6, 10], [0, 5, 5, 0])
    w = plots.passage_window(t, up_down, 1.0, 3.0)
    assert w.rising and (w.t0, w.t1) == pytest.approx((0.8, 2.4))
    w = plots.passage_window(t, 5.0 - t / 2, 1.0, 3.0)  # falling only
    assert not w.rising and (w.t0, w.t1) == pytest.approx((4.0, 8.0))
    assert plots.passage_window(t, np.full_like(t, 2.0), 1.0, 3.0) is None  # inside, never crossing
    assert plots.passage_window(t, np.interp(t, [0, 5, 10], [0, 2.9, 0]), 1.0, 3.0) is None
    # leaves the low edge, dips back, then crosses: the window starts at the last exit from the low edge
    wobble = np.interp(t, [0, 2, 3, 6], [0, 2, 0.5, 3.5])
    w = plots.passage_window(t, wobble, 1.0, 3.0)
    assert w.t0 == pytest.approx(3.5) and w.t1 == pytest.approx(5.5)


def test_table2_order_from_offsets():
    p = GaitParams()
    for gait in GAITS:
        assert plots.table2_order(p.footfall_offsets[gait]) == TABLE2_ORDER[gait], gait
    # an offset a hair below one cycle is LF's next footfall, i.e. simultaneous with LF
    assert plots.table2_order((0.0, 0.5, 0.5, 0.99)) == {"lf": 1, "rh": 1, "lh": 2, "rf": 2}


@pytest.mark.parametrize("circular", [False, True])
def test_footfall_order_in_each_highlighted_cycle_matches_table2(ramp, circular):
    p, t, v, traj = ramp
    if circular:
        p = p.replace(circular_blend=True)
        traj = generate(v, p)
    times = plots.characteristic_times(t, traj.speed / p.body_length, p)
    for gait, tc in zip(GAITS, times, strict=True):
        assert tc == pytest.approx(_ramp_time(p.characteristic_speeds_bl[GAITS.index(gait)], p), abs=1e-6)
        cyc = plots.highlight_cycle(t, traj.stance, tc)
        assert cyc is not None and cyc[0] < tc + 0.5 * (cyc[1] - cyc[0])
        ff = plots.footfall_order(t, traj.stance, cyc)
        assert ff is not None, gait
        assert ff.order == TABLE2_ORDER[gait], (gait, ff.order)
        assert ff.times["lf"] == pytest.approx(cyc[0])  # the box opens on LF's heel-strike


def test_footfall_order_needs_every_leg_to_strike():
    t = np.arange(100) * 0.01
    stance = np.ones((100, 4), dtype=bool)
    assert plots.highlight_cycle(t, stance, 0.5) is None
    stance[10:20, 0] = False
    stance[60:70, 0] = False
    cyc = plots.highlight_cycle(t, stance, 0.5)
    assert cyc == pytest.approx((0.2, 0.7))
    assert plots.footfall_order(t, stance, cyc) is None  # the other legs never lift


def test_characteristic_times_inside_a_plateau_without_crossing():
    p = GaitParams()
    t = np.arange(0, 2, 0.001)
    v_bl = np.full_like(t, 2.2)  # walk plateau, never exactly v_1 = 1.98
    times = plots.characteristic_times(t, v_bl, p)
    assert times[0] == pytest.approx(0.0) and times[1:] == [None] * 4


def test_swing_time_constant_while_stance_shrinks(ramp):
    p, t, _, traj = ramp
    swings = plots.swing_durations(t, traj.stance)
    durs = np.concatenate([s[:, 1] for s in swings])
    # Sec 2.3 / Fig 19: swings last T_sw (eq 18) whatever the speed ...
    assert np.median(durs) == pytest.approx(p.swing_time, abs=0.005)
    # ... except while eq (15)'s linear blend moves RH by 0.8 cycle (trot -> transverse gallop)
    long = [(LEGS[k], s[0]) for k, sw in enumerate(swings) for s in sw if s[1] > 1.2 * p.swing_time]
    assert long and {leg for leg, _ in long} == {"rh"} and all(13.0 < t0 < 14.5 for _, t0 in long)
    # ... while the stance shrinks: compare stance widths at walk and gallop speed
    lf_stance = traj.stance[:, 0]
    lift = t[1:][~lf_stance[1:] & lf_stance[:-1]]
    land = t[1:][lf_stance[1:] & ~lf_stance[:-1]]
    widths = [(a, b - a) for a in land for b in lift[lift > a][:1]]
    early = [w for a, w in widths if 6.5 < a < 7.5]
    late = [w for a, w in widths if 17 < a < 18]
    assert early and late and min(early) > 2.5 * max(late)


def test_swing_durations_at_constant_speed_equal_swing_time():
    p = GaitParams()
    traj = generate(np.full(3000, 2.69), p)
    for sw in plots.swing_durations(traj.t, traj.stance):
        assert len(sw) >= 4
        assert np.allclose(sw[:, 1], p.swing_time, atol=2 * p.sample_period)


def test_backward_phase_under_the_linear_blend_only(ramp):
    p, t, v, traj = ramp
    w = plots._window(traj, p, 1, 3)
    sel = (t >= w.t0) & (t <= w.t1)
    back = plots.backward_phase(t[sel], traj.phases[sel])
    assert back[0] is None and back[1] is None and back[2] is None
    assert back[3] is not None and w.t0 < back[3][0] < back[3][1] < w.t1
    circ = generate(v, p.replace(circular_blend=True))
    assert plots.backward_phase(t[sel], circ.phases[sel]) == [None] * 4


def test_basis_curves_agree_with_the_generator():
    p = GaitParams()
    for speed in (1.19, 2.69, 4.34):
        traj = generate(np.full(400, speed), p)
        for leg_i, leg in enumerate(LEGS):
            curves = plots.basis_curves(traj.phases[:, leg_i], p, speed)
            for name in JOINT_NAMES:
                if name.startswith(leg + "_"):
                    q = traj.q[:, JOINT_NAMES.index(name)]
                    assert np.allclose(curves[name.split("_", 1)[1]], q, atol=1e-12), name


def test_kernel_jumps_linear_vs_smooth():
    p = GaitParams()
    lin, smo, edges, j_lin, j_smo = plots.kernel_jumps(p, 4.34)
    assert len(edges) >= 3  # lift-offs and touch-downs of two cycles
    assert np.all(lin.stance[edges, 0] != lin.stance[edges - 1, 0])
    assert j_lin > 5.0  # eq (22): dphi/dt jumps from pi/T_st to pi/T_sw
    assert j_smo < 0.1 * j_lin
    # the smooth kernel's jump is what a smooth signal changes in one sample
    assert j_smo < 2.0 * np.max(np.abs(np.diff(smo.qdot[:, JOINT_NAMES.index("lf_wrist")])))


def test_transition_names():
    assert plots.transition_name(0, 2) == "walk → canter via trot"
    assert plots.transition_name(0, 2, rising=False) == "canter → walk via trot"
    assert plots.transition_name(1, 4) == "trot → rotary gallop via canter, transverse gallop"
    assert plots.transition_name(1, 4, False) == "rotary gallop → trot via transverse gallop, canter"
