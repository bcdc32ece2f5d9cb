"""The GaitGenerator Drake system against the numpy core it wraps."""

from __future__ import annotations

import re

import numpy as np
import pytest
import yaml
from drake_fixtures import logged_diagram
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains, RevoluteJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator, Simulator_
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from drake_gait.core import GaitParams, GeneratorState, SpeedInputError, TrajectoryGenerator, generate
from drake_gait.core.params import JOINT_NAMES
from drake_gait.joint_map import JointMap
from drake_gait.systems import OUTPUT_PORTS, GaitGenerator, GaitGenerator_, GaitSpeedInputError

T = GaitParams().sample_period
SAMPLE_FIELDS = {"q_desired": "q", "qdot_desired": "qdot", "gait_likelihoods": "likelihoods",
                 "footfall_offsets": "offsets", "leg_phases": "phases", "stance": "stance"}


def _ramp_source(v0: float, v1: float, duration: float) -> TrajectorySource:
    return TrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, duration], np.array([[v0, v1]])))


def _expected(speeds, params, joint_map, state=None):
    core = TrajectoryGenerator(params, state)
    samples = [core.step(u) for u in speeds]
    out = {port: np.array([getattr(s, fld) for s in samples], dtype=float) for port, fld in SAMPLE_FIELDS.items()}
    out["desired_state"] = np.array([joint_map.desired_state(s.q, s.qdot) for s in samples])
    return out


def _assert_same_state(a: GeneratorState, b: GeneratorState) -> None:
    np.testing.assert_array_equal(a.as_array(), b.as_array())  # NaN (no speed yet) equals NaN here


def _assert_logs_match_core(diagram, context, logs, params, joint_map, state=None):
    # A logger publishing at t_k sees the state before that instant's update, i.e. after the update at
    # t_{k-1}: column k + 1 is sample k. The speed logged at t_k is exactly what the update at t_k read.
    speeds = logs["speed"].FindLog(context).data()[0]
    expected = _expected(speeds[:-1], params, joint_map, state)
    for name, _ in OUTPUT_PORTS:
        data = logs[name].FindLog(context).data().T
        np.testing.assert_array_equal(data[1:], expected[name], err_msg=name)
    return expected


def test_ports_names_and_sizes_match_the_docstring():
    gen = GaitGenerator()
    assert gen.num_input_ports() == 1
    assert gen.get_input_port(0).get_name() == "speed" and gen.get_input_port(0).size() == 1
    assert gen.get_speed_input_port().get_index() == 0
    assert [(gen.get_output_port(i).get_name(), gen.get_output_port(i).size())
            for i in range(gen.num_output_ports())] == list(OUTPUT_PORTS)
    assert dict(OUTPUT_PORTS) == {"desired_state": 24, "q_desired": 12, "qdot_desired": 12, "gait_likelihoods": 5,
                                  "footfall_offsets": 4, "leg_phases": 4, "stance": 4}
    block = re.search(r"\.\. pydrake_system::\n\n((?:\s{12}.*\n|\n)+)", type(gen).__doc__).group(1)
    doc = yaml.safe_load("\n".join(line[12:] for line in block.splitlines()))
    assert doc["input_ports"] == ["speed"]
    assert doc["output_ports"] == [name for name, _ in OUTPUT_PORTS]
    assert gen.num_continuous_states() == 0


def test_one_update_per_sample_period_from_t0():
    gen = GaitGenerator(GaitParams(sample_period=0.004))
    ctx = gen.CreateDefaultContext()
    gen.get_input_port(0).FixValue(ctx, [1.0])
    sim = Simulator(gen, ctx)
    sim.AdvanceTo(10 * 0.004)  # updates at 0, T, ..., 9T done; the one at 10T is pending
    assert gen.generator_state(ctx).step == 10
    sim.AdvanceTo(10.5 * 0.004)
    assert gen.generator_state(ctx).step == 11
    assert sim.get_num_unrestricted_updates() == 11 + 1  # and the initialization event
    assert sim.get_num_discrete_updates() == 0


@pytest.mark.parametrize("update", ["unrestricted", "discrete"])
def test_outputs_equal_the_core_sample_for_sample_over_a_ramp(update):
    gen = GaitGenerator(update=update)
    assert gen.update_kind == update
    diagram, logs = logged_diagram(gen, _ramp_source(0.0, 4.5, 1.5))  # walk to rotary gallop
    sim = Simulator(diagram)
    sim.AdvanceTo(1.5)
    expected = _assert_logs_match_core(diagram, sim.get_context(), logs, gen.gait_params, gen.joint_map)
    assert len(expected["q_desired"]) == 1500
    # the ramp really crosses every gait: each likelihood dominates somewhere
    assert set(np.argmax(expected["gait_likelihoods"], axis=1)) == {0, 1, 2, 3, 4}
    # and right after the update at t_k the ports hold sample k itself
    ctx = gen.GetMyContextFromRoot(sim.get_mutable_context())
    sim.AdvancePendingEvents()
    core = TrajectoryGenerator()
    for u in logs["speed"].FindLog(sim.get_context()).data()[0]:
        last = core.step(u)
    np.testing.assert_array_equal(gen.GetOutputPort("q_desired").Eval(ctx), last.q)
    _assert_same_state(gen.generator_state(ctx), core.state)


def test_outputs_equal_the_core_with_smoother_and_joint_map():
    params = GaitParams(speed_filter_time_constant=0.15, circular_blend=True, smooth_kernel=True)
    sign = np.where(np.arange(12) % 2 == 0, 1.0, -1.0)
    jmap = JointMap(sign=sign, offset=np.linspace(-0.3, 0.3, 12))
    gen = GaitGenerator(params, jmap)
    source = TrajectorySource(PiecewisePolynomial.ZeroOrderHold([0.0, 0.3, 1.0], np.array([[0.8, 3.0, 3.0]])))
    diagram, logs = logged_diagram(gen, source)
    sim = Simulator(diagram)
    sim.AdvanceTo(0.8)
    expected = _assert_logs_match_core(diagram, sim.get_context(), logs, params, jmap)
    q, qdot = expected["q_desired"], expected["qdot_desired"]
    np.testing.assert_array_equal(expected["desired_state"][:, :12], sign * q + jmap.offset)
    np.testing.assert_array_equal(expected["desired_state"][:, 12:], sign * qdot)


def test_initial_outputs_before_the_first_update():
    gen = GaitGenerator()
    builder = DiagramBuilder()
    builder.AddSystem(gen)
    src = builder.AddSystem(ConstantVectorSource([2.69]))
    builder.Connect(src.get_output_port(), gen.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = gen.GetMyContextFromRoot(sim.get_mutable_context())
    # freshly allocated: the standstill pose of the initial state
    np.testing.assert_array_equal(gen.GetOutputPort("q_desired").Eval(ctx), TrajectoryGenerator().peek(0.0).q)
    sim.Initialize()
    # initialised: sample 0 of the actual command, and the phase has not moved yet
    sample0 = TrajectoryGenerator().peek(2.69)
    np.testing.assert_array_equal(gen.GetOutputPort("q_desired").Eval(ctx), sample0.q)
    np.testing.assert_array_equal(gen.GetOutputPort("stance").Eval(ctx), sample0.stance.astype(float))
    _assert_same_state(gen.generator_state(ctx), GeneratorState())
    sim.AdvancePendingEvents()  # the update at t0 gives the same outputs and advances the phase
    np.testing.assert_array_equal(gen.GetOutputPort("q_desired").Eval(ctx), sample0.q)
    assert gen.generator_state(ctx).step == 1 and gen.generator_state(ctx).phase > 0.0


def test_initial_state_is_where_the_system_starts():
    start = GeneratorState(step=0, phase=0.4, last_speed=2.0)
    gen = GaitGenerator(initial_state=start)
    diagram, logs = logged_diagram(gen, _ramp_source(2.0, 3.0, 0.3))
    sim = Simulator(diagram)
    sim.AdvanceTo(0.3)
    _assert_logs_match_core(diagram, sim.get_context(), logs, gen.gait_params, gen.joint_map, start)


def _tiny_leg_plant(builder, time_step=T, sampled_ports=True):
    """12 revolute joints named and actuated in JOINT_NAMES order, PD-controlled by the plant, no gravity."""
    config = MultibodyPlantConfig(time_step=time_step, use_sampled_output_ports=sampled_ports)
    plant, _ = AddMultibodyPlant(config, builder)
    inst = plant.AddModelInstance("legs")
    inertia = SpatialInertia(0.1, np.zeros(3), UnitInertia.SolidSphere(0.05))
    for name in JOINT_NAMES:
        body = plant.AddRigidBody(f"{name}_link", inst, inertia)
        joint = plant.AddJoint(RevoluteJoint(name, plant.world_frame(), body.body_frame(), [0.0, 1.0, 0.0]))
        act = plant.AddJointActuator(f"{name}_motor", joint)
        act.set_controller_gains(PdControllerGains(p=400.0, d=10.0))
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    plant.Finalize()
    return plant, inst


def test_desired_state_plugs_into_the_plants_desired_state_input():
    builder = DiagramBuilder()
    plant, inst = _tiny_leg_plant(builder)
    gen = builder.AddSystem(GaitGenerator())
    src = builder.AddSystem(ConstantVectorSource([1.19]))
    builder.Connect(src.get_output_port(), gen.get_input_port())
    port = plant.get_desired_state_input_port(inst)
    assert port.size() == gen.get_desired_state_output_port().size()
    builder.Connect(gen.get_desired_state_output_port(), port)
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant_ctx = plant.GetMyContextFromRoot(ctx)
    plant.SetPositions(plant_ctx, inst, TrajectoryGenerator().peek(1.19).q)
    sim.AdvanceTo(0.5)
    q = plant.GetPositions(plant_ctx, inst)
    q_des = gen.GetOutputPort("q_desired").Eval(gen.GetMyContextFromRoot(ctx))
    # the actuators follow the generator joint by joint (so the orders agree); a PD loop lags a little
    assert np.abs(q - q_des).max() < 0.1
    assert [plant.get_joint_actuator(i).joint().name() for i in plant.GetJointActuatorIndices(inst)] == \
        list(JOINT_NAMES)


@pytest.mark.parametrize("sampled_ports, update, delay", [(False, "unrestricted", 0), (True, "unrestricted", 1),
                                                         (False, "discrete", 1), (True, "discrete", 1)])
def test_plant_sees_the_same_samples_as_from_a_trajectory_source(sampled_ports, update, delay):
    # The generator's update at t_k is applied before the plant's discrete step at t_k. A plant that reads
    # its input in that step uses sample k, exactly what a C++ TrajectorySource of the offline trajectory
    # with knots at the sample times gives it. A plant with sampled output ports (MultibodyPlantConfig's
    # default) steps from its inputs as they were before the updates of t_k: sample k - 1, which the
    # TrajectorySource reproduces with its knots one sample later. A discrete-update generator is updated
    # together with the plant, from the same context: sample k - 1 whatever the plant's port mode.
    # Same references, same motion.
    profile = PiecewisePolynomial.FirstOrderHold([0.0, 0.4], np.array([[1.0, 3.0]]))
    t = np.arange(401) * T
    speeds = np.array([profile.value(tk)[0, 0] for tk in t])
    traj = generate(speeds)
    finals = []
    for use_generator in (True, False):
        builder = DiagramBuilder()
        plant, inst = _tiny_leg_plant(builder, sampled_ports=sampled_ports)
        if use_generator:
            gen = builder.AddSystem(GaitGenerator(update=update))
            src = builder.AddSystem(TrajectorySource(profile))
            builder.Connect(src.get_output_port(), gen.get_input_port())
            desired = gen.get_desired_state_output_port()
        else:
            playback = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
                traj.t + delay * T, np.hstack([traj.q, traj.qdot]).T)))
            desired = playback.get_output_port()
        builder.Connect(desired, plant.get_desired_state_input_port(inst))
        sim = Simulator(builder.Build())
        plant.SetPositions(plant.GetMyMutableContextFromRoot(sim.get_mutable_context()), inst, traj.q[0])
        sim.AdvanceTo(0.35)
        finals.append(plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(sim.get_context())))
    np.testing.assert_allclose(finals[0], finals[1], rtol=0, atol=1e-9)


def test_unknown_update_kind_is_refused():
    with pytest.raises(ValueError, match="update = 'continuous' must be one of"):
        GaitGenerator(update="continuous")


@pytest.mark.parametrize("update", ["unrestricted", "discrete"])
def test_clone_and_diagram_clone(update):
    params = GaitParams(q_hind=0.2)
    gen = GaitGenerator(params, initial_state=GeneratorState(phase=0.25), update=update)
    wrapped = gen.Clone()
    clone = wrapped.unwrap()  # pydrake returns a Python leaf system's clone inside a one-system diagram
    assert isinstance(clone, GaitGenerator) and clone is not gen
    assert clone.gait_params == params and clone.initial_state == gen.initial_state
    assert clone.update_kind == update
    assert [clone.get_output_port(i).get_name() for i in range(clone.num_output_ports())] == \
        [n for n, _ in OUTPUT_PORTS]
    assert [wrapped.get_output_port(i).size() for i in range(wrapped.num_output_ports())] == \
        [n for _, n in OUTPUT_PORTS]
    results = []
    for system in (gen, wrapped):
        builder = DiagramBuilder()
        builder.AddSystem(system)
        src = builder.AddSystem(_ramp_source(1.0, 2.5, 0.2))
        builder.Connect(src.get_output_port(), system.get_input_port(0))
        log = builder.AddSystem(VectorLogSink(24, T))
        builder.Connect(system.get_output_port(0), log.get_input_port())
        sim = Simulator(builder.Build())
        sim.AdvanceTo(0.2)
        results.append(log.FindLog(sim.get_context()).data())
    np.testing.assert_array_equal(results[0], results[1])
    # a whole diagram holding a generator clones too, and its clone runs the same
    diagram, logs = logged_diagram(GaitGenerator(), _ramp_source(1.0, 2.5, 0.2))
    twin = diagram.Clone()
    outs = []
    for d in (diagram, twin):
        sim = Simulator(d)
        sim.AdvanceTo(0.2)
        g = d.GetSystems()[0]
        assert isinstance(g, GaitGenerator)
        outs.append(g.GetOutputPort("desired_state").Eval(g.GetMyContextFromRoot(sim.get_context())))
    np.testing.assert_array_equal(outs[0], outs[1])


def test_autodiff_instantiation_refuses_to_run():
    gen = GaitGenerator_[AutoDiffXd]()
    ctx = gen.CreateDefaultContext()
    gen.get_input_port(0).FixValue(ctx, [AutoDiffXd(1.0)])
    with pytest.raises(TypeError, match="double only"):
        Simulator_[AutoDiffXd](gen, ctx).AdvanceTo(0.01)


def test_two_instances_in_one_diagram_are_independent():
    builder = DiagramBuilder()
    gens = [builder.AddSystem(GaitGenerator()), builder.AddSystem(GaitGenerator(GaitParams(q_hind=0.1)))]
    speeds = [1.19, 4.34]
    logs = []
    for g, v in zip(gens, speeds, strict=True):
        src = builder.AddSystem(ConstantVectorSource([v]))
        builder.Connect(src.get_output_port(), g.get_input_port())
        logs.append(builder.AddSystem(VectorLogSink(12, T)))
        builder.Connect(g.GetOutputPort("q_desired"), logs[-1].get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(0.3)
    for g, v, log in zip(gens, speeds, logs, strict=True):
        data = log.FindLog(sim.get_context()).data().T
        core = TrajectoryGenerator(g.gait_params)
        np.testing.assert_array_equal(data[1:], np.array([core.step(v).q for _ in range(len(data) - 1)]))


def test_context_save_restore_and_reinitialisation():
    gen = GaitGenerator(GaitParams(speed_filter_time_constant=0.1))
    diagram, logs = logged_diagram(gen, _ramp_source(0.5, 3.0, 1.0))
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    gctx = gen.GetMyContextFromRoot(ctx)
    sim.AdvanceTo(400 * T)  # Drake's sample times are k * period
    saved = ctx.Clone()
    sim.AdvanceTo(700 * T)
    end_state, end_out = gen.generator_state(gctx), gen.GetOutputPort("desired_state").Eval(gctx).copy()
    # restore at 0.4 and re-initialise: exactly the same continuation
    ctx.SetTimeStateAndParametersFrom(saved)
    sim.Initialize()
    sim.AdvanceTo(700 * T)
    _assert_same_state(gen.generator_state(gctx), end_state)
    np.testing.assert_array_equal(gen.GetOutputPort("desired_state").Eval(gctx), end_out)
    # a context that already took the sample of its instant is not stepped twice on re-initialisation
    sim.AdvancePendingEvents()
    taken = gen.generator_state(gctx)
    assert taken.step == end_state.step + 1
    sim.Initialize()
    sim.AdvanceTo(ctx.get_time() + 0.5 * T)
    _assert_same_state(gen.generator_state(gctx), taken)
    # reset to the defaults and run again from t = 0: the same trajectory as a fresh simulation
    first = logs["desired_state"].FindLog(ctx).data()[:, :701].copy()
    ctx.SetTime(0.0)
    diagram.SetDefaultContext(ctx)
    for name in logs:
        logs[name].FindMutableLog(ctx).Clear()
    sim.Initialize()
    sim.AdvanceTo(700 * T)
    np.testing.assert_array_equal(logs["desired_state"].FindLog(ctx).data(), first)
    # and set_generator_state seeds the memory the next update starts from
    gen.set_generator_state(gctx, GeneratorState(step=3, phase=0.5))
    _assert_same_state(gen.generator_state(gctx), GeneratorState(step=3, phase=0.5))
    with pytest.raises(ValueError, match="phase must be in"):
        gen.set_generator_state(gctx, GeneratorState(phase=1.5))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_bad_speed_fails_the_simulation_with_a_clear_error(bad):
    gen = GaitGenerator()
    gen.set_name("gen")
    builder = DiagramBuilder()
    builder.AddSystem(gen)
    src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
        [0.0, 0.05, 1.0], np.array([[1.0, bad, bad]]))))
    builder.Connect(src.get_output_port(), gen.get_input_port())
    sim = Simulator(builder.Build())
    with pytest.raises(GaitSpeedInputError, match=r"GaitGenerator 'gen': speed input = .*inf|nan") as info:
        sim.AdvanceTo(0.2)
    assert isinstance(info.value, SpeedInputError)
    assert info.value.time == pytest.approx(0.05) and info.value.index == 50
    assert "t = 0.05 s" in str(info.value) and "must be a finite number" in str(info.value)
    # a bad command already at t0 fails at initialisation
    builder = DiagramBuilder()
    gen = builder.AddSystem(GaitGenerator())
    src = builder.AddSystem(ConstantVectorSource([bad]))
    builder.Connect(src.get_output_port(), gen.get_input_port())
    with pytest.raises(GaitSpeedInputError, match="t = 0 s"):
        Simulator(builder.Build()).Initialize()
