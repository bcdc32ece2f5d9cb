"""The stance layer beyond the paper (drake_gait.balance, ``controller: !StanceLayer``) on the planar base.

Every number is measured from the plant's contact results and trunk pose, through the report
pipeline (``drake_gait.run.simulate``: the scenario file -> GaitGenerator -> stance layer -> plant),
the same path ``drake-gait run`` takes. The bounds are the measured values (experiments/locomotion/
findings.md, findings 15-17) rounded down; the brief's targets that the layer does not reach are
strict xfails with the measured numbers in their reasons.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from drake_gait import metrics as M
from drake_gait.balance import StanceBand, StanceBandGains, StanceGains, StanceLayer, _fk, _ik, _rates, default_stance_bands
from drake_gait.closed_loop import PlantConfig, validate_controller
from drake_gait.controllers import PitchBalance, PlantPd, Stack, Stack3d, WholeBody
from drake_gait.controllers import StanceLayer as StanceLayerConfig
from drake_gait.core.params import GaitParams
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"
PARAMS = GaitParams()
SETTLE = 1.0  # s discarded at the start of constant-speed runs
#: the trunk speed the layer's stride geometry predicts, as a fraction of the command: every stance
#: foot sweeps `sweep` backward while eq 19's stance time assumes the dog's stance_stride
STRIDE_RATIO = StanceGains().sweep / PARAMS.stance_stride


def _run(name, overrides=None):
    return simulate(load_scenario(DIAGRAMS / f"{name}.yaml", overrides), record=False)


@pytest.fixture(scope="module")
def walk_b():
    return _run("walk_balanced")


@pytest.fixture(scope="module")
def trot_b():
    return _run("trot_balanced")


@pytest.fixture(scope="module")
def ramp_b():
    run = _run("paper_ramp_balanced")
    bands = M.band_summary(run.t, run.command, run.trunk[:, 0], run.contact, run.stance, PARAMS,
                           height=run.foot_height)
    return run, bands


# ---- the layer's pieces ------------------------------------------------------------------------


@pytest.mark.parametrize("front", [True, False])
def test_inverse_kinematics_puts_the_foot_where_asked_on_the_anatomical_branch(front):
    lengths = (0.2, 0.2, 0.1)
    for x, z, a3 in ((0.21, -0.42, -0.7), (0.0, -0.42, 0.0), (-0.21, -0.42, 0.6), (0.1, -0.3, 0.3)):
        q1, q2, q3, _ = _ik(x, z, a3, lengths, front)
        assert _fk(q1, q2, q3, lengths) == pytest.approx((x, z), abs=1e-9)
        assert q1 + q2 + q3 == pytest.approx(a3)
        # the front elbow points back (model elbow < 0), the hind knee forward (model knee > 0)
        assert (q2 < 0.0) if front else (q2 > 0.0)


def test_rate_solution_is_the_derivative_of_the_inverse_kinematics():
    lengths, eps = (0.2, 0.2, 0.1), 1e-6
    x, z, a3, vx, vz, a3dot = 0.1, -0.38, 0.2, 0.7, -0.3, 1.5
    q0 = np.array(_ik(x, z, a3, lengths, True)[:3])
    q1 = np.array(_ik(x + vx * eps, z + vz * eps, a3 + a3dot * eps, lengths, True)[:3])
    rates = _rates(vx, vz, _ik(x, z, a3, lengths, True)[3], -a3dot, lengths)
    np.testing.assert_allclose(rates, (q1 - q0) / eps, rtol=1e-4, atol=1e-4)


def test_load_split_meets_the_total_shifts_load_with_the_moment_and_keeps_every_foot_loaded():
    x = np.array([0.45, -0.15, 0.30])  # lever arms from the COM: two front feet, one hind
    w = np.ones(3)
    level = StanceLayer._split(x, w, 206.0, 0.0, 40.0)
    nose_up = StanceLayer._split(x, w, 206.0, 20.0, 40.0)
    assert level.sum() == pytest.approx(206.0) and nose_up.sum() == pytest.approx(206.0)
    assert (nose_up * x).sum() > (level * x).sum() + 10.0  # the moment moves load forward
    # a front pair alone (one x) cannot make a moment: equal shares, finite
    pair = StanceLayer._split(np.array([0.38, 0.38]), np.ones(2), 206.0, 50.0, 40.0)
    np.testing.assert_allclose(pair, [103.0, 103.0], rtol=1e-6)
    # a moment the feet cannot make with positive loads: the floor holds, the total has priority
    f = StanceLayer._split(x, w, 206.0, 200.0, 40.0)
    assert f.min() >= 40.0 - 1e-9 and f.sum() == pytest.approx(206.0)


def test_scenario_files_turn_the_layer_on_only_in_the_balanced_scenarios():
    for path in DIAGRAMS.glob("*.yaml"):
        controller = load_scenario(path).scenario.controller
        assert isinstance(controller, StanceLayerConfig) == path.stem.endswith("_balanced"), path.name
        # (the torque mode's files, the loop the stack replaces, are in experiments/locomotion/whole_body/)
        assert not isinstance(controller, WholeBody), path.name
        # (the *_3d files drive the free-floating 3-D robot with the 3-D stack: tests/test_3d_scenarios.py)
        assert isinstance(controller, Stack3d) == path.stem.endswith("_3d"), path.name
        # (the *_stack files run the locomotion stack: tests/test_locomotion_stack.py)
        assert isinstance(controller, Stack) == path.stem.endswith("_stack"), path.name
        assert isinstance(controller, PlantPd) == (not path.stem.endswith(("_balanced", "_3d", "_stack"))), \
            path.name


def test_stance_layer_refuses_the_free_base():
    for controller in (StanceLayerConfig(), WholeBody()):
        with pytest.raises(ValueError, match="PlantConfig.base = 'free' must be 'planar' under controller"):
            validate_controller(controller, PlantConfig(base="free"))
    validate_controller(PitchBalance(), PlantConfig(base="free"))  # (refused when the diagram is built)


# ---- constant walk and trot (issue 3 with the layer on) ----------------------------------------


@pytest.mark.parametrize("gait", ["walk", "trot"])
def test_balanced_walk_and_trot_move_forward_upright_in_table2_order(gait, request):
    run = request.getfixturevalue(f"{gait}_b")
    assert not run.fall.fallen, run.fall.reason
    sel = run.t >= SETTLE
    v = M.mean_speed(run.t[sel], run.trunk[sel, 0])
    # measured 0.79 m/s of 1.19 (walk), 1.83 of 2.69 (trot): the stride geometry, 0.64 of the command
    assert abs(v / run.command[sel].mean() - STRIDE_RATIO) < 0.08
    assert np.abs(run.trunk[sel, 4]).max() < math.radians(6.0)  # measured < 3 deg (paper trot: 28)
    agree = M.contact_agreement(run.contact[sel], run.stance[sel])
    assert agree["overall"] >= 0.84  # measured 0.869 walk, 0.857 trot (paper: 0.58, 0.59)
    assert min(agree["per_foot"].values()) >= 0.72  # measured LF 0.747 walk, RF 0.791 trot
    order = M.footfall_order(run.contact, run.t, (SETTLE, run.t[-1]), height=run.foot_height)
    assert order == M.expected_order(gait)


@pytest.mark.xfail(strict=True, reason="front feet agree only ~0.75-0.81 (walk LF 0.747 RF 0.774, trot LF 0.809 RF 0.791): "
                                       "they leave the ground late in stance (findings 15-17; the whole-body torque mode reaches it, "
                                       "tests/test_locomotion_whole_body.py)")
@pytest.mark.parametrize("gait", ["walk", "trot"])
def test_balanced_walk_and_trot_reach_ninety_percent_per_foot(gait, request):
    run = request.getfixturevalue(f"{gait}_b")
    sel = run.t >= SETTLE
    agree = M.contact_agreement(run.contact[sel], run.stance[sel])
    assert min(agree["per_foot"].values()) >= 0.9


def test_layer_beats_the_paper_faithful_loop_side_by_side():
    for speed in (1.19, 2.69):
        same = {"profile": f"constant:{speed}", "duration": 2.5}
        paper, layer = _run("walk", same), _run("walk_balanced", same)
        agree = [M.contact_agreement(r.contact[r.t >= SETTLE], r.stance[r.t >= SETTLE])["overall"]
                 for r in (paper, layer)]
        pitch = [np.abs(r.column("pitch")[r.t >= SETTLE]).max() for r in (paper, layer)]
        assert agree[1] >= agree[0] + 0.2, (speed, agree)  # measured 0.583 -> 0.875, 0.570 -> 0.860
        if speed > 2.0:  # the paper's trot pitches 28 deg; both walks stay within 2 deg
            assert pitch[1] < 0.5 * pitch[0], (speed, pitch)


# ---- the paper's ramp ----------------------------------------------------------------------------


def _stride_ratio(v):
    """The stride geometry's speed ratio at commanded speed ``v``: the layer's sweep there (it shrinks
    from 0.42 to 0.34 m between 2.8 and 3.2 m/s) over eq 19's stance stride."""
    return default_stance_bands()[0].sweep_at(StanceGains(), v) / PARAMS.stance_stride


def test_balanced_ramp_never_falls(ramp_b):
    # measured: no fall over the 20 s (with a constant 0.42 m sweep: pitch-over at 14.69 s, 3.7 m/s).
    # A sensitive point: the band's sweep 0.33 or 0.35 m, or reaching it at 3.1 / 3.3 m/s, fall at
    # 14.65-16.3 s (experiments/locomotion/findings.md, finding 17)
    run, _ = ramp_b
    assert not run.fall.fallen, run.fall.reason


@pytest.mark.parametrize("gait", ["walk", "trot", "canter", "transverse_gallop", "rotary_gallop"])
def test_balanced_ramp_moves_forward_in_every_band_at_the_stride_geometry(ramp_b, gait):
    _, bands = ramp_b
    assert bands[gait] is not None, gait
    ratio = bands[gait]["mean_speed"] / bands[gait]["mean_command"]
    # measured 0.70, 0.68, 0.58, 0.48, 0.52 of the command (geometry 0.64, 0.64, 0.52, 0.52, 0.52)
    assert ratio > 0.4, (gait, ratio)
    assert abs(ratio - _stride_ratio(bands[gait]["mean_command"])) < 0.08, (gait, ratio)


@pytest.mark.parametrize("gait, bound", [("walk", 0.85), ("trot", 0.80), ("canter", 0.84),
                                         ("transverse_gallop", 0.74), ("rotary_gallop", 0.77)])
def test_balanced_ramp_contact_agreement_per_band(ramp_b, gait, bound):
    # measured overall 0.879, 0.829, 0.867, 0.765, 0.799 (paper-faithful: 0.53, 0.59, 0.59, 0.60, 0.62)
    _, bands = ramp_b
    assert bands[gait]["contact_agreement"]["overall"] >= bound


_ORDER_XFAIL = pytest.mark.xfail(strict=True, reason="measured in the ramp's bands: walk LF, RF+RH, LH; canter none "
                                                     "(fewer than two LF footfalls); transverse and rotary gallop LF+RF, "
                                                     "RH, LH. Constant walk and trot do match (test above)")


@pytest.mark.parametrize("gait", [pytest.param("walk", marks=_ORDER_XFAIL), "trot",
                                  pytest.param("canter", marks=_ORDER_XFAIL),
                                  pytest.param("transverse_gallop", marks=_ORDER_XFAIL),
                                  pytest.param("rotary_gallop", marks=_ORDER_XFAIL)])
def test_balanced_ramp_footfall_order_is_table2_in_every_band(ramp_b, gait):
    # (the trot band: LF, RH, LH+RF from contact alone; a front foot losing its load in place is no footfall)
    _, bands = ramp_b
    assert bands[gait] is not None and bands[gait]["footfall_order"] == bands[gait]["expected_order"]


@pytest.mark.xfail(strict=True, reason="overall 0.820 over the whole ramp; per foot LF 0.769 LH 0.869 RF 0.767 RH 0.875")
def test_balanced_ramp_reaches_ninety_percent_agreement(ramp_b):
    run, _ = ramp_b
    agree = M.contact_agreement(run.contact, run.stance)
    assert agree["overall"] >= 0.9 and min(agree["per_foot"].values()) >= 0.9


def test_gallop_sweep_shrinks_only_above_the_trot():
    g, (band,) = StanceGains(), StanceLayerConfig().bands
    assert band.sweep_at(g, 1.19) == band.sweep_at(g, 2.69) == g.sweep == pytest.approx(0.42)
    assert band.sweep_at(g, 3.0) == pytest.approx(0.38)
    assert band.sweep_at(g, 3.2) == band.sweep_at(g, 4.5) == pytest.approx(0.34)
    assert StanceBand(gains=StanceBandGains()).sweep_at(g, 4.5) == pytest.approx(0.42)
