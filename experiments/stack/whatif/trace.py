"""10 ms trace of one closed-loop run through the stack: trunk minus plan, feet, ground and planned forces.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/whatif/trace.py SCENARIO DURATION T0 T1 [KEY=VALUE ...]

Columns: time; the generator's flags (S = stance) and the measured contacts (c); the trunk's height and pitch minus
the plan's (pitch nose up; the trunk log's is nose down); forward speed; the four foot heights (mm, the sphere's
bottom); the ground's normal force on each foot and the held force plan's (N).
"""

from __future__ import annotations

import sys

import yaml

from drake_gait.run import simulate
from drake_gait.scenario import load_scenario

FX = False


def main(argv: list[str]) -> None:
    global FX
    if "--fx" in argv:
        FX = True
        argv = [a for a in argv if a != "--fx"]
    scenario, duration, t0, t1 = argv[0], float(argv[1]), float(argv[2]), float(argv[3])
    overrides = {"meshcat.record": False, "controller": {"_tag": "!Stack"}, "duration": duration}
    for item in argv[4:]:
        key, value = item.split("=", 1)
        overrides[key] = yaml.safe_load(value)
    run = simulate(load_scenario(scenario, overrides))
    plan = run.diagram.GetSubsystemByName("stack").plan
    z, pitch, vx = run.column("z"), run.column("pitch"), run.column("vx")
    for r, t in enumerate(run.t):
        if t < t0 or t > t1 or round(t * 1000) % 10:
            continue
        k = plan.index(t)
        ground, planned = run.foot_force[r].reshape(4, 2)[:, 1], run.mpc_forces[r].reshape(4, 2)[:, 1]
        gx, px = run.foot_force[r].reshape(4, 2)[:, 0], run.mpc_forces[r].reshape(4, 2)[:, 0]
        flags = "".join("S" if s > 0.5 else "." for s in run.stance[r])
        contact = "".join("c" if c > 0.5 else "." for c in run.contact[r])
        print(f"{t:5.2f} {flags} {contact} dz {1000 * (z[r] - plan.trunk[k, 1]):6.1f} mm "
              f"dpitch {1000 * (-pitch[r] - plan.trunk[k, 2]):6.1f} mrad vx {vx[r]:5.2f} feet "
              + " ".join(f"{1000 * h:5.1f}" for h in run.foot_height[r])
              + " fz " + " ".join(f"{f:5.0f}" for f in ground) + " | plan " + " ".join(f"{f:4.0f}" for f in planned)
              + (" fx " + " ".join(f"{f:4.0f}" for f in gx) + " | plan " + " ".join(f"{f:4.0f}" for f in px)
                 if FX else ""))


if __name__ == "__main__":
    main(sys.argv[1:])
