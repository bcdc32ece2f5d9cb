"""part_run.py with the frontal balance's inputs and outputs logged at every evaluation: the time, roll, roll rate,
pitch, pitch rate, yaw, yaw rate, lateral speed, the commanded heading, the schedule's stance, the four ab/adduction
torques and angles, and the planned stance forces (per leg (fx, fz), heading frame; NaN without
``lean_compensation``, which reads them). Writes OUT/probe.npz beside part_run's files.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack3d/roll_probe.py SCENARIO DURATION OUT [key=value ...]
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))


def main(argv):
    import part_run

    from drake_gait.control import sagittal3d

    rows = []
    original = sagittal3d.FrontalBalance._calc

    def logged(self, context, output):
        original(self, context, output)
        x3 = np.asarray(self._state_in.Eval(context), dtype=float)
        qb, vb = self._q_base, self._v_base
        (roll, pitch, yaw), (roll_rate, pitch_rate, yaw_rate), (_, v_across, _) = sagittal3d.heading_frame_state(
            x3[qb:qb + 4], x3[qb + 4:qb + 7], x3[vb:vb + 3], x3[vb + 3:vb + 6])
        stance = np.asarray(self._stance_in.Eval(context), dtype=float)
        heading = float(context.get_discrete_state(self._heading).value()[0])
        forces = (np.asarray(self._forces_in.Eval(context), dtype=float) if self.gains.lean_compensation
                  else np.full(8, np.nan))
        rows.append(np.concatenate([[context.get_time(), roll, roll_rate, pitch, pitch_rate, yaw, yaw_rate, v_across,
                                     heading], stance, output.get_value(), x3[self._jq], forces]))

    sagittal3d.FrontalBalance._calc = logged
    try:
        part_run.main(argv)
    finally:
        out = Path(argv[2])
        out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out / "probe.npz", rows=np.array(rows), columns=np.array(
            ["t", "roll", "roll_rate", "pitch", "pitch_rate", "yaw", "yaw_rate", "v_across", "heading"]
            + [f"stance_{i}" for i in range(4)] + [f"tau_{i}" for i in range(4)]
            + [f"q_ab_{i}" for i in range(4)] + [f"f{c}_{i}" for i in range(4) for c in "xz"]))


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    main(sys.argv[1:])
