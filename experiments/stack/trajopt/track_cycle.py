"""Experiment: the stack run on trot_cycle.py's optimised stride instead of the kinematic retargeting's.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/track_cycle.py CYCLE.npz DURATION [AXES HZ]
        [KEY=VALUE ...]

The constant trot of diagrams/trot_stack.yaml at the cycle's speed; the stack's plan is its own (retargeted) until
the cycle's start ``t0`` and the optimised stride tiled after it (periodic, moved forward by its stride each period,
cubic between its knots), blended in over the 0.2 s before ``t0``. AXES / HZ as whatif/assist.py (``none 0``: no
hand); ``--feedforward``: after ``t0`` the stride's joint torques plus the stack's joint PDs replace the stack's
torques (no force plan). Prints assist.py's numbers; ``ASSIST_FROM=2.0`` adds them over the run from 2 s on.
Needs ``scipy`` in the venv (``.venv/bin/pip install osqp==1.1.3`` brings it); the product does not depend on it.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

sys.path.insert(0, str(Path(__file__).parent.parent / "whatif"))

import assist  # noqa: E402

import drake_gait.control.stack as stack_module  # noqa: E402
from drake_gait.control.dynamic_plan import retarget_from_positions  # noqa: E402

_kinematic = stack_module._plan
_stack_torques = stack_module.StackController._torques
CYCLE: dict = {}


def _feedforward_torques(self, x, stance, forces, t):
    """After the cycle's start: its joint torques (inverse dynamics with its ground forces) plus the stack's joint
    PDs toward the plan (stance gains in stance, swing gains in swing); before it, the stack's own torques."""
    c = CYCLE
    t0, period = float(c["t0"]), float(c["period"])
    if t < t0:
        return _stack_torques(self, x, stance, forces, t)
    k = self.plan.index(t)
    q, qd = x[self._jq], x[self._jv]
    e, ed = self._q_ref_model[k] - q, self._qd_ref_model[k] - qd
    tau = np.asarray(c["tau_spline"](np.mod(t - t0, period)), dtype=float)
    for i in range(4):
        kp_st, kd_st, kp_sw, kd_sw = self._gains_by_leg[i]
        j = slice(3 * i, 3 * i + 3)
        kp, kd = (kp_st, kd_st) if stance[i] > 0.5 else (kp_sw, kd_sw)
        tau[j] += np.asarray(kp) * e[j] + np.asarray(kd) * ed[j]
    return tau


def _cycle_plan(rt, traj, spec, plant, model, smoothing, com_stride):
    c = CYCLE
    t = np.asarray(traj.t, dtype=float)
    dt = float(t[1] - t[0])
    sign = np.concatenate([np.asarray(leg.sign, dtype=float) for leg in spec.legs])
    q, h, period, t0 = c["q"], float(c["h"]), float(c["period"]), float(c["t0"])
    n = len(q) - 1
    drift = (q[n, 0] - q[0, 0]) / period  # the planar base's x is coordinate 0
    knots = h * np.arange(n + 1)
    base = q.copy()
    base[:, 0] -= drift * knots
    base[n] = base[0]  # periodic to the solver's tolerance; the spline wants it exact
    spline = CubicSpline(knots, base, bc_type="periodic", axis=0)
    tau = np.mod(t - t0, period)
    cyc = spline(tau)
    cyc[:, 0] += drift * (t - t0)
    cyc[:, 0] += rt.body_x[int(round(t0 / dt))] - cyc[int(round(t0 / dt)), 0]
    jq = np.arange(3, 15)  # the joints follow the base in the plant's positions (trot_cycle's build_plant)
    # TRACK_FROM_START=1: the stride from t = 0 (the generator's constant-speed run is periodic from its start)
    w = np.ones_like(t) if os.environ.get("TRACK_FROM_START") else np.clip((t - (t0 - 0.2)) / 0.2, 0.0, 1.0)
    w = (w * w * (3.0 - 2.0 * w))[:, None]
    q15 = np.empty((len(t), 15))
    q15[:, jq] = (1 - w) * (np.asarray(rt.q) * sign) + w * cyc[:, jq]
    q15[:, 0] = (1 - w[:, 0]) * rt.body_x + w[:, 0] * cyc[:, 0]
    q15[:, 1] = (1 - w[:, 0]) * rt.body_z + w[:, 0] * cyc[:, 1]
    q15[:, 2] = (1 - w[:, 0]) * rt.body_pitch + w[:, 0] * cyc[:, 2]
    rt2 = retarget_from_positions(rt, traj, spec, q15)
    return _kinematic(rt2, traj, spec, plant, model, smoothing, com_stride)


if __name__ == "__main__":
    data = np.load(sys.argv[1])
    CYCLE.update({k: data[k] for k in data.files})
    CYCLE.setdefault("t0", 1.5)
    if "t0" not in data.files:
        CYCLE["t0"] = 1.5
    stack_module._plan = _cycle_plan
    rest = sys.argv[3:]
    if "--feedforward" in rest:
        rest = [a for a in rest if a != "--feedforward"]
        tau_c = np.array(CYCLE["tau"], dtype=float)
        tau_c[0] = tau_c[-1]  # knot 0 has no dynamics row: the cycle's end is its start
        n_c = len(tau_c) - 1
        CYCLE["tau_spline"] = CubicSpline(float(CYCLE["h"]) * np.arange(n_c + 1), tau_c, bc_type="periodic", axis=0)
        stack_module.StackController._torques = _feedforward_torques
    axes, hz = (rest[0], rest[1]) if len(rest) >= 2 and "=" not in rest[0] else ("none", "0")
    extra = rest[2:] if len(rest) >= 2 and "=" not in rest[0] else rest
    speed = float(sys.argv[1].split("_")[2]) if sys.argv[1].count("_") >= 2 else 2.69
    assist.main(["diagrams/trot_stack.yaml", sys.argv[2], axes, hz, f"profile=constant:{speed}", *extra])
