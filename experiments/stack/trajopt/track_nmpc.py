"""Experiment: profile_plan.py's plan as the guess of a receding window re-solved from the measured state (a
whole-body nonlinear MPC), its torques fed forward with joint PDs about it, instead of the stack's force plan.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/track_nmpc.py PLAN.npz DURATION [KEY=VALUE ...]

Every ``NMPC_EVERY`` knots (default 3: 60 ms) at a knot time t_a, the window problem of
drake_gait/control/dynamic_plan.py (``WindowProblem``, the product's costs and bounds; ``NMPC_KNOTS`` knots,
default 30: 0.6 s) is solved from the simulation's state at t_a (``measured``: knot 0's foot and limit rows and the
first step's landing bound dropped), on the generator's schedule and joints of the saved plan, started from the
previous window's solution where it reaches and the saved plan beyond. Until the next solve, in (t_{a+j-1},
t_{a+j}]: ``u = tau_j + kp (q_ref - q) + kd (v_ref - v)`` on the joints (tau_j the window's torques of that step,
q_ref, v_ref its knots interpolated linearly; kp, kd the stack's rule ``joint_gains`` at ``NMPC_HZ`` Hz, default
4, damping ratio 1), clipped to the effort limits. Prints whatif/assist.py's numbers and the solves' statistics.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "whatif"))

import track_plan  # noqa: E402

import drake_gait.control.stack as stack_module  # noqa: E402
from drake_gait.control.dynamic_plan import DynamicPlanConfig, WindowProblem, swing_fraction  # noqa: E402
from drake_gait.control.planar_dynamics import build  # noqa: E402
from drake_gait.model import add_quadruped  # noqa: E402
from drake_gait.robots import table3  # noqa: E402

MPC: dict = {"a": None, "stats": []}


def _window(a: int, n: int):
    """The saved plan's knots a .. a + n (past its end: its last knot repeated)."""
    plan = track_plan.PLAN
    return np.clip(np.arange(a, a + n + 1), 0, len(plan["t"]) - 1)


def late_landings(down, floor, gap, step: float):
    """The window's schedule with a landing moved later where the measured foot (``gap``, m above the ground, per
    foot) is further from the ground than ``step`` (the landing bound per knot) allows at knot 1: that foot stays
    in swing (floor 0) until the knot by which it can come down ``step`` per knot, at most to its stance's last
    knot but one."""
    down, floor = down.copy(), floor.copy()
    for i in range(down.shape[1]):
        if not down[1, i] or gap[i] <= step:
            continue
        run = int(np.argmin(np.r_[down[1:, i], False]))  # knots 1 .. run are down
        late = min(int(np.ceil(gap[i] / step)) - 1, run - 1)
        down[1:1 + late, i] = False
        floor[1:1 + late, i] = 0.0
    return down, floor


def _solve(a: int, x) -> None:
    plan, prob, pm, n = track_plan.PLAN, MPC["prob"], MPC["pm"], MPC["n"]
    sl = _window(a, n)
    nq = pm.nq
    gq, gv, gf = plan["q"][sl].copy(), plan["v"][sl].copy(), plan["forces"][sl].copy()
    gq[:, 0] += x[0] - gq[0, 0]
    if MPC["a"] is not None:  # the previous solution where it reaches
        shift = a - MPC["a"]
        keep = n + 1 - shift
        if keep > 0:
            gq[:keep], gv[:keep], gf[:keep] = MPC["q"][shift:], MPC["v"][shift:], MPC["f"][shift:]
            gq[keep:, 0] += gq[keep - 1, 0] - plan["q"][sl][keep - 1, 0]
    gq[0], gv[0] = x[:nq], x[nq:]
    down, floor = late_landings(plan["stance"][sl], MPC["floor"][sl], np.asarray(pm.feet(x[:nq]))[1] - MPC["r"],
                                MPC["landing_step"]) if MPC["late"] else (plan["stance"][sl], MPC["floor"][sl])
    tw = time.perf_counter()
    q, v, f, status = prob.solve(plan["q_gen"][sl], plan["v_cmd"][sl], down, floor,
                                 (np.asarray(x[:nq]), np.asarray(x[nq:])), (gq, gv, gf), (0.0, 0.0, 0.0),
                                 measured=True)
    MPC["stats"].append((time.perf_counter() - tw, status))
    tau = np.zeros((n + 1, 12))
    for k in range(1, n + 1):
        tau[k] = np.asarray(prob.residual(q[k], v[k], v[k - 1], f[k])).ravel()[pm.joint_starts]
    MPC.update(a=a, q=q, v=v, f=f, tau=tau)


def _nmpc_torques(self, x, stance, forces, t):
    h = MPC["h"]
    x = np.asarray(x, dtype=float)
    a_now = int(round(t / h))
    if MPC["a"] is None or (a_now - MPC["a"] >= MPC["every"] and abs(t - a_now * h) < 1.5e-3):
        _solve(a_now, x)
    j = int(min(max(np.ceil(t / h - MPC["a"] - 1e-9), 1), MPC["n"]))
    s = float(np.clip((t - (MPC["a"] + j - 1) * h) / h, 0.0, 1.0))
    jq = MPC["pm"].joint_starts
    nq = MPC["pm"].nq
    q_ref = (1 - s) * MPC["q"][j - 1, jq] + s * MPC["q"][j, jq]
    v_ref = (1 - s) * MPC["v"][j - 1, jq] + s * MPC["v"][j, jq]
    u = MPC["tau"][j] + MPC["kp"] * (q_ref - x[jq]) + MPC["kd"] * (v_ref - x[nq + np.asarray(jq)])
    return np.clip(u, -MPC["effort"], MPC["effort"])


def main(argv) -> int:
    data = np.load(argv[0])
    track_plan.PLAN.update({k: data[k] for k in data.files})
    plan = track_plan.PLAN
    spec = table3()
    plant = MultibodyPlant(0.0)
    model = add_quadruped(plant, "planar")
    plant.Finalize()
    pm = build(plant, model, spec)
    h = float(plan["h"])
    cfg = DynamicPlanConfig(enabled=True, knot=h)
    n = int(os.environ.get("NMPC_KNOTS", "30"))
    t0 = time.perf_counter()
    MPC.update(prob=WindowProblem(pm, spec, cfg, n), pm=pm, n=n, h=h, every=int(os.environ.get("NMPC_EVERY", "3")))
    print(f"nmpc: window of {n} knots built in {time.perf_counter() - t0:.1f} s")
    stance = np.asarray(plan["stance"], bool)
    floor = cfg.clearance * (1.0 - (2.0 * swing_fraction(stance) - 1.0) ** 4) * (~stance)
    floor[:-1][~stance[:-1] & stance[1:]] = 0.0
    MPC.update(floor=floor, r=spec.foot_radius, landing_step=cfg.landing_speed * h,
               late=os.environ.get("NMPC_LATE", "0") == "1")
    kp, kd = stack_module.joint_gains(plant, model, spec, np.asarray(plan["q_gen"][0]),
                                      float(os.environ.get("NMPC_HZ", "4")), 1.0)
    MPC.update(kp=kp, kd=kd, effort=np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs]))
    stack_module._plan = track_plan._optimised_plan
    stack_module.StackController._torques = _nmpc_torques
    import assist

    try:
        assist.main([str(plan["scenario"]), track_plan.run_duration(argv[1]), "none", "0", *argv[2:]])
    finally:
        secs = np.array([s for s, _ in MPC["stats"]])
        bad = [st for _, st in MPC["stats"] if st not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")]
        if len(secs):
            print(f"nmpc: {len(secs)} solves, {np.mean(secs):.2f} s mean, {np.max(secs):.2f} s max; not solved "
                  f"{len(bad)} ({sorted(set(bad))})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
