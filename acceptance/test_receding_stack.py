"""Issue 12's targets for the locomotion stack (``diagrams/paper_ramp_receding_stack.yaml``: the receding window on
the dynamic plan, its one configuration), on the runs of the acceptance campaigns (see conftest.py).

The paper ramp (20 s, friction 1.0): no fall; the measured joints within 0.15 rad RMS of the generator's
references over the ramp, within 0.20 rad in every gait band (the 12 joints pooled) and no joint above 0.25 rad;
the trunk's mean speed at least 0.8 of the command's in every band; contact agreement at least 0.90 per foot over
the ramp and 0.85 per foot in every band; Table 2's footfall order measured in every band. Every other run of the
campaigns (the ramp stretched to 30 s and compressed to 14 s, the gallop and the canter held, up to 4.5 m/s and
back, a jump to 3 m/s, three seeded random profiles, friction 0.6, trunk mass +-10 %, pushes of +-40 N mid-trot
and mid-gallop): no fall (metrics.json's ``fall_criterion``: |pitch| > 0.7 rad, the trunk below 0.22 m, or a body
other than a foot on the ground).

A target the stack does not reach is a strict xfail with the number measured (``pytest.mark.xfail(strict=True,
raises=AssertionError)``, so a run that is missing or raised fails outright); at the files' configuration there is
none."""

from __future__ import annotations

import pytest
from runs import CAMPAIGNS, RAMP, cases, find, variant_metrics

BANDS = ("walk", "trot", "canter", "transverse_gallop", "rotary_gallop")


@pytest.mark.parametrize(("name", "vid"), list(cases(CAMPAIGNS)))
def test_every_run_stays_up(name, vid, acceptance_out):
    m = find(name, vid, acceptance_out).metrics
    assert not m["fell"], f"fell at {m['fall_time']} s: {m['fall_reason']}"


@pytest.fixture(scope="module")
def ramp(acceptance_out) -> dict:
    return variant_metrics(*RAMP, acceptance_out)


def test_ramp_no_fall(ramp):
    assert not ramp["fell"], f"fell at {ramp['fall_time']} s: {ramp['fall_reason']}"


def test_ramp_joints_within_0_15_rad_of_the_generator(ramp):
    assert ramp["joint_rms_error_rad"]["overall"] <= 0.15


@pytest.mark.parametrize("band", BANDS)
def test_ramp_joints_within_0_20_rad_in_every_band(ramp, band):
    assert ramp["joint_rms_error_rad"]["per_band"][band] <= 0.20


def test_ramp_no_joint_above_0_25_rad(ramp):
    worst = max(ramp["joint_rms_error_rad"]["per_joint"].items(), key=lambda kv: kv[1])
    assert worst[1] <= 0.25, worst


@pytest.mark.parametrize("band", BANDS)
def test_ramp_speed_at_least_0_8_of_the_command_in_every_band(ramp, band):
    assert ramp["mean_speed_mps"][band]["ratio"] >= 0.8


def test_ramp_contact_agreement_at_least_0_90_per_foot(ramp):
    per_foot = ramp["contact_agreement"]["per_foot"]
    assert min(per_foot.values()) >= 0.90, per_foot


@pytest.mark.parametrize("band", BANDS)
def test_ramp_contact_agreement_at_least_0_85_per_foot_in_every_band(ramp, band):
    # (the canter's left front foot: 0.79 before the files' lift_resolve / swing_frequency / every 2, 0.855 at them)
    per_foot = ramp["contact_agreement"]["per_band"][band]["per_foot"]
    assert min(per_foot.values()) >= 0.85, per_foot


@pytest.mark.parametrize("band", BANDS)
def test_ramp_footfall_order_is_table2s_in_every_band(ramp, band):
    f = ramp["footfalls"][band]
    assert f["measured_order"] == f["expected_order"], f
