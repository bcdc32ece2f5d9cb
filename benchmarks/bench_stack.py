"""The stack's closed loop beside the paper-faithful one (issue 12, "Speed"): the paper ramp through the sagittal
locomotion stack with its receding window (diagrams/paper_ramp_receding_stack.yaml: the configuration that meets
the issue's fidelity targets), the same with its windows solved before the run (``receding.policy: table``: the
loop evaluates each window's first-order model), through the stack on its kinematic plan
(diagrams/paper_ramp_stack.yaml) and through the paper's closed loop (diagrams/paper_ramp.yaml, eq 27's PD in the
plant), each simulated over the same span of the ramp through drake_gait.run.simulate (no Meshcat), alternately in
this one process, so all see the same machine load.

Prints each run's simulated time, wall time in AdvanceTo, real-time factor and the time spent outside AdvanceTo
(building the diagram and posing the robot; for the stack that is mostly its offline retargeting and reference
plan, :func:`drake_gait.control.stack.reference_plan`, over the whole profile plus a second). Two ratios of the
stack's wall time to the paper-faithful loop's over the same simulated time, per stack:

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

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.side_by_side import alternate, arguments  # noqa: E402

RECEDING = ROOT / "diagrams" / "paper_ramp_receding_stack.yaml"
#: the receding file with its windows solved before the run (``receding.policy: table``, which has no knot update)
TABLE = {"controller.receding.policy": "table", "controller.receding.lift_resolve": 0.0}
STACKS = (("stack, receding window", RECEDING),
          ("stack, window table", RECEDING, TABLE),
          ("stack, kinematic plan", ROOT / "diagrams" / "paper_ramp_stack.yaml"))
PAPER = ("paper-faithful loop", ROOT / "diagrams" / "paper_ramp.yaml")
RUNS = (*STACKS, PAPER)
#: issue 12: the stack's closed loop may cost at most this multiple of the paper-faithful loop's wall time
TARGET = 1.5


def main(argv=None) -> int:
    args = arguments(__doc__.splitlines()[0], 20.0, argv)
    loop, outside = alternate(RUNS, args.duration, args.repeat)
    npf = PAPER[0]
    wp, bp = loop[npf], outside[npf]
    print(f"over the first {args.duration:g} s of the paper ramp: {npf} {args.duration / wp:.2f}x real time (AdvanceTo)")
    for ns, *_ in STACKS:
        ws, bs = loop[ns], outside[ns]
        ratio, ratio_total = ws / wp, (ws + bs) / (wp + bp)
        print(f"{ns}: {args.duration / ws:.2f}x real time; closed loop (AdvanceTo) wall time / paper-faithful = "
              f"{ratio:.2f} (issue 12's target: <= {TARGET:g}; {'met' if ratio <= TARGET else 'NOT met'} here); whole "
              f"run (plan building included: {bs:.1f} s vs {bp:.1f} s outside AdvanceTo) = {ratio_total:.2f} "
              f"({'within' if ratio_total <= TARGET else 'beyond'} {TARGET:g}; not the issue's measure)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
