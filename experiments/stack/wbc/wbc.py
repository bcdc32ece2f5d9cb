"""Whole-body control of the planar stack (issue 12; beyond the paper): one weighted QP per control step on the
robot's full rigid-body dynamics, after qiayuanl/legged_control's ``legged_wbc`` (WeightedWbc).

Why: Table 3's legs carry 52 % of the robot's mass (the hind legs 5.5 kg each), so the single rigid body of the
force plan misses the legs' own inertia and reaction by 100-220 N m at a gallop, and joint PDs on the stance legs
fight the planned forces (experiments/stack/README.md). The QP has the plant's mass matrix, bias and contact
Jacobians, so the torques it returns make the accelerations it planned, with the ground forces within friction.

Decision variables ``z = [qdd (nv); f (2 per leg: world fx, fz on the foot)]``; the joint torques follow from
them (``tau = M_a qdd + h_a - J_a^T f``, the actuated rows of ``M qdd + h = B tau + J^T f`` with ``h`` the bias
minus gravity). Hard constraints: the base rows of that equation (the unactuated trunk moves only by the
ground's forces), the effort limits, and per leg ``f = 0`` off the ground or ``f_min <= fz <= f_max``, ``|fx| <=
mu fz`` on it. Cost, each a weighted least squares:

* **contact**: a foot down does not accelerate, ``J_i qdd + Jdot_i v = -k_c v_i`` (its velocity decays at the
  rate ``k_c``: no slip), weight ``w_contact``;
* **trunk**: ``qdd_base = a_plan + kp (p_plan - p) + kd (v_plan - v)`` for height and pitch, and for the forward
  axis the velocity term alone (a lag in position is not made up: the plan's feet are relative to the trunk),
  gains ``kp = w^2``, ``kd = 2 zeta w`` at ``trunk_frequency``; weights ``w_trunk`` (x, z, pitch);
* **joints**: ``qdd_j = qdd_ref + kp (q_ref - q) + kd (qd_ref - qd)`` toward the retargeted references (the
  stack's swing gains per unit inertia), weight ``w_swing`` for a leg off the ground and ``w_stance`` for one on it
  (its one internal motion, which the contact rows leave free);
* **forces**: ``f`` toward the force plan's (the sagittal MPC's held first knot), weight ``w_force`` per N^2,
  which also regularises the split among the feet down.

Contract of :func:`solve_wbc`: arrays in the plant's generalized coordinates (planar base: x, z, pitch nose up,
then the 12 joints, model convention); returns ``(tau (12), qdd (nv), f (4, 2), ok)``; with ``ok`` False (OSQP did
not solve) the caller falls back to its own torques. Pure apart from the solver's warm start (:class:`WbcSolver`
keeps one OSQP workspace with a fixed sparsity pattern and updates its values).

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads :class:`WbcWeights`' field types.)
"""

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class WbcWeights:
    """Weights and gains of the whole-body QP (values beyond the paper; units of each residual in its comment)."""

    #: the trunk task's natural frequency, Hz, and damping ratio
    trunk_frequency: float = 3.0
    damping_ratio: float = 1.0
    #: every acceleration task's residual is weighed as the force or moment it takes (times the robot's mass, its
    #: pitch inertia, a joint's own inertia M_jj), so these weights are pure numbers: trunk (x, z, pitch)
    w_trunk: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    #: contact task weight per (m/s^2)^2 and its velocity decay rate, 1/s; ``hard_contact``: the contact rows
    #: are constraints instead (the QP never plans a foot down to slip: the ground would not let it)
    hard_contact: bool = True
    w_contact: float = 1000.0
    contact_rate: float = 20.0
    #: a foot down is also drawn to the ground at this natural frequency, Hz, to ``contact_depth`` below the
    #: sphere's resting height (a foot the plan puts on the ground but a bounce or a late landing left above it)
    contact_frequency: float = 5.0
    contact_depth: float = 0.001
    #: least vertical force on a foot down, N (a foot that carries nothing leaves the ground)
    f_min: float = 10.0
    #: joint task weights: a leg off the ground, a leg on it (its target acceleration is clipped to what the joint's
    #: effort gives its own inertia, effort / M_jj: the plan's rate steps at touchdown would otherwise outweigh all)
    w_swing: float = 1.0
    w_stance: float = 0.01
    #: how much of the plan's trunk acceleration the trunk task takes as feedforward (1: all, 0: none)
    trunk_feedforward: float = 1.0
    #: the forward position term on the trunk's offset from the feet down (False: forward velocity alone)
    x_feedback: bool = True
    #: the trunk task's rate and acceleration feedforward are the plan's trunk smoothed by a Gaussian of this
    #: standard deviation, s (the retargeted trunk follows the stance legs' geometry, with up to 2 g of vertical
    #: acceleration within a walk's stride)
    trunk_smoothing: float = 0.03
    #: the joint targets are the plan's smoothed by a Gaussian of this standard deviation, s
    reference_smoothing: float = 0.01
    #: force task weight (toward the force plan's forces; per N^2 against the tasks' N^2)
    w_force: float = 1.0e-3

    def validate(self, where: str = "WbcWeights") -> None:
        for name in ("trunk_frequency", "damping_ratio", "w_contact", "contact_rate", "w_swing"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f"{where}.{name} = {v!r} must be a finite number > 0")
        for name in ("w_stance", "w_force", "contact_frequency", "contact_depth", "f_min", "reference_smoothing",
                     "trunk_smoothing", "trunk_feedforward"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{where}.{name} = {v!r} must be a finite number >= 0")
        w = np.asarray(self.w_trunk, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)) or np.any(w < 0.0):
            raise ValueError(f"{where}.w_trunk = {self.w_trunk!r} must be 3 finite weights >= 0: x, z, pitch")


class WbcSolver:
    """One OSQP workspace for the QP of the module docstring, ``nv`` velocities of which the first ``nb`` are the
    base's and the rest actuated (one actuator per joint, in velocity order), ``legs`` contact points."""

    def __init__(self, nv: int, nb: int, legs: int, effort: np.ndarray, weights: WbcWeights, friction: float,
                 f_min: float, f_max: float):
        import osqp
        from scipy import sparse

        self.nv, self.nb, self.legs = nv, nb, legs
        self.nz = nv + 2 * legs
        self.w = weights
        self.mu, self.f_min, self.f_max = float(friction), float(f_min), float(f_max)
        self.effort = np.asarray(effort, dtype=float)
        na = nv - nb
        # rows: base dynamics (nb), effort (na), per leg fx, fz, fx - mu fz <= 0, fx + mu fz >= 0, then per leg
        # the contact rows (x, z) when ``hard_contact``
        self.nc = nb + na + 4 * legs + 2 * legs
        self._p_pattern = sparse.triu(sparse.csc_matrix(np.ones((self.nz, self.nz))), format="csc")
        self._p_rows, self._p_cols = self._pattern(self._p_pattern)
        a_mask = np.zeros((self.nc, self.nz))
        a_mask[:nb + na, :] = 1.0
        for i in range(legs):
            r, c = nb + na + 4 * i, nv + 2 * i
            a_mask[r, c] = 1.0
            a_mask[r + 1, c + 1] = 1.0
            a_mask[r + 2, c:c + 2] = 1.0
            a_mask[r + 3, c:c + 2] = 1.0
        a_mask[nb + na + 4 * legs:, :nv] = 1.0
        self._a_pattern = sparse.csc_matrix(a_mask)
        self._a_rows, self._a_cols = self._pattern(self._a_pattern)
        self._solver = osqp.OSQP()
        big = 1.0e30
        self._solver.setup(P=self._p_pattern.copy(), q=np.zeros(self.nz), A=self._a_pattern.copy(),
                           l=-big * np.ones(self.nc), u=big * np.ones(self.nc), verbose=False, warm_start=True,
                           polishing=True, eps_abs=1.0e-7, eps_rel=1.0e-7, max_iter=20000)
        self._success = osqp.SolverStatus.OSQP_SOLVED if hasattr(osqp, "SolverStatus") else 1

    @staticmethod
    def _pattern(m):
        rows = m.indices.copy()
        cols = np.repeat(np.arange(m.shape[1]), np.diff(m.indptr))
        return rows, cols

    def solve(self, mass, bias, jac, jdv, down, qdd_trunk, qdd_joints, trunk_weights, joint_weights, f_ref):
        """The QP at one state. ``mass`` (nv, nv), ``bias`` (nv: Coriolis minus gravity generalized forces);
        ``jac`` (legs, 2, nv) and ``jdv`` (legs, 2) each foot's world (x, z) velocity Jacobian and its ``Jdot v``
        plus the contact task's ``k_c v_i`` (so the task is ``J qdd = -jdv``); ``down`` (legs) bool; ``qdd_trunk``
        (nb) and ``qdd_joints`` (na) the desired accelerations; ``trunk_weights`` (nb) and ``joint_weights`` (na) their
        weights; ``f_ref`` (legs, 2).
        Returns ``(tau, qdd, f, ok)``."""
        nv, nb, nz, legs = self.nv, self.nb, self.nz, self.legs
        w = self.w
        hess = np.zeros((nz, nz))
        grad = np.zeros(nz)
        # trunk and joint accelerations: diagonal tasks on qdd
        diag = np.concatenate([trunk_weights, joint_weights])
        target = np.concatenate([qdd_trunk, qdd_joints])
        hess[np.arange(nv), np.arange(nv)] += diag
        grad[:nv] -= diag * target
        # contact: a foot down holds still
        for i in range(legs):
            if down[i] and not w.hard_contact:
                a = jac[i]
                hess[:nv, :nv] += w.w_contact * (a.T @ a)
                grad[:nv] += w.w_contact * (a.T @ jdv[i])
        # forces toward the plan's
        fi = np.arange(nv, nz)
        hess[fi, fi] += w.w_force
        grad[nv:] -= w.w_force * np.asarray(f_ref, dtype=float).ravel()
        hess[fi, fi] += 1.0e-9
        hess[np.arange(nv), np.arange(nv)] += 1.0e-9
        # constraints
        jt = np.transpose(jac, (2, 0, 1)).reshape(nv, 2 * legs)  # J^T: (nv, 2 legs), columns fx0 fz0 fx1 ...
        amat = np.zeros((self.nc, nz))
        lo = np.empty(self.nc)
        hi = np.empty(self.nc)
        amat[:nv, :nv] = mass
        amat[:nv, nv:] = -jt
        lo[:nb] = hi[:nb] = -bias[:nb]
        lo[nb:nv] = -self.effort - bias[nb:]
        hi[nb:nv] = self.effort - bias[nb:]
        for i in range(legs):
            r, c = nv + 4 * i, nv + 2 * i
            amat[r, c] = 1.0
            amat[r + 1, c + 1] = 1.0
            amat[r + 2, c], amat[r + 2, c + 1] = 1.0, -self.mu
            amat[r + 3, c], amat[r + 3, c + 1] = 1.0, self.mu
            if down[i]:
                lo[r], hi[r] = -1.0e30, 1.0e30
                lo[r + 1], hi[r + 1] = self.f_min, self.f_max
                lo[r + 2], hi[r + 2] = -1.0e30, 0.0
                lo[r + 3], hi[r + 3] = 0.0, 1.0e30
            else:
                lo[r] = hi[r] = 0.0
                lo[r + 1] = hi[r + 1] = 0.0
                lo[r + 2], hi[r + 2] = -1.0e30, 1.0e30
                lo[r + 3], hi[r + 3] = -1.0e30, 1.0e30
        rc = nv + 4 * legs
        for i in range(legs):
            amat[rc + 2 * i:rc + 2 * i + 2, :nv] = jac[i]
            if down[i] and w.hard_contact:
                lo[rc + 2 * i:rc + 2 * i + 2] = hi[rc + 2 * i:rc + 2 * i + 2] = -jdv[i]
            else:
                lo[rc + 2 * i:rc + 2 * i + 2], hi[rc + 2 * i:rc + 2 * i + 2] = -1.0e30, 1.0e30
        self._solver.update(Px=hess[self._p_rows, self._p_cols], q=grad, Ax=amat[self._a_rows, self._a_cols],
                            l=lo, u=hi)
        res = self._solver.solve()
        ok = res.info.status_val == self._success and res.x is not None and np.all(np.isfinite(res.x))
        if not ok:
            return None, None, None, False
        z = res.x
        qdd, f = z[:nv], z[nv:]
        tau = mass[nb:] @ qdd + bias[nb:] - jt[nb:] @ f
        return tau, qdd, f.reshape(legs, 2), True


def trunk_acceleration(plan_pose, plan_rate, plan_acc, pose, rate, frequency: float, damping_ratio: float,
                       x_error: float | None = None):
    """The trunk task's desired (x'', z'', pitch''): the plan's acceleration plus a PD at ``frequency`` Hz on
    height and pitch; on x the velocity feedback and, given ``x_error`` (the trunk's forward offset from where the
    plan puts it relative to the feet down, m), its position term (module docstring)."""
    wn = 2.0 * math.pi * frequency
    kp, kd = wn * wn, 2.0 * damping_ratio * wn
    out = np.asarray(plan_acc, dtype=float) + kd * (np.asarray(plan_rate) - rate)
    out[1:] += kp * (np.asarray(plan_pose)[1:] - np.asarray(pose)[1:])
    if x_error is not None:
        out[0] += kp * x_error
    return out


__all__ = ["WbcSolver", "WbcWeights", "trunk_acceleration"]
