"""The acceptance campaigns' runs as the campaign recorded them (``drake_gait.campaign``'s ids, run.json, metrics.json)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from drake_gait.campaign import load_spec, plan, run_dir, stored

ROOT = Path(__file__).resolve().parents[1]

#: issue 12's list, each campaign a part of it (campaigns/<name>.yaml); the first holds the paper ramp itself
CAMPAIGNS = ("receding_robustness_plant", "receding_robustness", "receding_robustness_mass", "receding_robustness_push")

#: the paper ramp (20 s, friction 1.0: the scenario's own values) in receding_robustness_plant's grid
RAMP = ("receding_robustness_plant", {"duration": 20.0, "plant.friction": 1.0})

#: issue 13's list on the free-floating 3-D robot (campaigns/<name>.yaml); the first holds the 3-D paper ramp
CAMPAIGNS_3D = ("receding_3d", "receding_3d_profiles", "receding_3d_turn", "receding_3d_push")

#: the 3-D paper ramp (20 s: the scenario's own length) in receding_3d's grid
RAMP_3D = ("receding_3d", {"duration": 20.0})


@dataclass(frozen=True)
class Run:
    id: str
    values: dict
    record: dict | None       # run.json: None if the campaign has not run it into this folder
    metrics: dict | None      # metrics.json: None if not run, or if the run raised

    @property
    def label(self) -> str:
        return " ".join(f"{k}={v}" for k, v in self.values.items())


def spec_path(name: str) -> Path:
    return ROOT / "campaigns" / f"{name}.yaml"


def command(name: str, out: Path) -> str:
    return f"drake-gait campaign campaigns/{name}.yaml --out {out / name} --workers 2"


def campaign_runs(name: str, out: Path) -> list[Run]:
    """Every variant of campaign ``name``, with what ``out/<name>/`` holds of it."""
    folder = Path(out) / name
    runs = []
    for v in plan(load_spec(spec_path(name)), folder):
        record = stored(folder, v.id)
        path = run_dir(folder, v.id) / "metrics.json"
        metrics = json.loads(path.read_text()) if record is not None and path.is_file() else None
        runs.append(Run(id=v.id, values=v.values, record=record, metrics=metrics))
    return runs


def summary_row(name: str, run: Run) -> str:
    """One line of the acceptance table: what the run did, or that it is missing."""
    head = f"{name:<26} {run.label[:58]:<58}"
    if run.record is None:
        return f"{head} not run"
    if run.metrics is None:
        return f"{head} raised: {run.record['row'].get('error')}"
    m = run.metrics
    fell = f"at {m['fall_time']:.2f} s" if m["fell"] else "no"
    feet = " ".join(f"{m['contact_agreement']['per_foot'][leg]:.2f}" for leg in ("lf", "lh", "rf", "rh"))
    row = (f"{head} {fell:<14} {m['distance_m']:6.1f} {m['mean_speed_mps']['overall']['ratio']:5.2f} "
           f"{feet:<22} {m['joint_rms_error_rad']['overall']:6.3f}")
    d3 = m.get("three_d")
    if d3:  # the free base's: lateral drift over the distance, heading change, yaw rate after 2 s
        drift, rate = d3["lateral_drift"]["ratio"], d3["yaw_rate_radps"]["measured"]
        row += (f"  drift {100 * drift:.1f} %  heading {math.degrees(d3['heading_change_rad']):+.1f} deg"
                + (f"  yaw rate {rate:+.3f} rad/s" if rate is not None else ""))
    return row


def require(name: str, run: Run, out: Path) -> Run:
    """``run`` of campaign ``name``, failing the test (naming the command that makes it) if it is not recorded in
    ``out`` or raised."""
    import pytest

    if run.record is None:
        pytest.fail(f"{name}: run {run.label} ({run.id}) is not recorded in {out / name}: {command(name, out)}")
    if run.metrics is None:
        pytest.fail(f"{name}: run {run.label} ({run.id}) raised: {run.record['row'].get('error')}")
    return run


def find(name: str, vid: str, out: Path) -> Run:
    """Campaign ``name``'s run ``vid`` as ``out`` holds it (see :func:`require`)."""
    return require(name, next(r for r in campaign_runs(name, out) if r.id == vid), out)


def cases(names, out: Path = ROOT / "out" / "acceptance"):
    """(campaign, run id) of every variant of the campaigns ``names``, as their specs define them (the folder only
    decides where their random profiles are written), for ``pytest.mark.parametrize``."""
    import pytest

    for name in names:
        for run in campaign_runs(name, out):
            yield pytest.param(name, run.id, id=f"{name}:{run.label}")


def variant_metrics(name: str, values: dict, out: Path) -> dict:
    """metrics.json of campaign ``name``'s one variant with ``values`` (see :func:`require`)."""
    matches = [r for r in campaign_runs(name, out) if r.values == values]
    assert len(matches) == 1, f"{name} has no single variant {values}"
    return require(name, matches[0], out).metrics
