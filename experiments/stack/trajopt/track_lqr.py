"""Experiment: profile_plan.py's plan tracked by a time-varying LQR along it (its torques fed forward, state feedback
from a Riccati recursion on the plan's linearisation), instead of the stack's force plan and joint PDs.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/track_lqr.py PLAN.npz DURATION [KEY=VALUE ...]

The linearisation: the plan's own step from knot k - 1 to knot k (backward Euler, as profile_plan.py) with the feet
the schedule puts down at k held still at the velocity level (``J_i v_k = 0``, a plastic touchdown) and the others
force-free, as implicit equations in ``(q_k, v_k, f_k)`` given ``(q_{k-1}, v_{k-1}, u_k)``; its Jacobians (CasADi,
drake_gait/control/planar_dynamics.py) give ``dx_k = A_k dx_{k-1} + B_k du_k``. The cost per knot: ``dx' Q dx + du' R du`` with ``Q``
on the trunk's z, pitch and the joints' positions (``LQR_Q_TRUNK``, ``LQR_Q_JOINT``; the trunk's x position not at
all, its rate ``LQR_Q_VX``) and their rates (a tenth), ``R`` ``LQR_R`` per (N m)^2. In the simulation, every step
in the interval (t_{k-1}, t_k]: ``u = u_k - K_k (x - x_plan(t))`` (the plan's state interpolated linearly, its
x position's error ignored), clipped to the effort limits. Prints whatif/assist.py's numbers.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import casadi as ca
import numpy as np
from pydrake.multibody.plant import MultibodyPlant

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "whatif"))

import track_plan  # noqa: E402

import drake_gait.control.stack as stack_module  # noqa: E402
from drake_gait.control.planar_dynamics import build  # noqa: E402
from drake_gait.model import add_quadruped  # noqa: E402
from drake_gait.robots import table3  # noqa: E402

GAINS: dict = {}


def lqr_gains(plan: dict, spec, pm) -> np.ndarray:
    """K_k (knots, 12, 30) from the backward Riccati recursion along the plan (module docstring)."""
    nq = pm.nq
    q_k, v_k, f_k = ca.SX.sym("q", nq), ca.SX.sym("v", nq), ca.SX.sym("f", 8)
    q_p, v_p, u = ca.SX.sym("qp", nq), ca.SX.sym("vp", nq), ca.SX.sym("u", 12)
    down = ca.SX.sym("down", 4)
    h = float(plan["h"])
    jq = pm.joint_starts
    b = np.zeros((nq, 12))
    b[jq, np.arange(12)] = 1.0
    res = pm.inverse_dynamics(q_k, v_k, (v_k - v_p) / h, f_k) - ca.DM(b) @ u
    jac = pm.feet_jac(q_k)
    feet_v = jac @ v_k
    foot_rows = []
    for i in range(4):
        for a in range(2):
            foot_rows.append(down[i] * feet_v[2 * i + a] + (1 - down[i]) * f_k[2 * i + a])
    eqs = ca.vertcat(q_k - q_p - h * v_k, res, *foot_rows)
    z = ca.vertcat(q_k, v_k, f_k)
    p = ca.vertcat(q_p, v_p, u)
    jz = ca.Function("jz", [z, p, down], [ca.jacobian(eqs, z), ca.jacobian(eqs, p)])
    Q, V, F, T, S = plan["q"], plan["v"], plan["forces"], plan["tau"], plan["stance"]
    n = len(Q) - 1
    nx = 2 * nq
    qd = np.zeros(nx)
    qd[1:3] = float(os.environ.get("LQR_Q_TRUNK", "1e4"))
    qd[jq] = float(os.environ.get("LQR_Q_JOINT", "1e3"))
    qd[nq:] = 0.1 * qd[:nq]
    qd[nq] = float(os.environ.get("LQR_Q_VX", "100"))
    qm = np.diag(qd)
    rm = float(os.environ.get("LQR_R", "1e-2")) * np.eye(12)
    gains = np.zeros((n + 1, 12, nx))
    pmat = qm.copy()
    for k in range(n, 0, -1):
        ez, ep = jz(np.concatenate([Q[k], V[k], F[k]]), np.concatenate([Q[k - 1], V[k - 1], T[k]]), S[k].astype(float))
        d = -np.linalg.solve(np.asarray(ez), np.asarray(ep))
        a_mat, b_mat = d[:nx, :nx], d[:nx, nx:]
        btp = b_mat.T @ pmat
        kk = np.linalg.solve(rm + btp @ b_mat, btp @ a_mat)
        gains[k] = kk
        acl = a_mat - b_mat @ kk
        pmat = qm + kk.T @ rm @ kk + acl.T @ pmat @ acl
        pmat = 0.5 * (pmat + pmat.T)
    return gains


def _lqr_torques(self, x, stance, forces, t):
    plan = track_plan.PLAN
    tk = plan["t"]
    k = int(min(max(np.searchsorted(tk, t), 1), len(tk) - 1))
    s = float(np.clip((t - tk[k - 1]) / (tk[k] - tk[k - 1]), 0.0, 1.0))
    xp = np.concatenate([(1 - s) * plan["q"][k - 1] + s * plan["q"][k], (1 - s) * plan["v"][k - 1] + s * plan["v"][k]])
    dx = np.asarray(x, dtype=float) - xp
    dx[0] = 0.0
    u = plan["tau"][k] - GAINS["K"][k] @ dx
    every = float(os.environ.get("LQR_TRACE", "0"))
    if every and t >= GAINS.get("next_trace", 0.0):
        GAINS["next_trace"] = t + every
        print(f"t {t:.3f} trunk z, pitch err {np.round(dx[1:3], 3)} rates {np.round(dx[15:18], 2)} joints err RMS "
              f"{np.sqrt(np.mean(dx[3:15] ** 2)):.3f} |u| / effort max {np.max(np.abs(u) / GAINS['effort']):.2f}")
    effort = GAINS["effort"]
    return np.clip(u, -effort, effort)


if __name__ == "__main__":
    data = np.load(sys.argv[1])
    track_plan.PLAN.update({k: data[k] for k in data.files})
    spec = table3()
    plant = MultibodyPlant(0.0)
    model = add_quadruped(plant, "planar")
    plant.Finalize()
    pm = build(plant, model, spec)
    GAINS["K"] = lqr_gains(track_plan.PLAN, spec, pm)
    GAINS["effort"] = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
    print(f"LQR gains: largest |K| {np.abs(GAINS['K']).max():.0f}")
    stack_module._plan = track_plan._optimised_plan
    stack_module.StackController._torques = _lqr_torques
    import assist

    assist.main([str(track_plan.PLAN["scenario"]), track_plan.run_duration(sys.argv[2]), "none", "0",
                     *sys.argv[3:]])
