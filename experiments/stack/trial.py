"""Closed-loop trial of the sagittal stack (drake_gait.control.stack) on a scenario, with overrides.

    .venv/bin/python experiments/stack/trial.py diagrams/walk.yaml --duration 4 --set params.stance_stride=0.48

The scenario's controller is replaced by ``!Stack`` (its fields by ``--set controller.gains.…``). Prints the
report's fidelity numbers and appends them to experiments/stack/trials.jsonl.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from drake_gait.report import compute_metrics
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--profile", default=None)
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE scenario override (YAML value)")
    ap.add_argument("--tag", default="")
    args = ap.parse_args(argv)
    overrides = {"meshcat.record": False, "controller": {"_tag": "!Stack"}}
    if args.duration:
        overrides["duration"] = args.duration
    if args.profile:
        overrides["profile"] = args.profile
    for item in args.set:
        k, v = item.split("=", 1)
        overrides[k] = yaml.safe_load(v)
    loaded = load_scenario(args.scenario, overrides)
    t0 = time.perf_counter()
    run = simulate(loaded, progress=lambda m: print(m, file=sys.stderr, flush=True))
    wall = time.perf_counter() - t0
    m = compute_metrics(run)
    from drake_gait.model import QUADRUPED_JOINT_MAP
    q_rt = QUADRUPED_JOINT_MAP.to_paper(run.desired_state[:, :12])
    dev = float(np.sqrt(np.mean((q_rt - run.q_desired) ** 2)))
    track = float(np.sqrt(np.mean((run.q_measured - q_rt) ** 2)))
    x = run.column("x")
    speed = float((x[-1] - x[0]) / max(run.t[-1] - run.t[0], 1e-9))
    row = {"scenario": args.scenario, "tag": args.tag, "overrides": {k: str(v) for k, v in overrides.items()},
           "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip(),
           "fell": m["fell"], "fall": m.get("fall_time_s", m.get("fall_time")), "retarget_vs_generator": dev,
           "tracking_vs_retarget": track, "measured_vs_generator": m["joint_rms_error_rad"]["overall"],
           "agreement": m["contact_agreement"],
           "down_in_stance": [float(np.mean(run.contact[run.stance[:, i] > 0.5, i] > 0.5)) for i in range(4)],
           "down_in_swing": [float(np.mean(run.contact[run.stance[:, i] < 0.5, i] > 0.5)) for i in range(4)],
           "pitch_range": [float(run.column("pitch").min()), float(run.column("pitch").max())],
           "z_range": [float(run.column("z").min()), float(run.column("z").max())],
           "mean_speed": speed, "command_mean": float(np.mean(run.command)), "wall_s": wall,
           "per_band": m["joint_rms_error_rad"].get("per_band")}
    plan = run.diagram.GetSubsystemByName("stack").plan
    k = np.minimum(np.round(run.t / plan.dt).astype(int), len(plan.q) - 1)
    row["trunk_minus_plan"] = {  # measured - plan, mean and RMS: x, z, pitch (nose up)
        "x": [float(np.mean(run.column("x") - plan.trunk[k, 0])), float(run.column("x")[-1] - plan.trunk[k[-1], 0])],
        "z": [float(np.mean(run.column("z") - plan.trunk[k, 1])), float(np.sqrt(np.mean((run.column("z") - plan.trunk[k, 1]) ** 2)))],
        "pitch": [float(np.mean(-run.column("pitch") - plan.trunk[k, 2])),
                  float(np.sqrt(np.mean((-run.column("pitch") - plan.trunk[k, 2]) ** 2)))]}
    st = run.stance > 0.5
    row["stance_foot_height_mm"] = [float(1e3 * np.median(run.foot_height[st[:, i], i])) for i in range(4)]
    row["tracking_per_leg"] = [float(np.sqrt(np.mean((run.q_measured - q_rt)[:, 3 * i:3 * i + 3] ** 2))) for i in range(4)]
    print(json.dumps(row, indent=1, default=str))
    with open(Path(__file__).with_name("trials.jsonl"), "a") as fh:
        fh.write(json.dumps(row, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
