"""Run the paper's ramp (0 -> 4.5 m/s over 20 s) through the closed loop and print per-band metrics.

usage: .venv/bin/python experiments/locomotion/ramp.py [planar|free] [balance] [kp=0.5 ...] [p.circular_blend=1 ...]
       (balance: the !PitchBalance controller, FIELD=VALUE then sets controller.FIELD; otherwise FIELD=VALUE sets
       plant.FIELD of diagrams/paper_ramp.yaml; p.FIELD=VALUE a GaitParams field)
"""
import sys
from pathlib import Path

import numpy as np

from drake_gait import metrics as M
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parents[2] / "diagrams"

base = sys.argv[1] if len(sys.argv) > 1 else "planar"
kw = dict(a.split("=") for a in sys.argv[2:] if "=" in a)
balance = "balance" in sys.argv[2:]
overrides = {"plant.base": base}
if balance:
    overrides["controller"] = {"_tag": "!PitchBalance", **{k: float(v) for k, v in kw.items() if not k.startswith("p.")}}
else:
    overrides |= {f"plant.{k}": float(v) for k, v in kw.items() if not k.startswith("p.")}
# p.<field>=value sets a GaitParams field (p.circular_blend=1, p.speed_filter_time_constant=0.5)
overrides |= {f"params.{k[2:]}": (v == "1" if k[2:] in ("circular_blend", "smooth_kernel") else float(v))
              for k, v in kw.items() if k.startswith("p.")}
loaded = load_scenario(DIAGRAMS / "paper_ramp.yaml", overrides)
run = simulate(loaded, record=False)
print(f"base {base} controller {loaded.scenario.controller}: fallen {run.fall.fallen} at {run.fall.time:.2f} s "
      f"({run.fall.reason}); realtime factor {run.realtime_factor:.2f}; distance {M.distance(run.column('x')):.2f} m")
print("overall", M.contact_agreement(run.contact, run.stance))
for g, s in M.band_summary(run.t, run.command, run.column("x"), run.contact, run.stance,
                           loaded.gait_params, height=run.foot_height).items():
    if s is None:
        print(g, "not reached")
        continue
    ca = s["contact_agreement"]
    print(f"{g:18s} {s['window'][0]:5.2f}-{s['window'][1]:5.2f} s cmd {s['mean_command']:.2f} m/s "
          f"v {s['mean_speed']:.2f} agree {ca['overall']:.3f} {np.round(list(ca['per_foot'].values()), 2)} "
          f"order {s['footfall_order']} expected {s['expected_order']} err {np.round(s['phase_errors'], 2)}")
print("max |pitch| deg", np.degrees(np.abs(run.column("pitch")).max()).round(1),
      "max |roll| deg", np.degrees(np.abs(run.column("roll")).max()).round(1))
