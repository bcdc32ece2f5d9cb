"""Whole-body torque mode of the stance layer (beyond the paper).

The stance layer (:mod:`drake_gait.balance`) reshapes the paper's references so that the stance
feet move on the ground, and asks the stance feet for vertical forces through commanded
penetrations under eq 27's stiff PD. Stiff joints make the trunk ride rigidly on whichever feet the
kinematics press down; the force a foot gets is whatever the geometry gives it (experiments/locomotion/findings.md,
finding 17). In this mode the layer drives the actuation input instead of the plant's PD:

* every joint gets a joint impedance around the layer's references, **stiff in swing** (so the
  swing follows its path) and **soft in stance** (so a stance leg follows the trunk and the ground
  instead of fixing the trunk to the ground);
* each stance foot's vertical force from the layer's height/pitch load split becomes joint torques
  ``tau = -J^T f`` (the ground pushes the foot with ``f``, the joints balance it), so the split is
  a force actually applied, not a penetration hoped for; the layer's stance references then lie on
  the ground (no commanded penetration);
* the split gives the weight priority over the pitch moment (:func:`distribute`), and the swing
  legs' shoulder/hip torques, which push the trunk the other way, are handed to the split as a
  moment to cancel (``swing_moment_ff``);
* ``vertical_impedance`` < 1 takes that fraction of the stance impedance's world-vertical force at
  the foot away (its fore-aft force and paw moment stay), so the split's force alone presses the foot
  down (default 1: measured in experiments/locomotion/findings.md finding 19; the ramp scenario's walk/trot use 0.82);
* ``traction_moment`` > 0 makes that fraction of the pitch moment the vertical split leaves unmade
  (one foot down, or only a front or a hind pair) with fore-aft forces at the stance feet, each within
  ``traction_limit`` of its vertical force (default 0: finding 20);
* ``plan`` > 0 takes that fraction of each stance foot's vertical and fore-aft force from a stride
  plan (:mod:`drake_gait.stride_plan`): forces over the next ``plan_horizon`` seconds, on the contact
  schedule the generator's phases will follow, that keep the trunk's height and pitch near their
  targets, re-solved every ``plan_period`` (default 0: finding 21);
* the swing may end ``touchdown_depth`` below the ground (default 0: measured harmful with the stiff
  swing PD, experiments/locomotion/findings.md finding 18);
* ``paw_fold`` > 0 turns a swing leg's paw where its knee/elbow would pass the joint limit, so the
  foot stays on its path instead of being clipped toward the ground (default 0: finding 22);
* every value may follow a speed band (:class:`WholeBodyBand`: ``gains`` and ``joints`` at gallop speeds).

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads WholeBodyGains' field types.)

Everything the paper prescribes about timing is kept: each leg's phase (eqs 22-25), hence its
stance/swing flag, the footfall order of Table 2 and the duty factors of eqs 18-21.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .balance import GRAVITY, GainSchedule, StanceBand, StanceGains, StanceLayer, partial_gains
from .stride_plan import PlanWeights, StridePlanner, leg_schedule

#: damping (m^2) of the task-wrench inverse behind ``WholeBodyGains.vertical_impedance``
VERTICAL_DAMPING = 1.0e-4
#: the stride plan's largest vertical force per foot, in body weights
PLAN_MAX_WEIGHTS = 3.0
#: the plan's disturbance estimate is held within this fraction of the weight (force) and of the
#: weight times a body length (moment): a fall must not wind it up
PLAN_DISTURBANCE_LIMIT = 0.5
#: layout of the plan's discrete state: time to the next solve (s), the first knot's vertical and
#: fore-aft forces (N), the legs it has down, its prediction of (vz, omega) at the next solve, its
#: disturbance estimate (force N, moment N m), whether a prediction exists
PLAN_NEXT, PLAN_FZ, PLAN_FX, PLAN_DOWN = 0, slice(1, 5), slice(5, 9), slice(9, 13)
PLAN_PREDICTED, PLAN_DISTURBANCE, PLAN_VALID = slice(13, 15), slice(15, 17), 17
PLAN_STATE = 18


@dataclass
class WholeBodyGains:
    """Joint-level parameters of the torque mode (the scenario's ``controller: !WholeBody {joints: ...}``)."""

    #: swing legs' joint PD, N m/rad and N m s/rad (explicit at the plant step: kd dt / I << 2)
    kp_swing: float = 3000.0
    kd_swing: float = 40.0
    #: stance legs' joint PD, N m/rad and N m s/rad: hind legs, front legs
    kp_stance: float = 1000.0
    kd_stance: float = 30.0
    kp_stance_front: float = 1000.0
    kd_stance_front: float = 30.0
    #: fraction of the paw's turn that keeps a swing foot on its path where the knee/elbow would pass
    #: its joint limit (0: the limit clips the joint and the foot falls short of its path, at gallop
    #: speeds to the ground mid-swing)
    paw_fold: float = 0.0
    #: the swing's planned touchdown point lies this far below the ground, m
    touchdown_depth: float = 0.0
    #: fraction of the swing legs' reaction moment on the trunk the stance feet are asked to cancel
    swing_moment_ff: float = 0.0
    #: weight of the pitch moment against the even load share in :func:`distribute`, 1/m^2
    moment_weight: float = 1.0e3
    #: fraction of a stance leg's joint impedance that acts along the world vertical at its foot (1:
    #: all of it; 0: the foot's vertical force is the load split's alone, the impedance then acting
    #: only fore-aft and on the paw angle)
    vertical_impedance: float = 1.0
    #: fraction of the pitch moment the vertical load split leaves unmade (one foot down, or a
    #: front or hind pair) that the stance feet make with fore-aft forces below the COM: braking
    #: lowers the nose, pushing raises it (0: none)
    traction_moment: float = 0.0
    #: each stance foot's fore-aft force at most this fraction of its vertical force (keep it under
    #: the foot friction coefficient)
    traction_limit: float = 0.4
    #: fraction of each stance foot's vertical and fore-aft force taken from the stride plan
    #: (:mod:`drake_gait.stride_plan`) instead of the per-step split (0: no plan is made)
    plan: float = 0.0
    #: the plan's horizon and knot length, s (defaults: PlanWeights'), and how often it is re-solved, s
    plan_horizon: float = PlanWeights.horizon
    plan_dt: float = PlanWeights.dt
    plan_period: float = 0.01
    #: the plan's weights: trunk height (1/m^2), pitch (1/rad^2), their rates, and the forces' (1/N^2)
    plan_w_height: float = PlanWeights.w_height
    plan_w_pitch: float = PlanWeights.w_pitch
    plan_w_vz: float = PlanWeights.w_vz
    plan_w_rate: float = PlanWeights.w_rate
    plan_r_fz: float = PlanWeights.r_fz
    plan_r_fx: float = PlanWeights.r_fx
    #: the plan's friction budget |fx| <= plan_friction fz (keep it under the foot friction)
    plan_friction: float = PlanWeights.friction
    #: fraction of the last plan's prediction error taken into its disturbance estimate per solve
    #: (0: none; measured harmful on the ramp at 0.3, experiments/locomotion/findings.md finding 21)
    plan_disturbance: float = 0.0
    #: the plan's weight on the front joints' height above its target where a front foot is to be down,
    #: 1/m^2 (their reach: a nose-up trunk lifts them out of it; 0: none, finding 21)
    plan_w_reach: float = PlanWeights.w_reach

    def plan_weights(self) -> PlanWeights:
        """The stride plan's horizon and weights: each PlanWeights field from its ``plan_`` field here."""
        return PlanWeights(**{f.name: getattr(self, f"plan_{f.name}") for f in dataclasses.fields(PlanWeights)})

    def validate(self) -> None:
        for name in (f.name for f in dataclasses.fields(self)):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f"WholeBodyGains.{name} = {value!r} must be a finite number >= 0")
        if self.vertical_impedance > 1.0:
            raise ValueError(f"WholeBodyGains.vertical_impedance = {self.vertical_impedance!r} must be in [0, 1] (a fraction "
                             "of the stance impedance's vertical force)")
        if self.traction_moment > 1.0:
            raise ValueError(f"WholeBodyGains.traction_moment = {self.traction_moment!r} must be in [0, 1] (a fraction "
                             "of the pitch moment the vertical split leaves unmade)")
        for name in ("plan", "plan_disturbance", "paw_fold"):
            if getattr(self, name) > 1.0:
                raise ValueError(f"WholeBodyGains.{name} = {getattr(self, name)!r} must be in [0, 1] (a fraction)")
        for name in ("plan_dt", "plan_period"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"WholeBodyGains.{name} = {getattr(self, name)!r} must be > 0 s")
        if self.plan_horizon < self.plan_dt:
            raise ValueError(f"WholeBodyGains.plan_horizon = {self.plan_horizon!r} must be at least plan_dt = "
                             f"{self.plan_dt!r} s (one knot)")


#: the joint-level gains a :class:`WholeBodyBand` sets (None: the base value)
WholeBodyBandGains = partial_gains(WholeBodyGains, "WholeBodyBandGains",
                                   "WholeBodyGains' fields a speed band sets (None: the base value).")


@dataclass
class WholeBodyBand(StanceBand):
    """A :class:`~drake_gait.balance.StanceBand` of the torque mode: its stance ``gains`` and its joint-level
    gains ``joints`` are reached on the same schedule."""

    joints: WholeBodyBandGains = dataclasses.field(default_factory=WholeBodyBandGains)

    def whole_body(self, base: WholeBodyGains) -> WholeBodyGains | None:
        """``base`` with this band's joint-level values in place; None when it sets none."""
        values = {f.name: float(getattr(self.joints, f.name)) for f in dataclasses.fields(self.joints)
                  if getattr(self.joints, f.name) is not None}
        return dataclasses.replace(base, **values) if values else None


def distribute(x_feet, w, fz, my, f_min, moment_weight: float = 1.0e3) -> np.ndarray:
    """Vertical forces of the stance feet: ``sum F = fz`` exactly (the weight first), the moment
    ``sum F x = my`` as closely as ``moment_weight`` asks, each ``F_i`` near its share
    ``fz w_i / sum w`` in proportion to its weight ``w_i`` in (0, 1] (a foot that has just landed or
    is about to lift takes little), and each ``F_i`` at least its floor ``f_min`` (scalar or per foot).

    Minimises ``sum (F_i - share_i)^2 / w_i + moment_weight (sum x_i F_i - my)^2`` subject to the sum,
    by active sets: the foot lowest below its floor is held there and the rest re-solved. If the
    floors alone exceed ``fz``, ``fz`` is shared by weight.
    """
    x_feet = np.asarray(x_feet, dtype=float)
    w = np.asarray(w, dtype=float)
    n = len(w)
    floor = np.broadcast_to(np.asarray(f_min, dtype=float), (n,)).copy()
    share = fz * w / w.sum()
    if floor.sum() >= fz:
        return share
    f = floor.copy()
    free = np.ones(n, bool)
    while free.any():
        k = np.flatnonzero(free)
        rest = fz - f[~free].sum()
        m_rest = my - float(x_feet[~free] @ f[~free])
        xs = x_feet[k]
        # KKT of min sum (F - share)^2 / w + rho (x.F - m)^2  s.t.  sum F = rest
        a = np.zeros((len(k) + 1, len(k) + 1))
        a[:-1, :-1] = np.diag(1.0 / w[k]) + moment_weight * np.outer(xs, xs)
        a[:-1, -1] = 1.0
        a[-1, :-1] = 1.0
        rhs = np.concatenate([share[k] / w[k] + moment_weight * m_rest * xs, [rest]])
        sol = np.linalg.solve(a, rhs)[:-1]
        gap = sol - floor[k]
        if (gap >= 0.0).all():
            f[k] = sol
            break
        free[k[np.argmin(gap)]] = False
    return f


class WholeBodyController(StanceLayer):
    """The stance layer in torque mode (see the module docstring).

    .. pydrake_system::

        name: WholeBodyController
        input_ports:
        - q_desired
        - qdot_desired
        - stance
        - leg_phases
        - speed
        - plant_state
        output_ports:
        - desired_state
        - forces
        - actuation

    Ports: those of :class:`~drake_gait.balance.StanceLayer` plus the state output ``actuation``
    (12, N m, the robot's joint order), which drives the plant's actuation input (the plant then has no
    PD of its own; ``build_closed_loop`` puts a Saturation at the effort limits in between).
    ``desired_state`` stays the layer's references (the impedances' set points), ``forces`` the
    vertical force asked of each foot (N). One periodic unrestricted update per plant step computes
    all three from the plant state at that step, so the plant's step at ``t_k`` uses torques of
    ``t_k``. ``band`` (:class:`WholeBodyBand`, default none) holds the stance and joint-level values the
    gains move to with the commanded speed. ``pitch_inertia`` (kg m^2,
    about the COM) is the stride plan's; by default the robot spec's.
    """

    def __init__(self, plant, model, gains: StanceGains | None = None, whole_body: WholeBodyGains | None = None,
                 band: WholeBodyBand | None = None, pitch_inertia: float | None = None, **kwargs):
        band = band or WholeBodyBand()
        super().__init__(plant, model, gains or StanceGains(), band=band, **kwargs)
        self._wb = whole_body or WholeBodyGains()
        self._wb.validate()
        fast = band.whole_body(self._wb)
        if fast is not None:
            fast.validate()
        self._wb_schedule = GainSchedule(self._wb, fast, band.blend)
        self._tau = self.DeclareDiscreteState(12)
        self.DeclareStateOutputPort("actuation", self._tau)
        # the stride plan's state (PLAN_* above)
        self._plan = self.DeclareDiscreteState(PLAN_STATE)
        self._inertia = float(pitch_inertia if pitch_inertia is not None else self._robot.pitch_inertia)
        self._planner = StridePlanner(self._mass, self._inertia)

    @property
    def whole_body(self) -> WholeBodyGains:
        return self._wb

    def whole_body_at(self, v: float) -> WholeBodyGains:
        """The joint-level gains at commanded speed ``v`` (m/s), on the stance gains' gallop schedule."""
        return self._wb_schedule.at(v)

    def _penetration(self, force, g):
        return 0.0  # the force is applied as a torque: the stance references lie on the ground

    def _load_split(self, x_feet, w, fz, my, f_min, v):
        return distribute(x_feet, w, fz, my, f_min, self.whole_body_at(v).moment_weight)

    def _fore_aft(self, x_feet, w, f_vertical, my, height, v):
        wb = self.whole_body_at(v)
        if wb.traction_moment <= 0.0 or height <= 0.0:
            return np.zeros(len(w))
        # a fore-aft force F_x at a foot on the ground makes height * F_x (nose up positive) about
        # the COM; the least-squares share in proportion to the feet's weights, each within its
        # friction budget (the force ratio left to the ground, not to the stance impedance)
        residual = wb.traction_moment * (my - float(np.dot(x_feet, f_vertical)))
        fx = residual * w / (height * w.sum())
        cap = wb.traction_limit * np.maximum(f_vertical, 0.0)
        return np.clip(fx, -cap, cap)

    def _touchdown_depth(self, v):
        return self.whole_body_at(v).touchdown_depth

    def _paw_fold(self, v):
        return self.whole_body_at(v).paw_fold

    def torques(self, desired_state, forces, stance, x_state, v: float = 0.0, traction=None) -> np.ndarray:
        """Joint torques (12): the per-phase joint impedance about ``desired_state`` plus, on each
        stance leg, ``-J^T f`` for its foot's vertical force ``f`` (world) and fore-aft force
        ``traction`` (world x, default none); gains at speed ``v`` (m/s)."""
        wb = self.whole_body_at(v)
        q, qd = x_state[self._jq], x_state[self._jv]
        th = x_state[self._base_q + 2]
        c, s = math.cos(th), math.sin(th)
        st = np.asarray(stance) > 0.5
        front = np.array(self._front)
        kp = np.repeat(np.where(st, np.where(front, wb.kp_stance_front, wb.kp_stance), wb.kp_swing), 3)
        kd = np.repeat(np.where(st, np.where(front, wb.kd_stance_front, wb.kd_stance), wb.kd_swing), 3)
        tau = kp * (desired_state[:12] - q) + kd * (desired_state[12:] - qd)
        for i in np.flatnonzero(st):
            l1, l2, l3 = self._lengths[i]
            j = slice(3 * i, 3 * i + 3)
            a = np.cumsum(q[j])
            cx = np.array([l1, l2, l3]) * np.cos(a)
            sz = np.array([l1, l2, l3]) * np.sin(a)
            # trunk-frame foot Jacobian of balance._fk: x = -sum l sin a, z = -sum l cos a
            jx = -np.cumsum(cx[::-1])[::-1]
            jz = np.cumsum(sz[::-1])[::-1]
            if wb.vertical_impedance < 1.0:
                # the impedance's torques as a task wrench (world x force, world z force, paw moment);
                # the damping keeps it bounded at a straight leg, where the vertical is stiff anyway
                jt = np.vstack([c * jx - s * jz, s * jx + c * jz, np.ones(3)])
                wrench = np.linalg.solve(jt @ jt.T + VERTICAL_DAMPING * np.eye(3), jt @ tau[j])
                tau[j] -= (1.0 - wb.vertical_impedance) * wrench[1] * jt[1]
            # the world-vertical force in the trunk frame (world = R(theta) trunk)
            tau[j] -= jx * (s * forces[i]) + jz * (c * forces[i])
            if traction is not None and traction[i] != 0.0:
                tau[j] -= (c * jx - s * jz) * traction[i]
        return tau

    def advance_plan(self, plan, wb: WholeBodyGains, v: float, phases, stance, x_state, swing_moment: float = 0.0):
        """One plant step of the stride plan: returns its new state (PLAN_STATE), re-solved if due
        (``plan[PLAN_NEXT]``, the time to the next solve, has run out). ``swing_moment`` (N m, nose up) is the
        swing legs' reaction moment on the trunk, known to the plan as a disturbance."""
        plan = np.array(plan, dtype=float)
        plan[PLAN_NEXT] -= self._dt
        if plan[PLAN_NEXT] > 1e-9:
            return plan
        g = self.gains_at(v)
        bq, bv = self._base_q, self._base_v
        z, th = float(x_state[bq + 1]), float(x_state[bq + 2])
        vz, om = float(x_state[bv + 1]), float(x_state[bv + 2])
        weight = self._mass * GRAVITY
        if plan[PLAN_VALID] > 0.5 and wb.plan_disturbance > 0.0:
            # offset-free: what the model missed over the last period (the stance impedances' forces,
            # the plan's blend with the split) is taken as a disturbance held over the next horizon
            err = np.array([self._mass, self._inertia]) * (np.array([vz, om]) - plan[PLAN_PREDICTED]) / wb.plan_period
            plan[PLAN_DISTURBANCE] += wb.plan_disturbance * err
            limit = PLAN_DISTURBANCE_LIMIT * weight * np.array([1.0, self._robot.body_length])
            plan[PLAN_DISTURBANCE] = np.clip(plan[PLAN_DISTURBANCE], -limit, limit)
        weights = wb.plan_weights()
        n_k = max(1, int(round(weights.horizon / weights.dt)))
        times = weights.dt * np.arange(n_k)
        sched, sigma = leg_schedule(phases, v / self._params.stance_stride, 1.0 / self._params.swing_time, times)
        sched[0] = stance
        sigma[0] = np.where(stance, np.clip(np.asarray(phases, dtype=float) / math.pi, 0.0, 1.0), 0.0)
        levers = self._levers(sigma, math.cos(th), self.sweep_at(v), self._centres(g))
        w = self._load_weights(sched, sigma, g)
        share = weight * w / np.maximum(w.sum(axis=1, keepdims=True), 1e-9)
        height = z + self._com_x * math.sin(th)
        d_force, d_moment = plan[PLAN_DISTURBANCE]
        disturbance = (d_force, d_moment + swing_moment)
        fz, fx, _ = self._planner.solve((z, th, vz, om), g.height, sched, levers, height, share, self._floors(g),
                                        PLAN_MAX_WEIGHTS * weight, weights, disturbance,
                                        (sched[:, self._front].any(axis=1), self._robot.body_length / 2.0 - self._com_x),
                                        theta_ref=g.pitch)
        plan[PLAN_FZ], plan[PLAN_FX], plan[PLAN_DOWN] = fz[0], fx[0], sched[0]
        # the state the plan expects at the next solve, its first knot's forces held until then
        pred = self._planner.predict((z, th, vz, om), fz[:1], fx[:1], levers[:1], height, wb.plan_period, disturbance)
        plan[PLAN_PREDICTED] = pred[0, 2:]
        plan[PLAN_VALID] = 1.0
        plan[PLAN_NEXT] = wb.plan_period
        return plan

    def _update(self, context, state):
        ev = {k: p.Eval(context) for k, p in self._u.items()}
        mem = context.get_discrete_state(self._mem).get_value()
        # a joint torque tau on a leg (about the model's +y) is -tau on the trunk: +tau in the
        # planar joint's pitch sense (nose up positive); the last step's torques stand in
        tau_prev = context.get_discrete_state(self._tau).get_value()
        swing_moment = float(sum(tau_prev[3 * i] for i in range(4) if ev["stance"][i] <= 0.5))
        v = float(ev["speed"][0])
        wb = self.whole_body_at(v)
        traction = np.empty(4)
        out, forces, mem = self.compute(ev["q_desired"], ev["qdot_desired"], ev["stance"], ev["leg_phases"], v,
                                        ev["plant_state"], mem, wb.swing_moment_ff * swing_moment, traction)
        st = np.asarray(ev["stance"]) > 0.5
        plan = context.get_discrete_state(self._plan).get_value()
        if wb.plan > 0.0:
            plan = self.advance_plan(plan, wb, v, ev["leg_phases"], st, ev["plant_state"], swing_moment)
            use = st & (plan[PLAN_DOWN] > 0.5)
            forces[use] += wb.plan * (plan[PLAN_FZ][use] - forces[use])
            traction[use] += wb.plan * (plan[PLAN_FX][use] - traction[use])
        elif plan[PLAN_VALID] > 0.0:
            plan = np.zeros(PLAN_STATE)  # switched off: the next plan starts afresh
        state.get_mutable_discrete_state(self._plan).set_value(plan)
        state.get_mutable_discrete_state(self._tau).set_value(self.torques(out, forces, ev["stance"],
                                                                          ev["plant_state"], v, traction))
        state.get_mutable_discrete_state(self._out).set_value(out)
        state.get_mutable_discrete_state(self._forces).set_value(forces)
        state.get_mutable_discrete_state(self._mem).set_value(mem)


__all__ = ["WholeBodyBand", "WholeBodyBandGains", "WholeBodyGains", "WholeBodyController", "distribute"]
