"""Stance layer: a small balance layer beyond the paper, between the generator and the plant.

The paper's joint references, on Table 3's legs, do not keep the stance feet on a line nor sweep
them at one speed (experiments/locomotion/findings.md, findings 2-3); under eq 27's stiff PD the robot vaults from
foot to foot. This layer keeps what the paper prescribes about *timing* (every leg's phase, its
stance/swing flag, hence the footfall order and the duty factor) and the paw angle, and replaces
the stance references by foot positions that are consistent with flat ground:

* **Stance** (desired stance flag set): planar inverse kinematics (upper two segments, the paw at
  the paper's absolute paw angle) puts the foot on the ground line *given the measured trunk pose*,
  sweeping backward relative to its shoulder/hip linearly in the stance phase from ``+sweep/2`` to
  ``-sweep/2`` (the same for all legs, so no foot has to slip). The trunk then moves at
  ``sweep / T_st = (sweep / stance_stride) * v``: the stride geometry of these legs, not the dog's.
  At gallop speeds the sweep shrinks (a :class:`StanceBand`'s ``sweep``): where one foot or
  none is down, feet nearer their joints pitch the trunk less (the ramp then no longer falls).
  The foot is commanded ``delta_i`` *below* the ground: with stiff joints a commanded penetration
  is a commanded force (``F_i ~ k_eff * delta_i``), so the layer is a virtual-force controller on
  stiff joints. The forces come from a weighted least-norm split of a trunk height PD (plus the
  weight) and a trunk pitch PID over the stance feet, ramped in after touchdown and out before
  lift-off, each at least ``min_force``. The leg is sized for a joint height blended between the
  target and the measured one (``hold_*``); its rate references ask for zero trunk height and pitch
  rate (``damp_*``: eq 27's large Kd then damps the trunk).
* **Swing**: the paper's joint references (the basis functions), with the foot path corrected
  linearly over the swing from where the foot actually lifted off to the planned touchdown point
  (``+sweep/2`` ahead of the joint, on the ground), and a minimum ground clearance enforced in the
  world (the measured trunk pose) except near touchdown.
* Eq 27's Kd/Kp = 0.17 s closes a position error slowly, so every rate reference also asks to
  close the leg's tracking error (``catch_up``, ``catch_up_stance``, 1/s).

experiments/locomotion/findings.md (finding 15) gives each choice with the numbers before and after.

Options beyond those (findings 17-18; off by default): a landing blend at the end of the paper's
swing (``landing``: the swing meets the ground at rest in the world) and gallop-speed gains
(a :class:`StanceBand`, blended in linearly in the commanded speed, :func:`blend_gains`).
:class:`drake_gait.whole_body.WholeBodyController` is this layer in torque mode; it overrides the
load split (``_load_split``) and the touchdown depth.

One Python callback per plant step (a periodic unrestricted update); the output is a state output
port, so evaluating it runs no Python. Planar base only (the law reads the planar joint).
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem

from .core.equations import CompiledParams, basis, scaling_factors
from .core.params import GaitParams
from .joint_map import JointMap
from .robots import QuadrupedSpec, table3

GRAVITY = 9.81
#: fraction of stance over which a touchdown's fore-aft error is blended out
TOUCHDOWN_BLEND = 0.25
#: |sin| of the knee/elbow angle below which the rate solution is bounded
SINGULAR = 0.25
#: bound on the layer's joint rate references, rad/s (an out-of-reach target must not fling a leg)
MAX_RATE = 20.0
#: the layer's joint targets stay this far inside the model's joint limits, rad (a target beyond
#: a limit meets SAP's limit constraint, which kicks the robot)
LIMIT_MARGIN = 0.02


def joint_limits(robot: QuadrupedSpec) -> np.ndarray:
    """(12, 2): each joint's (lower, upper) target bound, model convention, rad: the robot's limits less
    LIMIT_MARGIN, in the robot's joint order."""
    return np.column_stack([robot.lower, robot.upper]) + np.array([LIMIT_MARGIN, -LIMIT_MARGIN])


@dataclass
class StanceGains:
    """Parameters of the stance layer below its speed bands (:class:`StanceBand`; the scenario's
    ``controller: !StanceLayer {gains: ...}`` or ``!WholeBody``)."""

    #: trunk-frame height target above the ground, m
    height: float = 0.44
    #: fore-aft sweep of every stance foot relative to its joint, m (the largest the legs reach)
    sweep: float = 0.42
    #: the sweeps' centres move toward the COM by this much (front back, hind forward), m
    shift: float = 0.0
    #: the hind feet's share of that shift (1: the same as the front feet's; less keeps a lone hind
    #: foot's lever behind the COM, which pitches the nose down: experiments/locomotion/findings.md finding 22)
    shift_hind: float = 1.0
    #: minimum swing-foot clearance above the ground, m
    clearance: float = 0.04
    #: trunk height PD: N/m and N s/m
    kz: float = 4000.0
    dz: float = 600.0
    #: trunk pitch PID: N m/rad, N m s/rad (and ipitch below)
    kpitch: float = 1500.0
    dpitch: float = 200.0
    #: the trunk pitch the PID holds and the stance legs are sized for, rad, nose up positive (0:
    #: level; experiments/locomotion/findings.md finding 22)
    pitch: float = 0.0
    #: effective stiffness that turns a foot force into its commanded penetration, N/m
    k_eff: float = 3.0e4
    #: fraction of stance over which a foot's load ramps in after touchdown / out before lift-off
    ramp_in: float = 0.08
    ramp_out: float = 0.12
    #: load a stance foot keeps at its ends (so the contact sensor sees it down until lift-off), N
    min_force: float = 40.0
    #: the front feet's floor instead, N (at 40 N they are commanded only ~1.3 mm into the ground;
    #: a higher floor presses them deeper but pitches the trunk nose-up: finding 17)
    min_force_front: float = 40.0
    #: how much the stance legs hold the target height / level pitch kinematically (1) rather than
    #: follow the measured trunk (0)
    hold_height: float = 0.1
    hold_pitch: float = 0.3
    #: the front legs' pitch hold instead of hold_pitch (see compute)
    hold_pitch_front: float = 0.3
    #: how much the stance legs' rate references ask for zero trunk height / pitch rate (1: the
    #: joint dampers resist trunk motion) rather than follow the measured rates (0)
    damp_height: float = 1.0
    damp_pitch: float = 1.0
    #: swing legs: rate reference added per rad of tracking error, 1/s
    catch_up: float = 30.0
    catch_up_stance: float = 10.0
    #: integral gain of the pitch loop, N m/(rad s) (a steady pitch torque: propulsion below the COM)
    ipitch: float = 8000.0
    #: a stance foot's load is capped at min_force + ramp weight * landing_cap * weight (0: no cap)
    landing_cap: float = 0.0
    #: the swing: fraction of it over which it blends into a landing path that meets the
    #: ground at rest in the world (0: none), and the landing path's height above the ground at the
    #: blend's start, m
    landing: float = 0.0
    landing_height: float = 0.03

    def validate(self, where: str = "StanceGains") -> None:
        """Raise ValueError ``"<where>.<field> = <value> must ..."`` for the first value out of its range."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            # every value is a finite number; all but the sweep-centre shift and the pitch target are >= 0
            signed = f.name in ("shift", "pitch")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or (value < 0.0 and not signed):
                raise ValueError(f"{where}.{f.name} = {value!r} must be a finite number" + ("" if signed else " >= 0"))
        if abs(self.pitch) > 0.3:
            raise ValueError(f"{where}.pitch = {self.pitch!r} must be within +-0.3 rad (the fall criterion's 0.7 rad "
                             "less the gait's own pitching)")
        for name in ("height", "sweep"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{where}.{name} = {getattr(self, name)!r} must be > 0 m")
        if not 0.0 <= self.landing < 1.0:
            raise ValueError(f"{where}.landing = {self.landing!r} must be in [0, 1) (a fraction of the swing)")


def partial_gains(cls, name: str, doc: str):
    """A dataclass named ``name`` with every field of the dataclass ``cls`` as ``float | None``, default
    None (left out): the values a speed band changes, the others staying the base gains'."""
    return dataclasses.make_dataclass(name, [(f.name, float | None, dataclasses.field(default=None))
                                             for f in dataclasses.fields(cls)],
                                      namespace={"__doc__": doc, "__module__": __name__})


#: the stance gains a :class:`StanceBand` sets (None: the base value)
StanceBandGains = partial_gains(StanceGains, "StanceBandGains", "StanceGains' fields a speed band sets (None: the base value).")


def _given(partial) -> dict[str, float]:
    return {f.name: float(getattr(partial, f.name)) for f in dataclasses.fields(partial) if getattr(partial, f.name) is not None}


@dataclass
class StanceBand:
    """A speed band: above the commanded speed ``start`` (m/s) the stance gains move linearly in the speed
    from the base gains to these, reached at ``full`` and kept above it. A value left out (None) stays the
    base's. The band's ``sweep`` moves the stance sweep on the same schedule (left out: one sweep at
    every speed)."""

    start: float = 2.8
    full: float = 3.2
    gains: StanceBandGains = dataclasses.field(default_factory=StanceBandGains)

    def blend(self, v: float) -> float:
        """0 below ``start``, 1 above ``full``, linear in the commanded speed ``v`` between."""
        span = max(self.full - self.start, 1e-9)
        return min(max((v - self.start) / span, 0.0), 1.0)

    def stance(self, base: StanceGains) -> StanceGains | None:
        """``base`` with this band's values in place, the sweep excepted (it has its own schedule,
        :meth:`sweep_at`); None when the band sets nothing but the sweep."""
        values = _given(self.gains)
        values.pop("sweep", None)
        return dataclasses.replace(base, **values) if values else None

    def sweep_at(self, base: StanceGains, v: float) -> float:
        """The stance sweep (m) at commanded speed ``v`` (m/s) with ``base``'s sweep below the band."""
        fast = self.gains.sweep
        if fast is None or fast <= 0.0:
            return base.sweep
        return base.sweep + self.blend(v) * (fast - base.sweep)

    def validate(self, base: StanceGains, where: str = "StanceBand") -> None:
        """The band's speeds in order, its values (with ``base``'s in the rest) in StanceGains' ranges."""
        if not self.full > self.start:
            raise ValueError(f"{where}.full = {self.full!r} must be > {where}.start = {self.start!r} (m/s)")
        dataclasses.replace(base, **_given(self.gains)).validate(f"{where}.gains")


def default_stance_bands() -> list[StanceBand]:
    """The stance layer's default bands: the sweep shortens from 0.42 to 0.34 m between 2.8 and 3.2 m/s
    (experiments/locomotion/findings.md, finding 17: the paper ramp then runs its 20 s without a fall)."""
    return [StanceBand(start=2.8, full=3.2, gains=StanceBandGains(sweep=0.34))]


def blend_gains(slow, fast, u: float):
    """The dataclass ``slow`` with every float field moved a fraction ``u`` toward ``fast``'s."""
    if fast is None or u <= 0.0:
        return slow
    if u >= 1.0:
        return fast
    out = {}
    for f in dataclasses.fields(slow):
        a, b = getattr(slow, f.name), getattr(fast, f.name)
        # (equal values stay exactly as they are, infinities included: inf + u (inf - inf) would be nan)
        out[f.name] = a + u * (b - a) if isinstance(a, float) and isinstance(b, float) and a != b else a
    return type(slow)(**out)


class GainSchedule:
    """``slow`` below the gallop, ``fast`` above, blended between (``blend(v)`` in [0, 1]). The blend
    of the last fraction asked for is kept: the layer asks several times per plant step."""

    def __init__(self, slow, fast, blend):
        self.slow, self.fast, self._blend = slow, fast, blend
        self._last = (0.0, slow)

    def at(self, v: float):
        u = self._blend(v) if self.fast is not None else 0.0
        if u != self._last[0]:
            self._last = (u, blend_gains(self.slow, self.fast, u))
        return self._last[1]


def _fk(q1, q2, q3, lengths):
    """Foot (x, z) relative to its joint in the trunk frame, from model angles."""
    l1, l2, l3 = lengths
    a1 = q1
    a2 = a1 + q2
    a3 = a2 + q3
    return (-(l1 * math.sin(a1) + l2 * math.sin(a2) + l3 * math.sin(a3)),
            -(l1 * math.cos(a1) + l2 * math.cos(a2) + l3 * math.cos(a3)))


def _ik(x, z, a3, lengths, front: bool):
    """Model angles (q1, q2, q3) that put the foot at (x, z) (trunk frame, relative to the joint)
    with absolute paw angle ``a3``. The branch is the anatomical one: the front leg's elbow points
    back, the hind leg's knee forward. Out-of-reach targets are pulled onto the reachable ring."""
    l1, l2, l3 = lengths
    b3 = -a3  # forward-positive absolute angles: a point at -L z goes to (L sin b, -L cos b)
    wx, wz = x - l3 * math.sin(b3), z + l3 * math.cos(b3)
    d = math.hypot(wx, wz)
    d_lo, d_hi = abs(l1 - l2) + 0.02, 0.995 * (l1 + l2)
    if d > d_hi or d < d_lo:
        k = (d_hi if d > d_hi else d_lo) / max(d, 1e-9)
        wx, wz, d = wx * k, wz * k, d * k
    gamma = math.atan2(wx, -wz)
    alpha = math.acos(max(-1.0, min(1.0, (l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d))))
    b1 = gamma - alpha if front else gamma + alpha
    ex, ez = l1 * math.sin(b1), -l1 * math.cos(b1)
    b2 = math.atan2(wx - ex, -(wz - ez))
    return -b1, -(b2 - b1), -(b3 - b2), (b1, b2, b3)


def _fold_paw(x, z, a3, lengths, q2_bound: float):
    """The absolute paw angle, nearest ``a3``, at which the foot reaches (x, z) (trunk frame, relative
    to the joint) with the knee/elbow angle at ``q2_bound`` (model rad): the paw turns so that the
    hock/wrist lies as far from the joint as that joint angle allows. None where no paw angle does."""
    l1, l2, l3 = lengths
    d_req = math.sqrt(max(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * math.cos(q2_bound), 0.0))
    r = math.hypot(x, z)
    if r < 1e-9:
        return None
    # |foot - l3 (sin b, -cos b)| = d_req  <=>  x sin b - z cos b = r sin(b - phi) = k
    k = (r * r + l3 * l3 - d_req * d_req) / (2.0 * l3 * r)
    if abs(k) > 1.0:
        return None
    phi = math.atan2(z, x)
    b3 = -a3
    best = None
    for b in (phi + math.asin(k), phi + math.pi - math.asin(k)):
        diff = math.remainder(b - b3, 2.0 * math.pi)
        if best is None or abs(diff) < abs(best):
            best = diff
    return -(b3 + best)


def _rates(rdx, rdz, b, b3dot, lengths):
    """Model joint rates for a trunk-frame foot velocity, the paw's absolute rate given."""
    l1, l2, l3 = lengths
    b1, b2, b3 = b
    vx = rdx - l3 * math.cos(b3) * b3dot
    vz = rdz - l3 * math.sin(b3) * b3dot
    # near a straight knee/elbow the rates of a given foot velocity blow up; bounded there
    det = l1 * l2 * math.sin(b2 - b1)
    if abs(det) < SINGULAR * l1 * l2:
        det = math.copysign(SINGULAR * l1 * l2, det if det != 0.0 else 1.0)
    b1dot = (vx * l2 * math.sin(b2) - vz * l2 * math.cos(b2)) / det
    b2dot = (l1 * math.cos(b1) * vz - l1 * math.sin(b1) * vx) / det
    return -b1dot, -(b2dot - b1dot), -(b3dot - b2dot)


def _clearance(u, height):
    """Minimum swing-foot height above the ground over swing progress u, and its u-derivative:
    rises over the first quarter, falls to zero over the last (the foot lands at u = 1)."""
    if u < 0.25:
        return height * math.sin(2.0 * math.pi * u), 2.0 * math.pi * height * math.cos(2.0 * math.pi * u)
    if u > 0.75:
        return height * math.sin(2.0 * math.pi * (1.0 - u)), -2.0 * math.pi * height * math.cos(2.0 * math.pi * (1.0 - u))
    return height, 0.0


def _smoothstep(u):
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u)


class StanceLayer(LeafSystem):
    """Ground-consistent stance and clearance-enforcing swing on top of the paper's references.

    Inputs: ``q_desired``, ``qdot_desired`` (12, paper convention), ``stance`` (4), ``leg_phases``
    (4, rad), ``speed`` (1, the speed the generator used, m/s), ``plant_state`` (the plant's
    multibody state). Output: ``desired_state`` (24, model coordinates, the plant's
    desired-state layout). State output ``forces`` (4): the vertical force asked of each foot, N.
    ``robot`` (default :func:`~drake_gait.robots.table3`) gives the legs, joints, limits, foot, base
    joint, mass and centre of mass (``mass`` / ``com_x`` override the last two). ``band`` (default:
    none, one set of gains and one sweep at every speed) is the speed band the gains and the sweep
    move to.
    """

    def __init__(self, plant, model, gains: StanceGains | None = None, params: GaitParams | None = None,
                 joint_map: JointMap | None = None, time_step: float = 0.001, mass: float | None = None,
                 com_x: float | None = None, band: StanceBand | None = None, robot: QuadrupedSpec | None = None):
        super().__init__()
        self._robot = robot = robot or table3()
        self._g = gains or StanceGains()
        # the band's gains are reached on its schedule; the sweep has its own (StanceBand.sweep_at), the
        # sweep centres follow the blended shift
        self._band = band or StanceBand(gains=StanceBandGains())
        self._schedule = GainSchedule(self._g, self._band.stance(self._g), self._band.blend)
        self._params = params or GaitParams()
        self._c = CompiledParams.build(self._params)
        self._map = joint_map or JointMap(sign=robot.sign)
        base = plant.GetJointByName(robot.base_joint, model)
        nq = plant.num_positions()
        self._base_q = base.position_start()
        self._base_v = nq + base.velocity_start()
        joints = [plant.GetJointByName(n, model) for n in robot.joint_names]
        self._jq = np.array([j.position_start() for j in joints])
        self._jv = np.array([nq + j.velocity_start() for j in joints])
        self._mass = float(mass if mass is not None else robot.mass)
        self._com_x = float(com_x if com_x is not None else robot.com_x)
        self._lengths = [leg.segments for leg in robot.legs]
        self._front = [leg.front for leg in robot.legs]
        self._joint_x = [leg.hip_x for leg in robot.legs]
        self._foot_radius = robot.foot_radius
        self._dt = time_step
        self._limits = joint_limits(robot)
        self._u = {name: self.DeclareVectorInputPort(name, size) for name, size in
                   (("q_desired", 12), ("qdot_desired", 12), ("stance", 4), ("leg_phases", 4), ("speed", 1))}
        self._u["plant_state"] = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self._out = self.DeclareDiscreteState(24)
        self._forces = self.DeclareDiscreteState(4)
        # per leg: last stance flag (NaN: none seen yet), touchdown x error (m), lift-off foot
        # error (x, z) relative to the paper's swing path in the trunk frame (m), last phase (rad);
        # then the pitch integral (rad s)
        self._mem = self.DeclareDiscreteState(np.concatenate([np.full(4, np.nan), np.zeros(12), np.full(4, np.nan),
                                                              [0.0]]))
        self.DeclareStateOutputPort("desired_state", self._out)
        self.DeclareStateOutputPort("forces", self._forces)
        self.DeclarePeriodicUnrestrictedUpdateEvent(time_step, 0.0, self._update)

    @property
    def gains(self) -> StanceGains:
        return self._g

    # -- pieces ------------------------------------------------------------------------------

    def _td_reference(self, v: float) -> np.ndarray:
        """The paper's joint angles (model convention) at touchdown (phi = 0) for speed v."""
        s_f, s_h = scaling_factors(v, self._params)
        s = np.array([s_f if f else s_h for f in self._front])
        q, _, _ = basis(np.zeros(4), s, self._c)
        return self._map.to_model(q)

    @staticmethod
    def _split(x_feet, w, fz, my, f_min):
        """Vertical forces of the stance feet (lever arms ``x_feet`` from the COM, weights ``w`` in
        (0, 1]): ``F_i = w_i (a + b x_i)`` with sum F = fz exactly and sum F x = my softened by a
        ridge on b (feet at one x, a front or a hind pair, cannot make a moment and then share
        equally), each F >= its floor ``f_min`` (scalar or per foot): a foot below its floor is fixed
        there and the rest re-solved."""
        f = np.broadcast_to(np.asarray(f_min, dtype=float), (len(w),)).copy()
        floor = f.copy()
        free = np.ones(len(w), bool)
        for _ in range(len(w)):
            rest_z = fz - f[~free].sum()
            rest_m = my - (f * x_feet)[~free].sum()
            wf, xf = w[free], x_feet[free]
            a = np.array([[wf.sum(), (wf * xf).sum()], [(wf * xf).sum(), (wf * xf * xf).sum()]])
            # feet at one x (a front or a hind pair) cannot make a moment about the COM: regularise
            a[1, 1] += 0.02 * max(wf.sum(), 1e-9)
            lam = np.linalg.solve(a, np.array([rest_z, rest_m]))
            f_free = wf * (lam[0] + lam[1] * xf)
            low = f_free < floor[free]
            if not low.any():
                f[free] = f_free
                break
            idx = np.flatnonzero(free)
            free[idx[low]] = False
            if not free.any():
                break
        return f

    def _centres(self, g: StanceGains) -> list[float]:
        """Each leg's sweep centre relative to its joint under gains ``g``: front feet ``shift`` back, hind
        feet ``shift_hind * shift`` forward (toward the COM)."""
        return [-g.shift if f else g.shift_hind * g.shift for f in self._front]

    def _floors(self, g: StanceGains) -> np.ndarray:
        """Each leg's least stance load under gains ``g``, N."""
        return np.array([g.min_force_front if f else g.min_force for f in self._front])

    @staticmethod
    def _load_weights(stance, sigma, g: StanceGains) -> np.ndarray:
        """Each foot's load weight in (0, 1] at stance progress ``sigma`` (4, or (K, 4)): ramped in after
        touchdown and out before lift-off, at least 1e-3 in stance; 0 in swing."""
        ramp = np.clip(np.minimum(sigma / g.ramp_in, (1.0 - sigma) / g.ramp_out), 1e-3, 1.0)
        return np.where(stance, ramp, 0.0)

    def _levers(self, sigma, c: float, sweep: float, centre) -> np.ndarray:
        """Each foot's lever arm ahead of the COM (m, world x) at stance progress ``sigma`` (4, or
        (K, 4)) with the trunk's pitch cosine ``c``: the foot sweeps back from ``sweep / 2`` ahead of
        its sweep centre to ``sweep / 2`` behind it."""
        jx = np.asarray(self._joint_x)
        return jx * c + (sweep / 2.0 + np.asarray(centre) - sweep * np.asarray(sigma)) - self._com_x * c

    def _paw_fold(self, v: float) -> float:
        """Fraction of the paw's turn that keeps a swing foot on its path where the knee/elbow would
        pass its limit, at speed ``v`` (the torque mode's; 0 here: the limit clips)."""
        return 0.0

    def _touchdown_depth(self, v: float) -> float:
        """How far below the ground the swing's planned touchdown point lies at speed ``v``, m (the
        torque mode's; 0 here)."""
        return 0.0

    def _penetration(self, force: float, g: StanceGains) -> float:
        """How far below the ground a stance foot is commanded for a vertical ``force`` (N), m: with
        stiff joints a commanded penetration is a commanded force (the torque mode applies the force
        as a torque instead and commands none)."""
        return force / g.k_eff

    def _load_split(self, x_feet, w, fz, my, f_min, v: float):
        """The vertical load split of the stance feet at speed ``v`` (the torque mode has its own)."""
        return self._split(x_feet, w, fz, my, f_min)

    def _fore_aft(self, x_feet, w, f_vertical, my, height: float, v: float) -> np.ndarray:
        """Fore-aft forces (world x, N) of the stance feet at speed ``v`` for the pitch moment ``my``
        the vertical forces ``f_vertical`` leave unmade, the COM ``height`` (m) above the ground
        (the torque mode's; none here)."""
        return np.zeros(len(w))

    def sweep_at(self, v: float) -> float:
        """The stance sweep (m) at commanded speed ``v`` (m/s), on the band's schedule."""
        return self._band.sweep_at(self._g, v)

    @property
    def band(self) -> StanceBand:
        return self._band

    def gains_at(self, v: float) -> StanceGains:
        """The gains in force at commanded speed ``v`` (m/s): ``gains``, moved toward the band's on its
        schedule."""
        return self._schedule.at(v)

    def compute(self, q_paper, qdot_paper, stance, phases, v, x_state, mem, swing_moment: float = 0.0,
                traction: np.ndarray | None = None):
        """One update: returns (desired_state (24), forces (4), new memory (21)). ``swing_moment``
        (N m, nose up positive) is a moment on the trunk the stance feet are asked to cancel. If
        ``traction`` (4) is given it receives each stance foot's fore-aft force (world x, N) from
        :meth:`_fore_aft` (zero here: only the torque mode applies one)."""
        g = self.gains_at(v)
        # (the sweep moves with the speed only on a ramp, at most ~0.02 m/s: its rate is left out)
        sweep = self.sweep_at(v)
        # each sweep's centre relative to its joint (the gallop gains may move it toward the COM)
        centre = self._centres(g)
        q_ref, qd_ref = self._map.to_model(q_paper, qdot_paper)
        bq, bv = self._base_q, self._base_v
        z, th = x_state[bq + 1], x_state[bq + 2]
        vxb, vz, thd = x_state[bv], x_state[bv + 1], x_state[bv + 2]
        c, s = math.cos(th), math.sin(th)
        q_meas = x_state[self._jq]
        mem = np.array(mem, dtype=float)
        prev = mem[:4]
        # progress rates of each leg's stance/swing (1/s) from its phase advance: exact for either
        # phase kernel and for a smoothed speed
        ph = np.asarray(phases, dtype=float)
        if np.isnan(mem[16:20]).any():
            rate = np.where(np.asarray(stance) > 0.5, v / self._params.stance_stride, 1.0 / self._params.swing_time)
        else:
            # wrapped to (-pi, pi]: while the gait's footfall offsets blend a leg's phase may
            # step back a little, which must not read as a whole cycle in one step
            step = np.mod(ph - mem[16:20] + math.pi, 2.0 * math.pi) - math.pi
            rate = np.clip(step / (math.pi * self._dt), 0.0, 4.0 / self._params.swing_time)
        q_td = None
        out_q, out_qd = np.empty(12), np.empty(12)
        # stance legs are sized for this trunk height and pitch: hold_* = 1 holds the targets
        # (rigid legs), 0 follows the measured trunk (the feet stay on the ground, the load split
        # alone regulates height and pitch)
        z_r = g.hold_height * g.height + (1.0 - g.hold_height) * z
        zd_r = (1.0 - g.damp_height) * vz
        th_r = g.hold_pitch * g.pitch + (1.0 - g.hold_pitch) * th
        # the front legs may hold the pitch less than the hind ones: held, a nose-up of 0.03 rad
        # raises their targets hold * 0.38 m * 0.03 (3 mm at 0.3), above their ~1.3 mm commanded
        # penetration. Following it (0) brings them back mid-stance, which breaks the walk's
        # footfall order, so the default is hold_pitch (experiments/locomotion/findings.md, finding 17)
        th_r_front = g.hold_pitch_front * g.pitch + (1.0 - g.hold_pitch_front) * th
        thd_r = (1.0 - g.damp_pitch) * thd

        # stance load split: trunk height and pitch PD
        st = np.asarray(stance) > 0.5
        sigma = np.clip(ph / math.pi, 0.0, 1.0)
        w = self._load_weights(st, sigma, g)
        x_lever = self._levers(sigma, c, sweep, centre)
        forces = np.zeros(4)
        if traction is not None:
            traction[:] = 0.0
        if st.any():
            fz = self._mass * GRAVITY + g.kz * (g.height - z) - g.dz * vz
            # nose-up positive torque answers a nose-down error
            my = -g.kpitch * (th - g.pitch) - g.dpitch * thd - g.ipitch * mem[20] - swing_moment
            fz = max(fz, 0.0)
            forces[st] = self._load_split(x_lever[st], w[st], fz, my, self._floors(g)[st], v)
            if g.landing_cap > 0.0:
                # a foot that has just landed (or is about to lift) takes its load gradually
                forces[st] = np.minimum(forces[st], g.min_force + w[st] * g.landing_cap * self._mass * GRAVITY)
            if traction is not None:
                traction[st] = self._fore_aft(x_lever[st], w[st], forces[st], my, z + self._com_x * s, v)

        # the torque mode's swing options at this speed (0 here), looked up once per step
        depth, fold_swing = self._touchdown_depth(v), self._paw_fold(v)
        for i in range(4):
            lengths = self._lengths[i]
            j = slice(3 * i, 3 * i + 3)
            jx = self._joint_x[i]
            # joint position and velocity in the world (jz = 0 in the trunk frame)
            jwz = z + jx * s
            jwvz = vz + thd * jx * c
            a3 = q_ref[3 * i] + q_ref[3 * i + 1] + q_ref[3 * i + 2]
            b3dot = -(qd_ref[3 * i] + qd_ref[3 * i + 1] + qd_ref[3 * i + 2])
            if st[i]:
                if not prev[i] > 0.5 and not math.isnan(prev[i]):  # touchdown: record the x error
                    fx, fzz = _fk(*q_meas[j], lengths)
                    mem[4 + i] = c * fx - s * fzz - (sweep / 2.0 + centre[i])
                blend = max(0.0, 1.0 - sigma[i] / TOUCHDOWN_BLEND)
                dx = sweep / 2.0 + centre[i] - sweep * sigma[i] + mem[4 + i] * blend
                ddx = -sweep * rate[i] - (mem[4 + i] / TOUCHDOWN_BLEND * rate[i] if blend > 0.0 else 0.0)
                # the joint height the leg is sized for: the target (hold) or the measured one (follow)
                th_i = th_r_front if self._front[i] else th_r
                zj = z_r + jx * math.sin(th_i)
                zjd = zd_r + jx * math.cos(th_i) * thd_r
                dz = self._foot_radius - self._penetration(forces[i], g) - zj
                ddz = -zjd
            else:
                u = min(max((ph[i] - math.pi) / math.pi, 0.0), 1.0)
                rx, rz = _fk(*q_ref[j], lengths)
                if prev[i] > 0.5 or math.isnan(prev[i]):  # lift-off: error of the actual foot vs the paper's
                    mx, mz = _fk(*q_meas[j], lengths)
                    mem[8 + 2 * i], mem[9 + 2 * i] = mx - rx, mz - rz
                if q_td is None:
                    q_td = self._td_reference(v)
                tx, tz = _fk(*q_td[j], lengths)
                # planned touchdown point in the trunk frame: sweep/2 ahead of the joint, on the ground
                gx, gz = sweep / 2.0 + centre[i], self._foot_radius - depth - jwz
                px, pz = c * gx + s * gz, -s * gx + c * gz
                wgt, wdot = _smoothstep(u)
                ex = (1.0 - wgt) * mem[8 + 2 * i] + wgt * (px - tx)
                ez = (1.0 - wgt) * mem[9 + 2 * i] + wgt * (pz - tz)
                fx, fzz = rx + ex, rz + ez
                # the paper's foot velocity (trunk frame) from its joint rates, plus the correction's
                b = (-q_ref[3 * i], -(q_ref[3 * i] + q_ref[3 * i + 1]), -a3)
                bd = (-qd_ref[3 * i], -(qd_ref[3 * i] + qd_ref[3 * i + 1]), b3dot)
                rdx = sum(lk * math.cos(bk) * bdk for lk, bk, bdk in zip(lengths, b, bd))
                rdz = sum(lk * math.sin(bk) * bdk for lk, bk, bdk in zip(lengths, b, bd))
                rdx += wdot * rate[i] * ((px - tx) - mem[8 + 2 * i])
                rdz += wdot * rate[i] * ((pz - tz) - mem[9 + 2 * i])
                # world-aligned foot relative to the joint; clearance is enforced in the world
                dx, dz = c * fx - s * fzz, s * fx + c * fzz
                ddx = c * rdx - s * rdz - thd * (s * fx + c * fzz)
                ddz = s * rdx + c * rdz + thd * (c * fx - s * fzz)
                if g.landing > 0.0 and u > 1.0 - g.landing:
                    # the paper's swing reaches its touchdown point moving forward fast (the kernel's
                    # bend, eq 22): blend into a landing path that meets the ground at rest in the
                    # world, so the foot lands when stance begins
                    jwx_v = vxb - thd * jx * s
                    remaining = (1.0 - u) / max(rate[i], 1e-6)
                    lx = gx_w = sweep / 2.0 + centre[i] + jwx_v * remaining
                    ldx = -jwx_v
                    lz = self._foot_radius - jwz + g.landing_height * ((1.0 - u) / g.landing) ** 2
                    ldz = -jwvz - 2.0 * g.landing_height * (1.0 - u) / g.landing ** 2 * rate[i]
                    b, bdot = _smoothstep((u - (1.0 - g.landing)) / g.landing)
                    bdot *= rate[i] / g.landing
                    ddx = (1.0 - b) * ddx + b * ldx + bdot * (lx - dx)
                    ddz = (1.0 - b) * ddz + b * ldz + bdot * (lz - dz)
                    dx = (1.0 - b) * dx + b * gx_w
                    dz = (1.0 - b) * dz + b * lz
                lift, lift_rate = _clearance(u, g.clearance)
                if depth > 0.0 and u > 0.75:  # the floor dips with the touchdown point
                    e, edot = _smoothstep((u - 0.75) / 0.25)
                    lift -= depth * e
                    lift_rate -= depth * edot / 0.25
                if jwz + dz < self._foot_radius + lift:
                    dz = self._foot_radius + lift - jwz
                    ddz = lift_rate * rate[i] - jwvz
            # back to the trunk frame (r = R^T d; r' = R^T d' + R^T' d)
            rx_, rz_ = c * dx + s * dz, -s * dx + c * dz
            rdx_ = c * ddx + s * ddz + thd * (-s * dx + c * dz)
            rdz_ = -s * ddx + c * ddz + thd * (-c * dx - s * dz)
            q1, q2, q3, bb = _ik(rx_, rz_, a3, lengths, self._front[i])
            lo, hi = self._limits[3 * i + 1]
            fold = 0.0 if st[i] else fold_swing
            if fold > 0.0 and not lo <= q2 <= hi:
                # the knee/elbow would pass its limit, where the clip below would leave the foot
                # short of its path (low in the swing, at the ground): the paw turns instead
                a3_fold = _fold_paw(rx_, rz_, a3, lengths, min(max(q2, lo + 1e-6), hi - 1e-6))
                if a3_fold is not None:
                    q1, q2, q3, bb = _ik(rx_, rz_, a3 + fold * math.remainder(a3_fold - a3, 2.0 * math.pi), lengths,
                                         self._front[i])
            out_q[j] = (q1, q2, q3)
            out_qd[j] = _rates(rdx_, rdz_, bb, b3dot, lengths)
            # eq 27's Kd/Kp = 0.17 s closes a position error that slowly: a swing that lags lands
            # late, a stance foot that bounced stays up, so the rate reference also asks to close
            # the error
            out_qd[j] += (g.catch_up_stance if st[i] else g.catch_up) * (out_q[j] - q_meas[j])
            mem[i] = 1.0 if st[i] else 0.0
        mem[16:20] = ph
        # the pitch integral (anti-windup: at most 0.1 rad s) runs while a foot is down
        if st.any():
            mem[20] = min(max(mem[20] + (th - g.pitch) * self._dt, -0.1), 0.1)
        clipped = np.clip(out_q, self._limits[:, 0], self._limits[:, 1])
        out_qd[clipped != out_q] = 0.0
        np.clip(out_qd, -MAX_RATE, MAX_RATE, out=out_qd)
        return np.concatenate([clipped, out_qd]), forces, mem

    def _update(self, context, state):
        ev = {k: p.Eval(context) for k, p in self._u.items()}
        mem = context.get_discrete_state(self._mem).get_value()
        out, forces, mem = self.compute(ev["q_desired"], ev["qdot_desired"], ev["stance"], ev["leg_phases"],
                                        float(ev["speed"][0]), ev["plant_state"], mem)
        state.get_mutable_discrete_state(self._out).set_value(out)
        state.get_mutable_discrete_state(self._forces).set_value(forces)
        state.get_mutable_discrete_state(self._mem).set_value(mem)

    def initial_pose(self, q_paper, qdot_paper, stance, phases, v) -> tuple[np.ndarray, float]:
        """Model joint angles (12) and trunk height that put every stance foot on the ground
        (unloaded) at the layer's stance positions, trunk level at ``gains.height``."""
        g = self._g
        sweep, centre = self.sweep_at(v), self._centres(g)
        q_ref = self._map.to_model(q_paper)
        q = np.empty(12)
        sigma = np.clip(np.asarray(phases, dtype=float) / math.pi, 0.0, 1.0)
        for i in range(4):
            j = slice(3 * i, 3 * i + 3)
            a3 = q_ref[3 * i] + q_ref[3 * i + 1] + q_ref[3 * i + 2]
            if stance[i] > 0.5:
                x, z = sweep / 2.0 + centre[i] - sweep * sigma[i], self._foot_radius - g.height
            else:
                x, z = _fk(*q_ref[j], self._lengths[i])
                z = max(z, self._foot_radius + g.clearance - g.height)
            q[j] = _ik(x, z, a3, self._lengths[i], self._front[i])[:3]
        return np.clip(q, self._limits[:, 0], self._limits[:, 1]), g.height

    def set_state(self, context, desired_state, stance) -> None:
        """Start the layer's output and memory from a known desired state (before Initialize)."""
        ctx = self.GetMyMutableContextFromRoot(context)
        ctx.get_mutable_discrete_state(self._out).set_value(np.asarray(desired_state, dtype=float))
        mem = np.concatenate([np.asarray(stance, dtype=float), np.zeros(12), np.full(4, np.nan), [0.0]])
        ctx.get_mutable_discrete_state(self._mem).set_value(mem)


__all__ = ["StanceBand", "StanceBandGains", "StanceGains", "StanceLayer", "default_stance_bands"]
