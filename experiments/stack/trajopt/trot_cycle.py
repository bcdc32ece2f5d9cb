"""Experiment: is there a trot the ground can carry with Table 3's robot near the generator's joint angles?

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/trot_cycle.py [--speed 2.69] [--stride 0.48]
        [--knots 52] [--speed-ratio R] [--friction 0.6] [--iterations 300]

One periodic stride of the generator's trot (its contact schedule at ``--knots`` knots over the cycle ``L / v +
T_sw``), posed as a trajectory optimisation of the whole planar robot (Drake's MultibodyPlant, 15 coordinates: the
planar base's x, z, pitch and the 12 joints): variables the positions and velocities at every knot, the ground
forces of the feet down and one foothold per stance; constraints the base's three rows of the dynamics (``M vdot +
C v = tau_g + J^T lambda``, backward Euler), the joints' torques within their effort limits, every stance foot on
its foothold (sphere centre a radius over the ground), every swing foot over the ground, friction pyramids, and
periodicity (the cycle returns to its start moved forward by the stride ``D``, free or set by ``--speed-ratio`` R
to R times the command); cost the joints' squared deviation from the generator's (model convention) plus small
force and acceleration terms. SNOPT, started from the stack's retargeted plan at the same instants.

Prints: solver status, the joints' RMS deviation from the generator's (the issue's bound is 0.20 rad per band),
the retargeted plan's for comparison, the largest base-row residual, the stride's speed against the command, the
largest torque share of its limit; saves the stride (positions, velocities, torques, forces) to
``out/trot_cycle_<speed>_<ratio>_<knots>_<clearance>.npz`` for track_cycle.py. ``--init`` (another knot count needs
scipy) starts from a saved stride instead. 26 knots: 2-3 minutes on one core (10 at 0.8 of the command).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import MathematicalProgram, SnoptSolver

from drake_gait.control.stack import plan_for_profile
from drake_gait.core import GaitParams, generate
from drake_gait.core.profiles import parse_profile
from drake_gait.model import add_quadruped
from drake_gait.robots import table3
from drake_gait.scenario import load_scenario


def build_plant():
    plant = MultibodyPlant(0.0)
    model = add_quadruped(plant, "planar")
    plant.Finalize()
    return plant, model


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=2.69)
    ap.add_argument("--stride", type=float, default=0.48)
    ap.add_argument("--knots", type=int, default=52)
    ap.add_argument("--speed-ratio", type=float, default=None)
    ap.add_argument("--friction", type=float, default=0.6)
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--t0", type=float, default=1.5, help="the cycle's start in the generator's run, s")
    ap.add_argument("--box", type=float, default=None,
                    help="keep every joint within this of the generator's, rad (a trust region; none by default)")
    ap.add_argument("--init", default=None, help="a previous result (.npz) to start from instead of the plan")
    ap.add_argument("--clearance", type=float, default=0.0,
                    help="swing floor, m: clearance (1 - (2u - 1)^4) over the swing's fraction u (0: the ground)")
    args = ap.parse_args(argv)

    spec = table3()
    p = GaitParams(stance_stride=args.stride)
    duration = args.t0 + 2.0
    _, v = parse_profile(f"constant:{args.speed}", duration, p.body_length).sample(p.sample_period, duration)
    traj = generate(v, p)
    period = args.stride / args.speed + p.swing_time  # eqs 18-19: T_st + T_sw
    n = args.knots
    h = period / n
    times = args.t0 + h * np.arange(n + 1)
    idx = np.round(times / p.sample_period).astype(int)
    stance = np.asarray(traj.stance, bool)[idx]  # (n + 1, 4)
    sign = np.concatenate([np.asarray(leg.sign, dtype=float) for leg in spec.legs])
    q_gen = np.asarray(traj.q)[idx] * sign

    plant, model = build_plant()
    ad = plant.ToAutoDiffXd()
    ctx, ctx_ad = plant.CreateDefaultContext(), ad.CreateDefaultContext()
    nq, nv = plant.num_positions(), plant.num_velocities()
    base = plant.GetJointByName("planar_base", model)
    bq, bv = base.position_start(), base.velocity_start()
    joints = [plant.GetJointByName(name, model) for name in spec.joint_names]
    jq = np.array([j.position_start() for j in joints])
    jv = np.array([j.velocity_start() for j in joints])
    effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
    feet = [(plant.GetBodyByName(leg.foot, model), np.array([0.0, 0.0, -leg.segments[2]])) for leg in spec.legs]
    feet_ad = [(ad.GetBodyByName(leg.foot, model), pt) for leg, (_, pt) in zip(spec.legs, feet)]
    r = spec.foot_radius
    mass = spec.mass

    # the stack's retargeted plan at the same instants: the initial guess and the comparison
    loaded = load_scenario("diagrams/trot_stack.yaml", {"profile": f"constant:{args.speed}", "duration": duration,
                                                        "params.stance_stride": args.stride, "meshcat.record": False})
    plan = plan_for_profile(loaded, spec, plant, model)
    q_rt = np.asarray(plan.q)[idx] * sign
    dev_rt = float(np.sqrt(np.mean((q_rt - q_gen) ** 2)))

    prog = MathematicalProgram()
    q = prog.NewContinuousVariables(n + 1, nq, "q")
    vv = prog.NewContinuousVariables(n + 1, nv, "v")
    stride = prog.NewContinuousVariables(1, "D")[0]
    lam = {}
    for k in range(1, n + 1):
        for i in range(4):
            if stance[k, i]:
                lam[k, i] = prog.NewContinuousVariables(2, f"f{k}_{i}")
                fx, fz = lam[k, i]
                prog.AddLinearConstraint(fz >= 0.0)
                prog.AddLinearConstraint(fx - args.friction * fz <= 0.0)
                prog.AddLinearConstraint(-fx - args.friction * fz <= 0.0)
                prog.AddQuadraticCost(1e-6 * (fx * fx + fz * fz))
    # backward Euler: q_k = q_{k-1} + h v_k (the planar base's coordinates are its velocities' integrals)
    for k in range(1, n + 1):
        prog.AddLinearEqualityConstraint(q[k] - q[k - 1] - h * vv[k], np.zeros(nq))
    # periodic: the cycle's end is its start moved forward by D
    for a in range(nq):
        if a == bq:
            prog.AddLinearEqualityConstraint(q[n, a] - q[0, a] - stride, 0.0)
        else:
            prog.AddLinearEqualityConstraint(q[n, a] - q[0, a], 0.0)
    for a in range(nv):
        prog.AddLinearEqualityConstraint(vv[n, a] - vv[0, a], 0.0)
    if args.speed_ratio is not None:
        prog.AddLinearEqualityConstraint(stride, args.speed_ratio * args.speed * period)

    def dynamics(z):
        # z = [q_k, v_k, v_{k-1}, forces of the feet down...]; returns the generalized residual (nv)
        is_ad = z.dtype == object
        pl, cx = (ad, ctx_ad) if is_ad else (plant, ctx)
        qk, vk, vp, f = z[:nq], z[nq:nq + nv], z[nq + nv:nq + 2 * nv], z[nq + 2 * nv:]
        pl.SetPositions(cx, qk)
        pl.SetVelocities(cx, vk)
        m = pl.CalcMassMatrix(cx)
        res = m.dot((vk - vp) / h) + pl.CalcBiasTerm(cx) - pl.CalcGravityGeneralizedForces(cx)
        down = dynamics.down
        for c, i in enumerate(down):
            body, pt = (feet_ad if is_ad else feet)[i]
            jac = pl.CalcJacobianTranslationalVelocity(cx, JacobianWrtVariable.kV, body.body_frame(), pt,
                                                       pl.world_frame(), pl.world_frame())
            res = res - jac[0] * f[2 * c] - jac[2] * f[2 * c + 1]
        return res

    lo = np.full(nv, -np.inf)
    hi = np.full(nv, np.inf)
    lo[[bv, bv + 1, bv + 2]] = 0.0
    hi[[bv, bv + 1, bv + 2]] = 0.0
    lo[jv], hi[jv] = -effort, effort
    for k in range(1, n + 1):
        down = [i for i in range(4) if stance[k, i]]
        fvars = [x for i in down for x in lam[k, i]]

        def fn(z, down=down):
            dynamics.down = down
            return dynamics(z)
        prog.AddConstraint(fn, lo, hi, np.concatenate([q[k], vv[k], vv[k - 1], np.array(fvars, dtype=object)]))

    def foot_xz(z, i):
        is_ad = z.dtype == object
        pl, cx = (ad, ctx_ad) if is_ad else (plant, ctx)
        pl.SetPositions(cx, z[:nq])
        body, pt = (feet_ad if is_ad else feet)[i]
        w = pl.CalcPointsPositions(cx, body.body_frame(), pt.reshape(3, 1), pl.world_frame())
        return np.array([w[0, 0], w[2, 0]])

    holds = []
    for i in range(4):
        runs = np.flatnonzero(np.diff(np.r_[0, stance[:, i].astype(int), 0]))
        for a, b in zip(runs[::2], runs[1::2]):
            xh = prog.NewContinuousVariables(1, f"hold{i}_{a}")[0]
            holds.append((i, a, b, xh))
            for k in range(a, b):
                prog.AddConstraint(lambda z, i=i: foot_xz(z[:-1], i) - np.array([z[-1], r]), np.zeros(2), np.zeros(2),
                                   np.concatenate([q[k], [xh]]))
        # each knot's fraction of its swing, the cycle tiled three times so that a swing across its end is whole
        tiled = np.concatenate([stance[:n, i]] * 3)
        runs3 = np.flatnonzero(np.diff(np.r_[1, tiled.astype(int), 1]))
        frac = np.zeros(n + 1)
        for a3, b3 in zip(runs3[::2], runs3[1::2]):
            for k3 in range(a3, b3):
                if n <= k3 < 2 * n + 1:
                    frac[k3 - n] = (k3 - a3 + 1) / (b3 - a3 + 1)
        frac[n] = frac[0]
        for k in range(n + 1):
            if not stance[k, i]:
                floor = r + args.clearance * (1.0 - (2.0 * frac[k] - 1.0) ** 4)
                prog.AddConstraint(lambda z, i=i: foot_xz(z, i)[1:], np.array([floor]), np.array([np.inf]), q[k])
    if args.box is not None:
        for k in range(n + 1):
            prog.AddBoundingBoxConstraint(q_gen[k] - args.box, q_gen[k] + args.box, q[k, jq])
    # cost: the joints' deviation from the generator's, and a little acceleration
    for k in range(n + 1):
        prog.AddQuadraticErrorCost(np.eye(12), q_gen[k], q[k, jq])
    for k in range(1, n + 1):
        d = vv[k] - vv[k - 1]
        prog.AddQuadraticCost(1e-6 / h * d.dot(d))

    # initial guess: the retargeted plan
    trunk = np.asarray(plan.trunk)[idx]
    q0 = np.zeros((n + 1, nq))
    q0[:, bq:bq + 3] = trunk
    q0[:, jq] = q_rt
    q0[:, bq] -= q0[0, bq]
    v0 = np.vstack([np.zeros((1, nv)), np.diff(q0, axis=0) / h])
    v0[0] = v0[-1]
    if args.init:
        start = np.load(args.init)
        q0, v0 = start["q"], start["v"]
        if len(q0) != n + 1:  # another knot count: the periodic cycle resampled (its x drift apart)
            from scipy.interpolate import CubicSpline

            m = len(q0) - 1
            drift = (q0[m, bq] - q0[0, bq]) / period
            base0 = q0.copy()
            base0[:, bq] -= drift * period * np.arange(m + 1) / m
            spl = CubicSpline(period * np.arange(m + 1) / m, base0, bc_type="periodic", axis=0)
            tk = h * np.arange(n + 1)
            q0 = spl(tk)
            q0[:, bq] += drift * tk
            v0 = spl(tk, 1)
            v0[:, bq] += drift
    prog.SetInitialGuess(q, q0)
    prog.SetInitialGuess(vv, v0)
    prog.SetInitialGuess(stride, q0[n, bq] - q0[0, bq])
    saved = np.load(args.init) if args.init else None
    for (k, i), f in lam.items():
        if saved is not None and "forces" in saved.files and len(saved["forces"]) == n + 1:
            prog.SetInitialGuess(f, saved["forces"][k, i])
        else:
            prog.SetInitialGuess(f, [0.0, mass * 9.81 / max(1, stance[k].sum())])
    for i, a, b, xh in holds:
        prog.SetInitialGuess(xh, float(np.mean([foot_xz(q0[k], i)[0] for k in range(a, b)])))

    solver = SnoptSolver()
    prog.SetSolverOption(solver.id(), "Major iterations limit", args.iterations)
    prog.SetSolverOption(solver.id(), "Iterations limit", 200000)
    prog.SetSolverOption(solver.id(), "Major feasibility tolerance", 1e-5)
    prog.SetSolverOption(solver.id(), "Superbasics limit", 5000)
    prog.SetSolverOption(solver.id(), "Total integer workspace", 20000000)
    prog.SetSolverOption(solver.id(), "Total real workspace", 20000000)
    t0 = time.perf_counter()
    result = solver.Solve(prog)
    wall = time.perf_counter() - t0
    qs = result.GetSolution(q)
    vs = result.GetSolution(vv)
    dev = float(np.sqrt(np.mean((qs[:, jq] - q_gen) ** 2)))
    worst_base, worst_tau = 0.0, 0.0
    tau = np.zeros((n + 1, 12))
    forces = np.zeros((n + 1, 4, 2))
    for k in range(1, n + 1):
        down = [i for i in range(4) if stance[k, i]]
        fs = [x for i in down for x in result.GetSolution(lam[k, i])]
        for c, i in enumerate(down):
            forces[k, i] = fs[2 * c:2 * c + 2]
        dynamics.down = down
        res = dynamics(np.concatenate([qs[k], vs[k], vs[k - 1], fs]))
        tau[k] = res[jv]
        worst_base = max(worst_base, float(np.abs(res[[bv, bv + 1, bv + 2]]).max()))
        worst_tau = max(worst_tau, float(np.max(np.abs(res[jv]) / effort)))
    dx = float(result.GetSolution(stride))
    print(f"trot {args.speed} m/s, stride L {args.stride} m, {n} knots of {1000 * h:.1f} ms, friction {args.friction}, "
          f"speed ratio {'free' if args.speed_ratio is None else args.speed_ratio}")
    print(f"SNOPT: {result.get_solution_result()} (info {result.get_solver_details().info}) in {wall:.1f} s")
    print(f"joints vs the generator's, RMS: {dev:.3f} rad (retargeted plan {dev_rt:.3f}); per joint "
          + " ".join(f"{x:.2f}" for x in np.sqrt(np.mean((qs[:, jq] - q_gen) ** 2, axis=0))))
    print(f"largest base-row residual {worst_base:.2e} N (N m); largest torque / limit {worst_tau:.2f}")
    print(f"stride speed {dx / period:.2f} m/s = {dx / period / args.speed:.2f} of the command (the retargeted plan's "
          f"{(q0[n, bq] - q0[0, bq]) / period / args.speed:.2f})")
    np.savez(f"out/trot_cycle_{args.speed}_{args.speed_ratio}_{n}_{args.clearance}.npz", q=qs, v=vs, q_gen=q_gen, q_rt=q_rt,
             stance=stance, h=h, period=period, t0=args.t0, tau=tau, forces=forces, info=result.get_solver_details().info, deviation=dev,
             residual=worst_base)
    return 0


if __name__ == "__main__":
    sys.exit(main())
