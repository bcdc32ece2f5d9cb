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
