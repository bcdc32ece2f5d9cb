"""The planar stack on the free-floating 3-D robot (issue 13; beyond the paper): the sagittal locomotion stack of the
planar base (:mod:`drake_gait.control.stack` with its dynamic plan and receding window) drives the 12 sagittal
joints from the 3-D state projected onto the sagittal plane, and a frontal balance drives the four ab/adduction
joints. The planar base is then the special case of a robot whose roll, yaw and lateral motion are held.

**Contract.**

- :class:`SagittalProjection`: the 3-D plant's state in (quaternion floating base, 16 joints), the planar model's
  state out (its ``planar_base`` (x, z, nose-up pitch) and 12 joints, then their rates), all in the heading frame:
  x the trunk's world x (the window's costs and rows do not depend on it), z its height, pitch the nose-up angle of
  the trunk's x axis over the horizontal (``asin R_20``), vx the trunk origin's speed along the heading, vz its
  vertical speed, the pitch rate the angular velocity about the heading frame's -y.
- :class:`FrontalBalance`: the 3-D state, the generator's ``stance`` (4), the ``lateral_speed`` (m/s) and
  ``yaw_rate`` (rad/s) commands in; the four ab/adduction torques out (LEGS order), before the effort limits:

    stance legs (the schedule's):  tau_i = (K_r roll + D_r roll_rate) / n_stance - L x_i M_z / sum_stance x_j^2
                                           - L F_y / n_stance - d_s qd_i,
                                   M_z = clip(K_y (yaw_cmd - yaw) + D_y (yaw_rate_cmd - yaw_rate), +-f_lat m g x_h),
                                   F_y = clip(m (w_l^2 y_s - 2 zeta w_l (v_y - v_y,cmd)), +-f_lat m g),
                                   y_s = mean_stance (s y_i + L sin(q_i + roll)),
    swing legs:                    tau_i = kp_i (-u roll + asin(dy_i / L) - q_i) + kd_i (-u roll_rate - qd_i),
                                   dy_i = -n y_i + clip(k_y (v_y - v_y,cmd) + k_i e_y + k_w x_i yaw_rate_cmd, +-max_step),

  ``u`` = ``swing_upright``, ``roll``, ``yaw`` the trunk's (ZYX), ``yaw_cmd`` the yaw-rate command integrated from t = 0 (every 10 ms),
  ``v_y`` the trunk's speed across the heading, ``x_i``, ``y_i`` the leg's hip ahead of and beside the trunk origin,
  ``e_y`` the trunk's drift from its commanded path (``v_y - v_y,cmd`` integrated every 10 ms, bounded at
  ``max_step / k_i``), ``k_i = k_y 2 pi lateral_integral`` (0.25 Hz by default; 0: off), ``n`` the share of that offset the feet
  step in toward the mid-line (``narrow``; with ``one_sided_step`` the larger of it and the share of the leg's coming
  stance in the plan's schedule with no foot of the other side down, :func:`one_sided_shares`; with ``single_step``
  the share with no other foot down), ``L`` the standing
  trunk height,
  ``y_s`` the stance feet's centre beside the trunk (the legs as straight rods of length ``L``; with ``s`` =
  ``support_share`` < 1 only that share of the hips' offsets: at 0 the legs' lean alone, so that a pair of feet down
  on one side does not pull the trunk over them), ``m`` the robot's mass.

  ``F_y`` moves the trunk over its stance feet at ``lateral_frequency`` (``w_l``), bounded by ``lateral_force``
  (``f_lat``) of the weight: without it four legs down keep the trunk level but let it slide sideways on them (the
  legs tilting together, roll unchanged); ``M_z`` is bounded as that force at the hips' distance ``x_h`` ahead of
  the trunk origin would turn it. The stance legs together hold the trunk's roll as a second-order response at
  ``roll_frequency`` of the whole robot's roll inertia about the trunk origin (``K_r = I w^2``, ``D_r = 2 zeta I
  w``), and its heading at ``yaw_frequency`` of its yaw inertia, by lateral foot forces ``M_z x_i / sum x_j^2`` (a
  stance leg's hip-roll torque ``tau`` pushes its foot sideways with ``-tau / L``); a swing leg's hip roll puts its
  leg upright in the world, its foot stepped across by Raibert's lateral term (Raibert 1986) and, turning, ahead of
  the turn by ``k_w x_i`` per rad/s (``yaw_step``), at ``swing_frequency`` of the joint's own inertia (the plant's
  mass-matrix diagonal, as the stack's :func:`~drake_gait.control.stack.joint_gains`).

  With ``swing_blend`` ``b`` > 0 (0.5 by default; 0: off) a swing leg's target ``-u roll + asin(dy_i / L)`` is reached from
  the angle ``q_lo`` the leg lifted off at by a minimum-jerk blend over the first ``b`` of its swing (the plan's
  schedule, :func:`swing_progress`), and the PD tracks the blend and its rate.

  With ``lean_compensation`` (on by default; measured in experiments/stack3d/README.md, "The canter's heading")
  a stance leg's lateral force ``f_i = x_i M_z / sum x_j^2 + F_y / n_stance`` is made through the leg's foot
  Jacobian together with the window's planned forces (the ``stance_forces`` input, the stack's ``mpc_forces``):
  ``tau_i = (K_r roll + D_r roll_rate) / n_stance + [-J_i^T R_z(yaw) (fx_i, f_i, fz_i)]_ab - d_s qd_i``, so that a
  leaning leg's hip roll also carries its planned load at its lean (an upright rod's ``-L f_i`` leaves the load to
  push the hip further over: the legs an inverted pendulum in lateral motion and heading). With it and
  ``stance_friction`` ``c`` > 0, ``M_z`` and ``F_y`` are not bounded by ``lateral_force``; each ``f_i`` is bounded by
  ``c fz_i``. With ``yaw_feedforward`` (on by default; "The single supports' yaw") ``M_z`` also cancels the planned
  forward forces' yaw moment at the stance hips: ``M_z += sum_stance y_i fx_i``.
"""

import math
from dataclasses import dataclass

import numpy as np

from .dynamic_plan import check_numbers
from .leg3d import stance_torques
from .stack3d import _rotation_rows, quat_to_rotation


@dataclass
class FrontalGains:
    """The frontal balance's values (module docstring). The defaults are the one configuration of the 3-D scenarios
    and of issue 13's acceptance campaigns: the frequencies and bounds follow the rules stated per field; the five
    options on by default (``lean_compensation``, ``stance_friction`` 0.5, ``lateral_integral`` 0.25 Hz,
    ``swing_blend`` 0.5, ``yaw_feedforward``) were chosen one at a time by the runs in experiments/stack3d/README.md
    ("The canter's heading", "The canter's place", "The single supports' yaw"). (No ``from __future__ import
    annotations``: ``yaml_load_typed`` reads the field types.)"""

    #: the stance legs' hold on the trunk's roll: natural frequency (Hz) of the whole robot's roll inertia
    roll_frequency: float = 3.0
    #: the swing legs' hip-roll PD: natural frequency (Hz) of the joint's own inertia
    swing_frequency: float = 8.0
    #: damping ratio of both
    damping_ratio: float = 1.0
    #: a stance leg's own hip-roll damping, N m s/rad
    stance_damping: float = 5.0
    #: the stance legs' hold on the heading: natural frequency (Hz) of the whole robot's yaw inertia (0: off)
    yaw_frequency: float = 1.5
    #: the stance legs' hold on the trunk's place over its stance feet: natural frequency, Hz, and the lateral force's
    #: bound, a share of the weight
    lateral_frequency: float = 1.0
    lateral_force: float = 0.3
    #: the share of the stance hips' lateral offsets in the stance feet's centre the trunk is held over (0: the
    #: legs' lean alone; 1: the feet's centre, the trunk swaying over each support)
    support_share: float = 0.5
    #: Raibert's lateral step per m/s of lateral-speed error, s, and its bound, m
    lateral_gain: float = 0.1
    max_step: float = 0.1
    #: the lateral step's integral term: the corner frequency, Hz, of a PI on the lateral speed's error, so that a
    #: swing foot also steps by ``lateral_gain 2 pi f`` per m the trunk has drifted from its commanded path (the
    #: error integrated; bounded at ``max_step``); 0: off
    lateral_integral: float = 0.25
    #: the share of the trunk's roll a swing leg's hip roll takes out (1: the leg upright in the world; 0: held to
    #: the trunk, so that a leg lifting from a rolled touchdown does not kick the trunk and in a flight the legs do
    #: not turn against the trunk's roll and drive it on: the legs are 13 of the robot's 21.4 kg)
    swing_upright: float = 0.0
    #: the share of the hip's lateral offset a swing foot steps in toward the mid-line (0: under the hip; 1: on the
    #: mid-line, where a pair of feet down on one side still carries the trunk)
    narrow: float = 0.0
    #: a swing foot's step across per m ahead of the trunk and rad/s of commanded yaw rate, s (0.12: half a stance);
    #: 0 (off) by default: with the other defaults the circle's first 6 s turn at 0.26 rad/s with it, 0.55 without
    #: (the command 0.5; experiments/stack3d/README.md, "The circle")
    yaw_step: float = 0.0
    #: a swing foot steps in toward the mid-line by the share of its coming stance (the plan's schedule) in which no
    #: foot of the other side is down with it (:func:`one_sided_shares`; the larger of it and ``narrow``): a support
    #: on one side alone (a canter's single feet, a lateral pair) then has its feet under the trunk, as Raibert's
    #: virtual leg, and one spanning both sides (a trot's diagonal, a walk's triples) keeps them under the hips
    one_sided_step: bool = False
    #: a swing foot steps in toward the mid-line by the share of its coming stance in which it is the only foot down
    #: (:func:`one_sided_shares` with ``alone``): a canter's and a gallop's single supports then carry the trunk from
    #: under it (Raibert's virtual leg), while a walk's lateral pairs, which one_sided_step also brings in, keep their
    #: feet under the hips
    single_step: bool = False
    #: the share of a swing (the plan's schedule) over which a swing leg's hip-roll target moves from the angle the
    #: leg lifted off at to its step, as a minimum-jerk blend (:func:`swing_progress`), so that a leg leaning at
    #: lift-off is not snapped upright by the whole PD at once (its reaction a kick on the trunk); 0: at once
    swing_blend: float = 0.5
    #: a stance leg's lateral force made through the leg's foot Jacobian with the window's planned forward and vertical
    #: forces (``-J^T f``: the hip roll then also carries the planned load at the leg's lean), rather than as ``-tau / L``
    #: of an upright rod, under which a leaning leg's load pushes its hip further over (the legs an inverted pendulum
    #: in lateral motion and heading, stiffer the heavier a single foot's load)
    lean_compensation: bool = True
    #: with ``lean_compensation``: a stance foot's lateral force bounded by this share of its planned vertical load (a
    #: friction coefficient: the heading and lateral holds then ask as much as that foot's load allows, a single
    #: foot's 2-3 weights in a canter, rather than ``lateral_force`` of one weight shared); 0: ``lateral_force``'s bounds
    stance_friction: float = 0.5
    #: with ``lean_compensation``: the heading hold also cancels the yaw moment of the window's planned forward forces
    #: at the stance hips' lateral offsets (``M_z += sum_stance y_i fx_i``), which a single support on one side (a
    #: canter's, a gallop's) makes and the hold otherwise meets only by feedback (on: the paper ramp's whole 20 s
    #: without a fall, where the configuration without it falls at 16.7 s in the canter-gallop change)
    yaw_feedforward: bool = True

    def validate(self, where: str = "frontal") -> None:
        rules = {
            "roll_frequency": (lambda v: 0.0 < v <= 50.0, "must be in (0, 50] Hz"),
            "swing_frequency": (lambda v: 0.0 < v <= 50.0, "must be in (0, 50] Hz"),
            "damping_ratio": (lambda v: 0.0 < v <= 5.0, "must be in (0, 5]"),
            "stance_damping": (lambda v: 0.0 <= v <= 1000.0, "must be in [0, 1000] N m s/rad"),
            "yaw_frequency": (lambda v: 0.0 <= v <= 50.0, "must be in [0, 50] Hz (0: off)"),
            "lateral_gain": (lambda v: 0.0 <= v <= 2.0, "must be in [0, 2] s"),
            "yaw_step": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1] s"),
            "narrow": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1]"),
            "swing_upright": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1]"),
            "lateral_frequency": (lambda v: 0.0 <= v <= 20.0, "must be in [0, 20] Hz"),
            "lateral_force": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1] of the weight"),
            "support_share": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1]"),
            "stance_friction": (lambda v: 0.0 <= v <= 2.0, "must be in [0, 2] (a friction coefficient)"),
            "max_step": (lambda v: 0.0 <= v <= 0.3, "must be in [0, 0.3] m"),
            "lateral_integral": (lambda v: 0.0 <= v <= 10.0, "must be in [0, 10] Hz (0: off)"),
            "swing_blend": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1] of the swing (0: off)"),
        }
        check_numbers(self, rules, where)
        for name in ("one_sided_step", "single_step", "lean_compensation", "yaw_feedforward"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{where}.{name} = {getattr(self, name)!r}: must be true or false")
        if self.yaw_feedforward and not self.lean_compensation:
            raise ValueError(f"{where}.yaw_feedforward = true needs {where}.lean_compensation: true (it reads the planned "
                             "forces)")
        if self.stance_friction > 0.0 and not self.lean_compensation:
            raise ValueError(f"{where}.stance_friction = {self.stance_friction!r} needs {where}.lean_compensation: true "
                             "(it bounds the lateral forces that the leg's Jacobian makes)")


def one_sided_shares(stance, side, alone: bool = False) -> np.ndarray:
    """(n, 4): for each sample of a schedule ``stance`` ((n, 4) bool, LEGS order) and each leg in swing there, the
    share of the leg's next stance's samples in which no leg of the other side (``side``: (4,) the sign of each
    leg's hip offset, left +) is down (``one_sided_step``), or with ``alone`` no other leg at all (``single_step``);
    0 where the leg is down or has no next stance."""
    down = np.asarray(stance, dtype=bool)
    side = np.sign(np.asarray(side, dtype=float))
    n = down.shape[0]
    out = np.zeros((n, down.shape[1]))
    for i in range(down.shape[1]):
        others = np.arange(down.shape[1]) != i if alone else side != side[i]
        other = down[:, others].any(axis=1)
        k = n
        share = 0.0
        while k > 0:  # backwards: each swing sample takes the share of the stance that follows it
            k -= 1
            if down[k, i]:
                end = k + 1
                while k > 0 and down[k - 1, i]:
                    k -= 1
                share = float(np.mean(~other[k:end]))
            else:
                out[k, i] = share
    return out


def swing_progress(stance) -> tuple[np.ndarray, np.ndarray]:
    """((n, 4), (n, 4)): for each sample of a schedule ``stance`` ((n, 4) bool, LEGS order) and each leg in swing
    there, how far through its swing it is (the samples since lift-off over the swing's samples, in [0, 1)) and the
    swing's length in samples (a swing the schedule does not end: to its end); 0 and 0 where the leg is down."""
    down = np.asarray(stance, dtype=bool)
    n = down.shape[0]
    progress, length = np.zeros(down.shape), np.zeros(down.shape)
    for i in range(down.shape[1]):
        k = 0
        while k < n:
            if down[k, i]:
                k += 1
                continue
            end = k
            while end < n and not down[end, i]:
                end += 1
            progress[k:end, i] = (np.arange(k, end) - k) / (end - k)
            length[k:end, i] = end - k
            k = end
    return progress, length


def _min_jerk(sigma: float) -> tuple[float, float]:
    """The minimum-jerk blend from 0 to 1 and its derivative over ``sigma`` in [0, 1] (1 past it)."""
    if sigma >= 1.0:
        return 1.0, 0.0
    s = max(sigma, 0.0)
    return s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * (1.0 - s) ** 2


def heading_frame_state(q_wxyz, p, w_world, v_world):
    """(roll, nose-up pitch, yaw), the angular velocity (roll rate, nose-up pitch rate, yaw rate) and the
    translational velocity (along, across, up) in the heading frame of a free body at orientation ``q_wxyz``
    (the rotation as :func:`~drake_gait.control.stack3d.quat_to_rotation`, the angles as its ``rpy_from_rotation``,
    the pitch's sign turned nose-up as the planar base's)."""
    r = _rotation_rows(*(float(a) for a in q_wxyz))
    yaw = math.atan2(r[1][0], r[0][0])
    roll = math.atan2(r[2][1], r[2][2])
    pitch_up = math.asin(max(-1.0, min(1.0, r[2][0])))
    c, s = math.cos(yaw), math.sin(yaw)
    wx, wy, wz = (float(a) for a in w_world)
    vx, vy, vz = (float(a) for a in v_world)
    return ((roll, pitch_up, yaw), (c * wx + s * wy, -(-s * wx + c * wy), wz), (c * vx + s * vy, -s * vx + c * vy, vz))


def _make_systems():
    from pydrake.systems.framework import BasicVector, LeafSystem

    class SagittalProjection(LeafSystem):
        """The 3-D state -> the planar model's state (module docstring)."""

        def __init__(self, plant3d, model3d, plant2d, model2d, joint_names):
            super().__init__()
            nq3, nq2 = plant3d.num_positions(), plant2d.num_positions()
            base = plant3d.GetBodyByName("trunk", model3d)
            if not base.is_floating_base_body():
                raise ValueError("SagittalProjection: the 3-D model's trunk must be a free body (plant.base: free)")
            self._q_base = base.floating_positions_start()
            self._v_base = nq3 + base.floating_velocities_start_in_v()
            planar = plant2d.GetJointByName("planar_base", model2d)
            self._q2_base, self._v2_base = planar.position_start(), nq2 + planar.velocity_start()
            self._src_q = [plant3d.GetJointByName(j, model3d).position_start() for j in joint_names]
            self._src_v = [nq3 + plant3d.GetJointByName(j, model3d).velocity_start() for j in joint_names]
            self._dst_q = [plant2d.GetJointByName(j, model2d).position_start() for j in joint_names]
            self._dst_v = [nq2 + plant2d.GetJointByName(j, model2d).velocity_start() for j in joint_names]
            self._n_out = plant2d.num_multibody_states()
            self._in = self.DeclareVectorInputPort("plant_state", plant3d.num_multibody_states())
            self.DeclareVectorOutputPort("planar_state", self._n_out, self._calc)

        def project(self, x3) -> np.ndarray:
            x3 = np.asarray(x3, dtype=float)
            qb, vb = self._q_base, self._v_base
            (_, pitch, _), (_, pitch_rate, _), (v_along, _, v_up) = heading_frame_state(
                x3[qb:qb + 4], x3[qb + 4:qb + 7], x3[vb:vb + 3], x3[vb + 3:vb + 6])
            out = np.zeros(self._n_out)
            out[self._q2_base:self._q2_base + 3] = (x3[qb + 4], x3[qb + 6], pitch)
            out[self._v2_base:self._v2_base + 3] = (v_along, v_up, pitch_rate)
            out[self._dst_q] = x3[self._src_q]
            out[self._dst_v] = x3[self._src_v]
            return out

        def _calc(self, context, output: BasicVector) -> None:
            output.SetFromVector(self.project(self._in.Eval(context)))

    class FrontalBalance(LeafSystem):
        """The ab/adduction torques of the module docstring."""

        def __init__(self, plant3d, model3d, abduction_joints, gains: FrontalGains, standing_height: float,
                     legs=None, schedule=None):
            super().__init__()
            gains.validate("controller.frontal")
            self.gains = gains
            nq3 = plant3d.num_positions()
            base = plant3d.GetBodyByName("trunk", model3d)
            self._q_base = base.floating_positions_start()
            self._v_base = nq3 + base.floating_velocities_start_in_v()
            joints = [plant3d.GetJointByName(j, model3d) for j in abduction_joints]
            self._jq = [j.position_start() for j in joints]
            self._jv = [nq3 + j.velocity_start() for j in joints]
            ctx = plant3d.CreateDefaultContext()
            m = plant3d.CalcMassMatrix(ctx)
            inertia = np.array([m[j.velocity_start(), j.velocity_start()] for j in joints])
            w_sw = 2.0 * math.pi * gains.swing_frequency
            self._kp = (inertia * w_sw * w_sw).tolist()
            self._kd = (2.0 * gains.damping_ratio * inertia * w_sw).tolist()
            bodies = [plant3d.get_body(b) for b in plant3d.GetBodyIndices(model3d)]
            spatial = plant3d.CalcSpatialInertia(ctx, base.body_frame(), [b.index() for b in bodies])
            moments = spatial.CalcRotationalInertia().get_moments()
            self.roll_inertia, self.yaw_inertia = float(moments[0]), float(moments[2])
            w_r = 2.0 * math.pi * gains.roll_frequency
            self._k_roll = self.roll_inertia * w_r * w_r
            self._d_roll = 2.0 * gains.damping_ratio * self.roll_inertia * w_r
            # per leg the (abduction, 3 sagittal) positions in the 3-D state, for the foot Jacobian
            self._legs = list(legs) if legs is not None else None
            if self._legs is not None:
                self._leg_q = [[plant3d.GetJointByName(n, model3d).position_start()
                                for n in (leg.abduction.joint,) + tuple(leg.joints)] for leg in self._legs]
            elif gains.lean_compensation:
                raise ValueError("FrontalBalance: lean_compensation needs the legs (the 3-D spec's)")
            w_y = 2.0 * math.pi * gains.yaw_frequency
            self._k_yaw = self.yaw_inertia * w_y * w_y
            self._d_yaw = 2.0 * gains.damping_ratio * self.yaw_inertia * w_y
            trunk_pose = plant3d.EvalBodyPoseInWorld(ctx, base)
            hips = [trunk_pose.inverse().multiply(plant3d.EvalBodyPoseInWorld(ctx, j.child_body()).translation())
                    for j in joints]
            self._x, self._y = [float(h[0]) for h in hips], [float(h[1]) for h in hips]
            # the one-sided shares per sample of the plan's schedule ((dt, (n, 4) stance), one_sided_step)
            self._shares = None
            if gains.one_sided_step or gains.single_step:
                if schedule is None:
                    which = "one_sided_step" if gains.one_sided_step else "single_step"
                    raise ValueError(f"FrontalBalance: {which} needs the schedule (the plan's dt and stance)")
                self._dt = float(schedule[0])
                # one-sided supports include the single ones, so one_sided_step's shares are the larger
                self._shares = one_sided_shares(schedule[1], self._y, alone=not gains.one_sided_step)
            self._schedule_samples = len(schedule[1]) if schedule is not None else 0
            self._progress = None
            if gains.swing_blend > 0.0:
                if schedule is None:
                    raise ValueError("FrontalBalance: swing_blend needs the schedule (the plan's dt and stance)")
                self._dt = float(schedule[0])
                self._progress, self._swing_length = swing_progress(schedule[1])
            self._height = float(standing_height)
            self.mass = float(spatial.get_mass())
            w_l = 2.0 * math.pi * gains.lateral_frequency
            self._k_lat, self._d_lat = self.mass * w_l * w_l, 2.0 * gains.damping_ratio * self.mass * w_l
            self._f_lat = gains.lateral_force * self.mass * 9.81
            self._m_yaw = self._f_lat * max(abs(x) for x in self._x)
            self._state_in = self.DeclareVectorInputPort("plant_state", plant3d.num_multibody_states())
            self._stance_in = self.DeclareVectorInputPort("stance", 4)
            self._lateral_in = self.DeclareVectorInputPort("lateral_speed", 1)
            self._yaw_rate_in = self.DeclareVectorInputPort("yaw_rate", 1)
            if gains.lean_compensation:
                # the planned stance forces, per leg (fx, fz), N, heading frame (the planar stack's mpc_forces)
                self._forces_in = self.DeclareVectorInputPort("stance_forces", 8)
            # the commanded heading: the yaw-rate command integrated
            self._heading = self.DeclareDiscreteState(np.zeros(1))
            # the trunk's drift across its commanded path: the lateral speed's error integrated (lateral_integral)
            self._k_int = gains.lateral_gain * 2.0 * math.pi * gains.lateral_integral
            self._drift = self.DeclareDiscreteState(np.zeros(1))
            # each leg's hip-roll angle when it was last down (swing_blend's start)
            self._lift_off = self.DeclareDiscreteState(np.zeros(4))
            self._period = 0.01
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._integrate)
            self.DeclareVectorOutputPort("abduction_torque", 4, self._calc)

        def _integrate(self, context, discrete):
            psi = context.get_discrete_state(self._heading).value()[0]
            rate = float(self._yaw_rate_in.Eval(context)[0])
            discrete.get_mutable_vector(self._heading).SetFromVector([psi + self._period * rate])
            if self._progress is not None:
                x3 = np.asarray(self._state_in.Eval(context), dtype=float)
                last = np.array(context.get_discrete_state(self._lift_off).value())
                for i, s in enumerate(self._stance_in.Eval(context)):
                    if s > 0.5:
                        last[i] = x3[self._jq[i]]
                discrete.get_mutable_vector(self._lift_off).SetFromVector(last)
            if self._k_int > 0.0:
                x3 = np.asarray(self._state_in.Eval(context), dtype=float)
                qb, vb = self._q_base, self._v_base
                _, _, (_, v_across, _) = heading_frame_state(x3[qb:qb + 4], x3[qb + 4:qb + 7], x3[vb:vb + 3],
                                                             x3[vb + 3:vb + 6])
                e = context.get_discrete_state(self._drift).value()[0]
                e += self._period * (v_across - float(self._lateral_in.Eval(context)[0]))
                bound = self.gains.max_step / self._k_int  # (no wind-up past the largest step)
                discrete.get_mutable_vector(self._drift).SetFromVector([max(-bound, min(bound, e))])

        def torques(self, x3, stance, lateral_speed: float, yaw_rate: float = 0.0, heading: float = 0.0,
                    forces=None, time: float = 0.0, drift: float = 0.0, lift_off=None) -> np.ndarray:
            """The four torques of the module docstring at the 3-D state ``x3``, schedule ``stance`` and the
            commands (lateral speed m/s, yaw rate rad/s, heading rad); ``forces`` (8: the planned (fx, fz) per leg,
            N, heading frame) is used with ``lean_compensation`` (None: zero), ``time`` (s, the schedule's) with
            ``one_sided_step`` and ``swing_blend``, ``drift`` (m, the lateral speed's error integrated) with
            ``lateral_integral``, ``lift_off`` (4, rad: each leg's hip roll when last down) with ``swing_blend``."""
            x3 = np.asarray(x3, dtype=float)
            qb, vb, g = self._q_base, self._v_base, self.gains
            (roll, _, yaw), (roll_rate, _, yaw_rate_now), (_, v_across, _) = heading_frame_state(
                x3[qb:qb + 4], x3[qb + 4:qb + 7], x3[vb:vb + 3], x3[vb + 3:vb + 6])
            down = [bool(s > 0.5) for s in stance]
            n_down = sum(down)
            hold = (self._k_roll * roll + self._d_roll * roll_rate) / n_down if n_down else 0.0
            yaw_error = math.remainder(heading - yaw, 2.0 * math.pi)
            m_z = self._k_yaw * yaw_error + self._d_yaw * (yaw_rate - yaw_rate_now)
            if g.yaw_feedforward and forces is not None:
                m_z += sum(self._y[i] * float(forces[2 * i]) for i in range(4) if down[i])
            by_friction = g.stance_friction > 0.0  # (validate: only with lean_compensation)
            if not by_friction:
                m_z = max(-self._m_yaw, min(self._m_yaw, m_z))
            xx = sum(self._x[i] ** 2 for i in range(4) if down[i])
            dy0 = g.lateral_gain * (v_across - lateral_speed) + self._k_int * drift
            f_y, L = 0.0, self._height
            if n_down:
                y_s = sum(g.support_share * self._y[i] + L * math.sin(float(x3[self._jq[i]]) + roll)
                          for i in range(4) if down[i]) / n_down
                f_y = self._k_lat * y_s - self._d_lat * (v_across - lateral_speed)
                if not by_friction:
                    f_y = max(-self._f_lat, min(self._f_lat, f_y))
            narrow = [g.narrow] * 4
            k = 0
            if self._shares is not None or self._progress is not None:
                k = min(max(int(round(time / self._dt)), 0), self._schedule_samples - 1)
            if self._shares is not None:
                narrow = [max(g.narrow, float(v)) for v in self._shares[k]]
            rot = quat_to_rotation(x3[qb:qb + 4]) if g.lean_compensation else None
            heading_cs = (math.cos(yaw), math.sin(yaw))
            tau = np.zeros(4)
            for i in range(4):
                if down[i]:
                    tau[i] = self._stance_torque(i, x3, hold, self._x[i] * m_z / xx + f_y / n_down, forces, rot, heading_cs)
                else:
                    dy = -narrow[i] * self._y[i] + max(-g.max_step, min(g.max_step, dy0 + g.yaw_step * self._x[i] * yaw_rate))
                    tau[i] = self._swing_torque(i, x3, dy, roll, roll_rate, k, lift_off)
            return tau

        def _stance_torque(self, i: int, x3, hold: float, f_lat: float, forces, rot, heading_cs) -> float:
            """Stance leg ``i``'s hip-roll torque (module docstring): its share ``hold`` of the roll hold, the lateral
            force ``f_lat`` (N, across the heading: the heading and place holds' share) made as an upright rod's
            ``-L f_lat`` or, with ``lean_compensation``, through the foot Jacobian with the planned ``forces`` (the
            trunk's rotation ``rot``, the cosine and sine of its yaw ``heading_cs``), and the leg's own damping."""
            g = self.gains
            qd = float(x3[self._jv[i]])
            if not g.lean_compensation:
                return hold + -self._height * f_lat - g.stance_damping * qd
            fx, fz = (float(forces[2 * i]), float(forces[2 * i + 1])) if forces is not None else (0.0, 0.0)
            if g.stance_friction > 0.0:
                bound = g.stance_friction * max(fz, 0.0)
                f_lat = max(-bound, min(bound, f_lat))
            cy, sy = heading_cs
            f = np.array([cy * fx - sy * f_lat, sy * fx + cy * f_lat, fz])
            push = float(stance_torques(self._legs[i], np.asarray(x3[self._leg_q[i]], dtype=float), f, rot)[0])
            return hold + push - g.stance_damping * qd

        def _swing_torque(self, i: int, x3, dy: float, roll: float, roll_rate: float, k: int, lift_off) -> float:
            """Swing leg ``i``'s hip-roll PD (module docstring) toward the angle that steps its foot ``dy`` (m) across
            the hip, ``swing_upright`` of the trunk's ``roll`` taken out; with ``swing_blend`` the target is reached
            from the leg's ``lift_off`` angle over the blend (``k``: the schedule's sample)."""
            g = self.gains
            q, qd = float(x3[self._jq[i]]), float(x3[self._jv[i]])
            step = math.asin(max(-1.0, min(1.0, dy / self._height)))
            u = g.swing_upright
            target, rate = -u * roll + step, -u * roll_rate
            if self._progress is not None and self._swing_length[k, i] > 0.0:
                q0 = float(lift_off[i]) if lift_off is not None else 0.0
                span = g.swing_blend * self._swing_length[k, i] * self._dt
                h, dh = _min_jerk(self._progress[k, i] / g.swing_blend)
                target, rate = q0 + (target - q0) * h, rate * h + (target - q0) * dh / span
            return self._kp[i] * (target - q) + self._kd[i] * (rate - qd)

        def _calc(self, context, output: BasicVector) -> None:
            output.SetFromVector(self.torques(self._state_in.Eval(context), self._stance_in.Eval(context),
                                              float(self._lateral_in.Eval(context)[0]),
                                              float(self._yaw_rate_in.Eval(context)[0]),
                                              float(context.get_discrete_state(self._heading).value()[0]),
                                              self._forces_in.Eval(context) if self.gains.lean_compensation else None,
                                              context.get_time(),
                                              float(context.get_discrete_state(self._drift).value()[0]),
                                              context.get_discrete_state(self._lift_off).value()))

    return SagittalProjection, FrontalBalance


SagittalProjection, FrontalBalance = _make_systems()


def add_sagittal_stack(builder, plant3d, model3d, spec3d, sagittal, frontal: FrontalGains, plant_config, params,
                       speeds, generator, lateral_port, yaw_rate_port, standing_height: float):
    """Add to ``builder`` the planar stack ``sagittal`` (a :class:`~drake_gait.controllers.Stack` with its dynamic
    plan and receding window) on the 3-D plant through :class:`SagittalProjection`, and :class:`FrontalBalance`,
    their torques muxed in the 3-D actuators' order (the 12 sagittal joints, then the 4 ab/adduction joints). The
    planar model the window plans with is built beside it (``plant_config``'s time step and contact), not
    simulated. Returns (the 16 torques' output port, the stack system, the planar plant and its builder)."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Multiplexer

    from ..closed_loop import _add_ground, ground_stiffness
    from ..core.generator import generate
    from ..model import QUADRUPED_JOINT_MAP, add_quadruped
    from ..robots import ROBOTS
    from .receding import receding_controller
    from .stack import StackController, reference_plan

    spec2d = ROBOTS["table3"]()
    side = DiagramBuilder()
    plant2d, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=plant_config.time_step,
                                                        discrete_contact_approximation="sap", contact_model="point"),
                                   side)
    model2d = add_quadruped(plant2d, "planar", plant_config.contact_params())
    _add_ground(plant2d, plant_config)
    plant2d.Finalize()
    k_ground = ground_stiffness(plant_config)
    speeds = np.asarray(speeds, dtype=float)
    initial_speed = float(speeds[0]) if plant_config.initial_speed_from_command else 0.0
    plan = reference_plan(generate(speeds, params), spec2d, plant2d, model2d, sagittal.retarget,
                          smoothing=sagittal.gains.reference_smoothing, dynamic=sagittal.dynamic_plan,
                          initial_speed=initial_speed, ground_stiffness=k_ground)
    if sagittal.receding.enabled:
        system = receding_controller(plant2d, model2d, spec2d, plan, QUADRUPED_JOINT_MAP, sagittal.gains,
                                     sagittal.receding, sagittal.dynamic_plan, ground_stiffness=k_ground)
    else:
        system = StackController(plant2d, model2d, spec2d, plan, QUADRUPED_JOINT_MAP, sagittal.gains)
    stack = builder.AddSystem(system)
    stack.set_name("stack")
    project = builder.AddSystem(SagittalProjection(plant3d, model3d, plant2d, model2d, spec2d.joint_names))
    project.set_name("sagittal_projection")
    builder.Connect(plant3d.get_state_output_port(), project.get_input_port())
    builder.Connect(project.get_output_port(), stack.GetInputPort("plant_state"))
    builder.Connect(generator.GetOutputPort("stance"), stack.GetInputPort("stance"))
    balance = builder.AddSystem(FrontalBalance(plant3d, model3d, [leg.abduction.joint for leg in spec3d.legs], frontal,
                                               standing_height, legs=spec3d.legs, schedule=(plan.dt, plan.stance)))
    balance.set_name("frontal_balance")
    builder.Connect(plant3d.get_state_output_port(), balance.GetInputPort("plant_state"))
    builder.Connect(generator.GetOutputPort("stance"), balance.GetInputPort("stance"))
    builder.Connect(lateral_port, balance.GetInputPort("lateral_speed"))
    builder.Connect(yaw_rate_port, balance.GetInputPort("yaw_rate"))
    if frontal.lean_compensation:
        builder.Connect(stack.GetOutputPort("mpc_forces"), balance.GetInputPort("stance_forces"))
    sagittal_port = stack.GetOutputPort("actuation")
    mux = builder.AddSystem(Multiplexer([12, 4]))
    mux.set_name("sagittal_frontal_torques")
    builder.Connect(sagittal_port, mux.get_input_port(0))
    builder.Connect(balance.GetOutputPort("abduction_torque"), mux.get_input_port(1))
    return mux.get_output_port(), stack, plant2d, side


__all__ = ["FrontalBalance", "FrontalGains", "SagittalProjection", "add_sagittal_stack", "heading_frame_state",
           "one_sided_shares", "swing_progress"]
