"""Dynamic retargeting (beyond the paper; issue 12): the generator's run posed as a trajectory optimisation of the
whole planar robot, so that the stack follows a plan the ground can carry.

The kinematic retargeting (:mod:`drake_gait.control.retarget`) puts the stance feet on the ground and keeps the
joints near the generator's, but its trunk motion is not one the feet's forces can make (a trot's plan asks 39 N m
beyond its feet; experiments/stack/README.md). This stage starts from it and returns the nearest motion that the
robot's full rigid-body dynamics, its effort limits and friction allow, on the generator's contact schedule.

**Problem** (one window of ``window`` s at knots ``knot`` s apart; the windows step ``step`` s, each starting from
the state the previous one reached there, the first from the simulation's start: trunk rates zero, forward at
``initial_speed``): variables every knot's plant positions and velocities (15 + 15: planar base x, z, nose-up
pitch, then the 12 joints, model convention) and the four feet's ground forces (world x, z; 8). Constraints:

* backward Euler ``q_k = q_{k-1} + h v_k``; the base's three rows of ``M (v_k - v_{k-1}) / h + C v_k - tau_g =
  J^T f_k`` (:mod:`drake_gait.control.planar_dynamics`), the joints' rows (their torques) within the effort
  limits; the joints within their position limits;
* a foot the schedule puts down is on the ground (sphere centre a radius up; with ``compliant_ground``, its
  load's static deflection ``fz / k`` below that, ``k`` the plant's contact stiffness) and, down at two successive knots,
  keeps its x (no slip); a swing foot is over the floor ``r + clearance (1 - (2u - 1)^4)`` (u: the swing's
  fraction; 0 over its last ``landing_steps`` knots); a foot coming down moved at most ``landing_speed * h`` in x and in z over that
  step and over the ``landing_steps - 1`` before it (from a window's second step on: its first starts from a
  measured state) (the simulation's compliant ground bounces a foot that arrives fast); the first step has no
  impulse;
* ``min_load m g <= fz <= f_max`` on a foot down and zero force on a foot in swing, ``|fx| <= friction fz``.

Cost: ``sum |q_joints - q_generator|^2`` (the issue's "as close as possible to the generator's joint angles"), plus
``speed_weight`` times the trunk's forward velocity's squared error from the command, ``torque_weight`` times the
joints' squared torques, ``force_rate_weight`` times the squared change of every force from knot to knot (smooth
stance forces: what makes a plan one the stack follows), ``force_weight |f|^2`` and a small acceleration term.
IPOPT (through CasADi) with exact Hessians, started from the kinematic plan (and, where it reaches, the previous
window's solution).

Contract of :func:`optimise`: the generator's trajectory, the robot spec, the planar plant and the kinematic plan
in; a :class:`DynamicPlan` out (knots, positions, velocities, forces, torques, the windows IPOPT did not solve, the
largest base-row residual). :func:`as_retarget` turns it into the retargeting's result at the generator's samples,
which :func:`drake_gait.control.stack.reference_plan` then completes (COM, targets) as for the kinematic one.

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads :class:`DynamicPlanConfig`'s field types.)
"""

import math
import time
from dataclasses import dataclass, field, fields

import numpy as np


def check_numbers(config, rules: dict, where: str) -> None:
    """Raise ValueError (one line: ``where.field = value is invalid: rule (ConfigClass)``) for the first of the
    dataclass ``config``'s fields named in ``rules`` (name: (predicate, rule)) whose value is not a finite number
    that meets its predicate."""
    for f in fields(config):
        if f.name not in rules:
            continue
        ok, rule = rules[f.name]
        value = getattr(config, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and ok(value)):
            raise ValueError(f"{where}.{f.name} = {value!r} is invalid: {rule} ({type(config).__name__})")


@dataclass
class DynamicPlanConfig:
    """Switch and values of the dynamic retargeting (module docstring; off by default). The values come from the
    study in experiments/stack/README.md ("Plans the robot can follow"): the costs and bounds with which the stack
    follows the plan on the paper ramp without a fall."""

    #: replace the kinematic plan by the optimised one
    enabled: bool = False
    #: knot spacing, window length and the step between windows' starts, s
    knot: float = 0.02
    window: float = 1.2
    step: float = 0.6
    #: friction coefficient of the plan's force pyramids (below the plant's 1.0: the campaigns run 0.6)
    friction: float = 0.6
    #: cost of the trunk's forward velocity error from the command, per (m/s)^2 and knot, against rad^2
    speed_weight: float = 0.3
    #: below this command, m/s, the velocity error counts relative to the command (as the same fraction of
    #: ``speed_reference`` would), up to 9 times ``speed_weight`` (at a third of it and below):
    #: ``speed_weight * min(9, (speed_reference / command)^2)`` per (m/s)^2; 0: ``speed_weight`` at every speed
    speed_reference: float = 0.0
    #: costs per N^2 of the forces, per (N m)^2 of the joints' torques, per N^2 of a force's change between knots
    force_weight: float = 1.0e-6
    torque_weight: float = 1.0e-5
    force_rate_weight: float = 1.0e-5
    #: the swing floor's height, m, and the largest speed of a foot over the step it lands in, m/s
    clearance: float = 0.03
    landing_speed: float = 0.3
    #: the steps before a touchdown over which ``landing_speed`` bounds the foot's motion (1: the landing step)
    landing_steps: int = 1
    #: largest vertical force on one foot, N
    f_max: float = 2000.0
    #: smallest vertical force on a foot the schedule puts down, as a fraction of the robot's weight (a foot the
    #: plan leaves unloaded hovers on the compliant ground, out of contact)
    min_load: float = 0.1
    #: the plan's ground is the simulation's compliant one: a foot down sits its load's static deflection
    #: ``fz / k`` below the surface (``k`` the plant's foot and ground stiffness in series, which the builder
    #: passes: :func:`drake_gait.closed_loop.ground_stiffness`); false: a rigid ground, the foot on the surface
    compliant_ground: bool = False
    #: IPOPT's iteration limit per window and its tolerance
    iterations: int = 300
    tolerance: float = 1.0e-6

    def validate(self, where: str = "dynamic_plan") -> None:
        """Raise ValueError (one line: the field, its value, the rule) for the first value out of range."""
        for name in ("enabled", "compliant_ground"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{where}.{name} = {getattr(self, name)!r} is invalid: must be true or false "
                                 "(DynamicPlanConfig)")
        rules = {
            "knot": (lambda v: 0.005 <= v <= 0.05, "must be in [0.005, 0.05] s"),
            "window": (lambda v: v > 0.0, "must be > 0 s"),
            "step": (lambda v: v > 0.0, "must be > 0 s"),
            "friction": (lambda v: 0.0 < v <= 2.0, "must be in (0, 2]"),
            "speed_weight": (lambda v: v >= 0.0, "must be >= 0"),
            "speed_reference": (lambda v: 0.0 <= v <= 10.0, "must be in [0, 10] m/s"),
            "force_weight": (lambda v: v >= 0.0, "must be >= 0"),
            "torque_weight": (lambda v: v >= 0.0, "must be >= 0"),
            "force_rate_weight": (lambda v: v >= 0.0, "must be >= 0"),
            "clearance": (lambda v: 0.0 <= v <= 0.2, "must be in [0, 0.2] m"),
            "landing_speed": (lambda v: v > 0.0, "must be > 0 m/s"),
            "landing_steps": (lambda v: int(v) == v and 1 <= v <= 10, "must be an integer in [1, 10]"),
            "f_max": (lambda v: v > 0.0, "must be > 0 N"),
            "min_load": (lambda v: 0.0 <= v <= 0.25, "must be in [0, 0.25] (a fraction of the robot's weight)"),
            "iterations": (lambda v: int(v) == v and v >= 1, "must be an integer >= 1"),
            "tolerance": (lambda v: 0.0 < v < 1.0, "must be in (0, 1)"),
        }
        check_numbers(self, rules, where)
        n_win, n_step = round(self.window / self.knot), round(self.step / self.knot)
        if n_step < 1 or n_step > n_win:
            raise ValueError(f"{where}.step = {self.step!r} is invalid: must be within (0, window = {self.window!r}] "
                             f"and at least one knot ({self.knot!r} s) (DynamicPlanConfig)")


@dataclass
class DynamicPlan:
    """The optimised plan at its knots (``t`` from 0, ``h`` apart)."""

    t: np.ndarray  # (n + 1,) s
    q: np.ndarray  # (n + 1, 15) plant positions: base x, z, nose-up pitch, then the joints (model convention)
    v: np.ndarray  # (n + 1, 15) velocities
    forces: np.ndarray  # (n + 1, 8) the feet's ground forces, world x, z per foot (knot 0: none)
    tau: np.ndarray  # (n + 1, 12) the joints' torques the plan takes (knot 0: none), N m
    stance: np.ndarray  # (n + 1, 4) bool: the schedule at the knots
    q_generator: np.ndarray  # (n + 1, 12) the generator's joints at the knots, model convention
    command: np.ndarray  # (n + 1,) the forward speed command at the knots, m/s
    #: the windows IPOPT did not solve (their start, s, and its status), the largest base-row residual, N (N m),
    #: and the solver's wall time, s
    not_solved: list[str] = field(default_factory=list)
    residual: float = 0.0
    seconds: float = 0.0

    @property
    def deviation(self) -> float:
        """RMS of the plan's joints minus the generator's, rad."""
        return float(np.sqrt(np.mean((self.q[:, 3:] - self.q_generator) ** 2)))


def swing_floor(stance: np.ndarray, clearance: float, landing_steps: int = 1) -> np.ndarray:
    """The swing floor above the foot's ground height per knot and foot (module docstring): ``clearance (1 - (2u -
    1)^4)`` in swing, 0 in stance and over a swing's last ``landing_steps`` knots (the landing bound's, not the
    floor's: a foot held to ``landing_speed`` over the steps before its touchdown may not reach a floor there)."""
    stance = np.asarray(stance, bool)
    floor = clearance * (1.0 - (2.0 * swing_fraction(stance) - 1.0) ** 4) * (~stance)
    touch = ~stance[:-1] & stance[1:]  # knot k is a swing's last: the foot is down at k + 1
    for j in range(max(int(landing_steps), 1)):
        last = np.zeros_like(stance)
        last[:len(touch) - j] = touch[j:]
        floor[last & ~stance] = 0.0
    return floor


def speed_weights(command, weight: float, reference: float) -> np.ndarray:
    """The speed cost's weight per knot (DynamicPlanConfig.speed_reference): ``weight`` at commands of at least
    ``reference`` m/s, below it ``weight (reference / max(command, reference / 3))^2``, so that a velocity error
    costs as the same fraction of ``reference`` would, at most 9 times ``weight``."""
    c = np.maximum(np.abs(np.asarray(command, dtype=float)), reference / 3.0)
    return weight * np.maximum(1.0, (reference / c) ** 2)


def swing_fraction(stance: np.ndarray) -> np.ndarray:
    """Each knot's fraction u of its swing (0 in stance), per foot; a swing cut by the run's ends counts from the
    end it has."""
    n, legs = stance.shape
    frac = np.zeros((n, legs))
    for i in range(legs):
        runs = np.flatnonzero(np.diff(np.r_[1, stance[:, i].astype(int), 1]))
        for a, b in zip(runs[::2], runs[1::2]):
            frac[a:b, i] = (np.arange(a, b) - a + 1) / (b - a + 1)
    return frac


class WindowProblem:
    """One window of ``n`` knot intervals (module docstring), built once and solved per window with new
    parameters: :meth:`solve`. A receding window started from a measured state (``solve(..., measured=True)``)
    drops knot 0's foot and limit rows and widens its first step's landing bound to what the start needs."""

    def __init__(self, pm, spec, cfg: DynamicPlanConfig, n: int, ground_stiffness: float = 0.0):
        import casadi as ca

        if cfg.compliant_ground and not ground_stiffness > 0.0:
            raise ValueError(f"dynamic_plan.compliant_ground needs the plant's contact stiffness, got "
                             f"{ground_stiffness!r} N/m (WindowProblem)")

        h = cfg.knot
        self.n, self.h = n, h
        self.feet, self.radius, self.landing_step = pm.feet, spec.foot_radius, cfg.landing_speed * h
        nq = pm.nq
        opti = ca.Opti()
        self.opti = opti
        self.q = opti.variable(nq, n + 1)
        self.v = opti.variable(nq, n + 1)
        self.f = opti.variable(8, n + 1)
        self.q_gen = opti.parameter(12, n + 1)
        self.v_cmd = opti.parameter(1, n + 1)
        self.down = opti.parameter(4, n + 1)
        self.floor = opti.parameter(4, n + 1)
        self.fixed = opti.parameter(1)  # 1: the start state is given
        self.measured = opti.parameter(1)  # 1: ... and it is a measured state (knot 0's bounds do not apply)
        self.land0 = opti.parameter(4)  # the first step's landing bound per foot, m
        self.q_start = opti.parameter(nq)
        self.v_start = opti.parameter(nq)
        self.v_base0 = opti.parameter(3)
        jq, bq = pm.joint_starts, pm.base_start
        self.joint_rows = list(jq)  # the joints' rows of q, v and of the inverse dynamics
        effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
        lower = np.concatenate([np.asarray(leg.lower, dtype=float) for leg in spec.legs])
        upper = np.concatenate([np.asarray(leg.upper, dtype=float) for leg in spec.legs])
        r = spec.foot_radius
        q, v, f = self.q, self.v, self.f
        qs, vs, vps, fs = ca.SX.sym("q", nq), ca.SX.sym("v", nq), ca.SX.sym("vp", nq), ca.SX.sym("f", 8)
        self.residual = ca.Function("residual", [qs, vs, vps, fs], [pm.inverse_dynamics(qs, vs, (vs - vps) / h, fs)])
        resm = self.residual.map(n)(q[:, 1:], v[:, 1:], v[:, :-1], f[:, 1:])
        feet = pm.feet.map(n + 1)(q)  # 2 x 4 (n + 1): column 4 k + i is foot i at knot k
        fx = ca.horzcat(*[feet[0, i::4].T for i in range(4)]).T  # 4 x (n + 1)
        fz = ca.horzcat(*[feet[1, i::4].T for i in range(4)]).T
        d = self.down
        # a measured start may sit a little off the ground or past a limit: its knot's foot and limit rows are the
        # simulation's, not the plan's
        w0 = ca.horzcat(1 - self.measured, ca.DM.ones(1, n))
        opti.subject_to(ca.vec(q[:, 1:] - q[:, :-1] - h * v[:, 1:]) == 0)
        opti.subject_to(ca.vec(resm[[bq, bq + 1, bq + 2], :]) == 0)
        opti.subject_to(opti.bounded(np.tile(-effort, n), ca.vec(resm[jq, :]), np.tile(effort, n)))
        qj0 = q[jq, :] * ca.repmat(w0, 12, 1) + ca.repmat((1 - w0), 12, 1) * ca.DM(0.5 * (lower + upper))
        opti.subject_to(opti.bounded(np.tile(lower, n + 1), ca.vec(qj0), np.tile(upper, n + 1)))
        # the foot's height above its rest on the ground: a compliant ground's rest is its load's deflection down
        sink = f[1::2, :] / float(ground_stiffness) if cfg.compliant_ground else 0.0
        opti.subject_to(ca.vec((fz - r + sink - self.floor) * ca.repmat(w0, 4, 1)) >= 0)
        opti.subject_to(ca.vec(d * (fz - r + sink) * ca.repmat(w0, 4, 1)) <= 0)
        opti.subject_to(ca.vec(d[:, 1:] * d[:, :-1] * (fx[:, 1:] - fx[:, :-1])) == 0)
        land = d[:, 1:] * (1 - d[:, :-1])
        bound = ca.horzcat(self.land0, cfg.landing_speed * h * ca.DM.ones(4, n - 1))
        for rows in (fx, fz):
            opti.subject_to(opti.bounded(-ca.vec(bound), ca.vec(land * (rows[:, 1:] - rows[:, :-1])), ca.vec(bound)))
        # the steps before a landing's, from the window's second on (its first starts from a measured state)
        for back in range(1, min(int(cfg.landing_steps), n - 1)):
            early = d[:, 1 + back:] * (1 - d[:, back:-1])  # the step from knot i to i + 1, i = 0 .. n - 1 - back
            for rows in (fx, fz):
                step = early[:, 1:] * (rows[:, 2:n + 1 - back] - rows[:, 1:n - back])
                opti.subject_to(opti.bounded(-self.landing_step, ca.vec(step), self.landing_step))
        fxx, fzz = f[0::2, :], f[1::2, :]
        opti.subject_to(ca.vec(fzz[:, :1]) >= 0)
        opti.subject_to(ca.vec(fzz[:, 1:] - cfg.min_load * spec.mass * 9.81 * d[:, 1:]) >= 0)
        opti.subject_to(ca.vec(fzz - cfg.f_max * d) <= 0)
        opti.subject_to(ca.vec(fxx - cfg.friction * fzz) <= 0)
        opti.subject_to(ca.vec(-fxx - cfg.friction * fzz) <= 0)
        opti.subject_to(self.fixed * (q[:, 0] - self.q_start) == 0)
        opti.subject_to(self.fixed * (v[:, 0] - self.v_start) == 0)
        opti.subject_to((1 - self.fixed) * (v[bq:bq + 3, 0] - self.v_base0) == 0)
        # the first window's first step has no impulse: the simulation starts at the plan's joint rates
        opti.subject_to((1 - self.fixed) * (v[:, 1] - v[:, 0]) == 0)
        self.speed_reference, self.speed_weight = float(cfg.speed_reference), float(cfg.speed_weight)
        if self.speed_reference > 0.0:
            self.w_speed = opti.parameter(1, n + 1)  # per knot: solve() sets it from the command
            speed_cost = ca.sum2(self.w_speed * (v[bq, :] - self.v_cmd) ** 2)
            speed_res = ca.sqrt(self.w_speed) * (v[bq, :] - self.v_cmd)
        else:
            speed_cost = cfg.speed_weight * ca.sumsqr(v[bq, :] - self.v_cmd)
            speed_res = math.sqrt(cfg.speed_weight) * (v[bq, :] - self.v_cmd)
        # the cost as a sum of squares, |residuals|^2: a Gauss-Newton model of it (experiments/stack/real_time.py)
        self.cost_residuals = ca.vertcat(ca.vec(q[jq, :] - self.q_gen), ca.vec(speed_res),
                                         math.sqrt(cfg.force_weight) * ca.vec(f),
                                         math.sqrt(1e-6 / h) * ca.vec(v[:, 1:] - v[:, :-1]),
                                         math.sqrt(cfg.torque_weight) * ca.vec(resm[jq, :]),
                                         math.sqrt(cfg.force_rate_weight) * ca.vec(f[:, 1:] - f[:, :-1]))
        cost = (ca.sumsqr(q[jq, :] - self.q_gen)
                + speed_cost
                + cfg.force_weight * ca.sumsqr(f)
                + 1e-6 / h * ca.sumsqr(v[:, 1:] - v[:, :-1])
                + cfg.torque_weight * ca.sumsqr(resm[jq, :])
                + cfg.force_rate_weight * ca.sumsqr(f[:, 1:] - f[:, :-1]))
        opti.minimize(cost)
        opti.solver("ipopt", {"print_time": False, "expand": True},
                    {"print_level": 0, "sb": "yes", "max_iter": int(cfg.iterations), "tol": cfg.tolerance,
                     "acceptable_tol": 1e-4, "mu_strategy": "adaptive"})

    def solve(self, q_gen, v_cmd, down, floor, start, guess, v_base0, measured: bool = False):
        """One window: the generator's joints ``q_gen`` (n + 1, 12), the command (n + 1), the schedule ``down`` and
        floor (n + 1, 4), ``start`` ((q, v) or None: free but for the base's rates ``v_base0``), ``guess`` (q, v, f);
        ``measured``: ``start`` is a measured state (a receding window), so knot 0's foot and limit rows are dropped
        and a foot landing at knot 1 may move as far as the ground is from it (1 mm more), if that is more than the
        landing bound. Returns (q, v, f, status)."""
        self.set_window(q_gen, v_cmd, down, floor, start, guess, v_base0, measured)
        o = self.opti
        try:
            sol = o.solve()
            val, status = sol.value, sol.stats()["return_status"]
        except RuntimeError:
            val, status = o.debug.value, o.stats()["return_status"]
        return np.asarray(val(self.q)).T, np.asarray(val(self.v)).T, np.asarray(val(self.f)).T, status

    def set_window(self, q_gen, v_cmd, down, floor, start, guess, v_base0, measured: bool = False) -> None:
        """Set the window's parameters and initial guess (:meth:`solve`'s arguments) without solving."""
        o = self.opti
        o.set_value(self.q_gen, q_gen.T)
        o.set_value(self.v_cmd, v_cmd[None, :])
        if self.speed_reference > 0.0:
            o.set_value(self.w_speed, speed_weights(v_cmd, self.speed_weight, self.speed_reference)[None, :])
        o.set_value(self.down, down.T.astype(float))
        o.set_value(self.floor, floor.T)
        nq = self.q.shape[0]
        o.set_value(self.fixed, 0.0 if start is None else 1.0)
        measured = bool(measured and start is not None)
        o.set_value(self.measured, 1.0 if measured else 0.0)
        land0 = np.full(4, self.landing_step)
        if measured:
            gap = np.abs(np.asarray(self.feet(start[0])).reshape(2, 4)[1] - self.radius) + 1e-3
            land0 = np.maximum(land0, gap)
        o.set_value(self.land0, land0)
        o.set_value(self.q_start, np.zeros(nq) if start is None else start[0])
        o.set_value(self.v_start, np.zeros(nq) if start is None else start[1])
        o.set_value(self.v_base0, np.asarray(v_base0, dtype=float))
        o.set_initial(self.q, guess[0].T)
        o.set_initial(self.v, guess[1].T)
        o.set_initial(self.f, guess[2].T)


def optimise(traj, spec, plant, model, kinematic, cfg: DynamicPlanConfig, initial_speed: float = 0.0,
             log=None, ground_stiffness: float = 0.0) -> DynamicPlan:
    """The dynamic plan of the generator's ``traj`` over its whole length (module docstring), started from the
    kinematic plan ``kinematic`` (a :class:`~drake_gait.control.stack.ReferencePlan` of the same run);
    ``initial_speed`` the simulation's starting forward speed, m/s; ``log`` (a callable taking a line) hears of
    every window: its span, IPOPT's status, the wall time, its joints' deviation and speed; ``ground_stiffness``
    the plant's contact stiffness, N/m (used with ``cfg.compliant_ground``)."""
    from .planar_dynamics import build

    cfg.validate()
    pm = build(plant, model, spec)
    dt = float(traj.t[1] - traj.t[0])
    h = cfg.knot
    n_all = int(math.floor((len(traj.t) - 1) * dt / h + 1e-9))
    tk = h * np.arange(n_all + 1)
    idx = np.clip(np.round(tk / dt).astype(int), 0, len(traj.t) - 1)
    sign = np.asarray(spec.sign, dtype=float)
    stance = np.asarray(traj.stance, bool)[idx]
    q_gen = np.asarray(traj.q)[idx] * sign
    v_cmd = np.asarray(traj.command, dtype=float)[idx]
    floor = swing_floor(stance, cfg.clearance, cfg.landing_steps)
    pidx = np.clip(np.round(tk / kinematic.dt).astype(int), 0, len(kinematic.q) - 1)
    nq = pm.nq
    kin_q = np.zeros((n_all + 1, nq))
    kin_q[:, pm.base_start:pm.base_start + 3] = np.asarray(kinematic.trunk)[pidx]
    kin_q[:, pm.joint_starts] = np.asarray(kinematic.q)[pidx] * sign
    kin_v = np.gradient(kin_q, h, axis=0)
    n_win = max(1, min(int(round(cfg.window / h)), n_all))
    n_step = max(1, min(int(round(cfg.step / h)), n_win))
    prob = WindowProblem(pm, spec, cfg, n_win, ground_stiffness)
    Q = np.full((n_all + 1, nq), np.nan)
    V = np.full((n_all + 1, nq), np.nan)
    F = np.zeros((n_all + 1, 8))
    mg = spec.mass * 9.81
    not_solved: list[str] = []
    start = None
    a = 0
    t0 = time.perf_counter()
    while a < n_all:
        sl = np.clip(np.arange(a, a + n_win + 1), 0, n_all)  # past the run's end: its last knot repeated
        gq, gv = kin_q[sl].copy(), kin_v[sl].copy()
        known = ~np.isnan(Q[sl, 0])
        if known.any():  # the previous solution where it reaches, the kinematic plan moved on from it beyond
            last = np.flatnonzero(known)[-1]
            gq[:, pm.base_start] += Q[sl][last, pm.base_start] - gq[last, pm.base_start]
            gq[known], gv[known] = Q[sl][known], V[sl][known]
        st = stance[sl]
        gf = np.zeros((n_win + 1, 8))
        gf[:, 1::2] = st * (mg / np.maximum(1, st.sum(axis=1, keepdims=True)))
        gf[known] = F[sl][known]
        tw = time.perf_counter()
        q, v, f, status = prob.solve(q_gen[sl], v_cmd[sl], st, floor[sl], start, (gq, gv, gf),
                                     (initial_speed, 0.0, 0.0))
        if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            not_solved.append(f"{tk[a]:.2f} s ({status})")
        keep = n_step if a + n_win < n_all else n_all - a
        # knot 0's forces are free (it has no dynamics row): the previous window's stand at the shared knot
        Q[a:a + keep + 1], V[a:a + keep + 1], F[a + 1:a + keep + 1] = q[:keep + 1], v[:keep + 1], f[1:keep + 1]
        if log is not None:
            dev = float(np.sqrt(np.mean((q[:keep + 1, pm.joint_starts] - q_gen[sl][:keep + 1]) ** 2)))
            log(f"dynamic plan {tk[a]:5.2f}-{tk[min(a + n_win, n_all)]:5.2f} s: {status}, {time.perf_counter() - tw:.1f} s,"
                f" joints {dev:.3f} rad from the generator's, speed {np.mean(v[:keep + 1, pm.base_start]):.2f} for "
                f"{np.mean(v_cmd[sl][:keep + 1]):.2f} m/s")
        start = (q[keep], v[keep])
        a += keep
    tau = np.zeros((n_all + 1, 12))
    residual = 0.0
    for k in range(1, n_all + 1):
        res = np.asarray(prob.residual(Q[k], V[k], V[k - 1], F[k])).ravel()
        tau[k] = res[pm.joint_starts]
        residual = max(residual, float(np.abs(res[pm.base_start:pm.base_start + 3]).max()))
    return DynamicPlan(t=tk, q=Q, v=V, forces=F, tau=tau, stance=stance, q_generator=q_gen, command=v_cmd,
                       not_solved=not_solved, residual=residual, seconds=time.perf_counter() - t0)


def as_retarget(rt, traj, spec, dyn: DynamicPlan):
    """The retargeting result ``rt`` (a :class:`~drake_gait.control.retarget.RetargetResult` of the same run) with its
    joints and trunk replaced by the dynamic plan's, at the generator's samples (cubic between the knots; past the
    last knot, its motion continued)."""
    import casadi as ca

    t = np.asarray(traj.t, dtype=float)
    spline = ca.interpolant("plan", "bspline", [dyn.t.tolist()], dyn.q.ravel().tolist())  # cubic, not-a-knot
    q15 = np.asarray(spline(np.minimum(t, dyn.t[-1])[None, :])).T
    past = t > dyn.t[-1]
    q15[past] = dyn.q[-1] + (t[past, None] - dyn.t[-1]) * dyn.v[-1]
    return retarget_from_positions(rt, traj, spec, q15)


def retarget_from_positions(rt, traj, spec, q15: np.ndarray):
    """``rt`` with its joints and trunk replaced by ``q15`` (n, 15: the planar plant's positions at the generator's
    samples, base x, z, nose-up pitch then the joints in model convention); rates by central differences, feet by
    forward kinematics, footholds and clearance kept."""
    from .kinematics import foot_position
    from .retarget import RetargetResult, to_world

    dt = float(traj.t[1] - traj.t[0])
    sign = np.asarray(spec.sign, dtype=float)
    q_model = q15[:, 3:]
    bx, bz, bp = q15[:, 0] - q15[0, 0] + rt.body_x[0], q15[:, 1], q15[:, 2]
    feet = np.stack([foot_position(leg, q_model[:, 3 * i:3 * i + 3]) for i, leg in enumerate(spec.legs)], axis=1)
    qp = q_model * sign
    return RetargetResult(q=qp, qdot=np.gradient(qp, dt, axis=0), body_x=bx, body_z=bz, body_pitch=bp, feet=feet,
                          swing_clearance=rt.swing_clearance, body_xdot=np.gradient(bx, dt),
                          body_zdot=np.gradient(bz, dt), body_pitchdot=np.gradient(bp, dt),
                          feet_world=to_world(bx, bz, bp, feet), footholds=rt.footholds, stance_miss=rt.stance_miss)

__all__ = ["DynamicPlan", "DynamicPlanConfig", "WindowProblem", "as_retarget", "check_numbers", "optimise", "retarget_from_positions",
           "swing_floor", "swing_fraction"]
