"""The 3-D stack's closed-loop runs (issue 13): walk, trot, the 1.5 m/s / 0.5 rad/s turn and the paper ramp on the
free-floating 3-D model, through drake_gait.run.simulate (scenarios from drake_gait.control.build3d.loaded_3d) and
report.compute_metrics.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack3d/run.py [--only walk,trot,turn,ramp] [--duration S]
        [--set controller.gains.k_lateral=0.5 ...] [--tag NAME]

Prints per run: the fall (time, reason), distance, lateral drift / distance, heading change, contact agreement
per foot, the sagittal joints' RMS against the generator's references, achieved / commanded speed (overall and
per gait band) and the measured yaw rate; appends one JSON line per run to experiments/stack3d/results.jsonl.
(OPENBLAS_NUM_THREADS=1: the MPC's small matrices are slower with OpenBLAS's threads on two busy cores.)
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))

from drake_gait import report  # noqa: E402
from drake_gait.control.build3d import loaded_3d  # noqa: E402
from drake_gait.run import simulate  # noqa: E402

#: (name, profile, duration s or None for the profile's own, yaw rate rad/s)
RUNS = (
    ("walk", "constant:1.19", 8.0, 0.0),
    ("trot", "constant:2.69", 8.0, 0.0),
    ("turn", "constant:1.5", 8.0, 0.5),
    ("ramp", "paper-ramp", None, 0.0),
)
#: the yaw rate is measured after this, s (issue 13: "after the first 2 s")
TURN_SETTLE = 2.0


def measures(run, yaw_rate: float) -> dict:
    """The issue-13 numbers of one run (SI units, radians; degrees only where named)."""
    m = report.compute_metrics(run)
    tr = run.trunk
    x, y, yaw = tr[:, 0] - tr[0, 0], tr[:, 1] - tr[0, 1], np.unwrap(tr[:, 5])
    path = float(np.sum(np.hypot(np.diff(x), np.diff(y)))) if len(x) > 1 else 0.0
    late = run.t >= TURN_SETTLE
    rate = float(np.polyfit(run.t[late], yaw[late], 1)[0]) if late.sum() > 10 else math.nan
    span = run.t[-1] - run.t[0] if len(run.t) > 1 else math.nan
    bands = {g: (b["ratio"] if b else None) for g, b in m["mean_speed_mps"].items() if g != "overall"}
    orders = {g: (f["measured_order"] == f["expected_order"]) if f else None for g, f in m["footfalls"].items()}
    return {
        "fell": m["fell"], "fall_time_s": m["fall_time"], "fall_reason": m["fall_reason"],
        "simulated_s": m["simulated_s"], "distance_m": m["distance_m"], "path_m": path,
        # straight runs: the sideways offset from the start line over the distance along it
        "lateral_drift_ratio": abs(float(y[-1])) / abs(float(x[-1])) if yaw_rate == 0.0 and abs(x[-1]) > 0.05 else None,
        "heading_change_deg": math.degrees(float(yaw[-1] - yaw[0])),
        "max_abs_roll_rad": float(np.abs(tr[:, 3]).max()), "max_abs_pitch_rad": float(np.abs(tr[:, 4]).max()),
        "contact_agreement_per_foot": m["contact_agreement"]["per_foot"],
        "sagittal_joint_rms_rad": m["joint_rms_error_rad"]["overall"],
        "speed_ratio_overall": (path / span) / float(np.mean(run.command)) if np.mean(run.command) > 0 else None,
        "speed_ratio_per_band": bands, "footfall_order_matches_table2": orders,
        "yaw_rate_command": yaw_rate, "yaw_rate_measured": rate,
        "mpc_solves": run.extras["mpc_solves"], "mpc_failures": run.extras["mpc_failures"],
        "realtime_factor": m["realtime_factor"],
    }


def _fmt(name: str, r: dict) -> str:
    fall = f"fell at {r['fall_time_s']:.2f} s ({r['fall_reason']})" if r["fell"] else "no fall"
    agree = " ".join(f"{k} {v:.2f}" for k, v in r["contact_agreement_per_foot"].items())
    drift = "n/a" if r["lateral_drift_ratio"] is None else f"{100 * r['lateral_drift_ratio']:.1f} %"
    bands = ", ".join(f"{g} {v:.2f}" for g, v in r["speed_ratio_per_band"].items() if v is not None)
    return (f"[{name}] {fall}; simulated {r['simulated_s']:.2f} s; distance {r['distance_m']:.2f} m (path {r['path_m']:.2f} m); "
            f"lateral drift {drift}; heading change {r['heading_change_deg']:+.1f} deg; max |roll| {r['max_abs_roll_rad']:.2f}, "
            f"|pitch| {r['max_abs_pitch_rad']:.2f} rad\n    contact agreement {agree}; sagittal RMS {r['sagittal_joint_rms_rad']:.3f} rad; "
            f"speed achieved/commanded {r['speed_ratio_overall']:.2f} (bands: {bands or 'none'}); yaw rate {r['yaw_rate_measured']:+.3f} "
            f"rad/s (command {r['yaw_rate_command']:+.2f}); MPC solves {r['mpc_solves']} ({r['mpc_failures']} failed); "
            f"{r['realtime_factor']:.2f}x real time")


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="comma-separated run names (walk, trot, turn, ramp)")
    ap.add_argument("--duration", type=float, default=None, help="override every run's duration, s")
    ap.add_argument("--no-append", action="store_true", help="do not append to results.jsonl")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a dotted scenario key for every run (VALUE read as YAML), e.g. controller.gains.k_lateral=0.5")
    ap.add_argument("--tag", default="", help="a name for this variant in results.jsonl")
    args = ap.parse_args(argv)
    names = [n for n in args.only.split(",") if n] or [r[0] for r in RUNS]
    sets = {}
    for item in args.set:
        key, eq, text = item.partition("=")
        if not eq:
            ap.error(f"--set '{item}': must be KEY=VALUE")
        sets[key.strip()] = yaml.safe_load(text)
    unknown = set(names) - {r[0] for r in RUNS}
    if unknown:
        ap.error(f"--only: unknown run(s) {', '.join(sorted(unknown))}; choose from {', '.join(r[0] for r in RUNS)}")
    for name, profile, duration, yaw in RUNS:
        if name not in names:
            continue
        loaded = loaded_3d(profile, args.duration or duration, name=f"{name}_3d", overrides={"yaw_rate": yaw, **sets})
        gains = loaded.scenario.controller.gains
        run = simulate(loaded)
        r = measures(run, yaw)
        print((f"({args.tag}) " if args.tag else "") + _fmt(name, r), flush=True)
        if not args.no_append:
            line = {"run": name, "tag": args.tag, "sets": sets, "profile": profile, "duration_s": loaded.duration,
                    "commit": _commit(),
                    "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                    "gains": dataclasses.asdict(gains), **r}
            with open(HERE / "results.jsonl", "a") as fh:
                fh.write(json.dumps(line, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
