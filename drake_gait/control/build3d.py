"""The 3-D closed loop (issue 13; beyond the paper): speed, yaw-rate and lateral-speed sources ->
GaitGenerator -> :class:`~drake_gait.control.stack3d.Stack3dController` -> effort limits -> the free-floating
3-D model (models/quadruped_3d.sdf) on flat ground, with the planar loop's sensors, loggers and fall monitor.

::

    speed_command ---> gait_generator --q_desired, qdot_desired, leg_phases, stance--> stack3d -> effort_limits -> plant
         \\---------------------------------------------------------------------------> speed
    yaw_rate_command, lateral_speed_command -----------------------------------------> yaw_rate, lateral_speed
    plant state -----------------------------------------------------------------------> plant_state

The ground, the contact properties, the sensors (foot contact, foot height, trunk state), the effort-limit
saturation and the fall monitor are drake_gait.closed_loop's own functions, called here; the speed source and
the log layout are drake_gait.run's, so :func:`simulate3d` returns a :class:`drake_gait.run.RunResult` that
drake_gait.report.compute_metrics reads (its ``torque`` is the 12 sagittal joints' net actuation; the four
abduction torques, the MPC forces and the commands are in ``extras``). The fall criterion is the scenario's
:class:`~drake_gait.closed_loop.FallCriterion`, which already holds issue 13's 3-D rule: |roll| or |pitch| >
0.7 rad, trunk below 0.22 m, or a body other than a foot on the ground.

Not yet a scenario key: the scenario files (diagrams/*_3d.yaml) and ``make report`` are to be wired by the
configuration's owner; :func:`loaded_3d` builds a LoadedScenario for the free base from a profile string.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from ..closed_loop import (
    ClosedLoop,
    FootContactSensor,
    FootHeightSensor,
    TrunkStateSensor,
    _add_ground,
    _connect_through_effort_limits,
    add_fall_monitor,
)
from ..core.generator import TrajectoryGenerator
from ..core.params import JOINT_NAMES
from ..disturbance import TrunkPush
from ..model import JOINT_NAMES_3D, QUADRUPED_JOINT_MAP, add_quadruped, set_base_pose, set_leg_positions, standing_height
from ..robots.table3 import table3_3d
from ..run import RunResult, add_loggers, speed_source
from ..scenario import LoadedScenario, parse_scenario
from ..systems import GaitGenerator
from .stack3d import Stack3dController, Stack3dGains


def loaded_3d(profile: str, duration: float | None = None, name: str = "stack3d", description: str = "",
              overrides: dict | None = None) -> LoadedScenario:
    """A LoadedScenario on the free base for ``profile`` (the scenario files' syntax: ``constant:1.19``,
    ``paper-ramp``, ...): what a diagrams/*_3d.yaml will hold, without the file (not yet wired)."""
    text = (f"description: {description or profile + ', 3-D stack, free base'!r}\nprofile: {profile!r}\n"
            f"duration: {'null' if duration is None else float(duration)}\ngenerator: python\n"
            "plant:\n  base: free\nmeshcat:\n  record: false\n")
    return parse_scenario(text, Path(f"{name}.yaml"), overrides)


def _command_source(value, name: str):
    """A constant (float) or a ``(times, values)`` profile, as a C++ source."""
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise ValueError(f"{name} = {value!r} must be finite (build3d)")
        return ConstantVectorSource([float(value)])
    t, v = (np.asarray(a, dtype=float) for a in value)
    if t.ndim != 1 or t.shape != v.shape or len(t) < 2 or not np.all(np.diff(t) > 0) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: a profile must be (times, values) of equal length >= 2, times increasing, values finite (build3d)")
    return TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, v[None, :]))


@dataclass
class Built3d:
    diagram: Diagram
    loop: ClosedLoop
    stack: Stack3dController
    generator: GaitGenerator
    source: TrajectorySource
    loggers: dict[str, VectorLogSink]
    command_times: np.ndarray
    command: np.ndarray
    extras: dict = field(default_factory=dict)


def build3d(loaded: LoadedScenario, yaw_rate=0.0, lateral_speed=0.0, gains: Stack3dGains | None = None) -> Built3d:
    """The 3-D closed loop's diagram for ``loaded`` (its profile, generator parameters, plant physics,
    push and log period; ``plant.base`` must be ``free``). ``yaw_rate`` (rad/s) and ``lateral_speed`` (m/s):
    a constant or a ``(times, values)`` profile."""
    config = loaded.scenario.plant
    if config.base != "free":
        raise ValueError(f"plant.base = {config.base!r}: the 3-D stack runs on the free base (build3d)")
    spec = table3_3d()
    builder = DiagramBuilder()
    source, t_cmd, v_cmd = speed_source(loaded)
    source.set_name("speed_command")
    builder.AddSystem(source)
    yaw = builder.AddSystem(_command_source(yaw_rate, "yaw_rate"))
    yaw.set_name("yaw_rate_command")
    lat = builder.AddSystem(_command_source(lateral_speed, "lateral_speed"))
    lat.set_name("lateral_speed_command")
    generator = builder.AddSystem(GaitGenerator(loaded.gait_params, QUADRUPED_JOINT_MAP, update=loaded.scenario.generator_update))
    generator.set_name("gait_generator")
    builder.Connect(source.get_output_port(), generator.GetInputPort("speed"))

    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=config.time_step, discrete_contact_approximation="sap", contact_model="point",
                             sap_near_rigid_threshold=config.sap_near_rigid_threshold,
                             use_sampled_output_ports=config.sampled_output_ports), builder)
    model = add_quadruped(plant, "free", config.contact_params(), abduction=True)
    _add_ground(plant, config)
    actuators = [plant.get_joint_actuator(JointActuatorIndex(i)) for i in range(plant.num_actuators())]
    actuators = [a for a in actuators if a.model_instance() == model]
    if [a.name() for a in actuators] != list(JOINT_NAMES_3D):
        raise ValueError(f"actuators {[a.name() for a in actuators]} are not in JOINT_NAMES_3D order (models/quadruped_3d.sdf)")
    for a, limit in zip(actuators, spec.actuated_effort, strict=True):
        a.set_effort_limit(float(limit) * config.effort_scale)
    plant.Finalize()

    stack = builder.AddSystem(Stack3dController(spec, plant, model, loaded.gait_params, QUADRUPED_JOINT_MAP, gains))
    stack.set_name("stack3d")
    for name in ("q_desired", "qdot_desired", "leg_phases", "stance"):
        builder.Connect(generator.GetOutputPort(name), stack.GetInputPort(name))
    builder.Connect(source.get_output_port(), stack.GetInputPort("speed"))
    builder.Connect(yaw.get_output_port(), stack.GetInputPort("yaw_rate"))
    builder.Connect(lat.get_output_port(), stack.GetInputPort("lateral_speed"))
    builder.Connect(plant.get_state_output_port(), stack.GetInputPort("plant_state"))
    _connect_through_effort_limits(builder, plant, model, actuators, stack.GetOutputPort("actuation"))

    feet = builder.AddSystem(FootContactSensor(plant, model, config.contact_force_threshold, robot=spec))
    feet.set_name("foot_contact_sensor")
    builder.Connect(plant.get_contact_results_output_port(), feet.get_input_port(0))
    heights = builder.AddSystem(FootHeightSensor(plant, model, robot=spec))
    heights.set_name("foot_height_sensor")
    builder.Connect(plant.get_body_poses_output_port(), heights.get_input_port(0))
    trunk = builder.AddSystem(TrunkStateSensor(plant, model, robot=spec))
    trunk.set_name("trunk_state_sensor")
    builder.Connect(plant.get_body_poses_output_port(), trunk.get_input_port(0))
    builder.Connect(plant.get_body_spatial_velocities_output_port(), trunk.get_input_port(1))
    if loaded.scenario.push.active:
        push = builder.AddSystem(TrunkPush(plant.GetBodyByName("trunk", model), loaded.scenario.push))
        push.set_name("trunk_push")
        builder.Connect(push.get_output_port(), plant.get_applied_spatial_force_input_port())

    # run.build's log layout, plus the 3-D stack's own signals
    ports = {
        "command": source.get_output_port(),
        "desired_state": generator.GetOutputPort("desired_state"),
        "q_desired": generator.GetOutputPort("q_desired"),
        "likelihoods": generator.GetOutputPort("gait_likelihoods"),
        "stance": generator.GetOutputPort("stance"),
        "state": plant.get_state_output_port(),
        "contact": feet.GetOutputPort("foot_contact"),
        "foot_height": heights.get_output_port(),
        "torque": plant.get_net_actuation_output_port(model),
        "trunk": trunk.get_output_port(),
        "mpc_forces": stack.GetOutputPort("mpc_forces"),
        "yaw_rate_command": yaw.get_output_port(),
        "lateral_speed_command": lat.get_output_port(),
    }
    loggers = add_loggers(builder, ports, loaded.scenario.log_period)
    diagram = builder.Build()
    diagram.set_name(f"{loaded.name}_3d")
    loop = ClosedLoop(plant=plant, scene_graph=scene_graph, model=model, controller=stack, foot_contact=feet,
                      foot_height=heights, trunk_state=trunk, generator=generator, config=config, robot=spec)
    return Built3d(diagram, loop, stack, generator, source, loggers, t_cmd, v_cmd)


def posed_simulator3d(loaded: LoadedScenario, built: Built3d) -> Simulator:
    """A Simulator with the robot in the generator's first pose (abduction joints at zero), the lowest foot on
    the ground, trunk level and moving at the first command (``plant.initial_speed_from_command``)."""
    simulator = Simulator(built.diagram)
    plant, model = built.loop.plant, built.loop.model
    pctx = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    u0 = float(built.command[0])
    first = TrajectoryGenerator(loaded.gait_params).peek(u0)
    q, qd = QUADRUPED_JOINT_MAP.to_model(first.q, first.qdot)
    set_leg_positions(plant, pctx, model, q)
    for name, rate in zip(JOINT_NAMES, qd, strict=True):
        plant.GetJointByName(name, model).set_angular_rate(pctx, float(rate))
    set_base_pose(plant, pctx, model, "free", 0.0, 1.0)
    cfg = loaded.scenario.plant
    z0 = cfg.initial_height or standing_height(plant, pctx, model)
    set_base_pose(plant, pctx, model, "free", 0.0, z0, 0.0, u0 if cfg.initial_speed_from_command else 0.0)
    return simulator


def simulate3d(loaded: LoadedScenario, yaw_rate=0.0, lateral_speed=0.0, gains: Stack3dGains | None = None,
               until: float | None = None) -> RunResult:
    """Simulate the 3-D loop to ``loaded.duration`` (or to ``until``, s: the start of a long profile) or a fall
    (run.simulate's loop, without Meshcat)."""
    if until is not None and not 0.0 < until <= loaded.duration:
        raise ValueError(f"until = {until!r} must be in (0, {loaded.duration}] s, the scenario's duration (simulate3d)")
    built = build3d(loaded, yaw_rate, lateral_speed, gains)
    simulator = posed_simulator3d(loaded, built)
    ctx = simulator.get_mutable_context()
    monitor = add_fall_monitor(simulator, built.loop, loaded.scenario.fall)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(loaded.duration if until is None else until)
    wall = time.perf_counter() - start
    logs = {name: sink.FindLog(ctx) for name, sink in built.loggers.items()}
    n = min(len(log.sample_times()) for log in logs.values())
    t = logs["command"].sample_times()[:n]
    data = {name: log.data().T[:n] for name, log in logs.items()}
    plant, model = built.loop.plant, built.loop.model
    qcol = np.array([plant.GetJointByName(j, model).position_start() for j in JOINT_NAMES])
    abcol = np.array([plant.GetJointByName(j, model).position_start() for j in JOINT_NAMES_3D[12:]])
    solves, failures = built.stack.solve_counts(built.stack.GetMyContextFromRoot(ctx))
    limits = np.array([plant.GetJointActuatorByName(j, model).effort_limit() for j in JOINT_NAMES_3D])
    return RunResult(
        loaded=loaded, t=t, command=data["command"][:, 0], q_desired=data["q_desired"],
        q_measured=QUADRUPED_JOINT_MAP.to_paper(data["state"][:, qcol]), desired_state=data["desired_state"],
        likelihoods=data["likelihoods"], stance=data["stance"], contact=data["contact"], torque=data["torque"][:, :12],
        trunk=data["trunk"], fall=monitor, sim_time=ctx.get_time(), wall_time=wall, diagram=built.diagram,
        foot_height=data["foot_height"], effort_limit=limits[:12],
        extras={"abduction_q": data["state"][:, abcol], "abduction_torque": data["torque"][:, 12:],
                "abduction_effort_limit": limits[12:], "mpc_forces": data["mpc_forces"],
                "yaw_rate_command": data["yaw_rate_command"][:, 0],
                "lateral_speed_command": data["lateral_speed_command"][:, 0],
                "mpc_solves": solves, "mpc_failures": failures})


__all__ = ["Built3d", "build3d", "loaded_3d", "posed_simulator3d", "simulate3d"]
