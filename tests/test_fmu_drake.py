"""FmuGaitGenerator: a drop-in for GaitGenerator whose numbers come from the C FMU."""

from __future__ import annotations

import math

import fmu_fixtures as fx
import numpy as np
import pytest
from drake_fixtures import logged_diagram
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from drake_gait.core import GaitParams, TrajectoryGenerator
from drake_gait.joint_map import JointMap
from drake_gait.systems import OUTPUT_PORTS, GaitGenerator, GaitSpeedInputError
from drake_gait.systems.fmu_generator import FmuGaitGenerator

fmus, fmu2 = fx.fmus, fx.fmu2  # session fixtures
T = GaitParams().sample_period
FIELDS = {"q_desired": "q", "qdot_desired": "qdot", "gait_likelihoods": "likelihoods", "footfall_offsets": "offsets",
          "leg_phases": "phases", "stance": "stance"}


def _check_against_core(context, logs, params, jmap):
    """A log at t_k holds the state before that instant's update: column k + 1 is sample k."""
    speeds = logs["speed"].FindLog(context).data()[0][:-1]
    core = TrajectoryGenerator(params)
    samples = [core.step(u) for u in speeds]
    worst = 0.0
    for name, _ in OUTPUT_PORTS:
        got = logs[name].FindLog(context).data().T[1:]
        if name == "desired_state":
            want = np.array([jmap.desired_state(s.q, s.qdot) for s in samples])
        else:
            want = np.array([getattr(s, FIELDS[name]) for s in samples], dtype=float)
        if name == "stance":
            np.testing.assert_array_equal(got, want)
        else:
            worst = max(worst, float(np.max(np.abs(got - want))))
    assert worst <= fx.TOL
    return len(samples), worst


def test_ports_are_those_of_gait_generator(fmu2):
    gen, ref = FmuGaitGenerator(fmu_path=fmu2), GaitGenerator()
    assert [(gen.get_input_port(i).get_name(), gen.get_input_port(i).size()) for i in range(gen.num_input_ports())] \
        == [(ref.get_input_port(i).get_name(), ref.get_input_port(i).size()) for i in range(ref.num_input_ports())]
    assert [(gen.get_output_port(i).get_name(), gen.get_output_port(i).size())
            for i in range(gen.num_output_ports())] == list(OUTPUT_PORTS)
    assert gen.num_continuous_states() == 0


def test_outputs_equal_the_core_over_a_speed_ramp(fmu2):
    gen = FmuGaitGenerator(fmu_path=fmu2)
    src = TrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, 1.5], np.array([[0.0, 4.5]])))
    diagram, logs = logged_diagram(gen, src)
    sim = Simulator(diagram)
    sim.AdvanceTo(1.5)
    n, worst = _check_against_core(sim.get_context(), logs, gen.gait_params, gen.joint_map)
    assert n == 1500
    # the core's state inside the FMU state equals the core's own, bit for bit (phase included)
    core = TrajectoryGenerator()
    for u in logs["speed"].FindLog(sim.get_context()).data()[0][:-1]:
        core.step(u)
    got = gen.generator_state(gen.GetMyContextFromRoot(sim.get_context()))
    np.testing.assert_array_equal(got.as_array(), core.state.as_array())
    print(f"FmuGaitGenerator, {n} samples: max |FMU - core| = {worst:.3g}")


def test_outputs_with_smoother_variants_and_joint_map(fmu2):
    params = GaitParams(speed_filter_time_constant=0.15, circular_blend=True, smooth_kernel=True)
    jmap = JointMap(sign=np.where(np.arange(12) % 2 == 0, 1.0, -1.0), offset=np.linspace(-0.3, 0.3, 12))
    gen = FmuGaitGenerator(params, jmap, fmu2)
    src = TrajectorySource(PiecewisePolynomial.ZeroOrderHold([0.0, 0.3, 1.0], np.array([[0.8, 3.0, 3.0]])))
    diagram, logs = logged_diagram(gen, src)
    sim = Simulator(diagram)
    sim.AdvanceTo(0.8)
    _check_against_core(sim.get_context(), logs, params, jmap)


def test_same_outputs_as_the_python_generator_from_t0(fmu2):
    builder = DiagramBuilder()
    a, b = builder.AddSystem(FmuGaitGenerator(fmu_path=fmu2)), builder.AddSystem(GaitGenerator())
    src = builder.AddSystem(ConstantVectorSource([2.69]))
    for g in (a, b):
        builder.Connect(src.get_output_port(), g.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    for t in (0.0, 0.25, 0.4):
        sim.AdvanceTo(t) if t > 0 else sim.Initialize()  # t0: after the initialization event
        for name, _ in OUTPUT_PORTS:
            ya = a.GetOutputPort(name).Eval(a.GetMyContextFromRoot(ctx))
            yb = b.GetOutputPort(name).Eval(b.GetMyContextFromRoot(ctx))
            np.testing.assert_allclose(ya, yb, rtol=0, atol=fx.TOL, err_msg=f"{name} at t = {t}")


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_bad_speed_raises(fmu2, bad):
    gen = FmuGaitGenerator(fmu_path=fmu2)
    src = TrajectorySource(PiecewisePolynomial.ZeroOrderHold([0.0, 0.05, 1.0], np.array([[1.0, bad, bad]])))
    diagram, _ = logged_diagram(gen, src)
    sim = Simulator(diagram)
    with pytest.raises(GaitSpeedInputError, match=r"speed input = (nan|inf) m/s at t = 0\.05 s \(sample 50\)"):
        sim.AdvanceTo(0.1)


def test_context_save_and_restore_continue_identically(fmu2):
    gen = FmuGaitGenerator(fmu_path=fmu2)
    src = TrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.array([[0.5, 5.0]])))
    builder = DiagramBuilder()
    builder.AddSystem(gen)
    builder.AddSystem(src)
    builder.Connect(src.get_output_port(), gen.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    gctx = gen.GetMyContextFromRoot(ctx)
    sim.AdvanceTo(0.4)
    saved = ctx.Clone()
    sim.AdvanceTo(0.7)
    end = gen.GetOutputPort("desired_state").Eval(gctx).copy()
    end_fmu = gen.fmu_state(gctx)
    # a second context run elsewhere in between must not leak into this one through the shared FMU instance
    other = Simulator(diagram)
    other.AdvanceTo(0.55)
    ctx.SetTimeStateAndParametersFrom(saved)
    sim.Initialize()
    sim.AdvanceTo(0.7)
    np.testing.assert_array_equal(gen.GetOutputPort("desired_state").Eval(gctx), end)
    assert gen.fmu_state(gctx) == end_fmu
    assert gen.samples_taken(gctx) == 700


def test_clone_runs_the_same(fmu2):
    gen = FmuGaitGenerator(GaitParams(q_hind=0.2), fmu_path=fmu2)
    wrapped = gen.Clone()
    clone = wrapped.unwrap()
    assert isinstance(clone, FmuGaitGenerator) and clone is not gen and clone.gait_params == gen.gait_params
    results = []
    for system in (gen, wrapped):
        builder = DiagramBuilder()
        builder.AddSystem(system)
        src = builder.AddSystem(ConstantVectorSource([3.3]))
        builder.Connect(src.get_output_port(), system.get_input_port(0))
        log = builder.AddSystem(VectorLogSink(24, T))
        builder.Connect(system.get_output_port(0), log.get_input_port())
        sim = Simulator(builder.Build())
        sim.AdvanceTo(0.2)
        results.append(log.FindLog(sim.get_context()).data())
    np.testing.assert_array_equal(results[0], results[1])


def test_without_a_path_the_fmu_is_built_into_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    gen = FmuGaitGenerator()
    assert gen.fmu_path.is_file() and tmp_path in gen.fmu_path.parents
    again = FmuGaitGenerator()  # the second one reuses the cached build
    assert again.fmu_path == gen.fmu_path
