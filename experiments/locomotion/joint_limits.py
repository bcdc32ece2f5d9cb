"""How often a scenario's joint references sit at the model's joint limits (findings.md, finding 22).

Per gait band and leg: the samples of desired swing and, of those, how many have the first, second
and third joint's reference (the layer's output, or the generator's where there is no layer) at its
limit (``balance.joint_limits``: the robot spec's limits less a 0.02 rad margin), where the stance layer's
final clip holds it; and the band's range of the paper's and of the layer's LH knee reference.

usage: .venv/bin/python experiments/locomotion/joint_limits.py experiments/locomotion/whole_body/paper_ramp_whole_body.yaml [...]
"""
import sys

from drake_gait import metrics as M
from drake_gait.balance import joint_limits
from drake_gait.model import QUADRUPED_JOINT_MAP
from drake_gait.robots import table3
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario


def main() -> None:
    lim = joint_limits(table3())
    for path in sys.argv[1:]:
        r = simulate(load_scenario(path), record=False)
        q = r.desired_state[:, :12]
        paper = QUADRUPED_JOINT_MAP.sign * r.q_desired + QUADRUPED_JOINT_MAP.offset
        at = (q >= lim[:, 1] - 1e-6) | (q <= lim[:, 0] + 1e-6)
        print(f"{path}: fall {r.fall.fallen} {r.fall.time:.3f}")
        for gait, m in M.band_mask(r.command).items():
            if not m.any():
                continue
            cells = []
            for i, leg in enumerate(M.LEGS):
                swing = m & (r.stance[:, i] < 0.5)
                cells.append(f"{leg} {swing.sum()} swing, at limit " + "/".join(str(int(at[swing, 3 * i + k].sum()))
                                                                                 for k in range(3)))
            print(f"  {gait}: " + " | ".join(cells))
            print(f"    LH knee (model rad): paper {paper[m, 4].min():.2f}..{paper[m, 4].max():.2f}, "
                  f"reference {q[m, 4].min():.2f}..{q[m, 4].max():.2f} (limit {lim[4, 1]:.2f})")


if __name__ == "__main__":
    main()
