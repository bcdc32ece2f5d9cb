"""Retargeting speed: CPU seconds per simulated second at the generator's 1 ms sample, one core.

Target (issue 12, retargeting): the 20 s paper ramp in <= ~60 s. Prints the numbers; asserts nothing.
Run with one BLAS thread, as the measurement is meant:

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_retarget.py [--stride 0.48] [--only ramp]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import drake_gait.scenario
from drake_gait.control.retarget import RetargetConfig, retarget_offline
from drake_gait.core.generator import generate
from drake_gait.robots import table3

CASES = {"walk": ("diagrams/walk.yaml", 4.0), "trot": ("diagrams/trot.yaml", 4.0), "ramp": ("diagrams/paper_ramp.yaml", None)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stride", type=float, default=0.48, help="the generator's stance_stride, m")
    ap.add_argument("--only", choices=sorted(CASES), default=None)
    args = ap.parse_args()
    spec = table3()
    for name, (path, duration) in CASES.items():
        if args.only and name != args.only:
            continue
        over = {"params.stance_stride": args.stride}
        if duration is not None:
            over["duration"] = duration
        loaded = drake_gait.scenario.load_scenario(path, over)
        p = loaded.gait_params
        _, v = loaded.profile.sample(p.sample_period, loaded.duration)
        traj = generate(v, p)
        span = float(traj.t[-1] - traj.t[0])
        t0 = time.process_time()
        rt = retarget_offline(traj, spec, RetargetConfig())
        cpu = time.process_time() - t0
        dev = float(np.sqrt(np.mean((rt.q - traj.q) ** 2)))
        print(f"{name:5s} {span:5.1f} s at {p.sample_period * 1e3:.0f} ms: {cpu:6.2f} s cpu, "
              f"{cpu / span:.3f} s per simulated s (deviation {dev:.3f} rad RMS)")


if __name__ == "__main__":
    main()
