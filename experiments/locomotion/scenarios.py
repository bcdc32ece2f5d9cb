"""Run scenario files through the report pipeline (drake_gait.run.simulate, the GaitGenerator) without
recording and print fall, speed, contact agreement and the measured footfall order per gait band
(and, for a constant profile, the order after the first second, as the tests measure it).

usage: .venv/bin/python experiments/locomotion/scenarios.py diagrams/trot.yaml [diagrams/walk_balanced.yaml ...]
       [controller.gains.min_force_front=60 ...]   (dotted scenario keys: load_scenario's overrides)
"""
import sys

import numpy as np

from drake_gait import metrics as M
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario


def main() -> None:
    over = {a.split("=")[0]: float(a.split("=")[1]) for a in sys.argv[1:] if "=" in a}
    for path in (a for a in sys.argv[1:] if "=" not in a):
        loaded = load_scenario(path, over)
        r = simulate(loaded, record=False)
        x = r.trunk[:, 0]
        sel = r.t >= min(1.0, r.t[-1] / 2)
        agree = M.contact_agreement(r.contact[sel], r.stance[sel])
        print(f"{loaded.name} {over}: fall {r.fall.fallen} {r.fall.time:.3f} {r.fall.reason}; rtf {r.realtime_factor:.2f}; "
              f"v {M.mean_speed(r.t[sel], x[sel]):.3f} (cmd {r.command[sel].mean():.2f}); agree {agree['overall']:.3f} "
              f"{np.round(list(agree['per_foot'].values()), 3)}")
        if np.ptp(r.command) == 0.0:
            window = (1.0, r.t[-1])
            print(f"  after 1 s: order {M.footfall_order(r.contact, r.t, window, height=r.foot_height)} phases "
                  f"{np.round(M.footfall_phases(r.contact, r.t, window, height=r.foot_height), 3)} touchdowns/s "
                  f"{np.round([len(td[td >= 1.0]) / (r.t[-1] - 1.0) for td in M.touchdowns(r.contact, r.t, 0.03, r.foot_height)], 2)}")
        for g, s in M.band_summary(r.t, r.command, x, r.contact, r.stance, loaded.gait_params,
                                         height=r.foot_height).items():
            if s is None:
                continue
            ca = s["contact_agreement"]
            print(f"  {g:18s} {s['window'][0]:5.2f}-{s['window'][1]:5.2f} s cmd {s['mean_command']:.2f} "
                  f"v {s['mean_speed']:.2f} ratio {s['mean_speed'] / s['mean_command']:.2f} agree {ca['overall']:.3f} "
                  f"{np.round(list(ca['per_foot'].values()), 3)} order {s['footfall_order']} expected {s['expected_order']}")


if __name__ == "__main__":
    main()
