"""Random, partly illegal FMI 2 call sequences under AddressSanitizer and UBSan (fmu/harness/fuzz_fmi2.c)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess

import pytest

from drake_gait.fmu_build import FMU_DIR, write_sources


@pytest.fixture(scope="module", params=[False, True], ids=["feedthrough", "output_delay"])
def fuzzer(tmp_path_factory, request):
    """The fuzz harness over the default sources and over the Delayed build's (output_delay locked on)."""
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        pytest.skip(f"no C compiler '{cc}'")
    src = tmp_path_factory.mktemp("fuzz")
    write_sources(src, 2, output_delay=request.param)
    exe = src / "fuzz_fmi2"
    cmd = [cc, "-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
           "-fno-omit-frame-pointer", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter",
           f"-I{src}", "-o", str(exe), str(FMU_DIR / "harness" / "fuzz_fmi2.c"),
           str(src / "fmi2_functions.c")]  # the glue #includes the model; no libm (gait_math.c)
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 and "asan" in proc.stderr.lower() and "cannot find" in proc.stderr.lower():
        pytest.skip(f"this compiler has no sanitizer runtime: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    token = re.search(r'GAIT_INSTANTIATION_TOKEN "([^"]+)"', (src / "gait_params.h").read_text()).group(1)
    return exe, token


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_random_call_sequences_find_no_memory_error(fuzzer, seed):
    exe, token = fuzzer
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    proc = subprocess.run([str(exe), str(seed), "60000", token], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, f"fuzzer failed:\n{proc.stdout}\n{proc.stderr[-4000:]}"
    assert "ERROR: AddressSanitizer" not in proc.stderr and "runtime error" not in proc.stderr
    counts = dict(re.findall(r"(ok|warning|error) (\d+)", proc.stdout))
    # the sequences reach every outcome: valid steps, clamping warnings and refused calls
    assert int(counts["ok"]) > 5000 and int(counts["warning"]) > 0 and int(counts["error"]) > 5000
