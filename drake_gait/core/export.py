"""CSV export of an offline trajectory, with the column names every tool of the project uses."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .generator import GaitTrajectory
from .params import GAITS, JOINT_NAMES, LEGS


def trajectory_columns() -> list[str]:
    return (["t", "speed"] + [f"q_{j}" for j in JOINT_NAMES] + [f"qdot_{j}" for j in JOINT_NAMES]
            + [f"phi_{leg}" for leg in LEGS] + [f"stance_{leg}" for leg in LEGS]
            + [f"offset_{leg}" for leg in LEGS] + [f"likelihood_{g}" for g in GAITS] + ["t_cycle", "duty"])


def trajectory_table(traj: GaitTrajectory) -> np.ndarray:
    """One row per sample, columns as :func:`trajectory_columns` (speed = the speed the equations used)."""
    return np.column_stack([traj.t, traj.speed, traj.q, traj.qdot, traj.phases, traj.stance.astype(float),
                            traj.offsets, traj.likelihoods, traj.t_cycle, traj.duty])


def write_trajectory_csv(traj: GaitTrajectory, path: str | Path) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = trajectory_table(traj)
    stance_cols = {i for i, c in enumerate(trajectory_columns()) if c.startswith("stance_")}
    fmt = ["%d" if i in stance_cols else "%.17g" for i in range(table.shape[1])]
    np.savetxt(path, table, delimiter=",", header=",".join(trajectory_columns()), comments="", fmt=fmt)
