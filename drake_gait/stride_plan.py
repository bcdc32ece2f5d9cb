"""Stride-planned stance forces for the torque mode (beyond the paper).

The torque mode's per-step load split (:func:`drake_gait.whole_body.distribute`) asks the stance
feet for the height and pitch corrections *now*. With one foot down, or only a front or a hind
pair, the vertical forces cannot make the pitch moment the PD asks for (experiments/locomotion/findings.md,
findings 18-20): the trunk pitches while the gait passes through those phases, and nothing acts
before them. This module plans the feet's vertical and fore-aft forces over a horizon that spans
those phases, with the contact schedule the generator will follow (each leg's phase advances at
its stance or swing rate, eqs 18-25), so the trunk is set up *before* a one-foot phase for what
gravity will do during it — the convex model-predictive scheme of legged robots, reduced to the
sagittal plane:

* state ``s = (z, theta, vz, omega)`` (trunk height, pitch nose-up positive, and their rates);
* per knot ``k`` of length ``dt``, and per leg ``i`` in stance at the knot's start, a vertical
  force ``fz`` and a fore-aft force ``fx`` (world x) at the foot, whose lever arm ``x_ik`` (ahead
  of the COM) follows the stance sweep and whose height below the COM is ``h``:

  ``m vz' = sum fz - m g + d_z``, ``I omega' = sum (x fz + h fx) + d_theta``

  (``d``: a disturbance held constant over the horizon: the swing legs' reaction moment on the
  trunk and, optionally, an estimate from the last plan's prediction error of what else the model
  omits, the stance impedances' forces above all);
* cost ``sum_k w_z (z - z_ref)^2 + w_theta (theta - theta_ref)^2 + w_vz vz^2 + w_omega omega^2`` at
  the knots' ends, plus ``r_z (fz - share)^2 + r_x fx^2`` (``share``: the weight shared by the feet's load
  weights, the per-step split's even share);
* optionally ``w_reach (z + x_front theta - z_ref - x_front theta_ref)^2`` at the knots where a front foot is to be down
  (``x_front``: the front joints' lever ahead of the COM): a nose-up trunk lifts the front joints
  and the front feet out of reach;
* each stance ``fz`` in ``[floor, f_max]``, ``|fx| <= mu fz`` (the friction budget), swing legs 0.

The dynamics are linear in the forces (lever arms from the schedule, not from the plan), so the
problem is a small dense QP, solved with OSQP (pydrake.solvers) every ``period`` seconds; the first
knot's forces are applied until the next solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions

GRAVITY = 9.81


@dataclass
class PlanWeights:
    """The plan's horizon and weights (the ``plan_*`` fields of WholeBodyGains)."""

    horizon: float = 0.3
    dt: float = 0.02
    w_height: float = 2.0e3
    w_pitch: float = 2.0e3
    w_vz: float = 50.0
    w_rate: float = 20.0
    r_fz: float = 1.0e-4
    r_fx: float = 5.0e-4
    friction: float = 0.5
    w_reach: float = 0.0


def leg_schedule(phases, rate_stance: float, rate_swing: float, times) -> tuple[np.ndarray, np.ndarray]:
    """Each leg's stance flag and stance progress ``sigma`` in [0, 1) at ``times`` (s from now),
    from its phase now (rad; stance in [0, pi), swing in [pi, 2 pi), eq 22) advancing at
    ``pi * rate_stance`` in stance and ``pi * rate_swing`` in swing (1/s: the inverse stance and
    swing times, eqs 18-21). Returns (stance (K, 4) bool, sigma (K, 4))."""
    times = np.asarray(times, dtype=float)
    st = np.zeros((len(times), len(phases)), bool)
    sigma = np.zeros((len(times), len(phases)))
    rate_stance = max(rate_stance, 1e-6)
    for i, p0 in enumerate(phases):
        p0 = float(p0) % (2.0 * math.pi)
        for k, t in enumerate(times):
            p, left = p0, float(t)
            # at most a few stance/swing changes inside a horizon: walk them
            for _ in range(64):
                if p < math.pi:
                    to_end = (math.pi - p) / (math.pi * rate_stance)
                    if left < to_end:
                        p += math.pi * rate_stance * left
                        break
                    left -= to_end
                    p = math.pi
                else:
                    to_end = (2.0 * math.pi - p) / (math.pi * rate_swing)
                    if left < to_end:
                        p += math.pi * rate_swing * left
                        break
                    left -= to_end
                    p = 0.0
            st[k, i] = p < math.pi
            sigma[k, i] = p / math.pi if p < math.pi else 0.0
    return st, sigma


def friction_qp(solver, options, hess, grad, lo, hi, iz, ix, friction: float):
    """Solve ``min 1/2 u' H u + g' u`` over box bounds ``lo <= u <= hi`` and the friction pyramid
    ``|u[ix]| <= friction * u[iz]`` (each fore-aft force within its vertical force's budget) with ``solver``
    (OSQP); returns ``(solved, u or None)``."""
    n = len(grad)
    pair = np.arange(len(iz))
    rows = np.zeros((2 * len(iz), n))
    rows[2 * pair, ix], rows[2 * pair + 1, ix] = 1.0, -1.0
    rows[2 * pair, iz] = rows[2 * pair + 1, iz] = -friction
    prog = MathematicalProgram()
    u = prog.NewContinuousVariables(n, "u")
    prog.AddQuadraticCost(hess, grad, u, is_convex=True)
    prog.AddBoundingBoxConstraint(lo, hi, u)
    prog.AddLinearConstraint(rows, np.full(len(rows), -np.inf), np.zeros(len(rows)), u)
    result = solver.Solve(prog, None, options)
    ok = bool(result.is_success())
    return ok, (result.GetSolution(u) if ok else None)


class StridePlanner:
    """The sagittal force plan (see the module docstring) for a trunk of ``mass`` (kg) and pitch
    ``inertia`` about its COM (kg m^2)."""

    def __init__(self, mass: float, inertia: float):
        if not (mass > 0.0 and inertia > 0.0):
            raise ValueError(f"StridePlanner needs mass > 0 and inertia > 0 (got {mass!r}, {inertia!r})")
        self.mass, self.inertia = float(mass), float(inertia)
        self._solver = OsqpSolver()
        self._options = SolverOptions()
        self._options.SetOption(OsqpSolver.id(), "verbose", 0)
        self._options.SetOption(OsqpSolver.id(), "polishing", 0)

    def predict(self, s0, fz, fx, levers, height, dt, disturbance=(0.0, 0.0)) -> np.ndarray:
        """The state (K, 4) at the end of each knot under forces ``fz``, ``fx`` (K, 4) (the model the
        plan uses, exact for forces held over each knot)."""
        z, th, vz, om = (float(v) for v in s0)
        out = np.empty((len(fz), 4))
        for k in range(len(fz)):
            az = fz[k].sum() / self.mass - GRAVITY + disturbance[0] / self.mass
            at = (levers[k] @ fz[k] + height * fx[k].sum() + disturbance[1]) / self.inertia
            z += vz * dt + 0.5 * az * dt * dt
            th += om * dt + 0.5 * at * dt * dt
            vz += az * dt
            om += at * dt
            out[k] = (z, th, vz, om)
        return out

    def solve(self, s0, z_ref: float, stance, levers, height: float, share, floor, f_max: float,
              weights: PlanWeights, disturbance=(0.0, 0.0), reach=None,
              theta_ref: float = 0.0) -> tuple[np.ndarray, np.ndarray, bool]:
        """Forces (fz, fx), each (K, 4), for the K knots of ``stance`` / ``levers`` / ``share``
        (K, 4), from the state ``s0 = (z, theta, vz, omega)``; ``floor`` (4) is each stance
        foot's least vertical force; ``reach = (knots (K,) bool, x_front)`` the knots and lever of the
        ``w_reach`` term; ``theta_ref`` the pitch target (rad, nose up positive). Returns (fz, fx,
        solved): if OSQP fails, the shares with no fore-aft force (a plan that at least carries the
        weight)."""
        stance = np.asarray(stance, bool)
        levers = np.asarray(levers, dtype=float)
        share = np.asarray(share, dtype=float)
        n_k = len(stance)
        dt = weights.dt
        legs = [np.flatnonzero(stance[k]) for k in range(n_k)]
        offset = np.cumsum([0] + [2 * len(lk) for lk in legs])
        n = int(offset[-1])
        fz_out, fx_out = np.zeros((n_k, 4)), np.zeros((n_k, 4))
        if n == 0:
            return fz_out, fx_out, True
        # accelerations a = B u + c (rows: z per knot, then theta per knot)
        b = np.zeros((2 * n_k, n))
        c = np.empty(2 * n_k)
        for k, lk in enumerate(legs):
            o, m = offset[k], len(lk)
            b[k, o:o + m] = 1.0 / self.mass
            b[n_k + k, o:o + m] = levers[k, lk] / self.inertia
            b[n_k + k, o + m:o + 2 * m] = height / self.inertia
            c[k] = -GRAVITY + disturbance[0] / self.mass
            c[n_k + k] = disturbance[1] / self.inertia
        idx = np.arange(n_k)
        lv = dt * (idx[:, None] >= idx[None, :])               # v_k - v_0 = dt sum_{j <= k} a_j
        lp = dt * dt * np.where(idx[:, None] >= idx[None, :], idx[:, None] - idx[None, :] + 0.5, 0.0)
        steps = dt * (idx + 1.0)
        hess = np.zeros((n, n))
        grad = np.zeros(n)
        z0, th0, vz0, om0 = (float(v) for v in s0)
        for rows, p0, v0, ref, wp, wv in ((slice(0, n_k), z0, vz0, z_ref, weights.w_height, weights.w_vz),
                                          (slice(n_k, 2 * n_k), th0, om0, theta_ref, weights.w_pitch, weights.w_rate)):
            for lmat, free, w in ((lp, p0 + steps * v0 - ref, wp), (lv, np.full(n_k, v0), wv)):
                g_mat = lmat @ b[rows]
                off = free + lmat @ c[rows]
                hess += 2.0 * w * g_mat.T @ g_mat
                grad += 2.0 * w * g_mat.T @ off
        if reach is not None and weights.w_reach > 0.0:
            # the front joints' height z + x theta at the knots where a front foot is to be down
            knots, lever = reach
            rows_k = np.flatnonzero(knots)
            if rows_k.size:
                g_mat = (lp @ (b[:n_k] + lever * b[n_k:]))[rows_k]
                off = (z0 + steps * vz0 - z_ref + lever * (th0 + steps * om0 - theta_ref)
                       + lp @ (c[:n_k] + lever * c[n_k:]))[rows_k]
                hess += 2.0 * weights.w_reach * g_mat.T @ g_mat
                grad += 2.0 * weights.w_reach * g_mat.T @ off
        lo, hi = np.empty(n), np.empty(n)
        for k, lk in enumerate(legs):
            o, m = offset[k], len(lk)
            hess[np.arange(o, o + m), np.arange(o, o + m)] += 2.0 * weights.r_fz
            grad[o:o + m] -= 2.0 * weights.r_fz * share[k, lk]
            hess[np.arange(o + m, o + 2 * m), np.arange(o + m, o + 2 * m)] += 2.0 * weights.r_fx
            lo[o:o + m] = np.minimum(np.asarray(floor, dtype=float)[lk], f_max)
            hi[o:o + m] = f_max
            lo[o + m:o + 2 * m] = -f_max
            hi[o + m:o + 2 * m] = f_max
        # friction budget: fx - mu fz <= 0 and -fx - mu fz <= 0 for every stance force pair
        iz = np.concatenate([np.arange(offset[k], offset[k] + len(lk)) for k, lk in enumerate(legs)])
        ix = iz + np.repeat([len(lk) for lk in legs], [len(lk) for lk in legs])
        ok, sol = friction_qp(self._solver, self._options, hess, grad, lo, hi, iz, ix, weights.friction)
        for k, lk in enumerate(legs):
            o, m = offset[k], len(lk)
            if ok:
                fz_out[k, lk] = sol[o:o + m]
                fx_out[k, lk] = sol[o + m:o + 2 * m]
            else:
                fz_out[k, lk] = share[k, lk]
        return fz_out, fx_out, ok


__all__ = ["PlanWeights", "StridePlanner", "friction_qp", "leg_schedule"]
