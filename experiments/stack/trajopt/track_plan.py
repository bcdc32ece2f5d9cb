"""Experiment: the stack run on profile_plan.py's optimised plan instead of the kinematic retargeting's.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/track_plan.py PLAN.npz DURATION [AXES HZ]
        [--plan-forces] [KEY=VALUE ...]

The plan's scenario and profile; the stack's plan is the optimised one (joints, trunk x, z, pitch: cubic between
its knots; past its last knot, its last knot's motion continued), everything else (force plan, swing, joint PDs)
as the stack's defaults (``--plan-forces``: the plan's ground forces instead of the force plan's, held over each
knot interval). AXES / HZ as whatif/assist.py (``none 0``: no hand). Prints assist.py's numbers.
Needs ``scipy`` in the venv.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

sys.path.insert(0, str(Path(__file__).parent.parent / "whatif"))

import assist  # noqa: E402

import drake_gait.control.stack as stack_module  # noqa: E402
from drake_gait.control.kinematics import foot_position  # noqa: E402
from drake_gait.control.retarget import RetargetResult, to_world  # noqa: E402

_kinematic = stack_module._plan
_stack_torques = stack_module.StackController._torques
PLAN: dict = {}


def _plan_force_torques(self, x, stance, forces, t):
    """The stack's torques with the plan's ground forces of the knot interval (t_{k-1}, t_k] in place of the force
    plan's (a foot the schedule has in swing gets none)."""
    tk = PLAN["t"]
    k = int(min(max(np.searchsorted(tk, t), 1), len(tk) - 1))
    f = np.asarray(PLAN["forces"][k], dtype=float).reshape(4, 2) * (np.asarray(stance) > 0.5)[:, None]
    return _stack_torques(self, x, stance, f.ravel().tolist(), t)


def substitute(rt, traj, spec, q15: np.ndarray) -> RetargetResult:
    """``rt`` with its joints and trunk replaced by ``q15`` (n, 15: the planar plant's positions, base x, z,
    nose-up pitch then the 12 joints in model convention, at the generator's samples)."""
    dt = float(traj.t[1] - traj.t[0])
    sign = np.concatenate([np.asarray(leg.sign, dtype=float) for leg in spec.legs])
    q_model = q15[:, 3:]
    bx, bz, bp = q15[:, 0] - q15[0, 0] + rt.body_x[0], q15[:, 1], q15[:, 2]
    feet = np.stack([foot_position(leg, q_model[:, 3 * i:3 * i + 3]) for i, leg in enumerate(spec.legs)], axis=1)
    qp = q_model * sign
    return RetargetResult(q=qp, qdot=np.gradient(qp, dt, axis=0), body_x=bx, body_z=bz, body_pitch=bp, feet=feet,
                          swing_clearance=rt.swing_clearance, body_xdot=np.gradient(bx, dt),
                          body_zdot=np.gradient(bz, dt), body_pitchdot=np.gradient(bp, dt),
                          feet_world=to_world(bx, bz, bp, feet), footholds=rt.footholds, stance_miss=rt.stance_miss)


def run_duration(requested: str) -> str:
    """The simulation's duration: the plan's own unless the scenario's profile is a constant speed (a profile such
    as the paper ramp is stretched to the run's duration, so a shorter run would compress the ramp under the plan
    and slip the generator's schedule against the plan's: 2.5 % at 19.5 s of a 20 s plan, half a stride by 10 s)."""
    from drake_gait.scenario import load_scenario

    profile = str(load_scenario(str(PLAN["scenario"]), {"meshcat.record": False}).scenario.profile)
    planned = float(PLAN["t"][-1])
    if profile.startswith("constant:"):
        return requested
    if abs(float(requested) - planned) > 1e-9:
        print(f"track: the run takes the plan's duration, {planned:g} s, not {requested} s (profile {profile!r})")
    return f"{planned:g}"


def _optimised_plan(rt, traj, spec, plant, model, smoothing, com_stride):
    t = np.asarray(traj.t, dtype=float)
    tk, q, v = PLAN["t"], PLAN["q"], PLAN["v"]
    spline = CubicSpline(tk, q, axis=0)
    q15 = spline(np.minimum(t, tk[-1]))
    past = t > tk[-1]
    q15[past] = q[-1] + (t[past, None] - tk[-1]) * v[-1]
    return _kinematic(substitute(rt, traj, spec, q15), traj, spec, plant, model, smoothing, com_stride)


if __name__ == "__main__":
    data = np.load(sys.argv[1])
    PLAN.update({k: data[k] for k in data.files})
    stack_module._plan = _optimised_plan
    rest = sys.argv[3:]
    if "--plan-forces" in rest:
        rest = [a for a in rest if a != "--plan-forces"]
        stack_module.StackController._torques = _plan_force_torques
    axes, hz = (rest[0], rest[1]) if len(rest) >= 2 and "=" not in rest[0] else ("none", "0")
    extra = rest[2:] if len(rest) >= 2 and "=" not in rest[0] else rest
    assist.main([str(PLAN["scenario"]), run_duration(sys.argv[2]), axes, hz, *extra])
