"""Build the C generator into FMI 2.0 and FMI 3.0 co-simulation FMUs.

The C defaults header (``gait_params.h`` / ``gait_params.c``) and both ``modelDescription.xml`` files
are generated here from :func:`drake_gait.core.params.parameter_specs`, so parameter names, defaults,
units and variabilities cannot drift between Python and C. Compilation uses the machine's C compiler
(``$CC`` or ``cc``) with plain command lines; see ``docs/fmu.md``.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .core.params import GAITS, JOINT_NAMES, LEGS, ParamSpec, parameter_specs

#: the C sources and the vendored FMI headers (modelica/fmi-standard v2.0.5 / v3.0.2; see fmu/include/README.md)
FMU_DIR = Path(__file__).resolve().parent.parent / "fmu"
SRC_DIR = FMU_DIR / "src"
INCLUDE_DIR = FMU_DIR / "include"

MODEL_NAME = "QuadrupedGait"
MODEL_IDENTIFIER_2 = "QuadrupedGait"
MODEL_IDENTIFIER_3 = "QuadrupedGait3"
#: the no-feedthrough variant (``build_fmus(..., output_delay=True)``) gets its own identifiers, so that it
#: can be loaded beside the default FMUs and no tool mistakes one binary for the other
DELAYED_SUFFIX = "Delayed"

CORE_SOURCES = ("gait_math.c", "gait_core.c", "gait_model.c", "gait_params.c")  # gait_params.c is generated
CORE_HEADERS = ("gait_core.h", "gait_model.h", "gait_params.h")
#: the glue file is the one translation unit: it #includes CORE_SOURCES (docs/fmu.md, "One translation unit")
GLUE = {2: "fmi2_functions.c", 3: "fmi3_functions.c"}
FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
LICENSES = ("LICENSE.txt",)  # the FMI headers' licence (BSD 2-Clause), shipped with them

#: IEEE semantics the bit-exact phase relies on: no FMA contraction, no fast-math.
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-ffp-contract=off", "-Wall", "-Wextra",
          "-Wstrict-prototypes", "-Wno-unused-parameter")

# ---- value references (mirrored in the generated header as GAIT_VR_*) ----
VR_SPEED = 0
VR_Q = 1
VR_QDOT = VR_Q + 12
VR_LIKELIHOOD = VR_QDOT + 12
VR_OFFSET = VR_LIKELIHOOD + 5
VR_PHI = VR_OFFSET + 4
VR_T_CYCLE = VR_PHI + 4
VR_DUTY = VR_T_CYCLE + 1
VR_STANCE = VR_DUTY + 1
VR_Q_ARRAY = 50  # FMI 3 only
VR_QDOT_ARRAY = 51  # FMI 3 only
VR_TIME = 60  # FMI 3 only (the independent variable)
VR_OUTPUT_DELAY = 90  # the FMU-only parameter (not in parameter_specs(): a co-simulation interface choice)
VR_PARAM0 = 100

DEG_PER_RAD = "57.295779513082323"


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    type: str  # "Real" or "Boolean"
    causality: str  # input, output, parameter
    variability: str
    description: str
    unit: str = ""
    display_unit: str = ""
    start: float | bool | None = None
    min: float | None = None
    max: float | None = None


def output_variables() -> list[Variable]:
    """The scalar outputs, named as the CSV columns of ``drake_gait.core.export``."""
    out: list[Variable] = []
    for i, j in enumerate(JOINT_NAMES):
        out.append(Variable(f"q_{j}", VR_Q + i, "Real", "output", "discrete",
                            f"joint angle {j}, paper convention (eqs 2-7)", "rad", "deg"))
    for i, j in enumerate(JOINT_NAMES):
        out.append(Variable(f"qdot_{j}", VR_QDOT + i, "Real", "output", "discrete",
                            f"joint angular velocity {j}", "rad/s", "deg/s"))
    for i, g in enumerate(GAITS):
        out.append(Variable(f"likelihood_{g}", VR_LIKELIHOOD + i, "Real", "output", "discrete",
                            f"normalised likelihood M of the {g}, eq (14)"))
    for i, leg in enumerate(LEGS):
        out.append(Variable(f"offset_{leg}", VR_OFFSET + i, "Real", "output", "discrete",
                            f"footfall offset R_df of {leg.upper()} after LF, eq (15), fraction of a cycle"))
    for i, leg in enumerate(LEGS):
        out.append(Variable(f"phi_{leg}", VR_PHI + i, "Real", "output", "discrete",
                            f"basis-function phase of {leg.upper()} in [0, 2 pi), eq (22)", "rad", "deg"))
    out.append(Variable("t_cycle", VR_T_CYCLE, "Real", "output", "discrete",
                        "gait cycle period T_st + T_sw, eq (18); +inf at standstill", "s"))
    out.append(Variable("duty", VR_DUTY, "Real", "output", "discrete", "duty factor T_st / T_cycle"))
    for i, leg in enumerate(LEGS):
        out.append(Variable(f"stance_{leg}", VR_STANCE + i, "Boolean", "output", "discrete",
                            f"true while {leg.upper()} is in stance"))
    return out


def parameter_bounds(name: str) -> tuple[float | None, float | None]:
    """``(min, max)`` for the modelDescription: the static bounds of ``params.validate``'s rules, so tools can
    check a value before ``ExitInitializationMode``. FMI bounds are inclusive where some rules are strict
    (e.g. ``swing_time > 0`` gets ``min = 0``); the FMU still applies the exact rule. No bounds on the basis
    coefficients (any finite value) nor on ``q_front`` / ``q_hind`` (their bound, q > -1/max_speed, depends
    on another parameter)."""
    if name.startswith("footfall_offset_"):
        return 0.0, 1.0
    if name.startswith("characteristic_speed_") or name in (
            "sensitivity", "swing_time", "stance_stride", "body_length", "max_speed", "speed_filter_time_constant"):
        return 0.0, None
    return {"transition_ratio": (0.0, 0.5), "sample_period": (0.0, 0.1)}.get(name, (None, None))


def parameter_variables(specs: list[ParamSpec] | None = None) -> list[Variable]:
    specs = specs if specs is not None else parameter_specs()
    return [Variable(s.name, VR_PARAM0 + i, s.type, "parameter", s.variability, s.description, s.unit, "", s.value,
                     *(parameter_bounds(s.name) if s.type == "Real" else (None, None)))
            for i, s in enumerate(specs)]


def output_delay_variable(output_delay: bool = False) -> Variable:
    """The FMU-only switch between direct feedthrough (false) and a one-sample output delay (true)."""
    return Variable("output_delay", VR_OUTPUT_DELAY, "Boolean", "parameter", "fixed",
                    "true: the outputs at t_k are sample k-1 (inputs up to t_(k-1) only, no direct feedthrough from "
                    "speed); false: sample k from the input at t_k (direct feedthrough). "
                    + ("Locked true in this FMU: its ModelStructure declares no feedthrough"
                       if output_delay else "The ModelStructure of this FMU declares the feedthrough; build with "
                       "output_delay=True for an FMU that declares none"), "", "", bool(output_delay))


def input_variable() -> Variable:
    return Variable("speed", VR_SPEED, "Real", "input", "continuous",
                    "commanded forward speed; sampled at t_start + k*sample_period, clamped to [0, max_speed]",
                    "m/s", "", 0.0)


# ---------------------------------------------------------------------------------------------
# generated C
# ---------------------------------------------------------------------------------------------


def _c_double(x: float) -> str:
    r = repr(float(x))
    return r if any(ch in r for ch in ".en") else r + ".0"


def generated_c_sources(token: str, output_delay: bool = False) -> dict[str, str]:
    """``gait_params.h`` and ``gait_params.c`` from :func:`parameter_specs` (``output_delay``: the variant whose
    ``output_delay`` parameter is locked true)."""
    specs = parameter_specs()
    enum = ",\n".join(f"    GP_{s.name} = {i}" for i, s in enumerate(specs))
    header = f"""/* GENERATED by drake_gait/fmu_build.py from drake_gait.core.params.parameter_specs(); do not edit. */
#ifndef GAIT_PARAMS_H
#define GAIT_PARAMS_H

#define GAIT_N_PARAMS {len(specs)}
#define GAIT_INSTANTIATION_TOKEN "{token}"

/* value references */
#define GAIT_VR_SPEED {VR_SPEED}
#define GAIT_VR_Q {VR_Q}
#define GAIT_VR_QDOT {VR_QDOT}
#define GAIT_VR_LIKELIHOOD {VR_LIKELIHOOD}
#define GAIT_VR_OFFSET {VR_OFFSET}
#define GAIT_VR_PHI {VR_PHI}
#define GAIT_VR_T_CYCLE {VR_T_CYCLE}
#define GAIT_VR_DUTY {VR_DUTY}
#define GAIT_VR_STANCE {VR_STANCE}
#define GAIT_VR_Q_ARRAY {VR_Q_ARRAY}
#define GAIT_VR_QDOT_ARRAY {VR_QDOT_ARRAY}
#define GAIT_VR_TIME {VR_TIME}
#define GAIT_VR_PARAM0 {VR_PARAM0}
#define GAIT_VR_OUTPUT_DELAY {VR_OUTPUT_DELAY}
#define GAIT_SPEED_START 0.0
/* 1: the ModelStructure declares no feedthrough, so output_delay starts true and cannot be cleared */
#define GAIT_OUTPUT_DELAY_LOCKED {int(bool(output_delay))}

enum GaitParamIndex {{
{enum}
}};

typedef struct {{
    const char *name;
    double start;
    unsigned char is_boolean;
    unsigned char is_tunable;
}} GaitParamInfo;

/* one entry per parameter, in parameter_specs() order (value reference GAIT_VR_PARAM0 + index);
 * static: defined in gait_params.c, which the FMI glue's translation unit #includes */
static const GaitParamInfo GAIT_PARAM_INFO[GAIT_N_PARAMS];

#endif
"""
    rows = ",\n".join(
        f'    {{"{s.name}", {_c_double(float(s.value))}, {int(s.type == "Boolean")}, {int(s.variability == "tunable")}}}'
        for s in specs)
    source = f"""/* GENERATED by drake_gait/fmu_build.py from drake_gait.core.params.parameter_specs(); do not edit. */
/* #included by the FMI glue (fmi2_functions.c / fmi3_functions.c); compiled alone it is empty. */
#ifdef GAIT_AMALGAMATION
#include "gait_params.h"

static const GaitParamInfo GAIT_PARAM_INFO[GAIT_N_PARAMS] = {{
{rows}
}};
#else
typedef int gait_params_c_is_compiled_by_the_fmi_glue; /* ISO C forbids an empty translation unit */
#endif
"""
    return {"gait_params.h": header, "gait_params.c": source}


# ---------------------------------------------------------------------------------------------
# modelDescription.xml
# ---------------------------------------------------------------------------------------------

_UNITS = {  # name -> (base unit exponents, display unit)
    "rad": ('rad="1"', "deg"), "rad/s": ('s="-1" rad="1"', "deg/s"), "m/s": ('m="1" s="-1"', None),
    "s": ('s="1"', None), "m": ('m="1"', None), "s/m": ('m="-1" s="1"', None), "1/s": ('s="-1"', None),
}


def _variables(output_delay: bool = False) -> list[Variable]:
    return [input_variable()] + output_variables() + parameter_variables() + [output_delay_variable(output_delay)]


def _units_used(fmi3: bool) -> list[str]:
    used = {v.unit for v in _variables() if v.unit} | ({"s"} if fmi3 else set())
    return [u for u in _UNITS if u in used]


def _fmt_start(v: Variable) -> str:
    if v.type == "Boolean":
        return "true" if v.start else "false"
    return repr(float(v.start))


def _token(output_delay: bool = False) -> str:
    """Instantiation token: a hash of everything that defines the interface and the C code."""
    h = hashlib.sha256()
    for v in _variables(output_delay):
        h.update(repr(v).encode())
    h.update(Path(__file__).read_bytes())  # the generators of the XML and of the C tables
    for f in sorted(SRC_DIR.glob("*.[ch]")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return "{" + str(uuid.UUID(bytes=h.digest()[:16])) + "}"


def _unit_definitions(fmi3: bool) -> str:
    """The <Unit> elements of the units the variables use, angles with deg display units."""
    return "\n".join(
        f'    <Unit name="{u}">\n      <BaseUnit {_UNITS[u][0]}/>\n'
        + (f'      <DisplayUnit name="{_UNITS[u][1]}" factor="{DEG_PER_RAD}"/>\n' if _UNITS[u][1] else "")
        + "    </Unit>" for u in _units_used(fmi3))


def _bounds_attrs(v: Variable) -> list[str]:
    return ([f'min="{v.min!r}"'] if v.min is not None else []) + ([f'max="{v.max!r}"'] if v.max is not None else [])


def _description(fmi3: bool, output_delay: bool) -> str:
    base = ("Speed-driven multi-gait joint-angle trajectory generator for quadrupeds (Choi 2021), sampled at "
            "sample_period. ")
    feed = ("Outputs at t_k are sample k-1: no direct feedthrough from speed. " if output_delay else
            "Outputs at a sample instant feed through from speed (set output_delay or use the Delayed build in loops). ")
    src = ("C sources: compile " + GLUE[3 if fmi3 else 2] + " alone (it includes the rest) as C99 with "
           "-ffp-contract=off; no library beyond libc is needed.")
    return base + feed + src


def _common_elements(units: str, lines: list[str]) -> str:
    """The modelDescription elements FMI 2 and FMI 3 write alike: units, log categories, the default
    experiment (the paper ramp at the sample period) and the variables."""
    nl = chr(10)
    return f"""  <UnitDefinitions>
{units}
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="debug messages"/>
    <Category name="logStatusWarning" description="clamped speed commands"/>
    <Category name="logStatusError" description="rejected calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
{nl.join(lines)}
  </ModelVariables>
"""


def _identifier(version: int, output_delay: bool = False) -> str:
    return {2: MODEL_IDENTIFIER_2, 3: MODEL_IDENTIFIER_3}[version] + (DELAYED_SUFFIX if output_delay else "")


def model_description_2(token: str, output_delay: bool = False) -> str:
    """FMI 2.0 CS modelDescription. Outputs depend on ``speed`` (direct feedthrough) unless ``output_delay``
    (then on nothing: sample k-1 shows at t_k). The InitialUnknowns carry no ``dependencies`` attribute,
    i.e. they may depend on every known: in Initialization Mode the outputs depend on the input and on the
    exact-initial parameters."""
    units = _unit_definitions(False)
    lines = []
    variables = _variables(output_delay)
    for v in variables:
        attrs = [f'name="{v.name}"', f'valueReference="{v.vr}"', f"description={quoteattr(v.description)}",
                 f'causality="{v.causality}"', f'variability="{v.variability}"']
        if v.causality == "parameter":
            attrs.append('initial="exact"')
        elif v.causality == "output":
            attrs.append('initial="calculated"')
        inner = []
        if v.start is not None:
            inner.append(f'start="{_fmt_start(v)}"')
        if v.unit:
            inner.append(f'unit="{v.unit}"')
        if v.display_unit:
            inner.append(f'displayUnit="{v.display_unit}"')
        inner += _bounds_attrs(v)
        lines.append(f'    <ScalarVariable {" ".join(attrs)}>\n      <{v.type} {" ".join(inner)}/>\n    </ScalarVariable>')
    speed_index = 1
    out_idx = [i + 1 for i, v in enumerate(variables) if v.causality == "output"]
    deps = "" if output_delay else str(speed_index)
    outputs = "\n".join(f'      <Unknown index="{i}" dependencies="{deps}"/>' for i in out_idx)
    initial = "\n".join(f'      <Unknown index="{i}"/>' for i in out_idx)
    sources = f'      <File name="{GLUE[2]}"/>'
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_NAME}" guid="{token}"
  description={quoteattr(_description(False, output_delay))}
  generationTool="drake-gait fmu_build" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{_identifier(2, output_delay)}" needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false" canGetAndSetFMUstate="true" canSerializeFMUstate="true"
    providesDirectionalDerivative="false">
    <SourceFiles>
{sources}
    </SourceFiles>
  </CoSimulation>
{_common_elements(units, lines)}  <ModelStructure>
    <Outputs>
{outputs}
    </Outputs>
    <InitialUnknowns>
{initial}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def model_description_3(token: str, output_delay: bool = False) -> str:
    """FMI 3.0 CS modelDescription; the model structure as in :func:`model_description_2`."""
    units = _unit_definitions(True)
    tag = {"Real": "Float64", "Boolean": "Boolean"}
    lines = [f'    <Float64 name="time" valueReference="{VR_TIME}" causality="independent" variability="continuous" '
             'unit="s" description="simulation time"/>']
    variables = _variables(output_delay)
    arrays = [Variable("q", VR_Q_ARRAY, "Real", "output", "discrete",
                       "the 12 joint angles in JOINT_NAMES order (LF, LH, RF, RH), paper convention", "rad", "deg"),
              Variable("qdot", VR_QDOT_ARRAY, "Real", "output", "discrete",
                       "the 12 joint angular velocities in JOINT_NAMES order", "rad/s", "deg/s")]
    for v in variables + arrays:
        attrs = [f'name="{v.name}"', f'valueReference="{v.vr}"', f"description={quoteattr(v.description)}",
                 f'causality="{v.causality}"', f'variability="{v.variability}"']
        if v.causality == "parameter":
            attrs.append('initial="exact"')
        elif v.causality == "output":
            attrs.append('initial="calculated"')
        if v.start is not None:
            attrs.append(f'start="{_fmt_start(v)}"')
        if v.unit:
            attrs.append(f'unit="{v.unit}"')
        if v.display_unit:
            attrs.append(f'displayUnit="{v.display_unit}"')
        attrs += _bounds_attrs(v)
        if v.name in ("q", "qdot"):
            lines.append(f'    <{tag[v.type]} {" ".join(attrs)}>\n      <Dimension start="12"/>\n    </{tag[v.type]}>')
        else:
            lines.append(f'    <{tag[v.type]} {" ".join(attrs)}/>')
    outs = [v.vr for v in variables + arrays if v.causality == "output"]
    deps = "" if output_delay else str(VR_SPEED)
    outputs = "\n".join(f'    <Output valueReference="{vr}" dependencies="{deps}"/>' for vr in outs)
    initial = "\n".join(f'    <InitialUnknown valueReference="{vr}"/>' for vr in outs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="{MODEL_NAME}" instantiationToken="{token}"
  description={quoteattr(_description(True, output_delay))}
  generationTool="drake-gait fmu_build" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="{_identifier(3, output_delay)}" needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true" canBeInstantiatedOnlyOncePerProcess="false"
    canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false"
    providesAdjointDerivatives="false" providesPerElementDependencies="false" hasEventMode="false"
    providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false"
    providesEvaluateDiscreteStates="false"/>
{_common_elements(units, lines)}  <ModelStructure>
{outputs}
{initial}
  </ModelStructure>
</fmiModelDescription>
"""


def build_description_3(output_delay: bool = False) -> str:
    """One source file (the glue includes the rest); no library to link (gait_math.c replaces libm)."""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{_identifier(3, output_delay)}" description="C99, libc only (no libm)">
    <SourceFileSet language="C99" compilerOptions="-ffp-contract=off">
      <SourceFile name="{GLUE[3]}"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
"""


# ---------------------------------------------------------------------------------------------
# compiling
# ---------------------------------------------------------------------------------------------


def platform_names() -> tuple[str, str, str]:
    """``(FMI 2 platform, FMI 3 platform tuple, shared-library suffix)`` of this machine."""
    system = platform.system()
    machine = platform.machine().lower()
    arch = {"amd64": "x86_64", "x86_64": "x86_64", "arm64": "aarch64", "aarch64": "aarch64"}.get(machine, machine)
    if system == "Linux":
        return ("linux64" if sys.maxsize > 2**32 else "linux32"), f"{arch}-linux", ".so"
    if system == "Darwin":
        return "darwin64", f"{arch}-darwin", ".dylib"
    raise RuntimeError(f"building the FMU on {system} is not supported by this script (Linux or macOS with cc)")


def compiler() -> str:
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise RuntimeError(f"C compiler '{cc}' not found: install one (e.g. apt-get install gcc) or set $CC")
    return cc


def write_sources(dest: Path, fmi_version: int | None = None, output_delay: bool = False) -> list[Path]:
    """Copy the C sources, the generated parameter files, the FMI headers and their licence to ``dest``
    (``fmi_version`` None: both glue files and both header sets)."""
    dest.mkdir(parents=True, exist_ok=True)
    token = _token(output_delay)
    written = []
    for name, text in generated_c_sources(token, output_delay).items():
        (dest / name).write_text(text)
        written.append(dest / name)
    glue = {2: (GLUE[2],), 3: (GLUE[3],), None: (GLUE[2], GLUE[3])}
    for name in CORE_SOURCES[:3] + CORE_HEADERS[:2] + glue[fmi_version]:
        shutil.copy2(SRC_DIR / name, dest / name)
        written.append(dest / name)
    headers = {2: FMI2_HEADERS, 3: FMI3_HEADERS, None: FMI2_HEADERS + FMI3_HEADERS}[fmi_version]
    for name in headers + LICENSES:
        shutil.copy2(INCLUDE_DIR / name, dest / name)
        written.append(dest / name)
    return written


def _run(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"command failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stdout}{proc.stderr}")


def compile_shared(src: Path, sources: tuple[str, ...], out: Path, extra: tuple[str, ...] = ()) -> Path:
    # no -lm: gait_math.c replaces libm, so the library needs libc only, as does one an importer builds;
    # GNU ld's --no-undefined makes a forgotten dependency a build error (macOS's ld refuses undefined
    # symbols by default and does not know the flag)
    strict = ("-Wl,--no-undefined",) if platform.system() == "Linux" else ()
    cmd = [compiler(), *CFLAGS, *extra, "-shared", *strict, f"-I{src}", "-o", str(out),
           *(str(src / s) for s in sources)]
    _run(cmd)
    return out


def exported_symbols(lib: Path) -> list[str]:
    """Defined dynamic symbols of ``lib`` (``nm -D --defined-only``) that it defines itself (GNU ld also lists
    the symbol versions it references, e.g. ``GLIBC_2.2.5`` as an absolute ``A`` symbol; those are not its
    exports)."""
    nm = shutil.which("nm")
    if nm is None:
        raise RuntimeError("'nm' not found (binutils): cannot check the exported symbols")
    proc = subprocess.run([nm, "-D", "--defined-only", str(lib)], capture_output=True, text=True, check=True)
    return sorted(line.split()[-1] for line in proc.stdout.splitlines() if line.split()
                  and line.split()[-2] in "TtDdBbRrWwVvi")


def _check_exports(lib: Path, prefix: str) -> None:
    bad = [s for s in exported_symbols(lib) if not s.startswith(prefix)]
    if bad:
        raise RuntimeError(f"{lib.name} exports symbols other than {prefix}*: {', '.join(bad)}")


def _zip(fmu: Path, root: Path) -> None:
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zf:
        for f in sorted(root.rglob("*")):
            if f.is_file():
                zf.write(f, f.relative_to(root).as_posix())


def build_fmus(out_dir: Path, progress=None, output_delay: bool = False) -> list[Path]:
    """Compile and package ``QuadrupedGait.fmu`` (FMI 2.0 CS) and ``QuadrupedGait3.fmu`` (FMI 3.0 CS)
    into ``out_dir``; returns their paths. Progress goes to stderr (or to ``progress(msg)``).
    ``output_delay=True`` builds ``QuadrupedGaitDelayed.fmu`` / ``QuadrupedGait3Delayed.fmu`` instead: the
    outputs at t_k are sample k-1, and their ModelStructure declares no direct feedthrough."""
    say = progress or (lambda msg: print(msg, file=sys.stderr))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    plat2, plat3, suffix = platform_names()
    token = _token(output_delay)
    results = []
    with tempfile.TemporaryDirectory(prefix="drake-gait-fmu-") as tmp:
        for version, plat, md in ((2, plat2, model_description_2(token, output_delay)),
                                  (3, plat3, model_description_3(token, output_delay))):
            ident = _identifier(version, output_delay)
            root = Path(tmp) / f"fmi{version}"
            src = root / "sources"
            say(f"[fmu] FMI {version}.0: generating modelDescription.xml and gait_params.[ch] from parameter_specs()")
            write_sources(src, version, output_delay)
            (root / "modelDescription.xml").write_text(md)
            if version == 3:
                (src / "buildDescription.xml").write_text(build_description_3(output_delay))
            bindir = root / "binaries" / plat
            bindir.mkdir(parents=True)
            lib = bindir / f"{ident}{suffix}"
            say(f"[fmu] FMI {version}.0: compiling {lib.name} with {compiler()} ({' '.join(CFLAGS)})")
            compile_shared(src, (GLUE[version],), lib)
            _check_exports(lib, f"fmi{version}")
            fmu = out_dir / f"{ident}.fmu"
            _zip(fmu, root)
            say(f"[fmu] wrote {fmu}")
            results.append(fmu)
    return results


def cache_dir() -> Path:
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "drake-gait" / "fmu" / _token().strip("{}")


def cached_fmu(version: int = 2) -> Path:
    """The FMU for the current sources, built into the user cache on first use."""
    d = cache_dir()
    name = {2: MODEL_IDENTIFIER_2, 3: MODEL_IDENTIFIER_3}[version] + ".fmu"
    if not (d / name).is_file():
        d.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix="build-", dir=d.parent))
        try:
            build_fmus(tmp)
            d.mkdir(parents=True, exist_ok=True)
            for f in tmp.glob("*.fmu"):
                os.replace(f, d / f.name)  # atomic, so concurrent builders do not see half-written files
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return d / name
