"""drake_gait.metrics on synthetic contact logs with known answers (no simulation)."""

import numpy as np
import pytest

from drake_gait import metrics as M
from drake_gait.core.params import GAITS, GaitParams


def synthetic_contact(offsets, duty=0.6, period=0.5, duration=3.0, dt=0.001):
    """Each leg in contact for the first ``duty`` of its cycle, shifted by its offset."""
    t = np.arange(0.0, duration, dt)
    phase = np.mod(t[:, None] / period - np.asarray(offsets)[None, :], 1.0)
    return t, (phase < duty).astype(float)


def test_contact_agreement_counts_equal_samples():
    measured = np.array([[1, 0, 1, 0], [1, 1, 0, 0], [0, 0, 0, 0], [1, 0, 1, 1]], float)
    desired = np.array([[1, 0, 1, 1], [1, 0, 0, 0], [0, 0, 1, 0], [1, 0, 1, 1]], float)
    a = M.contact_agreement(measured, desired)
    assert a["per_foot"] == {"lf": 1.0, "lh": 0.75, "rf": 0.75, "rh": 0.75}
    assert a["overall"] == pytest.approx(13 / 16)
    assert a["samples"] == 4
    b = M.contact_agreement(measured, desired, mask=[True, False, False, False])
    assert b["overall"] == pytest.approx(0.75) and b["samples"] == 1
    with pytest.raises(ValueError):
        M.contact_agreement(measured[:, :3], desired[:, :3])


def test_touchdowns_ignore_chatter_shorter_than_min_off():
    t = np.arange(0.0, 1.0, 0.001)
    c = np.zeros((len(t), 4))
    c[100:300, 0] = 1.0
    c[302:400, 0] = 1.0  # a 2 ms bounce: the same footfall
    c[600:800, 0] = 1.0
    td = M.touchdowns(c, t, min_off=0.03)
    np.testing.assert_allclose(td[0], [0.1, 0.6])
    assert td[1].size == 0


def test_a_contact_lost_in_place_is_no_footfall_when_foot_heights_are_given():
    t = np.arange(0.0, 2.0, 0.001)
    c = np.zeros((len(t), 4))
    h = np.full((len(t), 4), 0.05)
    c[100:900, 0] = 1.0
    h[100:900, 0] = -0.001
    h[500:560, 0] = 0.0012  # 60 ms without load, hovering 1.2 mm above the ground: no step
    c[500:560, 0] = 0.0
    c[1200:1800, 0] = 1.0  # after a real swing (0.05 m up)
    h[1200:1800, 0] = -0.001
    np.testing.assert_allclose(M.touchdowns(c, t)[0], [0.1, 0.56, 1.2])  # contact alone: three
    np.testing.assert_allclose(M.touchdowns(c, t, height=h)[0], [0.1, 1.2])
    np.testing.assert_allclose(M.touchdowns(c, t, height=h, min_lift=0.001)[0], [0.1, 0.56, 1.2])
    with pytest.raises(ValueError, match=r"height \(2000, 3\) must have the shape of contact \(2000, 4\)"):
        M.touchdowns(c, t, height=h[:, :3])


@pytest.mark.parametrize("gait", GAITS)
def test_footfall_order_recovers_table2(gait):
    offsets = GaitParams().footfall_offsets[gait]
    t, c = synthetic_contact(offsets, duty=0.4)
    phases = M.footfall_phases(c, t)
    np.testing.assert_allclose(M.phase_errors(phases, gait), 0.0, atol=0.01)
    assert M.footfall_order(c, t) == M.expected_order(gait)


def test_expected_orders_read_table2():
    assert M.expected_order("walk") == [["lf"], ["rh"], ["rf"], ["lh"]]
    assert M.expected_order("trot") == [["lf", "rh"], ["lh", "rf"]]
    assert M.expected_order("canter") == [["lf", "rh"], ["rf"], ["lh"]]
    assert M.expected_order("transverse_gallop") == [["lf"], ["rf"], ["lh"], ["rh"]]
    assert M.expected_order("rotary_gallop") == [["lf"], ["rf"], ["rh"], ["lh"]]


def test_a_wrong_order_is_detected():
    t, c = synthetic_contact([0.0, 0.25, 0.5, 0.75])  # LF, LH, RF, RH: the printed eq (24) sign
    assert M.footfall_order(c, t) != M.expected_order("walk")
    assert M.phase_errors(M.footfall_phases(c, t), "walk").max() == pytest.approx(0.5, abs=0.01)


def test_order_groups_wraps_a_leg_just_before_lf():
    assert M.order_groups([0.0, 0.5, 0.52, 0.97]) == [["lf", "rh"], ["lh", "rf"]]


def test_the_tie_groups_a_scattered_pair_and_keeps_table2s_closest_footfalls_apart():
    # Table 2's closest distinct footfalls are 0.1 of a stride apart (rotary gallop: LF/RF, RH/LH)
    assert M.TIE < 0.1
    assert M.order_groups(GaitParams().footfall_offsets["rotary_gallop"]) == [["lf"], ["rf"], ["rh"], ["lh"]]
    # a trot whose diagonal feet land 0.07 of a stride apart is still a trot
    assert M.order_groups([0.0, 0.57, 0.5, 0.07]) == [["lf", "rh"], ["lh", "rf"]]
    assert M.order_groups([0.0, 0.59, 0.5, 0.0]) == [["lf", "rh"], ["rf"], ["lh"]]  # 0.09 apart: two footfalls
    assert M.order_groups([0.0, np.nan, 0.5, 0.25]) == [["lf"], ["rh"], ["rf"]]  # no footfall: left out
    assert M.order_ranks([["lf", "rh"], ["lh", "rf"]]) == {"lf": 1, "rh": 1, "lh": 2, "rf": 2}


def test_figure_19_numbers_its_footfalls_with_the_same_ranker():
    from drake_gait import plots

    for gait in GAITS:
        offsets = GaitParams().footfall_offsets[gait]
        assert plots.table2_order(offsets) == M.order_ranks(M.expected_order(gait)), gait


def test_band_edges_and_masks():
    p = GaitParams()
    edges = M.band_edges(p)
    v = np.array(p.characteristic_speeds())
    for g, vi in zip(GAITS, v):
        lo, hi = edges[g]
        assert lo <= vi <= hi
    assert edges["walk"][0] == 0.0 and edges["rotary_gallop"][1] == np.inf
    # plateaus of neighbours never overlap (transition zones between them)
    for a, b in zip(GAITS[:-1], GAITS[1:]):
        assert edges[a][1] < edges[b][0]
    masks = M.band_mask(v, p)
    for i, g in enumerate(GAITS):
        assert masks[g][i] and masks[g].sum() == 1
    assert not M.band_mask([0.0], p, "walk")[0]  # standing still is no gait


def test_distance_and_mean_speed():
    t = np.linspace(0.0, 2.0, 201)
    x = 0.5 * t + np.where(t > 1.0, (t - 1.0), 0.0)
    assert M.distance(x) == pytest.approx(2.0)
    assert M.mean_speed(t, x) == pytest.approx(1.0)
    assert M.mean_speed(t, x, t <= 1.0) == pytest.approx(0.5)
    assert M.mean_speed(t, x, t >= 1.0) == pytest.approx(1.5, rel=1e-2)
    assert np.isnan(M.mean_speed(t, x, np.zeros_like(t, bool)))


def test_band_summary_on_a_synthetic_walk():
    p = GaitParams()
    t, c = synthetic_contact(p.footfall_offsets["walk"], duty=0.6, period=0.87)
    speed = np.full(len(t), 1.0)
    s = M.band_summary(t, speed, 0.9 * t, c, c, p)
    assert s["trot"] is None
    w = s["walk"]
    assert w["contact_agreement"]["overall"] == 1.0
    assert w["footfall_order"] == w["expected_order"]
    assert w["mean_speed"] == pytest.approx(0.9)
