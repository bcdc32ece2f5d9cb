"""The output_delay parameter and the Delayed build: outputs at t_k are sample k-1, no direct feedthrough."""

from __future__ import annotations

import ctypes
import warnings
import zipfile
from xml.etree import ElementTree

import fmu_fixtures as fx
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

from drake_gait.core import GaitParams, TrajectoryGenerator, paper_ramp
from drake_gait.systems.fmu_generator import BOOL_OUTPUTS, REAL_OUTPUTS, FmuError

fmus, fmu2, unzipped2, delayed_fmus = fx.fmus, fx.fmu2, fx.unzipped2, fx.delayed_fmus  # session fixtures
T = GaitParams().sample_period


@pytest.fixture(autouse=True)
def _quiet_clamp_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.fixture(scope="module")
def delayed2(delayed_fmus, tmp_path_factory):
    return delayed_fmus[0], fx.unzip(delayed_fmus[0], tmp_path_factory.mktemp("unzip_delayed2"))


def _profile(n: int) -> np.ndarray:
    return np.concatenate([paper_ramp(3.0).sample(T)[1], fx.random_profile(np.random.default_rng(5), n)])


def _model_structure(fmu) -> ElementTree.Element:
    with zipfile.ZipFile(fmu) as zf:
        return ElementTree.fromstring(zf.read("modelDescription.xml"))


def test_model_structure_declares_feedthrough_only_in_the_default_build(fmus, delayed_fmus):
    for fmu, delayed in ((fmus[0], False), (delayed_fmus[0], True), (fmus[1], False), (delayed_fmus[1], True)):
        root = _model_structure(fmu)
        md = read_model_description(str(fmu))
        speed = next(v for v in md.modelVariables if v.name == "speed")
        if md.fmiVersion == "2.0":
            outputs = root.findall("ModelStructure/Outputs/Unknown")
            initial = root.findall("ModelStructure/InitialUnknowns/Unknown")
            speed_ref = str(md.modelVariables.index(speed) + 1)
        else:
            outputs = root.findall("ModelStructure/Output")
            initial = root.findall("ModelStructure/InitialUnknown")
            speed_ref = str(speed.valueReference)
        n_out = sum(v.causality == "output" for v in md.modelVariables)
        assert len(outputs) == len(initial) == n_out
        assert {o.get("dependencies") for o in outputs} == {"" if delayed else speed_ref}, fmu.name
        # in Initialization Mode the outputs depend on the input and on the exact-initial parameters: no list
        assert all("dependencies" not in u.attrib for u in initial)
        switch = next(v for v in md.modelVariables if v.name == "output_delay")
        assert (switch.causality, switch.variability, switch.type) == ("parameter", "fixed", "Boolean")
        assert str(switch.start).lower() == str(delayed).lower()
        assert md.coSimulation.modelIdentifier.endswith("Delayed") == delayed


def test_outputs_at_t_k_depend_only_on_inputs_up_to_t_k_minus_1(delayed2):
    """Whatever speed is set at t_k, the outputs read at t_k do not change; the value set last before the doStep
    from t_k is sample k's input, which shows at t_(k+1)."""
    fmu = fx.make_fmu(*delayed2)
    core = TrajectoryGenerator()
    prev = None
    for k, u in enumerate(_profile(400)):
        seen = []
        for probe in (0.0, 6.0, 2.7, float(u)):
            fmu.set_speed(probe)
            seen.append(fmu.outputs())
        for reals, stance in seen[1:]:
            assert np.array_equal(reals, seen[0][0]) and np.array_equal(stance, seen[0][1]), k
        if prev is not None:
            fx.assert_same(*seen[0], prev, f"sample {k - 1} at t_{k}")
        prev = core.step(float(u))
        fmu.do_step(k * T, T)


def test_host_reading_after_do_step_equals_the_core_delayed_by_one_sample(delayed2, fmu2, unzipped2):
    """set u_k, doStep(t_k, T), read: core sample k (to 1e-9), and bit for bit what the default FMU shows at t_k
    before its doStep. Before the first doStep the outputs are the standstill pose (the core's sample 0 at
    speed 0), whatever the input."""
    delayed = fx.make_fmu(*delayed2)
    plain = fx.make_fmu(fmu2, unzipped2, instance_name="plain")
    core = TrajectoryGenerator()
    delayed.set_speed(3.3)
    fx.assert_same(*delayed.outputs(), TrajectoryGenerator().step(0.0), "t_0")
    for k, u in enumerate(_profile(800)):
        delayed.set_speed(float(u))
        delayed.do_step(k * T, T)
        got = delayed.outputs()
        ref = plain.sample(k, float(u))
        assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1]), k
        fx.assert_same(*got, core.step(float(u)), f"sample {k}")


def _raw_outputs(raw: fx.RawFmu2) -> tuple[np.ndarray, np.ndarray]:
    vrs = [raw.vr[n] for n in REAL_OUTPUTS]
    bvrs = [raw.vr[n] for n in BOOL_OUTPUTS]
    reals = (ctypes.c_double * len(vrs))()
    flags = (ctypes.c_int * len(bvrs))()
    assert raw.fmi2GetReal((ctypes.c_uint * len(vrs))(*vrs), ctypes.c_size_t(len(vrs)), reals) == 0
    assert raw.fmi2GetBoolean((ctypes.c_uint * len(bvrs))(*bvrs), ctypes.c_size_t(len(bvrs)), flags) == 0
    return np.array(reals[:]), np.array(flags[:], dtype=bool)


def test_the_parameter_in_the_default_build_equals_the_delayed_build(fmu2, unzipped2, delayed2):
    raw = fx.RawFmu2(fmu2, unzipped2, "switched")
    assert raw.fmi2SetupExperiment(0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0, ctypes.c_double(0.0)) == 0
    assert raw.fmi2EnterInitializationMode() == 0
    assert raw.set_bool("output_delay", True) == 0
    assert raw.fmi2ExitInitializationMode() == 0
    delayed = fx.make_fmu(*delayed2)
    for k, u in enumerate(_profile(300)):
        a, b = _raw_outputs(raw), delayed.outputs()
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]), k
        assert raw.set_real("speed", float(u)) in (0, 1)
        delayed.set_speed(float(u))
        assert raw.do_step(k * T, T) == 0
        delayed.do_step(k * T, T)
    raw.free()


def test_output_delay_is_fixed_and_locked_in_the_delayed_build(fmu2, unzipped2, delayed2):
    raw = fx.RawFmu2(fmu2, unzipped2, "fixed")
    raw.init()
    assert raw.set_bool("output_delay", True) == 3
    assert "parameter 'output_delay' is fixed and cannot be set in state step mode" in raw.last_error()
    raw.free()
    locked = fx.RawFmu2(*delayed2, "locked")
    assert locked.set_bool("output_delay", False) == 3
    assert "parameter 'output_delay' = false is invalid" in locked.last_error()
    assert "declares no direct feedthrough" in locked.last_error()
    locked.fmi2Reset()
    flag = (ctypes.c_int * 1)()
    locked.init()
    st = locked.fmi2GetBoolean((ctypes.c_uint * 1)(locked.vr["output_delay"]), ctypes.c_size_t(1), flag)
    assert st == 0 and flag[0] == 1
    locked.free()


def test_fmu_state_of_the_delayed_build_round_trips_and_a_feedthrough_state_is_refused(delayed2, fmu2, unzipped2):
    a, b = fx.make_fmu(*delayed2, instance_name="a"), fx.make_fmu(*delayed2, instance_name="b")
    u = _profile(200)
    for k in range(150):
        a.set_speed(float(u[k]))
        a.do_step(k * T, T)
    b.set_state_bytes(a.get_state_bytes())
    for k in range(150, 300):
        for f in (a, b):
            f.set_speed(float(u[k]))
            f.do_step(k * T, T)
        ra, rb = a.outputs(), b.outputs()
        assert np.array_equal(ra[0], rb[0]) and np.array_equal(ra[1], rb[1])
    plain = fx.make_fmu(fmu2, unzipped2, instance_name="plain")
    with pytest.raises(FmuError, match="output_delay out of range"):
        b.set_state_bytes(plain.get_state_bytes())


def test_fmi3_delayed_build_equals_the_core_delayed_by_one_sample(delayed_fmus, tmp_path):
    fmu = delayed_fmus[1]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(tmp_path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="d3")
    s.instantiate()
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    core = TrajectoryGenerator()
    real_vrs = [vr[n] for n in REAL_OUTPUTS]
    for k, v in enumerate(_profile(300)):
        s.setFloat64([vr["speed"]], [float(v)])
        s.doStep(k * T, T)
        reals = np.array(s.getFloat64(real_vrs))
        stance = np.array(s.getBoolean([vr[n] for n in BOOL_OUTPUTS]), dtype=bool)
        fx.assert_same(reals, stance, core.step(float(v)), f"sample {k}")
    s.terminate()
    s.freeInstance()


def test_speed_smoother_removes_the_feedthrough_after_sample_0(fmu2, unzipped2):
    """With speed_filter_time_constant > 0 the outputs at t_k (k >= 1) are the smoother's state, which holds
    inputs up to t_(k-1) only; sample 0 starts the smoother at u_0. (The model description still declares the
    dependency, the time constant being a parameter: loops that need a declared break use output_delay.)"""
    fmu = fx.make_fmu(fmu2, unzipped2, GaitParams().replace(speed_filter_time_constant=0.1))
    for k, u in enumerate(_profile(200)):
        seen = []
        for probe in (0.3, 6.0, float(u)):
            fmu.set_speed(probe)
            seen.append(fmu.outputs()[0])
        changed = any(not np.array_equal(s, seen[0]) for s in seen[1:])
        assert changed == (k == 0), k
        fmu.do_step(k * T, T)
