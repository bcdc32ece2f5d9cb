"""Short walk/trot windows with the stance layer for several controller overrides, two at a time.

usage: .venv/bin/python experiments/locomotion/sweep.py [DURATION] "pd.kp=3000 pd.kd=100 gains.k_eff=1.5e4" "pd.kp=..." ...
Each argument is one configuration (space-separated keys of diagrams/walk_balanced.yaml's !StanceLayer controller);
prints walk (1.19 m/s) and trot (2.69 m/s) agreement overall and per foot (LF LH RF RH) over
1 s..DURATION, speed, peak pitch. (A grid of whole scenarios, with a results table: ``drake-gait
campaign``.)
"""
import sys
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from drake_gait import metrics as M
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parents[2] / "diagrams"


def one(job):
    spec, speed, duration = job
    overrides = {f"controller.{k}": float(v) for k, v in (a.split("=") for a in spec.split())}
    loaded = load_scenario(DIAGRAMS / "walk_balanced.yaml",
                           {**overrides, "profile": f"constant:{speed}", "duration": duration})
    run = simulate(loaded, record=False)
    sel = run.t >= 1.0
    a = M.contact_agreement(run.contact[sel], run.stance[sel])
    v = M.mean_speed(run.t[sel], run.column("x")[sel])
    return (f"{spec or 'default':50s} v={speed}: fall {run.fall.fallen} {run.fall.time:.2f} "
            f"agree {a['overall']:.3f} {np.round(list(a['per_foot'].values()), 3)} vx {v:.2f} "
            f"pitch {np.degrees(np.abs(run.column('pitch')[sel]).max()):.1f}")


def main() -> None:
    args = sys.argv[1:]
    duration = 2.5
    if args and "=" not in args[0] and args[0] != "":
        duration = float(args.pop(0))
    jobs = [(spec, speed, duration) for spec in args for speed in (1.19, 2.69)]
    with Pool(2) as pool:
        for line in pool.imap(one, jobs):
            print(line, flush=True)


if __name__ == "__main__":
    main()
