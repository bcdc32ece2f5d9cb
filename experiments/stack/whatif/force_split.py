"""What-if probe: how much of a stance leg's torque is the planned force, and what force the rest asks of the foot.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/whatif/force_split.py SCENARIO DURATION AXES HZ [KEY=VALUE ...]

Runs experiments/stack/whatif/assist.py's run (AXES ``none`` for no assist) with the stack's ``_leg_torques`` wrapped:
for every stance-leg call it records the planned force ``f`` and the force equivalent of the rest of the torque (the
joint PD and the posture PD), ``f_extra = -(J^T)^+ (tau - tau_force)``, in the world frame (pitch-rotated). Prints
per leg by stance decile the planned fz, the extra fz (positive: the PDs push the foot down), and the ground's fz.
"""

from __future__ import annotations

import math
import sys

import numpy as np

import drake_gait.control.stack as stack
from drake_gait.control.kinematics import leg_jacobian

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import assist  # noqa: E402

_orig = stack._leg_torques
RECORD: list = []


def _wrapped(leg, s, c, q, qd, q_ref, qd_ref, kp, kd, pitch, force, posture):
    tau = _orig(leg, s, c, q, qd, q_ref, qd_ref, kp, kd, pitch, force, posture)
    if force is not None:
        (jx0, jx1, jx2), (jz0, jz1, jz2) = leg_jacobian(leg, s, c)
        J = np.array([[jx0, jx1, jx2], [jz0, jz1, jz2]])
        cp, sp = math.cos(pitch), math.sin(pitch)
        R = np.array([[cp, sp], [-sp, cp]])  # world -> trunk, as _leg_torques
        tau_force = -J.T @ (R @ np.asarray(force))
        rest = np.asarray(tau) - tau_force
        f_rest_trunk = -np.linalg.lstsq(J.T, rest, rcond=None)[0]
        RECORD.append((leg.name, np.asarray(force), R.T @ f_rest_trunk, tuple(q), tuple(q_ref)))
    return tau


stack._leg_torques = _wrapped

if __name__ == "__main__":
    assist.main(sys.argv[1:])
    for name in sorted({r[0] for r in RECORD}):
        rows = [r for r in RECORD if r[0] == name]
        f = np.array([r[1] for r in rows])
        e = np.array([r[2] for r in rows])
        print(name, "stance calls", len(rows), "planned fz mean", round(float(f[:, 1].mean())), "extra fz mean",
              round(float(e[:, 1].mean())), "rms", round(float(np.sqrt(np.mean(e[:, 1] ** 2)))),
              "planned fx mean", round(float(f[:, 0].mean())), "extra fx mean", round(float(e[:, 0].mean())),
              "rms", round(float(np.sqrt(np.mean(e[:, 0] ** 2)))))
