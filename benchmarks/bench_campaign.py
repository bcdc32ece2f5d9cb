"""What Dask costs a campaign: a 16-run campaign of 2 s runs with 1 and with 2 workers.

The campaign is diagrams/trot.yaml at four constant speeds and four frictions (16 variants, 2 s each, no
Meshcat), run by :func:`drake_gait.campaign.run_campaign` into a fresh folder on an embedded LocalCluster of
N single-threaded worker processes. Printed per N:

* the cluster's start-up time (LocalCluster and its worker processes), kept apart from the campaign's;
* the campaign's wall time (planning, submission, the runs, results.csv and index.html);
* the runs' own time: each task's time on its worker (loading the variant, ``run.simulate``, the metrics),
  and within it the simulation's ``AdvanceTo`` time;
* Dask's overhead per run, ``(campaign wall time x N - the runs' own time) / runs``: worker-seconds the runs
  did not use, per run (with N = 1 exactly "campaign wall time minus the runs' own time, per run").

and the speed-up of 2 workers over 1. On a machine whose cores other work shares, the ratio measures that work
too; the per-run overhead with one worker is the cleaner number.

    .venv/bin/python benchmarks/bench_campaign.py [--runs-duration 2.0]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from drake_gait.campaign import dask_client, run_campaign  # noqa: E402

GRID = {"profile": ["constant:1.0", "constant:1.6", "constant:2.2", "constant:2.69"],
        "plant.friction": [0.6, 0.7, 0.8, 1.0]}


def measure(workers: int, duration: float, tmp: Path) -> dict:
    spec = tmp / f"spec_{workers}.yaml"
    spec.write_text(yaml.safe_dump({"scenario": str(ROOT / "diagrams" / "trot.yaml"), "duration": duration,
                                    "grid": GRID}))
    start = time.perf_counter()
    with dask_client(workers=workers) as client:
        startup = time.perf_counter() - start
        res = run_campaign(spec, tmp / f"out_{workers}", progress=False, client=client)
    rows = res.rows
    assert res.ran == len(rows) == 16 and all(r["status"] == "ok" for r in rows), [r.get("error") for r in rows]
    task = sum(r["wall_time_s"] for r in rows)
    sim = sum(r["sim_wall_time_s"] for r in rows)
    return {"workers": workers, "startup": startup, "wall": res.wall_time, "task": task, "sim": sim,
            "overhead": (res.wall_time * workers - task) / len(rows), "runs": len(rows),
            "used": len({r["worker"] for r in rows})}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs-duration", type=float, default=2.0, help="simulated seconds per run")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        results = [measure(n, args.runs_duration, Path(d)) for n in (1, 2)]
    print(f"16-run campaign of {args.runs_duration:g} s trot runs (diagrams/trot.yaml, 4 speeds x 4 frictions)")
    print(f"{'workers':>8} {'start-up s':>11} {'campaign s':>11} {'runs own s':>11} {'AdvanceTo s':>12} "
          f"{'overhead s/run':>15} {'workers used':>13}")
    for r in results:
        print(f"{r['workers']:>8} {r['startup']:>11.2f} {r['wall']:>11.2f} {r['task']:>11.2f} {r['sim']:>12.2f} "
              f"{r['overhead']:>15.3f} {r['used']:>13}")
    one, two = results
    print(f"speed-up of 2 workers over 1: {one['wall'] / two['wall']:.2f}x (campaign wall time; with start-up "
          f"{(one['wall'] + one['startup']) / (two['wall'] + two['startup']):.2f}x)")
    print(f"the runs' own time, 2 workers / 1 worker: {two['task'] / one['task']:.2f} (above 1: the two runs at a "
          "time slow each other, shared cores or memory)")


if __name__ == "__main__":
    main()
