"""Short closed-loop runs with the stance layer (drake_gait.balance) while tuning it.

usage: .venv/bin/python experiments/locomotion/stance.py SPEED|ramp [DURATION] [gains.height=0.38 ...] [t0=T]
       (KEY=VALUE sets controller.KEY of diagrams/walk_balanced.yaml at the constant SPEED, or of
       diagrams/paper_ramp_balanced.yaml for "ramp"; t0: start of the metrics window, constant-speed
       runs default to 1 s)
"""
import dataclasses
import sys
from pathlib import Path

import numpy as np

from drake_gait import metrics as M
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parents[2] / "diagrams"


def main() -> None:
    speed = sys.argv[1] if len(sys.argv) > 1 else "1.19"
    duration = float(sys.argv[2]) if len(sys.argv) > 2 and "=" not in sys.argv[2] else 3.0
    kw = dict(a.split("=") for a in sys.argv[2:] if "=" in a)
    t0 = float(kw.pop("t0", 0.0 if speed == "ramp" else 1.0))
    overrides = {f"controller.{k}": float(v) for k, v in kw.items()}
    if speed == "ramp":
        loaded = load_scenario(DIAGRAMS / "paper_ramp_balanced.yaml", overrides)
        if duration != 3.0:  # the first DURATION s of the 20 s ramp
            loaded = dataclasses.replace(loaded, duration=duration)
    else:
        loaded = load_scenario(DIAGRAMS / "walk_balanced.yaml",
                               {**overrides, "profile": f"constant:{speed}", "duration": duration})
    params = loaded.gait_params
    run = simulate(loaded, record=False)
    sel = run.t >= min(t0, run.t[-1] / 2)
    agree = M.contact_agreement(run.contact[sel], run.stance[sel])
    print(f"fall {run.fall.fallen} {run.fall.time:.3f} {run.fall.reason}; rtf {run.realtime_factor:.2f}; "
          f"v {M.mean_speed(run.t[sel], run.column('x')[sel]):.3f} (cmd {run.command[sel].mean():.2f}); "
          f"agree {agree['overall']:.3f} {np.round(list(agree['per_foot'].values()), 3)}; "
          f"pitch max {np.degrees(np.abs(run.column('pitch')[sel]).max()):.1f} deg; "
          f"z {run.column('z')[sel].min():.3f}-{run.column('z')[sel].max():.3f}")
    if speed != "ramp":
        gait = {1.19: "walk", 2.69: "trot"}.get(float(speed))
        order = M.footfall_order(run.contact, run.t, (t0, run.t[-1]), height=run.foot_height)
        print("order", order, "expected", M.expected_order(gait) if gait else "-",
              "phases", np.round(M.footfall_phases(run.contact, run.t, (t0, run.t[-1]), height=run.foot_height), 3))
        m, d = run.contact[sel] > 0.5, run.stance[sel] > 0.5
        print("air during stance", np.round((~m & d).mean(0), 3), "contact during swing", np.round((m & ~d).mean(0), 3))
    else:
        for g, s in M.band_summary(run.t, run.command, run.column("x"), run.contact, run.stance,
                                   params, height=run.foot_height).items():
            if s is None:
                print(g, "not reached")
                continue
            ca = s["contact_agreement"]
            print(f"{g:18s} {s['window'][0]:5.2f}-{s['window'][1]:5.2f} s cmd {s['mean_command']:.2f} "
                  f"v {s['mean_speed']:.2f} ratio {s['mean_speed'] / s['mean_command']:.2f} agree {ca['overall']:.3f} "
                  f"{np.round(list(ca['per_foot'].values()), 3)} order {s['footfall_order']} "
                  f"expected {s['expected_order']}")


if __name__ == "__main__":
    main()
