"""Offline study: how much must the generator's joint angles change for the feet to be ground-consistent?

For a speed profile, the generator's references (Table 3's legs) are retargeted kinematically
(``drake_gait.control.retarget``) and the deviation is reported per gait band: joint RMS (all 12
pooled, per joint), the body speed the stance feet imply against the command, and how far the
swing feet dip below the ground. Run:

    .venv/bin/python experiments/retarget/study.py [--stride 0.48] [--profile paper-ramp] [--smooth 3.0]

Results are appended to experiments/retarget/results.jsonl (one line per run, with its arguments).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from drake_gait.control.retarget import RetargetConfig, retarget_offline
from drake_gait.core import GaitParams, generate
from drake_gait.core.params import JOINT_NAMES
from drake_gait.core.profiles import parse_profile
from drake_gait.metrics import band_mask
from drake_gait.robots import table3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="paper-ramp")
    ap.add_argument("--stride", type=float, default=None, help="the generator's stance_stride, m (default: the paper's)")
    ap.add_argument("--smooth", type=float, default=None, help="body-trajectory corner frequency, Hz")
    ap.add_argument("--clearance", type=float, default=None, help="mid-swing clearance floor, m")
    ap.add_argument("--reach", type=float, default=None, help="stance targets within this fraction of the leg length")
    ap.add_argument("--dt", type=float, default=0.005)
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)
    params = GaitParams(sample_period=args.dt)
    if args.stride:
        params = params.replace(stance_stride=args.stride)
    prof = parse_profile(args.profile, None, params.body_length)
    t, v = prof.sample(params.sample_period)
    traj = generate(v, params)
    given = {"corner_frequency": args.smooth, "clearance": args.clearance, "reach": args.reach}
    cfg = RetargetConfig(**{k: v for k, v in given.items() if v is not None})
    out = retarget_offline(traj, table3(), cfg)
    dq = out.q - traj.q
    row = {"profile": args.profile, "stance_stride": params.stance_stride, "config": dataclasses.asdict(cfg),
           "overall_rms": float(np.sqrt(np.mean(dq ** 2)))}
    print(f"stance_stride {params.stance_stride} m, {cfg}: retarget - generator, "
          f"RMS over all joints {row['overall_rms']:.3f} rad")
    body_v = np.gradient(out.body_x, t)
    for gait, m in band_mask(traj.speed, params).items():
        if not m.any():
            continue
        rms = float(np.sqrt(np.mean(dq[m] ** 2)))
        per = np.sqrt(np.mean(dq[m] ** 2, axis=0))
        ratio = float(np.mean(body_v[m]) / np.mean(traj.command[m]))
        dip = float(np.min(out.swing_clearance[m]))
        row[gait] = {"rms": rms, "worst_joint": JOINT_NAMES[int(np.argmax(per))], "worst": float(per.max()),
                     "speed_ratio": ratio, "min_swing_clearance_m": dip,
                     "body_z_range_m": float(np.ptp(out.body_z[m])), "pitch_range_rad": float(np.ptp(out.body_pitch[m]))}
        print(f"  {gait:18s} RMS {rms:.3f} rad (worst {JOINT_NAMES[int(np.argmax(per))]} {per.max():.3f}), "
              f"body/command speed {ratio:.2f}, body z range {np.ptp(out.body_z[m]) * 100:.1f} cm, "
              f"pitch range {np.degrees(np.ptp(out.body_pitch[m])):.1f} deg, min swing clearance {dip * 1000:.0f} mm")
    if not args.no_write:
        with open(Path(__file__).with_name("results.jsonl"), "a") as fh:
            fh.write(json.dumps(row) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
