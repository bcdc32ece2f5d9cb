"""How far the generator's stance sweeps each foot relative to its hip on a robot's legs, per speed and eq (19)'s
stance stride L (experiments/stack/README.md, "The stride the robot reaches").

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/stance_sweep.py [L ...]

Prints, per L and speed, each leg's mean stance sweep (the foot's x in the trunk frame at touchdown minus at
lift-off, m) and the range of its height over the stance (m), over the second half of 40 s at the constant speed.
"""

import dataclasses
import sys

import numpy as np

from drake_gait.control.kinematics import foot_position
from drake_gait.core.generator import generate
from drake_gait.core.params import GaitParams
from drake_gait.robots import table3

SPEEDS = (0.2, 0.6, 1.19, 1.9, 2.69, 3.24, 3.8, 4.34)


def sweeps(stride: float, speed: float, spec=None, h: float = 0.002, duration: float = 40.0):
    """Per leg (LF, LH, RF, RH): (mean stance sweep, mean stance height range), m."""
    spec = spec or table3()
    traj = generate(np.full(int(duration / h), speed), dataclasses.replace(GaitParams(), stance_stride=stride))
    half = slice(len(traj.t) // 2, None)
    sign = np.asarray(spec.sign, dtype=float)
    out = []
    for i, leg in enumerate(spec.legs):
        feet = foot_position(leg, traj.q[half, 3 * i:3 * i + 3] * sign[3 * i:3 * i + 3])
        edges = np.diff(traj.stance[half, i].astype(int))
        starts, ends = np.flatnonzero(edges == 1) + 1, np.flatnonzero(edges == -1)
        sweep, height = [], []
        for a in starts:
            after = ends[ends > a]
            if len(after):
                b = after[0]
                sweep.append(feet[a, 0] - feet[b, 0])
                height.append(np.ptp(feet[a:b + 1, 1]))
        out.append((float(np.mean(sweep)), float(np.mean(height))))
    return out


if __name__ == "__main__":
    for stride in [float(a) for a in sys.argv[1:]] or [0.48, 0.28]:
        for speed in SPEEDS:
            legs = sweeps(stride, speed)
            print(f"L = {stride:.2f} m, {speed:.2f} m/s: sweep " + " ".join(f"{s:.3f}" for s, _ in legs)
                  + "  height range " + " ".join(f"{z:.3f}" for _, z in legs))
