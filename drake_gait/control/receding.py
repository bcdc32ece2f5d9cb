"""The receding window (beyond the paper; issue 12): the dynamic plan (:mod:`drake_gait.control.dynamic_plan`)
re-solved from the measured state as the run goes, a whole-body nonlinear MPC in place of the stack's single-body
force plan and its joint PDs about the retargeted references.

**Contract.** Every ``every`` knots (at the plan's knot times, from t = 0; with ``lift_resolve`` > 0 also at any knot
where a foot the schedule puts down is more than ``lift_resolve`` above the ground, the regular solves then counting
on from it: :func:`window_due`) the window problem of ``knots`` knot
intervals (:class:`~drake_gait.control.dynamic_plan.WindowProblem`: the same dynamics, costs and bounds as the
plan's) is solved from the plant's state then (``measured``: knot 0's foot and limit rows dropped, a landing at
knot 1 allowed to cover the foot's measured gap), on the plan's schedule, the generator's joints and the command,
started from the previous window's solution where it reaches and the dynamic plan beyond. Between solves, in the
knot interval (t_{a+j-1}, t_{a+j}] after the solve at t_a:

    u = tau_j + kp (q_ref - q) + kd (v_ref - v),   clipped to the effort limits,

``tau_j`` the window's joint torques of that step (its inverse dynamics), ``q_ref``, ``v_ref`` its knots
interpolated linearly, ``kp``, ``kd`` the stack's rule (:func:`~drake_gait.control.stack.joint_gains`: the joint's
inertia at the start's pose, a second-order response at ``joint_frequency``, damping ratio 1; with
``swing_frequency`` > 0, the joints of a leg in the schedule's swing or whose foot is above the ground at
``swing_frequency``). The window's first
forces go to the stack's ``mpc_forces`` port. A window IPOPT does not solve is used as it stands and counted
(:meth:`solve_counts`). Cost: one window of 30 knots takes 1-5 s (IPOPT, exact Hessians): a simulation, not a
real-time controller.

With ``policy: table`` the windows are solved before the run instead, each from the dynamic plan's state at its
start knot (:mod:`drake_gait.control.window_table`), and at a window's knot the loop takes its affine model in the
measured state, the correction scaled by ``table_gain``; the rest is as above. The loop then costs about what the
stack's joint PDs cost; the table takes 1-3 s a window before the run. With ``table_trust`` > 0 a window whose
model moves a joint's next knot further than that from the table's solution is solved as under ``solve``
(counted with the others in :meth:`solve_counts`).

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads :class:`RecedingConfig`'s field types.)
"""

import math
from dataclasses import dataclass

import numpy as np

from .dynamic_plan import check_numbers


@dataclass
class RecedingConfig:
    """Switch and values of the receding window (module docstring; off by default; needs the dynamic plan). The
    values come from experiments/stack/README.md ("A receding window").
    """

    #: re-solve the dynamic plan from the measured state as the run goes
    enabled: bool = False
    #: the window's length in knot intervals of the dynamic plan's ``knot``, and the knots between solves
    knots: int = 30
    every: int = 3
    #: the joints' PD about the window's motion: natural frequency, Hz (stack.joint_gains, damping ratio 1)
    joint_frequency: float = 4.0
    #: the same for the joints of a leg whose foot is off the ground (the schedule's swing, or a foot the schedule
    #: puts down that the ground does not hold yet), Hz (0: ``joint_frequency``)
    swing_frequency: float = 0.0
    #: re-solve at a knot between the ``every`` ones when a foot the schedule puts down there is above the ground
    #: by more than this, m (a landing that bounced: the window then plans from it); 0: only every ``every`` knots
    lift_resolve: float = 0.0
    #: how the loop gets a window: ``solve`` (IPOPT from the measured state, 1-5 s a window) or ``table`` (every
    #: window solved once before the run from the dynamic plan's state, the loop evaluating its affine model in the
    #: measured state: :mod:`drake_gait.control.window_table`; needs ``lift_resolve`` 0)
    policy: str = "solve"
    #: under ``policy: table``, the share of the affine model's correction the loop applies (1: the window's
    #: first-order response; experiments/stack/README.md, "The window as a table")
    table_gain: float = 0.25
    #: under ``policy: table``, solve the window (IPOPT, as ``solve``) instead where the affine model moves a joint's
    #: next knot more than this from the table's solution, rad (the state is then too far from the plan's for a
    #: first-order model); 0: never
    table_trust: float = 0.0

    def validate(self, where: str = "receding") -> None:
        """Raise ValueError (one line: the field, its value, the rule) for the first value out of range."""
        if not isinstance(self.enabled, bool):
            raise ValueError(f"{where}.enabled = {self.enabled!r} is invalid: must be true or false (RecedingConfig)")
        rules = {
            "knots": (lambda v: int(v) == v and 2 <= v <= 200, "must be an integer in [2, 200]"),
            "every": (lambda v: int(v) == v and v >= 1, "must be an integer >= 1"),
            "joint_frequency": (lambda v: 0.0 < v <= 50.0, "must be in (0, 50] Hz"),
            "swing_frequency": (lambda v: 0.0 <= v <= 50.0, "must be in [0, 50] Hz (0: joint_frequency)"),
            "lift_resolve": (lambda v: 0.0 <= v <= 0.05, "must be in [0, 0.05] m (0: off)"),
            "table_gain": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1]"),
            "table_trust": (lambda v: 0.0 <= v <= 10.0, "must be in [0, 10] rad (0: never solve)"),
        }
        if self.policy not in ("solve", "table"):
            raise ValueError(f"{where}.policy = {self.policy!r} is invalid: must be 'solve' or 'table' (RecedingConfig)")
        check_numbers(self, rules, where)
        if self.policy == "table" and self.lift_resolve > 0.0:
            raise ValueError(f"{where}.lift_resolve = {self.lift_resolve!r} is invalid: must be 0 under policy "
                             "'table' (its windows start every `every` knots) (RecedingConfig)")
        if self.every > self.knots:
            raise ValueError(f"{where}.every = {self.every!r} is invalid: must be at most knots = {self.knots!r} "
                             "(RecedingConfig)")


def window_due(since: int, every: int, down, height, lift_resolve: float) -> bool:
    """Whether a knot ``since`` knots after the last window's solves a new one (RecedingConfig.lift_resolve): every
    ``every`` knots, and at a knot in between when a foot the schedule puts down there (``down``, 4 bools) is more than
    ``lift_resolve`` m above the ground (``height``, the feet's heights over it, m)."""
    if since >= every:
        return True
    return bool(since >= 1 and lift_resolve > 0.0
                and np.any(np.asarray(down, bool) & (np.asarray(height, dtype=float) > lift_resolve)))


def window_guess(dyn, a: int, n: int, x0: np.ndarray, previous):
    """The guess (q, v, f) of the window at knots a .. a + n (past the plan's end: its last knot repeated): the
    previous window's solution ``previous = (a_prev, q, v, f)`` where it reaches, the dynamic plan ``dyn`` moved on
    from it beyond, knot 0 the measured state ``x0`` (q, v)."""
    sl = np.clip(np.arange(a, a + n + 1), 0, len(dyn.t) - 1)
    nq = dyn.q.shape[1]
    gq, gv, gf = dyn.q[sl].copy(), dyn.v[sl].copy(), dyn.forces[sl].copy()
    gq[:, 0] += x0[0] - gq[0, 0]
    if previous is not None:
        a_prev, q, v, f = previous
        keep = n + 1 - (a - a_prev)
        if 0 < keep <= n + 1:
            gq[:keep], gv[:keep], gf[:keep] = q[a - a_prev:], v[a - a_prev:], f[a - a_prev:]
            gq[keep:, 0] += gq[keep - 1, 0] - dyn.q[sl][keep - 1, 0]
    gq[0], gv[0] = x0[:nq], x0[nq:]
    return sl, (gq, gv, gf)


def _make_system():
    from pydrake.systems.framework import BasicVector

    from .dynamic_plan import WindowProblem, swing_floor
    from .planar_dynamics import build
    from .stack import StackController, joint_gains
    from .window_table import window_table

    class RecedingStackController(StackController):
        """The stack with the receding window of the module docstring in place of its force plan and joint PDs
        (the same ports; its contract is the module docstring's)."""

        def __init__(self, plant, model, spec, plan, joint_map, gains, receding: RecedingConfig, dynamic_cfg,
                     ground_stiffness: float = 0.0):
            if plan.dynamic is None:
                raise ValueError("controller.receding.enabled needs controller.dynamic_plan.enabled: true (Stack)")
            receding.validate("controller.receding")
            super().__init__(plant, model, spec, plan, joint_map, gains)
            self.receding, self.dyn = receding, plan.dynamic
            self._pm = build(plant, model, spec)
            n = int(receding.knots)
            self._n, self._h = n, float(dynamic_cfg.knot)
            self._problem = WindowProblem(self._pm, spec, dynamic_cfg, n, ground_stiffness)
            self._floor = swing_floor(self.dyn.stance, dynamic_cfg.clearance, dynamic_cfg.landing_steps)
            q0 = joint_map.to_model(plan.q[0])
            self._kp, self._kd = joint_gains(plant, model, spec, q0, receding.joint_frequency, 1.0)
            self._kp_swing, self._kd_swing = (joint_gains(plant, model, spec, q0, receding.swing_frequency, 1.0)
                                              if receding.swing_frequency > 0.0 else (self._kp, self._kd))
            self._radius = float(spec.foot_radius)
            self._effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
            nq = self._pm.nq
            # the window: its start knot and whether it is set, its (n + 1) knots' q, v (15 + 15), the joints'
            # torques of each step (12; knot 0: none) and forces (8); the solves and those not solved
            self.groups["window_start"] = self.DeclareDiscreteState(np.zeros(2))
            self.groups["window"] = self.DeclareDiscreteState(np.zeros((n + 1) * (2 * nq + 12 + 8)))
            self.groups["window_solves"] = self.DeclareDiscreteState(np.zeros(2))
            # (the windows that reach past the plan's end are left out: the plan runs a second past the run's)
            self._table = (window_table(self._problem, self.dyn, self._floor, receding.every,
                                        last=len(self.dyn.t) - 1 - n) if receding.policy == "table" else None)
            if receding.lift_resolve > 0.0:
                self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._knot_update)
            else:
                self.DeclarePeriodicDiscreteUpdateEvent(receding.every * self._h, 0.0, self._solve_window)
            self.DeclareInitializationDiscreteUpdateEvent(self._solve_window)

        def _solve(self, context, discrete):
            """The stack's force plan: not used (the window's forces are written in its place)."""

        def _unpack(self, flat):
            n, nq = self._n, self._pm.nq
            w = np.asarray(flat).reshape(n + 1, 2 * nq + 20)
            return w[:, :nq], w[:, nq:2 * nq], w[:, 2 * nq:2 * nq + 12], w[:, 2 * nq + 12:]

        def _foot_heights(self, x):
            """The four feet's heights over the ground at the plant state ``x`` (sphere bottoms), m."""
            return np.asarray(self._pm.feet(x[:self._pm.nq])).reshape(2, 4)[1] - self._radius

        def _knot_update(self, context, discrete):
            """At every knot: the window's solve when ``every`` knots have passed since the last, or when a foot the
            schedule puts down is above the ground by more than ``lift_resolve``; otherwise nothing changes."""
            a = int(round(context.get_time() / self._h))
            start = context.get_discrete_state(self.groups["window_start"]).value()
            x = np.asarray(self._state_in.Eval(context), dtype=float)
            height = self._foot_heights(x)
            down = self.dyn.stance[min(a, len(self.dyn.stance) - 1)]
            if start[1] < 0.5 or window_due(a - int(start[0]), self.receding.every, down, height,
                                            self.receding.lift_resolve):
                self._solve_window(context, discrete)

        def _solve_window(self, context, discrete):
            x = np.asarray(self._state_in.Eval(context), dtype=float)
            a = int(round(context.get_time() / self._h))
            if self._table is not None and self._table_window(a, x, context, discrete):
                return
            start = context.get_discrete_state(self.groups["window_start"]).value()
            previous = None
            # (a table window holds only its first knots: after one, the plan is the guess)
            if start[1] > 0.5 and self._table is None:
                q, v, _, f = self._unpack(context.get_discrete_state(self.groups["window"]).value())
                previous = (int(start[0]), q, v, f)
            sl, guess = window_guess(self.dyn, a, self._n, x, previous)
            nq = self._pm.nq
            q, v, f, status = self._problem.solve(self.dyn.q_generator[sl], self.dyn.command[sl], self.dyn.stance[sl],
                                                  self._floor[sl], (x[:nq], x[nq:]), guess, (0.0, 0.0, 0.0),
                                                  measured=True)
            tau = np.zeros((self._n + 1, 12))
            for k in range(1, self._n + 1):
                tau[k] = np.asarray(self._problem.residual(q[k], v[k], v[k - 1], f[k])).ravel()[self._pm.joint_starts]
            self._store_window(a, np.hstack([q, v, tau, f]), status, context, discrete)

        def _table_window(self, a, x, context, discrete) -> bool:
            """The window at knot ``a`` from the table's affine model in the measured state ``x`` (policy table);
            False, with nothing set, where the model moves a joint further than ``table_trust`` (to be solved)."""
            w = self._table.window(a, x, self.receding.table_gain)
            i = self._table.entry(a)
            jq = np.asarray(self._pm.joint_starts)
            trust = self.receding.table_trust
            if trust > 0.0 and np.abs(w[1, jq] - self._table.w[i][1, jq]).max() > trust:
                return False
            full = np.vstack([w, np.repeat(w[-1:], self._n + 1 - len(w), axis=0)])
            self._store_window(a, full, self._table.status[i], context, discrete)
            return True

        def _store_window(self, a, window, status, context, discrete):
            """Window ``window`` ((n + 1, 2 nq + 20): q, v, torques, forces per knot) from knot ``a`` into the state,
            its knot-1 forces to the force port, and the count of windows (and of those IPOPT did not solve)."""
            nq = self._pm.nq
            discrete.get_mutable_vector(self.groups["window"]).SetFromVector(np.asarray(window).ravel())
            discrete.get_mutable_vector(self.groups["window_start"]).SetFromVector([a, 1.0])
            discrete.get_mutable_vector(self.groups["forces"]).SetFromVector(window[1, 2 * nq + 12:])
            counts = context.get_discrete_state(self.groups["window_solves"]).value()
            failed = status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
            discrete.get_mutable_vector(self.groups["window_solves"]).SetFromVector([counts[0] + 1,
                                                                                     counts[1] + failed])

        def _calc_actuation(self, context, output: BasicVector) -> None:
            x = np.asarray(self._state_in.Eval(context), dtype=float)
            t = context.get_time()
            a = context.get_discrete_state(self.groups["window_start"]).value()[0]
            q, v, tau, _ = self._unpack(context.get_discrete_state(self.groups["window"]).value())
            j = int(min(max(math.ceil(t / self._h - a - 1e-9), 1), self._n))
            s = min(max((t - (a + j - 1) * self._h) / self._h, 0.0), 1.0)
            jq, nq = self._pm.joint_starts, self._pm.nq
            q_ref = (1 - s) * q[j - 1, jq] + s * q[j, jq]
            v_ref = (1 - s) * v[j - 1, jq] + s * v[j, jq]
            if self.receding.swing_frequency > 0.0:
                height = self._foot_heights(x)
                off = ~self.dyn.stance[min(int(a) + j, len(self.dyn.stance) - 1)] | (height > 0.0)
                kp = np.where(np.repeat(off, 3), self._kp_swing, self._kp)
                kd = np.where(np.repeat(off, 3), self._kd_swing, self._kd)
            else:
                kp, kd = self._kp, self._kd
            u = tau[j] + kp * (q_ref - x[jq]) + kd * (v_ref - x[nq + np.asarray(jq)])
            output.SetFromVector(np.clip(u, -self._effort, self._effort))

        def solve_counts(self, context) -> tuple[int, int]:
            """(window solves, windows IPOPT did not solve) so far in ``context``."""
            n = context.get_discrete_state(self.groups["window_solves"]).value()
            return int(n[0]), int(n[1])

    return RecedingStackController


_SYSTEM = None


def receding_controller(*args, **kwargs):
    """A ``RecedingStackController`` (module docstring): StackController's arguments, then the
    :class:`RecedingConfig`, the dynamic plan's :class:`~drake_gait.control.dynamic_plan.DynamicPlanConfig` and
    (keyword ``ground_stiffness``) the plant's contact stiffness, N/m, for its ``compliant_ground``."""
    global _SYSTEM
    if _SYSTEM is None:
        _SYSTEM = _make_system()
    return _SYSTEM(*args, **kwargs)


__all__ = ["RecedingConfig", "receding_controller", "window_due", "window_guess"]
