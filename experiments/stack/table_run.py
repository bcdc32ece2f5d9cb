"""A scenario through the product's ``receding.policy: table`` with the window table cached in a pickle, so that
variants of the loop (``table_gain``, a trust region on the correction) rerun in minutes instead of rebuilding the
table (525 windows, 15-35 minutes for the 20 s ramp). The cache is keyed by nothing: pass a new path when the plan,
the window problem or ``every`` change.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/table_run.py SCENARIO DURATION CACHE.pkl OUT_DIR \
        [key=value ...]

(``key=value``: scenario keys as ``drake-gait run --set``, values read as JSON; ``controller.receding.policy`` is
set to ``table`` and ``lift_resolve`` to 0.) Writes OUT_DIR/metrics.json and prints the run's summary, per band
the joints, agreement and speed, and the corrections' sizes.
"""

import dataclasses
import json
import os
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def cached_table(cache: str):
    """Patch :func:`drake_gait.control.window_table.window_table` to load from / save to ``cache``."""
    from drake_gait.control import window_table as wt

    build = wt.window_table

    def load_or_build(*args, **kwargs):
        if os.path.exists(cache):
            with open(cache, "rb") as fh:
                return pickle.load(fh)
        table = build(*args, **kwargs)
        with open(cache, "wb") as fh:
            pickle.dump(table, fh)
        return table

    wt.window_table = load_or_build


LOG = []


def log_corrections():
    """Record, at every table window, the knot, the state's distance from the plan's (x - x0) and the correction."""
    from drake_gait.control import window_table as wt

    evaluate = wt.WindowTable.window

    def window(self, knot, x, gain):
        w = evaluate(self, knot, x, gain)
        i = self.entry(knot)
        LOG.append((knot, np.asarray(x, dtype=float) - self.x0[i], w[1] - self.w[i][1]))
        return w

    wt.WindowTable.window = window


def print_log(h: float, nq: int = 15) -> None:
    """Per simulated second: the largest base x, z, pitch offsets from the plan's state, the joints' RMS offset,
    and the largest joint and torque corrections of the step."""
    if not LOG:
        return
    knots = np.array([k for k, _, _ in LOG])
    dx = np.array([d for _, d, _ in LOG])
    dw = np.array([c for _, _, c in LOG])
    big = np.abs(dw[:, 3:nq]).max(axis=1)
    print(f"{len(LOG)} table windows; the joints' correction above 0.1 / 0.2 / 0.3 / 0.5 rad in "
          f"{(big > 0.1).sum()} / {(big > 0.2).sum()} / {(big > 0.3).sum()} / {(big > 0.5).sum()} of them (with "
          f"table_trust, those above it are solved instead)")
    for sec in range(int(knots.max() * h) + 1):
        sel = (knots * h >= sec) & (knots * h < sec + 1)
        if not sel.any():
            continue
        d, c = dx[sel], dw[sel]
        print(f"{sec:2d}-{sec + 1:2d} s: base x {np.abs(d[:, 0]).max():6.3f} z {np.abs(d[:, 1]).max():6.3f} pitch "
              f"{np.abs(d[:, 2]).max():6.3f}  joints RMS {np.sqrt((d[:, 3:nq] ** 2).mean(axis=1)).max():6.3f}  vx "
              f"{np.abs(d[:, nq]).max():5.2f} vz {np.abs(d[:, nq + 1]).max():5.2f} pitch rate {np.abs(d[:, nq + 2]).max():5.2f}"
              f"  | correction: joints {np.abs(c[:, 3:nq]).max():6.3f} rad, torques {np.abs(c[:, 2 * nq:2 * nq + 12]).max():7.1f}"
              f" N m, forces {np.abs(c[:, 2 * nq + 12:]).max():7.1f} N")


def summary(m: dict) -> dict:
    bands = m["joint_rms_error_rad"].get("per_band", {})
    agree = m["contact_agreement"].get("per_band", {})
    return {"fall": m["fall_time"], "distance": m.get("distance_m"),
            "joints": m["joint_rms_error_rad"]["overall"],
            "joints_per_band": {b: round(v, 3) if isinstance(v, float) else v for b, v in bands.items()},
            "agreement": m["contact_agreement"]["per_foot"],
            "lowest_foot_per_band": {b: round(min(v["per_foot"].values()), 3) for b, v in agree.items() if v},
            "speed_ratio": {b: round(v["ratio"], 3) for b, v in m["mean_speed_mps"].items()
                            if isinstance(v, dict) and v.get("ratio") is not None}}


def simulate_with(path, duration, overrides: dict, sets, source: str):
    """Simulate ``path`` for ``duration`` s without Meshcat and ``lift_resolve`` 0, with ``overrides`` and the
    ``key=value`` strings ``sets`` (values as JSON): (the run, its metrics, the wall time of the whole run, s)."""
    from drake_gait.report import compute_metrics
    from drake_gait.run import simulate
    from drake_gait.scenario import load_scenario

    ov = {"meshcat.record": False, "controller.receding.lift_resolve": 0.0, **overrides}
    for kv in sets:
        k, v = kv.split("=", 1)
        ov[k] = json.loads(v)
    loaded = dataclasses.replace(load_scenario(path, ov, source), duration=float(duration))
    t0 = time.perf_counter()
    result = simulate(loaded, record=False)
    return result, compute_metrics(result), time.perf_counter() - t0


def main(argv, patch: bool = True):
    path, duration, cache, out, *sets = argv
    if patch:
        cached_table(cache)
    if os.environ.get("TABLE_LOG"):
        log_corrections()
    result, m, total = simulate_with(path, duration, {"controller.receding.policy": "table"}, sets, "table_run")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "metrics.json"), "w") as fh:
        json.dump(m, fh, default=float, indent=1)
    s = summary(m)
    s.update(advance_wall_s=round(result.wall_time, 1), outside_s=round(total - result.wall_time, 1),
             realtime_factor=round(result.realtime_factor, 3), sets=sets)
    print(json.dumps(s, indent=1, default=float))
    print_log(0.02)
    return result, m


if __name__ == "__main__":
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    main(sys.argv[1:])
