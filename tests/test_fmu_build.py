"""The FMUs' packaging: validation, generated interface against parameter_specs(), exports, sources."""

from __future__ import annotations

import ctypes
import hashlib
import re
import shutil
import subprocess
import zipfile
from xml.etree import ElementTree

import fmu_fixtures as fx
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from drake_gait.core import GAITS, JOINT_NAMES, LEGS, paper_ramp, parameter_specs
from drake_gait.core.export import trajectory_columns
from drake_gait.fmu_build import FMU_DIR, INCLUDE_DIR, exported_symbols, parameter_bounds, platform_names, write_sources

fmus, fmu2, fmu3, unzipped2 = fx.fmus, fx.fmu2, fx.fmu3, fx.unzipped2  # session fixtures


def test_both_fmus_validate_cleanly(fmu2, fmu3):
    assert validate_fmu(str(fmu2)) == []
    assert validate_fmu(str(fmu3)) == []


def test_parameters_are_generated_from_parameter_specs(fmus):
    specs = parameter_specs()
    for fmu in fmus:
        md = read_model_description(str(fmu))
        params = [v for v in md.modelVariables if v.causality == "parameter"]
        # the core's parameters, then the FMU-only switch output_delay (fmu_build.output_delay_variable)
        assert [v.name for v in params] == [s.name for s in specs] + ["output_delay"]
        params = params[:-1]
        for v, s in zip(params, specs, strict=True):
            assert v.variability == s.variability, s.name
            assert v.description == s.description, s.name
            assert (v.unit or "") == s.unit, s.name
            assert v.type == ("Boolean" if s.type == "Boolean" else ("Real" if md.fmiVersion == "2.0" else "Float64"))
            start = v.start if not isinstance(v.start, str) else (v.start == "true" if s.type == "Boolean"
                                                                 else float(v.start))
            assert start == s.value, s.name


def test_c_defaults_header_matches_parameter_specs(fmu2):
    with zipfile.ZipFile(fmu2) as zf:
        table = zf.read("sources/gait_params.c").decode()
        header = zf.read("sources/gait_params.h").decode()
    rows = re.findall(r'\{"(\w+)", ([^,]+), (\d), (\d)\}', table)
    specs = parameter_specs()
    assert [r[0] for r in rows] == [s.name for s in specs]
    for (name, value, is_bool, tunable), s in zip(rows, specs, strict=True):
        assert float(value) == float(s.value), name
        assert bool(int(is_bool)) == (s.type == "Boolean") and bool(int(tunable)) == (s.variability == "tunable")
    assert f"#define GAIT_N_PARAMS {len(specs)}" in header


def test_outputs_are_the_csv_columns_with_units(fmus):
    expected = [c for c in trajectory_columns() if c not in ("t", "speed")]
    for fmu in fmus:
        md = read_model_description(str(fmu))
        outs = {v.name: v for v in md.modelVariables if v.causality == "output"}
        assert set(expected) <= set(outs)
        for j in JOINT_NAMES:
            assert (outs[f"q_{j}"].unit, outs[f"q_{j}"].displayUnit) == ("rad", "deg")
            assert (outs[f"qdot_{j}"].unit, outs[f"qdot_{j}"].displayUnit) == ("rad/s", "deg/s")
        for leg in LEGS:
            assert outs[f"stance_{leg}"].type == "Boolean" and outs[f"stance_{leg}"].variability == "discrete"
        assert all(f"likelihood_{g}" in outs for g in GAITS)
        units = {u.name: u for u in md.unitDefinitions}
        assert [d.name for d in units["rad"].displayUnits] == ["deg"]
        assert abs(units["rad"].displayUnits[0].factor - 180.0 / np.pi) < 1e-12
        speed = next(v for v in md.modelVariables if v.name == "speed")
        assert speed.causality == "input" and speed.unit == "m/s"


def test_fmi3_has_array_outputs_and_capabilities(fmu3):
    md = read_model_description(str(fmu3))
    arrays = {v.name: v for v in md.modelVariables if v.name in ("q", "qdot")}
    assert [d.start for d in arrays["q"].dimensions] == ["12"] or [d.start for d in arrays["q"].dimensions] == [12]
    assert arrays["qdot"].unit == "rad/s"
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
    assert not cs.needsExecutionTool and not cs.hasEventMode and not cs.canReturnEarlyAfterIntermediateUpdate


def test_fmi2_capabilities(fmu2):
    cs = read_model_description(str(fmu2)).coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
    assert not cs.needsExecutionTool


def test_only_fmi_functions_are_exported(fmus, tmp_path):
    plat2, plat3, suffix = platform_names()
    for fmu, plat, prefix in ((fmus[0], plat2, "fmi2"), (fmus[1], plat3, "fmi3")):
        with zipfile.ZipFile(fmu) as zf:
            names = zf.namelist()
            lib = next(n for n in names if n.startswith(f"binaries/{plat}/") and n.endswith(suffix))
            zf.extract(lib, tmp_path)
        syms = exported_symbols(tmp_path / lib)
        assert syms and all(s.startswith(prefix) for s in syms), syms
        assert f"{prefix}DoStep" in syms
        # everything needed to compile elsewhere is in sources/
        assert {"sources/gait_core.c", "sources/gait_model.c", "sources/gait_params.c", "sources/gait_params.h",
                f"sources/{prefix}_functions.c"} <= set(names)
        if prefix == "fmi3":
            assert "sources/buildDescription.xml" in names


def test_sources_compile_elsewhere(fmus, tmp_path):
    """The sources/ folder alone (as an importer unpacks it) compiles into a library exporting only fmi2*/fmi3*;
    for FMI 3 the file list is buildDescription.xml's."""
    for fmu, prefix in zip(fmus, ("fmi2", "fmi3"), strict=True):
        root = tmp_path / prefix
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(root)
        src = root / "sources"
        if prefix == "fmi3":
            desc = ElementTree.parse(src / "buildDescription.xml").getroot()
            files = [src / f.get("name") for f in desc.iter("SourceFile")]
            options = desc.find(".//SourceFileSet").get("compilerOptions").split()
        else:
            files, options = sorted(src.glob("*.c")), []
        out = root / "lib.so"
        # no -lm and --no-undefined: the sources need libc only (gait_math.c replaces libm)
        subprocess.run(["cc", "-shared", "-fPIC", "-fvisibility=hidden", "-O1", "-Wl,--no-undefined", *options, "-o",
                        str(out), *map(str, files)], check=True, cwd=src)
        syms = exported_symbols(out)
        assert f"{prefix}DoStep" in syms and all(s.startswith(prefix) for s in syms)


def test_simulate_fmu_runs_the_paper_ramp(fmu2, fmu3):
    ramp = paper_ramp()
    t = np.linspace(0.0, ramp.duration, 201)
    signals = np.array(list(zip(t, ramp(t), strict=True)), dtype=[("time", np.float64), ("speed", np.float64)])
    for fmu in (fmu2, fmu3):
        res = simulate_fmu(str(fmu), start_time=0.0, stop_time=ramp.duration, output_interval=0.01, input=signals,
                           output=["q_lf_shoulder", "likelihood_rotary_gallop", "stance_lf", "duty"])
        assert len(res) == 2001
        assert np.all(np.isfinite(res["q_lf_shoulder"]))
        assert res["likelihood_rotary_gallop"][-1] > 0.9  # 7.5 body lengths/s ends in the rotary gallop
        assert res["stance_lf"].any() and (~res["stance_lf"]).any()


# ---- issue 14: the standard's headers, bounds, one translation unit, no libm ----

#: SHA-256 of the vendored headers: modelica/fmi-standard v2.0.5 and v3.0.2, unmodified (fmu/include/README.md)
STANDARD_HEADERS = {
    "fmi2FunctionTypes.h": "1100ef3a1b50d500887106c88dc126ab064da78884f3b1ca73bbacfebc069d68",
    "fmi2Functions.h": "718e970643d69a7f368519eefd1cab3adbf71ccb373b77761da89898de93b30b",
    "fmi2TypesPlatform.h": "2771621d6384562ff9de617fcb83c12bb4d4906645768d02779d1f66b31b315b",
    "fmi3FunctionTypes.h": "d247d1c5fbf58e32379f1d38e7f73990709e0501fc4a9b3901ce3f9638503a0f",
    "fmi3Functions.h": "038358fb0209c3547fe8c6f03b80582960c93ce0a7d342b0d9348c8ce6137784",
    "fmi3PlatformTypes.h": "1aa81efddeb84b0d9425f9226969525bd034cb63848c086b6696655179500616",
    "LICENSE.txt": "87d654ef1602042c46d240872f142c401291ac3da65ef1a9345717208c060939",
}


def test_headers_are_the_standards_unmodified_and_ship_with_their_licence(fmus):
    for name, digest in STANDARD_HEADERS.items():
        assert hashlib.sha256((INCLUDE_DIR / name).read_bytes()).hexdigest() == digest, name
    for fmu, v in zip(fmus, ("fmi2", "fmi3"), strict=True):
        with zipfile.ZipFile(fmu) as zf:
            for name in STANDARD_HEADERS:
                if name.startswith(v) or name == "LICENSE.txt":
                    assert zf.read(f"sources/{name}") == (INCLUDE_DIR / name).read_bytes(), name
    assert b"FMI2_FUNCTION_PREFIX" in (INCLUDE_DIR / "fmi2Functions.h").read_bytes()


def test_sources_compile_warning_free_under_strict_prototypes(tmp_path):
    """fmi3FunctionTypes.h of 3.0 / 3.0.1 declared the preemption callbacks with (); 3.0.2's are (void)."""
    write_sources(tmp_path)
    for glue in ("fmi2_functions.c", "fmi3_functions.c"):
        subprocess.run(["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wstrict-prototypes", "-Werror",
                        "-fsyntax-only", str(tmp_path / glue)], check=True)


def test_model_description_lists_the_one_translation_unit_and_no_library(fmus):
    for fmu, glue in zip(fmus, ("fmi2_functions.c", "fmi3_functions.c"), strict=True):
        md = read_model_description(str(fmu))
        assert f"compile {glue} alone" in md.description and "no library beyond libc" in md.description
        assert [f for bc in md.buildConfigurations for s in bc.sourceFileSets for f in s.sourceFiles] == [glue]
        with zipfile.ZipFile(fmu) as zf:
            if glue.startswith("fmi3"):
                assert b"<Library" not in zf.read("sources/buildDescription.xml")


def _bound_cases():
    for s in parameter_specs():
        lo, hi = parameter_bounds(s.name)
        if lo is not None:
            yield s.name, lo, "min"
        if hi is not None:
            yield s.name, hi, "max"


def test_parameters_carry_the_static_bounds_of_validate(fmus):
    """min/max where params.validate has a static rule, defaults inside them; none on the basis coefficients and
    on q_front / q_hind (their bound depends on max_speed)."""
    bounded = {name for name, _, _ in _bound_cases()}
    for fmu in fmus:
        md = read_model_description(str(fmu))
        for v in md.modelVariables:
            if v.causality != "parameter" or v.type == "Boolean":
                continue
            lo, hi = parameter_bounds(v.name)
            got = tuple(None if b is None else float(b) for b in (v.min, v.max))
            assert got == (lo, hi), v.name
            start = float(v.start)
            assert (lo is None or start >= lo) and (hi is None or start <= hi), v.name
    assert not any(n.startswith("basis_") or n in ("q_front", "q_hind") for n in bounded)
    assert {"sample_period", "transition_ratio", "swing_time", "footfall_offset_trot_rf"} <= bounded


@pytest.mark.parametrize(("name", "bound", "side"), list(_bound_cases()))
def test_a_value_beyond_a_declared_bound_is_refused(fmu2, unzipped2, name, bound, side):
    raw = fx.RawFmu2(fmu2, unzipped2, "bounds")
    assert raw.fmi2SetupExperiment(0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0, ctypes.c_double(0.0)) == 0
    assert raw.fmi2EnterInitializationMode() == 0
    beyond = bound - 1e-3 * (1.0 + abs(bound)) if side == "min" else bound + 1e-3 * (1.0 + abs(bound))
    assert raw.set_real(name, beyond) == 0
    assert raw.fmi2ExitInitializationMode() == 3
    assert f"parameter '{name}' = " in raw.last_error()
    raw.free()


def test_math_without_libm_agrees_with_libm(tmp_path):
    """gait_math.c against the system libm over the model's argument ranges and beyond (fmu/harness/math_check.c)."""
    write_sources(tmp_path)
    exe = tmp_path / "math_check"
    subprocess.run(["cc", "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror", f"-I{tmp_path}",
                    "-o", str(exe), str(FMU_DIR / "harness" / "math_check.c"), "-lm"], check=True)
    proc = subprocess.run([str(exe), "400000"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout
    ulps = {m[0]: float(m[1]) for m in re.findall(r"(\w+) max_ulp (\S+)", proc.stdout)}
    assert set(ulps) == {"sin", "cos", "exp", "tanh", "atan2", "frac", "ceil"}
    # measured: sin 1, cos 2, exp 1, tanh 3, atan2 2, frac 0, ceil 0
    assert all(u <= 4.0 for u in ulps.values()), ulps
    assert ulps["frac"] == 0.0 and ulps["ceil"] == 0.0


@pytest.mark.skipif(shutil.which("readelf") is None, reason="needs readelf (binutils; ELF platforms)")
def test_shipped_binaries_need_libc_only(fmus, tmp_path):
    plat2, plat3, suffix = platform_names()
    for fmu in fmus:
        with zipfile.ZipFile(fmu) as zf:
            lib = next(n for n in zf.namelist() if n.startswith("binaries/") and n.endswith(suffix))
            zf.extract(lib, tmp_path)
        proc = subprocess.run(["readelf", "-d", str(tmp_path / lib)], capture_output=True, text=True, check=True)
        assert re.findall(r"NEEDED.*\[(.+)\]", proc.stdout) == ["libc.so.6"], proc.stdout
