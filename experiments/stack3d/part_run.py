"""The first DURATION seconds of a scenario's own profile (``drake-gait run --duration`` would stretch a ramp to
it), with ``key=value`` overrides (values as JSON); writes OUT/metrics.json and OUT/logs.npz and prints a summary
with the trunk's largest roll, pitch and yaw per simulated second.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack3d/part_run.py SCENARIO DURATION OUT [key=value ...]
"""

import dataclasses
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def main(argv):
    from drake_gait.report import compute_metrics, write_report
    from drake_gait.run import simulate
    from drake_gait.scenario import load_scenario

    path, duration, out, *sets = argv
    ov = {"meshcat.record": False}
    for kv in sets:
        k, v = kv.split("=", 1)
        ov[k] = json.loads(v)
    loaded = dataclasses.replace(load_scenario(path, ov, "part_run"), duration=float(duration))
    result = simulate(loaded, progress=lambda line: print(line, flush=True), record=False)
    m = compute_metrics(result)
    Path(out).mkdir(parents=True, exist_ok=True)
    write_report(result, out)
    att = m.get("three_d", {}).get("attitude_rad", {})
    print(json.dumps({"fall": m["fall_time"], "reason": m["fall_reason"], "distance": m.get("distance_m"),
                      "joints": m["joint_rms_error_rad"]["overall"], "agreement": m["contact_agreement"]["per_foot"],
                      "speed": {b: round(v["ratio"], 3) for b, v in m["mean_speed_mps"].items()
                                if isinstance(v, dict) and v.get("ratio") is not None},
                      "attitude_max": {k: round(v["max_abs"], 3) for k, v in att.items()},
                      "three_d": {k: m["three_d"][k] for k in ("heading_change_rad", "lateral_drift", "mpc")}
                      if "three_d" in m else None}, default=float, indent=1))
    return result, m


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    main(sys.argv[1:])
