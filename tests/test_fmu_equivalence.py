"""The FMU computes what the Python core computes: sample for sample, for any step sizes, in any host."""

from __future__ import annotations

import math
import warnings

import fmu_fixtures as fx
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmu_fixtures import TOL, assert_same, make_fmu, random_profile, run_against_core

from drake_gait.core import GaitParams, TrajectoryGenerator, paper_ramp
from drake_gait.systems.fmu_generator import BOOL_OUTPUTS, REAL_OUTPUTS

T = GaitParams().sample_period
fmus, fmu2, fmu3, unzipped2 = fx.fmus, fx.fmu2, fx.fmu3, fx.unzipped2  # session fixtures


@pytest.fixture(autouse=True)
def _quiet_clamp_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_paper_ramp_sample_for_sample(fmu2, unzipped2):
    _, u = paper_ramp().sample(T)
    fmu = make_fmu(fmu2, unzipped2)
    err = run_against_core(fmu, u)
    assert err <= TOL
    print(f"paper ramp, {len(u)} samples: max |FMU - core| = {err:.3g}")


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_profiles_with_steps_and_zero_holds(fmu2, unzipped2, seed):
    rng = np.random.default_rng(seed)
    u = random_profile(rng, 3000)
    assert (u == 0).sum() > 50 and np.any(np.diff(u) > 1.0)  # holds at zero and steps are really there
    run_against_core(make_fmu(fmu2, unzipped2), u)


@pytest.mark.parametrize("changes", [
    {"circular_blend": True},
    {"smooth_kernel": True},
    {"speed_filter_time_constant": 0.25},
    {"circular_blend": True, "smooth_kernel": True, "speed_filter_time_constant": 0.05, "q_front": 0.1,
     "sample_period": 0.002, "transition_ratio": 0.1, "swing_time": 0.3},
])
def test_variants_set_through_fmu_parameters(fmu2, unzipped2, changes):
    params = GaitParams().replace(**changes)
    rng = np.random.default_rng(7)
    u = np.concatenate([paper_ramp(3.0).sample(params.sample_period)[1], random_profile(rng, 1500)])
    fmu = make_fmu(fmu2, unzipped2, params)
    for name, value in changes.items():  # the values really went in through the FMU's parameters
        vr = fmu.vr[name]
        got = fmu.slave.getBoolean([vr])[0] if isinstance(value, bool) else fmu.slave.getReal([vr])[0]
        assert got == value
    run_against_core(fmu, u, params)


def test_phase_state_is_bit_exact(fmu2, unzipped2):
    """The master phase after every sample equals the core's bit for bit (read from the serialized state)."""
    _, u = paper_ramp(4.0).sample(T)
    fmu = make_fmu(fmu2, unzipped2)
    core = TrajectoryGenerator()
    offset = _phase_offset()
    for k, v in enumerate(u):
        fmu.sample(k, float(v))
        core.step(float(v))
        if k % 97 == 0 or k == len(u) - 1:
            phase = np.frombuffer(fmu.get_state_bytes()[offset:offset + 8], dtype="<f8")[0]
            assert phase == core.state.phase, k


def _phase_offset() -> int:
    # layout of gait_model.c: 24 header bytes, 5 u32, 1 i64, then params, speed, t_start, t_stop, time, phase
    from drake_gait.core import parameter_specs

    return 24 + 20 + 8 + 8 * (len(parameter_specs()) + 4)


def _expected_at(times, inputs, params, n):
    """Core stepped at T with u_k = the input at the last communication point <= t_k."""
    core = TrajectoryGenerator(params)
    out, j = [], 0
    Tp = params.sample_period
    for k in range(n):
        tk = k * Tp
        while j + 1 < len(times) and times[j + 1] <= tk + 1e-9 * Tp:
            j += 1
        out.append(core.step(inputs[j]))
    return out


def _drive(fmu, times, inputs):
    """Host loop: at each communication point set the input, read the outputs, step to the next point."""
    rows = []
    for j, t in enumerate(times):
        fmu.set_speed(inputs[j])
        rows.append(fmu.outputs())
        if j + 1 < len(times):
            fmu.do_step(t, times[j + 1] - t)
    return rows


@pytest.mark.parametrize("kind", ["0.7ms", "irregular", "coarse"])
def test_communication_steps_other_than_T(fmu2, unzipped2, kind):
    rng = np.random.default_rng(11)
    params = GaitParams()
    if kind == "0.7ms":
        times = [0.0]
        while times[-1] < 3.0:
            times.append(times[-1] + 0.0007)  # accumulated as a host does it
    elif kind == "irregular":
        h = rng.choice([0.0001, 0.0003, 0.001, 0.0017, 0.004, 0.0005], size=1500)
        times = list(np.concatenate([[0.0], np.cumsum(h)]))
    else:
        times = list(np.arange(0, 400) * 0.0105)
    times = np.array(times)
    inputs = np.clip(1.5 + 1.5 * np.sin(times * 2.0) + rng.normal(0, 0.3, len(times)), -0.2, 6.5)
    fmu = make_fmu(fmu2, unzipped2, params)
    rows = _drive(fmu, times, inputs)
    n = int(math.floor(times[-1] / T + 1e-9)) + 1
    expected = _expected_at(times, inputs, params, n)
    for j, t in enumerate(times):
        k = int(math.floor(t / T + 1e-9))
        assert_same(*rows[j], expected[k], f"t = {t}")


def test_nonzero_start_time_shifts_the_sample_instants(fmu2, unzipped2):
    """Sample k sits at t_start + k T: with t_start = 3.7 s and h = 0.7 ms the rule holds relative to t_start."""
    t_start = 3.7
    times = [t_start]
    while times[-1] < t_start + 1.5:
        times.append(times[-1] + 0.0007)
    times = np.array(times)
    inputs = 2.0 + np.sin(3.0 * (times - t_start))
    fmu = make_fmu(fmu2, unzipped2, start_time=t_start)
    rows = _drive(fmu, times, inputs)
    rel = times - t_start
    expected = _expected_at(rel, inputs, GaitParams(), int(math.floor(rel[-1] / T + 1e-9)) + 1)
    for j, t in enumerate(rel):
        assert_same(*rows[j], expected[int(math.floor(t / T + 1e-9))], f"t = {times[j]}")


def test_two_instances_interleaved_stay_independent(fmu2, unzipped2):
    rng = np.random.default_rng(5)
    ua, ub = random_profile(rng, 800), random_profile(rng, 800)
    a = make_fmu(fmu2, unzipped2, instance_name="a")
    b = make_fmu(fmu2, unzipped2, GaitParams().replace(circular_blend=True), instance_name="b")
    ca, cb = TrajectoryGenerator(), TrajectoryGenerator(GaitParams().replace(circular_blend=True))
    for k in range(800):
        ra = a.sample(k, ua[k])
        rb = b.sample(k, ub[k])
        assert_same(*ra, ca.step(ua[k]), f"a, sample {k}")
        assert_same(*rb, cb.step(ub[k]), f"b, sample {k}")


def test_reset_equals_a_fresh_instance(fmu2, unzipped2):
    rng = np.random.default_rng(9)
    u = random_profile(rng, 600)
    fmu = make_fmu(fmu2, unzipped2)
    for k in range(300):
        fmu.sample(k, u[k])
    fmu.reset()
    fresh = make_fmu(fmu2, unzipped2, instance_name="fresh")
    assert fmu.get_state_bytes() == fresh.get_state_bytes()
    for k in range(600):
        ra, rb = fmu.sample(k, u[k]), fresh.sample(k, u[k])
        assert np.array_equal(ra[0], rb[0]) and np.array_equal(ra[1], rb[1])


def test_fmi3_scalars_and_arrays_equal_the_core(fmu3, tmp_path):
    md = read_model_description(str(fmu3))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu3), unzipdir=str(tmp_path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="g3")
    s.instantiate()
    s.enterInitializationMode(startTime=0.0)
    s.setBoolean([vr["smooth_kernel"]], [True])
    s.exitInitializationMode()
    params = GaitParams().replace(smooth_kernel=True)
    core = TrajectoryGenerator(params)
    u = np.concatenate([paper_ramp(2.0).sample(T)[1], random_profile(np.random.default_rng(3), 800)])
    real_vrs = [vr[n] for n in REAL_OUTPUTS]
    for k, v in enumerate(u):
        s.setFloat64([vr["speed"]], [float(v)])
        reals = np.array(s.getFloat64(real_vrs))
        stance = np.array(s.getBoolean([vr[n] for n in BOOL_OUTPUTS]), dtype=bool)
        q_arr = np.array(s.getFloat64([vr["q"], vr["qdot"]], nValues=24))
        sample = core.step(float(v))
        assert_same(reals, stance, sample, f"sample {k}")
        assert np.array_equal(q_arr, reals[:24])
        assert s.getFloat64([vr["time"]])[0] == pytest.approx(k * T, abs=1e-12)
        s.doStep(k * T, T)
    s.terminate()
    s.freeInstance()


def test_libcosim_host_equals_fmpy(fmu2, unzipped2):
    """libcosim (C++ co-simulation library, via libcosimpy from PyPI) loads and steps the FMU like fmpy."""
    pytest.importorskip("libcosimpy", reason="libcosimpy (PyPI) is the C++ host of this test")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=int(round(T * 1e9)))
    idx = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu2), instance_name="gait"))
    variables = {v.name.decode(): v for v in ex.slave_variables(idx)}
    man = CosimManipulator.create_override()
    obs = CosimObserver.create_last_value()
    assert ex.add_manipulator(manipulator=man) and ex.add_observer(observer=obs)
    real_refs = [variables[n].reference for n in REAL_OUTPUTS]
    bool_refs = [variables[n].reference for n in BOOL_OUTPUTS]
    assert variables["stance_lf"].type == CosimVariableType.BOOLEAN.value
    u = np.concatenate([paper_ramp(2.0).sample(T)[1], random_profile(np.random.default_rng(4), 1000)])
    ref = make_fmu(fmu2, unzipped2)
    for k, v in enumerate(u):  # both hosts: set the input at t_k, step to t_{k+1}, read there
        assert man.slave_real_values(idx, [variables["speed"].reference], [float(v)])
        assert ex.step()
        reals = np.array(obs.last_real_values(idx, real_refs))
        stance = np.array(obs.last_boolean_values(idx, bool_refs), dtype=bool)
        ref.set_speed(float(v))
        ref.do_step(k * T, T)
        r_reals, r_stance = ref.outputs()
        assert np.array_equal(reals, r_reals, equal_nan=False) and np.array_equal(stance, r_stance), k


def _import_ecospy():
    try:
        import ecospy
    except OSError as exc:  # the wheel's libecosc.so needs the system's libtbb.so.12 (Debian: apt install libtbb12)
        pytest.skip(f"ecospy cannot load its library: {exc}")
    except ImportError:
        pytest.skip("ecospy is not installed")
    return ecospy


def test_ecos_host_equals_fmpy(fmu2, unzipped2):
    """ECOS (C++ co-simulation engine, via ecospy from PyPI) loads and steps the FMU like fmpy."""
    ecospy = _import_ecospy()
    structure = ecospy.EcosSimulationStructure()
    structure.add_model("gait", str(fmu2))
    sim = ecospy.EcosSimulation(structure=structure, step_size=T)
    sim.init()
    u = np.concatenate([paper_ramp(1.0).sample(T)[1], random_profile(np.random.default_rng(6), 600)])
    ref = make_fmu(fmu2, unzipped2)
    for k, v in enumerate(u):  # set the input at t_k, step to t_{k+1}, read there
        sim.set_real("gait::speed", float(v))
        sim.step()
        reals = np.array([sim.get_real(f"gait::{n}") for n in REAL_OUTPUTS])
        stance = np.array([sim.get_bool(f"gait::{n}") for n in BOOL_OUTPUTS], dtype=bool)
        ref.set_speed(float(v))
        ref.do_step(k * T, T)
        r_reals, r_stance = ref.outputs()
        assert np.array_equal(reals, r_reals) and np.array_equal(stance, r_stance), k
    sim.terminate()
    sim.free()
