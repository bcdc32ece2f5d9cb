"""Is the stack's plan (the retargeted trunk and COM over a scenario) dynamically feasible on its contact schedule?

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/plan_feasibility.py diagrams/paper_ramp_stack.yaml

Per gait band: the ground force the plan's COM acceleration needs, m (c'' + g), against what its feet may give: none
in flight (no foot down), fz >= 0, |fx| <= mu fz (mu = the MPC's); and the moment about the COM its pitch and its legs'
swing need, against what the feet down can give with that force. Prints the shares of samples beyond them, and the
plan's speed against the command. ``--set`` overrides scenario keys (e.g. controller.retarget.force_weight=0).
"""
from __future__ import annotations

import argparse

import numpy as np
import yaml

from drake_gait.control.stack import pitch_bounds, smooth
from drake_gait.core.generator import generate
from drake_gait.run import build
from drake_gait.scenario import load_scenario


def main(path: str, sets: list[str], sigma: float) -> None:
    overrides = {"meshcat.record": False}
    for item in sets:
        k, v = item.split("=", 1)
        overrides[k] = yaml.safe_load(v)
    loaded = load_scenario(path, overrides)
    stack = build(loaded).diagram.GetSubsystemByName("stack")
    plan, spec = stack.plan, stack.spec
    mu = stack.gains.mpc.friction
    dt = plan.dt
    # the plan's COM is sampled every few samples and interpolated linearly: differentiate it smoothed
    acc = np.gradient(np.gradient(smooth(plan.com, sigma, dt), dt, axis=0), dt, axis=0)
    zdd = np.gradient(np.gradient(plan.trunk[:, 1], dt), dt)
    print(f"deviation {plan.deviation:.4f} rad; trunk z'' p95 {np.percentile(np.abs(zdd), 95):.1f} m/s^2")
    weight = spec.mass * 9.81
    f = spec.mass * (acc + np.array([0.0, 9.81])) / weight  # the ground force the COM needs, body weights
    n_down = plan.stance.sum(axis=1)
    p = loaded.gait_params
    _, v = loaded.profile.sample(p.sample_period, loaded.duration + 1.0)
    traj = generate(v, p)
    names = ("walk", "trot", "canter", "transverse", "rotary")
    n = min(len(traj.t), len(f))
    gait = np.array([names[i] for i in np.argmax(traj.likelihoods, axis=1)])[:n]
    pf = pitch_feasibility(plan, spec, mu)
    for g in dict.fromkeys(gait):
        s = gait == g
        flight = s & (n_down[:n] == 0)
        in_flight = np.mean(np.linalg.norm(f[:n][flight], axis=1)) if flight.any() else 0.0
        pull = np.mean(f[:n][s, 1] < 0)
        slide = np.mean(np.abs(f[:n][s, 0]) > mu * np.maximum(f[:n][s, 1], 0))
        print(f"{g:11s} flight {flight.sum() / s.sum():.2f} (|f| there {in_flight:.2f} W)  fz < 0 {pull:.2f}  "
              f"|fx| > mu fz {slide:.2f}  fz {f[:n][s, 1].min():.2f}..{f[:n][s, 1].max():.2f} W  "
              f"plan speed / command {np.mean(plan.com_rate[:n][s, 0]) / np.mean(v[:n][s]):.2f}")
        over = pf["over"][:n][s]
        print(f"{'':11s} pitch: moment needed p95 {np.percentile(np.abs(pf['need'][:n][s]), 95):.0f} N m, beyond the feet's "
              f"reach in {np.mean(over > 1.0):.2f} of samples, by {np.mean(over):.1f} N m on average "
              f"(the legs' share p95 {np.percentile(np.abs(pf['legs'][:n][s]), 95):.0f} N m)")


def pitch_feasibility(plan, spec, mu: float) -> dict:
    """Per sample: the ground moment about the COM the plan needs (``I theta'' + dL_legs/dt``, N m, nose up), the
    legs' share, and how far it is beyond what the feet down can give
    (:func:`drake_gait.control.stack.pitch_bounds` at full width), N m."""
    b = pitch_bounds(plan, spec, mu, margin=1.0)
    acc = np.gradient(smooth(plan.pitch_rate, 0.01, plan.dt), plan.dt)
    legs = smooth(plan.leg_momentum_rate, 0.01, plan.dt)
    over = spec.pitch_inertia * (np.maximum(acc - b[:, 1], 0.0) + np.maximum(b[:, 0] - acc, 0.0))
    return {"need": spec.pitch_inertia * acc + legs, "legs": legs, "over": over}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE scenario override (YAML value)")
    ap.add_argument("--sigma", type=float, default=0.01, help="the COM's smoothing before differentiation, s")
    a = ap.parse_args()
    main(a.scenario, a.set, a.sigma)
