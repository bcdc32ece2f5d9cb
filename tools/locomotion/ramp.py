"""Run the paper's ramp (0 -> 4.5 m/s over 20 s) through the closed loop and print per-band metrics.

usage: .venv/bin/python tools/locomotion/ramp.py [planar|free] [balance] [balance_kp=0.5 ...] [p.circular_blend=1 ...]
"""
import sys

import numpy as np

from drake_gait import metrics as M
from drake_gait.closed_loop import PlantConfig, simulate
from drake_gait.core.params import GaitParams
from drake_gait.core.profiles import paper_ramp

base = sys.argv[1] if len(sys.argv) > 1 else "planar"
kw = dict(a.split("=") for a in sys.argv[2:] if "=" in a)
cfg = PlantConfig(base=base, balance="balance" in sys.argv[2:],
                  **{k: float(v) for k, v in kw.items() if not k.startswith("p.")})
# p.<field>=value sets a GaitParams field (p.circular_blend=1, p.speed_filter_time_constant=0.5)
params = GaitParams(**{k[2:]: (v == "1" if k[2:] in ("circular_blend", "smooth_kernel") else float(v))
                       for k, v in kw.items() if k.startswith("p.")})
prof = paper_ramp()
run = simulate(prof, prof.duration, cfg, params)
print(f"base {base} balance {cfg.balance}: fallen {run.fall.fallen} at {run.fall.time:.2f} s ({run.fall.reason}); "
      f"realtime factor {run.realtime_factor:.2f}; distance {M.distance(run.column('x')):.2f} m")
print("overall", M.contact_agreement(run.contact, run.desired_stance))
for g, s in M.band_summary(run.t, run.speed_command, run.column("x"), run.contact, run.desired_stance,
                           params, height=run.foot_height).items():
    if s is None:
        print(g, "not reached")
        continue
    ca = s["contact_agreement"]
    print(f"{g:18s} {s['window'][0]:5.2f}-{s['window'][1]:5.2f} s cmd {s['mean_command']:.2f} m/s "
          f"v {s['mean_speed']:.2f} agree {ca['overall']:.3f} {np.round(list(ca['per_foot'].values()), 2)} "
          f"order {s['footfall_order']} expected {s['expected_order']} err {np.round(s['phase_errors'], 2)}")
print("max |pitch| deg", np.degrees(np.abs(run.column("pitch")).max()).round(1),
      "max |roll| deg", np.degrees(np.abs(run.column("roll")).max()).round(1))
