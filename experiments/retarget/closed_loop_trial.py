"""Closed-loop trial: the retargeted references (offline, drake_gait.control.retarget) through eq 27's PD.

The generator's run is computed offline for the scenario's profile, retargeted for Table 3's robot
and played back as the plant's desired state; ``q_desired`` (what the report compares the measured
joints with) stays the *generator's*, so the metrics below are fidelity to the generator. Run:

    .venv/bin/python experiments/retarget/closed_loop_trial.py diagrams/walk.yaml --stride 0.48 --duration 4

Each run's summary is appended to experiments/retarget/trials.jsonl.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_gait.control.retarget import RetargetConfig, retarget_offline
from drake_gait.core.generator import generate
from drake_gait.model import QUADRUPED_JOINT_MAP
from drake_gait.report import compute_metrics
from drake_gait.robots import table3
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario


def playback(traj, q, qdot):
    """A diagram with the GaitGenerator's logged ports: ``desired_state`` from (q, qdot), the rest the generator's."""
    b = DiagramBuilder()
    t = np.asarray(traj.t)
    ds = QUADRUPED_JOINT_MAP.desired_state(q, qdot)
    ports = {
        "desired_state": PiecewisePolynomial.FirstOrderHold(t, ds.T),
        "q_desired": PiecewisePolynomial.FirstOrderHold(t, np.asarray(traj.q).T),
        "gait_likelihoods": PiecewisePolynomial.FirstOrderHold(t, np.asarray(traj.likelihoods).T),
        "stance": PiecewisePolynomial.ZeroOrderHold(t, np.asarray(traj.stance, dtype=float).T),
    }
    for name, pp in ports.items():
        src = b.AddSystem(TrajectorySource(pp))
        src.set_name(name)
        b.ExportOutput(src.get_output_port(), name)
    d = b.Build()
    d.set_name("retargeted_playback")
    return d


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--stride", type=float, default=None)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--profile", default=None)
    ap.add_argument("--smooth", type=float, default=None)
    ap.add_argument("--clearance", type=float, default=None)
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE scenario override (YAML value)")
    ap.add_argument("--generator-refs", action="store_true", help="play back the generator's own references (control)")
    args = ap.parse_args(argv)
    import yaml

    overrides = {"meshcat.record": False}
    if args.stride:
        overrides["params.stance_stride"] = args.stride
    if args.duration:
        overrides["duration"] = args.duration
    if args.profile:
        overrides["profile"] = args.profile
    for item in args.set:
        k, v = item.split("=", 1)
        overrides[k] = yaml.safe_load(v)
    loaded = load_scenario(args.scenario, overrides)
    p = loaded.gait_params
    t, v = loaded.profile.sample(p.sample_period, loaded.duration)
    traj = generate(v, p)
    given = {"corner_frequency": args.smooth, "clearance": args.clearance}
    cfg = RetargetConfig(**{k: x for k, x in given.items() if x is not None})
    if args.generator_refs:
        q, qdot, dev = traj.q, traj.qdot, 0.0
    else:
        rt = retarget_offline(traj, table3(), cfg)
        q, qdot = rt.q, rt.qdot
        dev = float(np.sqrt(np.mean((q - traj.q) ** 2)))
    run = simulate(loaded, generator=playback(traj, q, qdot))
    m = compute_metrics(run)
    n = len(run.t)
    kept = np.interp(run.t, traj.t, np.arange(len(traj.t))).astype(int)
    track = float(np.sqrt(np.mean((run.q_measured - q[kept]) ** 2)))
    row = {"scenario": args.scenario, "overrides": {k: str(x) for k, x in overrides.items()}, "config": dataclasses.asdict(cfg),
           "generator_refs": args.generator_refs, "fell": m["fell"], "fall_time": m.get("fall_time_s", m.get("fall_time")),
           "retarget_dev_rad": dev, "tracking_rms_rad": track, "joint_rms_vs_generator": m["joint_rms_error_rad"]["overall"],
           "per_band_rms": m["joint_rms_error_rad"].get("per_band"), "agreement": m["contact_agreement"],
           "speed": m.get("speed_per_band") or m.get("bands"), "samples": n}
    print(json.dumps({k: row[k] for k in ("fell", "fall_time", "retarget_dev_rad", "tracking_rms_rad", "joint_rms_vs_generator")}))
    print("agreement", {k: (round(x, 3) if isinstance(x, float) else x) for k, x in m["contact_agreement"].items()
                        if not isinstance(x, dict)})
    for key in ("bands", "per_band"):
        if key in m:
            print(key, json.dumps(m[key])[:1500])
    with open(Path(__file__).with_name("trials.jsonl"), "a") as fh:
        fh.write(json.dumps(row, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
