"""Core speed: offline generation of 1 hour at 1 kHz vs the stepping API, measured side by side.

Targets (issue: the gait generator core): offline >= 1 M samples/s and >= 50x the stepping loop
per sample; one step < 20 us (aim). Prints the numbers and the ratios; asserts nothing.

    .venv/bin/python benchmarks/bench_core.py [--hours 1.0] [--steps 20000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from drake_gait.core import GaitParams, TrajectoryGenerator, generate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0, help="offline run length")
    ap.add_argument("--steps", type=int, default=20000, help="stepping-API calls to time")
    args = ap.parse_args()
    p = GaitParams()
    n = int(round(args.hours * 3600.0 / p.sample_period))
    t = np.arange(n) * p.sample_period
    speeds = 2.25 + 2.25 * np.sin(2 * np.pi * t / 600.0)  # sweeps every gait band

    gen = TrajectoryGenerator(p)
    m = args.steps
    step_speeds = speeds[:m]
    t0 = time.perf_counter()
    for v in step_speeds:
        gen.step(v)
    step_s = (time.perf_counter() - t0) / m

    t0 = time.perf_counter()
    traj = generate(speeds, p)
    offline_s = time.perf_counter() - t0
    per_sample = offline_s / n

    print(f"offline: {n} samples x 12 joints in {offline_s:.2f} s = {n / offline_s / 1e6:.2f} M samples/s "
          f"(target >= 1.0)")
    print(f"stepping API: {step_s * 1e6:.1f} us per step over {m} steps (aim < 20 us)")
    print(f"ratio offline/stepping per sample: {step_s / per_sample:.0f}x faster (target >= 50x)")
    assert np.isfinite(traj.q).all()


if __name__ == "__main__":
    main()
