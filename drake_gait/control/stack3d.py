"""The 3-D stance/swing controller (issue 13, items 2-3; beyond the paper): the sagittal generator's
references and timing driving the free-floating 3-D model through a centroidal convex MPC.

Composition (every step a pure function below; :class:`Stack3dController` only wires them):

1. **Contact schedule** (:func:`schedule_from_generator`): the generator's leg phases advanced at its own
   stance and swing rates (eqs 18-21: ``T_st = L / v``, ``T_sw``) over the MPC horizon; the first knot is
   the generator's ``stance`` output itself. The generator stays sagittal, as the paper's is.
2. **Stance forces**: :class:`~drake_gait.control.centroidal_mpc.CentroidalMpc` (Di Carlo et al. 2018,
   "Dynamic Locomotion in the MIT Cheetah 3 Through Convex Model-Predictive Control") on the measured
   centroidal state (:func:`body_state`), the reference from forward speed, lateral speed, yaw rate
   (started from the commanded heading and path, :func:`track_path`) and a COM height (``Stack3dGains.height``,
   or :func:`height_from_references`: the height the generator's stance legs imply, low-passed), the stance
   feet where they are and the swing feet at their Raibert footholds; the plan's inertia is the robot's
   scaled by ``inertia_scale`` (see there). Re-solved every ``mpc_period`` (default 0.03 s, 33 Hz: [DC18]
   solves at 20-30 Hz); the first knot's forces are held in between.
3. **Stance torques** (:func:`stance_leg_torques`): ``tau = -J^T f`` (leg3d.stance_torques) plus a posture
   PD toward the generator's joint references projected onto the null space of the foot Jacobian (the
   sagittal chain has three joints for two foot coordinates, so without it the leg's internal shape drifts;
   the projection keeps it from changing the foot force), plus a light joint damping.
4. **Swing torques** (:func:`swing_leg_torques`): a joint PD toward the generator's sagittal swing
   reference moved by damped least-squares steps (:func:`swing_joint_targets`) to a foot target
   (:func:`swing_foot_target`): the reference's foot shifted forward by the Raibert feedback
   step ``k (v - v_des)`` (Raibert 1986, "Legged Robots That Balance"; in the form of Bledt et al. 2018),
   ramped in over the swing, lifted to a clearance, and rolled by the ab/adduction reference: the angle
   that puts the foot over the Raibert foothold's lateral coordinate (:func:`abduction_reference`), which
   is what balances roll on a trot's diagonal pairs.
5. A leg that the schedule puts in stance while its foot is more than ``touchdown_height`` above the
   ground gets no force in the plan's first knot and tracks the generator's joint references, which at the
   planned height mostly reach below the ground (a flying trot's bounce lifts feet out of their scheduled
   stance). Moving the reference foot down by inverse kinematics instead made the ramp fall earlier
   (3.5 s against 11.4 s, measured).

Contract of :class:`Stack3dController`:

* inputs: ``q_desired``, ``qdot_desired`` (12, paper convention, rad, rad/s; JOINT_NAMES order),
  ``leg_phases`` (4, rad), ``stance`` (4, 1/0), ``speed`` (1, m/s, forward) -- the GaitGenerator's
  outputs and its command; ``yaw_rate`` (1, rad/s, + = left) and ``lateral_speed`` (1, m/s, + = left, heading
  frame), 0 when not connected; ``plant_state`` (the 3-D plant's [q; v], free base).
* outputs: ``actuation`` (16, N m, the 3-D model's actuator order, drake_gait.model.JOINT_NAMES_3D; not
  saturated here, the builder saturates at the effort limits); ``mpc_forces`` (12, N, world, per foot in
  LEGS order, the forces being applied); ``abduction_reference`` (4, rad, swing legs' targets, NaN in stance).
* state, discrete, in named groups (:attr:`Stack3dController.groups`): ``forces`` (12, the held plan),
  ``height`` (1, m, the filtered COM height target), ``abduction_ref`` (4), ``solves`` (2: solves, OSQP
  failures), ``heading`` (1, rad) and ``path`` (2, m) of the commanded path (:func:`track_path`),
  ``command_ref`` (2: the heading and lateral speed the plan is for). All are updated at the MPC's period
  (and at initialization); the torques are computed from them and the current inputs at every plant step
  (direct feedthrough from ``plant_state``; the plant's state output does not depend on its actuation, so
  there is no algebraic loop).
* legs LF, LH, RF, RH; world x forward, y left, z up; SI units, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.linalg._umath_linalg import solve1 as _solve1
from numpy.linalg._umath_linalg import svd_s as _svd_s

from ..core.equations import stance_time as eq19_stance_time
from ..core.params import GaitParams
from ..joint_map import JointMap
from ..robots.spec import LegSpec, QuadrupedSpec
from .centroidal_mpc import (
    GRAVITY,
    BodyState,
    CentroidalMpc,
    VelocityCommand,
    contact_schedule,
    raibert_foothold,
    reference_from_command,
    rot_z,
)
from .config3d import Stack3dGains
from .leg3d import abduction_angle, foot_position_3d

N_LEGS = 4


# ---------------------------------------------------------------------------------------------
# pure parts
# ---------------------------------------------------------------------------------------------


def quat_to_rotation(q_wxyz) -> np.ndarray:
    """The rotation matrix of a unit quaternion (w, x, y, z), as Drake's free body stores it."""
    return np.array(_rotation_rows(*(float(v) for v in q_wxyz)))


def _rotation_rows(w: float, x: float, y: float, z: float) -> list[list[float]]:
    """:func:`quat_to_rotation` in Python floats, rows as lists. The norm is the 4-term dot product summed left to
    right, which is what numpy's ``norm`` (BLAS ddot) gives for it on this project's machine (checked bit for bit;
    elsewhere it may differ by a rounding); the rest is elementwise, so the same in floats as in numpy."""
    n = math.sqrt(((w * w + x * x) + y * y) + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def rpy_from_rotation(r) -> np.ndarray:
    """Roll-pitch-yaw (rad) with ``R = R_z(yaw) R_y(pitch) R_x(roll)`` (Drake's RollPitchYaw; the MPC's Z-Y-X)."""
    r = np.asarray(r, dtype=float)
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    return np.array([math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])])


def body_state(rotation, p_trunk, omega_world, v_trunk, com_trunk) -> tuple[BodyState, np.ndarray]:
    """The MPC's centroidal state and the COM (world) from the trunk's pose and velocity: the whole-body COM
    is taken at its standing-pose offset ``com_trunk`` (trunk frame; table3_3d().com), moving with the trunk
    (the legs' own motion is left out of the single rigid body, as in [DC18])."""
    r = np.asarray(rotation, dtype=float)
    lever = r @ np.asarray(com_trunk, dtype=float)
    com = np.asarray(p_trunk, dtype=float) + lever
    w = np.asarray(omega_world, dtype=float)
    v = np.asarray(v_trunk, dtype=float) + np.cross(w, lever)
    return BodyState(rpy=tuple(rpy_from_rotation(r)), position=tuple(com), omega=tuple(w), velocity=tuple(v)), com


def schedule_from_generator(phases, stance_now, speed: float, params: GaitParams, horizon: int, dt: float) -> np.ndarray:
    """(H, 4) stance flags over the MPC horizon from the generator's leg phases (rad) at ``speed`` (m/s):
    eq (19)'s stance time ``L / v`` (infinite at standstill: the legs in stance stay there) and the
    swing time ``T_sw``. The first knot is the generator's own ``stance_now`` (its kernel's smoothing can
    differ from the bare phase by a sample at a transition)."""
    v = max(float(speed), 0.0)
    t_st = float(eq19_stance_time(v, params))
    sched = contact_schedule(phases, t_st if math.isfinite(t_st) else 1.0e9, params.swing_time, horizon, dt)
    sched[0] = np.asarray(stance_now, dtype=float) > 0.5
    return sched


def height_from_references(spec: QuadrupedSpec, q_model, stance) -> float | None:
    """The COM height (m) at which the stance legs' reference joint angles put their feet on the ground,
    trunk level: the mean hip-to-foot depth of the sagittal chains plus the foot radius, plus the COM's
    offset (table3_3d().com). None if no leg is in stance."""
    q = np.asarray(q_model, dtype=float).reshape(N_LEGS, 3)
    depths = []
    for i, leg in enumerate(spec.legs):
        if stance[i] > 0.5:
            a = np.cumsum(q[i])
            depths.append(float(np.sum(np.asarray(leg.segments) * np.cos(a))))
    if not depths:
        return None
    return float(np.mean(depths)) + spec.foot_radius + float(spec.com[2])


def leg_kinematics(leg: LegSpec, q) -> tuple[np.ndarray, np.ndarray]:
    """(foot position (3), Jacobian (3, 4)) in the trunk frame for one leg at ``q`` (4, kinematic order):
    leg3d.foot_position_3d and foot_jacobian_3d for a single pose in scalar arithmetic (the same formulas; the
    torques are computed at every 1 ms plant step, where the vectorised forms cost ~10x more; tested equal)."""
    p, j = _leg_kinematics_floats(leg, *(float(v) for v in q))
    return np.array(p), np.array(j)


def _leg_kinematics_floats(leg: LegSpec, q_ab: float, q1: float, q2: float, q3: float) -> tuple[list[float], list[list[float]]]:
    """:func:`leg_kinematics` as Python floats: (foot position (3), Jacobian rows (3 x 4)) as lists."""
    l1, l2, l3 = leg.segments
    a1, a2, a3 = q1, q1 + q2, q1 + q2 + q3
    s1, s2, s3, c1, c2, c3 = math.sin(a1), math.sin(a2), math.sin(a3), math.cos(a1), math.cos(a2), math.cos(a3)
    sx = -(l1 * s1 + l2 * s2 + l3 * s3)
    sz = -(l1 * c1 + l2 * c2 + l3 * c3)
    jx = (-(l1 * c1 + l2 * c2 + l3 * c3), -(l2 * c2 + l3 * c3), -l3 * c3)
    jz = (l1 * s1 + l2 * s2 + l3 * s3, l2 * s2 + l3 * s3, l3 * s3)
    ca, sa = math.cos(q_ab), math.sin(q_ab)
    p = [leg.hip_x + sx, leg.hip_y - sz * sa, sz * ca]
    j = [[0.0, jx[0], jx[1], jx[2]],
         [-sz * ca, -jz[0] * sa, -jz[1] * sa, -jz[2] * sa],
         [-sz * sa, jz[0] * ca, jz[1] * ca, jz[2] * ca]]
    return p, j


def stance_leg_torques(leg: LegSpec, q, qd, force_world, rotation, q_ref, qd_ref, kp_posture: float, kd_posture: float,
                       kd_damping: float, kd_abduction: float) -> np.ndarray:
    """Torques (4, kinematic order q_ab then sagittal) of a stance leg: ``-J^T f`` for the ground force
    ``force_world`` (Di Carlo et al. 2018; leg3d.stance_torques), plus the posture PD toward the sagittal
    references ``q_ref``/``qd_ref`` (3, model convention) projected onto ``null(J)`` (``I - J^+ J``: a joint
    torque there moves the leg's shape, not the foot, so the force stays the plan's), plus joint damping
    (``kd_damping`` on the sagittal joints, ``kd_abduction`` on the roll)."""
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    _, j = leg_kinematics(leg, q)
    tau = -j.T @ (np.asarray(rotation, dtype=float).T @ np.asarray(force_world, dtype=float))
    null = np.eye(4) - np.linalg.pinv(j) @ j
    err = np.zeros(4)
    err[1:] = kp_posture * (np.asarray(q_ref) - q[1:]) + kd_posture * (np.asarray(qd_ref) - qd[1:])
    tau = tau + null @ err
    tau[1:] -= kd_damping * qd[1:]
    tau[0] -= kd_abduction * qd[0]
    return tau


def _pinv(a: np.ndarray) -> np.ndarray:
    """``np.linalg.pinv(a)`` (default ``rcond``) for a real 2-D ``a`` without its wrappers' per-call cost: the same
    LAPACK call and the same array operations in the same order, so the same bits. A non-converged SVD (NaN
    singular values, after numpy's RuntimeWarning) goes to ``np.linalg.pinv`` itself, which raises its
    LinAlgError."""
    u, s, vt = _svd_s(a, signature="d->ddd")
    cutoff = 1e-15 * s.max()
    if not cutoff == cutoff:
        return np.linalg.pinv(a)
    large = s > cutoff
    s = np.divide(1, s, where=large, out=s)
    s[~large] = 0
    return np.matmul(vt.T, np.multiply(s[:, None], u.T))


def _stance_projector(leg: LegSpec, q) -> tuple[list[list[float]], list[list[float]]]:
    """(foot Jacobian J (3 x 4), ``I - J^+ J`` (4 x 4)) as nested lists of floats for one leg at ``q`` (4 floats,
    kinematic order): what :func:`stance_leg_torques` computes from the joint angles alone (numpy's own arithmetic
    for the projector), so a caller may reuse it at an unchanged ``q``."""
    _, j = _leg_kinematics_floats(leg, *q)
    ja = np.array(j)
    return j, (np.eye(4) - _pinv(ja) @ ja).tolist()


def _stance_leg_torques_floats(leg: LegSpec, q, qd, force_world, rot_rows, q_ref, qd_ref, kp_posture: float,
                               kd_posture: float, kd_damping: float, kd_abduction: float,
                               projector=None) -> list[float]:
    """:func:`stance_leg_torques` in Python floats (the closed loop's hot path: numpy's per-call cost on 3- and
    4-vectors was most of a step): ``q``, ``qd`` (4), ``force_world`` (3), ``q_ref``, ``qd_ref`` (3) lists of
    floats, ``rot_rows`` R_WB's rows as lists. Each product and sum is taken in the order numpy took it: the
    elementwise operations by their definition; ``R^T f`` and ``J^T f`` (numpy's transposed views) summed left to
    right (``-J`` negated first, as numpy's ``-j.T`` is), and ``null(J) e`` (a C-ordered 4 x 4 times a 4-vector)
    as ``(n_0 e_0 + n_2 e_2) + (n_1 e_1 + n_3 e_3)``, which is what OpenBLAS's dgemv gives for them on this
    project's machine (checked bit for bit on random inputs and in the closed-loop logs); elsewhere they may differ
    by a rounding. The null-space projector itself is numpy's (:func:`_pinv`: an SVD); ``projector``: that of
    :func:`_stance_projector` at this ``q``, if the caller has it (None: computed here)."""
    j, null = _stance_projector(leg, q) if projector is None else projector
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rot_rows
    f0, f1, f2 = force_world
    g0, g1, g2 = r00 * f0 + r10 * f1 + r20 * f2, r01 * f0 + r11 * f1 + r21 * f2, r02 * f0 + r12 * f1 + r22 * f2
    j0, j1, j2 = j
    e0 = 0.0
    e1 = kp_posture * (q_ref[0] - q[1]) + kd_posture * (qd_ref[0] - qd[1])
    e2 = kp_posture * (q_ref[1] - q[2]) + kd_posture * (qd_ref[1] - qd[2])
    e3 = kp_posture * (q_ref[2] - q[3]) + kd_posture * (qd_ref[2] - qd[3])
    tau = []
    for k in range(4):
        n = null[k]
        t = ((-j0[k]) * g0 + (-j1[k]) * g1 + (-j2[k]) * g2) + ((n[0] * e0 + n[2] * e2) + (n[1] * e1 + n[3] * e3))
        tau.append(t - (kd_abduction if k == 0 else kd_damping) * qd[k])
    return tau


def swing_foot_target(leg: LegSpec, q_ref, q_ab_ref: float, rotation, p_trunk, sigma: float, clearance: float,
                      dx: float, ground_z: float) -> np.ndarray:
    """The swing foot's target (3, trunk frame): the generator's sagittal reference pose rolled by the
    ab/adduction reference (leg3d.foot_position_3d), moved ``dx`` forward (the Raibert feedback step) and
    lifted in the world's z where it would pass lower than ``ground_z + clearance sin(pi sigma)`` (``sigma``
    in [0, 1]: the swing's progress). The lift is there because the paper's swing references are not
    ground-consistent (experiments/retarget: the hind feet sit centimetres off in stance, so some swing
    feet scrape), and a scraping swing foot carries load the plan gave to the stance feet."""
    rot = np.asarray(rotation, dtype=float)
    p_des = leg_kinematics(leg, np.concatenate([[q_ab_ref], q_ref]))[0] + np.array([dx, 0.0, 0.0])
    z_world = float((rot @ p_des)[2] + p_trunk[2])
    z_min = ground_z + clearance * math.sin(math.pi * min(max(sigma, 0.0), 1.0))
    if z_world < z_min:
        p_des = p_des + rot.T @ np.array([0.0, 0.0, z_min - z_world])
    return p_des


def swing_joint_targets(leg: LegSpec, q_ref, q_ab_ref: float, p_des, iterations: int = 6, damping: float = 0.05) -> np.ndarray:
    """Joint targets (4, kinematic order) of a swing leg: the references ``(q_ab_ref, q_ref)`` moved toward the
    foot target ``p_des`` (trunk frame) by damped least-squares steps ``J^T (J J^T + lambda^2 I)^-1 e``
    (Wampler 1986; Nakamura & Hanafusa 1986): starting at the references, each step is a minimum-norm one, so
    the leg keeps the generator's shape as far as the target allows, and the damping ``lambda`` (m) bounds the
    step near the straight leg's singularity (one undamped pseudo-inverse step folded the hock by 3 rad for
    an 11 cm lift). The result stays inside the joints' limits."""
    q = np.concatenate([[q_ab_ref], np.asarray(q_ref, dtype=float)])
    target = np.asarray(p_des, dtype=float)
    lo = np.concatenate([[leg.abduction.lower], leg.lower])
    hi = np.concatenate([[leg.abduction.upper], leg.upper])
    for _ in range(iterations):
        p, j = leg_kinematics(leg, q)
        err = target - p
        if float(err @ err) < 1.0e-8:
            break
        q = np.clip(q + j.T @ np.linalg.solve(j @ j.T + damping * damping * np.eye(3), err), lo, hi)
    return q


def _swing_foot_target_floats(leg: LegSpec, q_ref, q_ab_ref: float, rot: np.ndarray, p_trunk_z: float, sigma: float,
                              clearance: float, dx: float, ground_z: float) -> list[float]:
    """:func:`swing_foot_target` in Python floats: ``q_ref`` (3) a list, ``rot`` R_WB as an array, the result a list.
    ``R p`` (a C-ordered 3 x 3 times a vector) stays numpy's own, as its BLAS sum order is not a plain one;
    ``R^T dz`` (numpy's transposed view) is summed left to right, which is what OpenBLAS gives for it on this
    project's machine (checked bit for bit); the rest is elementwise."""
    p, _ = _leg_kinematics_floats(leg, q_ab_ref, *q_ref)
    p_des = [p[0] + dx, p[1] + 0.0, p[2] + 0.0]
    z_world = float((rot @ np.array(p_des))[2] + p_trunk_z)
    z_min = ground_z + clearance * math.sin(math.pi * min(max(sigma, 0.0), 1.0))
    if z_world < z_min:
        dz = z_min - z_world
        r = rot.tolist()
        p_des = [p_des[k] + ((r[0][k] * 0.0 + r[1][k] * 0.0) + r[2][k] * dz) for k in range(3)]
    return p_des


#: swing_joint_targets's default damping term lambda^2 I (its expression, so the same bits)
_DLS_DAMPING = 0.05 * 0.05 * np.eye(3)


def _swing_joint_targets_floats(leg: LegSpec, q_ref, q_ab_ref: float, p_des, lo, hi, iterations: int = 6) -> list[float]:
    """:func:`swing_joint_targets` (default damping) in Python floats: ``q_ref`` (3), ``p_des`` (3) and the joint
    limits ``lo``, ``hi`` (4, kinematic order) lists; the result a list. ``J J^T`` and the 3 x 3 solve stay numpy's
    (LAPACK's dgesv through numpy's own gufunc); ``e . e`` and ``J^T x`` (numpy's ddot and transposed view) are
    summed left to right, which is what OpenBLAS gives for them on this project's machine (checked bit for bit);
    the rest, with np.clip's ``min(max(x, lo), hi)``, is elementwise."""
    q = [q_ab_ref, *q_ref]
    t0, t1, t2 = p_des
    for _ in range(iterations):
        p, j = _leg_kinematics_floats(leg, *q)
        e0, e1, e2 = t0 - p[0], t1 - p[1], t2 - p[2]
        if e0 * e0 + e1 * e1 + e2 * e2 < 1.0e-8:
            break
        ja = np.array(j)
        x = _solve1(ja @ ja.T + _DLS_DAMPING, np.array([e0, e1, e2]), signature="dd->d")
        if not np.all(np.isfinite(x)):
            # numpy's own solve, which raises its LinAlgError for a singular matrix
            x = np.linalg.solve(ja @ ja.T + _DLS_DAMPING, np.array([e0, e1, e2]))
        x0, x1, x2 = x.tolist()
        j0, j1, j2 = j
        q = [min(max(q[k] + (j0[k] * x0 + j1[k] * x1 + j2[k] * x2), lo[k]), hi[k]) for k in range(4)]
    return q


def swing_leg_torques(q, qd, q_target, qd_ref, kp, kd) -> np.ndarray:
    """Torques (4, kinematic order) of a swing leg: joint PD toward ``q_target`` (swing_joint_targets) with
    the sagittal reference rates ``qd_ref`` (3; the roll's rate target is zero), gains ``kp``/``kd`` (4)."""
    qd_r = np.concatenate([[0.0], np.asarray(qd_ref, dtype=float)])
    return np.asarray(kp) * (np.asarray(q_target) - np.asarray(q)) + np.asarray(kd) * (qd_r - np.asarray(qd))


def _pd_floats(q_target, q, qd_target, qd, kp, kd) -> list[float]:
    """:func:`swing_leg_torques` in Python floats (elementwise, so the same bits): ``kp (q_target - q) + kd
    (qd_target - qd)`` over lists of four; ``qd_target`` includes the roll's zero."""
    return [kp[k] * (q_target[k] - q[k]) + kd[k] * (qd_target[k] - qd[k]) for k in range(4)]


def abduction_reference(leg: LegSpec, rotation, p_trunk, target_world) -> float:
    """The hip-roll angle (rad, clipped to the joint's limits) that puts the leg's plane through the world
    point ``target_world`` (a foothold on the ground) at the trunk's current pose: the target taken into
    the trunk frame, then leg3d.abduction_angle (so a trunk roll is compensated)."""
    foot_trunk = np.asarray(rotation, dtype=float).T @ (np.asarray(target_world, dtype=float) - np.asarray(p_trunk, dtype=float))
    return float(abduction_angle(leg, foot_trunk))


def track_path(heading: float, path_xy, yaw: float, p_xy, vx: float, vy: float, yaw_rate: float, period: float,
               k_lateral: float, max_correction: float) -> tuple[float, np.ndarray, float, float]:
    """One step of the commanded path: the commanded heading advances at ``yaw_rate`` and the path point at
    the commanded velocity (heading frame) over ``period``. The point is then slid along the heading to the
    robot's own longitudinal position (no position feedback along the path: the speed stays the command's),
    and the lateral offset ``e`` becomes a lateral-speed correction ``-k_lateral e`` (clipped to
    ``+-max_correction``, m/s). [DC18]'s reference restarts from the measured yaw and position, so it
    never undoes a heading or sideways drift; this puts the command's heading and path back into it.
    Returns (heading, path point, lateral speed to plan for, the heading unwrapped next to ``yaw``)."""
    heading = float(heading) + yaw_rate * period
    c, s = math.cos(heading), math.sin(heading)
    path = np.asarray(path_xy, dtype=float) + period * np.array([c * vx - s * vy, s * vx + c * vy])
    e = np.asarray(p_xy, dtype=float) - path
    path = path + (c * e[0] + s * e[1]) * np.array([c, s])
    e_lat = -s * e[0] + c * e[1]
    vy_ref = vy - float(np.clip(k_lateral * e_lat, -max_correction, max_correction))
    yaw_ref = yaw + math.remainder(heading - yaw, 2.0 * math.pi)
    return heading, path, vy_ref, yaw_ref


@dataclass(frozen=True)
class PlantLayout:
    """Where the 3-D model's free base and 16 joints sit in the plant's state vector [q; v]."""

    nq: int
    base_q: int  # quaternion (w, x, y, z) then position, 7 entries
    base_v: int  # angular velocity (world) then translational velocity (world), 6 entries
    q_index: np.ndarray  # (4, 4) per leg, kinematic order (abduction, 3 sagittal)
    v_index: np.ndarray  # (4, 4)

    @classmethod
    def of(cls, plant, model, spec: QuadrupedSpec) -> PlantLayout:
        trunk = plant.GetBodyByName(spec.trunk, model)
        if not trunk.is_floating_base_body():
            raise ValueError(f"body {spec.trunk!r} is not floating: the 3-D stack needs the free base (add_quadruped(..., base='free'))")
        qi = np.zeros((N_LEGS, 4), int)
        vi = np.zeros((N_LEGS, 4), int)
        for i, leg in enumerate(spec.legs):
            for k, name in enumerate((leg.abduction.joint,) + leg.joints):
                j = plant.GetJointByName(name, model)
                qi[i, k], vi[i, k] = j.position_start(), j.velocity_start()
        return cls(nq=plant.num_positions(), base_q=trunk.floating_positions_start(),
                   base_v=trunk.floating_velocities_start_in_v(), q_index=qi, v_index=vi)

    def split(self, x):
        """(R_WB, p_trunk, omega_world, v_trunk_world, q (4, 4), qd (4, 4)) from the plant state ``x``."""
        x = np.asarray(x, dtype=float)
        q, v = x[:self.nq], x[self.nq:]
        b, bv = self.base_q, self.base_v
        return (quat_to_rotation(q[b:b + 4]), q[b + 4:b + 7], v[bv:bv + 3], v[bv + 3:bv + 6], q[self.q_index], v[self.v_index])


# ---------------------------------------------------------------------------------------------
# the system
# ---------------------------------------------------------------------------------------------


def _make_system():
    from pydrake.systems.framework import BasicVector, LeafSystem

    class Stack3dController(LeafSystem):
        """The 3-D stack of the module docstring (its contract is there)."""

        def __init__(self, spec: QuadrupedSpec, plant, model, params: GaitParams, joint_map: JointMap,
                     gains: Stack3dGains | None = None):
            super().__init__()
            if not spec.has_abduction or spec.com is None or spec.inertia is None:
                raise ValueError(f"spec {spec.name!r} must be a 3-D spec with com and inertia (drake_gait.robots.table3.table3_3d)")
            self.gains = gains or Stack3dGains()
            self.gains.validate()
            self.spec, self.params, self.joint_map = spec, params, joint_map
            self.layout = PlantLayout.of(plant, model, spec)
            self.mpc = CentroidalMpc(spec.mass, self.gains.inertia_scale * np.asarray(spec.inertia), self.gains.mpc)
            self._hips = np.array([[leg.hip_x, leg.hip_y, 0.0] for leg in spec.legs])
            for name, n in (("q_desired", 12), ("qdot_desired", 12), ("leg_phases", 4), ("stance", 4), ("speed", 1),
                            ("yaw_rate", 1), ("lateral_speed", 1)):
                self.DeclareVectorInputPort(name, n)
            self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
            h0 = self.gains.height if self.gains.height is not None else 0.5
            self.groups = {
                "forces": self.DeclareDiscreteState(np.zeros(3 * N_LEGS)),
                "height": self.DeclareDiscreteState([h0]),
                "abduction_ref": self.DeclareDiscreteState(np.zeros(N_LEGS)),
                "solves": self.DeclareDiscreteState(np.zeros(2)),
                # the commanded heading (rad) and path point (world x, y, m): track_path
                "heading": self.DeclareDiscreteState(np.zeros(1)),
                "path": self.DeclareDiscreteState(np.zeros(2)),
                # what the plan is for now: the heading (unwrapped next to the measured yaw) and lateral speed
                "command_ref": self.DeclareDiscreteState(np.zeros(2)),
            }
            self.DeclarePeriodicDiscreteUpdateEvent(self.gains.mpc_period, 0.0, self._solve)
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
            self.DeclareVectorOutputPort("actuation", 16, self._calc_actuation)
            self.DeclareStateOutputPort("mpc_forces", self.groups["forces"])
            self.DeclareVectorOutputPort("abduction_reference", N_LEGS, self._calc_ab_ref)

        # -- inputs ------------------------------------------------------------------------------
            self._init_hot_path(plant.num_positions())

        def _init_hot_path(self, nq: int) -> None:
            # the actuation's constants, read once: the input ports, the plant-state columns of the legs' joints,
            # the gains as Python floats
            self._ports = {name: self.GetInputPort(name) for name in
                           ("q_desired", "qdot_desired", "leg_phases", "stance", "speed", "yaw_rate", "lateral_speed",
                            "plant_state")}
            lay = self.layout
            self._q_cols = lay.q_index.tolist()
            self._v_cols = (lay.v_index + nq).tolist()
            self._sign, self._offset = self.joint_map.sign, self.joint_map.offset
            g = self.gains
            self._kp_swing, self._kd_swing = [float(v) for v in g.kp_swing], [float(v) for v in g.kd_swing]
            self._limits = [([float(leg.abduction.lower)] + [float(v) for v in leg.lower],
                             [float(leg.abduction.upper)] + [float(v) for v in leg.upper]) for leg in self.spec.legs]
            # _torques's quantities of the plant state alone, and the state they are for
            self._state_key, self._state = None, None

        def _in(self, context, name: str, default: float | None = None) -> np.ndarray:
            port = self._ports[name]
            if default is not None and not port.HasValue(context):
                return np.array([default])
            return np.asarray(port.Eval(context), dtype=float)

        def _commands(self, context):
            return (float(self._in(context, "speed")[0]), float(self._in(context, "lateral_speed", 0.0)[0]),
                    float(self._in(context, "yaw_rate", 0.0)[0]))

        def _references(self, context):
            q, qd = self.joint_map.to_model(self._in(context, "q_desired"), self._in(context, "qdot_desired"))
            return q.reshape(N_LEGS, 3), qd.reshape(N_LEGS, 3)

        # -- the plan ----------------------------------------------------------------------------
        def _initialize(self, context, discrete):
            self._solve(context, discrete, initial=True)

        def _solve(self, context, discrete, initial: bool = False):
            g = self.gains
            rot, p, w, v, q, _ = self.layout.split(self._in(context, "plant_state"))
            vx, vy, wz = self._commands(context)
            stance = self._in(context, "stance")
            q_ref, _ = self._references(context)
            state, com = body_state(rot, p, w, v, self.spec.com)
            # height target: the generator's stance legs' height, low-passed (or the configured constant)
            h_old = float(context.get_discrete_state(self.groups["height"]).value()[0])
            h_gen = height_from_references(self.spec, q_ref.ravel(), stance) if g.height is None else g.height
            if h_gen is None:
                h = h_old
            elif initial or g.height_filter == 0.0:
                h = h_gen
            else:
                h = h_old + (h_gen - h_old) * min(1.0, g.mpc_period / g.height_filter)
            cfg = self.mpc.config
            yaw = state.rpy[2]
            if initial:
                heading, path = yaw, p[:2]
            else:
                heading = float(context.get_discrete_state(self.groups["heading"]).value()[0])
                path = context.get_discrete_state(self.groups["path"]).value()
            heading, path, vy, yaw_ref = track_path(heading, path, yaw, p[:2], vx, vy, wz, 0.0 if initial else g.mpc_period,
                                                    g.k_lateral, g.max_lateral_correction)
            sched = schedule_from_generator(self._in(context, "leg_phases"), stance, vx, self.params, cfg.horizon, cfg.dt)
            feet = rot @ np.array([foot_position_3d(leg, q[i]) for i, leg in enumerate(self.spec.legs)]).T
            feet = feet.T + p
            # a scheduled foot that is not on the ground carries nothing now (a trot's bounce lifts feet)
            sched[0] &= feet[:, 2] - self.spec.foot_radius < g.touchdown_height
            targets = self._footholds(rot, p, w, v, vx, vy, wz, h, yaw_ref, self._in(context, "leg_phases"))
            feet_h = np.broadcast_to(feet, (cfg.horizon, N_LEGS, 3)).copy()
            # a swing foot's force only counts once it has landed: at its foothold
            feet_h[:, ~sched[0]] = targets[~sched[0]]
            # the reference starts from the commanded heading, not the measured yaw
            ref_from = BodyState(rpy=(state.rpy[0], state.rpy[1], yaw_ref), position=state.position, omega=state.omega,
                                 velocity=state.velocity)
            ref = reference_from_command(ref_from, VelocityCommand(vx=vx, vy=vy, yaw_rate=wz, height=h), cfg.horizon, cfg.dt)
            plan = self.mpc.solve(state, ref, sched, feet_h)
            forces = plan.first
            discrete.get_mutable_vector(self.groups["forces"]).SetFromVector(forces.ravel())
            discrete.get_mutable_vector(self.groups["height"]).SetFromVector([h])
            discrete.get_mutable_vector(self.groups["heading"]).SetFromVector([heading])
            discrete.get_mutable_vector(self.groups["path"]).SetFromVector(path)
            discrete.get_mutable_vector(self.groups["command_ref"]).SetFromVector([yaw_ref, vy])
            ab = np.array([abduction_reference(leg, rot, p, targets[i]) for i, leg in enumerate(self.spec.legs)])
            discrete.get_mutable_vector(self.groups["abduction_ref"]).SetFromVector(ab)
            n = context.get_discrete_state(self.groups["solves"]).value()
            discrete.get_mutable_vector(self.groups["solves"]).SetFromVector([n[0] + 1, n[1] + (0 if plan.success else 1)])

        def _footholds(self, rot, p, w, v, vx, vy, wz, h, heading, phases):
            """(4, 3) world touchdown points: Raibert's heuristic at each hip, with the hip's own velocity
            (the COM's plus omega x r, so a turn moves the neutral point of the front and hind feet apart)."""
            hips = p + self._hips @ rot.T
            out = np.empty((N_LEGS, 3))
            v_des_body = rot_z(heading) @ np.array([vx, vy, 0.0])
            t_st = float(eq19_stance_time(max(vx, 0.0), self.params))
            t_st = min(t_st, 1.0) if math.isfinite(t_st) else 1.0
            t_sw = self.params.swing_time
            for i in range(N_LEGS):
                r = hips[i] - p
                v_hip = v + np.cross(w, r)
                v_hip_des = v_des_body + np.cross([0.0, 0.0, wz], r)
                ph = float(phases[i]) % (2.0 * math.pi)
                to_td = (2.0 * math.pi - ph) / math.pi * t_sw if ph >= math.pi else 0.0
                out[i] = raibert_foothold(hips[i], v_hip, v_hip_des, t_st, gain=self.gains.foothold_gain, height=h,
                                          yaw_rate_des=wz, time_to_touchdown=to_td, ground_z=self.spec.foot_radius)
            return out

        # -- torques -----------------------------------------------------------------------------
        def _calc_actuation(self, context, output: BasicVector) -> None:
            output.SetFromVector(self.torques(context))

        def _calc_ab_ref(self, context, output: BasicVector) -> None:
            ab = context.get_discrete_state(self.groups["abduction_ref"]).value().copy()
            ab[self._in(context, "stance") > 0.5] = np.nan
            output.SetFromVector(ab)

        def torques(self, context) -> np.ndarray:
            """The actuation (16, actuator order) at ``context``: the ``actuation`` port's value."""
            return self._torques(*(self._in(context, name) for name in
                                   ("plant_state", "q_desired", "qdot_desired", "stance", "leg_phases", "speed")),
                                 *(context.get_discrete_state(self.groups[name]).value() for name in
                                   ("forces", "abduction_ref", "command_ref", "height")))

        def _torques(self, x, q_desired, qdot_desired, stance, phases, speed, forces, ab_ref, command_ref,
                     height) -> np.ndarray:
            """The actuation (16, actuator order) for the plant state ``x``, the generator's outputs (paper
            convention), the forward speed command and the held plan (the discrete groups of the same names):
            the module docstring's items 3-5, computed in Python floats with numpy's operation order (see
            _stance_leg_torques_floats) where numpy's per-call cost dominated."""
            g = self.gains
            lay = self.layout
            nq, b, bv = lay.nq, lay.base_q, lay.base_v
            key = x.tobytes()
            if key != self._state_key:
                # what depends on the plant state alone, kept for the next evaluation: within a step Drake
                # evaluates the actuation again at the same plant state after the generator's update (for the
                # plant's contact results), and the stance legs' projectors (an SVD each) are most of the cost
                xl = x.tolist()
                rows = _rotation_rows(*xl[b:b + 4])
                q = [[xl[c] for c in cols] for cols in self._q_cols]
                self._state_key = key
                self._state = (xl, rows, np.array(rows), q, [[xl[c] for c in cols] for cols in self._v_cols], {})
            xl, rows, rot, q, qd, legs = self._state
            pz = xl[b + 6]
            v0, v1, v2 = xl[nq + bv + 3:nq + bv + 6]
            # JointMap.to_model's elementwise sign * q + offset
            q_ref = (self._sign * q_desired + self._offset).tolist()
            qd_ref = (self._sign * qdot_desired).tolist()
            flags, ph = stance.tolist(), phases.tolist()
            f = forces.tolist()
            vx = float(speed[0])
            yaw, vy = command_ref.tolist()
            # the Raibert feedback step k (v - v_des), forward in the heading frame: row 0 of R_z(yaw)^T (a
            # transposed view in numpy, summed left to right) times v, less the command
            h = float(height[0])
            k = math.sqrt(h / GRAVITY) if g.foothold_gain is None else g.foothold_gain
            cy, sy = math.cos(yaw), math.sin(yaw)
            v_err0 = (cy * v0 + sy * v1 + 0.0 * v2) - vx
            radius = self.spec.foot_radius
            kp, kd = self._kp_swing, self._kd_swing
            tau = []
            for i, leg in enumerate(self.spec.legs):
                qi, qdi = q[i], qd[i]
                qr, qdr = q_ref[3 * i:3 * i + 3], qd_ref[3 * i:3 * i + 3]
                if flags[i] > 0.5:
                    if i not in legs:
                        p_foot, _ = _leg_kinematics_floats(leg, *qi)
                        # a C-ordered 3 x 3 times a vector: numpy's own (its BLAS sum order is not a plain one)
                        legs[i] = [float((rot @ np.array(p_foot))[2]), None]
                    if legs[i][0] + pz - radius >= g.touchdown_height:
                        # reach for the ground on the joint references (a foot lifted by a bounce comes back
                        # down with them; at the planned height most stance references reach below the ground)
                        tau.append(_pd_floats([qi[0]] + qr, qi, [0.0] + qdr, qdi, kp, kd))
                        continue
                    if legs[i][1] is None:
                        legs[i][1] = _stance_projector(leg, qi)
                    tau.append(_stance_leg_torques_floats(leg, qi, qdi, f[3 * i:3 * i + 3], rows, qr, qdr,
                                                          g.kp_posture, g.kd_posture, g.kd_stance, g.kd_abduction,
                                                          legs[i][1]))
                    continue
                sigma = min(max((ph[i] % (2.0 * math.pi) - math.pi) / math.pi, 0.0), 1.0)
                # the Raibert step, ramped in over the swing so the lift-off does not jump (np.clip's bounds order)
                dx = sigma * min(max(k * v_err0, -g.max_foothold_shift), g.max_foothold_shift)
                ab = float(ab_ref[i])
                p_des = _swing_foot_target_floats(leg, qr, ab, rot, pz, sigma, g.clearance, dx, radius)
                q_target = _swing_joint_targets_floats(leg, qr, ab, p_des, *self._limits[i])
                tau.append(_pd_floats(q_target, qi, [0.0] + qdr, qdi, kp, kd))
            # to_actuator_order: the sagittal joints leg by leg, then the abduction joints
            return np.array([t for row in tau for t in row[1:]] + [row[0] for row in tau])

        def solve_counts(self, context) -> tuple[int, int]:
            """(MPC solves, OSQP failures) so far in ``context``."""
            n = context.get_discrete_state(self.groups["solves"]).value()
            return int(n[0]), int(n[1])

    return Stack3dController


Stack3dController = _make_system()

__all__ = ["PlantLayout", "Stack3dController", "Stack3dGains", "abduction_reference", "body_state", "height_from_references",
           "leg_kinematics", "quat_to_rotation", "rpy_from_rotation", "schedule_from_generator", "stance_leg_torques",
           "swing_foot_target", "swing_joint_targets", "swing_leg_torques", "track_path"]
