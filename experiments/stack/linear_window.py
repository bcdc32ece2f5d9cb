"""The receding window's solution as a linear function of the measured state (issue 12's speed target): solve each
window once, offline, from the dynamic plan's own state, and keep the first steps' q, v, torques and forces with
their derivatives with respect to the start state (the KKT system at IPOPT's solution, its active rows held
active); the closed loop then evaluates ``window(x) ~ window(x_plan) + S (x - x_plan)`` in place of IPOPT.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/linear_window.py [scenario] [duration] [key=value ...]

Prints the table's build time, the run's AdvanceTo wall time, fall, agreement, speed and joints.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

_DEBUG = False
_TIMES = None
_SCALE = float(__import__('os').environ.get('LW_SCALE', '1'))
ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def sensitivity_table(ctrl, every: int, last: float, tol: float = 1e-7, reg: float = 1e-8):
    """Per window start a = 0, every, 2 every, ...: the window solved from the plan's state at a and, for its knots
    0 .. every, (q, v, tau, f) and their Jacobians with respect to the start (q, v)."""
    import casadi as ca

    from drake_gait.control.receding import window_guess

    prob, dyn, n = ctrl._problem, ctrl.dyn, ctrl._n
    o = prob.opti
    x, g, lam = o.x, o.g, o.lam_g
    nq = prob.q.shape[0]
    ps = ca.vertcat(prob.q_start, prob.v_start)
    lag = o.f + ca.dot(lam, g)
    hess, _ = ca.hessian(lag, x)
    parts = ca.Function("parts", [x, o.p, lam], [hess, ca.jacobian(g, x), ca.jacobian(g, ps), g, o.lbg, o.ubg])
    parts = parts.expand()
    sel = {k: np.asarray(ca.evalf(ca.jacobian(ca.vec(getattr(prob, k)), x))) for k in ("q", "v", "f")}
    idx = {k: np.argmax(sel[k], axis=1) for k in sel}  # x index of vec(var) entries (column major)
    res = prob.residual
    jres = ca.Function("jres", res.sx_in(), [ca.jacobian(res(*res.sx_in()), ca.vertcat(*res.sx_in()))])
    jq = np.asarray(ctrl._pm.joint_starts)
    nk = len(dyn.t)
    table, previous = {}, None
    for a in range(0, min(nk, int(round(last / ctrl._h)) + every + 1), every):
        x0 = np.concatenate([dyn.q[min(a, nk - 1)], dyn.v[min(a, nk - 1)]])
        sl, guess = window_guess(dyn, a, n, x0, previous)
        tic = time.perf_counter()
        q, v, f, status = prob.solve(dyn.q_generator[sl], dyn.command[sl], dyn.stance[sl], ctrl._floor[sl],
                                     (x0[:nq], x0[nq:]), guess, (0.0, 0.0, 0.0), measured=True)
        previous = (a, q, v, f)
        xs = np.asarray(o.debug.value(x)).ravel()
        ls = np.asarray(o.debug.value(lam)).ravel()
        pv = np.asarray(o.debug.value(o.p)).ravel()
        tic2 = time.perf_counter()
        H, J, Jp, gv, lb, ub = parts(xs, pv, ls)
        tic3 = time.perf_counter()
        lb, ub = np.asarray(lb).ravel(), np.asarray(ub).ravel()
        eq = np.abs(ub - lb) < 1e-12
        nonzero = np.asarray(ca.sum2(ca.fabs(J))).ravel() > 0
        active = np.flatnonzero((eq | (np.abs(ls) > tol)) & nonzero)
        A = J[active.tolist(), :]
        m, nx = A.shape[0], H.shape[0]
        H, A, Jp = np.asarray(H), np.asarray(A), np.asarray(Jp)
        # the active rows are dependent (a foot's floor row and its contact row, ...): a primal-dual regularised
        # KKT system, solved dense (about 2300 rows)
        K = np.block([[H + reg * np.eye(nx), A.T], [A, -reg * np.eye(m)]])
        rhs = np.vstack([np.zeros((nx, 2 * nq)), -Jp[active]])
        if _DEBUG:
            import pickle
            pickle.dump((np.asarray(H), np.asarray(J), np.asarray(Jp), ls, lb, ub, xs, active), open("/tmp/kkt.pkl", "wb"))
            raise SystemExit("dumped")
        Ks = ca.sparsify(ca.DM(K))
        lin = ca.Linsol("kkt", "ldl", Ks.sparsity())
        lin.sfact(Ks)
        lin.nfact(Ks)
        dx = np.asarray(lin.solve(Ks, ca.DM(rhs)))[:nx]
        if _TIMES is not None:
            _TIMES.append((tic2 - tic, tic3 - tic2, time.perf_counter() - tic3))
        S = {k: dx[idx[k]].reshape(n + 1, -1, 2 * nq) for k in ("q", "v", "f")}  # (knot, entry, start)
        rows = []
        for j in range(every + 1):
            if j == 0:
                tau, dtau = np.zeros(12), np.zeros((12, 2 * nq))
            else:
                tau = np.asarray(res(q[j], v[j], v[j - 1], f[j])).ravel()[jq]
                Jr = np.asarray(jres(q[j], v[j], v[j - 1], f[j]))[jq]
                dz = np.vstack([S["q"][j], S["v"][j], S["v"][j - 1], S["f"][j]])
                dtau = Jr @ dz
            rows.append((q[j], v[j], tau, f[j], S["q"][j], S["v"][j], dtau, S["f"][j]))
        table[a] = (x0, rows, status, int(m))
    return table


def run(path, duration, overrides):
    from drake_gait.control import receding

    cls = receding._make_system()
    receding._SYSTEM = cls
    built_at = {}

    def solve_window(self, context, discrete):
        if not hasattr(self, "_lw_table"):
            import os
            import pickle
            cache = os.environ.get("LW_TABLE")
            t0 = time.perf_counter()
            if cache and os.path.exists(cache):
                self._lw_table = pickle.load(open(cache, "rb"))
            else:
                self._lw_table = sensitivity_table(self, int(self.receding.every), float(duration))
                if cache:
                    pickle.dump(self._lw_table, open(cache, "wb"))
            built_at["s"] = time.perf_counter() - t0
            self._log = []
        x = np.asarray(self._state_in.Eval(context), dtype=float)
        a = int(round(context.get_time() / self._h))
        x0, rows, status, _ = self._lw_table[a]
        dx = (x - x0) * _SCALE
        n, nq = self._n, self._pm.nq
        w = np.zeros((n + 1, 2 * nq + 20))
        for j, (q, v, tau, f, Sq, Sv, St, Sf) in enumerate(rows):
            w[j] = np.concatenate([q + Sq @ dx, v + Sv @ dx, tau + St @ dx, f + Sf @ dx])
        w[len(rows):] = w[len(rows) - 1]
        jq = np.asarray(self._pm.joint_starts)
        self._log.append((a, dx, np.abs(rows[1][4][jq] @ dx).max(), np.abs(rows[1][6] @ dx).max(),
                          x[jq] - rows[0][0][jq]))
        discrete.get_mutable_vector(self.groups["window"]).SetFromVector(w.ravel())
        discrete.get_mutable_vector(self.groups["window_start"]).SetFromVector([a, 1.0])
        discrete.get_mutable_vector(self.groups["forces"]).SetFromVector(w[1, 2 * nq + 12:])
        counts = context.get_discrete_state(self.groups["window_solves"]).value()
        discrete.get_mutable_vector(self.groups["window_solves"]).SetFromVector([counts[0] + 1, counts[1]])

    cls._solve_window = solve_window
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from table_run import simulate_with

    result, m, total = simulate_with(path, duration, {}, overrides, "linear_window")
    x = result.column("x")
    speed = (x[-1] - x[0]) / (result.t[-1] - result.t[0]) / float(result.command.mean())
    print(json.dumps({"table_s": round(built_at.get("s", 0.0), 1), "advance_wall_s": round(result.wall_time, 1)
                      if hasattr(result, "wall_time") else None, "total_s": round(total, 1),
                      "realtime_factor": round(result.realtime_factor, 3), "fall": m["fall_time"],
                      "agreement": m["contact_agreement"]["per_foot"], "speed": round(speed, 3),
                      "joints": round(m["joint_rms_error_rad"]["overall"], 4)}, indent=1))
    import os
    if os.environ.get("OUT"):
        os.makedirs(os.environ["OUT"], exist_ok=True)
        json.dump(m, open(os.path.join(os.environ["OUT"], "metrics.json"), "w"), default=float)
    ctrl = next(s for s in result.diagram.GetSystems() if hasattr(s, "_log"))
    dq = np.array([r[2] for r in ctrl._log])
    dt = np.array([r[3] for r in ctrl._log])
    off = np.array([np.sqrt(np.mean(r[4] ** 2)) for r in ctrl._log])
    print(f"windows {len(dq)}: largest joint correction per window, rad: median {np.median(dq):.3f} 90% "
          f"{np.quantile(dq, 0.9):.3f} max {dq.max():.3f}; torque correction N m: median {np.median(dt):.1f} "
          f"max {dt.max():.1f}; joints off the nominal window's start, RMS rad: median {np.median(off):.3f} "
          f"max {off.max():.3f}")
    return result, m


if __name__ == "__main__":
    args = sys.argv[1:]
    path = args[0] if args else str(ROOT / "diagrams" / "trot_receding_stack.yaml")
    duration = float(args[1]) if len(args) > 1 else 3.0
    run(path, duration, args[2:])
