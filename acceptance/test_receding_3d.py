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


@pytest.mark.parametrize(("name", "vid"), list(cases(CAMPAIGNS_3D)))
def test_every_3d_run_stays_up(name, vid, acceptance_out):
    m = find(name, vid, acceptance_out).metrics
    assert not m["fell"], f"fell at {m['fall_time']} s: {m['fall_reason']}"


@pytest.mark.parametrize(("name", "vid"), list(cases(["receding_3d_turn"])))
def test_the_circle_turns_within_15_percent_of_the_command(name, vid, acceptance_out):
    rate = find(name, vid, acceptance_out).metrics["three_d"]["yaw_rate_radps"]
    assert abs(rate["measured"] - rate["commanded"]) <= 0.15 * abs(rate["commanded"]), rate


@pytest.fixture(scope="module")
def ramp(acceptance_out) -> dict:
    return variant_metrics(*RAMP_3D, acceptance_out)


def test_ramp_3d_no_fall(ramp):
    assert not ramp["fell"], f"fell at {ramp['fall_time']} s: {ramp['fall_reason']}"


def test_ramp_3d_lateral_drift_under_5_percent(ramp):
    assert abs(ramp["three_d"]["lateral_drift"]["ratio"]) < 0.05, ramp["three_d"]["lateral_drift"]


def test_ramp_3d_heading_change_under_10_degrees(ramp):
    assert abs(ramp["three_d"]["heading_change_rad"]) < math.radians(10.0)


def test_ramp_3d_contact_agreement_at_least_0_9_per_foot(ramp):
    per_foot = ramp["contact_agreement"]["per_foot"]
    assert min(per_foot.values()) >= 0.9, per_foot


def test_ramp_3d_sagittal_joints_within_0_2_rad(ramp):
    assert ramp["joint_rms_error_rad"]["overall"] <= 0.2


@pytest.mark.parametrize("band", BANDS)
def test_ramp_3d_speed_at_least_0_8_of_the_command_in_every_band(ramp, band):
    assert ramp["mean_speed_mps"][band]["ratio"] >= 0.8


@pytest.mark.parametrize("band", BANDS)
def test_ramp_3d_footfall_order_is_table2s_in_every_band(ramp, band):
    f = ramp["footfalls"][band]
    assert f["measured_order"] == f["expected_order"], f
