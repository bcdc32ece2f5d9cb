"""How fast the generator's stance sweeps each foot backward relative to its hip, as a fraction of the command, over
the paper ramp of a scenario (experiments/stack/README.md, "The walk's speed"): the trunk speed each leg's joint
angles would carry the robot at if that foot stayed put.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/stance_rate.py [SCENARIO]

Prints, per second of the profile, the mean command and each leg's mean backward foot velocity in the hip frame
over its stance samples (forward kinematics of the generator's joints on Table 3's legs), over the command.
"""

import sys

import numpy as np

from drake_gait.control.kinematics import foot_position
from drake_gait.core.generator import generate
from drake_gait.robots import table3
from drake_gait.scenario import load_scenario


def stance_rates(scenario: str, spec=None):
    """(t, command, rates): rates (n, 4) each leg's backward foot speed in its hip frame (m/s), NaN in swing."""
    spec = spec or table3()
    loaded = load_scenario(scenario, {"meshcat.record": False})
    p = loaded.gait_params
    _, v = loaded.profile.sample(p.sample_period, loaded.duration)
    traj = generate(v, p)
    sign = np.asarray(spec.sign, dtype=float)
    t = np.arange(len(v)) * p.sample_period
    x = np.column_stack([[foot_position(leg, row)[0] for row in np.asarray(traj.q)[:, 3 * i:3 * i + 3] * sign[3 * i:3 * i + 3]]
                         for i, leg in enumerate(spec.legs)])
    rates = -np.gradient(x, p.sample_period, axis=0)
    rates[~np.asarray(traj.stance, bool)] = np.nan
    return t, np.asarray(v), rates


def main(argv):
    scenario = argv[0] if argv else "diagrams/paper_ramp_receding_stack.yaml"
    t, v, rates = stance_rates(scenario)
    print(f"{scenario}: each leg's stance sweep rate over the command (LF LH RF RH)")
    for a in range(int(t[-1])):
        s = (t >= a) & (t < a + 1)
        if v[s].mean() < 0.05:
            continue
        ratio = np.nanmean(rates[s], axis=0) / v[s].mean()
        print(f"{a:2d}-{a + 1:2d} s  command {v[s].mean():4.2f} m/s  " + " ".join(f"{r:4.2f}" for r in ratio))


if __name__ == "__main__":
    main(sys.argv[1:])
