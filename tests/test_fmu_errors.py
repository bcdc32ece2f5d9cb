"""Every refused call returns fmi2Error (or NULL) with a logger message; clamping warns like the core."""

from __future__ import annotations

import ctypes
import math

import fmu_fixtures as fx
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmu_fixtures import RawFmu2

from drake_gait.core import ParameterError, from_flat

fmus, fmu2, fmu3, unzipped2 = fx.fmus, fx.fmu2, fx.fmu3, fx.unzipped2  # session fixtures
ERROR, WARNING, OK = 3, 1, 0


@pytest.fixture()
def raw(fmu2, unzipped2):
    r = RawFmu2(fmu2, unzipped2)
    yield r
    r.free()


def _expect_error(raw, status, *fragments):
    assert status == ERROR
    msg = raw.last_error()
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"
    return msg


def test_illegal_call_order(raw):
    _expect_error(raw, raw.do_step(0.0, 0.001), "fmi2DoStep", "illegal call sequence", "instantiated")
    raw.fmi2Reset()
    _expect_error(raw, raw.get_real("q_lf_shoulder")[0], "fmi2GetReal", "illegal call sequence")
    raw.fmi2Reset()
    _expect_error(raw, raw.fmi2ExitInitializationMode(), "fmi2ExitInitializationMode", "illegal call sequence")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.fmi2SetupExperiment(0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", "step mode")
    raw.fmi2Reset()
    raw.init()
    assert raw.fmi2Terminate() == OK
    _expect_error(raw, raw.do_step(0.0, 0.001), "illegal call sequence", "terminated")
    _expect_error(raw, raw.fmi2CancelStep(), "fmi2CancelStep")


def test_an_error_leaves_the_instance_failed_until_reset(raw):
    raw.init()
    assert raw.set_real("speed", math.nan) == ERROR
    _expect_error(raw, raw.do_step(0.0, 0.001), "illegal call sequence", "error")
    assert raw.fmi2Reset() == OK
    raw.init()
    assert raw.set_real("speed", 1.0) == OK and raw.do_step(0.0, 0.001) == OK


def test_wrong_value_references(raw):
    raw.init()
    _expect_error(raw, raw.get_real(9999)[0], "fmi2GetReal", "value reference 9999 is not a Real variable")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.get_real(raw.vr["stance_lf"])[0], "is not a Real variable")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.set_real("q_lf_shoulder", 0.1), "is an output and cannot be set")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.set_bool("stance_rh", True), "is an output and cannot be set")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.set_bool("swing_time", True), "is not a settable Boolean variable")
    raw.fmi2Reset()
    raw.init()
    out = (ctypes.c_int * 1)()
    _expect_error(raw, raw.fmi2GetInteger((ctypes.c_uint * 1)(0), ctypes.c_size_t(1), out),
                  "value reference 0 is not an Integer variable")


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_speed_input(raw, value):
    raw.init()
    r = repr(value)
    _expect_error(raw, raw.set_real("speed", value), f"speed command at sample 0 = {r} m/s is invalid",
                  "must be a finite number")


def test_fmi3_refuses_nan_input_and_illegal_calls(fmu3, tmp_path, capsys):
    md = read_model_description(str(fmu3))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu3), unzipdir=str(tmp_path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="g3")
    s.instantiate()
    dll = s.dll
    assert dll.fmi3EnterStepMode(s.component) == ERROR  # no event mode: step mode is entered by exiting init
    assert "fmi3EnterStepMode: illegal call sequence" in capsys.readouterr().out
    dll.fmi3Reset(s.component)
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    vrs = (ctypes.c_uint * 1)(vr["speed"])
    assert dll.fmi3SetFloat64(s.component, vrs, 1, (ctypes.c_double * 1)(math.nan), 1) == ERROR
    assert "fmi3SetFloat64: speed command at sample 0 = nan m/s is invalid" in capsys.readouterr().out
    dll.fmi3Reset(s.component)
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    arr = (ctypes.c_double * 5)()
    assert dll.fmi3GetFloat64(s.component, (ctypes.c_uint * 1)(vr["q"]), 1, arr, 5) == ERROR
    assert "nValues = 5, but the value references stand for 12 values" in capsys.readouterr().out
    s.freeInstance()


def test_clamped_speeds_warn_once_like_the_core(raw):
    raw.init()
    assert raw.set_real("speed", -0.3) == WARNING
    assert any(s == WARNING and "negative speed command -0.3 m/s clamped to 0" in m for s, m in raw.log)
    assert raw.set_real("speed", -0.4) == OK  # once per kind, as TrajectoryGenerator warns
    assert raw.set_real("speed", 9.0) == WARNING
    assert any("speed command 9.0 m/s above max_speed = 6.0 m/s clamped to it" in m for _, m in raw.log)
    assert raw.get_real("duty") == (OK, 0.66 / (0.66 + 0.34 * 6.0))  # the clamped speed was used


def test_fixed_parameter_after_initialisation(raw):
    raw.init()
    _expect_error(raw, raw.set_real("swing_time", 0.3), "parameter 'swing_time' is fixed", "step mode")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.set_bool("circular_blend", True), "parameter 'circular_blend' is fixed")


def test_tunable_parameter_in_step_mode(raw):
    raw.init()
    assert raw.set_real("speed", 2.0) == OK
    before = raw.get_real("q_lh_hip")[1]
    assert raw.set_real("q_hind", 0.0) == OK  # tunable: takes effect at once
    assert raw.get_real("q_hind") == (OK, 0.0)
    assert raw.get_real("q_lh_hip")[1] != before
    msg = _expect_error(raw, raw.set_real("q_front", -0.5), "fmi2SetReal")
    with pytest.raises(ParameterError) as exc:
        from_flat({"q_front": -0.5})
    assert msg == f"fmi2SetReal: {exc.value}"


INVALID_SETS = [
    {"characteristic_speed_trot": 1.0},
    {"characteristic_speed_walk": -1.0},
    {"transition_ratio": 0.5},
    {"sensitivity": 0.0},
    {"footfall_offset_trot_rh": 1.0},
    {"footfall_offset_canter_lh": -0.25},
    {"swing_time": -0.1},
    {"stance_stride": 0.0},
    {"body_length": 0.0},
    {"sample_period": 0.2},
    {"max_speed": 0.0},
    {"speed_filter_time_constant": -1.0},
    {"q_hind": -0.2, "max_speed": 7.0},
    {"characteristic_speed_canter": 4.48, "transition_ratio": 0.6},
    {"circular_blend": True, "footfall_offset_trot_rh": 0.52},
]


@pytest.mark.parametrize("changes", INVALID_SETS)
def test_invalid_parameter_sets_fail_with_the_cores_message(raw, changes):
    with pytest.raises(ParameterError) as exc:
        from_flat(changes)
    assert raw.fmi2SetupExperiment(0, 0.0, 0.0, 0, 0.0) == OK
    assert raw.fmi2EnterInitializationMode() == OK
    for name, value in changes.items():  # single values are accepted; the set is checked as a whole
        assert (raw.set_bool(name, value) if isinstance(value, bool) else raw.set_real(name, value)) == OK
    msg = _expect_error(raw, raw.fmi2ExitInitializationMode())
    assert msg == f"fmi2ExitInitializationMode: {exc.value}"


def test_non_finite_parameter_is_refused_when_set(raw):
    assert raw.fmi2EnterInitializationMode() == OK
    _expect_error(raw, raw.set_real("sensitivity", math.nan),
                  "parameter 'sensitivity' = nan is invalid: must be finite (not NaN or infinite)")


def test_do_step_arguments(raw):
    raw.init()
    _expect_error(raw, raw.do_step(0.5, 0.001), "currentCommunicationPoint = 0.5 s does not match the FMU's time 0.0 s")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.do_step(0.0, -0.001), "communicationStepSize = -0.001 s is invalid")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.do_step(math.nan, 0.001), "currentCommunicationPoint = nan s is invalid")
    raw.fmi2Reset()
    assert raw.fmi2SetupExperiment(0, 0.0, 0.0, 1, 0.01) == OK
    assert raw.fmi2EnterInitializationMode() == OK and raw.fmi2ExitInitializationMode() == OK
    _expect_error(raw, raw.do_step(0.0, 0.02), "beyond stopTime = 0.01 s")


def test_instantiate_refuses_a_wrong_guid_or_type(fmu2, unzipped2):
    raw = RawFmu2(fmu2, unzipped2)
    dll = raw.dll
    assert not dll.fmi2Instantiate(b"x", 1, b"{not-the-guid}", b"", ctypes.byref(raw.cb), 0, 0)
    assert any("wrong GUID" in m for _, m in raw.log)
    assert not dll.fmi2Instantiate(b"x", 0, raw.md.guid.encode(), b"", ctypes.byref(raw.cb), 0, 0)
    assert any("Co-Simulation only" in m for _, m in raw.log)
    raw.free()


def test_null_arguments_are_errors_not_crashes(raw):
    raw.init()
    _expect_error(raw, raw.fmi2GetReal(None, ctypes.c_size_t(1), None), "argument vr is NULL")
    raw.fmi2Reset()
    raw.init()
    _expect_error(raw, raw.fmi2GetFMUstate(None), "argument FMUstate is NULL")
    assert raw.dll.fmi2DoStep(None, 0.0, 0.001, 1) == ERROR


def test_percent_signs_in_messages_are_escaped_for_the_hosts_printf(raw):
    cats = (ctypes.c_char_p * 1)(b"%s%n%s")
    assert raw.fmi2SetDebugLogging(1, ctypes.c_size_t(1), cats) == 1  # fmi2Warning: the category is ignored
    assert any("unknown log category '%%s%%n%%s'" in m for s, m in raw.log if s == 1)


# ---- fmi2SetDebugLogging misuse (issue 14) ----


def _cats(*names: bytes):
    return ctypes.c_size_t(len(names)), (ctypes.c_char_p * len(names))(*names)


def test_unknown_log_category_is_a_warning_and_the_instance_stays_usable(raw):
    """A misspelt category is ignored with fmi2Warning naming it and the known ones; the simulation then runs as
    a fresh instance's (the old FMU returned fmi2Error and stayed in the error state for good)."""
    assert raw.fmi2SetDebugLogging(1, *_cats(b"logEvents", b"logStatusWarnings")) == WARNING
    warn = [m for s, m in raw.log if s == WARNING]
    assert warn and "unknown log category 'logStatusWarnings' ignored" in warn[-1]
    assert "logEvents, logStatusWarning, logStatusError" in warn[-1]
    assert raw.fmi2SetDebugLogging(1, *_cats(b"logEvents", b"logStatusError")) == OK
    raw.init()
    core = fx.TrajectoryGenerator()
    for k, u in enumerate((0.0, 0.5, 1.0, 2.0, 3.5)):
        assert raw.set_real("speed", u) == OK
        st, q = raw.get_real("q_lh_knee")
        assert st == OK and abs(q - core.step(u).q[4]) <= fx.TOL
        assert raw.do_step(k * 1e-3, 1e-3) == OK
    assert not [m for s, m in raw.log if s >= ERROR]


def test_errors_after_an_unknown_category_still_enter_the_error_state(raw):
    assert raw.fmi2SetDebugLogging(0, *_cats(b"nonsense")) == WARNING
    raw.init()
    _expect_error(raw, raw.do_step(0.5, 1e-3), "fmi2DoStep", "does not match the FMU's time")
    # in the error state a fixed parameter is refused for the state, not for being fixed
    msg = _expect_error(raw, raw.set_real("swing_time", 0.3), "fmi2SetReal", "illegal call sequence",
                        "not allowed in state error")
    assert "is fixed" not in msg
    _expect_error(raw, raw.set_bool("smooth_kernel", True), "illegal call sequence", "state error")
    assert raw.fmi2SetDebugLogging(1, *_cats(b"logEvents")) == OK  # allowed in every state, leaves it as it is
    _expect_error(raw, raw.do_step(0.0, 1e-3), "illegal call sequence", "state error")
    assert raw.fmi2Reset() == OK
    raw.init()
    assert raw.do_step(0.0, 1e-3) == OK


def test_fixed_parameter_after_terminate_names_the_state(raw):
    raw.init()
    assert raw.fmi2Terminate() == OK
    _expect_error(raw, raw.set_real("swing_time", 0.3), "illegal call sequence", "not allowed in state terminated")


def test_null_category_array_is_an_error(raw):
    _expect_error(raw, raw.fmi2SetDebugLogging(1, ctypes.c_size_t(2), None), "argument categories is NULL")


def test_fmi3_unknown_log_category_is_a_warning(fmu3, tmp_path):
    md = read_model_description(str(fmu3))
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu3), unzipdir=str(tmp_path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="log3")
    s.instantiate()
    cats = (ctypes.c_char_p * 1)(b"logEverything")
    assert s.fmi3SetDebugLogging(s.component, 1, ctypes.c_size_t(1), cats) == WARNING
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    s.doStep(0.0, 1e-3)
    s.terminate()
    s.freeInstance()
