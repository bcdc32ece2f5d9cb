"""The 3-D closed loop (issue 13; beyond the paper): speed, yaw-rate and lateral-speed sources ->
GaitGenerator -> :class:`~drake_gait.control.stack3d.Stack3dController` -> effort limits -> the free-floating
3-D model (models/quadruped_3d.sdf) on flat ground, with the planar loop's sensors, loggers and fall monitor.

::

    speed_command ---> gait_generator --q_desired, qdot_desired, leg_phases, stance--> stack3d -> effort_limits -> plant
         \\---------------------------------------------------------------------------> speed
    yaw_rate_command, lateral_speed_command -----------------------------------------> yaw_rate, lateral_speed
    plant state -----------------------------------------------------------------------> plant_state

The ground, the contact properties, the sensors (foot contact, foot height, trunk state), the effort-limit
saturation and the fall monitor are drake_gait.closed_loop's own functions, called here; the speed source,
the generator choice and the log layout are drake_gait.run's. A scenario selects this loop with
``controller: !Stack3d`` (``robot: table3_3d``, ``plant.base: free``; diagrams/*_3d.yaml), and
:func:`drake_gait.run.simulate` -- the one way a run is made -- builds it with :func:`build3d` and returns
:func:`run_result3d`'s :class:`drake_gait.run.RunResult`, which drake_gait.report.compute_metrics reads (its
``torque`` is the 12 sagittal joints' net actuation; the four abduction torques, the MPC forces and the
commands are in ``extras``). The yaw-rate and lateral-speed commands are the scenario's (``yaw_rate``,
``lateral_speed``, or the ``csv:`` profile's columns: LoadedScenario.command). The fall criterion is the
scenario's :class:`~drake_gait.closed_loop.FallCriterion`, which holds issue 13's 3-D rule: |roll| or |pitch| >
0.7 rad, trunk below 0.22 m, or a body other than a foot on the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..closed_loop import (
    ClosedLoop,
    FootContactSensor,
    FootHeightSensor,
    TrunkStateSensor,
    _add_ground,
    _connect_through_effort_limits,
)
from ..controllers import Stack3d
from ..core.generator import TrajectoryGenerator
from ..core.params import JOINT_NAMES
from ..disturbance import TrunkPush
from ..model import JOINT_NAMES_3D, QUADRUPED_JOINT_MAP, add_quadruped, set_base_pose, set_leg_positions, standing_height
from ..robots import ROBOTS_3D
from ..run import Built, RunResult, add_loggers, make_generator, speed_source
from ..scenario import LoadedScenario, parse_scenario
from .stack3d import Stack3dController


def loaded_3d(profile: str, duration: float | None = None, name: str = "stack3d", description: str = "",
              overrides: dict | None = None) -> LoadedScenario:
    """A LoadedScenario of the 3-D stack (``robot: table3_3d``, ``plant.base: free``, ``controller: !Stack3d``,
    default gains, no recording) for ``profile`` (the scenario files' syntax: ``constant:1.19``,
    ``paper-ramp``, ...), with ``overrides`` (dotted scenario keys: ``{"yaw_rate": 0.5,
    "controller.gains.clearance": 0.05}``): a diagrams/*_3d.yaml without the file, for tests and experiments."""
    text = (f"description: {description or profile + ', 3-D stack, free base'!r}\nprofile: {profile!r}\n"
            f"duration: {'null' if duration is None else float(duration)}\ngenerator: python\nrobot: table3_3d\n"
            "plant:\n  base: free\ncontroller: !Stack3d {}\nmeshcat:\n  record: false\n")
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
class Built3d(Built):
    """run.Built of the 3-D loop, with the stack (its MPC's solve counts: run_result3d)."""

    stack: Stack3dController | None = None


def build3d(loaded: LoadedScenario, meshcat: Meshcat | None = None, generator=None) -> Built3d:
    """The 3-D closed loop's diagram for ``loaded``: its profile and yaw-rate / lateral-speed commands
    (LoadedScenario.command), generator (or ``generator``, as run.build), parameters, plant physics, push, log
    period and ``controller: !Stack3d`` gains; ``plant.base`` must be ``free`` and ``robot`` a 3-D robot
    (parse_scenario checks both). ``meshcat``: a MeshcatVisualizer on it (as run.build)."""
    config = loaded.scenario.plant
    controller = loaded.scenario.controller
    if config.base != "free" or not isinstance(controller, Stack3d) or loaded.scenario.robot not in ROBOTS_3D:
        raise ValueError(f"plant.base = {config.base!r}, controller !{type(controller).__name__}, robot "
                         f"{loaded.scenario.robot!r}: the 3-D loop needs the free base, !Stack3d and a robot of "
                         f"{', '.join(ROBOTS_3D)} (build3d)")
    spec = ROBOTS_3D[loaded.scenario.robot]()
    builder = DiagramBuilder()
    source, t_cmd, v_cmd = speed_source(loaded)
    source.set_name("speed_command")
    builder.AddSystem(source)
    yaw = builder.AddSystem(_command_source(loaded.command("yaw_rate"), "yaw_rate"))
    yaw.set_name("yaw_rate_command")
    lat = builder.AddSystem(_command_source(loaded.command("lateral_speed"), "lateral_speed"))
    lat.set_name("lateral_speed_command")
    if generator is None:
        generator = make_generator(loaded, QUADRUPED_JOINT_MAP)
        generator.set_name("gait_generator")
    builder.AddSystem(generator)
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

    if controller.sagittal is not None:
        from .sagittal3d import add_sagittal_stack

        # the planar stack plans over the whole run's command (as closed_loop's !Stack)
        _, speeds = loaded.profile.sample(loaded.gait_params.sample_period, loaded.duration + 1.0)
        ctx0 = plant.CreateDefaultContext()
        set_leg_positions(plant, ctx0, model, QUADRUPED_JOINT_MAP.to_model(
            TrajectoryGenerator(loaded.gait_params).peek(float(speeds[0])).q))
        torques, stack, _, side = add_sagittal_stack(
            builder, plant, model, spec, controller.sagittal, controller.frontal, config, loaded.gait_params, speeds,
            generator, lat.get_output_port(), yaw.get_output_port(), standing_height(plant, ctx0, model))
        stack.keep_alive = side  # the planar model the window plans with lives in that builder
    else:
        stack = builder.AddSystem(Stack3dController(spec, plant, model, loaded.gait_params, QUADRUPED_JOINT_MAP,
                                                    controller.gains))
        stack.set_name("stack3d")
        for name in ("q_desired", "qdot_desired", "leg_phases", "stance"):
            builder.Connect(generator.GetOutputPort(name), stack.GetInputPort(name))
        builder.Connect(source.get_output_port(), stack.GetInputPort("speed"))
        builder.Connect(yaw.get_output_port(), stack.GetInputPort("yaw_rate"))
        builder.Connect(lat.get_output_port(), stack.GetInputPort("lateral_speed"))
        builder.Connect(plant.get_state_output_port(), stack.GetInputPort("plant_state"))
        torques = stack.GetOutputPort("actuation")
    _connect_through_effort_limits(builder, plant, model, actuators, torques)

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
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat,
            MeshcatVisualizerParams(publish_period=1.0 / loaded.scenario.meshcat.frames_per_second))
    diagram = builder.Build()
    diagram.set_name(loaded.name)
    loop = ClosedLoop(plant=plant, scene_graph=scene_graph, model=model, controller=stack, foot_contact=feet,
                      foot_height=heights, trunk_state=trunk, generator=generator, config=config,
                      controller_config=controller, robot=spec)
    return Built3d(diagram=diagram, loop=loop, generator=generator, source=source, loggers=loggers,
                   joint_map=QUADRUPED_JOINT_MAP, meshcat=meshcat, visualizer=visualizer, command_times=t_cmd,
                   command=v_cmd, stack=stack)


def posed_simulator3d(loaded: LoadedScenario, built: Built3d) -> Simulator:
    """A Simulator with the robot in the generator's first pose (abduction joints at zero), the lowest foot on
    the ground, trunk level and moving at the first command (``plant.initial_speed_from_command``)."""
    simulator = Simulator(built.diagram)
    plant, model = built.loop.plant, built.loop.model
    pctx = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    u0 = float(built.command[0])
    first = TrajectoryGenerator(loaded.gait_params).peek(u0)
    q, qd = QUADRUPED_JOINT_MAP.to_model(first.q, first.qdot)
    if getattr(built.stack, "plan", None) is not None:
        # the planar stack's references start at its retargeted first sample (as closed_loop.initialize)
        q, qd = QUADRUPED_JOINT_MAP.to_model(built.stack.plan.q[0], built.stack.plan.qdot[0])
    set_leg_positions(plant, pctx, model, q)
    for name, rate in zip(JOINT_NAMES, qd, strict=True):
        plant.GetJointByName(name, model).set_angular_rate(pctx, float(rate))
    set_base_pose(plant, pctx, model, "free", 0.0, 1.0)
    cfg = loaded.scenario.plant
    z0 = cfg.initial_height or standing_height(plant, pctx, model)
    set_base_pose(plant, pctx, model, "free", 0.0, z0, 0.0, u0 if cfg.initial_speed_from_command else 0.0)
    return simulator


def run_result3d(loaded: LoadedScenario, built: Built3d, ctx, monitor, wall: float, t: np.ndarray, data: dict,
                 meshcat_html: str | None = None) -> RunResult:
    """The RunResult of a 3-D run (run.simulate's last step for a Built3d): the logs ``data`` (name -> rows,
    cut to the common length, at times ``t``) with the sagittal joints in the planar layout and the 3-D
    signals (abduction angles and torques, their limits, the MPC forces and solve counts, the commands) in
    ``extras``."""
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
        meshcat_html=meshcat_html, foot_height=data["foot_height"], effort_limit=limits[:12],
        extras={"abduction_q": data["state"][:, abcol], "abduction_torque": data["torque"][:, 12:],
                "abduction_effort_limit": limits[12:], "mpc_forces": data["mpc_forces"],
                "yaw_rate_command": data["yaw_rate_command"][:, 0],
                "lateral_speed_command": data["lateral_speed_command"][:, 0],
                "mpc_solves": solves, "mpc_failures": failures, "final_trunk_x": float(data["trunk"][-1, 0])
                if len(t) else math.nan})


__all__ = ["Built3d", "build3d", "loaded_3d", "posed_simulator3d", "run_result3d"]
