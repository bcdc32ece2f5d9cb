"""Planar leg kinematics over a :class:`~drake_gait.robots.LegSpec`, vectorised over leading axes.

Angles are *model* angles (``q_model = sign * q_paper``); positions are the foot sphere's centre in the
trunk frame (x forward, z up), m. A positive model angle swings the distal segment backward, so the
absolute angle of segment k is ``a_k = q_1 + ... + q_k`` and the segment points along
``(-sin a_k, -cos a_k)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..robots.spec import LegSpec


def foot_position(leg: LegSpec, q) -> np.ndarray:
    """Foot centre (x, z) in the trunk frame for model angles ``q`` (..., 3): shape (..., 2)."""
    q = np.asarray(q, dtype=float)
    a = np.cumsum(q, axis=-1)
    return _position(leg, np.sin(a), np.cos(a))


def foot_jacobian(leg: LegSpec, q) -> np.ndarray:
    """d(x, z)/dq of :func:`foot_position`: shape (..., 2, 3)."""
    q = np.asarray(q, dtype=float)
    a = np.cumsum(q, axis=-1)
    return _jacobian(leg, np.sin(a), np.cos(a))


def foot_position_and_jacobian(leg: LegSpec, q) -> tuple[np.ndarray, np.ndarray]:
    """:func:`foot_position` and :func:`foot_jacobian` at the same ``q`` (one sine and cosine of the angles)."""
    q = np.asarray(q, dtype=float)
    a = np.cumsum(q, axis=-1)
    s, c = np.sin(a), np.cos(a)
    return _position(leg, s, c), _jacobian(leg, s, c)


# The sums over a leg's three segments are written out left to right, ((k0 + k1) + k2): the order numpy's sum and
# cumulative sum over three elements take, so these give the same bits as the np.sum / flipped np.cumsum they
# replace (what the closed loops' chaos needs), without their per-call cost.
def _position(leg: LegSpec, s, c) -> np.ndarray:
    """Foot centre (..., 2) from the sines ``s`` and cosines ``c`` (..., 3) of the absolute segment angles."""
    l1, l2, l3 = leg.segments
    out = np.empty(s.shape[:-1] + (2,))
    out[..., 0] = leg.hip_x - ((l1 * s[..., 0] + l2 * s[..., 1]) + l3 * s[..., 2])
    out[..., 1] = -((l1 * c[..., 0] + l2 * c[..., 1]) + l3 * c[..., 2])
    return out


def _jacobian(leg: LegSpec, s, c) -> np.ndarray:
    """Foot Jacobian (..., 2, 3) from the sines ``s`` and cosines ``c`` (..., 3) of the absolute segment angles."""
    l1, l2, l3 = leg.segments
    # d x / d a_k = -l_k cos a_k, d z / d a_k = l_k sin a_k; a_k depends on q_j for j <= k: column j sums the
    # segments from j on (from the distal end inward)
    dx1, dx2, dx3 = -l1 * c[..., 0], -l2 * c[..., 1], -l3 * c[..., 2]
    dz1, dz2, dz3 = l1 * s[..., 0], l2 * s[..., 1], l3 * s[..., 2]
    out = np.empty(s.shape[:-1] + (2, 3))
    out[..., 0, 2] = dx3
    out[..., 0, 1] = dx3 + dx2
    out[..., 0, 0] = (dx3 + dx2) + dx1
    out[..., 1, 2] = dz3
    out[..., 1, 1] = dz3 + dz2
    out[..., 1, 0] = (dz3 + dz2) + dz1
    return out


def leg_trig(q) -> tuple[list[float], list[float]]:
    """Sines and cosines (lists of Python floats) of the absolute segment angles of legs with model angles ``q``
    (a flat sequence of 3 per leg), by the same numpy sine and cosine as :func:`foot_position` (the same bits):
    the inputs of :func:`leg_position` and :func:`leg_jacobian`, one leg's three at a time."""
    q = [float(v) for v in q]
    a = []
    for i in range(0, len(q), 3):
        a1 = q[i]
        a2 = a1 + q[i + 1]
        a.extend((a1, a2, a2 + q[i + 2]))
    a = np.array(a)
    return np.sin(a).tolist(), np.cos(a).tolist()


def leg_position(leg: LegSpec, s, c) -> tuple[float, float]:
    """One leg's foot centre (x, z) in the trunk frame from the sines ``s`` and cosines ``c`` (3) of its absolute
    segment angles (:func:`leg_trig`), in scalars: the same values as :func:`foot_position`."""
    l1, l2, l3 = leg.segments
    return (leg.hip_x - ((l1 * s[0] + l2 * s[1]) + l3 * s[2]), -((l1 * c[0] + l2 * c[1]) + l3 * c[2]))


def leg_jacobian(leg: LegSpec, s, c) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """One leg's foot Jacobian rows (d x / dq, d z / dq) from :func:`leg_trig`'s sines and cosines, in scalars: the
    same values as :func:`foot_jacobian`."""
    l1, l2, l3 = leg.segments
    dx3, dz3 = -l3 * c[2], l3 * s[2]
    dx2, dz2 = dx3 + -l2 * c[1], dz3 + l2 * s[1]
    return (dx2 + -l1 * c[0], dx2, dx3), (dz2 + l1 * s[0], dz2, dz3)


def nearest_ik(leg: LegSpec, q0, target, iterations: int = 8, damping: float = 1e-4,
               max_step: float = 0.2) -> np.ndarray:
    """Model angles nearest ``q0`` (least-squares deviation) that put the foot at ``target`` (..., 2).

    Gauss-Newton on the constraint from ``q0``, each step the minimum-norm correction
    ``dq = J^T (J J^T + damping I)^-1 e``: with three joints and a two-dimensional foot target the
    joint space keeps one free direction, and this picks the solution closest to ``q0`` to first
    order (the retargeting's "change the generator's joints as little as the ground requires").
    Targets out of reach converge to the nearest reachable point in the least-squares sense; the
    damping (m^2, Levenberg-Marquardt) and the step bound (rad per iteration) keep a leg near its
    straight, singular pose from being flung.
    """
    q = np.array(q0, dtype=float, copy=True)
    target = np.asarray(target, dtype=float)
    eye = np.eye(2)
    for _ in range(iterations):
        e = target - foot_position(leg, q)
        j = foot_jacobian(leg, q)
        jjt = j @ np.swapaxes(j, -1, -2) + damping * eye
        dq = np.einsum("...ji,...j->...i", j, np.linalg.solve(jjt, e[..., None])[..., 0])
        norm = np.linalg.norm(dq, axis=-1, keepdims=True)
        q = q + dq * np.minimum(1.0, max_step / np.maximum(norm, 1e-12))
    return q


def foot_velocity(leg: LegSpec, q, qdot) -> np.ndarray:
    """Foot velocity in the trunk frame, (..., 2)."""
    return np.einsum("...ij,...j->...i", foot_jacobian(leg, q), np.asarray(qdot, dtype=float))


def nearest_rates(leg: LegSpec, q, qdot0, vel, damping: float = 1e-6) -> np.ndarray:
    """Joint rates nearest ``qdot0`` that give the foot velocity ``vel`` (trunk frame) at ``q``."""
    j = foot_jacobian(leg, q)
    e = np.asarray(vel, dtype=float) - np.einsum("...ij,...j->...i", j, np.asarray(qdot0, dtype=float))
    jjt = j @ np.swapaxes(j, -1, -2) + damping * np.eye(2)
    return qdot0 + np.einsum("...ji,...j->...i", j, np.linalg.solve(jjt, e[..., None])[..., 0])


def two_link_ik(leg: LegSpec, q0, target, paw_offsets=None) -> tuple[np.ndarray, np.ndarray]:
    """Model angles nearest ``q0`` (least squares over the paw angle) that put the foot at ``target``.

    For each candidate absolute paw angle (the generator's, ``q0``'s, plus ``paw_offsets``, rad) the
    upper two segments are solved in closed form on the leg's anatomical branch (a front leg's elbow
    points back, a hind leg's knee forward), so the solution never flips branch; the candidate with
    the smallest ``|q - q0|^2`` is returned, with how far (m) the foot still is from the target
    (nonzero only where the target is out of reach: the wrist/hock is then pulled onto the reachable
    ring). Shapes: ``q0`` (..., 3), ``target`` (..., 2) -> ((..., 3), (...)).
    """
    q0 = np.asarray(q0, dtype=float)
    target = np.asarray(target, dtype=float)
    offs = np.linspace(-0.8, 0.8, 33) if paw_offsets is None else np.asarray(paw_offsets, dtype=float)
    a3 = np.sum(q0, axis=-1)[..., None] + offs  # absolute paw angle of each candidate (model convention)
    q, cost = _two_link_candidates(leg, q0, target, a3)
    best = np.argmin(cost, axis=-1)
    if len(offs) >= 3:
        # the minimum between the grid's candidates (a parabola through the best and its neighbours),
        # so that the answer moves continuously with the target instead of in steps of the grid
        k = np.clip(best, 1, len(offs) - 2)
        c_m, c_0, c_p = (np.take_along_axis(cost, (k + o)[..., None], axis=-1)[..., 0] for o in (-1, 0, 1))
        curv = c_m - 2.0 * c_0 + c_p
        step = np.where(curv > 1e-12, 0.5 * (c_m - c_p) / np.where(curv > 1e-12, curv, 1.0), 0.0)
        a_fine = np.take_along_axis(a3, k[..., None], axis=-1)[..., 0] + np.clip(step, -1.0, 1.0) * (offs[1] - offs[0])
        q_fine, c_fine = _two_link_candidates(leg, q0, target, a_fine[..., None])
        better = c_fine[..., 0] <= np.take_along_axis(cost, best[..., None], axis=-1)[..., 0]
        q_best = np.where(better[..., None], q_fine[..., 0, :],
                          np.take_along_axis(q, best[..., None, None], axis=-2)[..., 0, :])
    else:
        q_best = np.take_along_axis(q, best[..., None, None], axis=-2)[..., 0, :]
    miss = np.linalg.norm(foot_position(leg, q_best) - target, axis=-1)
    return q_best, miss


def _two_link_candidates(leg: LegSpec, q0, target, a3):
    """Closed-form leg angles for each absolute paw angle of ``a3`` (..., K): ((..., K, 3), cost (..., K))."""
    l1, l2, l3 = leg.segments
    x = target[..., 0:1] - leg.hip_x
    z = target[..., 1:2]
    wx = x + l3 * np.sin(a3)  # the wrist/hock: the foot minus the paw segment
    wz = z + l3 * np.cos(a3)
    d = np.hypot(wx, wz)
    d_lo, d_hi = abs(l1 - l2) + 1e-3, (l1 + l2) * (1.0 - 1e-4)
    k = np.clip(d, d_lo, d_hi) / np.maximum(d, 1e-12)
    wx, wz, dd = wx * k, wz * k, np.clip(d, d_lo, d_hi)
    # segment 1 points along (-sin a1, -cos a1): its angle to the wrist direction by the cosine rule
    gamma = np.arctan2(-wx, -wz)
    alpha = np.arccos(np.clip((l1 * l1 + dd * dd - l2 * l2) / (2.0 * l1 * dd), -1.0, 1.0))
    # front: the elbow points back (segment 1 behind the wrist line: a1 larger); hind: the knee forward
    a1 = gamma + alpha if leg.front else gamma - alpha
    ex, ez = -l1 * np.sin(a1), -l1 * np.cos(a1)
    a2 = np.arctan2(-(wx - ex), -(wz - ez))
    q = np.stack([a1, a2 - a1, a3 - a2], axis=-1)
    q = np.remainder(q - q0[..., None, :] + np.pi, 2.0 * np.pi) - np.pi + q0[..., None, :]
    cost = np.sum((q - q0[..., None, :]) ** 2, axis=-1)
    # a candidate whose wrist had to be pulled onto the reachable ring misses the target: rank it last
    miss = np.linalg.norm(foot_position(leg, q) - target[..., None, :], axis=-1)
    return q, cost + 1e4 * miss ** 2


def _solve2(a, b):
    """``a^-1 b`` for stacks of 2x2 matrices ``a`` (..., 2, 2) and vectors ``b`` (..., 2), in closed form
    (``np.linalg.solve`` on millions of 2x2 systems costs ten times more)."""
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    x0 = (a[..., 1, 1] * b[..., 0] - a[..., 0, 1] * b[..., 1]) / det
    x1 = (a[..., 0, 0] * b[..., 1] - a[..., 1, 0] * b[..., 0]) / det
    return np.stack([x0, x1], axis=-1)


def projected_ik(leg: LegSpec, q0, target, q_start=None, iterations: int = 30, tol: float = 1e-9,
                 damping: float = 1e-8, max_step: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """The local minimiser of ``|q - q0|^2`` subject to ``foot_position(leg, q) = target``: ((..., 3), miss (...)).

    Sequential quadratic programming from ``q_start`` (default ``q0``): each step is the exact minimiser
    of ``|q + dq - q0|^2`` subject to the constraint linearised at ``q``,
    ``dq = d + J^T (J J^T + damping I)^-1 (e - J d)`` with ``d = q0 - q`` and ``e`` the foot's error, so it
    both reaches the target and slides along the leg's one-dimensional self-motion toward ``q0``.
    Unlike a search over candidates (:func:`two_link_ik`), the answer is the minimum *connected* to
    ``q0``, so it moves continuously with ``q0`` and ``target`` (no steps for a stiff PD to turn into
    impulses) and stays on ``q0``'s branch while the leg is not straightened. Stops when every foot is
    within ``tol`` m and every step below ``tol`` rad, else after ``iterations``; ``miss`` is the foot's
    remaining distance from the target (nonzero beyond reach).
    """
    q0 = np.asarray(q0, dtype=float)
    target = np.asarray(target, dtype=float)
    q = np.array(q0 if q_start is None else q_start, dtype=float, copy=True)
    eye = damping * np.eye(2)
    if q0.shape == (3,) and target.shape == (2,) and q.shape == (3,):
        q = _projected_ik_one(leg, q0, target, q, iterations, tol, eye, max_step)
        return q, np.linalg.norm(foot_position(leg, q) - target, axis=-1)
    for _ in range(iterations):
        p, j = foot_position_and_jacobian(leg, q)
        e = target - p
        d = q0 - q
        lam = _solve2(j @ np.swapaxes(j, -1, -2) + eye, e - np.einsum("...ij,...j->...i", j, d))
        dq = d + np.einsum("...ji,...j->...i", j, lam)
        norm = np.linalg.norm(dq, axis=-1, keepdims=True)
        q = q + dq * np.minimum(1.0, max_step / np.maximum(norm, 1e-12))
        if norm.size == 0 or (norm.max() < tol and np.abs(e).max() < tol):
            break
    miss = np.linalg.norm(foot_position(leg, q) - target, axis=-1)
    return q, miss


def _projected_ik_one(leg: LegSpec, q0, target, q, iterations: int, tol: float, eye, max_step: float) -> np.ndarray:
    """:func:`projected_ik`'s iteration for one sample (``q0``, ``q`` (3), ``target`` (2)) in Python floats, the
    retargeting's sample-by-sample re-solves spending most of their time in numpy's per-call cost on 3-vectors.
    The same operations in the same order: the foot, its Jacobian and :func:`_solve2` written out (their order
    is numpy's elementwise one), ``J J^T`` and the two contractions by the same numpy calls on the same shapes
    (BLAS and einsum sum in their own orders), and the norm's squares summed left to right (numpy's reduction
    over three), so the answer is the same bits as the array iteration's."""
    qz, tg, qs = q0.tolist(), target.tolist(), q.tolist()
    for _ in range(iterations):
        s, c = leg_trig(qs)
        px, pz = leg_position(leg, s, c)
        j = np.array(leg_jacobian(leg, s, c))
        e0, e1 = tg[0] - px, tg[1] - pz
        d = [qz[0] - qs[0], qz[1] - qs[1], qz[2] - qs[2]]
        (a00, a01), (a10, a11) = (j @ np.swapaxes(j, -1, -2) + eye).tolist()
        jd0, jd1 = np.einsum("...ij,...j->...i", j, np.array(d)).tolist()
        b0, b1 = e0 - jd0, e1 - jd1
        det = a00 * a11 - a01 * a10
        lam = np.array([(a11 * b0 - a01 * b1) / det, (a00 * b1 - a10 * b0) / det])
        jl0, jl1, jl2 = np.einsum("...ji,...j->...i", j, lam).tolist()
        dq = [d[0] + jl0, d[1] + jl1, d[2] + jl2]
        norm = math.sqrt(dq[0] * dq[0] + dq[1] * dq[1] + dq[2] * dq[2])
        # np.maximum / np.minimum, NaN included (they pass a NaN on; Python's max and min need not)
        scale = max_step / (norm if not norm < 1e-12 else 1e-12)
        scale = scale if not scale > 1.0 else 1.0
        qs = [qs[0] + dq[0] * scale, qs[1] + dq[1] * scale, qs[2] + dq[2] * scale]
        if norm < tol and abs(e0) < tol and abs(e1) < tol:
            break
    return np.array(qs)
