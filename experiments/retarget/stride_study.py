"""Stride study: which single eq-19 ``stance_stride`` L lets the retargeted body keep up with the command
(body / command speed >= 0.8, better 0.85, in every band of the paper ramp) at the least joint deviation?

    PYTHONPATH=. .venv/bin/python experiments/retarget/stride_study.py [--strides 0.30 0.35 0.40 0.45 0.48]

For each L the paper ramp (diagrams/paper_ramp.yaml, 20 s at the generator's 1 ms) is generated and
retargeted with the default RetargetConfig; per band it records the body/command speed ratio (mean
``body_xdot`` over the band against the mean command), the deviation RMS (all 12 joints), and the
consistency maxima (stance foot height, slip RMS and peak, lowest swing foot), measured on the result
(experiments/retarget/measure.py). Lines append to stride_study.jsonl beside this file; the table goes to
stdout (Markdown).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import measure

BANDS = ("walk", "trot", "canter", "transverse_gallop", "rotary_gallop")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strides", type=float, nargs="+", default=[0.30, 0.35, 0.40, 0.45, 0.48])
    ap.add_argument("--scenario", default="diagrams/paper_ramp.yaml")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for stride in args.strides:
        traj, p = measure.build(args.scenario, stride, None)
        row = {"scenario": args.scenario, **measure.measure(traj, p)}
        rows.append(row)
        if not args.no_write:
            with open(Path(__file__).with_name("stride_study.jsonl"), "a") as fh:
                fh.write(json.dumps(row) + "\n")
        print(f"L {stride}: cpu {row['cpu_s']:.1f} s", file=sys.stderr)
    print("| L (m) | overall RMS | " + " | ".join(f"{b} ratio / RMS" for b in BANDS) + " | worst min ratio | "
          "stance height max (mm) | slip RMS max / peak (m/s) | swing min (mm) |")
    print("|---" * (len(BANDS) + 6) + "|")
    for row in rows:
        bands = [row[b] for b in BANDS if b in row]
        cells = [f"{row[b]['speed_ratio']:.2f} / {row[b]['rms']:.3f}" if b in row else "-" for b in BANDS]
        print(f"| {row['stance_stride']:.2f} | {row['overall_rms']:.3f} | " + " | ".join(cells)
              + f" | {min(b['speed_ratio'] for b in bands):.2f} | {max(b['height_max'] for b in bands) * 1e3:.3f} | "
              f"{max(b['slip_rms_max'] for b in bands):.3f} / {max(b['slip_peak'] for b in bands):.3f} | "
              f"{min(b['swing_min'] for b in bands) * 1e3:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
