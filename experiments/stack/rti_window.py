"""Experiment (README.md, "Real time: the window's solvers"; not in the product): a real-time iteration of the
receding window (issue 12's speed): the window problem of
:class:`drake_gait.control.dynamic_plan.WindowProblem` (a measured start; the same dynamics, bounds and costs) written
stage by stage and solved by Gauss-Newton SQP steps, each one QP that HPIPM (a structure-exploiting interior point
for optimal-control QPs, through CasADi's ``conic``) solves.

**Stages.** Knot k's state ``x_k = (q_k, v_k, f_k)`` (15 + 15 + 8) and, for k < n, its control ``u_k = (v_{k+1},
f_{k+1})``, so that the backward-Euler step is the linear map ``x_{k+1} = (q_k + h v_{k+1}, v_{k+1}, f_{k+1})``. Every
row of the window problem is a row of one stage: knot k's own (joint limits, the feet over the floor or on the ground,
the forces' bounds and pyramid) on ``x_k``, the step to knot k + 1's (the inverse dynamics' base rows and torque
bounds, no slip, the landing bounds) on ``(x_k, u_k)`` through ``q_{k+1} = q_k + h v_{k+1}``; the start (knot 0's
q, v) is a bound. Every cost term is a squared residual of one stage, so the Gauss-Newton Hessian ``2 J' J`` is
block-diagonal by stage, as HPIPM needs.

**Contract of** :meth:`WindowRti.solve`: :meth:`WindowProblem.solve`'s arguments for a measured start (``start`` =
the measured (q, v)); returns (q, v, f, status) as it does, after ``iterations`` SQP steps from ``guess`` (full
steps, no line search: the real-time iteration of Diehl et al., started from the previous window's solution shifted),
status ``"Solve_Succeeded"`` when every QP was solved, else HPIPM's status of the first that was not.

Compare with IPOPT on captured windows (``real_time.py capture``): ``python experiments/stack/rti_window.py
/tmp/trot.pkl [iterations]``.
"""

import math

import numpy as np

from drake_gait.control.dynamic_plan import speed_weights

#: per-knot parameters: the generator's joints (12), the command, the speed cost's root weight, the schedule (4), the
#: floor (4), knot rows on (1), the smallest vertical force (4), both feet down at k and k + 1 (4), a landing at k + 1
#: (4), the landing step's bound (4)
_P_FIXED = 12 + 1 + 1 + 4 + 4 + 1 + 4 + 4 + 4 + 4


class WindowRti:
    """The receding window in stage form (module docstring), built once for ``n`` knot intervals."""

    def __init__(self, pm, spec, cfg, n: int, ground_stiffness: float = 0.0, iterations: int = 1,
                 regularisation: float = 1e-6, hpipm_options: dict | None = None, relax: float = 1e-6):
        import casadi as ca

        if cfg.compliant_ground and not ground_stiffness > 0.0:
            raise ValueError(f"dynamic_plan.compliant_ground needs the plant's contact stiffness, got "
                             f"{ground_stiffness!r} N/m (WindowRti)")
        h = float(cfg.knot)
        self.n, self.h, self.cfg, self.pm = n, h, cfg, pm
        self.iterations, self.radius = int(iterations), float(spec.foot_radius)
        self.landing_step = cfg.landing_speed * h
        nq = pm.nq
        nx, nu = 2 * nq + 8, nq + 8
        self.nq, self.nx, self.nu = nq, nx, nu
        ls = max(int(cfg.landing_steps), 1)
        self.n_early = ls - 1
        npk = _P_FIXED + 4 * self.n_early
        self.npk = npk
        jq, bq = list(pm.joint_starts), pm.base_start
        effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
        lower = np.concatenate([np.asarray(leg.lower, dtype=float) for leg in spec.legs])
        upper = np.concatenate([np.asarray(leg.upper, dtype=float) for leg in spec.legs])
        mid = 0.5 * (lower + upper)
        r = spec.foot_radius
        kg = float(ground_stiffness) if cfg.compliant_ground else 0.0
        X = [ca.SX.sym(f"x{k}", nx) for k in range(n + 1)]
        U = [ca.SX.sym(f"u{k}", nu) for k in range(n)]
        P = [ca.SX.sym(f"p{k}", npk) for k in range(n + 1)]
        inf = np.inf

        def split_p(p):
            i = 0
            out = {}
            for name, size in (("q_gen", 12), ("v_cmd", 1), ("sw", 1), ("down", 4), ("floor", 4), ("on", 1),
                               ("load", 4), ("noslip", 4), ("land", 4), ("bound", 4), ("early", 4 * self.n_early)):
                out[name] = p[i:i + size]
                i += size
            return out

        def knot_rows(x, p):
            """Knot k's own rows on x_k (value, lower, upper)."""
            q, f = x[:nq], x[2 * nq:]
            pk = split_p(p)
            on = pk["on"]
            feet = pm.feet(q)
            fz = feet[1, :].T
            fzz, fxx = f[1::2], f[0::2]
            sink = fzz / kg if kg > 0.0 else 0.0
            rows = [q[jq] * on + (1 - on) * mid,
                    (fz - r + sink - pk["floor"]) * on,
                    pk["down"] * (fz - r + sink) * on,
                    fzz - pk["load"],
                    fzz - cfg.f_max * pk["down"],
                    fxx - cfg.friction * fzz,
                    -fxx - cfg.friction * fzz]
            lo = [lower, np.zeros(4), np.full(4, -inf), np.zeros(4), np.full(4, -inf), np.full(4, -inf),
                  np.full(4, -inf)]
            hi = [upper, np.full(4, inf), np.zeros(4), np.full(4, inf), np.zeros(4), np.zeros(4), np.zeros(4)]
            return rows, lo, hi

        def step_rows(x, u, p):
            """The step from knot k to k + 1's rows on (x_k, u_k)."""
            q, v = x[:nq], x[nq:2 * nq]
            v1, f1 = u[:nq], u[nq:]
            q1 = q + h * v1
            pk = split_p(p)
            res = pm.inverse_dynamics(q1, v1, (v1 - v) / h, f1)
            feet0, feet1 = pm.feet(q), pm.feet(q1)
            dx, dz = (feet1[0, :] - feet0[0, :]).T, (feet1[1, :] - feet0[1, :]).T
            rows = [res[[bq, bq + 1, bq + 2]], res[jq], pk["noslip"] * dx,
                    pk["bound"] - pk["land"] * dx, pk["bound"] + pk["land"] * dx,
                    pk["bound"] - pk["land"] * dz, pk["bound"] + pk["land"] * dz]
            lo = [np.zeros(3), -effort, np.zeros(4)] + [np.zeros(4)] * 4
            hi = [np.zeros(3), effort, np.zeros(4)] + [np.full(4, inf)] * 4
            for j in range(self.n_early):
                e = pk["early"][4 * j:4 * j + 4]
                rows += [self.landing_step - e * dx, self.landing_step + e * dx,
                         self.landing_step - e * dz, self.landing_step + e * dz]
                lo += [np.zeros(4)] * 4
                hi += [np.full(4, inf)] * 4
            return rows, lo, hi, res

        def knot_cost(x, p):
            q, v, f = x[:nq], x[nq:2 * nq], x[2 * nq:]
            pk = split_p(p)
            return [q[jq] - pk["q_gen"], pk["sw"] * (v[bq] - pk["v_cmd"]), math.sqrt(cfg.force_weight) * f]

        def step_cost(x, u, res):
            v, f = x[nq:2 * nq], x[2 * nq:]
            v1, f1 = u[:nq], u[nq:]
            return [math.sqrt(1e-6 / h) * (v1 - v), math.sqrt(cfg.torque_weight) * res[jq],
                    math.sqrt(cfg.force_rate_weight) * (f1 - f)]

        w, g, lbg, ubg, r_all, ng = [], [], [], [], [], []
        for k in range(n + 1):
            w.append(X[k])
            kr, klo, khi = knot_rows(X[k], P[k])
            r_all += knot_cost(X[k], P[k])
            if k < n:
                w.append(U[k])
                v1, f1 = U[k][:nq], U[k][nq:]
                gap = ca.vertcat(X[k][:nq] + h * v1, v1, f1) - X[k + 1]
                g.append(gap)
                lbg.append(np.zeros(nx))
                ubg.append(np.zeros(nx))
                sr, slo, shi, res = step_rows(X[k], U[k], P[k])
                r_all += step_cost(X[k], U[k], res)
                kr, klo, khi = kr + sr, klo + slo, khi + shi
            lin = ca.vertcat(*kr)
            g.append(lin)
            lbg += klo
            ubg += khi
            ng.append(lin.shape[0])
        wv, pv, gv, rv = ca.vertcat(*w), ca.vertcat(*P), ca.vertcat(*g), ca.vertcat(*r_all)
        self.nw = wv.shape[0]
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)
        self._lin = ca.Function("rti_lin", [wv, pv], [rv, ca.jacobian(rv, wv), gv, ca.jacobian(gv, wv)])
        jr = ca.DM(self._lin.sparsity_out(1), 1)
        self._h_sp = (jr.T @ jr + ca.DM.eye(self.nw)).sparsity()
        self._reg = float(regularisation) * ca.DM.eye(self.nw)
        self._relax = float(relax)
        self._qp = ca.conic("rti_qp", "hpipm", {"h": self._h_sp, "a": self._lin.sparsity_out(3)},
                            {"N": n, "nx": [nx] * (n + 1), "nu": [nu] * n + [0], "ng": ng, "error_on_fail": False,
                             "hpipm": {"iter_max": 100, **(hpipm_options or {})}})
        self._ca = ca

    def parameters(self, q_gen, v_cmd, down, floor, start_q) -> np.ndarray:
        """The per-knot parameter vector (module docstring) of one window, its start measured at ``start_q``."""
        cfg, n = self.cfg, self.n
        d = np.asarray(down, dtype=float)
        if cfg.speed_reference > 0.0:
            ws = speed_weights(v_cmd, cfg.speed_weight, cfg.speed_reference)
        else:
            ws = np.full(n + 1, cfg.speed_weight)
        mg = self._mass * 9.81
        land0 = np.full(4, self.landing_step)
        gap = np.abs(np.asarray(self.pm.feet(start_q)).reshape(2, 4)[1] - self.radius) + 1e-3
        land0 = np.maximum(land0, gap)
        p = np.zeros((n + 1, self.npk))
        for k in range(n + 1):
            nxt = d[k + 1] if k < n else np.zeros(4)
            early = []
            for j in range(1, self.n_early + 1):
                # the step k -> k + 1 (k >= 1) before a landing at k + 1 + j
                e = d[k + 1 + j] * (1 - d[k + j]) if k >= 1 and k + 1 + j <= n else np.zeros(4)
                early.append(e)
            p[k] = np.concatenate([q_gen[k], [v_cmd[k], math.sqrt(ws[k])], d[k], floor[k], [0.0 if k == 0 else 1.0],
                                   (cfg.min_load * mg * d[k]) if k >= 1 else np.zeros(4), d[k] * nxt,
                                   nxt * (1 - d[k]), land0 if k == 0 else np.full(4, self.landing_step),
                                   *early])
        return p.ravel()

    def pack(self, q, v, f) -> np.ndarray:
        n = self.n
        parts = []
        for k in range(n + 1):
            parts.append(np.concatenate([q[k], v[k], f[k]]))
            if k < n:
                parts.append(np.concatenate([v[k + 1], f[k + 1]]))
        return np.concatenate(parts)

    def unpack(self, w):
        n, nx, nu, nq = self.n, self.nx, self.nu, self.nq
        xs = np.array([w[k * (nx + nu):k * (nx + nu) + nx] for k in range(n + 1)])
        return xs[:, :nq], xs[:, nq:2 * nq], xs[:, 2 * nq:]

    def solve(self, q_gen, v_cmd, down, floor, start, guess, v_base0=None, measured: bool = True):
        """:meth:`WindowProblem.solve` for a measured start by ``iterations`` Gauss-Newton SQP steps (module
        docstring). Returns (q, v, f, status)."""
        ca = self._ca
        p = self.parameters(np.asarray(q_gen), np.asarray(v_cmd), down, floor, start[0])
        gq, gv, gf = (np.array(a, dtype=float) for a in guess)
        gq[0], gv[0] = start[0], start[1]
        w = self.pack(gq, gv, gf)
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        status = "Solve_Succeeded"
        for _ in range(self.iterations):
            r, jr, g, jg = self._lin(w, p)
            hess = ca.project(2 * ca.mtimes(jr.T, jr) + self._reg, self._h_sp)
            grad = 2 * ca.mtimes(jr.T, r)
            g = np.asarray(g).ravel()
            lbx[:2 * self.nq] = ubx[:2 * self.nq] = np.concatenate(start) - w[:2 * self.nq]
            sol = self._qp(h=hess, g=grad, a=jg, lba=self._lbg - g - self._relax, uba=self._ubg - g + self._relax, lbx=lbx, ubx=ubx)
            st = self._qp.stats()
            if not st.get("success", False) and status == "Solve_Succeeded":
                status = str(st.get("return_status", "qp failed"))
            w = w + np.asarray(sol["x"]).ravel()
        q, v, f = self.unpack(w)
        return q, v, f, status

    def violation(self, q, v, f, q_gen, v_cmd, down, floor, start_q) -> float:
        """The largest violation of the window's rows at (q, v, f)."""
        p = self.parameters(np.asarray(q_gen), np.asarray(v_cmd), down, floor, start_q)
        _, _, g, _ = self._lin(self.pack(q, v, f), p)
        g = np.asarray(g).ravel()
        return float(np.max(np.maximum(0.0, np.maximum(self._lbg - g, g - self._ubg))))

    def cost(self, q, v, f, q_gen, v_cmd, down, floor, start_q) -> float:
        p = self.parameters(np.asarray(q_gen), np.asarray(v_cmd), down, floor, start_q)
        r, _, _, _ = self._lin(self.pack(q, v, f), p)
        return float(np.sum(np.asarray(r) ** 2))


def window_rti(pm, spec, cfg, n, ground_stiffness=0.0, iterations=1, **kw):
    """A :class:`WindowRti` for the robot ``spec`` (its mass sets the smallest vertical force)."""
    rti = WindowRti(pm, spec, cfg, n, ground_stiffness, iterations, **kw)
    rti._mass = float(spec.mass)
    return rti


__all__ = ["WindowRti", "window_rti"]


def compare(path, iterations=1):
    """Each third captured window: the iteration's time, HPIPM's status, the rows' violation and the cost against
    IPOPT's solution."""
    import pickle
    import time

    from real_time import SCENARIO, controller

    from drake_gait.closed_loop import ground_stiffness
    from drake_gait.robots import table3
    from drake_gait.scenario import load_scenario

    ctrl = controller()
    scenario = load_scenario(SCENARIO, {}, "experiment").scenario
    rti = window_rti(ctrl._pm, table3(), scenario.controller.dynamic_plan, ctrl._problem.n,
                     ground_stiffness(scenario.plant), iterations)
    for i, (args, _, res, secs) in enumerate(pickle.load(open(path, "rb"))[1::3]):
        q_gen, v_cmd, down, floor, start, guess, _ = args
        t0 = time.perf_counter()
        q, v, f, status = rti.solve(q_gen, v_cmd, down, floor, start, guess)
        dt = time.perf_counter() - t0
        at = (q_gen, v_cmd, down, floor, start[0])
        print(f"window {i}: {dt * 1e3:.0f} ms, {status}; rows violated by {rti.violation(q, v, f, *at):.2g} "
              f"(IPOPT's {rti.violation(*res[:3], *at):.2g}); cost {rti.cost(q, v, f, *at):.3f} (IPOPT's "
              f"{rti.cost(*res[:3], *at):.3f}, {secs:.2f} s)", flush=True)


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
    compare(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 1)
