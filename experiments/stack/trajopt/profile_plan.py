"""Experiment: the retargeting as a whole-body trajectory optimisation over a scenario's whole profile.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/profile_plan.py SCENARIO.yaml [--duration T]
        [--knot 0.02] [--window 1.2] [--step 0.6] [--friction 0.6] [--speed-weight 1.0] [--clearance 0.0]
        [--force-weight 1e-5] [--torque-weight 0] [--force-rate-weight 0] [--accel-weight 1e-6]
        [--out out/profile_plan.npz] [KEY=VALUE ...]

The generator's run over the scenario's profile (its contact schedule sampled at knots ``--knot`` s apart) posed,
a window at a time, as trot_cycle.py's problem without periodicity: variables every knot's positions and
velocities (15 + 15) and the four feet's ground forces (x, z; zero in swing); constraints backward Euler, the
base's three rows of ``M vdot + C v = tau_g + J^T f`` (planar_casadi.py, exact derivatives), the joints' torques
within their effort limits, the joints within their position limits, stance feet on the ground and not slipping
(a foot down at two successive knots stays put), swing feet over a floor ``r + clearance (1 - (2u - 1)^4)``,
friction pyramids ``|fx| <= mu fz``; cost the joints' squared deviation from the generator's (model convention),
``speed_weight`` times the trunk's forward velocity's squared error from the command, force and acceleration
terms, and optionally the joints' torques and the forces' knot-to-knot change (smooth stance forces: what makes a
plan trackable, experiments/stack/README.md). Each window of ``--window`` s starts from the state the previous one reached at its
``--step`` (the first from a free state), is started from the previous solution and, beyond it, from the stack's
kinematic plan moved to continue it, and is solved by IPOPT (CasADi).

Prints per window: IPOPT's status, iterations, wall time, the joints' RMS deviation from the generator's and the
trunk's speed over the command; then per gait band the same. Saves ``t, q, v, forces, tau, stance, q_gen,
v_cmd`` to ``--out`` for track_plan.py. Needs ``casadi`` in the venv (a lab dependency).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
from pydrake.multibody.plant import MultibodyPlant

sys.path.insert(0, str(Path(__file__).parent))

from planar_casadi import build  # noqa: E402

from drake_gait.control.stack import plan_for_profile  # noqa: E402
from drake_gait.core import generate  # noqa: E402
from drake_gait.core.params import GAITS  # noqa: E402
from drake_gait.model import add_quadruped  # noqa: E402
from drake_gait.robots import table3  # noqa: E402
from drake_gait.scenario import load_scenario  # noqa: E402


def swing_fraction(stance: np.ndarray) -> np.ndarray:
    """Each knot's fraction u of its swing (0 in stance), per foot; a swing cut by the run's ends counts from
    the end it has."""
    n, legs = stance.shape
    frac = np.zeros((n, legs))
    for i in range(legs):
        runs = np.flatnonzero(np.diff(np.r_[1, stance[:, i].astype(int), 1]))
        for a, b in zip(runs[::2], runs[1::2]):
            frac[a:b, i] = (np.arange(a, b) - a + 1) / (b - a + 1)
    return frac


class WindowProblem:
    """One window of ``n`` knot intervals; solve() with a start state (or None: free) and an initial guess."""

    def __init__(self, pm, spec, h, n, friction, speed_weight, ipopt_iter, force_weight=1e-5, expand=True, accel_weight=1e-6,
                 torque_weight=0.0, force_rate_weight=0.0, f_max=2000.0,
                 landing_speed=None):
        self.n, self.h = n, h
        nq = pm.nq
        opti = ca.Opti()
        self.opti = opti
        self.q = opti.variable(nq, n + 1)
        self.v = opti.variable(nq, n + 1)
        self.f = opti.variable(8, n + 1)
        self.q_gen = opti.parameter(12, n + 1)
        self.v_cmd = opti.parameter(1, n + 1)
        self.a_gen = opti.parameter(12, n)  # the generator's joint accelerations over the knot intervals
        self.down = opti.parameter(4, n + 1)  # 1 where a foot is down
        self.floor = opti.parameter(4, n + 1)  # swing floor, m (foot centre height)
        self.fixed = opti.parameter(1)  # 1: the start state is given
        self.q_start = opti.parameter(nq)
        self.v_start = opti.parameter(nq)
        self.v_base0 = opti.parameter(3)  # the first window's base velocity (the simulation's start)
        jq = pm.joint_starts
        bq = pm.base_start
        effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
        lower = np.concatenate([np.asarray(leg.lower, dtype=float) for leg in spec.legs])
        upper = np.concatenate([np.asarray(leg.upper, dtype=float) for leg in spec.legs])
        r = spec.foot_radius
        q, v, f = self.q, self.v, self.f
        # the dynamics' residual at knots 1..n, mapped: (q_k, v_k, v_{k-1}, f_k) -> M (v_k - v_{k-1}) / h + C v_k
        # - tau_g - J^T f  (its base rows vanish, its joint rows are the joints' torques)
        qs, vs, vps, fs = ca.SX.sym("q", nq), ca.SX.sym("v", nq), ca.SX.sym("vp", nq), ca.SX.sym("f", 8)
        res = pm.inverse_dynamics(qs, vs, (vs - vps) / h, fs)
        self.residual = ca.Function("residual", [qs, vs, vps, fs], [res])
        resm = self.residual.map(n)(q[:, 1:], v[:, 1:], v[:, :-1], f[:, 1:])
        feetm = pm.feet.map(n + 1)
        feet = feetm(q)  # 2 x 4(n + 1): column 4k + i is foot i at knot k
        fx = ca.horzcat(*[feet[0, i::4].T for i in range(4)]).T  # 4 x (n + 1)
        fz = ca.horzcat(*[feet[1, i::4].T for i in range(4)]).T
        opti.subject_to(ca.vec(q[:, 1:] - q[:, :-1] - h * v[:, 1:]) == 0)
        opti.subject_to(ca.vec(resm[[bq, bq + 1, bq + 2], :]) == 0)
        opti.subject_to(opti.bounded(np.tile(-effort, n), ca.vec(resm[jq, :]), np.tile(effort, n)))
        opti.subject_to(opti.bounded(np.tile(lower, n + 1), ca.vec(q[jq, :]), np.tile(upper, n + 1)))
        d, dn = self.down, self.down
        # stance: on the ground; swing: over the floor (both as one row: z - r - floor >= 0, and <= 0 when down)
        opti.subject_to(ca.vec(fz - r - self.floor) >= 0)
        opti.subject_to(ca.vec(d * (fz - r)) <= 0)
        # no slip: a foot down at k and k - 1 keeps its x
        opti.subject_to(ca.vec(d[:, 1:] * dn[:, :-1] * (fx[:, 1:] - fx[:, :-1])) == 0)
        if landing_speed is not None:
            # a soft landing: a foot that comes down at knot k moved at most landing_speed * h over its last step
            # (the simulation's compliant ground bounces a foot that arrives fast)
            land = d[:, 1:] * (1 - dn[:, :-1])
            for rows in (fx, fz):
                step = ca.vec(land * (rows[:, 1:] - rows[:, :-1]))
                opti.subject_to(opti.bounded(-landing_speed * h, step, landing_speed * h))
        fxx, fzz = f[0::2, :], f[1::2, :]
        opti.subject_to(ca.vec(fzz) >= 0)
        opti.subject_to(ca.vec(fzz - f_max * d) <= 0)
        opti.subject_to(ca.vec(fxx - friction * fzz) <= 0)
        opti.subject_to(ca.vec(-fxx - friction * fzz) <= 0)
        opti.subject_to(self.fixed * (q[:, 0] - self.q_start) == 0)
        opti.subject_to(self.fixed * (v[:, 0] - self.v_start) == 0)
        opti.subject_to((1 - self.fixed) * (v[bq:bq + 3, 0] - self.v_base0) == 0)
        # the first window's first step without an impulse: the simulation starts with the joints' rates of the plan's
        # first interval (track_plan.py), so its momentum is the plan's
        opti.subject_to((1 - self.fixed) * (v[:, 1] - v[:, 0]) == 0)
        dv = v[:, 1:] - v[:, :-1]
        acc_j = (v[jq, 1:] - v[jq, :-1]) / h
        cost = (ca.sumsqr(q[jq, :] - self.q_gen)
                + speed_weight * ca.sumsqr(v[bq, :] - self.v_cmd)
                + force_weight * ca.sumsqr(f)
                + 1e-6 / h * ca.sumsqr(dv)
                + accel_weight * h * ca.sumsqr(acc_j - self.a_gen)
                + torque_weight * ca.sumsqr(resm[jq, :])
                + force_rate_weight * ca.sumsqr(f[:, 1:] - f[:, :-1]))
        opti.minimize(cost)
        opti.solver("ipopt", {"print_time": False, "expand": expand},
                    {"print_level": 0, "max_iter": ipopt_iter, "tol": 1e-6, "acceptable_tol": 1e-4,
                     "mu_strategy": "adaptive"})
        self.jq, self.bq = jq, bq

    def solve(self, q_gen, v_cmd, down, floor, start, guess, v_base0=(0.0, 0.0, 0.0), a_gen=None):
        o = self.opti
        o.set_value(self.q_gen, q_gen.T)
        o.set_value(self.a_gen, np.zeros((12, self.n)) if a_gen is None else a_gen.T)
        o.set_value(self.v_cmd, v_cmd[None, :])
        o.set_value(self.down, down.T.astype(float))
        o.set_value(self.floor, floor.T)
        if start is None:
            o.set_value(self.fixed, 0.0)
            o.set_value(self.q_start, np.zeros(self.q.shape[0]))
            o.set_value(self.v_start, np.zeros(self.q.shape[0]))
            o.set_value(self.v_base0, np.asarray(v_base0, dtype=float))
        else:
            o.set_value(self.fixed, 1.0)
            o.set_value(self.q_start, start[0])
            o.set_value(self.v_start, start[1])
            o.set_value(self.v_base0, np.zeros(3))
        o.set_initial(self.q, guess[0].T)
        o.set_initial(self.v, guess[1].T)
        o.set_initial(self.f, guess[2].T)
        try:
            sol = o.solve()
            stats, ok = sol.stats(), True
            val = sol.value
        except RuntimeError:
            stats, ok = o.stats(), False
            val = o.debug.value
        q = np.asarray(val(self.q)).T
        v = np.asarray(val(self.v)).T
        f = np.asarray(val(self.f)).T
        return q, v, f, ok, stats


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--knot", type=float, default=0.02)
    ap.add_argument("--window", type=float, default=1.2)
    ap.add_argument("--step", type=float, default=0.6)
    ap.add_argument("--friction", type=float, default=0.6)
    ap.add_argument("--speed-weight", type=float, default=1.0)
    ap.add_argument("--clearance", type=float, default=0.0)
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--force-weight", type=float, default=1e-5, help="cost per N^2 of every knot's forces")
    ap.add_argument("--landing-speed", type=float, default=None,
                    help="largest speed of a foot over the step it comes down in, m/s (none by default)")
    ap.add_argument("--f-max", type=float, default=2000.0, help="largest vertical force per foot, N")
    ap.add_argument("--torque-weight", type=float, default=0.0, help="cost per (N m)^2 of every knot's joint torques")
    ap.add_argument("--force-rate-weight", type=float, default=0.0,
                    help="cost per N^2 of every force's change from one knot to the next (smoother stance forces)")
    ap.add_argument("--accel-weight", type=float, default=1e-6,
                    help="cost per (rad/s^2)^2 s of the joints' acceleration's difference from the generator's "
                         "(a plan as smooth as the generator's references, to track)")
    ap.add_argument("--out", default="out/profile_plan.npz")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args(argv)

    overrides = dict(kv.split("=", 1) for kv in args.overrides)
    overrides["meshcat.record"] = False
    if args.duration is not None:
        overrides["duration"] = args.duration
    loaded = load_scenario(args.scenario, overrides)
    spec = table3()
    plant = MultibodyPlant(0.0)
    model = add_quadruped(plant, "planar")
    plant.Finalize()
    pm = build(plant, model, spec)
    p = loaded.gait_params
    duration = loaded.duration
    _, vel = loaded.profile.sample(p.sample_period, duration + 1.0)
    traj = generate(vel, p)
    plan = plan_for_profile(loaded, spec, plant, model)
    sign = np.concatenate([np.asarray(leg.sign, dtype=float) for leg in spec.legs])

    h = args.knot
    n_all = int(round(duration / h))
    tk = h * np.arange(n_all + 1)
    idx = np.clip(np.round(tk / p.sample_period).astype(int), 0, len(traj.t) - 1)
    stance = np.asarray(traj.stance, bool)[idx]
    q_gen = np.asarray(traj.q)[idx] * sign
    v_cmd = np.asarray(vel)[idx]
    qd_gen = np.asarray(traj.qdot)[idx] * sign
    a_gen_all = np.diff(qd_gen, axis=0) / h  # over interval k - 1 -> k, row k - 1
    floor = args.clearance * (1.0 - (2.0 * swing_fraction(stance) - 1.0) ** 4) * (~stance)
    floor[:-1][~stance[:-1] & stance[1:]] = 0.0  # a swing's last knot: the landing bound's, not the floor's
    pidx = np.clip(np.round(tk / plan.dt).astype(int), 0, len(plan.q) - 1)
    nq = pm.nq
    kin_q = np.zeros((n_all + 1, nq))
    kin_q[:, pm.base_start:pm.base_start + 3] = np.asarray(plan.trunk)[pidx]
    kin_q[:, pm.joint_starts] = np.asarray(plan.q)[pidx] * sign
    kin_v = np.gradient(kin_q, h, axis=0)

    n_win = int(round(args.window / h))
    n_step = int(round(args.step / h))
    prob = WindowProblem(pm, spec, h, n_win, args.friction, args.speed_weight, args.iterations, args.force_weight,
                         accel_weight=args.accel_weight, torque_weight=args.torque_weight,
                         force_rate_weight=args.force_rate_weight, f_max=args.f_max,
                         landing_speed=args.landing_speed)
    # the simulation starts with the trunk level in its rates, moving forward at the first command when the plant
    # says so (closed_loop.initialize)
    vx0 = float(v_cmd[0]) if loaded.scenario.plant.initial_speed_from_command else 0.0
    Q = np.full((n_all + 1, nq), np.nan)
    V = np.full((n_all + 1, nq), np.nan)
    F = np.zeros((n_all + 1, 8))
    mg = spec.mass * 9.81
    a = 0
    start = None
    failed: list[str] = []
    t_total = time.perf_counter()
    while a < n_all:
        b = a + n_win
        sl = np.clip(np.arange(a, b + 1), 0, n_all)  # past the run's end: its last knot repeated
        gq = kin_q[sl].copy()
        gv = kin_v[sl].copy()
        known = ~np.isnan(Q[sl, 0])
        if known.any():  # the previous solution where it reaches, the kinematic plan moved on from it beyond
            last = np.flatnonzero(known)[-1]
            gq[:, pm.base_start] += Q[sl][last, pm.base_start] - gq[last, pm.base_start]
            gq[known], gv[known] = Q[sl][known], V[sl][known]
        gf = np.zeros((n_win + 1, 8))
        st = stance[sl]
        gf[:, 1::2] = st * (mg / np.maximum(1, st.sum(axis=1, keepdims=True)))
        gf[known] = F[sl][known]
        t0 = time.perf_counter()
        q, v, f, ok, stats = prob.solve(q_gen[sl], v_cmd[sl], st, floor[sl], start, (gq, gv, gf), (vx0, 0.0, 0.0),
                                        a_gen_all[np.clip(sl[:-1], 0, n_all - 1)])
        wall = time.perf_counter() - t0
        keep = n_step if b < n_all else n_all - a
        # knot 0's forces are free (it has no dynamics row): the previous window's stand at the shared knot
        Q[a:a + keep + 1], V[a:a + keep + 1], F[a + 1:a + keep + 1] = q[:keep + 1], v[:keep + 1], f[1:keep + 1]
        dev = float(np.sqrt(np.mean((q[:keep + 1, pm.joint_starts] - q_gen[sl][:keep + 1]) ** 2)))
        vc = float(np.mean(v_cmd[sl][:keep + 1]))
        sp = float(np.mean(v[:keep + 1, pm.base_start]))
        print(f"{tk[a]:5.2f}-{tk[min(b, n_all)]:5.2f} s  {stats['return_status']:<22} it {stats['iter_count']:4d}  "
              f"{wall:5.1f} s  joints {dev:.3f} rad  speed {sp:.2f} / {vc:.2f} m/s", flush=True)
        if stats["return_status"] not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            failed.append(f"{tk[a]:.2f} s ({stats['return_status']})")
        start = (q[keep], v[keep])
        a += keep
    print(f"total {time.perf_counter() - t_total:.0f} s; windows not solved: {failed or 'none'}")
    base_res = 0.0
    tau = np.zeros((n_all + 1, 12))
    effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
    for k in range(1, n_all + 1):
        res = np.asarray(prob.residual(Q[k], V[k], V[k - 1], F[k])).ravel()
        tau[k] = res[pm.joint_starts]
        base_res = max(base_res, float(np.abs(res[pm.base_start:pm.base_start + 3]).max()))
    dev = np.sqrt(np.mean((Q[:, pm.joint_starts] - q_gen) ** 2))
    acc = np.diff(V, axis=0) / h
    print(f"largest base-row residual {base_res:.1e} N (N m)")
    print(f"largest |torque| / effort {np.max(np.abs(tau[1:]) / effort):.2f}; joints' acceleration RMS "
          f"{np.sqrt(np.mean(acc[:, pm.joint_starts] ** 2)):.0f} rad/s^2, largest {np.abs(acc[:, pm.joint_starts]).max():.0f}")
    print(f"over the run: joints {dev:.3f} rad from the generator's (kinematic plan "
          f"{np.sqrt(np.mean((kin_q[:, pm.joint_starts] - q_gen) ** 2)):.3f}); distance {Q[-1, 0] - Q[0, 0]:.2f} m "
          f"for a command of {float(np.sum(v_cmd[1:] + v_cmd[:-1]) * h / 2):.2f} m")
    gait = np.asarray(traj.likelihoods)[idx].argmax(axis=1)
    for g in dict.fromkeys(gait.tolist()):
        m = gait == g
        print(f"  {GAITS[g]:>17}: joints {np.sqrt(np.mean((Q[m][:, pm.joint_starts] - q_gen[m]) ** 2)):.3f} rad, "
              f"speed {np.mean(V[m, 0]) / max(1e-9, np.mean(v_cmd[m])):.2f} of the command")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    np.savez(args.out, t=tk, q=Q, v=V, forces=F, tau=tau, stance=stance, q_gen=q_gen, v_cmd=v_cmd, h=h,
             scenario=args.scenario)
    return 0


if __name__ == "__main__":
    sys.exit(main())
