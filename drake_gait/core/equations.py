"""The paper's equations, one function per group, array-generic (numpy broadcasting).

Every function works on scalars or on arrays of samples (leading axes), so the stepping generator
and the offline generator run literally the same code. Speeds are in m/s unless a name ends in
``_bl`` (body lengths per second, used only inside the gait-selection math of eqs 11-15).

The printed equations have errata; see ``docs/paper-notes.md`` for each one and why the form
used here is the intended one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import GAITS, JOINT_NAMES, LEGS, GaitParams, leg_joints

TWO_PI = 2.0 * np.pi


def wrap01(x):
    """``x mod 1`` in [0, 1); numpy's ``%`` can return exactly 1.0 for tiny negative x."""
    r = np.mod(x, 1.0)
    return np.where(r >= 1.0, 0.0, r)


@dataclass(frozen=True)
class CompiledParams:
    """Parameters as flat arrays in the orders the equations use (built once per generator)."""

    params: GaitParams
    # basis, per joint in JOINT_NAMES order (12,)
    offset: np.ndarray
    scaled_offset: np.ndarray
    a1: np.ndarray
    phase1: np.ndarray
    a2: np.ndarray
    phase2: np.ndarray
    harmonic_coeffs: np.ndarray  # (5, 12): each joint as a linear form of the 5 harmonics
    is_front: np.ndarray  # bool (12,)
    leg_is_front: np.ndarray  # bool (4,)
    leg_q: np.ndarray  # (4,) q_front or q_hind of eqs 8-9
    leg_of_joint: np.ndarray  # int (12,) index into LEGS
    # gait selection
    offsets: np.ndarray  # (5, 4) Table 2
    cos_offsets: np.ndarray  # (5, 4)
    sin_offsets: np.ndarray  # (5, 4)
    v_start_bl: np.ndarray  # (5,) eq 11
    v_end_bl: np.ndarray  # (5,) eq 12
    rise_slope: np.ndarray  # (5,) eq 13, rising branch, per body length per second
    rise_icpt: np.ndarray
    fall_slope: np.ndarray  # (5,) eq 13, falling branch
    fall_icpt: np.ndarray

    @classmethod
    def build(cls, p: GaitParams) -> CompiledParams:
        joint_of = [name.split("_", 1)[1] for name in JOINT_NAMES]
        coeff = {f: np.array([getattr(p.basis[j], f) for j in joint_of]) for f in
                 ("offset", "scaled_offset", "a1", "phase1", "a2", "phase2")}
        offsets = np.array([p.footfall_offsets[g] for g in GAITS], dtype=float)
        vs, ve = transition_bounds(np.array(p.characteristic_speeds_bl), p.transition_ratio)
        rs, ri, fs, fi = _membership_lines(vs, ve)
        return cls(
            params=p,
            is_front=np.array([n.split("_")[0].endswith("f") for n in JOINT_NAMES]),
            leg_is_front=np.array([leg.endswith("f") for leg in LEGS]),
            leg_q=np.array([p.q_front if leg.endswith("f") else p.q_hind for leg in LEGS]),
            leg_of_joint=np.array([LEGS.index(n.split("_")[0]) for n in JOINT_NAMES]),
            offsets=offsets,
            cos_offsets=np.cos(TWO_PI * offsets),
            sin_offsets=np.sin(TWO_PI * offsets),
            v_start_bl=vs, v_end_bl=ve,
            rise_slope=rs, rise_icpt=ri, fall_slope=fs, fall_icpt=fi,
            harmonic_coeffs=np.concatenate([_harmonic_coeffs(p, leg_joints(leg)) for leg in LEGS], axis=1),
            **coeff,
        )


def _harmonic_coeffs(p: GaitParams, joints) -> np.ndarray:
    # a cos(k phi + b) = (a cos b) cos(k phi) - (a sin b) sin(k phi)
    cols = []
    for j in joints:
        b = p.basis[j]
        cols.append([b.scaled_offset, b.a1 * np.cos(b.phase1), -b.a1 * np.sin(b.phase1),
                     b.a2 * np.cos(b.phase2), -b.a2 * np.sin(b.phase2)])
    return np.array(cols).T


# ---------------------------------------------------------------------------------------------
# eqs (2)-(9): cyclic basis functions and their speed scaling
# ---------------------------------------------------------------------------------------------


def scaling_factors(v, p: GaitParams):
    """eqs (8)-(9): ``(s_F, s_H)`` for speed ``v`` in m/s."""
    return p.q_front * v + 1.0, p.q_hind * v + 1.0


def harmonic_shapes(phi_leg, c: CompiledParams):
    """The bracketed parts of eqs (2)-(7) and their phi-derivatives, ``(shape, dshape)`` (..., 12).

    Each joint is a linear form in the harmonics ``[1, cos phi, sin phi, cos 2 phi, sin 2 phi]``
    (angle-sum identities), so one cos and one sin per leg replace 48 cosines per sample: the
    offline generator's main cost. Products are taken in place, joint-last, to keep the passes
    over the (..., 12) arrays few.
    """
    phi_leg = np.asarray(phi_leg, dtype=float)
    c1, s1 = np.cos(phi_leg), np.sin(phi_leg)
    c2 = c1 * c1 - s1 * s1
    s2 = 2.0 * s1 * c1
    # gather each leg's harmonics to its three joints
    idx = c.leg_of_joint  # fancy indexing: 3-4x faster than np.take along the last axis here
    c1, s1, c2, s2 = c1[..., idx], s1[..., idx], c2[..., idx], s2[..., idx]
    k0, k1, k2, k3, k4 = c.harmonic_coeffs  # each (12,)
    tmp = np.empty_like(c1)
    shape = k1 * c1
    shape += k0
    for k, h in ((k2, s1), (k3, c2), (k4, s2)):
        np.multiply(k, h, out=tmp)
        shape += tmp
    dshape = k2 * c1
    for k, h in ((-k1, s1), (2.0 * k4, c2), (-2.0 * k3, s2)):
        np.multiply(k, h, out=tmp)
        dshape += tmp
    return shape, dshape


def basis(phi_leg, s_leg, c: CompiledParams):
    """eqs (2)-(7) for the 12 joints.

    ``phi_leg`` and ``s_leg`` (..., 4) are each leg's phase and scaling factor. Returns
    ``(q, dq_dphi, dq_ds)``, each ``(..., 12)`` in JOINT_NAMES order.
    """
    shape, dshape = harmonic_shapes(phi_leg, c)
    s12 = np.asarray(s_leg, dtype=float)[..., c.leg_of_joint]
    return c.offset + s12 * shape, s12 * dshape, shape


# ---------------------------------------------------------------------------------------------
# eqs (11)-(15): fuzzy gait selection and footfall offsets
# ---------------------------------------------------------------------------------------------


def transition_bounds(v_bl, r):
    """eqs (11)-(12): ``(v_iS, v_iE)``, the plateau of each gait's membership.

    eq (11) needs v_0 for the walk and eq (12) v_6 for the rotary gallop; neither exists, and
    neither bound is used (the walk's membership is 1 below v_1, the rotary gallop's is 1 above
    v_5), so they are set to the gait's own speed.
    """
    v_bl = np.asarray(v_bl, dtype=float)
    vs = v_bl.copy()
    ve = v_bl.copy()
    vs[1:] = v_bl[1:] - r * (v_bl[1:] - v_bl[:-1])
    ve[:-1] = v_bl[:-1] + r * (v_bl[1:] - v_bl[:-1])
    return vs, ve


def _membership_lines(vs, ve):
    # The rising branch of gait i runs from 0 at v_{i-1,E} to 1 at v_iS (eq 13 as printed runs
    # from 1 to 0: the erratum). A line that never binds gets slope 0 and intercept 2 (> 1).
    n = len(vs)
    rs, ri = np.zeros(n), np.full(n, 2.0)
    fs, fi = np.zeros(n), np.full(n, 2.0)
    for i in range(1, n):
        rs[i] = 1.0 / (vs[i] - ve[i - 1])
        ri[i] = -ve[i - 1] * rs[i]
    for i in range(n - 1):
        fs[i] = -1.0 / (vs[i + 1] - ve[i])
        fi[i] = vs[i + 1] / (vs[i + 1] - ve[i])
    return rs, ri, fs, fi


def memberships(v_bl, c: CompiledParams):
    """eq (13), corrected: trapezoidal memberships ``mu`` (..., 5) and ``d mu / d v_bl``."""
    v = np.asarray(v_bl, dtype=float)[..., None]
    rise = c.rise_slope * v + c.rise_icpt
    fall = c.fall_slope * v + c.fall_icpt
    lin = np.minimum(rise, fall)
    mu = np.minimum(np.maximum(lin, 0.0), 1.0)
    active = (lin > 0.0) & (lin < 1.0)
    dmu = np.where(active, np.where(rise < fall, c.rise_slope, c.fall_slope), 0.0)
    return mu, dmu


def likelihoods(mu, dmu, sensitivity):
    """eq (14): smoothed, normalised likelihoods ``M`` (..., 5) and ``dM / d v_bl``.

    eq (14) writes the normalising sum over the M_i it defines; read as intended, each smoothed
    membership 0.5 (tanh(s (mu_i - 0.5)) + 1) is divided by the sum of all five.
    """
    th = np.tanh(sensitivity * (mu - 0.5))
    m = 0.5 * (th + 1.0)
    dm = 0.5 * sensitivity * (1.0 - th * th) * dmu
    total = m.sum(axis=-1, keepdims=True)
    big_m = m / total
    d_big_m = (dm - big_m * dm.sum(axis=-1, keepdims=True)) / total
    return big_m, d_big_m


def blend_offsets(big_m, d_big_m, c: CompiledParams, circular: bool):
    """eq (15): footfall offsets ``R_df`` (..., 4) in [0, 1) and ``d R_df / d v_bl``.

    ``circular=False`` is eq (15), a linear sum. ``circular=True`` averages the offsets as points
    on the unit circle (a weighted circular mean), so a transition such as 0 -> 0.8 travels the
    short way (0 -> -0.2 = 0.8) instead of sweeping through 0.4; see docs/paper-notes.md.
    """
    if not circular:
        return big_m @ c.offsets, d_big_m @ c.offsets
    x = big_m @ c.cos_offsets
    y = big_m @ c.sin_offsets
    dx = d_big_m @ c.cos_offsets
    dy = d_big_m @ c.sin_offsets
    r = wrap01(np.arctan2(y, x) / TWO_PI)
    dr = (x * dy - y * dx) / (x * x + y * y) / TWO_PI
    return r, dr


# ---------------------------------------------------------------------------------------------
# eqs (18)-(21): stance, swing and cycle timing
# ---------------------------------------------------------------------------------------------


def timing(v, p: GaitParams):
    """eqs (18)-(21) in a form that is finite at v = 0.

    With L = stance_stride: T_st = L / v (eq 19), T_cycle = T_st + T_sw (eq 18). Returns
    ``(rate, duty, swing_fraction, d_duty_dv, t_cycle)`` where ``rate = 1 / T_cycle`` (cycles per
    second), ``duty = T_st / T_cycle`` and ``swing_fraction = T_sw / T_cycle = 1 - duty`` (computed
    directly, without cancellation). At v = 0: rate 0, duty 1, t_cycle = inf (the cycle never ends).
    """
    v = np.asarray(v, dtype=float)
    big_l, t_sw = p.stance_stride, p.swing_time
    denom = big_l + t_sw * v
    rate = v / denom
    duty = big_l / denom
    swing = t_sw * v / denom
    d_duty = -big_l * t_sw / (denom * denom)
    t_cycle = np.divide(denom, v, out=np.full(np.shape(v), np.inf), where=v > 0.0)
    return rate, duty, swing, d_duty, t_cycle


def stance_time(v, p: GaitParams):
    """eq (19): T_st = l_leg * delta_theta_e / v (inf at v = 0)."""
    v = np.asarray(v, dtype=float)
    with np.errstate(divide="ignore"):
        return np.where(v > 0.0, p.stance_stride / np.where(v > 0.0, v, 1.0), np.inf)


def phase_rates(v, p: GaitParams):
    """eqs (20)-(21): ``(omega_st, omega_sw)`` in rad/s."""
    return np.pi * np.asarray(v, dtype=float) / p.stance_stride, np.pi / p.swing_time


# ---------------------------------------------------------------------------------------------
# eqs (17), (22)-(24): leg phases and the phase kernel
# ---------------------------------------------------------------------------------------------


def leg_cycle_phase(master, offsets):
    """eqs (17), (24) in cycle fractions: leg phase = master - R_df (mod 1).

    eq (24) prints g(t + tau); with that sign the walk's footfalls come LF, LH, RF, RH, against
    the text under eq (10) (LF, RH, RF, LH). A leg whose offset is R touches down R cycles after
    LF, so its phase lags: g(t - tau).
    """
    return wrap01(np.asarray(master)[..., None] - offsets)


def phase_kernel(x, duty, swing, smooth: bool):
    """eq (22): map a leg's cycle fraction ``x`` in [0, 1) to the basis input phi in [0, 2 pi).

    Stance ``[0, duty)`` maps to ``[0, pi)`` and swing ``[duty, 1)`` to ``[pi, 2 pi)``. The paper's
    kernel is linear on each piece (slopes pi/duty and pi/swing, so d phi/dt jumps at both bends);
    ``smooth=True`` uses a cubic Hermite on each piece whose slope at both ends is 2 pi (the mean
    rate), so phi is C1 and still monotone (the Hermite's slope stays positive for end slopes
    2*duty and 2*swing <= 2 < 3). Returns ``(phi, dphi_dx, dphi_dduty, stance)``.
    """
    duty = np.asarray(duty)[..., None]
    swing = np.asarray(swing)[..., None]
    stance = x < duty
    seg_len = np.where(stance, duty, np.where(swing > 0.0, swing, 1.0))
    u = np.where(stance, x, x - duty) / seg_len
    base = np.where(stance, 0.0, np.pi)
    if smooth:
        a = 2.0 * seg_len
        u2 = u * u
        h = 3.0 * u2 - 2.0 * u2 * u + a * (2.0 * u2 * u - 3.0 * u2 + u)
        h_u = 6.0 * u * (1.0 - u) * (1.0 - a) + a
        h_a = u * (2.0 * u - 1.0) * (u - 1.0)
        da_dduty = np.where(stance, 2.0, -2.0)
    else:
        h, h_u, h_a, da_dduty = u, 1.0, 0.0, 0.0
    du_dduty = np.where(stance, -u, u - 1.0) / seg_len
    phi = base + np.pi * h
    phi = np.where(phi >= TWO_PI, phi - TWO_PI, phi)
    dphi_dx = np.pi * h_u / seg_len
    dphi_dduty = np.pi * (h_u * du_dduty + h_a * da_dduty)
    return phi, dphi_dx, dphi_dduty, stance


# ---------------------------------------------------------------------------------------------
# Everything at once: one sample (or many) from master phase and speed
# ---------------------------------------------------------------------------------------------


def evaluate(master, v, vdot, c: CompiledParams, q_out=None, qdot_out=None):
    """All outputs for master cycle phase(s) ``master`` in [0, 1), speed(s) ``v`` >= 0 (m/s) and
    speed derivative(s) ``vdot`` (m/s^2). Leading shapes must agree. ``q_out`` / ``qdot_out``
    (optional, (..., 12)) receive q and qdot in place, saving the offline generator a copy.

    Returns a dict of arrays: q, qdot (..., 12); likelihoods (..., 5); offsets, phases, stance
    (..., 4); t_cycle, duty, rate (...).
    """
    p = c.params
    v = np.asarray(v, dtype=float)
    vdot = np.asarray(vdot, dtype=float)
    v_bl = v / p.body_length
    vdot_bl = vdot / p.body_length
    mu, dmu = memberships(v_bl, c)  # eq 13
    big_m, d_big_m = likelihoods(mu, dmu, p.sensitivity)  # eq 14
    r_df, dr_df = blend_offsets(big_m, d_big_m, c, p.circular_blend)  # eq 15
    rate, duty, swing, d_duty, t_cycle = timing(v, p)  # eqs 18-21
    x = leg_cycle_phase(master, r_df)  # eqs 17, 24
    phi, dphi_dx, dphi_dduty, stance = phase_kernel(x, duty, swing, p.smooth_kernel)  # eq 22
    # d phi/dt: the cycle advances at `rate`, the offsets and the kernel's bend move with v.
    dx_dt = rate[..., None] - dr_df * vdot_bl[..., None]
    dphi_dt = dphi_dx * dx_dt + dphi_dduty * (d_duty * vdot)[..., None]
    s_f, s_h = scaling_factors(v, p)  # eqs 8-9
    s_leg = np.where(c.leg_is_front, s_f[..., None], s_h[..., None])
    ds_leg = c.leg_q * vdot[..., None]
    # eqs 2-7: q = offset + s shape(phi); qdot = s shape'(phi) dphi/dt + shape(phi) ds/dt
    shape, dshape = harmonic_shapes(phi, c)
    idx = c.leg_of_joint
    q = np.multiply(s_leg[..., idx], shape, out=q_out)
    q += c.offset
    qdot = np.multiply((s_leg * dphi_dt)[..., idx], dshape, out=qdot_out)
    shape *= ds_leg[..., idx]
    qdot += shape
    return {
        "q": q, "qdot": qdot, "likelihoods": big_m, "offsets": r_df, "phases": phi,
        "stance": stance, "t_cycle": t_cycle, "duty": duty, "rate": rate,
    }
