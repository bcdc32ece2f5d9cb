"""Experiment: the stack run on profile_plan.py's optimised plan instead of the kinematic retargeting's.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/track_plan.py PLAN.npz DURATION [AXES HZ]
        [--plan-forces] [KEY=VALUE ...]

The plan's scenario and profile; the stack's plan is the optimised one (joints, trunk x, z, pitch: cubic between
its knots; past its last knot, its last knot's motion continued), everything else (force plan, swing, joint PDs)
as the stack's defaults (``--plan-forces``: the plan's ground forces instead of the force plan's, held over each
knot interval). AXES / HZ as whatif/assist.py (``none 0``: no hand). Prints assist.py's numbers.

"""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).parent.parent / "whatif"))

import assist  # noqa: E402

import drake_gait.control.stack as stack_module  # noqa: E402
from drake_gait.control.dynamic_plan import as_retarget  # noqa: E402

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
    plan = SimpleNamespace(t=np.asarray(PLAN["t"]), q=np.asarray(PLAN["q"]), v=np.asarray(PLAN["v"]))
    return _kinematic(as_retarget(rt, traj, spec, plan), traj, spec, plant, model, smoothing, com_stride)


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
