"""Measure one retargeting run: wall time, ground consistency per stance, deviation per gait band.

    PYTHONPATH=. .venv/bin/python experiments/retarget/measure.py diagrams/walk.yaml --stride 0.48 --duration 4

Prints one table; with ``--out FILE`` appends the numbers as one JSON line. Consistency is measured on
the result's own fields (``q``, ``body_*``) with the exact pitch rotation
(:func:`drake_gait.control.retarget.consistency`), so it does not trust the retargeting's internals.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import drake_gait.scenario
from drake_gait.control import retarget as rtm
from drake_gait.core.generator import generate
from drake_gait.metrics import band_mask
from drake_gait.robots import table3


def build(path: str, stride: float | None, duration: float | None):
    over = {}
    if stride is not None:
        over["params.stance_stride"] = stride
    if duration is not None:
        over["duration"] = duration
    loaded = drake_gait.scenario.load_scenario(path, over)
    p = loaded.gait_params
    t, v = loaded.profile.sample(p.sample_period, loaded.duration)
    return generate(v, p), p


def measure(traj, p, cfg=None, skip: float = 0.5) -> dict:
    spec = table3()
    t0 = time.process_time()
    rt = rtm.retarget_offline(traj, spec, cfg)
    cpu = time.process_time() - t0
    c = rtm.consistency(rt, traj, spec)
    t = np.asarray(traj.t)
    keep = t >= t[0] + skip  # past the start's first stride
    dq = rt.q - traj.q
    row = {"duration": float(t[-1] - t[0]), "cpu_s": cpu, "cpu_per_sim_s": cpu / float(t[-1] - t[0]),
           "stance_stride": p.stance_stride, "overall_rms": float(np.sqrt(np.mean(dq[keep] ** 2)))}
    vx = np.gradient(rt.body_x, t)
    for gait, m in band_mask(traj.speed, p).items():
        m = m & keep
        if m.sum() < 50:
            continue
        s = c.select(m)
        row[gait] = {"rms": float(np.sqrt(np.mean(dq[m] ** 2))),
                     "worst_joint_rms": float(np.sqrt(np.mean(dq[m] ** 2, axis=0)).max()),
                     "speed_ratio": float(np.mean(vx[m]) / np.mean(traj.command[m])), **s}
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--stride", type=float, default=None)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    traj, p = build(args.scenario, args.stride, args.duration)
    row = {"scenario": args.scenario, **measure(traj, p)}
    print(f"{args.scenario}: stride {p.stance_stride} m, {row['duration']:.1f} s, cpu {row['cpu_s']:.1f} s "
          f"({row['cpu_per_sim_s']:.2f} s per simulated s), deviation {row['overall_rms']:.3f} rad RMS")
    print(f"{'band':18s} {'rms':>6s} {'ratio':>6s} {'h max mm':>9s} {'slip rms':>9s} {'slip pk':>8s} "
          f"{'sw min mm':>9s} {'mid min mm':>10s}")
    for g, b in row.items():
        if isinstance(b, dict):
            print(f"{g:18s} {b['rms']:6.3f} {b['speed_ratio']:6.2f} {b['height_max'] * 1e3:9.2f} "
                  f"{b['slip_rms_max']:9.3f} {b['slip_peak']:8.3f} {b['swing_min'] * 1e3:9.2f} "
                  f"{b['midswing_min'] * 1e3:10.2f}")
    if args.out:
        with open(args.out, "a") as fh:
            fh.write(json.dumps(row) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
