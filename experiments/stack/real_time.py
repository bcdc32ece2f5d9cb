"""Where a receding window's time goes, and what one QP per window (a real-time iteration) would cost (issue 12's
speed target; findings in README.md, "Real time: the window's solvers").

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/real_time.py capture /tmp/trot.pkl   # 1.5 s of trot
    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/real_time.py ipopt /tmp/trot.pkl [sx|mx]
    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/real_time.py qp /tmp/trot.pkl [osqp proxqp daqp ...]

``capture`` runs diagrams/trot_receding_stack.yaml for 1.5 s and pickles every measured window's inputs with
IPOPT's solution and wall time; ``ipopt`` re-solves every third one (``sx``: the product's expanded graph, ``mx``:
the graph unexpanded) and prints IPOPT's per-function wall times; ``qp`` builds the Gauss-Newton QP of one window at
its guess (the cost's residuals' Jacobian for the Hessian, the constraints linearised) and times QP solvers on it.
"""

import dataclasses
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
SCENARIO = ROOT / "diagrams" / "trot_receding_stack.yaml"


def controller(duration=0.1):
    from drake_gait.run import build
    from drake_gait.scenario import load_scenario

    built = build(dataclasses.replace(load_scenario(SCENARIO, {}, "experiment"), duration=duration))
    return next(s for s in built.diagram.GetSystems() if hasattr(s, "_problem"))


def capture(out):
    from drake_gait.control import dynamic_plan as dp
    from drake_gait.run import simulate
    from drake_gait.scenario import load_scenario

    rec, orig = [], dp.WindowProblem.solve

    def solve(self, *args, **kw):
        t0 = time.perf_counter()
        res = orig(self, *args, **kw)
        if kw.get("measured"):
            rec.append((args, kw, res, time.perf_counter() - t0))
        return res

    dp.WindowProblem.solve = solve
    simulate(dataclasses.replace(load_scenario(SCENARIO, {}, "experiment"), duration=1.5), record=False)
    pickle.dump(rec, open(out, "wb"))
    print(f"{len(rec)} windows, mean {np.mean([r[3] for r in rec]):.2f} s")


def ipopt(path, mode="sx"):
    rec = pickle.load(open(path, "rb"))
    prob = controller()._problem
    o = prob.opti
    o.solver("ipopt", {"print_time": False, "expand": mode == "sx"},
             {"print_level": 0, "sb": "yes", "max_iter": 300, "tol": 1e-6, "acceptable_tol": 1e-4,
              "mu_strategy": "adaptive"})
    for i, (args, kw, res, _) in enumerate(rec[2::3]):
        t0 = time.perf_counter()
        q, v, f, status = prob.solve(*args, **kw)
        s = o.stats()
        walls = {k[7:]: round(x, 3) for k, x in s.items() if k.startswith("t_wall_nlp") and x > 0.005}
        print(f"{mode} window {i}: {time.perf_counter() - t0:.2f} s, {s['iter_count']} iterations, {status}, "
              f"|q - captured| {np.abs(q - res[0]).max():.1e}; {walls}", flush=True)


def qp(path, solvers):
    import casadi as ca

    rec = pickle.load(open(path, "rb"))
    prob = controller()._problem
    o = prob.opti
    x, p, r = o.x, o.p, prob.cost_residuals
    lin = ca.Function("lin", [x, p], [r, ca.jacobian(r, x), o.g, ca.jacobian(o.g, x), o.lbg, o.ubg]).expand()
    jr = ca.DM(lin.sparsity_out(1), 1)
    h_sp, a_sp = (jr.T @ jr + ca.DM.eye(x.shape[0])).sparsity(), lin.sparsity_out(3)
    args, kw, _, secs = rec[8]
    prob.set_window(*args, **kw)
    xk = np.asarray(o.value(x, o.initial())).ravel()
    pv = np.asarray(o.value(p, o.value_parameters())).ravel()
    t0 = time.perf_counter()
    rv, Jr, gv, Jg, lb, ub = lin(xk, pv)
    H = ca.project(2 * ca.mtimes(Jr.T, Jr) + 1e-6 * ca.DM.eye(x.shape[0]), h_sp)
    grad = 2 * ca.mtimes(Jr.T, rv)
    print(f"{x.shape[0]} variables, {o.g.shape[0]} rows; linearisation and Gauss-Newton Hessian "
          f"{time.perf_counter() - t0:.3f} s (IPOPT on this window: {secs:.2f} s)")
    lba, uba = np.asarray(lb - gv).ravel(), np.asarray(ub - gv).ravel()
    options = {"osqp": {"osqp": {"verbose": False, "eps_abs": 1e-5, "eps_rel": 1e-5, "max_iter": 4000}},
               "proxqp": {"proxqp": {"eps_abs": 1e-6}}, "qpoases": {"printLevel": "none", "sparse": True}}
    for name in solvers:
        solver = ca.conic("qp", name, {"h": h_sp, "a": a_sp}, {"error_on_fail": False, **options.get(name, {})})
        t0 = time.perf_counter()
        sol = solver(h=H, g=grad, a=Jg, lba=lba, uba=uba)
        dt = time.perf_counter() - t0
        adx = np.asarray(ca.mtimes(Jg, sol["x"])).ravel()
        viol = float(np.max(np.maximum(0.0, np.maximum(lba - adx, adx - uba))))
        print(f"{name}: {dt:.3f} s, {solver.stats().get('return_status')}, linearised rows violated by {viol:.1e}, "
              f"cost {float(sol['cost']):.4f}", flush=True)


if __name__ == "__main__":
    cmd, path = sys.argv[1], sys.argv[2]
    if cmd == "capture":
        capture(path)
    elif cmd == "ipopt":
        ipopt(path, *(sys.argv[3:4] or ["sx"]))
    else:
        qp(path, sys.argv[3:] or ["osqp", "proxqp", "daqp"])
