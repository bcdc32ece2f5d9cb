"""The receding window as a table (beyond the paper; issue 12's speed target): every window solved once before the
run, from the dynamic plan's state at its start, with the derivatives of its first knots in that start state; in the
run the window at the measured state ``x`` is its affine model

    w(x) = w(x_a) + gain * dw/dx0 (x - x_a),        x_a: the dynamic plan's state at the window's start knot a,

in place of IPOPT (:mod:`drake_gait.control.receding`, ``policy: table``). ``gain`` 1 is the window's first-order
response; less trusts it less far from the plan (a measured state 0.03-0.12 rad from it in the joints: the active
rows change and the affine model overstates the window's answer; experiments/stack/README.md, "The window as a
table").

**Derivatives.** At IPOPT's solution ``z`` with multipliers ``lam``, the rows held are the equalities and the
inequalities whose multiplier exceeds ``active_tol`` (the rows whose Jacobian is zero, switched off by the
schedule's parameters, dropped). Differentiating the KKT conditions in the start (q, v) gives

    [H + d I, A^T; A, -d I] [dz; dlam] = [0; -dg_A/dx0]

(``H`` the Lagrangian's Hessian, ``A`` the held rows' Jacobian, ``d`` = ``regularisation``: the held rows are
dependent, e.g. a stance foot's floor row and its contact row), solved with CasADi's sparse LDL. The joints' torques
of a step are the inverse dynamics' joint rows (:attr:`WindowProblem.residual`), their derivatives by its Jacobian.

Contract of :func:`window_table`: the window problem, the dynamic plan, its swing floor and the knots between
windows in; a :class:`WindowTable` out (one entry per start knot 0, ``every``, 2 ``every``, ... up to the plan's last
knot), each window started from the previous one's solution as the receding window starts. :meth:`WindowTable.window`
evaluates the model at a knot and a measured state.
"""

import time
from dataclasses import dataclass

import numpy as np


@dataclass
class WindowTable:
    """The windows of :func:`window_table`: ``starts`` (k,) their start knots; ``x0`` (k, 2 nq) the plan's state
    there; ``w`` (k, every + 1, 2 nq + 20) the solution's first ``every`` + 1 knots, each row q (nq), v (nq), the
    joints' torques of the step into it (12; knot 0: zero) and forces (8); ``dw`` (k, every + 1, 2 nq + 20, 2 nq)
    their derivatives in the start state; ``status`` (k,) IPOPT's return status; ``seconds`` the build's wall time."""

    every: int
    starts: np.ndarray
    x0: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    status: list
    seconds: float = 0.0

    @property
    def not_solved(self) -> int:
        """The windows IPOPT did not solve (their affine model is that of the point it stopped at)."""
        return sum(s not in ("Solve_Succeeded", "Solved_To_Acceptable_Level") for s in self.status)

    def entry(self, knot: int) -> int:
        """The index of the window that serves ``knot``: the last that starts at or before it."""
        return int(np.clip(np.searchsorted(self.starts, knot, side="right") - 1, 0, len(self.starts) - 1))

    def window(self, knot: int, x: np.ndarray, gain: float) -> np.ndarray:
        """The window starting at ``knot`` (the last entry at or before it) from the measured state ``x`` (2 nq):
        ``w + gain dw (x - x0)``, (every + 1, 2 nq + 20)."""
        i = self.entry(knot)
        dx = np.asarray(x, dtype=float) - self.x0[i]
        return self.w[i] + gain * (self.dw[i] @ dx)


def window_table(problem, dyn, floor: np.ndarray, every: int, last: int | None = None, active_tol: float = 1e-7,
                 regularisation: float = 1e-8, start_states: dict | None = None) -> WindowTable:
    """The table of the module docstring for ``problem`` (a :class:`~drake_gait.control.dynamic_plan.WindowProblem`)
    on the dynamic plan ``dyn`` and its swing floor ``floor`` (the plan's knots, 4), windows every ``every`` knots
    from knot 0 to ``last`` (default: the plan's last knot). ``start_states`` (start knot -> state (2 nq)) replaces
    the plan's state as a window's start and linearisation point where it has the knot (e.g. the states a closed
    loop visited)."""
    import casadi as ca

    from .receding import window_guess

    if not (int(every) == every and 1 <= every <= problem.n):
        raise ValueError(f"window_table: every = {every!r} is invalid: must be an integer in [1, {problem.n}]")
    t_start = time.perf_counter()
    every, n = int(every), problem.n
    o = problem.opti
    z, g, lam = o.x, o.g, o.lam_g
    nq = problem.q.shape[0]
    start = ca.vertcat(problem.q_start, problem.v_start)
    hess, _ = ca.hessian(o.f + ca.dot(lam, g), z)
    parts = ca.Function("kkt_parts", [z, o.p, lam], [hess, ca.jacobian(g, z), ca.jacobian(g, start), o.lbg, o.ubg])
    parts = parts.expand()
    # where each variable's entries sit in z (vec: column by column, so knot by knot)
    where = {k: np.asarray(ca.evalf(ca.jacobian(ca.vec(getattr(problem, k)), z))).argmax(axis=1)
             for k in ("q", "v", "f")}
    res = problem.residual
    sym = res.sx_in()
    jres = ca.Function("jres", sym, [ca.jacobian(res(*sym), ca.vertcat(*sym))])
    jq = np.asarray(problem.joint_rows)
    nk = len(dyn.t)
    starts = np.arange(0, nk if last is None else min(int(last) + 1, nk), every)
    x0s, ws, dws, status = [], [], [], []
    previous = None
    for a in starts:
        x0 = np.concatenate([dyn.q[a], dyn.v[a]])
        if start_states is not None and int(a) in start_states:
            x0 = np.asarray(start_states[int(a)], dtype=float).copy()
        sl, guess = window_guess(dyn, int(a), n, x0, previous)
        q, v, f, st = problem.solve(dyn.q_generator[sl], dyn.command[sl], dyn.stance[sl], floor[sl],
                                    (x0[:nq], x0[nq:]), guess, (0.0, 0.0, 0.0), measured=True)
        previous = (int(a), q, v, f)
        zs, ls, ps = (np.asarray(o.debug.value(e)).ravel() for e in (z, lam, o.p))
        H, J, Jp, lb, ub = parts(zs, ps, ls)
        lb, ub = np.asarray(lb).ravel(), np.asarray(ub).ravel()
        held = (np.abs(ub - lb) < 1e-12) | (np.abs(ls) > active_tol)
        held &= np.asarray(ca.sum2(ca.fabs(J))).ravel() > 0
        rows = np.flatnonzero(held).tolist()
        A, nz = J[rows, :], H.shape[0]
        m = A.shape[0]
        K = ca.sparsify(ca.blockcat([[H + regularisation * ca.DM.eye(nz), A.T], [A, -regularisation * ca.DM.eye(m)]]))
        rhs = ca.vertcat(ca.DM.zeros(nz, 2 * nq), -Jp[rows, :])
        lin = ca.Linsol("kkt", "ldl", K.sparsity())
        lin.sfact(K)
        lin.nfact(K)
        dz = np.asarray(lin.solve(K, rhs))[:nz]
        d = {k: dz[where[k]].reshape(n + 1, -1, 2 * nq) for k in where}  # (knot, entry, start)
        w = np.zeros((every + 1, 2 * nq + 20))
        dw = np.zeros((every + 1, 2 * nq + 20, 2 * nq))
        for j in range(every + 1):
            w[j, :nq], w[j, nq:2 * nq], w[j, 2 * nq + 12:] = q[j], v[j], f[j]
            dw[j, :nq], dw[j, nq:2 * nq], dw[j, 2 * nq + 12:] = d["q"][j], d["v"][j], d["f"][j]
            if j > 0:
                w[j, 2 * nq:2 * nq + 12] = np.asarray(res(q[j], v[j], v[j - 1], f[j])).ravel()[jq]
                jac = np.asarray(jres(q[j], v[j], v[j - 1], f[j]))[jq]
                dw[j, 2 * nq:2 * nq + 12] = jac @ np.vstack([d["q"][j], d["v"][j], d["v"][j - 1], d["f"][j]])
        x0s.append(x0)
        ws.append(w)
        dws.append(dw)
        status.append(st)
    return WindowTable(every, starts, np.array(x0s), np.array(ws), np.array(dws), status,
                       time.perf_counter() - t_start)


__all__ = ["WindowTable", "window_table"]
