"""Kinematics of the 3-D model's four-joint leg over a :class:`~drake_gait.robots.LegSpec` with an
``abduction`` (:func:`drake_gait.robots.table3.table3_3d`), the stance map from a ground force to joint
torques, and the hip-roll angle that puts a foot over a lateral foothold.

Per leg the joint vector is in kinematic order ``q = (q_ab, q_1, q_2, q_3)``: the hip roll about the trunk's
+x axis through the proximal joint, then the three sagittal joints (model angles, ``leg.joints`` order).
The model's actuators are ordered differently (the 12 sagittal joints leg by leg, then the 4 abduction
joints, drake_gait.model.JOINT_NAMES_3D); :func:`to_actuator_order` converts.

Frames (docs/model.md): trunk x forward, y left, z up. The sagittal chain puts the foot at
``(hip_x + s_x, 0, s_z)`` relative to the hip's lateral offset, with ``s_x = -sum L_k sin a_k`` and
``s_z = -sum L_k cos a_k`` (``a_k = q_1 + ... + q_k``); the roll ``R_x(q_ab)`` turns that plane about +x, so a
positive ``q_ab`` swings the foot to +y.
"""

from __future__ import annotations

import numpy as np

from ..robots.spec import LegSpec


def _check_leg(leg: LegSpec) -> None:
    if leg.abduction is None:
        raise ValueError(f"leg {leg.name!r} has no abduction joint: leg3d needs a 3-D spec (drake_gait.robots.table3_3d)")


def _q4(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (4,):
        raise ValueError(f"q has shape {q.shape}: a 3-D leg needs (..., 4) = (abduction, 3 sagittal) (drake_gait.control.leg3d)")
    return q


def _sagittal(leg: LegSpec, q3):
    # the planar chain (drake_gait.control.kinematics's convention), relative to the hip point
    a = np.cumsum(q3, axis=-1)
    seg = np.asarray(leg.segments)
    sx = -np.sum(seg * np.sin(a), axis=-1)
    sz = -np.sum(seg * np.cos(a), axis=-1)
    # d s / d q_j sums the segments from j on (a_k depends on q_j for j <= k)
    jx = np.flip(np.cumsum(np.flip(-seg * np.cos(a), -1), -1), -1)
    jz = np.flip(np.cumsum(np.flip(seg * np.sin(a), -1), -1), -1)
    return sx, sz, jx, jz


def foot_position_3d(leg: LegSpec, q) -> np.ndarray:
    """Foot-sphere centre in the trunk frame, (..., 3), for ``q`` (..., 4) = (q_ab, sagittal)."""
    _check_leg(leg)
    q = _q4(q)
    sx, sz, _, _ = _sagittal(leg, q[..., 1:])
    c, s = np.cos(q[..., 0]), np.sin(q[..., 0])
    # R_x(q_ab) (sx, 0, sz) = (sx, -sz sin, sz cos)
    return np.stack([leg.hip_x + sx, leg.hip_y - sz * s, sz * c], axis=-1)


def foot_jacobian_3d(leg: LegSpec, q) -> np.ndarray:
    """d(foot position in the trunk frame)/dq at ``q`` (..., 4): shape (..., 3, 4). It is the foot's
    translational-velocity Jacobian with the trunk held still (tested against MultibodyPlant's
    CalcJacobianTranslationalVelocity on the 3-D model)."""
    _check_leg(leg)
    q = _q4(q)
    sx, sz, jx, jz = _sagittal(leg, q[..., 1:])
    c, s = np.cos(q[..., 0]), np.sin(q[..., 0])
    col_ab = np.stack([np.zeros_like(sx), -sz * c, -sz * s], axis=-1)
    cols = np.stack([jx, -jz * s[..., None], jz * c[..., None]], axis=-2)  # (..., 3, 3)
    return np.concatenate([col_ab[..., None], cols], axis=-1)


def stance_torques(leg: LegSpec, q, force_world, rotation_world_trunk=None) -> np.ndarray:
    """Joint torques (..., 4) that make the ground push on the foot with ``force_world`` (..., 3), N.

    ``tau = -J^T f``: by virtual work a ground reaction ``f`` on the foot loads the joints with ``J^T f``,
    which the actuators must cancel for the leg to hold (Di Carlo et al. 2018, "Dynamic Locomotion in the
    MIT Cheetah 3 Through Convex MPC": the MPC's forces become stance torques through the foot Jacobian
    transpose). ``J`` is in the trunk frame, so the world force is rotated into it with ``R_WB^T``
    (``rotation_world_trunk``, 3 x 3; identity if None). Swing legs get a zero force, hence zero torque.
    """
    j = foot_jacobian_3d(leg, q)
    f = np.asarray(force_world, dtype=float)
    if f.shape[-1:] != (3,):
        raise ValueError(f"force_world has shape {f.shape}: expected (..., 3), N, world frame (drake_gait.control.leg3d)")
    if rotation_world_trunk is not None:
        r = np.asarray(rotation_world_trunk, dtype=float)
        if r.shape != (3, 3):
            raise ValueError(f"rotation_world_trunk has shape {r.shape}: expected (3, 3) (drake_gait.control.leg3d)")
        f = f @ r  # rows: R^T f
    return -np.einsum("...ij,...i->...j", j, f)


def abduction_angle(leg: LegSpec, foot_trunk, clip: bool = True) -> np.ndarray:
    """The hip-roll angle that puts the foot's leg plane through ``foot_trunk`` (..., 3), trunk frame.

    The roll turns the sagittal plane about the +x axis through the hip, and the sagittal chain keeps the
    foot in that plane, so the roll angle is the foot's direction in the y-z plane seen from the hip:
    ``q_ab = atan2(dy, -dz)``. This is how a lateral foothold (e.g. :func:`~.centroidal_mpc.raibert_foothold`)
    becomes the ab/adduction reference. ``clip`` holds it inside the joint's limits."""
    _check_leg(leg)
    p = np.asarray(foot_trunk, dtype=float)
    q = np.arctan2(p[..., 1] - leg.hip_y, -p[..., 2])
    if clip:
        q = np.clip(q, leg.abduction.lower, leg.abduction.upper)
    return q


def leg_plane_target(leg: LegSpec, foot_trunk, q_ab) -> np.ndarray:
    """The sagittal target ``(x, z)`` (..., 2) in the leg plane rolled by ``q_ab``: what the planar
    kinematics (drake_gait.control.kinematics.nearest_ik) must reach so that the 3-D foot lands at
    ``foot_trunk`` (exactly when ``q_ab`` is :func:`abduction_angle`'s unclipped value; otherwise the
    in-plane projection). Inverts ``R_x(q_ab)``: ``z_plane = -sin(q_ab) dy + cos(q_ab) dz``."""
    _check_leg(leg)
    p = np.asarray(foot_trunk, dtype=float)
    q_ab = np.asarray(q_ab, dtype=float)
    dy, dz = p[..., 1] - leg.hip_y, p[..., 2]
    return np.stack([p[..., 0], -np.sin(q_ab) * dy + np.cos(q_ab) * dz], axis=-1)


def to_actuator_order(per_leg) -> np.ndarray:
    """(4, 4) per-leg vectors in kinematic order (q_ab, 3 sagittal), LEGS order, -> the 16 actuators'
    order (12 sagittal leg by leg, then the 4 abduction joints; drake_gait.model.JOINT_NAMES_3D)."""
    a = np.asarray(per_leg, dtype=float)
    if a.shape[-2:] != (4, 4):
        raise ValueError(f"per_leg has shape {a.shape}: expected (..., 4 legs, 4 joints) (drake_gait.control.leg3d)")
    return np.concatenate([a[..., 1:].reshape(a.shape[:-2] + (12,)), a[..., 0]], axis=-1)


def from_actuator_order(vec16) -> np.ndarray:
    """Inverse of :func:`to_actuator_order`: (..., 16) -> (..., 4, 4)."""
    v = np.asarray(vec16, dtype=float)
    if v.shape[-1:] != (16,):
        raise ValueError(f"vec16 has shape {v.shape}: expected (..., 16) in JOINT_NAMES_3D order (drake_gait.control.leg3d)")
    sag = v[..., :12].reshape(v.shape[:-1] + (4, 3))
    return np.concatenate([v[..., 12:, None], sag], axis=-1)


__all__ = ["abduction_angle", "foot_jacobian_3d", "foot_position_3d", "from_actuator_order", "leg_plane_target",
           "stance_torques", "to_actuator_order"]
