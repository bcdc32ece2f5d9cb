"""Experiment: profile_plan.py's optimised plan tracked by a whole-body QP (wbc/wbc.py's WbcSolver) fed with the
plan's own accelerations and ground forces, instead of the stack's force plan and joint PDs.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/track_wbc.py PLAN.npz DURATION [KEY=VALUE ...]

Every control step: the plant's M, C v - tau_g, the feet's Jacobians and Jdot v at the measured state; desired
accelerations the plan's own over the knot interval, ``(v_k - v_{k-1}) / h`` (``PLAN_SPLINE=1``: its positions'
cubic spline's second derivative), plus PDs toward its positions and rates: the trunk's z and pitch at ``TRUNK_HZ``
(env, default 3) and its x rate, the joints at ``JOINT_HZ`` (default 10), critically damped; tasks weighed as the
force they take (mass, pitch inertia, the joint's M_jj), the joints' ``W_JOINT`` (default 100) times more; the
feet the generator's schedule puts down held still by soft rows (``HARD_CONTACT=1``: constraints) with their velocity
decaying at 20 / s and drawn to the ground at 5 Hz, the others force-free; forces near the plan's of the interval
(``W_FORCE`` per N^2, default 1e-3), friction 0.6. The joints' torques follow from the QP's accelerations and
forces; where OSQP fails, the stack's own. ``WBC_TRACE=N`` prints every N-th step's errors; ``WBC_DEBUG=1`` the
first failures. Prints whatif/assist.py's numbers and OSQP's statuses. Needs ``osqp`` and ``scipy`` in the venv.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from scipy.interpolate import CubicSpline

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "wbc"))

import track_plan  # noqa: E402
from wbc import WbcSolver, WbcWeights  # noqa: E402

import drake_gait.control.stack as stack_module  # noqa: E402

_stack_torques = stack_module.StackController._torques
STATE: dict = {}
STATS = {"calls": 0, "failed": 0}


def _setup(self):
    plan = track_plan.PLAN
    tk, q = plan["t"], plan["q"]
    s = CubicSpline(tk, q, axis=0)
    spec = self.spec
    plant, model = self._plant, self._model
    nv = plant.num_velocities()
    effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
    w = WbcWeights(hard_contact=bool(os.environ.get("HARD_CONTACT")), f_min=0.0)
    STATE.update(spline=s, d1=s.derivative(1), d2=s.derivative(2), tk=tk, forces=plan["forces"].reshape(-1, 4, 2),
                 solver=WbcSolver(nv, 3, 4, effort, w, 0.6, 0.0, 2000.0), weights=w,
                 feet=[(plant.GetBodyByName(leg.foot, model), np.array([0.0, 0.0, -leg.segments[2]])) for leg in spec.legs],
                 ctx=plant.CreateDefaultContext(), x0=None)
    osqp_solve = STATE["solver"]._solver.solve

    def solve_and_count():
        res = osqp_solve()
        STATS[res.info.status] = STATS.get(res.info.status, 0) + 1
        return res
    STATE["solver"]._solver.solve = solve_and_count


def _wbc_torques(self, x, stance, forces, t):
    if not STATE:
        _setup(self)
    S = STATE
    plant, ctx = self._plant, S["ctx"]
    nq = len(x) // 2
    plant.SetPositionsAndVelocities(ctx, self._model, x)
    q, v = x[:nq], x[nq:]
    tc = min(t, float(S["tk"][-1]))
    tk = S["tk"]
    k = int(min(max(np.searchsorted(tk, tc), 1), len(tk) - 1))  # the knot interval (t_{k-1}, t_k]
    if os.environ.get("PLAN_SPLINE"):
        qp, vp, ap = S["spline"](tc), S["d1"](tc), S["d2"](tc)
    else:  # the plan's own backward-Euler step: its acceleration and forces over the interval
        vk, vk1 = track_plan.PLAN["v"][k], track_plan.PLAN["v"][k - 1]
        h = tk[k] - tk[k - 1]
        ap = (vk - vk1) / h
        s_ = tc - tk[k - 1]
        vp = vk1 + s_ * ap
        qp = track_plan.PLAN["q"][k - 1] + s_ * vk
    if S["x0"] is None:
        S["x0"] = q[0] - qp[0]
    qp = qp.copy()
    qp[0] += S["x0"]
    mass = plant.CalcMassMatrix(ctx)
    bias = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
    jac = np.zeros((4, 2, nq))
    jdv = np.zeros((4, 2))
    wf = plant.world_frame()
    w = S["weights"]
    kc = w.contact_rate
    wc = 2.0 * math.pi * w.contact_frequency
    down = np.asarray(stance, dtype=float) > 0.5
    for i, (body, pt) in enumerate(S["feet"]):
        j = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, body.body_frame(), pt, wf, wf)
        jac[i] = j[[0, 2]]
        acc = plant.CalcBiasTranslationalAcceleration(ctx, JacobianWrtVariable.kV, body.body_frame(),
                                                      pt.reshape(3, 1), wf, wf)[:, 0]
        vf = jac[i] @ v
        height = plant.CalcPointsPositions(ctx, body.body_frame(), pt.reshape(3, 1), wf)[2, 0] - self.spec.foot_radius
        pull = np.array([0.0, wc * wc * (height + w.contact_depth)])
        jdv[i] = acc[[0, 2]] + kc * vf + pull
    th = float(os.environ.get("TRUNK_HZ", "3"))
    jh = float(os.environ.get("JOINT_HZ", "10"))
    wt, wj = 2 * math.pi * th, 2 * math.pi * jh
    acc_t = ap[:3] + 2 * wt * (vp[:3] - v[:3])
    acc_t[1:] += wt * wt * (qp[1:3] - q[1:3])
    acc_j = ap[3:] + wj * wj * (qp[3:] - q[3:]) + 2 * wj * (vp[3:] - v[3:])
    m_diag = np.diag(mass)
    scale_t = np.array([self.spec.mass, self.spec.mass, self.spec.pitch_inertia]) ** 2
    w_leg = np.where(np.repeat(down, 3), w.w_stance, w.w_swing) * float(os.environ.get("W_JOINT", "100"))
    f_ref = S["forces"][k] * down[:, None]
    solver = S["solver"]
    solver.w.w_force = float(os.environ.get("W_FORCE", "1e-3"))
    tau, _, _, ok = solver.solve(mass, bias, jac, jdv, down, acc_t, acc_j, scale_t, w_leg * m_diag[3:] ** 2, f_ref)
    STATS["calls"] += 1
    if os.environ.get("WBC_TRACE") and STATS["calls"] % int(os.environ["WBC_TRACE"]) == 1:
        print(f"t {t:.3f} base err {np.round(q[:3] - qp[:3], 3)} rate err {np.round(v[:3] - vp[:3], 2)} joints err "
              f"{np.round(q[3:9] - qp[3:9], 2)} tau {np.round(tau[:6], 0) if ok else None} "
              f"plan {np.round(track_plan.PLAN['tau'][k][:6], 0)}")
    if not ok:
        STATS["failed"] += 1
        if os.environ.get("WBC_DEBUG") and STATS["failed"] < 6:
            heights = [plant.CalcPointsPositions(ctx, b.body_frame(), p.reshape(3, 1), wf)[2, 0] for b, p in S["feet"]]
            print(f"t {t:.3f} down {down.astype(int)} foot heights mm {np.round(1000 * np.array(heights)).astype(int)}"
                  f" jdv {np.round(jdv, 1).tolist()} acc_t {np.round(acc_t, 1)} gravity rows "
                  f"{np.round(bias[3:], 1)}")
        return _stack_torques(self, x, stance, forces, t)
    return np.asarray(tau, dtype=float)


if __name__ == "__main__":
    data = np.load(sys.argv[1])
    track_plan.PLAN.update({k: data[k] for k in data.files})
    stack_module._plan = track_plan._optimised_plan
    stack_module.StackController._torques = _wbc_torques
    import assist

    try:
        assist.main([str(track_plan.PLAN["scenario"]), track_plan.run_duration(sys.argv[2]), "none", "0",
                     *sys.argv[3:]])
    finally:
        print(f"QP calls {STATS.pop('calls')}, failed {STATS.pop('failed')}; OSQP's statuses {STATS}")
