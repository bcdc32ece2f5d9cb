"""PNGs of ``drake-gait fit``: data against the fitted basis functions, per joint, in the style of the
paper's Fig. 4 (joint angle over the scaled gait cycle, stance [0, pi) shaded) with the time trace
beside it. Matplotlib through ``Figure`` on the Agg canvas (no pyplot state)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .core.fitting import FitResult, basis_value  # noqa: E402
from .core.params import BASIS_JOINTS, FRONT_JOINTS, LEGS, leg_joints  # noqa: E402

DPI = 110
MAX_POINTS = 4000  # scatter points per panel: enough to show the spread, few enough to stay legible
_EQ = {"shoulder": 2, "elbow": 3, "wrist": 4, "hip": 5, "knee": 6, "hock": 7}


def _pi_ticks(ax) -> None:
    ax.set_xticks(np.arange(5) * np.pi / 2, ["0", "π/2", "π", "3π/2", "2π"])


def _joint_samples(result: FitResult, joint: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(phi, speed, q) of every fitted sample of ``joint``, both legs pooled."""
    d = result.data
    phis, vs, qs = [], [], []
    for leg in LEGS:
        col = f"q_{leg}_{joint}"
        if col in d.q and leg in result.phases and joint in leg_joints(leg):
            ok = np.isfinite(result.phases[leg])
            phis.append(result.phases[leg][ok])
            vs.append(d.speed[ok])
            qs.append(d.q[col][ok])
    return np.concatenate(phis), np.concatenate(vs), np.concatenate(qs)


def _q_scale(result: FitResult, joint: str) -> float:
    return result.params.q_front if joint in FRONT_JOINTS else result.params.q_hind


def _phase_panel(ax, result: FitResult, joint: str, rng: np.random.Generator) -> None:
    phi, v, q = _joint_samples(result, joint)
    pick = rng.choice(len(phi), size=min(MAX_POINTS, len(phi)), replace=False)
    ax.axvspan(0, np.pi, color="0.9", zorder=0, label="stance [0, π)")
    sc = ax.scatter(phi[pick], q[pick], c=v[pick], s=3, cmap="viridis", alpha=0.5, lw=0, label="data", zorder=1)
    grid = np.linspace(0.0, 2.0 * np.pi, 361)
    b = result.params.basis[joint]
    for vv, ls in zip(np.quantile(v, [0.0, 0.5, 1.0]), ("-", "--", "-.")):
        ax.plot(grid, basis_value(b, _q_scale(result, joint), grid, vv), color="k", ls=ls, lw=1.4,
                label=f"fit, v = {vv:.2f} m/s", zorder=2)
    ax.set_xlim(0, 2 * np.pi)
    _pi_ticks(ax)
    ax.set_xlabel("scaled gait cycle φ (rad): stance [0, π), swing [π, 2π)")
    ax.set_ylabel("joint angle (rad)")
    ax.set_title(f"{joint}, eq ({_EQ[joint]}): residual RMS {result.residual_rms[joint]:.3g} rad", fontsize=10)
    ax.grid(alpha=0.3)
    ax.figure.colorbar(sc, ax=ax, label="speed (m/s)")


def _time_panel(ax, result: FitResult, joint: str) -> None:
    d = result.data
    for leg in LEGS:
        col = f"q_{leg}_{joint}"
        if col not in d.q or leg not in result.phases:
            continue
        phi = result.phases[leg]
        model = basis_value(result.params.basis[joint], _q_scale(result, joint), phi, d.speed)
        step = max(1, len(d.t) // 20000)
        ax.plot(d.t[::step], d.q[col][::step], color="0.55", lw=1.6, label=f"data {leg.upper()}")
        ax.plot(d.t[::step], model[::step], color="tab:red", lw=0.8, label=f"fit {leg.upper()}")
        break  # one leg: the other of the pair is the same curve, shifted by its footfall offset
    ax.set_xlabel("t (s)")
    ax.set_ylabel("joint angle (rad)")
    ax.set_title("time domain (no fit outside complete cycles: their phase is unknown)", fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)


def write_fit_figures(result: FitResult, out_dir: Path) -> list[Path]:
    """``fit_<joint>.png`` per fitted joint and ``fit_basis.png`` (all joints, Fig. 4 layout)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)  # a fixed subsample: the same data give the same picture
    joints = [j for j in BASIS_JOINTS if j in result.residual_rms]
    paths = []
    for joint in joints:
        fig = Figure(figsize=(13, 4.5), layout="constrained")
        ax_phase, ax_time = fig.subplots(1, 2, width_ratios=(1, 1.3))
        _phase_panel(ax_phase, result, joint, rng)
        ax_phase.legend(fontsize=7, loc="best")
        _time_panel(ax_time, result, joint)
        fig.suptitle(f"drake-gait fit: {joint} (data {result.data.source})")
        paths.append(out_dir / f"fit_{joint}.png")
        fig.savefig(paths[-1], dpi=DPI)
    fig = Figure(figsize=(15, 8), layout="constrained")
    axs = fig.subplots(2, 3)
    for ax, joint in zip(axs.flat, BASIS_JOINTS):
        if joint in joints:
            _phase_panel(ax, result, joint, rng)
        else:
            ax.set_axis_off()
            ax.set_title(f"{joint}: not fitted", fontsize=10)
    fig.suptitle(f"Fitted cyclic basis functions, eqs (2)-(9): q_F = {result.params.q_front:.4g} s/m, "
                 f"q_H = {result.params.q_hind:.4g} s/m")
    paths.append(out_dir / "fit_basis.png")
    fig.savefig(paths[-1], dpi=DPI)
    return paths
