"""The 3-D closed loop's cost beside the planar stack's (issue 13, "Speed"), for the planar receding stack on the
3-D robot: the paper ramp on the free-floating 3-D robot with the planar stack and the frontal balance
(diagrams/paper_ramp_receding_3d.yaml) and on the planar base with the same stack
(diagrams/paper_ramp_receding_stack.yaml), each simulated over the same first span of the ramp through
drake_gait.run.simulate (no Meshcat), alternately in this one process (benchmarks/side_by_side.py). Both solve the
same receding window; the 3-D loop adds its plant's 16 joints and the frontal balance.

Prints each run's simulated time, wall time in AdvanceTo and real-time factor, and the ratio of the 3-D loop's wall
time to the planar stack's over the same simulated time (issue 13's target: at most 2). Each run plans its span
first (outside AdvanceTo, not in the ratio).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_3d_receding.py [--duration 3] [--repeat 1]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.side_by_side import alternate, arguments  # noqa: E402

RUNS = (("planar stack, 3-D robot", ROOT / "diagrams" / "paper_ramp_receding_3d.yaml"),
        ("planar stack, planar", ROOT / "diagrams" / "paper_ramp_receding_stack.yaml"))
#: issue 13: the 3-D closed loop may cost at most this multiple of the planar stack's wall time
TARGET = 2.0


def main(argv=None) -> int:
    args = arguments(__doc__.splitlines()[0], 3.0, argv)
    loop, _ = alternate(RUNS, args.duration, args.repeat)
    (n3, _), (n2, _) = RUNS
    w3, w2 = loop[n3], loop[n2]
    ratio = w3 / w2
    print(f"over the first {args.duration:g} s of the paper ramp: {n3} {args.duration / w3:.3f}x real time, {n2} "
          f"{args.duration / w2:.3f}x real time")
    print(f"wall time 3-D / planar = {ratio:.2f} (issue 13's target: <= {TARGET:g}; "
          f"{'met' if ratio <= TARGET else 'NOT met'} here)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
