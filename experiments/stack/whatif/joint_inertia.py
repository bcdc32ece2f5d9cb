"""What-if: Table 3's leg inertias read as each joint's effective inertia rather than the links' own.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/whatif/joint_inertia.py SCENARIO DURATION [--pd] [KEY=VALUE ...]

Table 3's leg values (0.1-0.3 kg m^2) are 10-600 times what a segment of that length and mass can have about its
centre (a 0.1 m, 0.2 kg paw: at most m (L/2)^2 = 5e-4 kg m^2). One physically consistent reading: they are what
each joint feels, link plus actuator. Here the links get a slender rod's ``m L^2 / 12`` and the rest of Table 3's
value becomes reflected rotor inertia on the joints (Drake's JointActuator rotor inertia, gear ratio 1), summed
over the segments each joint moves, so each joint's diagonal mass-matrix entry at the standing pose is Table 3's
while the trunk no longer feels that part as a reaction (Drake's reflected inertia adds to the diagonal only).
The joint gains follow by the stack's rule, so they are the same as on the Table 3 robot.

The scenario's controller is replaced by ``!Stack`` unless the scenario is 3-D or ``--pd`` keeps its own
(e.g. diagrams/paper_ramp.yaml: eq 27's PD on the same plant). Prints the fall, the joints against the generator's,
contact agreement, the fraction of each stance with the foot down, and the speed ratio.
"""

from __future__ import annotations

import sys

import numpy as np
import yaml

import drake_gait.model as model

_TABLE3 = {}
for _name in model.FRONT_SEGMENTS + model.HIND_SEGMENTS:
    _length, _mass, _inertia = model._ROW[_name]
    _TABLE3[_name] = (_inertia, _mass * _length ** 2 / 12.0)
    model._ROW[_name] = (_length, _mass, _mass * _length ** 2 / 12.0)
_add_link = model.add_quadruped


def add_quadruped(plant, *args, **kwargs):
    """:func:`drake_gait.model.add_quadruped` with the rest of Table 3's inertia on the joints."""
    from pydrake.multibody.tree import JointActuatorIndex

    instance = _add_link(plant, *args, **kwargs)
    actuators = {plant.get_joint_actuator(JointActuatorIndex(a)).joint().name(): plant.get_joint_actuator(JointActuatorIndex(a))
                 for a in range(plant.num_actuators())}
    for leg in model.LEGS:
        segments = model.segment_names(leg)
        names = [f"{leg}_{j}" for j in model.leg_joints(leg)]
        rest = [sum(_TABLE3[s][0] - _TABLE3[s][1] for s in segments[i:]) for i in range(3)]
        if f"{leg}_abduction" in actuators:
            names, rest = names + [f"{leg}_abduction"], rest + [rest[0]]
        for name, r in zip(names, rest):
            actuators[name].set_default_rotor_inertia(r)
            actuators[name].set_default_gear_ratio(1.0)
    return instance


model.add_quadruped = add_quadruped
import drake_gait.closed_loop as _closed_loop  # noqa: E402
import drake_gait.control.build3d as _build3d  # noqa: E402

_closed_loop.add_quadruped = _build3d.add_quadruped = add_quadruped

from drake_gait.report import compute_metrics  # noqa: E402
from drake_gait.run import simulate  # noqa: E402
from drake_gait.scenario import load_scenario  # noqa: E402


def main(argv: list[str]) -> None:
    scenario, duration, rest = argv[0], float(argv[1]), argv[2:]
    overrides = {"meshcat.record": False, "duration": duration}
    if "--pd" not in rest and "_3d" not in scenario:
        overrides["controller"] = {"_tag": "!Stack"}
    for item in (r for r in rest if r != "--pd"):
        key, value = item.split("=", 1)
        overrides[key] = yaml.safe_load(value)
    run = simulate(load_scenario(scenario, overrides))
    m = compute_metrics(run)
    x = run.column("x")
    ratio = (x[-1] - x[0]) / (run.t[-1] - run.t[0]) / max(float(run.command.mean()), 1e-9)
    bands = {k: (round(v, 3) if v is not None else None) for k, v in m["joint_rms_error_rad"]["per_band"].items()}
    down = [round(float(np.mean(run.contact[run.stance[:, i] > 0.5, i] > 0.5)), 2) for i in range(4)]
    print(scenario, rest, "fall", m["fall_time"], "joints", round(m["joint_rms_error_rad"]["overall"], 3), bands,
          "agreement", {k: round(v, 2) for k, v in m["contact_agreement"]["per_foot"].items()}, "down in stance", down,
          "speed ratio", round(ratio, 2))


if __name__ == "__main__":
    main(sys.argv[1:])
