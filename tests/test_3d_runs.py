"""The 3-D scenarios in closed loop through the one run path (drake-gait run / drake_gait.run.simulate; issue 13,
items 3-5): a short walk's report with the free-base keys and plots, the lateral push both ways, the circle
(turn_3d.yaml), the gallop held and the paper ramp on the free base against issue 13's targets. The targets the
3-D stack does not reach are strict xfails carrying the measured number (experiments/stack3d/README.md). Marked
slow (tests/conftest.py): ~2 min."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from drake_gait.cli import main
from drake_gait.core.params import GAITS
from drake_gait.report import ARTEFACTS, ARTEFACTS_3D, UNITS, compute_metrics
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"


def test_drake_gait_run_on_a_short_3d_walk_writes_the_free_base_report(tmp_path):
    out = tmp_path / "walk3d"
    assert main(["run", str(DIAGRAMS / "walk_3d.yaml"), "--duration", "1.5", "--out", str(out), "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(ARTEFACTS + ARTEFACTS_3D)
    for name in ARTEFACTS_3D:
        assert (out / name).stat().st_size > 10_000, name
    m = json.loads((out / "metrics.json").read_text())
    assert m["base"] == "free" and m["simulated_s"] == pytest.approx(1.5) and m["fell"] is False
    d3 = m["three_d"]
    assert set(d3) == {"attitude_rad", "heading_change_rad", "lateral_drift", "path_length_m", "yaw_rate_radps",
                       "lateral_speed_mps", "fall_criterion", "mpc"}
    assert set(d3["attitude_rad"]) == {"roll", "pitch", "yaw"}
    # the free robot stays up and goes forward on its heading over 1.5 s
    assert d3["attitude_rad"]["roll"]["max_abs"] < 0.7 and d3["attitude_rad"]["pitch"]["max_abs"] < 0.7
    assert d3["lateral_drift"]["along_m"] > 0.5 and d3["path_length_m"] >= d3["lateral_drift"]["along_m"]
    assert abs(d3["heading_change_rad"]) < 0.35
    assert d3["yaw_rate_radps"]["measured"] is None  # not 0.5 s of samples after the 2 s settling
    assert d3["yaw_rate_radps"]["commanded"] is None and d3["lateral_speed_mps"]["commanded"] is None
    assert "|roll| > 0.7 rad" in d3["fall_criterion"] and "a body other than a foot" in d3["fall_criterion"]
    assert d3["mpc"]["solves"] == pytest.approx(1.5 / 0.03, abs=2) and d3["mpc"]["failures"] == 0
    assert m["units"] == UNITS and "three_d.heading_change_rad" in UNITS
    assert "Free base: max |roll|" in (out / "index.html").read_text()


def _run_push(force_y: float, duration: float | None = None, start: float | None = 2.0):
    loaded = load_scenario(DIAGRAMS / "push_3d.yaml", {"push.force_y": force_y, "push.start": start})
    return simulate(loaded if duration is None else dataclasses.replace(loaded, duration=duration), record=False)


def _lateral_speed(run, t):
    """The trunk's speed to the left of its heading at time ``t``, m/s."""
    k = int(np.searchsorted(run.t, t))
    yaw = run.column("yaw")[k]
    return -math.sin(yaw) * run.column("vx")[k] + math.cos(yaw) * run.column("vy")[k]


def test_the_push_acts_on_the_free_trunk():
    # at its end the trunk's lateral speed is that of the same run unpushed less about the push's impulse over
    # the robot's mass, 8 N s / 21.4 kg = 0.37 m/s, either way
    calm = _run_push(0.0, 2.3, start=None)
    for force, sign in ((-40.0, -1.0), (40.0, 1.0)):
        r = _run_push(force, 2.3)
        assert _lateral_speed(r, 1.95) == pytest.approx(_lateral_speed(calm, 1.95))  # the same run before the push
        assert _lateral_speed(r, 2.2) - _lateral_speed(calm, 2.2) == pytest.approx(sign * 0.37, abs=0.12), force


@pytest.mark.xfail(strict=True, reason="measured: fell at 3.92 s by roll (-0.70 rad), after the -40 N push to the right "
                   "at 1.5 m/s; unpushed, the same run falls at 3.63 s (issue 13: a 0.2 s push of +-40 N mid-trot, no "
                   "fall); with the stance ab/adduction damping at 5 it held (and the 8 s walk fell at 5.2 s)")
def test_a_0_2_s_push_of_40_n_to_the_right_does_not_fell_the_robot():
    r = _run_push(-40.0)
    assert not r.fall.fallen, f"fell at {r.fall.time:.2f} s: {r.fall.reason}"


@pytest.mark.xfail(strict=True, reason="measured: fell at 2.73 s by pitch (-0.71 rad), 0.5 s after the +40 N push to the "
                   "left at 1.5 m/s (issue 13: a 0.2 s push of +-40 N mid-trot, no fall); at trot_3d's 2.69 m/s the "
                   "stack already falls unpushed at 3.15 s")
def test_a_0_2_s_push_of_40_n_to_the_left_does_not_fell_the_robot():
    r = _run_push(40.0)
    assert not r.fall.fallen, f"fell at {r.fall.time:.2f} s: {r.fall.reason}"


@pytest.fixture(scope="module")
def ramp():
    run = simulate(load_scenario(DIAGRAMS / "paper_ramp_3d.yaml"), record=False)
    return run, compute_metrics(run)


@pytest.mark.xfail(strict=True, reason="measured: falls at 9.82 s (roll +0.70 rad) at 2.19 m/s commanded, at the walk "
                   "band's end (issue 13: no fall on the ramp)")
def test_ramp_3d_does_not_fall(ramp):
    run, _ = ramp
    assert not run.fall.fallen, f"fell at {run.fall.time:.2f} s: {run.fall.reason}"


def test_ramp_3d_reports_what_it_measured(ramp):
    # whatever the verdict, the run went forward upright on its heading until it ended, and every MPC solve succeeded
    run, m = ramp
    d3 = m["three_d"]
    assert m["distance_m"] > 2.0 and run.sim_time > 8.0
    assert d3["mpc"]["failures"] == 0 and d3["mpc"]["solves"] >= int(run.sim_time / 0.03)
    assert d3["yaw_rate_radps"]["commanded"] == 0.0 and math.isfinite(d3["yaw_rate_radps"]["measured"])


def test_ramp_3d_lateral_drift_under_5_percent(ramp):
    # issue 13's bound, over the ramp up to its fall at 9.82 s: measured 0.03 m over 2.93 m (1.0 %)
    assert ramp[1]["three_d"]["lateral_drift"]["ratio"] < 0.05


@pytest.mark.xfail(strict=True, reason="measured -25.4 deg (-0.443 rad) on the 3-D ramp up to its fall at 9.82 s "
                   "(issue 13: < 10 deg)")
def test_ramp_3d_heading_change_under_10_degrees(ramp):
    assert abs(math.degrees(ramp[1]["three_d"]["heading_change_rad"])) < 10.0


@pytest.mark.xfail(strict=True, reason="measured 0.73 0.78 0.78 0.71 (LF LH RF RH) on the 3-D ramp up to its fall "
                   "(issue 13: >= 0.9 per foot)")
def test_ramp_3d_contact_agreement_per_foot(ramp):
    assert min(ramp[1]["contact_agreement"]["per_foot"].values()) >= 0.9


@pytest.mark.xfail(strict=True, reason="measured 0.288 rad RMS (walk band 0.252) on the 3-D ramp up to its fall (issue 13: "
                   "within 0.2 rad): the swing is lifted to a 6 cm clearance and the trunk held lower")
def test_ramp_3d_sagittal_joints_within_0_2_rad_rms(ramp):
    assert ramp[1]["joint_rms_error_rad"]["overall"] <= 0.2


@pytest.mark.xfail(strict=True, reason="measured achieved / commanded 0.47 in the walk band, the other bands not reached "
                   "before the fall at 9.82 s (issue 13: >= 0.8 per band)")
def test_ramp_3d_speed_at_least_0_8_per_band(ramp):
    bands = ramp[1]["mean_speed_mps"]
    assert all(bands[g] is not None and bands[g]["ratio"] >= 0.8 for g in GAITS)


@pytest.mark.xfail(strict=True, reason="measured: the walk lands LF, RF+RH, LH (Table 2: LF, RH, RF, LH); trot, canter "
                   "and gallops not reached before the fall at 9.82 s (issue 13: Table 2's order in every band)")
def test_ramp_3d_table2_footfall_order_in_every_band(ramp):
    falls = ramp[1]["footfalls"]
    assert all(falls[g] is not None and falls[g]["measured_order"] == falls[g]["expected_order"] for g in GAITS)


@pytest.mark.xfail(strict=True, reason="measured: falls at 4.95 s by roll (+0.70 rad) at 2.15 m/s commanded, 0.51 m from "
                   "the start (issue 13: 0 -> 4.34 m/s in 10 s, held 10 s, no fall)")
def test_gallop_held_3d_does_not_fall():
    run = simulate(load_scenario(DIAGRAMS / "gallop_3d.yaml"), record=False)
    assert not run.fall.fallen, f"fell at {run.fall.time:.2f} s: {run.fall.reason}"


def test_turn_3d_yaw_rate_within_15_percent_without_a_fall():
    # issue 13's target on diagrams/turn_3d.yaml (one circle, 12.6 s): measured 0.544 rad/s after the first 2 s
    # (1.09 of the command), no fall, 8.9 m of path; with the stance ab/adduction damping at 5 it fell at 5.33 s
    run = simulate(load_scenario(DIAGRAMS / "turn_3d.yaml"), record=False)
    assert not run.fall.fallen, f"fell at {run.fall.time:.2f} s: {run.fall.reason}"
    d3 = compute_metrics(run)["three_d"]
    assert d3["yaw_rate_radps"]["commanded"] == pytest.approx(0.5)
    assert d3["yaw_rate_radps"]["measured"] == pytest.approx(0.5, rel=0.15)
    assert d3["heading_change_rad"] > 1.5 * math.pi


def test_the_fmu_generator_drives_the_3d_stack_as_the_python_one():
    # generator: fmu on a 3-D scenario: the same diagram with the C generator in the Python one's place
    runs = [simulate(dataclasses.replace(load_scenario(DIAGRAMS / "walk_3d.yaml", over), duration=0.3), record=False)
            for over in ({"generator": "fmu"}, {})]
    assert runs[0].loaded.scenario.generator == "fmu" and runs[0].sim_time == pytest.approx(0.3)
    np.testing.assert_allclose(runs[0].trunk, runs[1].trunk, atol=1e-9)  # measured 3e-14
    assert runs[0].extras["mpc_solves"] == runs[1].extras["mpc_solves"] == 11
