"""The 3-D closed loop's cost beside the planar stack's (issue 13, "Speed"): the paper ramp on the free-floating 3-D
robot with the 3-D stack (diagrams/paper_ramp_3d.yaml) and on the planar base with the whole-body torque mode and
its stride plan (diagrams/paper_ramp_whole_body.yaml), each simulated over the same first span of the ramp through
drake_gait.run.simulate (no Meshcat), alternately in this one process, so both see the same machine load.

Prints each run's simulated time, wall time in AdvanceTo and real-time factor, and the ratio of the 3-D loop's
wall time to the planar stack's over the same simulated time (issue 13's target: at most 2). A run that falls
ends early: its wall time is then scaled to the common span by its own real-time factor, and that is said.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_3d.py [--duration 8] [--repeat 1]

(OPENBLAS_NUM_THREADS=1: the MPC's small matrices are slower with OpenBLAS's threads on a busy machine; the
benchmark sets it itself when it is not set, before numpy loads.)
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from drake_gait.run import simulate  # noqa: E402
from drake_gait.scenario import load_scenario  # noqa: E402

RUNS = (("3-D stack, free base", ROOT / "diagrams" / "paper_ramp_3d.yaml"),
        ("planar whole-body stack", ROOT / "diagrams" / "paper_ramp_whole_body.yaml"))
#: issue 13: the 3-D closed loop may cost at most this multiple of the planar stack's wall time
TARGET = 2.0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=8.0,
                    help="simulated span of the 20 s ramp, s (its first part; the 3-D ramp falls at ~11.4 s)")
    ap.add_argument("--repeat", type=int, default=1, help="alternate the pair this many times (the median is printed)")
    args = ap.parse_args(argv)
    if not (0.0 < args.duration <= 20.0) or args.repeat < 1:
        ap.error(f"--duration {args.duration} must be in (0, 20] s and --repeat {args.repeat} >= 1")
    walls: dict[str, list[float]] = {name: [] for name, _ in RUNS}
    for k in range(args.repeat):
        for name, path in RUNS:
            loaded = load_scenario(path)
            run = simulate(dataclasses.replace(loaded, duration=args.duration), record=False)
            rtf = run.realtime_factor
            # a fall ends the run early: the wall time the span would take at this run's real-time factor
            wall = args.duration / rtf
            note = f", fell at {run.fall.time:.2f} s: wall scaled to {args.duration:g} s" if run.fall.fallen else ""
            print(f"[{k + 1}/{args.repeat}] {name:26s} ({path.name}): simulated {run.sim_time:6.2f} s in "
                  f"{run.wall_time:6.1f} s wall, {rtf:5.2f}x real time{note}", flush=True)
            walls[name].append(wall)
    (n3, _), (n2, _) = RUNS
    w3, w2 = statistics.median(walls[n3]), statistics.median(walls[n2])
    ratio = w3 / w2
    print(f"over the first {args.duration:g} s of the paper ramp: {n3} {args.duration / w3:.2f}x real time, {n2} "
          f"{args.duration / w2:.2f}x real time")
    print(f"wall time 3-D / planar = {ratio:.2f} (issue 13's target: <= {TARGET:g}; "
          f"{'met' if ratio <= TARGET else 'NOT met'} here)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
