"""The planar robot's rigid-body dynamics as CasADi expressions, read from Drake's MultibodyPlant (its tree, joint
frames, masses and inertias), for the dynamic retargeting's trajectory optimisation
(:mod:`drake_gait.control.dynamic_plan`): exact first and second derivatives in compiled form.

``build(plant, model, spec)`` returns :class:`PlanarModel`, CasADi Functions of the plant's positions ``q`` (15:
the planar base's x, z, nose-up pitch, then the 12 joints, model convention) and velocities ``v`` (15, ``v =
qdot`` on the planar base and the revolute joints):

- ``mass(q)``: M (15 x 15); ``bias(q, v)``: C(q, v) v (Drake's ``CalcBiasTerm``); ``gravity(q)``: tau_g
  (``CalcGravityGeneralizedForces``): ``M vdot + C v = tau_g + B u + J^T f``;
- ``feet(q)``: the four foot-sphere centres' world (x, z) (2 x 4, LEGS order); ``feet_jac(q)``: their
  translational Jacobians w.r.t. v (8 x 15, rows x0 z0 x1 z1 ...);
- ``com(q)``: the whole robot's centre of mass (x, z);
- ``inverse_dynamics(q, v, a, f)``: ``M a + C v - tau_g - J^T f`` (f: the feet's world x, z ground forces, 8),
  in projected Newton-Euler form (each body's COM acceleration and angular acceleration through its own
  Jacobian), without forming M: 5.8k instructions against 41.6k for M and C v, which is what makes a solver's
  Hessians cheap.

Lagrange's equations of T(q, v) = sum 1/2 m |v_com|^2 + 1/2 w^T I w and V(q) = sum m g z_com, every body's pose
composed from the joints' fixed frames and their motion (planar joint: x, y in its frame and a turn about its z;
revolute: a turn about its axis). :func:`check` compares everything with Drake's own (to 3e-14 on Table 3's robot;
tests/test_dynamic_plan.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


def _rot(axis, angle):
    """Rotation about a unit axis (Rodrigues), CasADi."""
    a = np.asarray(axis, dtype=float)
    k = ca.DM([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


@dataclass
class PlanarModel:
    mass: ca.Function
    bias: ca.Function
    gravity: ca.Function
    feet: ca.Function
    feet_jac: ca.Function
    com: ca.Function
    inverse_dynamics: ca.Function
    nq: int
    base_start: int
    joint_starts: np.ndarray


def build(plant, model, spec) -> PlanarModel:
    nq = plant.num_positions()
    q = ca.SX.sym("q", nq)
    v = ca.SX.sym("v", nq)
    world = plant.world_body()
    poses = {int(world.index()): (ca.SX.eye(3), ca.SX.zeros(3))}
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(model)]
    pending = list(joints)
    while pending:  # parents before children
        j = pending.pop(0)
        pi = int(j.parent_body().index())
        if pi not in poses:
            pending.append(j)
            continue
        r_wp, p_wp = poses[pi]
        x_pf = j.frame_on_parent().GetFixedPoseInBodyFrame()
        x_bm = j.frame_on_child().GetFixedPoseInBodyFrame()
        r_pf, p_pf = ca.DM(x_pf.rotation().matrix()), ca.DM(x_pf.translation())
        s = j.position_start()
        if j.type_name() == "weld":
            r_fm, p_fm = ca.DM.eye(3), ca.DM.zeros(3)
            x_fm = j.X_FM() if hasattr(j, "X_FM") else None
            if x_fm is not None:
                r_fm, p_fm = ca.DM(x_fm.rotation().matrix()), ca.DM(x_fm.translation())
        elif j.type_name() == "revolute":
            r_fm, p_fm = _rot(j.revolute_axis(), q[s]), ca.DM.zeros(3)
        elif j.type_name() == "planar":
            r_fm = _rot([0.0, 0.0, 1.0], q[s + 2])
            p_fm = ca.vertcat(q[s], q[s + 1], 0)
        else:
            raise ValueError(f"planar_dynamics: joint {j.name()!r} is of type {j.type_name()!r}: only weld, revolute "
                             "and planar joints are supported (the planar base's model)")
        r_bm, p_bm = ca.DM(x_bm.rotation().matrix()), ca.DM(x_bm.translation())
        r_wf = r_wp @ r_pf
        p_wf = p_wp + r_wp @ p_pf
        r_wm = r_wf @ r_fm
        p_wm = p_wf + r_wf @ p_fm
        r_wb = r_wm @ r_bm.T
        p_wb = p_wm - r_wb @ p_bm
        poses[int(j.child_body().index())] = (r_wb, p_wb)

    g = 9.81
    a = ca.SX.sym("a", nq)
    fs = ca.SX.sym("f", 8)
    inv = ca.SX.zeros(nq)  # sum over bodies of J_c^T m (a_c - g) + J_w^T (I alpha + w x I w): M a + C v - tau_g
    kinetic, potential = 0, 0
    total, com_sum = 0.0, ca.SX.zeros(3)
    for bi in plant.GetBodyIndices(model):
        body = plant.get_body(bi)
        m = body.default_mass()
        if m == 0.0:
            continue
        r_wb, p_wb = poses[int(bi)]
        c_b = np.asarray(body.default_com())
        i_bo = body.default_rotational_inertia().CopyToFullMatrix3()
        i_cm = i_bo - m * (np.dot(c_b, c_b) * np.eye(3) - np.outer(c_b, c_b))  # parallel axes
        p_c = p_wb + r_wb @ ca.DM(c_b)
        v_c = ca.jtimes(p_c, q, v)
        rdot = ca.reshape(ca.jtimes(ca.vec(r_wb), q, v), 3, 3)
        w_hat = rdot @ r_wb.T
        w = ca.vertcat(w_hat[2, 1], w_hat[0, 2], w_hat[1, 0])
        i_w = r_wb @ ca.DM(i_cm) @ r_wb.T
        kinetic += 0.5 * m * ca.dot(v_c, v_c) + 0.5 * ca.dot(w, i_w @ w)
        jc = ca.jacobian(p_c, q)
        a_c = ca.jtimes(v_c, ca.vertcat(q, v), ca.vertcat(v, a))
        jw = ca.jacobian(w, v)
        alpha = ca.jtimes(w, ca.vertcat(q, v), ca.vertcat(v, a))
        inv += jc.T @ (m * (a_c + ca.DM([0.0, 0.0, g]))) + jw.T @ (i_w @ alpha + ca.cross(w, i_w @ w))
        potential += m * g * p_c[2]
        total += m
        com_sum += m * p_c
    mass = ca.hessian(kinetic, v)[0]
    dtdv = ca.gradient(kinetic, v)
    bias = ca.jtimes(dtdv, q, v) - ca.gradient(kinetic, q)
    gravity = -ca.gradient(potential, q)
    feet = []
    for leg in spec.legs:
        body = plant.GetBodyByName(leg.foot, model)
        r_wb, p_wb = poses[int(body.index())]
        p = p_wb + r_wb @ ca.DM([0.0, 0.0, -leg.segments[2]])
        feet.append(ca.vertcat(p[0], p[2]))
    feet_m = ca.horzcat(*feet)
    feet_v = ca.vertcat(*feet)
    com = com_sum / total
    inv = inv - ca.jacobian(feet_v, q).T @ fs
    base = plant.GetJointByName(spec.base_joint, model)
    jstarts = np.array([plant.GetJointByName(n, model).position_start() for n in spec.joint_names])
    return PlanarModel(
        mass=ca.Function("mass", [q], [ca.simplify(mass)]),
        bias=ca.Function("bias", [q, v], [bias]),
        gravity=ca.Function("gravity", [q], [gravity]),
        feet=ca.Function("feet", [q], [feet_m]),
        feet_jac=ca.Function("feet_jac", [q], [ca.jacobian(feet_v, q)]),
        com=ca.Function("com", [q], [ca.vertcat(com[0], com[2])]),
        inverse_dynamics=ca.Function("inverse_dynamics", [q, v, a, fs], [inv], {"cse": True}),
        nq=nq, base_start=base.position_start(), joint_starts=jstarts,
    )


def check(samples: int = 20, seed: int = 3) -> float:
    """Largest difference from Drake's M, C v, tau_g, feet and their Jacobians over random states."""
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import JacobianWrtVariable

    from ..model import add_quadruped
    from ..robots import table3

    spec = table3()
    plant = MultibodyPlant(0.0)
    model = add_quadruped(plant, "planar")
    plant.Finalize()
    pm = build(plant, model, spec)
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(samples):
        qk = rng.uniform(-1.0, 1.0, plant.num_positions())
        vk = rng.uniform(-3.0, 3.0, plant.num_velocities())
        plant.SetPositions(ctx, qk)
        plant.SetVelocities(ctx, vk)
        errs = [np.abs(plant.CalcMassMatrix(ctx) - np.asarray(pm.mass(qk))).max(),
                np.abs(plant.CalcBiasTerm(ctx) - np.asarray(pm.bias(qk, vk)).ravel()).max(),
                np.abs(plant.CalcGravityGeneralizedForces(ctx) - np.asarray(pm.gravity(qk)).ravel()).max()]
        fj = np.asarray(pm.feet_jac(qk))
        for i, leg in enumerate(spec.legs):
            body = plant.GetBodyByName(leg.foot, model)
            pt = np.array([0.0, 0.0, -leg.segments[2]])
            w = plant.CalcPointsPositions(ctx, body.body_frame(), pt.reshape(3, 1), plant.world_frame())[:, 0]
            errs.append(np.abs(w[[0, 2]] - np.asarray(pm.feet(qk))[:, i]).max())
            jac = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, body.body_frame(), pt,
                                                          plant.world_frame(), plant.world_frame())
            errs.append(np.abs(jac[[0, 2]] - fj[2 * i:2 * i + 2]).max())
        ak = rng.uniform(-5.0, 5.0, plant.num_velocities())
        fk = rng.uniform(-100.0, 100.0, 8)
        ref = plant.CalcMassMatrix(ctx) @ ak + plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
        ref = ref - fj.T @ fk
        errs.append(np.abs(ref - np.asarray(pm.inverse_dynamics(qk, vk, ak, fk)).ravel()).max() / 100.0)
        com = plant.CalcCenterOfMassPositionInWorld(ctx, [model])
        errs.append(np.abs(com[[0, 2]] - np.asarray(pm.com(qk)).ravel()).max())
        worst = max(worst, max(errs))
    return worst


