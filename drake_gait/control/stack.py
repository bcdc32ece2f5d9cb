"""The sagittal locomotion stack (issue 12; beyond the paper): retargeted references, planned stance forces,
joints that track.

The generator (eqs 2-25) is the product: its phases and stance flags are the gait schedule, and its joint
angles are what the robot should execute. The stack sits between it and the joints, in named parts that
follow the split of Cheetah-Software's ``convexMPC`` and legged_control's ``legged_wbc`` (schedule ->
stance-force plan -> swing -> joint control):

1. **Retargeting** (:func:`reference_plan`, over the scenario's whole profile, offline:
   :func:`drake_gait.control.retarget.retarget_offline`): the generator's joints changed as little as the
   flat ground requires (its module docstring defines "as little"), with the body trajectory (trunk x, z,
   pitch) and the footholds that come with it. The plan also holds the whole robot's centre of mass along
   that trajectory (from the plant), so the force plan tracks what the references imply.
2. **Stance forces** (:class:`~drake_gait.control.sagittal_mpc.SagittalMpc`): a convex MPC along the plan's
   COM and pitch over the next ``knots * dt`` seconds, on the plan's contact schedule (the generator's
   flags) and footholds, re-solved every ``StackGains.mpc_period``; its first knot's forces are held.
3. **Joint control** (:func:`leg_torques`): every joint tracks the retargeted reference with a PD whose
   gains follow from the robot (:func:`joint_gains`: ``kp = M_jj w^2``, ``kd = 2 zeta M_jj w`` with
   ``M_jj`` the joint's own inertia in the mass matrix at the plan's first pose): ``w`` from
   ``swing_frequency`` in swing and along a stance leg's internal motion (the foot Jacobian's null space),
   from ``stance_frequency`` across it in stance, where the leg also applies the planned
   ground force, ``tau = -J^T R^T f``; over a swing's last ``touchdown_correction`` its reference is moved so the
   foot lands where the plan puts it in the world under the trunk as measured (:func:`touchdown_target`); every leg
   also holds its own weight (the plant's gravity torques on
   its joints, so a stance leg passes the planned force to the trunk). A scheduled-stance foot above ``touchdown_height`` gets no force (it
   has not landed, or a bounce lifted it) and tracks with the swing gains.

Contract of :class:`StackController`:

* inputs ``stance`` (4, the generator's flags, 1 = down) and ``plant_state`` (the planar plant's [q; v]);
  the references are the plan's at the context's time (the plan covers the scenario's profile; it is
  computed from the same generator, so its flags equal the ``stance`` input's);
* outputs ``actuation`` (12, N m, JOINT_NAMES order, model convention; the builder saturates it at the
  effort limits), ``desired_state`` (24, the retargeted [q; qdot], model convention: what the joints
  track), ``mpc_forces`` (8: per leg (fx, fz), N, world, the held plan);
* discrete state in named groups (:attr:`StackController.groups`): ``forces`` (8), ``solves`` (2: solves,
  OSQP failures); updated every ``mpc_period`` and at initialization;
* planar base only (the trunk moves in x, z and pitch); legs LF, LH, RF, RH; SI units, radians;
* the plan is read at construction (the actuation keeps its references in model convention): replace the
  controller, not its ``plan``.

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads :class:`StackGains`' field types.)
"""

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..core.generator import generate
from ..joint_map import JointMap
from ..robots.spec import QuadrupedSpec
from .dynamic_plan import DynamicPlanConfig, as_retarget, optimise
from .kinematics import leg_jacobian, leg_position, leg_trig
from .retarget import RetargetConfig, _intervals, retarget_offline
from .sagittal_mpc import MpcWeights, SagittalMpc

N_LEGS = 4


@dataclass
class StackGains:
    """The stack's rates and gains (each beyond the paper; the joint gains by the rule of :func:`joint_gains`)."""

    #: joint PD natural frequency in swing, Hz: a swing of 0.25-0.35 s is followed to within a few percent
    swing_frequency: float = 8.0
    #: joint PD natural frequency in stance, Hz: soft, so the planned forces carry the robot
    stance_frequency: float = 3.0
    #: damping ratio of both
    damping_ratio: float = 0.7
    #: MPC re-solve period, s (Di Carlo et al. solve at 20-30 Hz)
    mpc_period: float = 0.02
    #: a scheduled-stance foot (sphere bottom) higher than this above the ground is not on it, m
    touchdown_height: float = 0.02
    #: the force plan tracks the plan's forward COM position smoothed by a Gaussian of this standard deviation,
    #: s: within a stride the retargeted trunk's motion moves the COM at 0.1-2.5 m/s (a 1.19 m/s walk), which
    #: no ground force within friction makes (its height and pitch swings are within reach: tracked as
    #: planned); 0.12 s leaves 11 % of a walk's 2.8 Hz half-stride swing and follows the ramp's speed changes
    reference_smoothing: float = 0.12
    #: time constant of the force plan's disturbance estimate, s (offset-free MPC: the rate the plan's
    #: one-period prediction misses by, low-passed, is added to its model; 0 = off)
    disturbance_filter: float = 0.3
    #: the force plan includes the planned legs' reaction on the trunk's pitch (ReferencePlan.leg_momentum_rate)
    leg_reaction: bool = True
    #: a swing leg adds its computed torque M_leg(q) qdd_ref to the PD
    swing_feedforward: bool = True
    #: over this last fraction of each swing the swing leg's reference is moved so that its foot meets the ground
    #: where the plan puts it in the world under the trunk as measured (its height and pitch; :func:`touchdown_target`,
    #: blended in by a smoothstep; 0: off): on the 1.19 m/s walk the trunk is pitched 20-35 mrad away from each
    #: landing foot, which holds that foot 7-10 mm up at its scheduled touchdown and lands it 30-40 ms late (25 %:
    #: the swing's descent; measured over the robustness campaigns, experiments/stack/README.md)
    touchdown_correction: float = 0.25
    #: ... by at most this much world height, m
    touchdown_reach: float = 0.01
    #: qdd_ref is the retargeted joint rate smoothed by a Gaussian of this standard deviation, s, then differentiated
    #: (0: the plan's own second difference): the generator's kinks at its phase changes put 10^3-10^4 rad/s^2
    #: into that difference, which a PD filters but a computed torque passes on (on the paper ramp the raw
    #: feedforward is beyond the joint's effort limit in 1-5 % of swing samples, up to 18 kN m; smoothed, 0-1.4 %)
    feedforward_smoothing: float = 0.01
    #: the force plan's horizon, weights and bounds
    mpc: MpcWeights = field(default_factory=MpcWeights)

    def validate(self, where: str = "StackGains") -> None:
        for name in ("swing_frequency", "damping_ratio", "mpc_period", "touchdown_height"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f"{where}.{name} = {v!r} must be a finite number > 0")
        for name, unit in (("stance_frequency", "Hz"), ("reference_smoothing", "s"), ("disturbance_filter", "s"),
                           ("feedforward_smoothing", "s"), ("touchdown_reach", "m")):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{where}.{name} = {v!r} must be a finite number >= 0 {unit}")
        if not (isinstance(self.touchdown_correction, (int, float)) and 0.0 <= self.touchdown_correction <= 1.0):
            raise ValueError(f"{where}.touchdown_correction = {self.touchdown_correction!r} must be a fraction of the "
                             "swing in [0, 1]")
        self.mpc.validate(f"{where}.mpc")


@dataclass
class ReferencePlan:
    """The retargeted references over a run, one row per generator sample (``dt`` apart from t = 0)."""

    dt: float
    q: np.ndarray  # (n, 12) retargeted joints, paper convention, rad
    qdot: np.ndarray  # (n, 12) rad/s
    q_generator: np.ndarray  # (n, 12) the generator's own joints, rad
    stance: np.ndarray  # (n, 4) bool, the generator's flags
    trunk: np.ndarray  # (n, 3) trunk frame x (from 0 at t = 0), z, pitch (nose up), m, m, rad
    com: np.ndarray  # (n, 2) the whole robot's COM, world x, z, m
    com_rate: np.ndarray  # (n, 2) m/s
    pitch_rate: np.ndarray  # (n,) rad/s
    feet: np.ndarray  # (n, 4, 2) foot sphere centres, world x, z, m
    #: what the force plan tracks: (n, 3) COM x (smoothed: StackGains.reference_smoothing), z and pitch, and rates
    target: np.ndarray | None = None
    target_rate: np.ndarray | None = None
    #: (n,) N m: the rate of the legs' own angular momentum about the COM in the planned motion (the whole
    #: robot's, nose up positive, minus the single rigid body's ``pitch_inertia * pitch_rate``): what the
    #: swinging legs take out of the trunk's pitch (centroidal dynamics: dL/dt = sum r x f)
    leg_momentum_rate: np.ndarray | None = None
    #: (n, 12) rad/s^2, paper convention: the retargeted joints' acceleration (the swing's feedforward)
    qddot: np.ndarray | None = None
    #: the dynamic retargeting's plan and record (:class:`~drake_gait.control.dynamic_plan.DynamicPlan`) when it
    #: made this plan, else None
    dynamic: object | None = None

    def index(self, t: float) -> int:
        """The sample at time ``t`` (clipped to the plan)."""
        return int(min(max(round(t / self.dt), 0), len(self.q) - 1))

    @property
    def deviation(self) -> float:
        """RMS of retargeted - generator joints over the whole plan, rad."""
        return float(np.sqrt(np.mean((self.q - self.q_generator) ** 2)))


def smooth(y: np.ndarray, sigma: float, dt: float) -> np.ndarray:
    """``y`` (n, ...) convolved along axis 0 with a unit Gaussian of standard deviation ``sigma`` s (zero phase;
    the ends padded by reflection)."""
    half = int(math.ceil(3.0 * sigma / dt))
    if half < 1:
        return np.array(y, dtype=float, copy=True)
    u = np.arange(-half, half + 1) * dt
    kernel = np.exp(-0.5 * (u / sigma) ** 2)
    kernel /= kernel.sum()
    y = np.asarray(y, dtype=float)
    pad = min(half, len(y) - 1)
    padded = np.concatenate([2.0 * y[:1] - y[pad:0:-1], y, 2.0 * y[-1:] - y[-2:-pad - 2:-1]], axis=0)
    flat = padded.reshape(len(padded), -1)
    out = np.stack([np.convolve(flat[:, c], kernel, mode="same") for c in range(flat.shape[1])], axis=1)
    return out[pad:pad + len(y)].reshape(y.shape)


def reference_plan(traj, spec: QuadrupedSpec, plant, model, cfg: RetargetConfig | None = None,
                   smoothing: float = 0.12, com_stride: int = 5, dynamic: DynamicPlanConfig | None = None,
                   initial_speed: float = 0.0, ground_stiffness: float = 0.0) -> ReferencePlan:
    """Retarget the generator's trajectory ``traj`` (a ``GaitTrajectory``) for ``spec`` and add the robot's COM
    along it, computed with ``plant`` (the planar model instance ``model``) every ``com_stride`` samples and
    interpolated between; the force plan's target is the COM and pitch smoothed over ``smoothing`` s.

    With ``cfg.pitch_weight`` > 0 the retargeting runs twice: the second bounds the trunk's pitch acceleration
    to what the first plan's feet can balance of its legs' reaction (:func:`pitch_bounds`), so the trunk pitches
    where the ground cannot hold it level (centroidal dynamics: the legs' momentum rate plus the trunk's is
    the feet's moment about the COM).

    With ``dynamic.enabled`` the plan so made is the start of the dynamic retargeting
    (:mod:`drake_gait.control.dynamic_plan`; ``initial_speed`` the simulation's first forward speed, m/s,
    ``ground_stiffness`` the plant's contact stiffness, N/m, for ``dynamic.compliant_ground``), and the
    returned plan is the optimised one (its ``dynamic`` field the solver's record)."""
    cfg = cfg or RetargetConfig()
    first = replace(cfg, whole_body_rows=False)  # the legs' share comes from a first plan
    rt = retarget_offline(traj, spec, first)
    plan = _plan(rt, traj, spec, plant, model, smoothing, com_stride)
    legs = None
    if cfg.whole_body_rows:
        legs = legs_share(plan, spec)
        rt = retarget_offline(traj, spec, cfg, legs=legs)
        plan = _plan(rt, traj, spec, plant, model, smoothing, com_stride)
    if cfg.pitch_weight > 0.0:
        bounds = pitch_bounds(plan, spec, cfg.friction)
        rt = retarget_offline(traj, spec, cfg if legs is not None else first, bounds, legs)
        plan = _plan(rt, traj, spec, plant, model, smoothing, com_stride)
    if dynamic is not None and dynamic.enabled:
        dyn = optimise(traj, spec, plant, model, plan, dynamic, initial_speed, ground_stiffness=ground_stiffness)
        plan = _plan(as_retarget(rt, traj, spec, dyn), traj, spec, plant, model, smoothing, com_stride)
        plan.dynamic = dyn
    return plan


def legs_share(plan: ReferencePlan, spec: QuadrupedSpec, sigma: float = 0.01) -> np.ndarray:
    """(n, 3) what the legs' motion in ``plan`` adds to the whole robot's accelerations over its trunk's: the
    COM's offset from the trunk (z'', x'', m/s^2) and the legs' angular-momentum rate over the pitch inertia
    (theta'', rad/s^2), as (z'', theta'', x''), smoothed over ``sigma`` s (the retargeting's ``legs``)."""
    dt = plan.dt
    offset = smooth(plan.com - plan.trunk[:, :2], sigma, dt)
    acc = np.gradient(np.gradient(offset, dt, axis=0), dt, axis=0)
    pitch = smooth(plan.leg_momentum_rate, sigma, dt) / spec.pitch_inertia
    return np.stack([acc[:, 1], pitch, acc[:, 0]], axis=1)


def pitch_bounds(plan: ReferencePlan, spec: QuadrupedSpec, friction: float, margin: float = 0.8,
                 sigma: float = 0.01) -> np.ndarray:
    """(n, 2) bounds on the trunk's pitch acceleration, rad/s^2, that the feet down in ``plan`` can balance: the
    moment about the COM that the plan's vertical force ``F = m (z'' + g)`` gives at the feet's levers, ``[F
    min X - mu F H, F max X + mu F H]`` (shrunk about its middle to ``margin`` of its width: the force plan's
    headroom), less the legs' own momentum rate, over the pitch inertia; in flight both are ``-dL_legs/dt / I``.
    Rates from the plan's sampled COM and momentum smoothed over ``sigma`` s."""
    dt = plan.dt
    com = smooth(plan.com, sigma, dt)
    acc = np.gradient(np.gradient(com, dt, axis=0), dt, axis=0)
    force = np.maximum(spec.mass * (acc[:, 1] + 9.81), 0.0)
    lever = plan.feet[..., 0] - com[:, None, 0]
    height = np.maximum(com[:, None, 1] - plan.feet[..., 1], 0.0)
    down = plan.stance
    any_down = down.any(axis=1)
    big = np.where(any_down, np.where(down, lever, -np.inf).max(axis=1), 0.0)
    small = np.where(any_down, np.where(down, lever, np.inf).min(axis=1), 0.0)
    h = np.where(down, height, 0.0).max(axis=1)
    lo = force * small - friction * force * h
    hi = force * big + friction * force * h
    mid, half = 0.5 * (lo + hi), 0.5 * margin * (hi - lo)
    legs = smooth(plan.leg_momentum_rate, sigma, dt)
    return np.stack([mid - half - legs, mid + half - legs], axis=1) / spec.pitch_inertia


def _plan(rt, traj, spec: QuadrupedSpec, plant, model, smoothing: float, com_stride: int) -> ReferencePlan:
    """:func:`reference_plan`'s plan from one retargeting ``rt``."""
    dt = float(traj.t[1] - traj.t[0])
    n = len(rt.q)
    x0 = float(rt.body_x[0])
    trunk = np.stack([rt.body_x - x0, rt.body_z, rt.body_pitch], axis=1)
    ctx = plant.CreateDefaultContext()
    base = plant.GetJointByName(spec.base_joint, model)
    joints = [plant.GetJointByName(name, model) for name in spec.joint_names]
    q_model = rt.q * spec.sign
    idx = np.unique(np.concatenate([np.arange(0, n, com_stride), [n - 1]]))
    com_b = np.empty((len(idx), 2))
    for row, k in enumerate(idx):
        base.set_translation(ctx, np.zeros(2))
        base.set_rotation(ctx, 0.0)
        for j, qk in zip(joints, q_model[k]):
            j.set_angle(ctx, float(qk))
        c = plant.CalcCenterOfMassPositionInWorld(ctx, [model])
        com_b[row] = (c[0], c[2])  # in the trunk frame (the base at the origin, level)
    t = np.arange(n) * dt
    cb = np.stack([np.interp(t, t[idx], com_b[:, a]) for a in range(2)], axis=1)
    leg_l = _leg_momentum(plant, model, spec, trunk, rt.qdot * spec.sign, q_model, dt, idx)
    c, s = np.cos(trunk[:, 2]), np.sin(trunk[:, 2])
    com = np.stack([trunk[:, 0] + c * cb[:, 0] - s * cb[:, 1], trunk[:, 1] + s * cb[:, 0] + c * cb[:, 1]], axis=1)
    fb = rt.feet  # (n, 4, 2) trunk frame
    feet = np.stack([trunk[:, None, 0] + c[:, None] * fb[..., 0] - s[:, None] * fb[..., 1],
                     trunk[:, None, 1] + s[:, None] * fb[..., 0] + c[:, None] * fb[..., 1]], axis=-1)
    target = np.concatenate([smooth(com[:, :1], smoothing, dt), com[:, 1:], trunk[:, 2:3]], axis=1)
    return ReferencePlan(dt=dt, q=rt.q, qdot=rt.qdot, q_generator=np.asarray(traj.q), stance=np.asarray(traj.stance, bool),
                         trunk=trunk, com=com, com_rate=np.gradient(com, dt, axis=0),
                         pitch_rate=np.gradient(trunk[:, 2], dt), feet=feet, target=target,
                         target_rate=np.gradient(target, dt, axis=0),
                         leg_momentum_rate=np.gradient(np.interp(t, t[idx], leg_l), dt),
                         qddot=np.gradient(rt.qdot, dt, axis=0))


def _leg_momentum(plant, model, spec: QuadrupedSpec, trunk, qdot_model, q_model, dt: float, idx) -> np.ndarray:
    """The legs' angular momentum about the COM (nose up positive, N m s) at the samples ``idx`` of a planned
    motion: the whole robot's from the plant minus ``spec.pitch_inertia`` times the trunk's pitch rate."""
    ctx = plant.CreateDefaultContext()
    base = plant.GetJointByName(spec.base_joint, model)
    joints = [plant.GetJointByName(name, model) for name in spec.joint_names]
    rates = np.gradient(trunk, dt, axis=0)
    out = np.empty(len(idx))
    for row, k in enumerate(idx):
        base.set_translation(ctx, trunk[k, :2])
        base.set_rotation(ctx, float(trunk[k, 2]))
        base.set_translational_velocity(ctx, rates[k, :2])
        base.set_angular_velocity(ctx, float(rates[k, 2]))
        for j, qk, vk in zip(joints, q_model[k], qdot_model[k]):
            j.set_angle(ctx, float(qk))
            j.set_angular_rate(ctx, float(vk))
        com = plant.CalcCenterOfMassPositionInWorld(ctx, [model])
        h = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, [model], com).rotational()
        # the planar joint turns about world -y for a nose-up pitch (Drake's RPY pitch is nose down)
        out[row] = -h[1] - spec.pitch_inertia * rates[k, 2]
    return out


def plan_for_profile(loaded, spec: QuadrupedSpec, plant, model, cfg: RetargetConfig | None = None) -> ReferencePlan:
    """:func:`reference_plan` of the generator's run over the scenario ``loaded``'s profile (its duration plus
    a second, so the MPC's horizon stays inside the plan)."""
    p = loaded.gait_params
    _, v = loaded.profile.sample(p.sample_period, loaded.duration + 1.0)
    return reference_plan(generate(v, p), spec, plant, model, cfg)


def joint_gains(plant, model, spec: QuadrupedSpec, q_model, frequency: float, damping_ratio: float):
    """PD gains per joint (12, JOINT_NAMES order): ``kp = M_jj w^2``, ``kd = 2 zeta M_jj w`` with ``w = 2 pi
    frequency`` and ``M_jj`` joint j's diagonal entry of the plant's mass matrix at the joints ``q_model``
    (the inertia the joint moves with the others held: a second-order response at ``frequency``)."""
    ctx = plant.CreateDefaultContext()
    joints = [plant.GetJointByName(name, model) for name in spec.joint_names]
    for j, qk in zip(joints, q_model):
        j.set_angle(ctx, float(qk))
    m = plant.CalcMassMatrix(ctx)
    inertia = np.array([m[j.velocity_start(), j.velocity_start()] for j in joints])
    w = 2.0 * math.pi * frequency
    return inertia * w * w, 2.0 * damping_ratio * inertia * w


def leg_mass_blocks(plant, model, spec: QuadrupedSpec, q_model) -> list[np.ndarray]:
    """Each leg's 3 x 3 block of the plant's mass matrix at the joints ``q_model`` (12), LEGS order."""
    ctx = plant.CreateDefaultContext()
    joints = [plant.GetJointByName(name, model) for name in spec.joint_names]
    for j, qk in zip(joints, q_model):
        j.set_angle(ctx, float(qk))
    m = plant.CalcMassMatrix(ctx)
    vi = np.array([j.velocity_start() for j in joints]).reshape(N_LEGS, 3)
    return [m[np.ix_(v, v)] for v in vi]


def leg_torques(leg, q, qd, q_ref, qd_ref, kp, kd, pitch: float, force=None, posture=None) -> np.ndarray:
    """One leg's joint torques (3, model convention): the PD ``kp (q_ref - q) + kd (qd_ref - qd)`` and, for a
    stance leg, the planned ground force ``force`` (2: world fx, fz on the foot) as ``-J^T R(pitch)^T f``. A
    stance leg's three joints have one motion that keeps the foot where it is (the null space ``n`` of the
    foot Jacobian ``J``: the leg's internal shape, which the ground does not hold); ``posture = (M, w, zeta)``
    (the leg's 3 x 3 mass-matrix block, rad/s, damping ratio) replaces the PD along it by one at ``w`` on
    the motion's own inertia ``n^T M n``."""
    s, c = leg_trig(q)
    if posture is not None:
        posture = (np.asarray(posture[0], dtype=float).tolist(), float(posture[1]), float(posture[2]))
    return np.array(_leg_torques(leg, s, c, _floats(q), _floats(qd), _floats(q_ref), _floats(qd_ref), _floats(kp),
                                 _floats(kd), float(pitch), None if force is None else _floats(force), posture))


def _floats(v) -> list[float]:
    return np.asarray(v, dtype=float).tolist()


def _leg_torques(leg, s, c, q, qd, q_ref, qd_ref, kp, kd, pitch: float, force, posture) -> list[float]:
    """:func:`leg_torques` in Python floats (the closed loop's hot path: numpy's per-call cost on 3-vectors was
    most of a step): every argument a list of floats (``s``, ``c`` the leg's :func:`~drake_gait.control.kinematics.leg_trig`
    at ``q``; ``posture``'s mass block nested lists). Each product and sum is taken in the order the array
    formulation took it: numpy's elementwise operations and cross product by their definition, and the 3-term
    contractions that went through BLAS (``J^T f``, the norm, ``n^T M n``, the dot products) left to right without
    fused multiply-adds, which is what OpenBLAS's ddot and dgemv (transposed) give for them (checked bit for bit
    on this project's machine: the closed-loop logs are unchanged); elsewhere they may differ by a rounding."""
    e = [q_ref[0] - q[0], q_ref[1] - q[1], q_ref[2] - q[2]]
    ed = [qd_ref[0] - qd[0], qd_ref[1] - qd[1], qd_ref[2] - qd[2]]
    pd = [kp[0] * e[0] + kd[0] * ed[0], kp[1] * e[1] + kd[1] * ed[1], kp[2] * e[2] + kd[2] * ed[2]]
    if force is None:
        return pd
    (jx0, jx1, jx2), (jz0, jz1, jz2) = leg_jacobian(leg, s, c)
    cp, sp = math.cos(pitch), math.sin(pitch)
    f0, f1 = force
    ft0, ft1 = cp * f0 + sp * f1, -sp * f0 + cp * f1
    tau = [pd[0] - (jx0 * ft0 + jz0 * ft1), pd[1] - (jx1 * ft0 + jz1 * ft1), pd[2] - (jx2 * ft0 + jz2 * ft1)]
    if posture is None:
        return tau
    m, w, zeta = posture
    n0, n1, n2 = jx1 * jz2 - jx2 * jz1, jx2 * jz0 - jx0 * jz2, jx0 * jz1 - jx1 * jz0
    norm = max(math.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-12)
    n0, n1, n2 = n0 / norm, n1 / norm, n2 / norm
    nm = [n0 * m[0][k] + n1 * m[1][k] + n2 * m[2][k] for k in range(3)]
    inertia = nm[0] * n0 + nm[1] * n1 + nm[2] * n2
    ne = n0 * e[0] + n1 * e[1] + n2 * e[2]
    ned = n0 * ed[0] + n1 * ed[1] + n2 * ed[2]
    npd = n0 * pd[0] + n1 * pd[1] + n2 * pd[2]
    corr = inertia * (w * w * ne + 2.0 * zeta * w * ned) - npd
    return [tau[0] + n0 * corr, tau[1] + n1 * corr, tau[2] + n2 * corr]


def touchdown_target(leg, q_ref, trunk, z_plan: float, weight: float, reach: float) -> list[float]:
    """A swing leg's reference ``q_ref`` (3, model convention) moved by ``weight`` of the least-norm joint step
    ``J^T (J J^T)^-1 d`` that puts its foot at the world height ``z_plan`` (m) under the measured ``trunk`` (x, z,
    pitch nose up), the step ``d`` world-vertical and at most ``reach`` (m) long; ``J`` the foot Jacobian at
    ``q_ref`` (one linear step: exact to first order)."""
    sr, cr = leg_trig(q_ref)
    fx, fz = leg_position(leg, sr, cr)
    th = float(trunk[2])
    st_, ct_ = math.sin(th), math.cos(th)
    err = min(max(z_plan - (float(trunk[1]) + st_ * fx + ct_ * fz), -reach), reach)
    dx, dz = err * st_, err * ct_  # the world-vertical step in the trunk frame
    (a0, a1, a2), (b0, b1, b2) = leg_jacobian(leg, sr, cr)
    m00, m01, m11 = a0 * a0 + a1 * a1 + a2 * a2, a0 * b0 + a1 * b1 + a2 * b2, b0 * b0 + b1 * b1 + b2 * b2
    det = m00 * m11 - m01 * m01
    q_ref = [float(v) for v in q_ref]
    if abs(det) < 1e-12:
        return q_ref
    y0, y1 = (m11 * dx - m01 * dz) / det, (m00 * dz - m01 * dx) / det
    return [q_ref[0] + weight * (a0 * y0 + b0 * y1), q_ref[1] + weight * (a1 * y0 + b1 * y1),
            q_ref[2] + weight * (a2 * y0 + b2 * y1)]


def world_feet(spec: QuadrupedSpec, q_model, trunk) -> np.ndarray:
    """(4, 2) foot sphere centres in the world for model joints ``q_model`` (12) and trunk (x, z, pitch)."""
    return np.array(_world_feet(spec, *leg_trig(q_model), *_floats(trunk)))


def _world_feet(spec: QuadrupedSpec, s, c, x: float, z: float, th: float) -> list[tuple[float, float]]:
    """:func:`world_feet` in Python floats from :func:`~drake_gait.control.kinematics.leg_trig`'s ``s``, ``c`` (12)."""
    ct, st = math.cos(th), math.sin(th)
    out = []
    for i, leg in enumerate(spec.legs):
        fx, fz = leg_position(leg, s[3 * i:3 * i + 3], c[3 * i:3 * i + 3])
        out.append((x + ct * fx - st * fz, z + st * fx + ct * fz))
    return out


def mpc_problem(plan: ReferencePlan, k0: int, knots: int, dt: float, state, feet_now, down_now):
    """The MPC's reference and geometry from plan sample ``k0`` on: ``(p_ref, v_ref, down, levers, heights)``
    for ``knots`` knots of ``dt`` s. ``state`` (6) is the measured (COM x, z, pitch, rates); ``feet_now`` (4, 2)
    the measured foot centres; ``down_now`` (4) which of them carry force now. Positions are referred to the
    measured COM: the plan's COM moves on from where the robot is (its x offset to the plan is not fed back:
    the joints track the plan relative to the trunk, so a lag in x does not change the geometry)."""
    step = max(1, int(round(dt / plan.dt)))
    ks = np.minimum(k0 + step * (np.arange(knots) + 1), len(plan.q) - 1)
    dx = state[0] - plan.target[k0, 0]
    p_ref = plan.target[ks] + np.array([dx, 0.0, 0.0])
    v_ref = plan.target_rate[ks]
    down = plan.stance[ks].copy()
    feet = plan.feet[ks] + np.array([dx, 0.0])
    # a foot down now and still down at a knot of the same stance stays where it is
    same = np.cumprod(down, axis=0).astype(bool) & down_now[None, :]
    feet = np.where(same[..., None], feet_now[None], feet)
    down[0] &= down_now | ~plan.stance[k0]
    levers = feet[..., 0] - p_ref[:, None, 0]
    heights = p_ref[:, None, 1] - feet[..., 1]
    return p_ref, v_ref, down, levers, heights


def leg_reaction(plan: ReferencePlan, k0: int, knots: int, dt: float, inertia: float) -> np.ndarray:
    """(knots, 3) accelerations the planned legs' swing adds to the single rigid body over the knots from
    sample ``k0`` (x, z: none, the COM already moves with the legs; pitch: ``-dL_legs/dt / inertia``)."""
    step = max(1, int(round(dt / plan.dt)))
    ks = np.minimum(k0 + step * np.arange(knots), len(plan.q) - 1)
    out = np.zeros((knots, 3))
    if plan.leg_momentum_rate is not None:
        out[:, 2] = -plan.leg_momentum_rate[ks] / inertia
    return out


def _make_system():
    from pydrake.systems.framework import BasicVector, LeafSystem

    class StackController(LeafSystem):
        """The stack of the module docstring (its contract is there)."""

        def __init__(self, plant, model, spec: QuadrupedSpec, plan: ReferencePlan, joint_map: JointMap,
                     gains: StackGains | None = None):
            super().__init__()
            self.gains = gains or StackGains()
            self.gains.validate()
            self.spec, self.plan, self.joint_map = spec, plan, joint_map
            self._plant, self._model = plant, model
            self._ctx = plant.CreateDefaultContext()
            base = plant.GetJointByName(spec.base_joint, model)
            if base.num_positions() != 3:
                raise ValueError(f"joint {spec.base_joint!r} has {base.num_positions()} positions: the sagittal stack "
                                 "needs the planar base (plant.base: planar)")
            nq = plant.num_positions()
            joints = [plant.GetJointByName(name, model) for name in spec.joint_names]
            self._jq = np.array([j.position_start() for j in joints])
            self._jv = np.array([nq + j.velocity_start() for j in joints])
            self._bq, self._bv = base.position_start(), nq + base.velocity_start()
            q0 = joint_map.to_model(plan.q[0])
            self.kp_swing, self.kd_swing = joint_gains(plant, model, spec, q0, self.gains.swing_frequency,
                                                       self.gains.damping_ratio)
            self.kp_stance, self.kd_stance = joint_gains(plant, model, spec, q0, self.gains.stance_frequency,
                                                         self.gains.damping_ratio)
            self.mpc = SagittalMpc(spec.mass, spec.pitch_inertia, self.gains.mpc)
            w_sw = 2.0 * math.pi * self.gains.swing_frequency
            self._posture = [(m, w_sw, self.gains.damping_ratio) for m in leg_mass_blocks(plant, model, spec, q0)]
            self._stance_in = self.DeclareVectorInputPort("stance", N_LEGS)
            self._state_in = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
            self._init_hot_path(nq)
            self.groups = {"forces": self.DeclareDiscreteState(np.zeros(2 * N_LEGS)),
                           "solves": self.DeclareDiscreteState(np.zeros(2)),
                           # the plan's prediction of (vx, vz, omega) at the next solve, and whether it is set
                           "prediction": self.DeclareDiscreteState(np.zeros(4)),
                           # the estimated acceleration the model omits (ax, az, alpha)
                           "disturbance": self.DeclareDiscreteState(np.zeros(3))}
            self.DeclarePeriodicDiscreteUpdateEvent(self.gains.mpc_period, 0.0, self._solve)
            self.DeclareInitializationDiscreteUpdateEvent(self._solve)
            self.DeclareVectorOutputPort("actuation", 12, self._calc_actuation)
            self.DeclareVectorOutputPort("desired_state", 24, self._calc_desired)
            self.DeclareStateOutputPort("mpc_forces", self.groups["forces"])

        def _init_hot_path(self, nq: int) -> None:
            # the actuation's constants, read once: the references in model convention (the same elementwise
            # sign * q + offset as JointMap.to_model, row by row), the gains and mass blocks as Python floats,
            # the joints' columns of the plant's generalized forces and mass matrix
            jm, plan = self.joint_map, self.plan
            self._q_ref_model = jm.sign * np.asarray(plan.q) + jm.offset
            self._qd_ref_model = jm.sign * np.asarray(plan.qdot)
            if plan.qddot is None:
                self._qdd_ref_model = None
            elif self.gains.feedforward_smoothing > 0.0:
                qd_s = smooth(np.asarray(plan.qdot, dtype=float), self.gains.feedforward_smoothing, plan.dt)
                self._qdd_ref_model = jm.sign * np.gradient(qd_s, plan.dt, axis=0)
            else:
                self._qdd_ref_model = jm.sign * np.asarray(plan.qddot)
            self._gains_by_leg = [tuple(g[3 * i:3 * i + 3].tolist() for g in
                                        (self.kp_stance, self.kd_stance, self.kp_swing, self.kd_swing))
                                  for i in range(N_LEGS)]
            self._posture_lists = [(np.asarray(m, dtype=float).tolist(), float(w), float(z)) for m, w, z in self._posture]
            self._jv_generalized = self._jv - nq
            self._mass_blocks = [np.ix_(self._jv_generalized[3 * i:3 * i + 3], self._jv_generalized[3 * i:3 * i + 3])
                                 for i in range(N_LEGS)]
            # Drake evaluates the actuation again at an unchanged state when a sensor reads the plant's contact
            # results after a step and the generator's update then invalidates the port (a third of the calls):
            # the last inputs and the torques they gave
            self._memo_key, self._memo_tau = None, None
            # each swing sample's blend weight of the touchdown correction (0 in stance and early in the swing)
            self._td_weight = np.zeros(plan.stance.shape)
            frac = self.gains.touchdown_correction
            if frac > 0.0:
                for i in range(N_LEGS):
                    for a, b in _intervals(~np.asarray(plan.stance[:, i], bool)):
                        u = (np.arange(a, b) - a + 1) / (b - a + 1)
                        v = np.clip((u - (1.0 - frac)) / frac, 0.0, 1.0)
                        self._td_weight[a:b, i] = v * v * (3.0 - 2.0 * v)
            self._td_weight = self._td_weight.tolist()
            self._plan_feet_z = np.asarray(plan.feet[..., 1], dtype=float).tolist()

        # -- measurement -------------------------------------------------------------------------
        def _split(self, context):
            x = np.asarray(self._state_in.Eval(context), dtype=float)
            return x, x[self._jq], x[self._jv], x[self._bq:self._bq + 3], x[self._bv:self._bv + 3]

        def _down(self, feet, stance) -> np.ndarray:
            return (np.asarray(stance) > 0.5) & (feet[:, 1] - self.spec.foot_radius < self.gains.touchdown_height)

        # -- the plan ----------------------------------------------------------------------------
        def _solve(self, context, discrete):
            x, q, _, trunk, _ = self._split(context)
            self._plant.SetPositionsAndVelocities(self._ctx, self._model, x)
            com = self._plant.CalcCenterOfMassPositionInWorld(self._ctx, [self._model])
            vcom = self._plant.CalcCenterOfMassTranslationalVelocityInWorld(self._ctx, [self._model])
            omega = x[self._bv + 2]
            state = np.array([com[0], com[2], trunk[2], vcom[0], vcom[2], omega])
            feet = world_feet(self.spec, q, trunk)
            down_now = self._down(feet, self._stance_in.Eval(context))
            k0 = self.plan.index(context.get_time())
            w = self.gains.mpc
            problem = mpc_problem(self.plan, k0, w.knots, w.dt, state, feet, down_now)
            g = self.gains
            pred = context.get_discrete_state(self.groups["prediction"]).value()
            dist = context.get_discrete_state(self.groups["disturbance"]).value().copy()
            if pred[3] > 0.5 and g.disturbance_filter > 0.0:
                miss = (state[3:] - pred[:3]) / g.mpc_period
                dist += min(1.0, g.mpc_period / g.disturbance_filter) * miss
                # bounded: a fall or an impact must not wind it up (a quarter of g, and of g per body length)
                bound = np.array([0.25 * 9.81, 0.25 * 9.81, 0.25 * 9.81 / self.spec.body_length])
                dist = np.clip(dist, -bound, bound)
            react = leg_reaction(self.plan, k0, w.knots, w.dt, self.spec.pitch_inertia) if g.leg_reaction else 0.0
            plan = self.mpc.solve(state, *problem, disturbance=dist + react)
            lever, height = problem[3][0], problem[4][0]
            a = self.mpc.acceleration(plan.first * problem[2][0][:, None], lever, height,
                                      dist + (react[0] if g.leg_reaction else 0.0))
            discrete.get_mutable_vector(self.groups["prediction"]).SetFromVector(
                np.concatenate([state[3:] + a * g.mpc_period, [1.0]]))
            discrete.get_mutable_vector(self.groups["disturbance"]).SetFromVector(dist)
            discrete.get_mutable_vector(self.groups["forces"]).SetFromVector(plan.first.ravel())
            n = context.get_discrete_state(self.groups["solves"]).value()
            discrete.get_mutable_vector(self.groups["solves"]).SetFromVector([n[0] + 1, n[1] + (0 if plan.success else 1)])

        # -- torques -----------------------------------------------------------------------------
        def references(self, t: float):
            """The retargeted (q, qdot) at time ``t``, model convention."""
            k = self.plan.index(t)
            return self.joint_map.to_model(self.plan.q[k], self.plan.qdot[k])

        def _calc_desired(self, context, output: BasicVector) -> None:
            q, qd = self.references(context.get_time())
            output.SetFromVector(np.concatenate([q, qd]))

        def _calc_actuation(self, context, output: BasicVector) -> None:
            x = np.asarray(self._state_in.Eval(context), dtype=float)
            stance = np.asarray(self._stance_in.Eval(context), dtype=float)
            forces = context.get_discrete_state(self.groups["forces"]).value()
            t = context.get_time()
            # the torques are a function of these alone (the plan, gains and mass blocks are fixed): the bytes
            # compared, so a repeated evaluation returns exactly what the computation would
            key = (t, x.tobytes(), stance.tobytes(), forces.tobytes())
            if key != self._memo_key:
                self._memo_tau = self._torques(x, stance, forces.tolist(), t)
                self._memo_key = key
            output.SetFromVector(self._memo_tau)

        def _torques(self, x, stance, forces, t: float) -> np.ndarray:
            """The actuation (12) for the plant state ``x``, generator flags ``stance``, held forces ``forces``
            (8, as a list) at time ``t``: the module docstring's joint control."""
            # every leg holds its own weight (a stance leg then passes the planned force to the trunk unchanged)
            nq = len(x) // 2
            self._plant.SetPositions(self._ctx, self._model, x[:nq])
            hold = -self._plant.CalcGravityGeneralizedForces(self._ctx)[self._jv_generalized]
            k = self.plan.index(t)
            q_ref, qd_ref = self._q_ref_model[k].tolist(), self._qd_ref_model[k].tolist()
            q, qd = x[self._jq].tolist(), x[self._jv].tolist()
            trunk = x[self._bq:self._bq + 3].tolist()
            s, c = leg_trig(q)
            feet = _world_feet(self.spec, s, c, *trunk)
            flags = stance.tolist()
            lift = self.spec.foot_radius
            # the swing's computed torque M_leg(q) qdd_ref: a PD alone lags an accelerating reference by
            # qdd / w^2 (2 cm at a hind foot's touchdown at 8 Hz), and the foot lands late; the mass matrix
            # only when a leg swings
            feedforward = (self.gains.swing_feedforward and self._qdd_ref_model is not None
                           and any(f < 0.5 for f in flags))
            if feedforward:
                qdd_ref = self._qdd_ref_model[k]
                mass = self._plant.CalcMassMatrix(self._ctx)
            tau = []
            for i, leg in enumerate(self.spec.legs):
                j = slice(3 * i, 3 * i + 3)
                kp_st, kd_st, kp_sw, kd_sw = self._gains_by_leg[i]
                down = flags[i] > 0.5 and feet[i][1] - lift < self.gains.touchdown_height
                if down:
                    tau_i = _leg_torques(leg, s[j], c[j], q[j], qd[j], q_ref[j], qd_ref[j], kp_st, kd_st, trunk[2],
                                         forces[2 * i:2 * i + 2], self._posture_lists[i])
                else:
                    q_ref_i = q_ref[j]
                    wt = self._td_weight[k][i]
                    if wt > 0.0 and flags[i] < 0.5:
                        q_ref_i = touchdown_target(leg, q_ref_i, trunk, self._plan_feet_z[k][i], wt,
                                                   self.gains.touchdown_reach)
                    tau_i = _leg_torques(leg, s[j], c[j], q[j], qd[j], q_ref_i, qd_ref[j], kp_sw, kd_sw, trunk[2],
                                         None, None)
                    if feedforward and flags[i] < 0.5:
                        ff = (mass[self._mass_blocks[i]] @ qdd_ref[j]).tolist()
                        tau_i = [tau_i[0] + ff[0], tau_i[1] + ff[1], tau_i[2] + ff[2]]
                tau.extend(tau_i)
            return np.array(tau) + hold

        def solve_counts(self, context) -> tuple[int, int]:
            """(MPC solves, OSQP failures) so far in ``context``."""
            n = context.get_discrete_state(self.groups["solves"]).value()
            return int(n[0]), int(n[1])

    return StackController


StackController = _make_system()

__all__ = ["ReferencePlan", "StackController", "StackGains", "joint_gains", "leg_torques", "mpc_problem",
           "plan_for_profile", "reference_plan", "touchdown_target", "world_feet"]
