"""The swing lift of the retargeting (drake_gait.control.retarget._lift_profile) is smooth: no ripple at the width
of its windows."""

from __future__ import annotations

import numpy as np

from drake_gait.control.retarget import _greedy_lift, _lift_profile


def test_the_lift_covers_the_floor_vanishes_at_the_ends_and_does_not_ripple():
    n = 300
    u = np.arange(1, n + 1) / (n + 1)
    # a floor dipping under the foot in two places (a hind foot's swing below the ground: 25 mm and 10 mm)
    need = 0.025 * np.exp(-0.5 * ((u - 0.35) / 0.08) ** 2) + 0.010 * np.exp(-0.5 * ((u - 0.75) / 0.03) ** 2) - 0.002
    lift = _lift_profile(u, need)
    assert np.all(lift >= need - 1e-4)  # covered, to the swing's 0.1 mm tolerance
    assert abs(lift[0]) < 1e-4 and abs(lift[-1]) < 1e-4
    assert abs(lift[1] - lift[0]) < 1e-5 and abs(lift[-1] - lift[-2]) < 1e-5  # the rate too
    # ripple: the second difference, per sample of a 300 ms swing (1 ms samples), against the greedy cover's
    d2 = np.abs(np.diff(lift, 2)).max()
    d2_greedy = np.abs(np.diff(_greedy_lift(u, need), 2)).max()
    assert d2 < 0.5 * d2_greedy
    # and no more lift than the cover needs: at most a fifth over the greedy's peak
    assert lift.max() <= 1.2 * _greedy_lift(u, need).max()
