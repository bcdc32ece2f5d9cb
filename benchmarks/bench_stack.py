"""The stack's closed loop beside the paper-faithful one (issue 12, "Speed"): the paper ramp through the sagittal
locomotion stack (diagrams/paper_ramp_stack.yaml) and through the paper's closed loop (diagrams/paper_ramp.yaml,
eq 27's PD in the plant), each simulated over the same span of the ramp through drake_gait.run.simulate (no
Meshcat), alternately in this one process, so both see the same machine load.

Prints each run's simulated time, wall time in AdvanceTo, real-time factor and the time spent outside AdvanceTo
(building the diagram and posing the robot; for the stack that is mostly its offline retargeting and reference
plan, :func:`drake_gait.control.stack.reference_plan`, over the whole profile plus a second). Two ratios of the
stack's wall time to the paper-faithful loop's over the same simulated time:

* the closed loop, AdvanceTo only (the real-time factors' ratio, what ``make report`` prints): issue 12's target,
  at most 1.5, is checked on this one ("the stack's closed loop over the ramp");
* the whole run, plan building included (printed beside it, against the same 1.5 for information).

A run that falls ends early: its AdvanceTo wall time is then scaled to the common span by its own real-time
factor, and that is said (the stack's plan is built for the whole span either way).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_stack.py [--duration 20] [--repeat 1]

(OPENBLAS_NUM_THREADS=1: the MPC's small matrices are slower with OpenBLAS's threads on a busy machine, and the
threads change the rounding, which the chaotic loops amplify; the benchmark sets it itself when it is not set,
before numpy loads.)
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from drake_gait.run import simulate  # noqa: E402
from drake_gait.scenario import load_scenario  # noqa: E402

RUNS = (("stack", ROOT / "diagrams" / "paper_ramp_stack.yaml"),
        ("paper-faithful loop", ROOT / "diagrams" / "paper_ramp.yaml"))
#: issue 12: the stack's closed loop may cost at most this multiple of the paper-faithful loop's wall time
TARGET = 1.5


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="simulated span of the 20 s ramp, s (its first part)")
    ap.add_argument("--repeat", type=int, default=1, help="alternate the pair this many times (the median is printed)")
    args = ap.parse_args(argv)
    if not (0.0 < args.duration <= 20.0) or args.repeat < 1:
        ap.error(f"--duration {args.duration} must be in (0, 20] s and --repeat {args.repeat} >= 1")
    loop_walls: dict[str, list[float]] = {name: [] for name, _ in RUNS}
    outside: dict[str, list[float]] = {name: [] for name, _ in RUNS}
    for k in range(args.repeat):
        for name, path in RUNS:
            loaded = dataclasses.replace(load_scenario(path), duration=args.duration)
            start = time.perf_counter()
            run = simulate(loaded, record=False)
            total = time.perf_counter() - start
            rtf = run.realtime_factor
            # a fall ends the run early: the wall time the span would take at this run's real-time factor
            wall = args.duration / rtf
            note = f", fell at {run.fall.time:.2f} s: wall scaled to {args.duration:g} s" if run.fall.fallen else ""
            print(f"[{k + 1}/{args.repeat}] {name:20s} ({path.name}): simulated {run.sim_time:6.2f} s in "
                  f"{run.wall_time:6.1f} s wall in AdvanceTo, {rtf:5.2f}x real time; outside AdvanceTo (build, "
                  f"plan, pose) {total - run.wall_time:5.1f} s{note}", flush=True)
            loop_walls[name].append(wall)
            outside[name].append(total - run.wall_time)
    (ns, _), (npf, _) = RUNS
    ws, wp = statistics.median(loop_walls[ns]), statistics.median(loop_walls[npf])
    bs, bp = statistics.median(outside[ns]), statistics.median(outside[npf])
    ratio, ratio_total = ws / wp, (ws + bs) / (wp + bp)
    print(f"over the first {args.duration:g} s of the paper ramp: {ns} {args.duration / ws:.2f}x real time, {npf} "
          f"{args.duration / wp:.2f}x real time (AdvanceTo)")
    print(f"closed loop (AdvanceTo) wall time stack / paper-faithful = {ratio:.2f} (issue 12's target: <= {TARGET:g}; "
          f"{'met' if ratio <= TARGET else 'NOT met'} here)")
    print(f"whole run (plan building included: {bs:.1f} s vs {bp:.1f} s outside AdvanceTo) stack / paper-faithful = "
          f"{ratio_total:.2f} ({'within' if ratio_total <= TARGET else 'beyond'} {TARGET:g}; not the issue's measure)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
