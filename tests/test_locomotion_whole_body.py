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


def test_whole_body_ramp_runs_walk_trot_and_canter_and_pitches_over_in_the_transverse_gallop(ramp_wb):
    run, _ = ramp_wb
    # measured: pitch-over at 16.08 s (4.0 m/s commanded, transverse gallop band), 15.2 m covered
    assert run.fall.fallen and run.fall.time > 15.0, (run.fall.time, run.fall.reason)
    assert "pitch" in run.fall.reason
    assert run.trunk[-1, 0] - run.trunk[0, 0] > 12.0


@pytest.mark.xfail(strict=True, reason="pitches over at 16.08 s in the transverse gallop band (one-foot support: the "
                                       "per-step load split has no pitch moment to make); the position-mode layer "
                                       "(paper_ramp_balanced.yaml) runs the whole ramp")
def test_whole_body_ramp_never_falls(ramp_wb):
    run, _ = ramp_wb
    assert not run.fall.fallen, run.fall.reason


@pytest.mark.parametrize("gait", ["walk", "trot", "canter", "transverse_gallop"])
def test_whole_body_ramp_moves_forward_in_every_band_it_reaches_at_the_stride_geometry(ramp_wb, gait):
    run, bands = ramp_wb
    plant = load_scenario(DIAGRAMS / "paper_ramp_whole_body.yaml").scenario.plant
    b = bands[gait]
    assert b is not None, gait
    ratio = b["mean_speed"] / b["mean_command"]
    geometry = plant.stance_gains().sweep_at(b["mean_command"]) / PARAMS.stance_stride
    # measured 0.60, 0.61, 0.55, 0.54 of the command (geometry 0.54, 0.54, 0.46, 0.46)
    assert ratio > 0.4 and abs(ratio - geometry) < 0.1, (gait, ratio, geometry)


@pytest.mark.parametrize("gait, bound", [("walk", 0.87), ("trot", 0.91), ("canter", 0.82), ("transverse_gallop", 0.85)])
def test_whole_body_ramp_contact_agreement_per_band(ramp_wb, gait, bound):
    # measured overall 0.889, 0.928, 0.848, 0.870 (position-mode layer: 0.879, 0.829, 0.867, 0.765)
    _, bands = ramp_wb
    assert bands[gait]["contact_agreement"]["overall"] >= bound


@pytest.mark.xfail(strict=True, reason="per foot to the fall LF 0.837 LH 0.908 RF 0.848 RH 0.913; walk band RF 0.847, "
                                       "trot LF 0.863, canter LF 0.663, transverse LF 0.800")
def test_whole_body_ramp_reaches_ninety_percent_per_foot(ramp_wb):
    run, _ = ramp_wb
    agree = M.contact_agreement(run.contact, run.stance)
    assert not run.fall.fallen and min(agree["per_foot"].values()) >= 0.9


@pytest.mark.xfail(strict=True, reason="measured in the ramp's bands: walk LF, RF+RH, LH; trot LF, RH, LH+RF; canter "
                                       "LF+RF, LH; transverse LF, RF, LH+RH; rotary not reached. Constant walk and "
                                       "trot match (test above)")
@pytest.mark.parametrize("gait", ["walk", "trot", "canter", "transverse_gallop", "rotary_gallop"])
def test_whole_body_ramp_footfall_order_is_table2_in_every_band(ramp_wb, gait):
    _, bands = ramp_wb
    assert bands[gait] is not None and bands[gait]["footfall_order"] == bands[gait]["expected_order"]
