"""The native FMU's speed: the C core alone, the FMU driven by fmpy, and a pythonfmu FMU of the Python core.

All three run the same kind of loop (set the speed, read the 39 Real and 4 Boolean outputs, step one
sample period) in one run, and the ratios are printed. Aims (issue 4): C core < 1 us/step; the C FMU
via fmpy >= 10x faster per step than the pythonfmu one. Prints numbers; asserts nothing.

    .venv/bin/python benchmarks/bench_fmu.py [--c-steps 2000000] [--fmu-steps 20000] [--py-steps 3000]
"""

from __future__ import annotations

import argparse
import ctypes
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from drake_gait.fmu_build import CFLAGS, FMU_DIR, build_fmus, compiler, write_sources
from drake_gait.systems.fmu_generator import GaitFmu

PYTHONFMU_SCRIPT = '''
"""The Python core as a pythonfmu FMI 2 slave, for comparison with the C FMU (same variable names)."""
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

from drake_gait.core import GAITS, JOINT_NAMES, LEGS, TrajectoryGenerator

NAMES = ([f"q_{j}" for j in JOINT_NAMES] + [f"qdot_{j}" for j in JOINT_NAMES] + [f"likelihood_{g}" for g in GAITS]
         + [f"offset_{leg}" for leg in LEGS] + [f"phi_{leg}" for leg in LEGS] + ["t_cycle", "duty"])


class QuadrupedGaitPy(Fmi2Slave):
    author = "drake-gait benchmark"
    description = "Python core behind pythonfmu"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.speed = 0.0
        self._gen = TrajectoryGenerator()
        self._y = [0.0] * len(NAMES)
        self._stance = [True] * 4
        self._refresh(self._gen.peek(0.0))
        self.register_variable(Real("speed", causality=Fmi2Causality.input))
        for i, name in enumerate(NAMES):
            self.register_variable(Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.discrete,
                                        getter=lambda i=i: self._y[i]))
        for i, leg in enumerate(LEGS):
            self.register_variable(Boolean(f"stance_{leg}", causality=Fmi2Causality.output,
                                           variability=Fmi2Variability.discrete, getter=lambda i=i: self._stance[i]))

    def _refresh(self, s):
        self._y = [*s.q, *s.qdot, *s.likelihoods, *s.offsets, *s.phases, s.t_cycle, s.duty]
        self._stance = [bool(x) for x in s.stance]

    def do_step(self, current_time, step_size):
        self._refresh(self._gen.step(self.speed))
        return True
'''


def bench_c_core(tmp: Path, steps: int) -> float:
    src = tmp / "csrc"
    write_sources(src, 2)
    exe = tmp / "bench_core"
    cmd = [compiler(), *[f for f in CFLAGS if f not in ("-fPIC", "-fvisibility=hidden")], f"-I{src}", "-o", str(exe),
           str(FMU_DIR / "harness" / "bench_core.c")]  # it #includes the model (all static), no libm
    subprocess.run(cmd, check=True)
    out = subprocess.run([str(exe), str(steps)], check=True, capture_output=True, text=True).stdout.split()
    return float(out[1])


def bench_loop(fmu: GaitFmu, steps: int) -> float:
    speeds = 4.5 * (np.arange(steps) % 20000) / 20000.0
    t0 = time.perf_counter()
    for k in range(steps):
        fmu.sample(k, speeds[k])
    return 1e6 * (time.perf_counter() - t0) / steps


def bench_loop_lean(fmu: GaitFmu, steps: int, raw: bool = False) -> float:
    """The same loop through fmpy's bound FMI functions with pre-allocated ctypes arrays: the per-step cost of
    the FMU itself plus one ctypes call per FMI function, without fmpy's per-call list conversions."""
    names = [n for n in fmu.vr if n.startswith(("q_", "qdot_", "likelihood_", "offset_", "phi_"))]
    reals = [fmu.vr[n] for n in names] + [fmu.vr["t_cycle"], fmu.vr["duty"]]
    bools = [fmu.vr[f"stance_{leg}"] for leg in ("lf", "lh", "rf", "rh")]
    dll, comp = fmu.slave.dll, fmu.slave.component
    if raw:  # a second handle on the same library, whose functions carry no argtypes to convert through
        dll, comp = ctypes.CDLL(dll._name), ctypes.c_void_p(comp)
    set_real, get_real, get_bool, do_step = dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2GetBoolean, dll.fmi2DoStep
    vr_speed = (ctypes.c_uint * 1)(fmu.vr["speed"])
    vr_real, out_real = (ctypes.c_uint * len(reals))(*reals), (ctypes.c_double * len(reals))()
    vr_bool, out_bool = (ctypes.c_uint * 4)(*bools), (ctypes.c_int * 4)()
    value = (ctypes.c_double * 1)()
    n_real = len(reals)
    speeds = 4.5 * (np.arange(steps) % 20000) / 20000.0
    k0 = 0  # called on a freshly reset instance
    T = fmu.sample_period
    one, four, n_real_c, T_c = ctypes.c_size_t(1), ctypes.c_size_t(4), ctypes.c_size_t(n_real), ctypes.c_double(T)
    t0 = time.perf_counter()
    for k in range(steps):
        value[0] = speeds[k]
        if raw:
            st = set_real(comp, vr_speed, one, value) | get_real(comp, vr_real, n_real_c, out_real)
            st |= get_bool(comp, vr_bool, four, out_bool) | do_step(comp, ctypes.c_double((k0 + k) * T), T_c, 1)
        else:
            st = set_real(comp, vr_speed, 1, value) | get_real(comp, vr_real, n_real, out_real)
            st |= get_bool(comp, vr_bool, 4, out_bool) | do_step(comp, (k0 + k) * T, T, 1)
        if st > 1:
            raise RuntimeError(f"FMI call failed at step {k}")
    return 1e6 * (time.perf_counter() - t0) / steps


def build_pythonfmu(tmp: Path) -> Path:
    tmp.mkdir(parents=True, exist_ok=True)
    script = tmp / "quadruped_gait_py.py"
    script.write_text(PYTHONFMU_SCRIPT)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(tmp)], check=True,
                   capture_output=True)
    return tmp / "QuadrupedGaitPy.fmu"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--c-steps", type=int, default=2_000_000)
    ap.add_argument("--fmu-steps", type=int, default=20_000)
    ap.add_argument("--py-steps", type=int, default=3_000)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory(prefix="bench-fmu-") as d:
        tmp = Path(d)
        c_us = bench_c_core(tmp, args.c_steps)
        print(f"C core (C harness, {args.c_steps} steps):        {c_us:9.3f} us/step")
        fmu_path = build_fmus(tmp / "fmu", progress=lambda msg: None)[0]
        fmu = GaitFmu(fmu_path)
        c_fmu_us = bench_loop(fmu, args.fmu_steps)
        fmu.reset()
        c_lean_us = bench_loop_lean(fmu, args.fmu_steps)
        fmu.reset()
        c_raw_us = bench_loop_lean(fmu, args.fmu_steps, raw=True)
        fmu.close()
        env_path = os.pathsep.join([str(Path(__file__).resolve().parent.parent), os.environ.get("PYTHONPATH", "")])
        os.environ["PYTHONPATH"] = env_path
        py_path = build_pythonfmu(tmp / "py")
        py = GaitFmu(py_path, params=None)
        py_us = bench_loop(py, args.py_steps)
        py.reset()
        py_lean_us = bench_loop_lean(py, args.py_steps)
        py.reset()
        py_raw_us = bench_loop_lean(py, args.py_steps, raw=True)
        py.close()
        cols = ("fmpy FMU2Slave API", "fmpy's bound functions", "plain ctypes")
        print(f"{'us per step':34s} {cols[0]:>20s} {cols[1]:>24s} {cols[2]:>14s}")
        print(f"{'C core in a C harness':34s} {c_us:20.3f}")
        print(f"{'C FMU':34s} {c_fmu_us:20.3f} {c_lean_us:24.3f} {c_raw_us:14.3f}")
        print(f"{'pythonfmu FMU of the Python core':34s} {py_us:20.3f} {py_lean_us:24.3f} {py_raw_us:14.3f}")
        print(f"C core < 1 us/step: {'yes' if c_us < 1.0 else 'no'};  pythonfmu / C FMU (aim >= 10x): "
              f"{py_us / c_fmu_us:.1f}x, {py_lean_us / c_lean_us:.1f}x, {py_raw_us / c_raw_us:.1f}x  "
              "(the host's per-call cost is in both FMUs' numbers)")


if __name__ == "__main__":
    main()
