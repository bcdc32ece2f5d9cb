"""Stance forces for the sagittal stack: a convex model-predictive plan along a reference body trajectory.

The convex MPC of legged robots (Di Carlo et al. 2018, "Dynamic Locomotion in the MIT Cheetah 3 Through
Convex Model-Predictive Control"; mit-biomimetics/Cheetah-Software ``Controllers/convexMPC``), reduced to
the sagittal plane of the planar base and planned along a *time-varying* reference (the retargeted body
trajectory, :mod:`drake_gait.control.stack`), not a constant command:

* state ``s = (x, z, theta, vx, vz, omega)``: the robot's centre of mass (world x forward, z up, m), the
  trunk's pitch (rad, nose up positive) and their rates;
* per knot ``k`` (length ``dt``) and per leg ``i`` down at the knot, a ground force ``(fx, fz)`` (N, world,
  on the foot) held over the knot, with the foot at ``(X_ik, H_ik)``: ``X`` ahead of the COM and ``H`` below
  it (the footholds of the plan, not of the solution, so the dynamics stay linear in the forces)::

      m vx' = sum fx,   m vz' = sum fz - m g,   I omega' = sum (X fz + H fx)

  (a single rigid body of the robot's whole mass ``m`` and pitch inertia ``I`` about its COM);
* cost, at the end of every knot: ``sum w_p (p - p_ref)^2 + w_v (v - v_ref)^2`` per axis (x, z, theta),
  plus ``r_z (fz - m g / n_down)^2 + r_x fx^2`` (an even share of the weight as the force regulariser);
* constraints: ``fz`` in ``[f_min, f_max]``, ``|fx| <= mu fz`` (the friction pyramid), legs not down: no force.

Condensed into one dense QP over the forces (positions and velocities eliminated, the held-force
integration exact) and solved with OSQP through ``pydrake.solvers``.

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads :class:`MpcWeights`' field types.)
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import OsqpSolver, SolverOptions

from ..stride_plan import friction_qp

GRAVITY = 9.81


@dataclass
class MpcWeights:
    """Horizon, weights and bounds of :class:`SagittalMpc` (values beyond the paper)."""

    #: knots and their length, s: 12 x 25 ms spans a stride's longest phase with one foot down at a walk
    knots: int = 12
    dt: float = 0.025
    #: position and velocity weights per axis: x, z, theta (1/m^2 or 1/rad^2, and per (m/s)^2, (rad/s)^2)
    w_position: list[float] = field(default_factory=lambda: [50.0, 2000.0, 2000.0])
    w_velocity: list[float] = field(default_factory=lambda: [100.0, 50.0, 20.0])
    #: force regularisers, 1/N^2
    r_fz: float = 1.0e-4
    r_fx: float = 5.0e-4
    #: friction coefficient of the pyramid (below the plant's 1.0 and the campaigns' 0.6)
    friction: float = 0.5
    #: vertical force bounds per foot down, N
    f_min: float = 10.0
    f_max: float = 400.0

    def validate(self, where: str = "MpcWeights") -> None:
        if not (isinstance(self.knots, int) and self.knots >= 1):
            raise ValueError(f"{where}.knots = {self.knots!r} must be an integer >= 1")
        for name in ("dt", "r_fz", "r_fx", "friction", "f_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{where}.{name} = {v!r} must be a finite number > 0")
        if not (math.isfinite(self.f_min) and 0.0 <= self.f_min <= self.f_max):
            raise ValueError(f"{where}.f_min = {self.f_min!r} must be in [0, f_max = {self.f_max}] N")
        for name in ("w_position", "w_velocity"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v < 0.0):
                raise ValueError(f"{where}.{name} = {getattr(self, name)!r} must be 3 finite weights >= 0: x, z, theta")


@dataclass
class MpcPlan:
    """A solved plan: forces ``fx``, ``fz`` (knots, 4) in N, world, on each foot; ``success`` False when OSQP
    failed (the forces are then the even weight share, no fore-aft force)."""

    fx: np.ndarray
    fz: np.ndarray
    success: bool

    @property
    def first(self) -> np.ndarray:
        """The first knot's forces, (4, 2): (fx, fz) per leg."""
        return np.stack([self.fx[0], self.fz[0]], axis=-1)


class SagittalMpc:
    """The plan of the module docstring for a robot of ``mass`` (kg) and pitch ``inertia`` about its COM (kg m^2)."""

    def __init__(self, mass: float, inertia: float, weights: "MpcWeights | None" = None):
        if not (math.isfinite(mass) and mass > 0.0 and math.isfinite(inertia) and inertia > 0.0):
            raise ValueError(f"SagittalMpc needs mass > 0 kg and inertia > 0 kg m^2 (got {mass!r}, {inertia!r})")
        self.mass, self.inertia = float(mass), float(inertia)
        self.weights = weights or MpcWeights()
        self.weights.validate()
        self._solver = OsqpSolver()
        self._options = SolverOptions()
        self._options.SetOption(OsqpSolver.id(), "verbose", 0)
        self._options.SetOption(OsqpSolver.id(), "polishing", 0)

    def acceleration(self, forces, lever, height, disturbance=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(ax, az, alpha) of the model under ``forces`` (4, 2: fx, fz per leg) at ``lever``, ``height`` (4)."""
        forces = np.asarray(forces, dtype=float)
        return np.array([forces[:, 0].sum() / self.mass, forces[:, 1].sum() / self.mass - GRAVITY,
                         (np.asarray(lever) @ forces[:, 1] + np.asarray(height) @ forces[:, 0]) / self.inertia]) + disturbance

    def accelerations(self, down, levers, heights):
        """``(B, c, legs, n)``: the knots' accelerations ``a = B u + c`` (rows: x per knot, z per knot, theta per
        knot) for the force vector ``u`` (per knot: the down legs' fx, then their fz)."""
        n_k = len(down)
        legs = [np.flatnonzero(down[k]) for k in range(n_k)]
        offset = np.cumsum([0] + [2 * len(lk) for lk in legs])
        n = int(offset[-1])
        b = np.zeros((3 * n_k, n))
        c = np.zeros(3 * n_k)
        for k, lk in enumerate(legs):
            o, m = offset[k], len(lk)
            b[k, o:o + m] = 1.0 / self.mass  # fx
            b[n_k + k, o + m:o + 2 * m] = 1.0 / self.mass  # fz
            b[2 * n_k + k, o + m:o + 2 * m] = levers[k, lk] / self.inertia  # X fz
            b[2 * n_k + k, o:o + m] = heights[k, lk] / self.inertia  # H fx
            c[n_k + k] = -GRAVITY
        return b, c, legs, offset

    def solve(self, s0, p_ref, v_ref, down, levers, heights, disturbance=(0.0, 0.0, 0.0)) -> MpcPlan:
        """Forces over the knots from the state ``s0`` (6: x, z, theta, vx, vz, omega) toward ``p_ref``,
        ``v_ref`` (knots, 3: the reference at each knot's end) with the legs ``down`` (knots, 4, bool) at
        levers ``levers`` (ahead of the COM, m) and ``heights`` (below it, m), each (knots, 4);
        ``disturbance`` (3, or knots x 3) an acceleration (m/s^2, m/s^2, rad/s^2) the model adds at every knot
        (what it omits: the swing legs' reactions, the leg masses' own dynamics; from the caller)."""
        w = self.weights
        down = np.asarray(down, bool)
        levers = np.asarray(levers, dtype=float)
        heights = np.asarray(heights, dtype=float)
        n_k = len(down)
        fx_out, fz_out = np.zeros((n_k, 4)), np.zeros((n_k, 4))
        b, c, legs, offset = self.accelerations(down, levers, heights)
        d = np.broadcast_to(np.asarray(disturbance, dtype=float), (n_k, 3))
        c = c + d.T.ravel()  # rows: x per knot, z per knot, theta per knot
        n = int(offset[-1])
        if n == 0:
            return MpcPlan(fx_out, fz_out, True)
        dt = w.dt
        idx = np.arange(n_k)
        lower = idx[:, None] >= idx[None, :]
        lv = dt * lower  # v_k - v_0 = dt sum_{j <= k} a_j
        lp = dt * dt * np.where(lower, idx[:, None] - idx[None, :] + 0.5, 0.0)
        steps = dt * (idx + 1.0)
        s0 = np.asarray(s0, dtype=float)
        p_ref = np.asarray(p_ref, dtype=float)
        v_ref = np.asarray(v_ref, dtype=float)
        hess = np.zeros((n, n))
        grad = np.zeros(n)
        for axis in range(3):
            rows = slice(axis * n_k, (axis + 1) * n_k)
            p0, v0 = s0[axis], s0[3 + axis]
            for lmat, free, wt in ((lp, p0 + steps * v0 - p_ref[:, axis], w.w_position[axis]),
                                   (lv, v0 - v_ref[:, axis], w.w_velocity[axis])):
                if wt == 0.0:
                    continue
                g_mat = lmat @ b[rows]
                off = free + lmat @ c[rows]
                hess += 2.0 * wt * g_mat.T @ g_mat
                grad += 2.0 * wt * g_mat.T @ off
        lo, hi = np.empty(n), np.empty(n)
        for k, lk in enumerate(legs):
            o, m = offset[k], len(lk)
            if m == 0:  # a knot in flight: no forces
                continue
            ix, iz = np.arange(o, o + m), np.arange(o + m, o + 2 * m)
            share = self.mass * GRAVITY / m
            hess[ix, ix] += 2.0 * w.r_fx
            hess[iz, iz] += 2.0 * w.r_fz
            grad[iz] -= 2.0 * w.r_fz * share
            lo[ix], hi[ix] = -w.f_max, w.f_max
            lo[iz], hi[iz] = w.f_min, w.f_max
        # friction pyramid: |fx| <= mu fz per foot down
        ix_all = np.concatenate([np.arange(offset[k], offset[k] + len(lk)) for k, lk in enumerate(legs)])
        iz_all = ix_all + np.repeat([len(lk) for lk in legs], [len(lk) for lk in legs])
        ok, sol = friction_qp(self._solver, self._options, hess, grad, lo, hi, iz_all, ix_all, w.friction)
        for k, lk in enumerate(legs):
            o, m = offset[k], len(lk)
            if ok:
                fx_out[k, lk] = sol[o:o + m]
                fz_out[k, lk] = sol[o + m:o + 2 * m]
            elif m:
                fz_out[k, lk] = self.mass * GRAVITY / m
        return MpcPlan(fx_out, fz_out, ok)

    def predict(self, s0, plan: MpcPlan, levers, heights) -> np.ndarray:
        """The state (knots, 6) at each knot's end under ``plan`` (the model the plan uses)."""
        s = np.asarray(s0, dtype=float).copy()
        dt = self.weights.dt
        out = np.empty((len(plan.fx), 6))
        for k in range(len(plan.fx)):
            a = np.array([plan.fx[k].sum() / self.mass, plan.fz[k].sum() / self.mass - GRAVITY,
                          (levers[k] @ plan.fz[k] + heights[k] @ plan.fx[k]) / self.inertia])
            s[:3] += s[3:] * dt + 0.5 * a * dt * dt
            s[3:] += a * dt
            out[k] = s
        return out


__all__ = ["MpcPlan", "MpcWeights", "SagittalMpc"]
