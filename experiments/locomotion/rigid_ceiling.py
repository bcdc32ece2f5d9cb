"""Upper bound on contact agreement for rigid legs, and the foot paths of the paper's references.

For each sign convention of (elbow, wrist) x (knee, hock) it places the four feet of the paper's
references (eqs 2-9 on Table 3's segments) under a rigid trunk and, at every sample, picks the
trunk pitch that makes the most feet agree with the desired stance, a foot counting as "on the
ground" within ``tol`` of the lowest support line. No dynamics can do better with rigid legs; the
anatomical convention of drake_gait.model is (+1, +1, -1) front, (+1, -1, +1) hind in these
"forward-positive" signs.

usage: .venv/bin/python experiments/locomotion/rigid_ceiling.py [TOL_M]
"""

import itertools
import sys

import numpy as np

from drake_gait.core.generator import generate
from drake_gait.core.params import LEGS, GaitParams
from drake_gait.model import leg_lengths


def ceiling(speed, signs, tol=0.01, params=None):
    traj = generate(np.full(3000, speed), params or GaitParams())
    n = len(traj.t)
    feet = np.zeros((n, 4, 2))
    for i, leg in enumerate(LEGS):
        lengths = leg_lengths(leg)
        sg = signs[0] if leg.endswith("f") else signs[1]
        a = np.zeros(n)
        x = np.full(n, 0.3 if leg.endswith("f") else -0.3)
        z = np.zeros(n)
        for k in range(3):
            a = a + sg[k] * traj.q[:, 3 * i + k]
            x, z = x + lengths[k] * np.sin(a), z - lengths[k] * np.cos(a)
        feet[:, i] = np.stack([x, z], axis=-1)
    pitches = np.linspace(-0.3, 0.3, 61)
    agree = []
    for k in range(1000, n, 10):
        h = feet[k, None, :, 1] - np.tan(pitches)[:, None] * feet[k, None, :, 0]
        on = (h - h.min(axis=1, keepdims=True)) < tol
        score = (on == traj.stance[k]).sum(axis=1)
        agree.append(on[score.argmax()] == traj.stance[k])
    return float(np.mean(agree))


def stance_heights(speed, params=None):
    """Per leg: (min, max) foot height below its joint over the desired stance, and x at TD, LO."""
    from drake_gait.model import QUADRUPED_JOINT_MAP

    traj = generate(np.full(3000, speed), params or GaitParams())
    q = QUADRUPED_JOINT_MAP.to_model(traj.q)
    out = {}
    for i, leg in enumerate(LEGS):
        lengths = leg_lengths(leg)
        a = -np.cumsum(q[:, 3 * i:3 * i + 3], axis=-1)
        x = sum(lengths[k] * np.sin(a[:, k]) for k in range(3))
        z = -sum(lengths[k] * np.cos(a[:, k]) for k in range(3))
        st = traj.stance[:, i]
        out[leg] = (float(z[st].min()), float(z[st].max()), float(x[st].max()), float(x[st].min()))
    return out


def main() -> None:
    tol = float(sys.argv[1]) if len(sys.argv) > 1 else 0.01
    combos = [(1, s1, s2) for s1 in (1, -1) for s2 in (1, -1)]
    print(f"rigid-leg contact-agreement ceiling (tol {tol} m): front signs, hind signs, walk 1.19, trot 2.69")
    for front, hind in itertools.product(combos, combos):
        print(front, hind, round(ceiling(1.19, (front, hind), tol), 3), round(ceiling(2.69, (front, hind), tol), 3))
    for v in (1.19, 2.69, 4.34):
        print(f"v {v}: stance foot height range and TD/LO x per leg (m):",
              {k: tuple(round(x, 3) for x in val) for k, val in stance_heights(v).items()})


if __name__ == "__main__":
    main()
