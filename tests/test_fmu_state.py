"""FMU states: get/set, serialize/deserialize into a new instance, and refusal of corrupt bytes."""

from __future__ import annotations

import ctypes
import struct
import warnings

import fmu_fixtures as fx
import numpy as np
import pytest
from fmpy.fmi2 import fmi2FMUstate
from fmu_fixtures import RawFmu2, make_fmu, random_profile

from drake_gait.core import GaitParams, parameter_specs
from drake_gait.systems.fmu_generator import FmuError

fmus, fmu2, fmu3, unzipped2 = fx.fmus, fx.fmu2, fx.fmu3, fx.unzipped2  # session fixtures
N_PARAMS = len(parameter_specs())
PHASE_OFFSET = 24 + 20 + 8 + 8 * (N_PARAMS + 4)


@pytest.fixture(autouse=True)
def _quiet_clamp_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def _run(fmu, k0, u):
    return [fmu.sample(k0 + i, v) for i, v in enumerate(u)]


def _same_runs(a, b):
    assert len(a) == len(b)
    for (ra, sa), (rb, sb) in zip(a, b, strict=True):
        assert np.array_equal(ra, rb) and np.array_equal(sa, sb)


def test_get_step_set_step_repeats_exactly(fmu2, unzipped2):
    u = random_profile(np.random.default_rng(21), 900)
    fmu = make_fmu(fmu2, unzipped2, GaitParams().replace(speed_filter_time_constant=0.1))
    _run(fmu, 0, u[:300])
    state = fmi2FMUstate()
    fmu.slave.fmi2GetFMUstate(fmu.slave.component, ctypes.byref(state))
    first = _run(fmu, 300, u[300:])
    fmu.slave.setFMUstate(state)
    again = _run(fmu, 300, u[300:])
    _same_runs(first, again)
    fmu.slave.freeFMUstate(state)


def test_serialize_into_a_new_instance_continues_identically(fmu2, unzipped2):
    u = random_profile(np.random.default_rng(22), 1000)
    params = GaitParams().replace(circular_blend=True, smooth_kernel=True)
    a = make_fmu(fmu2, unzipped2, params, instance_name="a")
    _run(a, 0, u[:400])
    data = a.get_state_bytes()
    b = make_fmu(fmu2, unzipped2, instance_name="b")  # default parameters: the state brings a's
    b.set_state_bytes(data)
    assert b.get_state_bytes() == data
    _same_runs(_run(a, 400, u[400:]), _run(b, 400, u[400:]))


def _fnv1a(data: bytes) -> int:
    h = 14695981039346656037
    for byte in data:
        h = ((h ^ byte) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def _with_checksum(body: bytes) -> bytes:
    return body + struct.pack("<Q", _fnv1a(body))


@pytest.fixture()
def good_state(fmu2, unzipped2) -> bytes:
    fmu = make_fmu(fmu2, unzipped2, instance_name="src")
    _run(fmu, 0, np.full(50, 1.2))
    return fmu.get_state_bytes()


def test_checksum_layout_is_what_the_tests_assume(good_state):
    assert good_state[:8] == b"QGaitFMU"
    # version 2: output_delay and the sample clock appended after the stance flags
    assert struct.unpack("<I", good_state[8:12])[0] == 2 and struct.unpack("<I", good_state[12:16])[0] == len(good_state)
    assert _with_checksum(good_state[:-8]) == good_state


def _refused(fmu2, unzipped2, data: bytes) -> str:
    raw = RawFmu2(fmu2, unzipped2, "victim")
    raw.init()
    state = fmi2FMUstate()
    buf = ctypes.create_string_buffer(data, len(data))
    st = raw.fmi2DeSerializeFMUstate(buf, ctypes.c_size_t(len(data)), ctypes.byref(state))
    assert st == 3, "a corrupt state was accepted"
    assert not state, "no FMU state may be returned for a corrupt buffer"
    msg = raw.last_error()
    raw.free()
    return msg


def test_truncated_buffers_are_refused(fmu2, unzipped2, good_state):
    for n in (0, 7, 24, len(good_state) // 2, len(good_state) - 1):
        msg = _refused(fmu2, unzipped2, good_state[:n])
        assert "serialized state rejected" in msg
    assert "size" in _refused(fmu2, unzipped2, good_state + b"\0")


def test_altered_bytes_are_refused(fmu2, unzipped2, good_state):
    rng = np.random.default_rng(0)
    for pos in [0, 9, 30, PHASE_OFFSET + 3, *rng.integers(24, len(good_state), 12)]:
        bad = bytearray(good_state)
        bad[pos] ^= 0x5A
        msg = _refused(fmu2, unzipped2, bytes(bad))
        assert "serialized state rejected" in msg, msg


@pytest.mark.parametrize("field,value,why", [
    ("phase", 1.5, "phase"),
    ("phase", float("nan"), "phase"),
    ("mode", 99, "mode"),
    ("param", float("inf"), "non-finite"),
    ("swing", -1.0, "swing_time"),
])
def test_well_checksummed_values_out_of_range_are_refused(fmu2, unzipped2, good_state, field, value, why):
    body = bytearray(good_state[:-8])
    if field == "phase":
        body[PHASE_OFFSET:PHASE_OFFSET + 8] = struct.pack("<d", value)
    elif field == "mode":
        body[24:28] = struct.pack("<I", value)
    elif field == "param":
        body[52:60] = struct.pack("<d", value)
    else:
        i = [s.name for s in parameter_specs()].index("swing_time")
        body[52 + 8 * i:60 + 8 * i] = struct.pack("<d", value)
    msg = _refused(fmu2, unzipped2, _with_checksum(bytes(body)))
    assert why in msg, msg


def test_foreign_state_pointer_is_refused(fmu2, unzipped2):
    raw = RawFmu2(fmu2, unzipped2, "p")
    raw.init()
    junk = ctypes.create_string_buffer(b"\x01" * 2048)
    assert raw.fmi2SetFMUstate(ctypes.cast(junk, ctypes.c_void_p)) == 3
    assert "not one of this FMU's" in raw.last_error()
    raw.free()


def test_state_api_errors_raise_through_the_driver(fmu2, unzipped2, good_state):
    fmu = make_fmu(fmu2, unzipped2, instance_name="d")
    with pytest.raises(FmuError, match="checksum mismatch"):
        fmu.set_state_bytes(good_state[:-1] + bytes([good_state[-1] ^ 1]))
    # the error state is left by restoring a good state (FMI 2.0 section 2.1.3)
    fmu.set_state_bytes(good_state)
    assert fmu.get_state_bytes() == good_state


def test_fmi3_state_round_trip(fmu3, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave


    md = read_model_description(str(fmu3))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(fmu3), unzipdir=str(tmp_path))

    def slave(name):
        s = FMU3Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        s.instantiate()
        s.enterInitializationMode(startTime=0.0)
        s.exitInitializationMode()
        return s

    def run(s, k0, n):
        rows = []
        for k in range(k0, k0 + n):
            s.setFloat64([vr["speed"]], [0.002 * k])
            rows.append(s.getFloat64([vr["q"], vr["qdot"]], nValues=24))
            s.doStep(k * 0.001, 0.001)
        return rows

    a = slave("a")
    run(a, 0, 300)
    data = a.serializeFMUState(a.getFMUState())
    b = slave("b")
    b.setFMUState(b.deserializeFMUState(data))
    assert run(a, 300, 300) == run(b, 300, 300)
    for s in (a, b):
        s.freeInstance()
