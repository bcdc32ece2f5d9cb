"""Two rounds of the stack's robustness campaigns side by side, run by run.

    python3 experiments/stack/compare_campaigns.py td ji     # out/td_stack_robustness*/ against out/ji_stack_robustness*/

Each round is the four files campaigns/stack_robustness{,_plant,_mass,_push}.yaml run into out/<prefix>_<file>/.
Prints per run: the fall time (or "no"), distance, speed ratio, contact agreement, joints against the generator's;
then the time upright summed over the runs and the count without a fall.
"""

from __future__ import annotations

import glob
import json
import sys

FILES = ("stack_robustness", "stack_robustness_plant", "stack_robustness_mass", "stack_robustness_push")


def load(prefix: str) -> dict:
    out = {}
    for name in FILES:
        for path in sorted(glob.glob(f"out/{prefix}_{name}/runs/*/run.json")):
            d = json.load(open(path))
            out[name.replace("stack_robustness", "") + " " + json.dumps(d["values"], sort_keys=True)] = d["row"]
    return out


def cell(r) -> str:
    if r is None:
        return "-"
    fall = "no" if not r["fell"] else f"{r['fall_time']:.1f}"
    return (f"{fall:>4s} d {r['distance_m']:5.1f} sr {r['speed_ratio']:5.2f} ag {r['contact_agreement']:.2f} "
            f"j {r['joint_rms_rad']:.3f}")


def upright(r) -> float:
    return 0.0 if r is None else (r["fall_time"] if r["fell"] else r["duration_s"])


def main(a_prefix: str, b_prefix: str) -> None:
    a, b = load(a_prefix), load(b_prefix)
    for key in sorted(set(a) | set(b)):
        print(f"{key[:72]:72s} | {cell(a.get(key)):44s} | {cell(b.get(key))}")
    for prefix, runs in ((a_prefix, a), (b_prefix, b)):
        print(f"{prefix}: {len(runs)} runs, {sum(not r['fell'] for r in runs.values())} without a fall, "
              f"{sum(upright(r) for r in runs.values()):.0f} s upright")


if __name__ == "__main__":
    main(*sys.argv[1:3])
