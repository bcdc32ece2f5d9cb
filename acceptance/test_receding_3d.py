"""Issue 13's targets for the free-floating 3-D robot through the planar receding stack and the frontal balance
(``diagrams/paper_ramp_receding_3d.yaml``, its one configuration; ``turn_receding_3d.yaml`` the same controller), on
the runs of the 3-D acceptance campaigns (``campaigns/receding_3d*.yaml``, see conftest.py).

The paper ramp (20 s, zero yaw rate and lateral speed): no fall; the lateral drift under 5 % of the distance; the
heading change under 10 degrees; contact agreement at least 0.9 per foot over the ramp; Table 2's footfall order
in every band; the sagittal joints within 0.2 rad RMS of the generator's references; the trunk's mean speed at
least 0.8 of the command in every band. Every other run (the ramp stretched to 30 s, the gallop held 10 s, up to
4.5 m/s and back, a seeded random profile with accelerations up to 1 m/s^2, lateral pushes of +-40 N for 0.2 s
mid-trot, the circle both ways): no fall (metrics.json's ``three_d.fall_criterion``); the circle: the yaw rate
measured after the first 2 s within 15 % of the command.

A target not reached is a strict xfail with the number measured (a run that is missing or raised fails outright)."""

from __future__ import annotations

import math

import pytest
from runs import CAMPAIGNS_3D, RAMP_3D, cases, find, variant_metrics

BANDS = ("walk", "trot", "canter", "transverse_gallop", "rotary_gallop")


def _measured(reason: str):
    """A target not reached: a strict xfail with the number measured (a missing run still fails outright)."""
    return pytest.mark.xfail(strict=True, raises=AssertionError, reason=f"measured: {reason}")


#: the runs that fell, as measured at the files' configuration (campaign, variant values) -> what was measured
FELL = {("receding_3d", "duration=20.0"): "pitch at 16.71 s (the rotary gallop's first samples), 24.0 m; the heading "
                                          "lost from 14 s, in the change from the canter to the gallop (2026-12-25)",
        ("receding_3d", "duration=30.0"): "pitch at 21.45 s (3.66 m/s: the change from the canter to the gallop), "
                                          "27.6 m; heading +43 deg at the fall",
        ("receding_3d_profiles", "profile=csv:../campaigns/profiles/up_down_4p5.csv"):
            "a body on the ground at 17.47 s (on the way down, the change from the gallop to the canter), 37.2 m; heading "
            "+50 deg at the fall",
        ("receding_3d_profiles", "random.sample=0 profile=random:smooth"):
            "a body on the ground at 15.37 s, 1 s into a stop (1.18 -> 0.01 m/s over 10.3-14.4 s), 29.9 m",
        ("receding_3d_turn", "yaw_rate=-0.5"): "roll at 3.66 s (the walk's single supports, turning right; the left "
                                               "circle holds), yaw rate -0.18 rad/s"}
#: the circle's yaw rate after 2 s, where measured
TURN_MEASURED = {"yaw_rate=-0.5": "-0.183 rad/s for -0.5 (fit over 2-3.66 s: fell at 3.66 s)"}
#: the paper ramp's targets not reached (receding_3d duration=20.0, fell at 16.71 s)
RAMP_MEASURED = {
    "no_fall": "pitch -0.74 rad at 16.71 s, in the rotary gallop's first samples",
    "drift": "7.9 % (1.91 m over 24.0 m), from the change to the gallop on",
    "heading": "+1.17 rad at the fall (lost from 14 s, in the change from the canter to the gallop)",
    "agreement": "LF 0.87 LH 0.94 RF 0.87 RH 0.91",
    "joints": "0.236 rad (per band: walk 0.150, trot 0.139, canter 0.167, transverse gallop 0.221, rotary gallop 1.01)",
    "speed": {"transverse_gallop": "0.75", "rotary_gallop": "0.38 (fell at 16.71 s)"},
    "order": {"walk": "LF, then RF with RH, then LH (Table 2: LF, RH, RF, LH)",
              "canter": "no footfalls measured in the band", "transverse_gallop": "no footfalls measured",
              "rotary_gallop": "no footfalls measured (fell at 16.71 s)"},
}


def _bands(test: str):
    return [pytest.param(b, marks=_measured(RAMP_MEASURED[test][b])) if b in RAMP_MEASURED[test] else b for b in BANDS]


def _cases_3d():
    for case in cases(CAMPAIGNS_3D):
        name, vid = case.values
        label = case.id.split(":", 1)[1]
        yield (pytest.param(name, vid, id=case.id, marks=_measured(FELL[(name, label)])) if (name, label) in FELL
               else case)


@pytest.mark.parametrize(("name", "vid"), list(_cases_3d()))
def test_every_3d_run_stays_up(name, vid, acceptance_out):
    m = find(name, vid, acceptance_out).metrics
    assert not m["fell"], f"fell at {m['fall_time']} s: {m['fall_reason']}"


def _turn_cases():
    for case in cases(["receding_3d_turn"]):
        label = case.id.split(":", 1)[1]
        yield pytest.param(*case.values, id=case.id, marks=_measured(TURN_MEASURED[label])) if label in TURN_MEASURED \
            else case


@pytest.mark.parametrize(("name", "vid"), list(_turn_cases()))
def test_the_circle_turns_within_15_percent_of_the_command(name, vid, acceptance_out):
    rate = find(name, vid, acceptance_out).metrics["three_d"]["yaw_rate_radps"]
    assert abs(rate["measured"] - rate["commanded"]) <= 0.15 * abs(rate["commanded"]), rate


@pytest.fixture(scope="module")
def ramp(acceptance_out) -> dict:
    return variant_metrics(*RAMP_3D, acceptance_out)


@_measured(RAMP_MEASURED["no_fall"])
def test_ramp_3d_no_fall(ramp):
    assert not ramp["fell"], f"fell at {ramp['fall_time']} s: {ramp['fall_reason']}"


@_measured(RAMP_MEASURED["drift"])
def test_ramp_3d_lateral_drift_under_5_percent(ramp):
    assert abs(ramp["three_d"]["lateral_drift"]["ratio"]) < 0.05, ramp["three_d"]["lateral_drift"]


@_measured(RAMP_MEASURED["heading"])
def test_ramp_3d_heading_change_under_10_degrees(ramp):
    assert abs(ramp["three_d"]["heading_change_rad"]) < math.radians(10.0)


@_measured(RAMP_MEASURED["agreement"])
def test_ramp_3d_contact_agreement_at_least_0_9_per_foot(ramp):
    per_foot = ramp["contact_agreement"]["per_foot"]
    assert min(per_foot.values()) >= 0.9, per_foot


@_measured(RAMP_MEASURED["joints"])
def test_ramp_3d_sagittal_joints_within_0_2_rad(ramp):
    assert ramp["joint_rms_error_rad"]["overall"] <= 0.2


@pytest.mark.parametrize("band", _bands("speed"))
def test_ramp_3d_speed_at_least_0_8_of_the_command_in_every_band(ramp, band):
    speed = ramp["mean_speed_mps"].get(band)
    assert isinstance(speed, dict) and speed.get("ratio") is not None, f"the {band} band not reached"
    assert speed["ratio"] >= 0.8


@pytest.mark.parametrize("band", _bands("order"))
def test_ramp_3d_footfall_order_is_table2s_in_every_band(ramp, band):
    f = ramp["footfalls"].get(band)
    assert f is not None, f"the {band} band not reached"
    assert f["measured_order"] == f["expected_order"], f
