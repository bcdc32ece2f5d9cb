"""Exploration beyond the paper: make the paper's foot paths kinematically consistent, then walk.

The paper's references on Table 3's legs sweep the front foot 0.48 m and the hind foot
0.25 * s_H m per stance at heights that vary by 4-10 cm (findings.md, findings 2-3). This
script keeps each foot's paw angle and the *shape* of its swing, but sets every stance foot on a
flat line ``height`` below its joint, sweeping the same ``sweep`` (m) linearly in phase about the
paper's mid-stance position; the swing path is the paper's plus a correction blended linearly
between its end points, with ``clearance`` (m) of extra lift. Upper and middle joints come from a
two-link inverse kinematics on the reference's branch. It then runs the closed loop: the scenario
(diagrams/walk.yaml at SPEED, or diagrams/paper_ramp.yaml) through drake_gait.run.simulate with the
shaped references played back by closed_loop.trajectory_generator in place of the GaitGenerator.

usage: .venv/bin/python experiments/locomotion/consistent_stance.py SPEED [DURATION] [HEIGHT] [SWEEP]
       (SPEED "ramp" runs the paper's ramp)
"""

import dataclasses
import sys
from pathlib import Path

import numpy as np

from drake_gait import metrics as M
from drake_gait.closed_loop import trajectory_generator
from drake_gait.core.generator import generate
from drake_gait.core.params import LEGS
from drake_gait.model import QUADRUPED_JOINT_MAP, leg_lengths
from drake_gait.run import simulate, speed_source
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parents[2] / "diagrams"


def _fk(a1, a2, a3, lengths):
    l1, l2, l3 = lengths
    return (l1 * np.sin(a1) + l2 * np.sin(a2) + l3 * np.sin(a3),
            -(l1 * np.cos(a1) + l2 * np.cos(a2) + l3 * np.cos(a3)))


def _ik2(px, pz, l1, l2, a1_ref, a2_ref):
    c = np.clip((px * px + pz * pz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0, 1.0)
    rel, base = np.arccos(c), np.arctan2(px, -pz)
    sols = []
    for s in (1.0, -1.0):
        k = np.arctan2(l2 * np.sin(s * rel), l1 + l2 * np.cos(s * rel))
        sols.append((base - k, base - k + s * rel))
    pick = (np.abs(sols[0][0] - a1_ref) + np.abs(sols[0][1] - a2_ref)
            <= np.abs(sols[1][0] - a1_ref) + np.abs(sols[1][1] - a2_ref))
    return np.where(pick, sols[0][0], sols[1][0]), np.where(pick, sols[0][1], sols[1][1])


def consistent_stance(traj, height=0.37, sweep=0.4, clearance=0.05):
    """A copy of a GaitTrajectory with shaped q, qdot (paper convention)."""
    q = QUADRUPED_JOINT_MAP.to_model(traj.q)
    n = len(traj.t)
    q_new = q.copy()
    for i, leg in enumerate(LEGS):
        lengths = leg_lengths(leg)
        fwd = -np.cumsum(q[:, 3 * i:3 * i + 3], axis=-1)
        a1, a2, a3 = fwd[:, 0], fwd[:, 1], fwd[:, 2]
        x, z = _fk(a1, a2, a3, lengths)
        phi = traj.phases[:, i]
        stance = phi < np.pi
        centre = 0.5 * (x[stance].max() + x[stance].min())
        x_st = centre + sweep * (0.5 - phi / np.pi)
        # reference positions at this swing's lift-off and next touchdown
        ends = {k: np.full(n, np.nan) for k in ("x_lo", "z_lo", "x_td", "z_td")}
        starts = np.flatnonzero(~stance[1:] & stance[:-1]) + 1
        stops = np.flatnonzero(stance[1:] & ~stance[:-1]) + 1
        segments = [(s0, int(stops[stops > s0][0]) if (stops > s0).any() else n) for s0 in starts]
        if not stance[0]:
            segments.insert(0, (0, int(stops[0]) if stops.size else n))
        for s0, e0 in segments:
            e = min(e0, n - 1)
            ends["x_lo"][s0:e0], ends["z_lo"][s0:e0] = x[s0], z[s0]
            ends["x_td"][s0:e0], ends["z_td"][s0:e0] = x[e], z[e]
        u = np.clip((phi - np.pi) / np.pi, 0.0, 1.0)
        x_sw = x + (1 - u) * (centre - sweep / 2 - ends["x_lo"]) + u * (centre + sweep / 2 - ends["x_td"])
        z_sw = z + (1 - u) * (-height - ends["z_lo"]) + u * (-height - ends["z_td"]) + clearance * np.sin(np.pi * u)
        xt, zt = np.where(stance, x_st, x_sw), np.where(stance, -height, z_sw)
        b1, b2 = _ik2(xt - lengths[2] * np.sin(a3), zt + lengths[2] * np.cos(a3), lengths[0], lengths[1], a1, a2)
        q_new[:, 3 * i], q_new[:, 3 * i + 1], q_new[:, 3 * i + 2] = -b1, -(b2 - b1), -(a3 - b2)
    q_paper, qdot_paper = QUADRUPED_JOINT_MAP.to_paper(q_new, np.gradient(q_new, traj.t, axis=0))
    return dataclasses.replace(traj, q=q_paper, qdot=qdot_paper)


def main() -> None:
    speed = sys.argv[1] if len(sys.argv) > 1 else "2.69"
    duration = float(sys.argv[2]) if len(sys.argv) > 2 else 3.0
    height = float(sys.argv[3]) if len(sys.argv) > 3 else 0.37
    sweep = float(sys.argv[4]) if len(sys.argv) > 4 else 0.4
    if speed == "ramp":
        loaded = load_scenario(DIAGRAMS / "paper_ramp.yaml")
    else:
        loaded = load_scenario(DIAGRAMS / "walk.yaml", {"profile": f"constant:{speed}", "duration": duration})
    _, _, v = speed_source(loaded)
    traj = consistent_stance(generate(v, loaded.gait_params), height, sweep)
    run = simulate(loaded, record=False, generator=trajectory_generator(traj))
    profile = speed == "ramp"
    sel = run.t >= (0.0 if profile else 1.0)
    agree = M.contact_agreement(run.contact[sel], run.stance[sel])
    print(f"fall {run.fall.fallen} {run.fall.reason} speed {M.mean_speed(run.t[sel], run.column('x')[sel]):.2f} m/s "
          f"agreement {agree['overall']:.3f} max |pitch| {np.degrees(np.abs(run.column('pitch')[sel]).max()):.1f} deg")


if __name__ == "__main__":
    main()
