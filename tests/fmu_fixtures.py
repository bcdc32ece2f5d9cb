"""Shared fixtures and helpers of the FMU tests: the FMUs are built once per session."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from drake_gait.core import GaitParams, TrajectoryGenerator
from drake_gait.fmu_build import build_fmus
from drake_gait.systems.fmu_generator import GaitFmu, _calloc, _free

TOL = 1e-9
_BUILT: dict[str, tuple[Path, Path]] = {}


@pytest.fixture(scope="session")
def fmus(tmp_path_factory) -> tuple[Path, Path]:
    """``(FMI 2 FMU, FMI 3 FMU)``, built once per test session."""
    if "fmus" not in _BUILT:
        out = tmp_path_factory.mktemp("fmus")
        fmu2, fmu3 = build_fmus(out, progress=lambda msg: None)
        _BUILT["fmus"] = (fmu2, fmu3)
    return _BUILT["fmus"]


@pytest.fixture(scope="session")
def delayed_fmus(tmp_path_factory) -> tuple[Path, Path]:
    """``(FMI 2, FMI 3)`` of the output-delay build (no direct feedthrough), built once per test session."""
    if "delayed" not in _BUILT:
        out = tmp_path_factory.mktemp("fmus_delayed")
        _BUILT["delayed"] = tuple(build_fmus(out, progress=lambda msg: None, output_delay=True))
    return _BUILT["delayed"]


def unzip(fmu: Path, dest: Path) -> Path:
    return Path(extract(str(fmu), unzipdir=str(dest)))


@pytest.fixture(scope="session")
def fmu2(fmus) -> Path:
    return fmus[0]


@pytest.fixture(scope="session")
def fmu3(fmus) -> Path:
    return fmus[1]


@pytest.fixture(scope="session")
def unzipped2(fmu2, tmp_path_factory) -> Path:
    return Path(extract(str(fmu2), unzipdir=str(tmp_path_factory.mktemp("unzip2"))))


def make_fmu(fmu2: Path, unzipped: Path, params: GaitParams | None = None, **kw) -> GaitFmu:
    return GaitFmu(fmu2, params, unzip_dir=unzipped, **kw)


def sample_vector(s) -> np.ndarray:
    """A core GaitSample in the order of fmu_generator.REAL_OUTPUTS."""
    return np.concatenate([s.q, s.qdot, s.likelihoods, s.offsets, s.phases, [s.t_cycle, s.duty]])


def assert_same(reals: np.ndarray, stance: np.ndarray, sample, where: str = "") -> float:
    """FMU outputs equal the core sample (1e-9, inf where the core has inf, identical stance); returns max error."""
    ref = sample_vector(sample)
    fin = np.isfinite(ref)
    assert np.array_equal(np.isfinite(reals), fin), f"{where}: non-finite pattern differs: {reals} vs {ref}"
    assert np.all(reals[~fin] == ref[~fin]), where
    err = float(np.max(np.abs(reals[fin] - ref[fin])))
    assert err <= TOL, f"{where}: max |FMU - core| = {err:.3g} > {TOL}"
    assert np.array_equal(stance, np.asarray(sample.stance, dtype=bool)), f"{where}: stance differs"
    return err


def run_against_core(fmu: GaitFmu, speeds, params: GaitParams | None = None) -> float:
    """Step the FMU and the core sample for sample (h = T); returns the max error."""
    core = TrajectoryGenerator(params or fmu.params)
    worst = 0.0
    for k, u in enumerate(speeds):
        reals, stance = fmu.sample(k, float(u))
        worst = max(worst, assert_same(reals, stance, core.step(float(u)), f"sample {k}"))
    assert fmu.get_state_bytes()  # still a healthy instance
    return worst


def random_profile(rng: np.random.Generator, n: int, vmax: float = 6.0) -> np.ndarray:
    """Piecewise ramps, steps and holds at zero (and a few out-of-range commands, which both clamp)."""
    out = np.empty(n)
    i = 0
    while i < n:
        seg = int(rng.integers(20, 400))
        kind = rng.integers(0, 4)
        a, b = rng.uniform(0.0, vmax, 2)
        if kind == 0:
            vals = np.linspace(a, b, seg)
        elif kind == 1:
            vals = np.full(seg, a)
        elif kind == 2:
            vals = np.zeros(seg)
        else:
            vals = np.full(seg, rng.choice([-0.5, vmax + 1.0, b]))
        out[i:i + seg] = vals[: n - i]
        i += seg
    return out


class RawFmu2:
    """Direct ctypes access to the FMI 2 functions (status codes instead of exceptions) with captured logs."""

    def __init__(self, fmu2: Path, unzipped: Path, name: str = "raw"):
        self.md = read_model_description(str(fmu2))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log: list[tuple[int, str]] = []
        self.cb = fmi2CallbackFunctions()
        self.cb.logger = fmi2CallbackLoggerTYPE(self._log)
        self.cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_calloc)
        self.cb.freeMemory = fmi2CallbackFreeMemoryTYPE(_free)
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipped),
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.dll = self.slave.dll
        self.c = self.dll.fmi2Instantiate(name.encode(), 1, self.md.guid.encode(), b"", ctypes.byref(self.cb), 0, 0)
        assert self.c

    def _log(self, env, inst, status, category, message):
        self.log.append((int(status), message.decode()))

    def last_error(self) -> str:
        errs = [m for s, m in self.log if s >= 3]
        return errs[-1] if errs else ""

    def __getattr__(self, name):
        fn = getattr(self.dll, name)
        return lambda *args: fn(self.c, *args)

    def init(self, start=0.0):
        assert self.fmi2SetupExperiment(0, ctypes.c_double(0.0), ctypes.c_double(start), 0, ctypes.c_double(0.0)) == 0
        assert self.fmi2EnterInitializationMode() == 0
        assert self.fmi2ExitInitializationMode() == 0

    def set_real(self, name_or_vr, value) -> int:
        vr = self.vr[name_or_vr] if isinstance(name_or_vr, str) else name_or_vr
        return self.fmi2SetReal((ctypes.c_uint * 1)(vr), ctypes.c_size_t(1), (ctypes.c_double * 1)(value))

    def get_real(self, name_or_vr) -> tuple[int, float]:
        vr = self.vr[name_or_vr] if isinstance(name_or_vr, str) else name_or_vr
        out = (ctypes.c_double * 1)()
        st = self.fmi2GetReal((ctypes.c_uint * 1)(vr), ctypes.c_size_t(1), out)
        return st, out[0]

    def set_bool(self, name_or_vr, value: bool) -> int:
        vr = self.vr[name_or_vr] if isinstance(name_or_vr, str) else name_or_vr
        return self.fmi2SetBoolean((ctypes.c_uint * 1)(vr), ctypes.c_size_t(1), (ctypes.c_int * 1)(int(value)))

    def do_step(self, t, h) -> int:
        return self.fmi2DoStep(ctypes.c_double(t), ctypes.c_double(h), 1)

    def free(self):
        if self.c:
            self.dll.fmi2FreeInstance(self.c)
            self.c = None


