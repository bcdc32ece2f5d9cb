"""The 3-D closed loop's cost beside the planar stack's (issue 13, "Speed"): the paper ramp on the free-floating 3-D
robot with the 3-D stack (diagrams/paper_ramp_3d.yaml) and on the planar base with the sagittal locomotion stack
(diagrams/paper_ramp_stack.yaml), each simulated over the same first span of the ramp through
drake_gait.run.simulate (no Meshcat), alternately in this one process, so both see the same machine load
(benchmarks/side_by_side.py).

With ``--receding``: the planar receding stack on the 3-D robot with the frontal balance
(diagrams/paper_ramp_receding_3d.yaml) beside the same stack on the planar base
(diagrams/paper_ramp_receding_stack.yaml); both solve the same receding window (about 0.03x real time), each plans
its span first (outside AdvanceTo, not in the ratio); default span 3 s.

Prints each run's simulated time, wall time in AdvanceTo and real-time factor, and the ratio of the 3-D loop's
wall time to the planar stack's over the same simulated time (issue 13's target: at most 2). A run that falls
ends early: its wall time is then scaled to the common span by its own real-time factor, and that is said.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_3d.py [--receding] [--duration 8] [--repeat 1]

(OPENBLAS_NUM_THREADS=1: the MPC's small matrices are slower with OpenBLAS's threads on a busy machine; the
benchmark sets it itself when it is not set, before numpy loads.)
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.side_by_side import alternate, arguments  # noqa: E402

RUNS = (("3-D stack, free base", ROOT / "diagrams" / "paper_ramp_3d.yaml"),
        ("planar stack", ROOT / "diagrams" / "paper_ramp_stack.yaml"))
RECEDING = (("planar stack, 3-D robot", ROOT / "diagrams" / "paper_ramp_receding_3d.yaml"),
            ("planar stack, planar", ROOT / "diagrams" / "paper_ramp_receding_stack.yaml"))
#: issue 13: the 3-D closed loop may cost at most this multiple of the planar stack's wall time
TARGET = 2.0


def main(argv=None) -> int:
    receding = "--receding" in (sys.argv[1:] if argv is None else argv)
    args = arguments(__doc__.splitlines()[0], 3.0 if receding else 8.0, argv,
                     switches=(("--receding", "the planar receding stack on the 3-D robot and on the planar base"),))
    runs = RECEDING if args.receding else RUNS
    loop, _ = alternate(runs, args.duration, args.repeat)
    (n3, _), (n2, _) = runs
    w3, w2 = loop[n3], loop[n2]
    ratio = w3 / w2
    print(f"over the first {args.duration:g} s of the paper ramp: {n3} {args.duration / w3:.3f}x real time, {n2} "
          f"{args.duration / w2:.3f}x real time")
    print(f"wall time 3-D / planar = {ratio:.2f} (issue 13's target: <= {TARGET:g}; "
          f"{'met' if ratio <= TARGET else 'NOT met'} here)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
