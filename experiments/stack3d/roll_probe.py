"""part_run.py with the frontal balance's inputs and outputs logged at every evaluation: the time, roll, roll rate,
lateral speed, the schedule's stance, the planned stance forces (8), the four ab/adduction torques and the planned
loads' roll moment about the trunk origin. Writes OUT/probe.npz beside part_run's files.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack3d/roll_probe.py SCENARIO DURATION OUT [key=value ...]
"""

import math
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
        (roll, pitch, yaw), (roll_rate, pitch_rate, _), (_, v_across, _) = sagittal3d.heading_frame_state(
            x3[qb:qb + 4], x3[qb + 4:qb + 7], x3[vb:vb + 3], x3[vb + 3:vb + 6])
        stance = np.asarray(self._stance_in.Eval(context), dtype=float)
        forces = np.asarray(self._forces_in.Eval(context), dtype=float)
        L = self._height
        m_x = sum((self._y[i] + L * math.sin(float(x3[self._jq[i]]) + roll)) * forces[2 * i + 1] for i in range(4)
                  if stance[i] > 0.5)
        rows.append(np.concatenate([[context.get_time(), roll, roll_rate, pitch, pitch_rate, v_across, m_x],
                                    stance, forces, output.get_value(), x3[self._jq]]))

    sagittal3d.FrontalBalance._calc = logged
    try:
        part_run.main(argv)
    finally:
        out = Path(argv[2])
        out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out / "probe.npz", rows=np.array(rows), columns=np.array(
            ["t", "roll", "roll_rate", "pitch", "pitch_rate", "v_across", "m_x"] + [f"stance_{i}" for i in range(4)]
            + [f"f{c}_{i}" for i in range(4) for c in "xz"] + [f"tau_{i}" for i in range(4)]
            + [f"q_ab_{i}" for i in range(4)]))


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    main(sys.argv[1:])
