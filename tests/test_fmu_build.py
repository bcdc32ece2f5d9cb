"""The FMUs' packaging: validation, generated interface against parameter_specs(), exports, sources."""

from __future__ import annotations

import re
import subprocess
import zipfile
from xml.etree import ElementTree

import fmu_fixtures as fx
import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from drake_gait.core import GAITS, JOINT_NAMES, LEGS, paper_ramp, parameter_specs
from drake_gait.core.export import trajectory_columns
from drake_gait.fmu_build import exported_symbols, platform_names

fmus, fmu2, fmu3 = fx.fmus, fx.fmu2, fx.fmu3  # session fixtures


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
        subprocess.run(["cc", "-shared", "-fPIC", "-fvisibility=hidden", "-O1", *options, "-o", str(out),
                        *map(str, files), "-lm"], check=True, cwd=src)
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
