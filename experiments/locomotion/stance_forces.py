"""What pitches the trunk inside a time window of a scenario (findings.md, finding 22).

Every ``--every`` seconds from T0 to T1: the trunk pitch (deg, nose up positive) and pitch rate
(deg/s), the swing legs' shoulder/hip torques summed as the moment they put on the trunk (N m, nose
up positive: what the torque mode's ``swing_moment_ff`` and the stride plan know), the desired
stance, and per foot the measured ground force from the plant's contact results (world x, world z,
N) beside the vertical force the stance layer asked for.

usage: .venv/bin/python experiments/locomotion/stance_forces.py \
    experiments/locomotion/whole_body/paper_ramp_whole_body.yaml T0 T1 [--every 0.01]
"""
import argparse
import math
from pathlib import Path

import numpy as np

from drake_gait.model import LEGS, foot_link_names
from drake_gait.run import build, posed_simulator
from drake_gait.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", type=Path)
    ap.add_argument("t0", type=float)
    ap.add_argument("t1", type=float)
    ap.add_argument("--every", type=float, default=0.01)
    args = ap.parse_args()
    loaded = load_scenario(args.scenario)
    built = build(loaded, None)
    if built.loop.stance_layer is None:
        raise SystemExit(f"{args.scenario}: no stance layer (PlantConfig.stance_layer is false): no asked forces")
    sim = posed_simulator(loaded, built)
    ctx = sim.get_mutable_context()
    sim.Initialize()
    plant, layer = built.loop.plant, built.loop.stance_layer
    pctx, lctx = plant.GetMyContextFromRoot(ctx), layer.GetMyContextFromRoot(ctx)
    tctx = built.loop.trunk_state.GetMyContextFromRoot(ctx)
    feet = {int(plant.GetBodyByName(n, built.loop.model).index()): i for i, n in enumerate(foot_link_names())}
    t = args.t0
    sim.AdvanceTo(t)
    print("t s | pitch deg | rate deg/s | swing moment N m | stance | per foot: ground force x, z N / asked z N")
    while t < args.t1 - 1e-9:
        t = min(t + args.every, args.t1)
        sim.AdvanceTo(t)
        res = plant.get_contact_results_output_port().Eval(pctx)
        f = np.zeros((4, 2))
        for k in range(res.num_point_pair_contacts()):
            info = res.point_pair_contact_info(k)
            # contact_force() acts on body B; on body A it is the opposite
            for body, sign in ((info.bodyB_index(), 1.0), (info.bodyA_index(), -1.0)):
                leg = feet.get(int(body))
                if leg is not None:
                    f[leg] += sign * info.contact_force()[[0, 2]]
        trunk = built.loop.trunk_state.get_output_port().Eval(tctx)
        stance = layer.GetInputPort("stance").Eval(lctx)
        asked = layer.GetOutputPort("forces").Eval(lctx)
        moment = 0.0
        if layer.HasOutputPort("actuation"):
            tau = layer.GetOutputPort("actuation").Eval(lctx)
            moment = float(sum(tau[3 * i] for i in range(4) if stance[i] <= 0.5))
        # TrunkStateSensor's pitch is Drake's (nose down positive)
        print(f"{t:.3f} {math.degrees(-trunk[4]):6.1f} {math.degrees(-trunk[10]):6.0f} {moment:6.0f} "
              f"{stance.astype(int)} " + " ".join(f"{n.upper()} {f[i, 0]:5.0f} {f[i, 1]:5.0f} / {asked[i]:4.0f}"
                                                   for i, n in enumerate(LEGS)))


if __name__ == "__main__":
    main()
