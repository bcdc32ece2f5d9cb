"""One sample of :func:`equations.evaluate` in plain Python floats: the stepping API's fast path.

numpy costs about a microsecond per call whatever the array size, and one sample of the
vectorised pipeline makes some seventy calls; the same arithmetic on floats runs in a fraction of
that (``benchmarks/bench_core.py``). Every line mirrors a function of ``equations.py`` (same
equation, same operation order), and ``tests/test_core_generator.py::test_stepping_equals_offline``
holds the two to 1e-12 over every option.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .equations import CompiledParams

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class ScalarTables:
    """CompiledParams as Python lists, for float arithmetic."""

    body_length: float
    sensitivity: float
    stance_stride: float
    swing_time: float
    q_leg: tuple[float, ...]  # (4,)
    circular: bool
    smooth: bool
    rise: tuple[tuple[float, float], ...]  # (slope, intercept) per gait, eq 13
    fall: tuple[tuple[float, float], ...]
    offsets_by_leg: tuple[tuple[float, ...], ...]  # (4, 5): Table 2 transposed
    cos_by_leg: tuple[tuple[float, ...], ...]
    sin_by_leg: tuple[tuple[float, ...], ...]
    joints: tuple[tuple[tuple[float, ...], ...], ...]  # per leg, 3 joints of (offset, k0..k4)

    @classmethod
    def build(cls, c: CompiledParams) -> ScalarTables:
        p = c.params
        k = c.harmonic_coeffs
        joints = tuple(tuple((float(c.offset[3 * leg + j]),) + tuple(float(k[h, 3 * leg + j]) for h in range(5))
                             for j in range(3)) for leg in range(4))
        return cls(
            body_length=p.body_length, sensitivity=p.sensitivity, stance_stride=p.stance_stride,
            swing_time=p.swing_time, q_leg=tuple(float(x) for x in c.leg_q), circular=p.circular_blend,
            smooth=p.smooth_kernel,
            rise=tuple(zip(c.rise_slope.tolist(), c.rise_icpt.tolist())),
            fall=tuple(zip(c.fall_slope.tolist(), c.fall_icpt.tolist())),
            offsets_by_leg=tuple(map(tuple, c.offsets.T.tolist())), cos_by_leg=tuple(map(tuple, c.cos_offsets.T.tolist())),
            sin_by_leg=tuple(map(tuple, c.sin_offsets.T.tolist())), joints=joints,
        )


def _wrap01(x: float) -> float:
    r = x % 1.0
    return 0.0 if r >= 1.0 else r


def evaluate_scalar(master: float, v: float, vdot: float, t: ScalarTables):
    """``equations.evaluate`` for one sample; returns
    ``(q, qdot, likelihoods, offsets, phases, stance, t_cycle, duty, rate)`` (lists and floats)."""
    v_bl = v / t.body_length
    vdot_bl = vdot / t.body_length
    # eq 13 (corrected)
    mu, dmu = [], []
    for (rs, ri), (fs, fi) in zip(t.rise, t.fall):
        rise = rs * v_bl + ri
        fall = fs * v_bl + fi
        lin = rise if rise <= fall else fall
        mu.append(0.0 if lin < 0.0 else (1.0 if lin > 1.0 else lin))
        dmu.append((rs if rise < fall else fs) if 0.0 < lin < 1.0 else 0.0)
    # eq 14
    s = t.sensitivity
    m, dm = [], []
    for x, dx in zip(mu, dmu):
        th = math.tanh(s * (x - 0.5))
        m.append(0.5 * (th + 1.0))
        dm.append(0.5 * s * (1.0 - th * th) * dx)
    total = m[0] + m[1] + m[2] + m[3] + m[4]
    dtotal = dm[0] + dm[1] + dm[2] + dm[3] + dm[4]
    big_m = [x / total for x in m]
    d_big_m = [(dx - bm * dtotal) / total for dx, bm in zip(dm, big_m)]
    # eq 15 (the five-term dot products written out: generator expressions cost a microsecond each)
    m0, m1, m2, m3, m4 = big_m
    d0, d1, d2, d3, d4 = d_big_m
    if not t.circular:
        r_df = [m0 * a + m1 * b + m2 * c + m3 * d + m4 * e for a, b, c, d, e in t.offsets_by_leg]
        dr_df = [d0 * a + d1 * b + d2 * c + d3 * d + d4 * e for a, b, c, d, e in t.offsets_by_leg]
    else:
        r_df, dr_df = [], []
        for (ca, cb, cc, cd, ce), (sa, sb, sc, sd, se) in zip(t.cos_by_leg, t.sin_by_leg):
            x = m0 * ca + m1 * cb + m2 * cc + m3 * cd + m4 * ce
            y = m0 * sa + m1 * sb + m2 * sc + m3 * sd + m4 * se
            dx = d0 * ca + d1 * cb + d2 * cc + d3 * cd + d4 * ce
            dy = d0 * sa + d1 * sb + d2 * sc + d3 * sd + d4 * se
            r_df.append(_wrap01(math.atan2(y, x) / _TWO_PI))
            dr_df.append((x * dy - y * dx) / (x * x + y * y) / _TWO_PI)
    # eqs 18-21
    big_l, t_sw = t.stance_stride, t.swing_time
    denom = big_l + t_sw * v
    rate = v / denom
    duty = big_l / denom
    swing = t_sw * v / denom
    d_duty = -big_l * t_sw / (denom * denom)
    t_cycle = denom / v if v > 0.0 else math.inf
    # eqs 17, 22, 24 and 2-9, leg by leg
    s_front = 1.0 + t.q_leg[0] * v
    q, qdot, phases, stance = [], [], [], []
    for leg in range(4):
        x = _wrap01(master - r_df[leg])
        in_stance = x < duty
        seg = duty if in_stance else (swing if swing > 0.0 else 1.0)
        u = (x if in_stance else x - duty) / seg
        if t.smooth:
            a = 2.0 * seg
            u2 = u * u
            h = 3.0 * u2 - 2.0 * u2 * u + a * (2.0 * u2 * u - 3.0 * u2 + u)
            h_u = 6.0 * u * (1.0 - u) * (1.0 - a) + a
            h_a = u * (2.0 * u - 1.0) * (u - 1.0)
            da = 2.0 if in_stance else -2.0
        else:
            h, h_u, h_a, da = u, 1.0, 0.0, 0.0
        du = (-u if in_stance else u - 1.0) / seg
        phi = (0.0 if in_stance else _PI) + _PI * h
        if phi >= _TWO_PI:
            phi -= _TWO_PI
        dphi_dt = _PI * h_u / seg * (rate - dr_df[leg] * vdot_bl) + _PI * (h_u * du + h_a * da) * (d_duty * vdot)
        phases.append(phi)
        stance.append(in_stance)
        q_l = t.q_leg[leg]
        s_leg = s_front if leg % 2 == 0 else q_l * v + 1.0
        ds_leg = q_l * vdot
        c1, s1 = math.cos(phi), math.sin(phi)
        c2 = c1 * c1 - s1 * s1
        s2 = 2.0 * s1 * c1
        for off, k0, k1, k2, k3, k4 in t.joints[leg]:
            shape = k0 + k1 * c1 + k2 * s1 + k3 * c2 + k4 * s2
            dshape = k2 * c1 - k1 * s1 + 2.0 * (k4 * c2 - k3 * s2)
            q.append(off + s_leg * shape)
            qdot.append(s_leg * dshape * dphi_dt + shape * ds_leg)
    return q, qdot, big_m, r_df, phases, stance, t_cycle, duty, rate


def as_arrays(result):
    q, qdot, lik, off, phases, stance, t_cycle, duty, rate = result
    return (np.array(q), np.array(qdot), np.array(lik), np.array(off), np.array(phases), np.array(stance),
            t_cycle, duty, rate)
