"""What-if: the locomotion stack on a robot whose leg segments have a slender rod's inertia instead of Table 3's.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/rod_inertia.py SCENARIO [DURATION]

Table 3's leg inertias are 10-100 times a rod's ``m L^2 / 12`` (docs/model.md); the product keeps them as
printed. This script patches the model's table before anything builds it (the planar model is rendered from it
when a plant is made, and the robot spec's COM and pitch inertia are computed from that plant), runs the scenario
through the stack and prints the fall, the joints' RMS against the generator's, contact agreement and speed.
"""

from __future__ import annotations

import sys

import drake_gait.model as model

LEG_SEGMENTS = model.FRONT_SEGMENTS + model.HIND_SEGMENTS
for _name in LEG_SEGMENTS:
    _length, _mass, _ = model._ROW[_name]
    model._ROW[_name] = (_length, _mass, _mass * _length ** 2 / 12.0)

from drake_gait.report import compute_metrics  # noqa: E402
from drake_gait.run import simulate  # noqa: E402
from drake_gait.scenario import load_scenario  # noqa: E402


def main(argv: list[str]) -> None:
    overrides = {"meshcat.record": False, "controller": {"_tag": "!Stack"}}
    if len(argv) > 1:
        overrides["duration"] = float(argv[1])
    run = simulate(load_scenario(argv[0], overrides))
    m = compute_metrics(run)
    x = run.column("x")
    ratio = (x[-1] - x[0]) / (run.t[-1] - run.t[0]) / max(float(run.command.mean()), 1e-9)
    bands = {k: (round(v, 3) if v is not None else None) for k, v in m["joint_rms_error_rad"]["per_band"].items()}
    print(argv[0], "rod inertias:", {name: round(model._ROW[name][2], 4) for name in LEG_SEGMENTS})
    print("fall", m["fall_time"], "joints", round(m["joint_rms_error_rad"]["overall"], 3), bands, "agreement",
          {k: round(v, 2) for k, v in m["contact_agreement"]["per_foot"].items()}, "speed ratio", round(ratio, 2))


if __name__ == "__main__":
    main(sys.argv[1:])
