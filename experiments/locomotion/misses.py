"""Where a scenario's measured contact disagrees with the desired stance (findings.md, finding 19).

For every gait band, per foot: the fraction of samples with desired stance but no measured contact
("miss") and with contact in desired swing ("drag"); for the misses, the measured foot height
(median and 90th percentile, mm above the ground) and how many separate stretches they form; and the
contact-only footfall order beside the order of footfalls that were steps (metrics.touchdowns).

usage: .venv/bin/python experiments/locomotion/misses.py experiments/locomotion/whole_body/paper_ramp_whole_body.yaml [KEY=value ...]
       (KEY a dotted scenario key: plant.friction, controller.gains.kz, controller.bands.0.joints.plan, ...)
"""
import sys

import numpy as np

from drake_gait import metrics as M
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario


def stretches(mask: np.ndarray) -> int:
    return int(np.sum(np.diff(np.concatenate([[0], mask.astype(int)])) == 1))


def main() -> None:
    over = {a.split("=")[0]: float(a.split("=")[1]) for a in sys.argv[1:] if "=" in a}
    for path in (a for a in sys.argv[1:] if "=" not in a):
        loaded = load_scenario(path, over)
        r = simulate(loaded, record=False)
        c, d, h = r.contact > 0.5, r.stance > 0.5, r.foot_height
        print(f"{loaded.name} {over}: fall {r.fall.fallen} {r.fall.time:.3f}")
        for gait, m in M.band_mask(r.command).items():
            w = M.mask_window(r.t, m)
            if w is None:
                continue
            sel = (r.t >= w[0]) & (r.t <= w[1])
            print(f"  {gait} {w[0]:.2f}-{w[1]:.2f} s: order {M.footfall_order(r.contact, r.t, w)} (contact alone), "
                  f"{M.footfall_order(r.contact, r.t, w, height=h)} (steps), Table 2 {M.expected_order(gait)}")
            for i, leg in enumerate(M.LEGS):
                miss = sel & d[:, i] & ~c[:, i]
                drag = sel & ~d[:, i] & c[:, i]
                hm = h[miss, i] * 1e3 if miss.any() else np.array([np.nan])
                print(f"    {leg}: miss {miss.sum() / sel.sum():.3f} in {stretches(miss)} stretches, foot at "
                      f"{np.median(hm):.1f} mm (p90 {np.percentile(hm, 90):.1f}); drag {drag.sum() / sel.sum():.3f}")


if __name__ == "__main__":
    main()
