"""The stance layer's whole-body torque mode (drake_gait.whole_body, PlantConfig.controller = "whole_body").

Every number is measured from the plant's contact results and trunk pose through the report pipeline
(``drake_gait.run.simulate``: scenario file -> GaitGenerator -> layer -> actuation input), the path
``drake-gait run`` takes. Bounds are the measured values of docs/locomotion.md (finding 18) rounded
down; unmet targets are strict xfails with the measured numbers in their reasons.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from drake_gait import metrics as M
from drake_gait.closed_loop import PlantConfig, simulate
from drake_gait.core.params import GaitParams
from drake_gait.run import simulate as run_scenario
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"
PARAMS = GaitParams()
SETTLE = 1.0


def _run(name):
    return run_scenario(load_scenario(DIAGRAMS / f"{name}.yaml"), record=False)


@pytest.fixture(scope="module")
def walk_wb():
    return _run("walk_whole_body")


@pytest.fixture(scope="module")
def trot_wb():
    return _run("trot_whole_body")


@pytest.mark.parametrize("gait", ["walk", "trot"])
def test_whole_body_walk_and_trot_agree_ninety_percent_per_foot_in_table2_order(gait, request):
    run = request.getfixturevalue(f"{gait}_wb")
    assert not run.fall.fallen, run.fall.reason
    sel = run.t >= SETTLE
    agree = M.contact_agreement(run.contact[sel], run.stance[sel])
    # measured walk 0.943 0.955 0.954 0.956, trot 0.940 0.984 0.943 0.985 (LF LH RF RH)
    assert min(agree["per_foot"].values()) >= 0.92, agree
    assert agree["overall"] >= 0.94
    assert M.footfall_order(run.contact, run.t, (SETTLE, run.t[-1])) == M.expected_order(gait)
    assert np.abs(run.trunk[sel, 4]).max() < math.radians(6.0)  # measured 1.7 deg walk, 3.6 deg trot


@pytest.mark.parametrize("gait", ["walk", "trot"])
def test_whole_body_walk_and_trot_move_forward_at_the_stride_geometry(gait, request):
    run = request.getfixturevalue(f"{gait}_wb")
    sel = run.t >= SETTLE
    plant = load_scenario(DIAGRAMS / f"{gait}_whole_body.yaml").scenario.plant
    geometry = plant.stance_sweep / PARAMS.stance_stride  # 0.356 / 0.66 = 0.54
    ratio = M.mean_speed(run.t[sel], run.trunk[sel, 0]) / run.command[sel].mean()
    # measured 0.58 (0.687 of 1.19 m/s) and 0.61 (1.647 of 2.69 m/s)
    assert abs(ratio - geometry) < 0.1, (ratio, geometry)


def test_whole_body_beats_the_position_mode_layer_on_the_front_feet():
    """Side by side at the same speeds, closed_loop.simulate: the balanced layer (eq 27's PD) against
    the torque mode with the walk scenario's parameters."""
    wb = load_scenario(DIAGRAMS / "walk_whole_body.yaml").scenario.plant
    for speed in (1.19, 2.69):
        runs = [simulate(speed, 3.0, cfg, PARAMS) for cfg in (PlantConfig(stance_layer=True), wb)]
        front = [min(M.contact_agreement(r.contact[r.t >= SETTLE], r.desired_stance[r.t >= SETTLE])["per_foot"][f]
                     for f in ("lf", "rf")) for r in runs]
        assert not runs[1].fall.fallen
        assert front[1] >= front[0] + 0.08, (speed, front)  # measured 0.778 -> 0.945, 0.805 -> 0.921


# ---- the paper's ramp ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ramp_wb():
    run = _run("paper_ramp_whole_body")
    bands = M.band_summary(run.t, run.command, run.trunk[:, 0], run.contact, run.stance, PARAMS)
    return run, bands


def test_whole_body_ramp_runs_every_band_and_pitches_over_in_the_last_quarter_second(ramp_wb):
    run, _ = ramp_wb
    # measured: pitch-over at 19.76 s of 20 (4.50 m/s commanded, rotary gallop band), 24.5 m covered;
    # without the gallop schedule's sweep-centre shift it fell at 16.08 s, without any gallop values at 13.7 s
    assert run.fall.fallen and run.fall.time > 19.0, (run.fall.time, run.fall.reason)
    assert "pitch" in run.fall.reason
    assert run.trunk[-1, 0] - run.trunk[0, 0] > 20.0


@pytest.mark.xfail(strict=True, reason="pitches over at 19.76 s in the rotary gallop band (one-foot support: the per-"
                                       "step load split has no pitch moment to make; docs/locomotion.md finding 18); "
                                       "the position-mode layer (paper_ramp_balanced.yaml) runs the whole ramp")
def test_whole_body_ramp_never_falls(ramp_wb):
    run, _ = ramp_wb
    assert not run.fall.fallen, run.fall.reason


@pytest.mark.parametrize("gait", ["walk", "trot", "canter", "transverse_gallop", "rotary_gallop"])
def test_whole_body_ramp_moves_forward_in_every_band_at_the_stride_geometry(ramp_wb, gait):
    run, bands = ramp_wb
    plant = load_scenario(DIAGRAMS / "paper_ramp_whole_body.yaml").scenario.plant
    b = bands[gait]
    assert b is not None, gait
    ratio = b["mean_speed"] / b["mean_command"]
    geometry = plant.stance_gains().sweep_at(b["mean_command"]) / PARAMS.stance_stride
    # measured 0.60, 0.61, 0.51, 0.53, 0.53 of the command (geometry 0.54, 0.54, 0.46, 0.46, 0.46)
    assert ratio > 0.4 and abs(ratio - geometry) < 0.1, (gait, ratio, geometry)


@pytest.mark.parametrize("gait, bound", [("walk", 0.87), ("trot", 0.91), ("canter", 0.73), ("transverse_gallop", 0.78),
                                         ("rotary_gallop", 0.80)])
def test_whole_body_ramp_contact_agreement_per_band(ramp_wb, gait, bound):
    # measured overall 0.889, 0.928, 0.747, 0.801, 0.815 (position-mode layer: 0.879, 0.829, 0.867, 0.765, 0.799)
    _, bands = ramp_wb
    assert bands[gait]["contact_agreement"]["overall"] >= bound


@pytest.mark.xfail(strict=True, reason="per foot to the fall LF 0.835 LH 0.845 RF 0.850 RH 0.877; lowest per band: walk "
                                       "RF 0.847, trot LF 0.863, canter LF 0.642, transverse RH 0.751, rotary LH 0.712")
def test_whole_body_ramp_reaches_ninety_percent_per_foot(ramp_wb):
    run, _ = ramp_wb
    agree = M.contact_agreement(run.contact, run.stance)
    assert not run.fall.fallen and min(agree["per_foot"].values()) >= 0.9


_ORDER_XFAIL = pytest.mark.xfail(strict=True, reason="measured in the ramp's bands: walk LF, RF+RH, LH; trot LF, RH, "
                                                     "LH+RF; canter and transverse gallop none (fewer than two clean "
                                                     "touchdowns of a foot). Constant walk and trot match (test above)")


@pytest.mark.parametrize("gait", [pytest.param("walk", marks=_ORDER_XFAIL), pytest.param("trot", marks=_ORDER_XFAIL),
                                  pytest.param("canter", marks=_ORDER_XFAIL),
                                  pytest.param("transverse_gallop", marks=_ORDER_XFAIL), "rotary_gallop"])
def test_whole_body_ramp_footfall_order_is_table2_in_every_band(ramp_wb, gait):
    # the rotary gallop band matches: LF, RF, RH, LH
    _, bands = ramp_wb
    assert bands[gait] is not None and bands[gait]["footfall_order"] == bands[gait]["expected_order"]
