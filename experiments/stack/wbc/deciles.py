"""Contact by stance decile and per-second tracking of one closed-loop run (the locomotion stack's diagnosis).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/wbc/deciles.py SCENARIO DURATION [KEY=VALUE ...]

The scenario's controller is replaced by ``!Stack`` (its fields by ``controller.gains.…=…``). Prints the fall, the
measured-vs-generator joint RMS, the contact agreement per foot, the mean speed; per leg the fraction of each
stance decile with the foot in contact and the contact during swing; per second the trunk's forward speed, pitch,
height and the joints' tracking of the retargeted references split into stance and swing joints.
"""

from __future__ import annotations

import sys

import numpy as np
import yaml

from drake_gait.model import QUADRUPED_JOINT_MAP
from drake_gait.report import compute_metrics
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario


def main(argv: list[str]) -> None:
    scenario, duration = argv[0], float(argv[1])
    overrides = {"meshcat.record": False, "controller": {"_tag": "!Stack"}, "duration": duration}
    for item in argv[2:]:
        key, value = item.split("=", 1)
        overrides[key] = yaml.safe_load(value)
    run = simulate(load_scenario(scenario, overrides))
    m = compute_metrics(run)
    agreement = {k: round(v, 2) for k, v in m["contact_agreement"]["per_foot"].items()}
    print("fell", m["fell"], m.get("fall_time"), "joints", round(m["joint_rms_error_rad"]["overall"], 3), "agree",
          agreement)
    t, x = run.t, run.column("x")
    print("speed", (x[-1] - x[0]) / (t[-1] - t[0]))
    for i in range(4):
        stance, contact = run.stance[:, i] > 0.5, run.contact[:, i] > 0.5
        edges = np.flatnonzero(np.diff(np.r_[0, stance.astype(int), 0]))
        down, count = np.zeros(10), np.zeros(10)
        for a, b in zip(edges[::2], edges[1::2]):
            if b - a < 5:
                continue
            decile = ((np.arange(a, b) - a) / (b - a) * 10).astype(int)
            np.add.at(down, decile, contact[a:b])
            np.add.at(count, decile, 1)
        print("leg", i, "stance deciles", np.round(down / np.maximum(count, 1), 2), "swing contact",
              round(float(contact[~stance].mean()), 3))
    q_rt = QUADRUPED_JOINT_MAP.to_paper(run.desired_state[:, :12])
    vx, pitch, z = np.gradient(x, t), run.column("pitch"), run.column("z")
    for start in np.arange(0.0, t[-1] - 0.49, 1.0):
        sel = (t >= start) & (t < start + 1.0)
        in_stance = np.repeat(run.stance[sel] > 0.5, 3, axis=1)
        err = run.q_measured[sel] - q_rt[sel]
        swing = f"{np.sqrt(np.mean(err[~in_stance] ** 2)):.3f}" if (~in_stance).any() else "-"
        gen = np.sqrt(np.mean((run.q_measured[sel] - run.q_desired[sel]) ** 2))
        print(f"[{start:4.1f}] vx {vx[sel].mean():5.2f} pitch {pitch[sel].mean():6.3f}±{pitch[sel].std():.3f} "
              f"z {z[sel].mean():.3f} tracking stance {np.sqrt(np.mean(err[in_stance] ** 2)):.3f} swing {swing} "
              f"generator {gen:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
