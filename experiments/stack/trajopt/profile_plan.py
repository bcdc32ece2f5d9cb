"""Experiment: the dynamic retargeting (drake_gait/control/dynamic_plan.py) of a scenario's profile, on its own,
saved for the trackers (track_plan.py, track_lqr.py, track_wbc.py).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/trajopt/profile_plan.py SCENARIO.yaml [--duration T]
        [--knot 0.02] [--window 1.2] [--step 0.6] [--friction 0.6] [--speed-weight 1.0] [--force-weight 1e-5]
        [--torque-weight 0] [--force-rate-weight 0] [--clearance 0] [--landing-speed 1000] [--f-max 2000]
        [--iterations 300] [--out out/profile_plan.npz] [KEY=VALUE ...]

The options are DynamicPlanConfig's fields; their defaults here are the first study's (no torque or force-rate cost,
no floor, no landing bound), so that the commands in experiments/stack/README.md give its numbers. The product's
defaults (``controller: !Stack {dynamic_plan: {enabled: true}}``) are the README's "Plans the robot can follow".
The plan spans the scenario's duration (the stack's own plan a second more). Prints every window, then the
windows not solved, the largest base-row residual and torque share, the joints' deviation and the speed per gait
band. Saves ``t, q, v, forces, tau, stance, q_gen, v_cmd, h, scenario``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_gait.control.dynamic_plan import DynamicPlanConfig, optimise
from drake_gait.control.stack import reference_plan
from drake_gait.core import generate
from drake_gait.core.params import GAITS
from drake_gait.model import add_quadruped
from drake_gait.robots import table3
from drake_gait.scenario import load_scenario


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--knot", type=float, default=0.02)
    ap.add_argument("--window", type=float, default=1.2)
    ap.add_argument("--step", type=float, default=0.6)
    ap.add_argument("--friction", type=float, default=0.6)
    ap.add_argument("--speed-weight", type=float, default=1.0)
    ap.add_argument("--force-weight", type=float, default=1e-5)
    ap.add_argument("--torque-weight", type=float, default=0.0)
    ap.add_argument("--force-rate-weight", type=float, default=0.0)
    ap.add_argument("--clearance", type=float, default=0.0)
    ap.add_argument("--landing-speed", type=float, default=1000.0)
    ap.add_argument("--f-max", type=float, default=2000.0)
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--out", default="out/profile_plan.npz")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args(argv)
    cfg = DynamicPlanConfig(enabled=True, knot=args.knot, window=args.window, step=args.step, friction=args.friction,
                            speed_weight=args.speed_weight, force_weight=args.force_weight,
                            torque_weight=args.torque_weight, force_rate_weight=args.force_rate_weight,
                            clearance=args.clearance, landing_speed=args.landing_speed, f_max=args.f_max,
                            iterations=args.iterations)
    cfg.validate()
    overrides = dict(kv.split("=", 1) for kv in args.overrides)
    overrides["meshcat.record"] = False
    if args.duration is not None:
        overrides["duration"] = args.duration
    loaded = load_scenario(args.scenario, overrides)
    spec = table3()
    plant = MultibodyPlant(0.0)
    model = add_quadruped(plant, "planar")
    plant.Finalize()
    p = loaded.gait_params
    _, vel = loaded.profile.sample(p.sample_period, loaded.duration)
    traj = generate(vel, p)
    kinematic = reference_plan(traj, spec, plant, model, loaded.scenario.controller.retarget)
    vx0 = float(vel[0]) if loaded.scenario.plant.initial_speed_from_command else 0.0
    dyn = optimise(traj, spec, plant, model, kinematic, cfg, vx0, log=print)
    effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
    h = cfg.knot
    print(f"total {dyn.seconds:.0f} s; windows not solved: {dyn.not_solved or 'none'}")
    print(f"largest base-row residual {dyn.residual:.1e} N (N m); largest |torque| / effort "
          f"{np.max(np.abs(dyn.tau[1:]) / effort):.2f}")
    idx = np.clip(np.round(dyn.t / p.sample_period).astype(int), 0, len(traj.t) - 1)
    v_cmd = np.asarray(vel)[idx]
    kin = np.asarray(kinematic.q)[idx] * np.asarray(spec.sign)
    print(f"over the run: joints {dyn.deviation:.3f} rad from the generator's (kinematic plan "
          f"{np.sqrt(np.mean((kin - dyn.q_generator) ** 2)):.3f}); distance {dyn.q[-1, 0] - dyn.q[0, 0]:.2f} m for a "
          f"command of {float(np.sum(v_cmd[1:] + v_cmd[:-1]) * h / 2):.2f} m")
    gait = np.asarray(traj.likelihoods)[idx].argmax(axis=1)
    for g in dict.fromkeys(gait.tolist()):
        m = gait == g
        print(f"  {GAITS[g]:>17}: joints {np.sqrt(np.mean((dyn.q[m][:, 3:] - dyn.q_generator[m]) ** 2)):.3f} rad, "
              f"speed {np.mean(dyn.v[m, 0]) / max(1e-9, np.mean(v_cmd[m])):.2f} of the command")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    np.savez(args.out, t=dyn.t, q=dyn.q, v=dyn.v, forces=dyn.forces, tau=dyn.tau, stance=dyn.stance,
             q_gen=dyn.q_generator, v_cmd=v_cmd, h=h, scenario=args.scenario)
    return 0


if __name__ == "__main__":
    sys.exit(main())
