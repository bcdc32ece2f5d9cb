"""Build and simulate a scenario's diagram: speed source -> generator -> closed loop, with loggers.

::

    speed_command (TrajectorySource) -> gait_generator -> desired_state -> plant (PD) -> sensors
                                                 \\-> stance, q_desired, likelihoods -> loggers

Data flows one way: the scenario (``drake_gait.scenario``) says what to run, this module runs it and
returns the logs (:class:`RunResult`); ``drake_gait.report`` turns them into metrics, plots and files.
:func:`simulate` is the one way a whole run is made: ``drake-gait run``, campaigns and tuning, the tests,
the benchmarks and the scripts in experiments/ all call it on a :class:`~drake_gait.scenario.LoadedScenario`
(a scenario file, with ``load_scenario(path, overrides={"plant.friction": 0.6, "duration": 3.0})`` for
variants), so every number comes from one physics and one set of logs.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Box, Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, Rgba
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from .closed_loop import TRUNK_STATE_NAMES, ClosedLoop, FallMonitor, add_fall_monitor, build_closed_loop, initialize
from .core.generator import TrajectoryGenerator
from .core.params import JOINT_NAMES
from .disturbance import TrunkPush
from .joint_map import JointMap
from .model import QUADRUPED_JOINT_MAP
from .robots import ROBOTS
from .scenario import LoadedScenario
from .systems import GaitGenerator


class _DrakeNoise(logging.Filter):
    """Drops pydrake's log lines that say nothing about this model: the ground is a HalfSpace, which no
    deformable body touches and Meshcat does not draw (the report draws ground tiles instead, see
    _add_ground_tile), and the Meshcat server's address (it listens while any Meshcat lives, also when it
    only records; ``drake-gait run --meshcat`` prints the address itself)."""

    NOISE = ("half spaces are not currently supported for deformable contact",
             "Meshcat does not display HalfSpace geometry",
             "Meshcat listening for connections at")

    def filter(self, record: logging.LogRecord) -> bool:
        msg = record.getMessage()
        return not any(n in msg for n in self.NOISE)


# pydrake forwards Drake's spdlog messages to the Python logger "drake": filter them there, once
if not any(isinstance(f, _DrakeNoise) for f in logging.getLogger("drake").filters):
    logging.getLogger("drake").addFilter(_DrakeNoise())


#: (logger name, what it logs)
LOGS = {
    "command": "commanded forward speed, m/s (the speed source)",
    "desired_state": "desired_state the plant tracks: model q then qdot (24), the generator's or the stance layer's",
    "q_desired": "generator q_desired, paper convention (12)",
    "likelihoods": "generator gait_likelihoods (5)",
    "stance": "generator desired stance, 1/0 (4)",
    "state": "plant state [q; v] (all positions then all velocities)",
    "contact": "measured foot contact, 1/0 (4)",
    "torque": "net actuation of the 12 joints, N m",
    "trunk": "trunk pose and velocity (closed_loop.TRUNK_STATE_NAMES)",
}


@dataclass
class Built:
    """A built scenario diagram and its handles."""

    diagram: Diagram
    loop: ClosedLoop
    generator: object
    source: TrajectorySource
    loggers: dict[str, VectorLogSink]
    joint_map: JointMap
    meshcat: Meshcat | None
    visualizer: MeshcatVisualizer | None
    command_times: np.ndarray
    command: np.ndarray


@dataclass
class RunResult:
    """Logs of one simulation (rows at the log period, from t0 to the end or the fall)."""

    loaded: LoadedScenario
    t: np.ndarray  # (n,)
    command: np.ndarray  # (n,) m/s
    q_desired: np.ndarray  # (n, 12) paper convention, rad
    q_measured: np.ndarray  # (n, 12) paper convention, rad
    desired_state: np.ndarray  # (n, 24) model convention
    likelihoods: np.ndarray  # (n, 5)
    stance: np.ndarray  # (n, 4) desired, 1/0
    contact: np.ndarray  # (n, 4) measured, 1/0
    torque: np.ndarray  # (n, 12) N m
    trunk: np.ndarray  # (n, 12)
    fall: FallMonitor
    sim_time: float  # simulated seconds
    wall_time: float  # seconds spent in AdvanceTo
    diagram: Diagram
    meshcat_html: str | None = None
    extras: dict = field(default_factory=dict)
    foot_height: np.ndarray | None = None  # (n, 4) measured, m (closed_loop.FootHeightSensor)
    effort_limit: np.ndarray | None = None  # (12,) the plant's actuator effort limits, N m, JOINT_NAMES order
    mpc_forces: np.ndarray | None = None  # (n, 8) under controller !Stack: the held force plan, (fx, fz) per leg, N, world
    foot_force: np.ndarray | None = None  # (n, 8) under controller !Stack: the ground's force on each foot, (fx, fz), N, world

    @property
    def realtime_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0.0 else math.inf

    def column(self, name: str) -> np.ndarray:
        """The trunk log's column ``name`` (one of closed_loop.TRUNK_STATE_NAMES: ``x``, ``pitch``, ``vx``, ...)."""
        return self.trunk[:, TRUNK_STATE_NAMES.index(name)]


def make_generator(loaded: LoadedScenario, joint_map: JointMap):
    """The scenario's generator system (not yet in a builder)."""
    if loaded.scenario.generator == "fmu":
        from .systems import FmuGaitGenerator

        return FmuGaitGenerator(loaded.gait_params, joint_map, loaded.fmu_path)
    return GaitGenerator(loaded.gait_params, joint_map, update=loaded.scenario.generator_update)


def speed_source(loaded: LoadedScenario) -> tuple[TrajectorySource, np.ndarray, np.ndarray]:
    """The profile sampled at the generator's sample times, as a C++ source (exact at every sample)."""
    dt = loaded.gait_params.sample_period
    # one sample past the end so the last update (and the last log) still reads the profile
    t, v = loaded.profile.sample(dt, loaded.duration + dt)
    return TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, v[None, :])), t, v


def add_loggers(builder: DiagramBuilder, ports: dict, period: float) -> dict[str, VectorLogSink]:
    """A ``VectorLogSink`` named ``log_<name>`` on each of ``ports`` (name -> output port), sampling every
    ``period`` s; returns them by name (``RunResult`` reads them back with ``FindLog``)."""
    loggers = {}
    for name, port in ports.items():
        sink = builder.AddSystem(VectorLogSink(port.size(), period))
        sink.set_name(f"log_{name}")
        builder.Connect(port, sink.get_input_port())
        loggers[name] = sink
    return loggers


def _is_3d(loaded: LoadedScenario) -> bool:
    # the 3-D stack (controller !Stack3d; parse_scenario checks its robot and free base) has its own builder
    from .controllers import Stack3d

    return isinstance(loaded.scenario.controller, Stack3d)


def build(loaded: LoadedScenario, meshcat: Meshcat | None = None, generator=None) -> Built:
    """Build the scenario's diagram. ``generator`` (a system with GaitGenerator's output ports, and its ``speed``
    input if it has one) replaces the scenario's; the benchmark uses that for its variants. Under
    ``controller: !Stack3d`` the diagram is drake_gait.control.build3d's (a ``Built3d``)."""
    if _is_3d(loaded):
        from .control.build3d import build3d

        return build3d(loaded, meshcat, generator)
    joint_map = QUADRUPED_JOINT_MAP
    builder = DiagramBuilder()
    source, t_cmd, v_cmd = speed_source(loaded)
    source.set_name("speed_command")
    builder.AddSystem(source)
    if generator is None:
        generator = make_generator(loaded, joint_map)
        generator.set_name("gait_generator")
    builder.AddSystem(generator)
    if generator.HasInputPort("speed"):  # a playback stand-in has no input
        builder.Connect(source.get_output_port(), generator.GetInputPort("speed"))
    # the whole run's command at the generator's samples, past the end by a second (a force plan's horizon)
    _, speeds = loaded.profile.sample(loaded.gait_params.sample_period, loaded.duration + 1.0)
    loop = build_closed_loop(builder, loaded.scenario.plant, generator, loaded.gait_params, loaded.scenario.controller,
                             ROBOTS[loaded.scenario.robot](), speeds=speeds)
    if loop.stance_layer is not None and not generator.HasOutputPort("speed"):
        # the GaitGenerator has no speed output; the stance layer reads the command (the speed the
        # generator uses unless its speed smoother is on; the layer only uses it for eq 9's s_H)
        builder.Connect(source.get_output_port(), loop.stance_layer.GetInputPort("speed"))
    plant = loop.plant
    if loaded.scenario.push.active:
        push = builder.AddSystem(TrunkPush(plant.GetBodyByName("trunk", loop.model), loaded.scenario.push))
        push.set_name("trunk_push")
        builder.Connect(push.get_output_port(), plant.get_applied_spatial_force_input_port())
    ports = {
        "command": source.get_output_port(),
        "desired_state": (loop.stance_layer.GetOutputPort("desired_state") if loop.stance_layer is not None
                          else loop.stack.GetOutputPort("desired_state") if loop.stack is not None
                          else generator.GetOutputPort("desired_state")),
        "q_desired": generator.GetOutputPort("q_desired"),
        "likelihoods": generator.GetOutputPort("gait_likelihoods"),
        "stance": generator.GetOutputPort("stance"),
        "state": plant.get_state_output_port(),
        "contact": loop.foot_contact.GetOutputPort("foot_contact"),
        "foot_height": loop.foot_height.get_output_port(),
        "torque": plant.get_net_actuation_output_port(loop.model),
        "trunk": loop.trunk_state.get_output_port(),
    }
    if loop.stack is not None:
        ports["mpc_forces"] = loop.stack.GetOutputPort("mpc_forces")
        ports["foot_force"] = loop.foot_contact.GetOutputPort("foot_force")
    loggers = add_loggers(builder, ports, loaded.scenario.log_period)
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, loop.scene_graph, meshcat,
            MeshcatVisualizerParams(publish_period=1.0 / loaded.scenario.meshcat.frames_per_second))
    diagram = builder.Build()
    diagram.set_name(loaded.name)
    return Built(diagram, loop, generator, source, loggers, joint_map, meshcat, visualizer, t_cmd, v_cmd)


def _add_ground_tile(meshcat: Meshcat, loaded: LoadedScenario) -> None:
    # Meshcat does not draw the plant's HalfSpace ground: striped tiles (1 m each, so the motion shows)
    # stand in for it, under /drake so that they move with the scene (see _follow_trunk).
    length = int(math.ceil(loaded.gait_params.max_speed * loaded.duration)) + 10
    for i in range(-5, length):
        shade = 0.78 if i % 2 else 0.68
        path = f"/drake/ground_tiles/{i}"
        meshcat.SetObject(path, Box(1.0, 3.0, 0.02), Rgba(shade, shade + 0.06, shade - 0.05, 1.0))
        meshcat.SetTransform(path, RigidTransform([i + 0.5, 0.0, -0.01]))
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetCameraPose(np.array([0.6, -2.6, 0.9]), np.array([0.0, 0.0, 0.35]))


def _follow_trunk(meshcat: Meshcat, t: np.ndarray, x: np.ndarray, fps: float, y: np.ndarray | None = None) -> None:
    # The robot runs tens of metres and the orbit camera keeps looking at the origin: shift the whole
    # scene back by the trunk's x (and y, on the free base) in every recorded frame, so the camera travels
    # with the robot.
    animation = meshcat.get_mutable_recording()
    if len(t) == 0:
        return
    for frame in range(int(t[-1] * fps) + 1):
        xf = float(np.interp(frame / fps, t, x))
        yf = 0.0 if y is None else float(np.interp(frame / fps, t, y))
        animation.SetTransform(frame, "/drake", RigidTransform([-xf, -yf, 0.0]))


def _add_ground_tiles_xy(meshcat: Meshcat, x: np.ndarray, y: np.ndarray) -> None:
    # The 3-D robot turns and drifts off _add_ground_tile's 3 m wide strip: a 1 m checkerboard under the
    # trunk's whole path (known after the run; Meshcat keeps objects set after the recording in its page).
    if len(x) == 0:
        return
    x0, x1 = int(math.floor(np.min(x))) - 3, int(math.ceil(np.max(x))) + 3
    y0, y1 = int(math.floor(np.min(y))) - 3, int(math.ceil(np.max(y))) + 3
    meshcat.Delete("/drake/ground_tiles")
    for i in range(x0, x1):
        for j in range(y0, y1):
            shade = 0.78 if (i + j) % 2 else 0.68
            path = f"/drake/ground_tiles/{i}_{j}"
            meshcat.SetObject(path, Box(1.0, 1.0, 0.02), Rgba(shade, shade + 0.06, shade - 0.05, 1.0))
            meshcat.SetTransform(path, RigidTransform([i + 0.5, j + 0.5, -0.01]))


def _joint_columns(plant, model) -> tuple[np.ndarray, np.ndarray]:
    nq = plant.num_positions()
    joints = [plant.GetJointByName(n, model) for n in JOINT_NAMES]
    return (np.array([j.position_start() for j in joints]), np.array([nq + j.velocity_start() for j in joints]))


def posed_simulator(loaded: LoadedScenario, built: Built) -> Simulator:
    """A Simulator of ``built.diagram`` with the robot posed in the generator's first sample (a peek at
    the first command), as the generator's initialization event will also output it; not yet
    initialized."""
    if _is_3d(loaded):
        from .control.build3d import posed_simulator3d

        return posed_simulator3d(loaded, built)
    simulator = Simulator(built.diagram)
    u0 = float(built.command[0])
    first = TrajectoryGenerator(loaded.gait_params).peek(u0)
    initialize(built.loop, simulator.get_mutable_context(),
               desired_state=built.joint_map.desired_state(first.q, first.qdot), speed=u0, reference=first)
    return simulator


def simulate(loaded: LoadedScenario, progress: bool | Callable[[str], None] = False,
             record: bool | None = None, generator=None, live: bool = False) -> RunResult:
    """Simulate ``loaded`` to its duration or to a fall; ``progress`` reports once per simulated second:
    True shows a progress bar on stderr when it is a terminal (a line per second when it is a log), a
    callable gets the line. ``record``: the Meshcat animation (default: the scenario's ``meshcat.record``).
    ``generator`` replaces the scenario's generator system (:func:`build`; e.g. the offline stand-in
    ``closed_loop.trajectory_generator``). ``live``: watch in a browser (Meshcat's address on stderr;
    paced at real time), recording too. Under ``controller: !Stack3d`` the diagram, first pose and result are
    drake_gait.control.build3d's (the free-floating 3-D robot; its extras hold the 3-D signals)."""
    bar = None
    if progress is True and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=round(loaded.duration, 3), desc=f"[{loaded.name}] simulating", unit="s", file=sys.stderr,
                   bar_format="{desc} {bar} {n:.2f}/{total:.2f} s [{elapsed}<{remaining}]{postfix}")
    say = (lambda msg: print(msg, file=sys.stderr, flush=True)) if progress is True else (progress or None)
    record = loaded.scenario.meshcat.record if record is None else record
    # recording only needs the Meshcat object, but Drake's always serves: on this machine only, unless
    # someone is to watch (--meshcat, perhaps from another machine)
    meshcat = (Meshcat() if live else Meshcat(MeshcatParams(host="localhost"))) if record or live else None
    if live:
        print(f"[{loaded.name}] Meshcat: watch the run at {meshcat.web_url()}", file=sys.stderr, flush=True)
    built = build(loaded, meshcat, generator)
    simulator = posed_simulator(loaded, built)
    if live:
        simulator.set_target_realtime_rate(1.0)
    ctx = simulator.get_mutable_context()
    monitor = add_fall_monitor(simulator, built.loop, loaded.scenario.fall)
    fps = loaded.scenario.meshcat.frames_per_second
    if built.visualizer is not None:
        _add_ground_tile(built.meshcat, loaded)
        built.meshcat.StartRecording(fps)
    simulator.Initialize()
    duration = loaded.duration
    wall = 0.0
    next_t = 0.0
    while ctx.get_time() < duration and not monitor.fallen:
        next_t = min(next_t + 1.0, duration)
        start = time.perf_counter()
        simulator.AdvanceTo(next_t)
        wall += time.perf_counter() - start
        if say:
            trunk = built.loop.trunk_state.get_output_port().Eval(built.loop.trunk_state.GetMyContextFromRoot(ctx))
            cmd = float(built.source.get_output_port().Eval(built.source.GetMyContextFromRoot(ctx))[0])
            rate = ctx.get_time() / wall if wall > 0 else math.inf
            if bar is not None:
                bar.set_postfix_str(f"command {cmd:4.2f} m/s, trunk x {trunk[0]:5.2f} m, vx {trunk[6]:4.2f} m/s, "
                                    f"{rate:.2f}x real time", refresh=False)
                bar.update(round(ctx.get_time(), 3) - bar.n)
            else:
                say(f"[{loaded.name}] t = {ctx.get_time():6.2f} / {duration:.2f} s   command {cmd:5.2f} m/s   "
                    f"trunk x = {trunk[0]:6.2f} m  vx = {trunk[6]:5.2f} m/s   (wall {wall:6.1f} s, "
                    f"{rate:.2f}x real time)")
    if bar is not None:
        bar.close()
    if monitor.fallen and say:
        say(f"[{loaded.name}] fell at t = {monitor.time:.3f} s: {monitor.reason}")
    logs = {name: sink.FindLog(ctx) for name, sink in built.loggers.items()}
    t = logs["command"].sample_times()
    data = {name: log.data().T for name, log in logs.items()}
    n = min(len(log.sample_times()) for log in logs.values())
    data = {name: d[:n] for name, d in data.items()}
    html = None
    three_d = _is_3d(loaded)
    if built.visualizer is not None:
        built.meshcat.StopRecording()
        if three_d:
            _add_ground_tiles_xy(built.meshcat, data["trunk"][:, 0], data["trunk"][:, 1])
        _follow_trunk(built.meshcat, t[:n], data["trunk"][:, 0], fps, data["trunk"][:, 1] if three_d else None)
        built.meshcat.PublishRecording()
        html = built.meshcat.StaticHtml()
    if three_d:
        from .control.build3d import run_result3d

        return run_result3d(loaded, built, ctx, monitor, wall, t[:n], data, html)
    qcol, _ = _joint_columns(built.loop.plant, built.loop.model)
    ds = data["desired_state"]
    extras = {"final_trunk_x": float(built.loop.plant.EvalBodyPoseInWorld(
        built.loop.plant.GetMyContextFromRoot(ctx),
        built.loop.plant.GetBodyByName("trunk", built.loop.model)).translation()[0])}
    stack = getattr(built.loop, "stack", None)
    if stack is not None:  # the stack's force plans (or receding windows) and those not solved, for metrics.json
        extras["mpc_solves"], extras["mpc_failures"] = stack.solve_counts(stack.GetMyContextFromRoot(ctx))
    return RunResult(
        loaded=loaded, t=t[:n], command=data["command"][:, 0],
        q_desired=data["q_desired"], q_measured=built.joint_map.to_paper(data["state"][:, qcol]),
        desired_state=ds, likelihoods=data["likelihoods"], stance=data["stance"], contact=data["contact"],
        torque=data["torque"], trunk=data["trunk"], fall=monitor, sim_time=ctx.get_time(), wall_time=wall,
        diagram=built.diagram, meshcat_html=html, foot_height=data["foot_height"],
        effort_limit=np.array([built.loop.plant.GetJointActuatorByName(n, built.loop.model).effort_limit()
                               for n in JOINT_NAMES]),
        mpc_forces=data.get("mpc_forces"), foot_force=data.get("foot_force"), extras=extras,
    )
