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
#: (2026-12-25, evening: the frontal balance's five defaults, yaw_feedforward the fifth; the numbers without it in
#: experiments/stack3d/README.md)
FELL = {("receding_3d", "duration=30.0"): "a body on the ground at 21.71 s (3.7 m/s: the change from the canter to the "
                                          "gallop), 27.6 m; heading +64 deg at the fall",
        ("receding_3d_profiles", "profile=ramp:0:4.34:10"):
            "pitch at 9.77 s (the end of the acceleration to 4.34 m/s), 17.7 m; the yaw built in the flights, heading "
            "+15 deg (without yaw_feedforward: no fall)",
        ("receding_3d_profiles", "profile=csv:../campaigns/profiles/up_down_4p5.csv"):
            "pitch at 22.15 s (on the way down, the change from the gallop to the canter), 49.6 m; heading +13 deg",
        ("receding_3d_profiles", "random.sample=0 profile=random:smooth"):
            "trunk too low at 16.29 s, in the walk after a stop (1.18 -> 0.01 m/s over 10.3-14.4 s), 30.3 m",
        ("receding_3d_turn", "yaw_rate=0.5"): "a body on the ground at 3.41 s (the walk's single supports), 0.450 rad/s "
                                              "until then (without yaw_feedforward: no fall, 0.481 rad/s)",
        ("receding_3d_turn", "yaw_rate=-0.5"): "a body on the ground at 11.87 s of 12.6, after -7.18 rad turned at "
                                               "-0.513 rad/s (without yaw_feedforward: roll at 3.66 s)"}
#: the circle's yaw rate after 2 s where not within 15 % (both are: +0.450 until the fall at 3.41 s, -0.513 until 11.87 s)
TURN_MEASURED: dict[str, str] = {}
#: the paper ramp's targets not reached (receding_3d duration=20.0: no fall, 37.6 m)
RAMP_MEASURED = {
    "agreement": "LF 0.88 LH 0.95 RF 0.88 RH 0.93 (the front feet hover a few mm in scheduled stance)",
    "speed": {"canter": "0.795", "transverse_gallop": "0.774"},
    "order": {"canter": "no footfalls measured in the band (LF lands once in its 0.86 s window)",
              "transverse_gallop": "LF with RF, then LH, then RH (Table 2: LF, RF, LH, RH)",
              "rotary_gallop": "LF with RF, then LH with RH (Table 2: LF, RF, RH, LH)"},
}


def _ramp_target(key: str):
    """The ramp target ``key``'s test as it stands: a strict xfail while RAMP_MEASURED records it unmet."""
    return _measured(RAMP_MEASURED[key]) if key in RAMP_MEASURED else (lambda test: test)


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


@_ramp_target("no_fall")
def test_ramp_3d_no_fall(ramp):
    assert not ramp["fell"], f"fell at {ramp['fall_time']} s: {ramp['fall_reason']}"


@_ramp_target("drift")
def test_ramp_3d_lateral_drift_under_5_percent(ramp):
    assert abs(ramp["three_d"]["lateral_drift"]["ratio"]) < 0.05, ramp["three_d"]["lateral_drift"]


@_ramp_target("heading")
def test_ramp_3d_heading_change_under_10_degrees(ramp):
    assert abs(ramp["three_d"]["heading_change_rad"]) < math.radians(10.0)


@_ramp_target("agreement")
def test_ramp_3d_contact_agreement_at_least_0_9_per_foot(ramp):
    per_foot = ramp["contact_agreement"]["per_foot"]
    assert min(per_foot.values()) >= 0.9, per_foot


@_ramp_target("joints")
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
