"""Locomotion metrics from logged signals (pure numpy; no Drake).

Inputs are plain arrays sampled at times ``t`` (n,): measured foot contact and desired stance
(n, 4) in LEGS order (LF, LH, RF, RH), trunk x position (n,), commanded speed (n,). A run
(``drake_gait.run.simulate``, its :class:`~drake_gait.run.RunResult`) logs exactly these; the report
calls these functions for metrics.json.

:func:`order_groups` is the one footfall ranker: the measured orders here, Table 2's expected orders
and the ①-④ of the generator's Figure 19 (``drake_gait.plots``) all come from it, with one tie
tolerance, :data:`TIE`.
"""

from __future__ import annotations

import numpy as np

from .core.equations import transition_bounds
from .core.params import GAITS, LEGS, GaitParams


def contact_agreement(measured, desired, mask=None) -> dict:
    """Fraction of samples where measured contact equals desired stance.

    Returns ``{"per_foot": {leg: fraction}, "overall": fraction, "samples": n}`` (fractions are
    NaN when ``mask`` selects no sample).
    """
    m = np.asarray(measured) > 0.5
    d = np.asarray(desired) > 0.5
    if m.shape != d.shape or m.ndim != 2 or m.shape[1] != 4:
        raise ValueError(f"measured {m.shape} and desired {d.shape} must both be (n, 4)")
    sel = np.ones(len(m), bool) if mask is None else np.asarray(mask, bool)
    eq = (m == d)[sel]
    n = int(sel.sum())
    per = eq.mean(axis=0) if n else np.full(4, np.nan)
    return {"per_foot": {leg: float(v) for leg, v in zip(LEGS, per)},
            "overall": float(eq.mean()) if n else float("nan"), "samples": n}


#: a footfall needs the foot to have risen this far above the ground since it lost contact, m
MIN_LIFT = 0.005


def touchdowns(contact, t, min_off: float = 0.03, height=None, min_lift: float = MIN_LIFT) -> list[np.ndarray]:
    """Touchdown times per leg: rising edges of contact that follow at least ``min_off`` s of
    no contact (so a foot chattering on landing counts once).

    With the measured foot ``height`` (n, 4; m above the ground), a gap counts only if the foot rose
    at least ``min_lift`` in it: a foot that loses contact in place (hovering a millimetre above the
    ground inside its stance, its load lost) has not stepped, so its return is no footfall. (That
    lost contact still counts against :func:`contact_agreement`.)
    """
    c = np.asarray(contact) > 0.5
    t = np.asarray(t, dtype=float)
    h = None if height is None else np.asarray(height, dtype=float)
    if h is not None and h.shape != c.shape:
        raise ValueError(f"height {h.shape} must have the shape of contact {c.shape}")
    out = []
    for i in range(c.shape[1]):
        on = np.flatnonzero(c[1:, i] & ~c[:-1, i]) + 1
        off_end = np.flatnonzero(~c[1:, i] & c[:-1, i]) + 1  # first sample of each gap
        times = []
        for k in on:
            gaps = off_end[off_end < k]
            if not gaps.size:
                times.append(t[k])
                continue
            stepped = h is None or h[gaps[-1]:k, i].max() >= min_lift
            if t[k] - t[gaps[-1]] >= min_off and stepped:
                times.append(t[k])
        out.append(np.array(times))
    return out


def footfall_phases(contact, t, window=None, min_off: float = 0.03, height=None) -> np.ndarray:
    """Mean touchdown phase of each leg after LF's, as a fraction of LF's stride, (4,) in [0, 1).

    For every stride of LF (one touchdown to the next) inside ``window = (t0, t1)``, each leg's
    first touchdown in that stride gives ``(t_leg - t_LF) / T_stride``; the phases are averaged on
    the circle. NaN for a leg with no touchdown (or when LF makes fewer than two touchdowns).
    ``height``: the measured foot heights, see :func:`touchdowns`.
    """
    t = np.asarray(t, dtype=float)
    t0, t1 = (t[0], t[-1]) if window is None else window
    td = [x[(x >= t0) & (x <= t1)] for x in touchdowns(contact, t, min_off, height)]
    lf = td[0]
    out = np.full(4, np.nan)
    if len(lf) < 2:
        return out
    for i in range(4):
        ph = []
        for a, b in zip(lf[:-1], lf[1:]):
            inside = td[i][(td[i] >= a) & (td[i] < b)]
            if inside.size:
                ph.append((inside[0] - a) / (b - a))
        if ph:
            ang = 2.0 * np.pi * np.array(ph)
            out[i] = np.mod(np.arctan2(np.sin(ang).mean(), np.cos(ang).mean()) / (2.0 * np.pi), 1.0)
    out[0] = 0.0
    return out


def circular_distance(a, b) -> np.ndarray:
    """Distance between cycle fractions on the unit circle, in [0, 0.5]."""
    d = np.mod(np.asarray(a) - np.asarray(b), 1.0)
    return np.minimum(d, 1.0 - d)


#: footfalls less than this fraction of a stride apart count as simultaneous (one group, one number).
#: It must stay below 0.1, the smallest gap between distinct footfalls in Table 2 (the rotary gallop's
#: LF and RF, its RH and LH), or those would merge; within that, a wider tie groups a measured pair
#: that lands a little apart (a trot's diagonals, each foot some hundredths of a stride off Table 2:
#: contact onsets on a 2 ms log, a landing foot's chatter) at the price of telling 0.1-apart
#: footfalls apart only while they drift less than 0.02 toward each other. 0.08 is the value every measured order in
#: metrics.json, the tests and the findings was made with; the generator's own footfalls sit exactly
#: on Table 2's offsets, so any tie below 0.1 numbers them alike (Figure 19 uses this one too).
TIE = 0.08


def order_groups(phases, tie: float = TIE) -> list[list[str]]:
    """Legs ordered by footfall phase, a fraction of the stride after LF's footfall, in LEGS order
    ``phases`` (4,): ``[[first legs], [next], ...]``, each group in LEGS order.

    Consecutive legs (in phase) less than ``tie`` apart share a group (a trot's diagonal pairs;
    the grouping chains, so three legs each within ``tie`` of the next are one group), and a leg
    within ``tie`` of a whole stride (phase just below 1: just before LF's next footfall) joins
    the first group. Legs with a NaN phase (no footfall) are left out."""
    ph = np.asarray(phases, dtype=float)
    idx = [i for i in np.argsort(np.where(np.isnan(ph), np.inf, ph)) if not np.isnan(ph[i])]
    groups: list[list[str]] = []
    last = None
    for i in idx:
        if last is not None and ph[i] - last < tie:
            groups[-1].append(LEGS[i])
        else:
            groups.append([LEGS[i]])
        last = ph[i]
    if len(groups) > 1 and 1.0 - (last or 0.0) < tie:  # a leg just before LF's next touchdown
        groups[0] = groups[0] + groups.pop()
    return [sorted(g, key=LEGS.index) for g in groups]


def order_ranks(groups: list[list[str]]) -> dict[str, int]:
    """``order_groups``'s result as footfall numbers, 1 = first: ``{leg: number}`` (legs that share a
    group share a number; legs left out of every group are left out)."""
    return {leg: k for k, group in enumerate(groups, start=1) for leg in group}


def footfall_order(contact, t, window=None, tie: float = TIE, min_off: float = 0.03, height=None) -> list[list[str]]:
    """Measured footfall order in ``window``: ``order_groups(footfall_phases(...))``."""
    return order_groups(footfall_phases(contact, t, window, min_off, height), tie)


def expected_order(gait: str, params: GaitParams | None = None, tie: float = TIE) -> list[list[str]]:
    """Table 2's footfall order of ``gait`` in the same grouped form."""
    p = params or GaitParams()
    return order_groups(p.footfall_offsets[gait], tie)


def phase_errors(phases, gait: str, params: GaitParams | None = None) -> np.ndarray:
    """Circular distance (cycle fractions) between measured footfall phases and Table 2's."""
    p = params or GaitParams()
    return circular_distance(phases, p.footfall_offsets[gait])


def band_edges(params: GaitParams | None = None) -> dict[str, tuple[float, float]]:
    """Speed interval (m/s) of each gait's plateau (membership 1 of eqs 11-13): the walk from 0,
    the rotary gallop up to infinity."""
    p = params or GaitParams()
    vs, ve = transition_bounds(np.array(p.characteristic_speeds_bl), p.transition_ratio)
    out = {}
    for i, g in enumerate(GAITS):
        lo = 0.0 if i == 0 else vs[i] * p.body_length
        hi = np.inf if i == len(GAITS) - 1 else ve[i] * p.body_length
        out[g] = (float(lo), float(hi))
    return out


def band_mask(speed, params: GaitParams | None = None, gait: str | None = None):
    """Boolean mask of samples whose speed lies in ``gait``'s plateau; without ``gait``, a dict of
    masks for all five gaits."""
    v = np.asarray(speed, dtype=float)
    edges = band_edges(params)
    masks = {g: (v >= lo) & (v <= hi) & (v > 0.0) for g, (lo, hi) in edges.items()}
    return masks if gait is None else masks[gait]


def mask_window(t, mask) -> tuple[float, float] | None:
    """(first, last) time of the longest contiguous run of ``mask``; None if empty."""
    m = np.asarray(mask, bool)
    if not m.any():
        return None
    edges = np.diff(np.concatenate(([0], m.astype(int), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    k = int(np.argmax(ends - starts))
    t = np.asarray(t, dtype=float)
    return float(t[starts[k]]), float(t[ends[k]])


def distance(x) -> float:
    """Forward distance travelled, m (last minus first trunk x)."""
    x = np.asarray(x, dtype=float)
    return float(x[-1] - x[0]) if x.size else 0.0


def mean_speed(t, x, mask=None) -> float:
    """Mean forward speed (m/s) over the samples in ``mask`` (its longest contiguous run)."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if mask is None:
        return distance(x) / (t[-1] - t[0]) if len(t) > 1 else float("nan")
    w = mask_window(t, mask)
    if w is None or w[1] <= w[0]:
        return float("nan")
    sel = (t >= w[0]) & (t <= w[1])
    return float((x[sel][-1] - x[sel][0]) / (w[1] - w[0]))


def band_summary(t, speed, x, measured, desired, params: GaitParams | None = None, tie: float = TIE,
                 height=None) -> dict:
    """Per gait band: window, mean speed, contact agreement, measured and expected footfall order
    and per-leg phase errors (everything the report puts in metrics.json); ``height``: the measured
    foot heights that tell a footfall from a contact lost in place (:func:`touchdowns`)."""
    out = {}
    for g, m in band_mask(speed, params).items():
        w = mask_window(t, m)
        if w is None:
            out[g] = None
            continue
        ph = footfall_phases(measured, t, w, height=height)
        out[g] = {
            "window": w,
            "mean_speed": mean_speed(t, x, m),
            "mean_command": float(np.mean(np.asarray(speed)[m])),
            "contact_agreement": contact_agreement(measured, desired, m),
            "footfall_phases": [float(v) for v in ph],
            "footfall_order": order_groups(ph, tie),
            "expected_order": expected_order(g, params, tie),
            "phase_errors": [float(v) for v in phase_errors(ph, g, params)],
        }
    return out


def joint_rms(measured, desired, mask=None) -> dict:
    """RMS of measured minus desired joint angle (rad) over the samples in ``mask`` (all by default):
    ``{"overall": over every joint and sample, "per_joint": (12,) array}``; NaN when ``mask`` selects none."""
    err = np.asarray(measured, dtype=float) - np.asarray(desired, dtype=float)
    if mask is not None:
        err = err[np.asarray(mask, bool)]
    if not len(err):
        return {"overall": float("nan"), "per_joint": np.full(err.shape[1], np.nan)}
    return {"overall": float(np.sqrt(np.mean(err * err))), "per_joint": np.sqrt(np.mean(err * err, axis=0))}


#: a joint counts as saturated at or above this fraction of its effort limit (the limiter clips exactly at
#: the limit; the margin absorbs the logged value's rounding)
SATURATION_FRACTION = 0.995


def torque_saturation(torque, limit, mask=None, fraction: float = SATURATION_FRACTION) -> dict:
    """Fraction of samples at which each joint's |torque| (N m, (n, 12)) reaches ``fraction`` of its
    effort ``limit`` (N m, (12,)): ``{"per_joint": (12,), "overall": over every joint and sample,
    "samples": n}``; NaN when ``mask`` selects none."""
    tau = np.abs(np.asarray(torque, dtype=float))
    lim = np.asarray(limit, dtype=float)
    if lim.shape != (tau.shape[1],):
        raise ValueError(f"limit {lim.shape} must have one entry per torque column ({tau.shape[1]})")
    if mask is not None:
        tau = tau[np.asarray(mask, bool)]
    at = tau >= fraction * lim
    n = len(tau)
    return {"per_joint": at.mean(axis=0) if n else np.full(lim.shape, np.nan),
            "overall": float(at.mean()) if n else float("nan"), "samples": n}


def debounce(contact, t, min_off: float = 0.03) -> np.ndarray:
    """``contact`` (n, 4) with the gaps shorter than ``min_off`` s filled (the chatter of a landing foot):
    the contact that :func:`touchdowns` counts, for drawing."""
    c = np.asarray(contact) > 0.5
    t = np.asarray(t, dtype=float)
    out = c.copy()
    for i in range(c.shape[1]):
        off_start = np.flatnonzero(~c[1:, i] & c[:-1, i]) + 1
        on_again = np.flatnonzero(c[1:, i] & ~c[:-1, i]) + 1
        for a in off_start:
            later = on_again[on_again > a]
            if later.size and t[later[0]] - t[a] < min_off:
                out[a:later[0], i] = True
    return out.astype(float)


# ---------------------------------------------------------------------------------------------
# The free base (issue 13): attitude, heading, lateral drift, yaw rate
# ---------------------------------------------------------------------------------------------

#: the measured yaw rate is fitted after this many seconds (issue 13: "after the first 2 s")
YAW_RATE_SETTLE = 2.0


def angle_stats(angle) -> dict:
    """``min``, ``max``, ``max_abs`` and ``rms`` of an angle log (rad; NaN for an empty log)."""
    a = np.asarray(angle, dtype=float)
    if a.size == 0:
        return {"min": np.nan, "max": np.nan, "max_abs": np.nan, "rms": np.nan}
    return {"min": float(a.min()), "max": float(a.max()), "max_abs": float(np.abs(a).max()),
            "rms": float(np.sqrt(np.mean(a * a)))}


def heading_change(yaw) -> float:
    """The trunk's yaw at the last sample minus at the first, rad, unwrapped (a full turn is 2 pi, not 0)."""
    y = np.unwrap(np.asarray(yaw, dtype=float))
    return float(y[-1] - y[0]) if y.size else np.nan


def lateral_drift(x, y, yaw) -> dict:
    """The trunk's displacement in the frame of its initial heading ``yaw[0]`` (rad): ``along_m`` (forward
    along the initial heading) and ``lateral_m`` (to its left), m, and ``ratio`` = ``|lateral| / |along|``
    (NaN when the trunk moved less than 5 cm along). For a run commanded straight this is its drift off the
    start line; for a turn it is where the turn took it."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.size == 0:
        return {"along_m": np.nan, "lateral_m": np.nan, "ratio": np.nan}
    c, s = np.cos(float(yaw[0])), np.sin(float(yaw[0]))
    dx, dy = x[-1] - x[0], y[-1] - y[0]
    along, lateral = c * dx + s * dy, -s * dx + c * dy
    return {"along_m": float(along), "lateral_m": float(lateral),
            "ratio": float(abs(lateral) / abs(along)) if abs(along) > 0.05 else np.nan}


def path_length(x, y) -> float:
    """The length of the trunk's path in the ground plane, m (the sum of its logged x-y steps)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return float(np.sum(np.hypot(np.diff(x), np.diff(y)))) if x.size > 1 else 0.0


def yaw_rate(t, yaw, after: float = YAW_RATE_SETTLE) -> float:
    """The measured yaw rate, rad/s: the slope of a least-squares line through the unwrapped yaw over
    ``t >= after`` (s; a turn's start-up left out). NaN with fewer than 0.5 s of samples there."""
    t = np.asarray(t, dtype=float)
    late = t >= after
    if late.sum() < 2 or t[late][-1] - t[late][0] < 0.5:
        return np.nan
    return float(np.polyfit(t[late], np.unwrap(np.asarray(yaw, dtype=float))[late], 1)[0])
