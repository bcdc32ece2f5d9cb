"""The physical loop: generator -> joint references -> MultibodyPlant (SAP) on flat ground.

``build_closed_loop`` adds the plant (:class:`PlantConfig`), the ground, the quadruped of a robot spec
(:mod:`drake_gait.robots`), three sensors (foot contact, foot height, trunk state) and the controller
choice (:mod:`drake_gait.controllers`, each put in by its ``_apply_*`` function) into a caller's
DiagramBuilder and wires the generator's outputs to it (``desired_state``: 24, ``[q_model; qdot_model]``
in the robot's joint order).
The paper's gains (eq 27: Kp = 15000, Kd = 2500) at a 1 ms step are stable only as the plant's own
implicit PD (``PdControllerGains`` on the actuators, solved inside SAP); an explicit PD system at those
gains diverges, so the explicit option holds its own, smaller gains. ``initialize`` poses the robot,
``add_fall_monitor`` stops a run at a fall.

These are the parts; the one way to build, run and log a whole scenario is ``drake_gait.run.simulate``
(what ``drake-gait run``, campaigns, the tests and the benchmarks call). docs/closed-loop.md describes
the loop; its history is in experiments/locomotion/findings.md.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import HalfSpace, ProximityProperties, SceneGraph
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import PidController
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.primitives import Adder, Demultiplexer, MatrixGain, Saturation, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from .controllers import Controller, ExplicitPd, PitchBalance, PlantPd, Stack, WholeBody, stance_band
from .controllers import StanceLayer as StanceLayerConfig
from .core.generator import GaitTrajectory
from .core.params import LEGS, GaitParams
from .joint_map import JointMap
from .model import QUADRUPED_JOINT_MAP, ContactParams, add_quadruped, set_base_pose, set_leg_positions, standing_height
from .robots import ROBOTS, QuadrupedSpec, table3


@dataclass
class PlantConfig:
    """The plant of the closed loop: physics, contact, base and pose (loadable with pydrake's
    yaml_load_typed). The controller is the scenario's ``controller`` (:mod:`drake_gait.controllers`)."""

    #: "planar" (x, z, pitch: the paper's sagittal model) or "free" (6 dof)
    base: str = "planar"
    #: discrete step of the plant (SAP), s
    time_step: float = 0.001
    #: MultibodyPlantConfig.use_sampled_output_ports. False: the plant's step at t_k reads the
    #: generator's sample k (the GaitGenerator updates before the plant at each instant), exactly as
    #: the offline stand-in (trajectory_generator, hold="foh") feeds it, so either generator drives one
    #: physics. True (Drake's default) delays the reference one sample, which alone moved the
    #: paper-faithful trot.yaml's pitch-over from none (8 s) to 2.1 s
    sampled_output_ports: bool = False
    #: scales every actuator's effort limit (models/quadruped.sdf holds the nominal values)
    effort_scale: float = 1.0
    #: Coulomb friction of feet and ground
    friction: float = 1.0
    #: compliant point contact of the feet, N/m, and its Hunt-Crossley dissipation, s/m
    contact_stiffness: float = 5.0e4
    contact_dissipation: float = 2.0
    #: SAP's contact dissipation time scale, s
    contact_relaxation_time: float = 0.01
    #: MultibodyPlantConfig.sap_near_rigid_threshold (SAP's near-rigid contact regime; 0 = off)
    sap_near_rigid_threshold: float = 1.0
    #: initial trunk height, m; 0 = put the lowest foot exactly on the ground
    initial_height: float = 0.0
    #: start with the trunk moving at the first commanded speed (a walk started from rest needs
    #: a few strides to spin up, which a constant-speed experiment does not want)
    initial_speed_from_command: bool = True
    #: a foot counts as in contact above this normal force, N
    contact_force_threshold: float = 1.0
    #: scales the trunk's mass (robustness runs: a payload the controller does not know; its inertia scales with
    #: it, the COM stays), set on the context when the run is initialized
    trunk_mass_scale: float = 1.0

    def contact_params(self) -> ContactParams:
        # (float(): SceneGraph's proximity properties are typed; an int from Python code would be
        # stored as an object and refused when the contact model reads it)
        return ContactParams(friction=float(self.friction), stiffness=float(self.contact_stiffness),
                             dissipation=float(self.contact_dissipation),
                             relaxation_time=float(self.contact_relaxation_time))

    def validate(self) -> None:
        if self.base not in ("planar", "free"):
            raise ValueError(f"PlantConfig.base = {self.base!r} must be 'planar' or 'free'")
        if not self.time_step > 0.0:
            raise ValueError(f"PlantConfig.time_step = {self.time_step!r} must be > 0 s (SAP is discrete)")
        if not (isinstance(self.trunk_mass_scale, (int, float)) and 0.5 <= self.trunk_mass_scale <= 2.0):
            raise ValueError(f"PlantConfig.trunk_mass_scale = {self.trunk_mass_scale!r} must be in [0.5, 2]")


def validate_controller(controller: Controller, config: PlantConfig) -> None:
    """Raise ValueError ``"controller.<key> = <value> must ..."`` (or naming the plant key) when ``controller``
    is out of its ranges or does not fit the plant ``config``."""
    controller.validate("controller")
    # (PitchBalance's planar base is checked when the diagram is built, _apply_pitch_balance)
    if isinstance(controller, (StanceLayerConfig, WholeBody, Stack)) and config.base != "planar":
        raise ValueError(f"PlantConfig.base = {config.base!r} must be 'planar' under controller "
                         f"!{type(controller).__name__} (it reads the planar joint)")


@dataclass
class ClosedLoop:
    """Handles to what ``build_closed_loop`` added."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model: object  # ModelInstanceIndex
    controller: object  # the PidController (ExplicitPd) or None
    foot_contact: "FootContactSensor"
    foot_height: "FootHeightSensor"
    trunk_state: "TrunkStateSensor"
    generator: object
    config: PlantConfig
    balance: object = None  # the balance Adder (its output feeds the plant) under PitchBalance
    stance_layer: object = None  # the StanceLayer (its output feeds the plant) under StanceLayer or WholeBody
    stack: object = None  # the StackController (its actuation feeds the plant) under Stack
    speeds: object = None  # the commanded speed at every generator sample over the run (Stack's plan), m/s
    controller_config: Controller = field(default_factory=PlantPd)
    robot: QuadrupedSpec = field(default_factory=table3)
    joint_map: JointMap = field(default_factory=lambda: QUADRUPED_JOINT_MAP)


# ---------------------------------------------------------------------------------------------
# Sensors
# ---------------------------------------------------------------------------------------------


class FootContactSensor(LeafSystem):
    """Measured foot contact from the plant's contact results.

    Input ``contact_results``. Outputs ``foot_contact`` (4: 1.0 when the foot's sphere presses on
    the ground with more than ``threshold`` N, LEGS order LF, LH, RF, RH),
    ``body_contact`` (1: 1.0 when any other body of the robot touches the ground: a fall) and ``foot_force``
    (8: the ground's force on each foot, world fx and fz, N). The feet are
    ``robot``'s (default :func:`~drake_gait.robots.table3`).
    """

    def __init__(self, plant: MultibodyPlant, model, threshold: float = 1.0, robot: QuadrupedSpec | None = None):
        super().__init__()
        self._threshold = float(threshold)
        robot = robot or table3()
        self._feet = {int(plant.GetBodyByName(n, model).index()): i for i, n in enumerate(robot.foot_names)}
        self._robot = {int(i) for i in plant.GetBodyIndices(model)}
        self._world = int(plant.world_body().index())
        self.DeclareAbstractInputPort("contact_results", plant.get_contact_results_output_port().Allocate())
        self.DeclareVectorOutputPort("foot_contact", 4, self._calc_feet)
        self.DeclareVectorOutputPort("body_contact", 1, self._calc_body)
        self.DeclareVectorOutputPort("foot_force", 8, self._calc_force)

    def _calc_force(self, context, output: BasicVector) -> None:
        """(fx, fz) per foot, N, world: the ground's force on the foot (LEGS order)."""
        out = np.zeros(8)
        results = self.get_input_port(0).Eval(context)
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            a, b = int(info.bodyA_index()), int(info.bodyB_index())
            # contact_force() is the force on body B
            for body, sign in ((b, 1.0), (a, -1.0)):
                i = self._feet.get(body)
                if i is not None and self._world in (a, b):
                    f = sign * np.asarray(info.contact_force())
                    out[2 * i] += f[0]
                    out[2 * i + 1] += f[2]
        output.SetFromVector(out)

    def _pairs(self, context):
        results = self.get_input_port(0).Eval(context)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            a, b = int(info.bodyA_index()), int(info.bodyB_index())
            if self._world not in (a, b):
                continue
            body = b if a == self._world else a
            yield body, abs(float(info.point_pair().nhat_BA_W @ info.contact_force()))

    def _calc_feet(self, context, output: BasicVector) -> None:
        out = np.zeros(4)
        for body, fn in self._pairs(context):
            i = self._feet.get(body)
            if i is not None and fn > self._threshold:
                out[i] = 1.0
        output.SetFromVector(out)

    def _calc_body(self, context, output: BasicVector) -> None:
        hit = any(body in self._robot and body not in self._feet and fn > self._threshold
                  for body, fn in self._pairs(context))
        output.SetFromVector([1.0 if hit else 0.0])


class FootHeightSensor(LeafSystem):
    """Measured foot height from the plant's body poses.

    Input ``body_poses``. Output ``foot_height`` (4, m, LEGS order): the lowest point of each foot
    sphere above the ground plane z = 0 (negative while the compliant contact is pressed in). The
    footfall metrics use it to tell a step (the foot lifted) from a contact lost in place
    (:func:`drake_gait.metrics.touchdowns`). The feet, their spheres' centres (``segments[2]`` below the
    foot body's origin) and radius are ``robot``'s (default :func:`~drake_gait.robots.table3`).
    """

    def __init__(self, plant: MultibodyPlant, model, robot: QuadrupedSpec | None = None):
        super().__init__()
        robot = robot or table3()
        self._feet = [int(plant.GetBodyByName(n, model).index()) for n in robot.foot_names]
        self._offset = [np.array([0.0, 0.0, -leg.segments[2]]) for leg in robot.legs]
        self._radius = robot.foot_radius
        self.DeclareAbstractInputPort("body_poses", plant.get_body_poses_output_port().Allocate())
        self.DeclareVectorOutputPort("foot_height", 4, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        poses = self.get_input_port(0).Eval(context)
        output.SetFromVector([poses[b].multiply(p)[2] - self._radius for b, p in zip(self._feet, self._offset)])


#: layout of TrunkStateSensor's output
TRUNK_STATE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz")


class TrunkStateSensor(LeafSystem):
    """Trunk pose and velocity in the world, for either base.

    Output ``trunk_state`` (12): position (m), roll-pitch-yaw (rad, Drake's body-fixed X-Y-Z
    convention: pitch is about +y, so nose *down* is positive), linear and angular velocity, of
    ``robot``'s trunk (default :func:`~drake_gait.robots.table3`).
    """

    def __init__(self, plant: MultibodyPlant, model, robot: QuadrupedSpec | None = None):
        super().__init__()
        self._trunk = int(plant.GetBodyByName((robot or table3()).trunk, model).index())
        self.DeclareAbstractInputPort("body_poses", plant.get_body_poses_output_port().Allocate())
        self.DeclareAbstractInputPort("body_spatial_velocities",
                                      plant.get_body_spatial_velocities_output_port().Allocate())
        self.DeclareVectorOutputPort("trunk_state", len(TRUNK_STATE_NAMES), self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        x_wb = self.get_input_port(0).Eval(context)[self._trunk]
        v_wb = self.get_input_port(1).Eval(context)[self._trunk]
        rpy = RollPitchYaw(x_wb.rotation()).vector()
        output.SetFromVector(np.concatenate([x_wb.translation(), rpy, v_wb.translational(), v_wb.rotational()]))


# ---------------------------------------------------------------------------------------------
# Generator stand-in: the offline reference as a C++ TrajectorySource
# ---------------------------------------------------------------------------------------------


def trajectory_generator(traj: GaitTrajectory, joint_map: JointMap = QUADRUPED_JOINT_MAP, hold: str = "foh") -> Diagram:
    """A Diagram with the GaitGenerator's ports ``desired_state`` (24), ``q_desired``,
    ``qdot_desired`` (12), ``gait_likelihoods`` (5), ``leg_phases``, ``stance`` (4) and ``speed`` (1),
    playing back an offline ``generate()`` result; ``drake_gait.run.simulate(loaded, generator=...)``
    runs a scenario with it in place of the scenario's generator.

    ``hold="foh"`` (default) interpolates the samples linearly,
    so the plant's step at t_k reads sample k: what a plant with unsampled output ports
    (``PlantConfig.sampled_output_ports = False``, the default) reads from a GaitGenerator, the
    same loop to round-off (tested). ``hold="zoh"`` reproduces a plant with Drake's sampled output
    ports, which reads sample k-1 at t_k (sample 0 at t_0).
    """
    if hold not in ("zoh", "foh"):
        raise ValueError(f"hold = {hold!r} must be 'zoh' or 'foh'")
    b = DiagramBuilder()
    t = np.asarray(traj.t, dtype=float)
    ds = joint_map.desired_state(traj.q, traj.qdot)  # (n, 24)
    stance = traj.stance.T.astype(float)
    # the stance layer's inputs: paper-convention references and the phases (held like the
    # stance flags, so that a phase wrap is never interpolated through)
    ref = np.concatenate([traj.q, traj.qdot], axis=1)
    phases = np.asarray(traj.phases, dtype=float).T
    likelihoods = np.asarray(traj.likelihoods, dtype=float).T
    if hold == "zoh":
        # sample k holds over (t_k, t_{k+1}]: breaks shifted by one period, sample 0 also at t_0
        dt = t[1] - t[0] if len(t) > 1 else 1.0
        tb = np.concatenate(([t[0]], t + dt))
        state_pp = PiecewisePolynomial.ZeroOrderHold(tb, np.concatenate((ds[:1], ds)).T)
        stance_pp = PiecewisePolynomial.ZeroOrderHold(tb, np.concatenate((stance[:, :1], stance), axis=1))
        ref_pp = PiecewisePolynomial.ZeroOrderHold(tb, np.concatenate((ref[:1], ref)).T)
        phase_pp = PiecewisePolynomial.ZeroOrderHold(tb, np.concatenate((phases[:, :1], phases), axis=1))
        lik_pp = PiecewisePolynomial.ZeroOrderHold(tb, np.concatenate((likelihoods[:, :1], likelihoods), axis=1))
    else:
        state_pp = PiecewisePolynomial.FirstOrderHold(t, ds.T)
        stance_pp = PiecewisePolynomial.ZeroOrderHold(t, stance)
        ref_pp = PiecewisePolynomial.FirstOrderHold(t, ref.T)
        phase_pp = PiecewisePolynomial.ZeroOrderHold(t, phases)
        lik_pp = PiecewisePolynomial.FirstOrderHold(t, likelihoods)
    src = b.AddSystem(TrajectorySource(state_pp))
    src.set_name("reference_state")
    st = b.AddSystem(TrajectorySource(stance_pp))
    st.set_name("reference_stance")
    sp = b.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, traj.speed[None, :])))
    sp.set_name("reference_speed")
    rf = b.AddSystem(TrajectorySource(ref_pp))
    rf.set_name("reference_q_qdot")
    split = b.AddSystem(Demultiplexer([12, 12]))
    b.Connect(rf.get_output_port(), split.get_input_port())
    pp = b.AddSystem(TrajectorySource(phase_pp))
    pp.set_name("reference_phases")
    lk = b.AddSystem(TrajectorySource(lik_pp))
    lk.set_name("reference_likelihoods")
    b.ExportOutput(src.get_output_port(), "desired_state")
    b.ExportOutput(split.get_output_port(0), "q_desired")
    b.ExportOutput(split.get_output_port(1), "qdot_desired")
    b.ExportOutput(lk.get_output_port(), "gait_likelihoods")
    b.ExportOutput(pp.get_output_port(), "leg_phases")
    b.ExportOutput(st.get_output_port(), "stance")
    b.ExportOutput(sp.get_output_port(), "speed")
    d = b.Build()
    d.set_name("trajectory_generator")
    return d


# ---------------------------------------------------------------------------------------------
# The loop
# ---------------------------------------------------------------------------------------------


#: the ground's point contact stiffness over the feet's: much stiffer, so that the foot's compliance is what SAP sees
GROUND_STIFFNESS_RATIO = 100.0


def ground_stiffness(config: PlantConfig) -> float:
    """The stiffness a foot meets on the ground, N/m: the foot's and the ground's point contact stiffness in series
    (as SAP combines them), so that a foot at rest under a load f sits f / ground_stiffness(config) deep."""
    k = float(config.contact_params().stiffness)
    return k * GROUND_STIFFNESS_RATIO / (1.0 + GROUND_STIFFNESS_RATIO)


def _add_ground(plant: MultibodyPlant, config: PlantConfig) -> None:
    props = ProximityProperties()
    c = config.contact_params()
    props.AddProperty("material", "point_contact_stiffness", GROUND_STIFFNESS_RATIO * c.stiffness)
    props.AddProperty("material", "hunt_crossley_dissipation", c.dissipation)
    props.AddProperty("material", "relaxation_time", c.relaxation_time)
    props.AddProperty("material", "coulomb_friction", CoulombFriction(c.friction, c.friction))
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(), HalfSpace(), "ground", props)
    plant.RegisterVisualGeometry(plant.world_body(), RigidTransform(), HalfSpace(), "ground_visual",
                                 np.array([0.75, 0.8, 0.7, 1.0]))


def _apply_plant_pd(builder: DiagramBuilder, loop: ClosedLoop, controller: PlantPd, desired, actuators, params) -> None:
    """The references go to the plant's own implicit PD (its gains are set on the actuators before Finalize)."""
    if desired is not None:
        builder.Connect(desired, loop.plant.get_desired_state_input_port(loop.model))


def _apply_explicit_pd(builder: DiagramBuilder, loop: ClosedLoop, controller: ExplicitPd, desired, actuators,
                       params) -> None:
    """A PidController on the plant state (the 12 joints' [q; v]) drives the actuation input through the
    effort limits."""
    plant, model = loop.plant, loop.model
    nq, nv = plant.num_positions(), plant.num_velocities()
    proj = np.zeros((24, nq + nv))
    for k, j in enumerate(plant.GetJointByName(n, model) for n in loop.robot.joint_names):
        proj[k, j.position_start()] = 1.0
        proj[12 + k, nq + j.velocity_start()] = 1.0
    gains = np.full(12, 1.0)
    pid = builder.AddSystem(PidController(proj, controller.kp * gains, 0.0 * gains, controller.kd * gains))
    pid.set_name("explicit_pd")
    builder.Connect(plant.get_state_output_port(), pid.get_input_port_estimated_state())
    if desired is not None:
        builder.Connect(desired, pid.get_input_port_desired_state())
    _connect_through_effort_limits(builder, plant, model, actuators, pid.get_output_port_control())
    loop.controller = pid


def _apply_pitch_balance(builder: DiagramBuilder, loop: ClosedLoop, controller: PitchBalance, desired, actuators,
                         params) -> None:
    """Trunk-pitch feedback onto the shoulder and hip references (beyond the paper; C++ blocks), then the
    plant PD.

    With RPY pitch p (nose down positive) and rate w, every shoulder and hip reference gets
    ``dq_model = kp * p + kd * w`` and its rate ``kp * w``. A stance leg whose hip is driven forward
    (dq < 0: foot forward) pushes the trunk nose-down through the planted foot, so a nose-up trunk
    (p < 0) is answered by dq < 0. Planar base only: there the pitch is the PlanarJoint's angle theta
    (nose up positive), p = -theta, and the whole law is one MatrixGain on the plant state plus an
    Adder, no Python in the loop.
    """
    if loop.config.base != "planar":
        raise ValueError("PitchBalance needs PlantConfig.base = 'planar' (the law reads the planar joint's pitch)")
    if desired is None:
        return
    plant, model = loop.plant, loop.model
    base = plant.GetJointByName(loop.robot.base_joint, model)
    nq = plant.num_positions()
    th, thd = base.position_start() + 2, nq + base.velocity_start() + 2
    gain = np.zeros((24, plant.num_multibody_states()))
    for k, name in enumerate(loop.robot.joint_names):
        if name in {leg.joints[0] for leg in loop.robot.legs}:  # the proximal joints (shoulders, hips)
            gain[k, th] = -controller.kp
            gain[k, thd] = -controller.kd
            gain[12 + k, thd] = -controller.kp
    fb = builder.AddSystem(MatrixGain(gain))
    fb.set_name("pitch_balance_gain")
    add = builder.AddSystem(Adder(2, 24))
    add.set_name("pitch_balance")
    builder.Connect(plant.get_state_output_port(), fb.get_input_port())
    builder.Connect(desired, add.get_input_port(0))
    builder.Connect(fb.get_output_port(), add.get_input_port(1))
    loop.balance = add
    builder.Connect(add.get_output_port(), plant.get_desired_state_input_port(model))


def _connect_layer_inputs(builder: DiagramBuilder, loop: ClosedLoop, layer) -> None:
    layer.set_name("stance_layer")
    for name in ("q_desired", "qdot_desired", "stance", "leg_phases"):
        builder.Connect(loop.generator.GetOutputPort(name), layer.GetInputPort(name))
    if loop.generator.HasOutputPort("speed"):
        builder.Connect(loop.generator.GetOutputPort("speed"), layer.GetInputPort("speed"))
    builder.Connect(loop.plant.get_state_output_port(), layer.GetInputPort("plant_state"))
    loop.stance_layer = layer


def _apply_stance_layer(builder: DiagramBuilder, loop: ClosedLoop, controller: StanceLayerConfig, desired, actuators,
                        params) -> None:
    """The stance layer (position mode) between the generator and the plant PD."""
    from .balance import StanceLayer

    if loop.generator is None:
        return
    plant, model = loop.plant, loop.model
    layer = builder.AddSystem(StanceLayer(plant, model, controller.gains, params, time_step=loop.config.time_step,
                                          band=stance_band(controller), robot=loop.robot))
    _connect_layer_inputs(builder, loop, layer)
    builder.Connect(layer.GetOutputPort("desired_state"), plant.get_desired_state_input_port(model))


def _apply_whole_body(builder: DiagramBuilder, loop: ClosedLoop, controller: WholeBody, desired, actuators,
                      params) -> None:
    """The stance layer in torque mode drives the actuation input through the effort limits."""
    from .whole_body import WholeBodyController

    if loop.generator is None:
        return
    plant, model = loop.plant, loop.model
    layer = builder.AddSystem(WholeBodyController(
        plant, model, controller.gains, controller.joints, band=stance_band(controller), params=params,
        time_step=loop.config.time_step, robot=loop.robot))
    _connect_layer_inputs(builder, loop, layer)
    _connect_through_effort_limits(builder, plant, model, actuators, layer.GetOutputPort("actuation"))


def _apply_stack(builder: DiagramBuilder, loop: ClosedLoop, controller: Stack, desired, actuators, params) -> None:
    """The sagittal stack (drake_gait.control.stack) drives the actuation input through the effort limits; its
    references are the retargeting of the generator's run over ``loop.speeds`` (the whole profile)."""
    from .control.stack import StackController, reference_plan
    from .core.generator import generate

    if loop.generator is None:
        return
    if loop.speeds is None:
        raise ValueError("controller !Stack needs the run's speed profile (build_closed_loop(..., speeds=...)): its "
                         "references are retargeted over the whole run")
    plant, model = loop.plant, loop.model
    speeds = np.asarray(loop.speeds, dtype=float)
    initial_speed = float(speeds[0]) if loop.config.initial_speed_from_command else 0.0
    k_ground = ground_stiffness(loop.config)
    plan = reference_plan(generate(speeds, params), loop.robot, plant, model, controller.retarget,
                          smoothing=controller.gains.reference_smoothing, dynamic=controller.dynamic_plan,
                          initial_speed=initial_speed, ground_stiffness=k_ground)
    if controller.receding.enabled:
        from .control.receding import receding_controller

        system = receding_controller(plant, model, loop.robot, plan, loop.joint_map, controller.gains,
                                     controller.receding, controller.dynamic_plan,
                                     ground_stiffness=k_ground)
    else:
        system = StackController(plant, model, loop.robot, plan, loop.joint_map, controller.gains)
    stack = builder.AddSystem(system)
    stack.set_name("stack")
    builder.Connect(loop.generator.GetOutputPort("stance"), stack.GetInputPort("stance"))
    builder.Connect(plant.get_state_output_port(), stack.GetInputPort("plant_state"))
    _connect_through_effort_limits(builder, plant, model, actuators, stack.GetOutputPort("actuation"))
    loop.stack = stack


#: how each controller choice is put into the diagram (after the plant and the sensors)
_APPLY = {PlantPd: _apply_plant_pd, ExplicitPd: _apply_explicit_pd, PitchBalance: _apply_pitch_balance,
          StanceLayerConfig: _apply_stance_layer, WholeBody: _apply_whole_body, Stack: _apply_stack}


def _implicit_pd(controller: Controller) -> PlantPd | None:
    """The plant PD (set on the actuators, solved inside SAP) a controller choice drives, if any."""
    if isinstance(controller, PlantPd):
        return controller
    if isinstance(controller, (PitchBalance, StanceLayerConfig)):
        return controller.pd
    return None


def _connect_through_effort_limits(builder: DiagramBuilder, plant: MultibodyPlant, model, actuators, torque_port):
    """``torque_port`` (12, N m) -> a Saturation at the actuators' effort limits -> the plant's actuation input."""
    limits = np.array([a.effort_limit() for a in actuators])
    sat = builder.AddSystem(Saturation(-limits, limits))
    sat.set_name("effort_limits")
    builder.Connect(torque_port, sat.get_input_port())
    builder.Connect(sat.get_output_port(), plant.get_actuation_input_port(model))


def build_closed_loop(builder: DiagramBuilder, config: PlantConfig | None = None, generator=None,
                      params: GaitParams | None = None, controller: Controller | None = None,
                      robot: QuadrupedSpec | None = None, speeds=None) -> ClosedLoop:
    """Add plant + scene graph + ground + quadruped + sensors + ``controller`` (default :class:`PlantPd`,
    eq 27) into ``builder`` and connect ``generator``'s outputs to it (the generator is added if it is not
    yet in ``builder``). ``params`` is the generator's: the stance layer reads its stance stride and swing
    time. A generator without a ``speed`` output (the GaitGenerator) leaves a stance layer's ``speed``
    input for the caller to connect (``drake_gait.run.build`` does). ``robot`` (default
    :func:`~drake_gait.robots.table3`, the only model built so far) is handed to the controller and the
    sensors: its joints, effort limits, feet, trunk and base joint. ``speeds`` (m/s at every generator
    sample from t = 0, past the run's end by the force plan's horizon) is the whole run's command, which
    ``controller: !Stack`` retargets before the run. Raises ValueError naming the key when
    ``config`` or ``controller`` is out of range."""
    config = config or PlantConfig()
    controller = controller if controller is not None else PlantPd()
    robot = robot or table3()
    if robot.name not in ROBOTS or robot != ROBOTS[robot.name]():
        raise ValueError(f"robot = {robot.name!r} must be one of drake_gait.robots.ROBOTS ({', '.join(ROBOTS)}) as it stands: "
                         "build_closed_loop builds only their models")
    config.validate()
    validate_controller(controller, config)
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=config.time_step, discrete_contact_approximation="sap",
                             contact_model="point", sap_near_rigid_threshold=config.sap_near_rigid_threshold,
                             use_sampled_output_ports=config.sampled_output_ports),
        builder)
    model = add_quadruped(plant, config.base, config.contact_params())
    _add_ground(plant, config)
    # (GetJointActuatorIndices(model) is empty before Finalize: scan all actuators)
    actuators = [plant.get_joint_actuator(JointActuatorIndex(i)) for i in range(plant.num_actuators())]
    actuators = [a for a in actuators if a.model_instance() == model]
    assert tuple(a.name() for a in actuators) == robot.joint_names, "actuators must be declared in the robot's joint order"
    pd = _implicit_pd(controller)
    for a, effort in zip(actuators, robot.effort):
        a.set_effort_limit(effort * config.effort_scale)
        if pd is not None:
            a.set_controller_gains(PdControllerGains(p=pd.kp, d=pd.kd))
    plant.Finalize()

    if generator is not None and generator not in builder.GetSystems():
        builder.AddSystem(generator)
    desired = generator.GetOutputPort("desired_state") if generator is not None else None

    feet = builder.AddSystem(FootContactSensor(plant, model, config.contact_force_threshold, robot))
    feet.set_name("foot_contact_sensor")
    builder.Connect(plant.get_contact_results_output_port(), feet.get_input_port(0))
    heights = builder.AddSystem(FootHeightSensor(plant, model, robot))
    heights.set_name("foot_height_sensor")
    builder.Connect(plant.get_body_poses_output_port(), heights.get_input_port(0))
    trunk = builder.AddSystem(TrunkStateSensor(plant, model, robot))
    trunk.set_name("trunk_state_sensor")
    builder.Connect(plant.get_body_poses_output_port(), trunk.get_input_port(0))
    builder.Connect(plant.get_body_spatial_velocities_output_port(), trunk.get_input_port(1))

    loop = ClosedLoop(plant=plant, scene_graph=scene_graph, model=model, controller=None, foot_contact=feet,
                      foot_height=heights, trunk_state=trunk, generator=generator, config=config,
                      controller_config=controller, robot=robot, speeds=speeds)
    _APPLY[type(controller)](builder, loop, controller, desired, actuators, params)
    return loop


def initialize(loop: ClosedLoop, root_context, desired_state=None, speed: float | None = None,
               reference=None) -> None:
    """Put the robot in the generator's first pose, feet on the ground, trunk level.

    ``desired_state`` defaults to the generator's output at the initial context; ``speed`` (m/s)
    to the generator's ``speed`` output when it has one. With a stance layer, ``reference`` (the
    generator's first sample: ``q``, ``qdot``, ``stance``, ``phases``, paper convention) is required:
    the robot then starts in the layer's pose (every stance foot on the ground, trunk at the
    layer's height) and the layer's output and memory start from it.
    """
    plant = loop.plant
    pctx = plant.GetMyMutableContextFromRoot(root_context)
    if desired_state is None:
        gctx = loop.generator.GetMyContextFromRoot(root_context)
        desired_state = loop.generator.GetOutputPort("desired_state").Eval(gctx)
    desired_state = np.asarray(desired_state, dtype=float)
    if speed is None:
        speed = 0.0
        if loop.generator is not None and loop.generator.HasOutputPort("speed"):
            gctx = loop.generator.GetMyContextFromRoot(root_context)
            speed = float(np.ravel(loop.generator.GetOutputPort("speed").Eval(gctx))[0])
    if loop.stance_layer is not None:
        if reference is None:
            raise ValueError("initialize: a loop with a stance layer needs the generator's first sample (reference)")
        q0, _ = loop.stance_layer.initial_pose(reference.q, reference.qdot, reference.stance, reference.phases, speed)
        desired_state = np.concatenate([q0, np.zeros(12)])
        loop.stance_layer.set_state(root_context, desired_state, reference.stance)
    if loop.stack is not None:
        # the stack's references start at the retargeted first sample, with the trunk where its plan has it
        plan = loop.stack.plan
        desired_state = loop.joint_map.desired_state(plan.q[0], plan.qdot[0])
    if loop.config.trunk_mass_scale != 1.0:
        trunk = plant.GetBodyByName(loop.robot.trunk, loop.model)
        m = trunk.CalcSpatialInertiaInBodyFrame(plant.CreateDefaultContext())
        k = float(loop.config.trunk_mass_scale)
        trunk.SetSpatialInertiaInBodyFrame(pctx, SpatialInertia(k * m.get_mass(), m.get_com(), m.get_unit_inertia()))
    set_leg_positions(plant, pctx, loop.model, desired_state[:12])
    for joint, qd in zip((plant.GetJointByName(n, loop.model) for n in loop.robot.joint_names), desired_state[12:]):
        joint.set_angular_rate(pctx, float(qd))
    set_base_pose(plant, pctx, loop.model, loop.config.base, 0.0, 1.0)
    z0 = loop.config.initial_height or standing_height(plant, pctx, loop.model)
    vx = speed if loop.config.initial_speed_from_command else 0.0
    pitch = 0.0
    if loop.stack is not None:
        set_base_pose(plant, pctx, loop.model, loop.config.base, 0.0, 1.0, float(loop.stack.plan.trunk[0, 2]))
        z0 = loop.config.initial_height or standing_height(plant, pctx, loop.model)
        pitch = float(loop.stack.plan.trunk[0, 2])
    set_base_pose(plant, pctx, loop.model, loop.config.base, 0.0, z0, pitch, vx)


# ---------------------------------------------------------------------------------------------
# Fall monitor
# ---------------------------------------------------------------------------------------------


@dataclass
class FallCriterion:
    """When a run counts as fallen (any one of these)."""

    #: |trunk pitch| above this, rad
    max_abs_pitch: float = 0.7
    #: |trunk roll| above this, rad (free base)
    max_abs_roll: float = 0.7
    #: trunk frame (mid-point between shoulders and hips) below this height, m
    min_trunk_height: float = 0.22
    #: any robot body other than a foot touching the ground (trunk, head, elbows, knees)
    body_contact: bool = True
    #: joint or base speed above this means the integration diverged, (rad or m)/s
    max_speed: float = 200.0

    def describe(self) -> str:
        return (f"fall if |pitch| > {self.max_abs_pitch} rad, |roll| > {self.max_abs_roll} rad, trunk height < "
                f"{self.min_trunk_height} m" + (", or trunk/head/elbow/knee touches the ground" if self.body_contact
                                                else "") + f"; diverged if any speed > {self.max_speed} or not finite")


@dataclass
class FallMonitor:
    criterion: FallCriterion
    fallen: bool = False
    time: float = math.nan
    reason: str = ""


def add_fall_monitor(simulator: Simulator, loop: ClosedLoop, criterion: FallCriterion | None = None,
                     check_period: float = 0.005) -> FallMonitor:
    """Install a ``Simulator.set_monitor`` that ends the run (ReachedTermination, so AdvanceTo
    returns) as soon as the robot falls or the state diverges; the returned object says when
    and why."""
    mon = FallMonitor(criterion or FallCriterion())
    c = mon.criterion
    plant, trunk_body = loop.plant, loop.plant.GetBodyByName(loop.robot.trunk, loop.model)
    last = [-math.inf]

    def check(root_context):
        t = root_context.get_time()
        if t - last[0] < check_period:
            return EventStatus.DidNothing()
        last[0] = t
        pctx = plant.GetMyContextFromRoot(root_context)
        x = plant.GetPositionsAndVelocities(pctx)
        reason = ""
        if not np.all(np.isfinite(x)):
            reason = "state is not finite (diverged)"
        elif np.abs(x[plant.num_positions():]).max() > c.max_speed:
            reason = f"a speed exceeds {c.max_speed} (diverged)"
        else:
            x_wb = plant.EvalBodyPoseInWorld(pctx, trunk_body)
            rpy = RollPitchYaw(x_wb.rotation())
            z = x_wb.translation()[2]
            if abs(rpy.pitch_angle()) > c.max_abs_pitch:
                reason = f"trunk pitch {rpy.pitch_angle():+.2f} rad beyond +-{c.max_abs_pitch}"
            elif abs(rpy.roll_angle()) > c.max_abs_roll:
                reason = f"trunk roll {rpy.roll_angle():+.2f} rad beyond +-{c.max_abs_roll}"
            elif z < c.min_trunk_height:
                reason = f"trunk height {z:.3f} m below {c.min_trunk_height}"
            elif c.body_contact:
                fctx = loop.foot_contact.GetMyContextFromRoot(root_context)
                if loop.foot_contact.GetOutputPort("body_contact").Eval(fctx)[0] > 0.5:
                    reason = "a body other than a foot touches the ground"
        if reason:
            mon.fallen, mon.time, mon.reason = True, t, reason
            return EventStatus.ReachedTermination(None, f"fall at t = {t:.3f} s: {reason}")
        return EventStatus.DidNothing()

    simulator.set_monitor(check)
    return mon


__all__ = [
    "PlantConfig", "ClosedLoop", "FootContactSensor", "FootHeightSensor", "TrunkStateSensor", "TRUNK_STATE_NAMES",
    "trajectory_generator", "build_closed_loop", "initialize", "FallCriterion", "FallMonitor",
    "add_fall_monitor", "LEGS",
]
