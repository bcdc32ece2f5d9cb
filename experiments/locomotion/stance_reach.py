"""Which trunk height and stance sweep the stance layer's inverse kinematics can reach.

For trunk heights H and sweeps S it places every stance foot on the ground from +S/2 to -S/2
around its joint (the paw at the paper's absolute paw angle, over the stance phase, at several
speeds) and reports the worst reach margin (|wrist/hock point| against 0.4 m) and the worst
joint-limit margin (rad, models/quadruped.sdf limits).

usage: .venv/bin/python experiments/locomotion/stance_reach.py
"""
import math

import numpy as np

from drake_gait.balance import _fk, _ik
from drake_gait.core.equations import CompiledParams, basis, scaling_factors
from drake_gait.core.params import JOINT_NAMES, LEGS, GaitParams, leg_is_front
from drake_gait.model import FOOT_RADIUS, JOINT_SIGN, PAPER_LIMITS, QUADRUPED_JOINT_MAP, leg_lengths

P = GaitParams()
C = CompiledParams.build(P)


def limits():
    out = []
    for n in JOINT_NAMES:
        j = n.split("_", 1)[1]
        lo, hi = PAPER_LIMITS[j]
        out.append(sorted((JOINT_SIGN[j] * lo, JOINT_SIGN[j] * hi)))
    return np.array(out)


def margins(height, sweep):
    lim = limits()
    worst_reach, worst_lim = math.inf, math.inf
    for v in (0.3, 1.19, 2.69, 4.34):
        s_f, s_h = scaling_factors(v, P)
        for sig in np.linspace(0.0, 1.0, 11):
            phi = np.full(4, sig * math.pi * 0.999)
            q, _, _ = basis(phi, np.array([s_f if leg_is_front(g) else s_h for g in LEGS]), C)
            qm = QUADRUPED_JOINT_MAP.to_model(q)
            for i, leg in enumerate(LEGS):
                ln = leg_lengths(leg)
                a3 = qm[3 * i:3 * i + 3].sum()
                x, z = sweep / 2 - sweep * sig, FOOT_RADIUS - height
                wx, wz = x + ln[2] * math.sin(-a3) * -1.0 * -1.0, z + ln[2] * math.cos(a3)
                wx = x - ln[2] * math.sin(-a3)
                worst_reach = min(worst_reach, ln[0] + ln[1] - math.hypot(wx, wz))
                qi = np.array(_ik(x, z, a3, ln, leg_is_front(leg))[:3])
                assert np.allclose(_fk(*qi, ln), (x, z), atol=1e-6) or math.hypot(wx, wz) > 0.39
                m = np.minimum(qi - lim[3 * i:3 * i + 3, 0], lim[3 * i:3 * i + 3, 1] - qi).min()
                worst_lim = min(worst_lim, m)
    return worst_reach, worst_lim


def main() -> None:
    for h in (0.36, 0.38, 0.40, 0.42, 0.44):
        print(h, [(s, *np.round(margins(h, s), 3)) for s in (0.3, 0.35, 0.4, 0.45, 0.5)])


if __name__ == "__main__":
    main()
