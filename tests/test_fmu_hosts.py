"""The FMU in hosts other than a fixed grid t = k*T: masters that accumulate t += h (an hour at 1 ms from a C
master, 60 s at 0.7 ms, fmpy's FMU2Slave), and binaries built from sources/ by others (prefixed static links,
FMI 2 + FMI 3 in one library, `fmpy compile`)."""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmu_fixtures as fx
import numpy as np
import pytest
from fmpy import simulate_fmu

from drake_gait.core import GaitParams, generate, paper_ramp
from drake_gait.fmu_build import FMU_DIR, exported_symbols, platform_names, write_sources

fmus, fmu2, fmu3, unzipped2 = fx.fmus, fx.fmu2, fx.fmu3, fx.unzipped2  # session fixtures
T = GaitParams().sample_period
CC = os.environ.get("CC", "cc")
FLAGS = ["-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Wpedantic", "-Wstrict-prototypes", "-Werror"]
HOUR_STEPS = 3_600_000  # one simulated hour at h = 1 ms
N_REAL, N_BOOL = 39, 4

needs_cc = pytest.mark.skipif(shutil.which(CC) is None, reason=f"no C compiler '{CC}'")


def _profile(t: np.ndarray) -> np.ndarray:
    """host_loop.c's input: 0 -> 4.5 m/s and back every 40 s (every gait, both transition directions)."""
    return 2.25 - 2.25 * np.cos(2.0 * np.pi * t / 40.0)


@pytest.fixture(scope="module")
def host_loop(tmp_path_factory):
    if shutil.which(CC) is None:
        pytest.skip(f"no C compiler '{CC}'")
    src = tmp_path_factory.mktemp("host_loop")
    write_sources(src, 2)
    exe = src / "host_loop"
    subprocess.run([CC, *FLAGS, f"-I{src}", "-o", str(exe), str(FMU_DIR / "harness" / "host_loop.c"),
                    str(src / "fmi2_functions.c"), "-lm"], check=True, capture_output=True, text=True)
    token = re.search(r'GAIT_INSTANTIATION_TOKEN "([^"]+)"', (src / "gait_params.h").read_text()).group(1)
    return exe, token


def _run_host(host_loop, h: float, steps: int, dump: Path, every: int) -> tuple[dict, np.ndarray]:
    exe, token = host_loop
    proc = subprocess.run([str(exe), token, repr(h), str(steps), str(dump), str(every)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    words = proc.stdout.split()
    res = {words[i]: float(words[i + 1]) for i in range(0, len(words), 2)}
    rows = np.fromfile(dump, dtype="<f8").reshape(-1, 2 + N_REAL + N_BOOL)
    return res, rows


def _core_rows(traj, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    reals = np.hstack([traj.q[idx], traj.qdot[idx], traj.likelihoods[idx], traj.offsets[idx], traj.phases[idx],
                       traj.t_cycle[idx, None], traj.duty[idx, None]])
    return reals, traj.stance[idx]


def _compare(fmu_reals: np.ndarray, fmu_stance: np.ndarray, core_reals: np.ndarray, core_stance: np.ndarray) -> float:
    fin = np.isfinite(core_reals)
    assert np.array_equal(np.isfinite(fmu_reals), fin)
    assert np.all(fmu_reals[~fin] == core_reals[~fin])
    err = float(np.max(np.abs(fmu_reals[fin] - core_reals[fin]))) if fin.any() else 0.0
    assert err <= fx.TOL, f"max |FMU - core| = {err:.3g}"
    assert np.array_equal(fmu_stance, core_stance)
    return err


def test_an_hour_of_accumulated_time_at_1ms_equals_counted_time_and_the_core(host_loop, tmp_path):
    """3.6 M steps of t += 1 ms (the round-off reaches 2.7e-4 T, 270 000 times the old 1e-9 T tolerance): every
    output at every point equals the instance driven with t = k h, and every 97th sample equals the core
    (stepped over the whole hour in chunks, state carried over)."""
    res, rows = _run_host(host_loop, 1e-3, HOUR_STEPS, tmp_path / "hour.bin", 97)
    assert res["steps"] == HOUR_STEPS
    assert res["drift_T"] > 1e-4  # the test does exercise accumulated round-off far beyond 1e-6 T
    assert res["first_mismatch"] == -1 and res["stance_mismatches"] == 0
    assert res["max_abs_diff"] <= fx.TOL  # measured: 0 (bit-identical)
    k = rows[:, 0].astype(np.int64)
    assert len(k) == HOUR_STEPS // 97 + 1
    u = _profile(np.arange(HOUR_STEPS + 1) * 1e-3)
    state, worst, chunk = None, 0.0, 200_000
    for start in range(0, HOUR_STEPS + 1, chunk):
        traj = generate(u[start:start + chunk], state=state)
        state = traj.final_state
        sel = (k >= start) & (k < start + len(traj))
        reals, stance = _core_rows(traj, k[sel] - start)
        worst = max(worst, _compare(rows[sel, 2:2 + N_REAL], rows[sel, 2 + N_REAL:] != 0.0, reals, stance))
    assert worst <= fx.TOL
    print(f"hour of t += 1 ms: drift {res['drift_T']:.3g} T, |accumulated - counted| = {res['max_abs_diff']:.3g}, "
          f"max |FMU - core| on {len(k)} samples = {worst:.3g}")


def test_60s_at_0_7ms_accumulated_follows_the_hold_rule(host_loop, tmp_path):
    """h = 0.7 ms, t += h, 60 s: sample k uses the input of the last communication point <= t_k and the
    outputs read at point j are sample floor(j h / T), on every point."""
    steps = 85_715  # 60.0005 s
    res, rows = _run_host(host_loop, 7e-4, steps, tmp_path / "07.bin", 1)
    assert res["first_mismatch"] == -1 and res["max_abs_diff"] <= fx.TOL
    j = rows[:, 0].astype(np.int64)
    assert np.array_equal(j, np.arange(steps + 1))
    n = (7 * steps) // 10 + 1
    k = np.arange(n)
    speeds = rows[(10 * k) // 7, 1]  # point j is at 0.7 j T: the last one at or before k T is floor(10 k / 7)
    traj = generate(speeds)
    reals, stance = _core_rows(traj, (7 * j) // 10)
    worst = _compare(rows[:, 2:2 + N_REAL], rows[:, 2 + N_REAL:] != 0.0, reals, stance)
    print(f"60 s of t += 0.7 ms: drift {res['drift_T']:.3g} T, max |FMU - hold rule core| on {len(j)} points = {worst:.3g}")


def test_fmpy_host_accumulating_time_equals_the_core(fmu2, unzipped2):
    """The issue's reproduction through fmpy's FMU2Slave: set speed, read, doStep(t, 1 ms), t += 1 ms, 12 s of a
    0 -> 4.5 m/s ramp (the old FMU slipped one sample from t = 7.982 s)."""
    n = 12_000
    u = np.linspace(0.0, 4.5, n)
    fmu = fx.make_fmu(fmu2, unzipped2)
    t, got_r, got_s = 0.0, [], []
    for v in u:
        fmu.set_speed(float(v))
        r, s = fmu.outputs()
        got_r.append(r)
        got_s.append(s)
        fmu.do_step(t, 1e-3)
        t += 1e-3
    assert abs(t - 12.0) > 1e-9 * T  # accumulated: not the grid value
    reals, stance = _core_rows(generate(u), np.arange(n))
    print(f"fmpy, 12 s of t += 1 ms: max |FMU - core| = {_compare(np.array(got_r), np.array(got_s), reals, stance):.3g}")


# ---- binaries built from sources/ by others ---------------------------------------------------------------


def _unpack(fmu: Path, dest: Path) -> Path:
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(dest)
    return dest


def _fmi_functions(fmu: Path, tmp: Path) -> set[str]:
    """The exports of the shipped binary (the full fmi2* / fmi3* function set)."""
    plat2, plat3, suffix = platform_names()
    with zipfile.ZipFile(fmu) as zf:
        lib = next(n for n in zf.namelist() if n.startswith("binaries/") and n.endswith(suffix))
        zf.extract(lib, tmp)
    return set(exported_symbols(tmp / lib))


@needs_cc
@pytest.mark.parametrize("version", [2, 3])
def test_prefixed_source_build_exports_only_prefixed_functions(fmus, tmp_path, version):
    """-DFMI2_FUNCTION_PREFIX=QuadrupedGait_ (FMI 3: QuadrupedGait3_), as a static link of source FMUs uses it:
    the library's only exports are the prefixed FMI functions (no -fvisibility=hidden: the model is static)."""
    fmu = fmus[version - 2]
    src = _unpack(fmu, tmp_path / "u") / "sources"
    prefix = {2: "QuadrupedGait_", 3: "QuadrupedGait3_"}[version]
    out = tmp_path / "prefixed.so"
    subprocess.run([CC, *FLAGS, "-fPIC", "-shared", f"-DFMI{version}_FUNCTION_PREFIX={prefix}", "-o", str(out),
                    str(src / f"fmi{version}_functions.c"), "-lm"], check=True, capture_output=True, text=True)
    syms = exported_symbols(out)
    assert syms and all(s.startswith(prefix + f"fmi{version}") for s in syms), syms
    assert {s[len(prefix):] for s in syms} == _fmi_functions(fmu, tmp_path)


@needs_cc
def test_two_prefixed_copies_and_fmi3_link_statically_into_one_program(fmus, tmp_path):
    """Two FMI 2 copies under different prefixes plus the FMI 3 sources, linked into one executable: no internal
    symbol collides (every model function and table is static), and each copy runs."""
    s2 = _unpack(fmus[0], tmp_path / "u2") / "sources"
    s3 = _unpack(fmus[1], tmp_path / "u3") / "sources"
    objs = []
    for name, src, define in (("a", s2 / "fmi2_functions.c", "-DFMI2_FUNCTION_PREFIX=A_"),
                              ("b", s2 / "fmi2_functions.c", "-DFMI2_FUNCTION_PREFIX=B_"),
                              ("c", s3 / "fmi3_functions.c", "-DFMI3_FUNCTION_PREFIX=C_")):
        obj = tmp_path / f"{name}.o"
        subprocess.run([CC, *FLAGS, define, "-c", "-o", str(obj), str(src)], check=True, capture_output=True, text=True)
        nm = subprocess.run(["nm", "--defined-only", "-g", str(obj)], check=True, capture_output=True, text=True)
        glob = [line.split()[-1] for line in nm.stdout.splitlines() if line.split()]
        assert glob and all(g.startswith(define.split("=")[1]) for g in glob), glob
        objs.append(str(obj))
    main = tmp_path / "main.c"
    main.write_text('#include <stdio.h>\nconst char *A_fmi2GetVersion(void);\nconst char *B_fmi2GetVersion(void);\n'
                    'const char *C_fmi3GetVersion(void);\n'
                    'int main(void) { printf("%s %s %s\\n", A_fmi2GetVersion(), B_fmi2GetVersion(), C_fmi3GetVersion());'
                    ' return 0; }\n')
    exe = tmp_path / "main"
    subprocess.run([CC, *FLAGS, "-o", str(exe), str(main), *objs, "-lm"], check=True, capture_output=True, text=True)
    assert subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split() == ["2.0", "2.0", "3.0"]


@needs_cc
def test_fmi2_and_fmi3_sources_link_into_one_library(fmus, tmp_path):
    """Every .c file of both FMUs' sources/ in one shared library (-Wl,--no-undefined): it exports exactly the
    FMI 2 and FMI 3 function sets, and serves as the binary of both FMUs with unchanged results."""
    u2 = _unpack(fmus[0], tmp_path / "u2")
    u3 = _unpack(fmus[1], tmp_path / "u3")
    both = tmp_path / "both.so"
    files = sorted(map(str, (u2 / "sources").glob("*.c"))) + sorted(map(str, (u3 / "sources").glob("*.c")))
    subprocess.run([CC, *FLAGS, "-fPIC", "-shared", "-fvisibility=hidden", "-Wl,--no-undefined", "-o", str(both),
                    *files, "-lm"], check=True, capture_output=True, text=True)
    assert set(exported_symbols(both)) == _fmi_functions(fmus[0], tmp_path / "x2") | _fmi_functions(fmus[1], tmp_path / "x3")
    plat2, plat3, suffix = platform_names()
    ramp = paper_ramp(6.0)
    t = np.linspace(0.0, ramp.duration, 61)
    sig = np.array(list(zip(t, ramp(t), strict=True)), dtype=[("time", np.float64), ("speed", np.float64)])
    for fmu, root, lib in ((fmus[0], u2, u2 / "binaries" / plat2 / f"QuadrupedGait{suffix}"),
                           (fmus[1], u3, u3 / "binaries" / plat3 / f"QuadrupedGait3{suffix}")):
        shutil.copy2(both, lib)
        kw = dict(start_time=0.0, stop_time=ramp.duration, output_interval=0.01, input=sig,
                  output=["q_lf_shoulder", "qdot_rh_knee", "likelihood_trot", "stance_lf"])
        ref, got = simulate_fmu(str(fmu), **kw), simulate_fmu(str(root), **kw)
        for name in kw["output"]:
            assert np.array_equal(ref[name], got[name]), name


@pytest.fixture(scope="module")
def bare_dlopen(tmp_path_factory):
    """A C host that loads a library with dlopen(RTLD_NOW | RTLD_LOCAL) and calls one `const char *f(void)`; it is
    linked without libm (checked), so a library that needs libm but does not record it fails to load here."""
    if shutil.which(CC) is None or shutil.which("readelf") is None:
        pytest.skip(f"needs a C compiler '{CC}' and readelf (ELF platforms)")
    d = tmp_path_factory.mktemp("bare_dlopen")
    (d / "load.c").write_text(
        "#include <dlfcn.h>\n#include <stdio.h>\n"
        "int main(int argc, char **argv) {\n"
        "    void *h; const char *(*f)(void);\n"
        "    if (argc != 3) return 2;\n"
        "    h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);\n"
        "    if (!h) { fprintf(stderr, \"%s\\n\", dlerror()); return 1; }\n"
        "    *(void **)&f = dlsym(h, argv[2]);\n"
        "    if (!f) { fprintf(stderr, \"%s\\n\", dlerror()); return 1; }\n"
        "    printf(\"%s\\n\", f());\n    return 0;\n}\n")
    exe = d / "load"
    subprocess.run([CC, "-std=c99", "-O1", "-o", str(exe), str(d / "load.c"), "-ldl"], check=True, capture_output=True)
    needed = subprocess.run(["readelf", "-d", str(exe)], capture_output=True, text=True, check=True).stdout
    assert "libm" not in needed
    return exe


@needs_cc
@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy compile needs cmake")
@pytest.mark.parametrize("version", [2, 3])
def test_binary_built_by_fmpy_compile_loads_with_rtld_now_and_simulates_identically(fmus, tmp_path, version, bare_dlopen):
    """`fmpy compile` (fmpy.build.build_platform_binary: CMake over the model description's source list, no
    link flags): the binary exports only the FMI functions, needs libc only, loads with dlopen(RTLD_NOW) in
    Python and in a C host that has no libm loaded (the old sources failed there: "undefined symbol: sincos"),
    and simulates as the shipped one, bit for bit."""
    from fmpy.build import build_platform_binary

    fmu = fmus[version - 2]
    root = _unpack(fmu, tmp_path / "u")
    shutil.rmtree(root / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(str(root.resolve()), build_dir=str(tmp_path / "build"))
    lib = next((root / "binaries").rglob("*" + platform_names()[2]))
    assert set(exported_symbols(lib)) == _fmi_functions(fmu, tmp_path / "x")
    handle = ctypes.CDLL(str(lib), mode=os.RTLD_NOW)
    assert getattr(handle, f"fmi{version}GetVersion")
    assert subprocess.run([str(bare_dlopen), str(lib), f"fmi{version}GetVersion"], capture_output=True, text=True,
                          check=True).stdout.strip() == f"{version}.0"
    ramp = paper_ramp(6.0)
    t = np.linspace(0.0, ramp.duration, 61)
    sig = np.array(list(zip(t, ramp(t), strict=True)), dtype=[("time", np.float64), ("speed", np.float64)])
    kw = dict(start_time=0.0, stop_time=ramp.duration, output_interval=0.005, input=sig,
              output=["q_lf_shoulder", "q_rh_knee", "qdot_lf_elbow", "phi_rf", "stance_rh"])
    ref, got = simulate_fmu(str(fmu), **kw), simulate_fmu(str(root), **kw)
    for name in kw["output"]:
        assert np.array_equal(ref[name], got[name]), name
