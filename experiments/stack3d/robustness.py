"""A battery of perturbed 3-D runs for one set of stack gains (issue 13): the loop is chaotic (one run's fall time moves
by seconds with a small change anywhere), so gains are compared over several nearby runs, not one.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack3d/robustness.py --tag NAME [--set controller.gains.X=V ...]

Runs, each through drake_gait.run.simulate (scenarios from drake_gait.control.build3d.loaded_3d): the walk at 1.19 m/s
for 8 s at friction 1.0 and 0.8, the walk at 1.0 and 1.4 m/s for 8 s, the paper ramp (20 s) at friction 1.0 and
0.9, the 1.5 m/s / 0.5 rad/s turn for 8 s, the 2.69 m/s trot for 8 s, and push_3d.yaml's lateral push (1.5 m/s,
0.2 s at 2 s, 4 s) of +40 N and -40 N. Prints each run's fall time (or none), lateral
drift / distance, heading change and (the turn) the yaw rate after 2 s, and the battery's total time upright; appends
one JSON line to experiments/stack3d/robustness.jsonl.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import subprocess
import sys
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))

from drake_gait import report  # noqa: E402
from drake_gait.control.build3d import loaded_3d  # noqa: E402
from drake_gait.run import simulate  # noqa: E402

#: (name, profile, duration s or None for the profile's own, extra scenario keys)
BATTERY = (
    ("walk", "constant:1.19", 8.0, {}),
    ("walk_mu0.8", "constant:1.19", 8.0, {"plant.friction": 0.8}),
    ("walk_1.0", "constant:1.0", 8.0, {}),
    ("walk_1.4", "constant:1.4", 8.0, {}),
    ("ramp", "paper-ramp", None, {}),
    ("ramp_mu0.9", "paper-ramp", None, {"plant.friction": 0.9}),
    ("turn", "constant:1.5", 8.0, {"yaw_rate": 0.5}),
    ("trot", "constant:2.69", 8.0, {}),
    ("push+40", "constant:1.5", 4.0, {"push.start": 2.0, "push.force_y": 40.0}),
    ("push-40", "constant:1.5", 4.0, {"push.start": 2.0, "push.force_y": -40.0}),
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tag", required=True, help="a name for this set of gains")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a dotted scenario key (YAML value)")
    ap.add_argument("--only", default="", help="comma-separated battery names")
    args = ap.parse_args(argv)
    sets = {}
    for item in args.set:
        key, eq, text = item.partition("=")
        if not eq:
            ap.error(f"--set '{item}': must be KEY=VALUE")
        sets[key.strip()] = yaml.safe_load(text)
    only = [n for n in args.only.split(",") if n]
    rows = {}
    for name, profile, duration, extra in BATTERY:
        if only and name not in only:
            continue
        loaded = loaded_3d(profile, duration, name=name, overrides={**extra, **sets})
        run = simulate(loaded)
        m = report.compute_metrics(run)
        d3 = m["three_d"]
        rows[name] = {"fell": m["fell"], "upright_s": m["simulated_s"], "duration_s": loaded.duration,
                      "drift_ratio": d3["lateral_drift"]["ratio"], "heading_change_rad": d3["heading_change_rad"],
                      "yaw_rate_radps": d3["yaw_rate_radps"]["measured"], "distance_m": m["distance_m"],
                      "max_abs_roll_rad": d3["attitude_rad"]["roll"]["max_abs"]}
        r = rows[name]
        fall = f"fell at {r['upright_s']:.2f} s" if r["fell"] else f"no fall ({r['duration_s']:.0f} s)"
        print(f"({args.tag}) {name:11s} {fall:20s} distance {r['distance_m']:5.2f} m  drift {r['drift_ratio'] or math.nan:6.3f}  "
              f"heading {math.degrees(r['heading_change_rad']):+6.1f} deg  max|roll| {r['max_abs_roll_rad']:.2f}  "
              f"yaw rate {r['yaw_rate_radps'] if r['yaw_rate_radps'] is not None else math.nan:+.3f}", flush=True)
    upright = sum(r["upright_s"] for r in rows.values())
    total = sum(r["duration_s"] for r in rows.values())
    falls = sum(r["fell"] for r in rows.values())
    print(f"({args.tag}) upright {upright:.1f} of {total:.1f} s; {falls} of {len(rows)} runs fell", flush=True)
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True,
                                check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    with open(HERE / "robustness.jsonl", "a") as fh:
        fh.write(json.dumps({"tag": args.tag, "sets": sets, "commit": commit,
                             "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                             "upright_s": upright, "total_s": total, "falls": falls, "runs": rows}, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
