"""``drake-gait run SCENARIO --out DIR``: simulate a scenario and write its report folder.

The folder holds:

* ``animation.html`` -- the run as a self-contained Meshcat animation (when the scenario records);
* ``diagram.svg`` / ``diagram.dot`` -- the block diagram (Graphviz);
* ``speed.png``, ``joints.png``, ``footfalls.png`` -- commanded vs achieved forward speed, desired vs
  measured joint angles, desired stance vs measured foot contact (the paper's Figure 19);
* ``torque.png``, ``trunk.png`` -- joint torques against their effort limits, trunk pitch (the fall
  criterion) and height;
* on the free base also ``attitude.png`` (roll, pitch and yaw against time, the fall bounds) and ``path.png``
  (the trunk's path seen from above), and metrics.json's ``three_d`` section (:func:`three_d_metrics`);
* ``metrics.json`` -- the numbers (see :func:`compute_metrics`; its ``units`` map gives every key's unit),
  ``logs.npz`` / ``logs.csv`` -- the logged signals;
* ``index.html`` -- one page linking all of the above.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import metrics  # noqa: E402
from .closed_loop import TRUNK_STATE_NAMES  # noqa: E402
from .core.params import GAITS, JOINT_NAMES, LEGS  # noqa: E402
from .model import QUADRUPED_JOINT_MAP  # noqa: E402
from .run import RunResult, simulate  # noqa: E402
from .scenario import load_scenario  # noqa: E402

ARTEFACTS = ("animation.html", "diagram.svg", "diagram.dot", "speed.png", "joints.png", "footfalls.png",
             "torque.png", "trunk.png", "metrics.json", "logs.npz", "logs.csv", "index.html")
#: the free base's extra plots (written beside ARTEFACTS when ``plant.base`` is ``free``)
ARTEFACTS_3D = ("attitude.png", "path.png")
_GAIT_COLOURS = ("#1f77b4", "#2ca02c", "#ff7f0e", "#d62728", "#9467bd")


def _col(run: RunResult, name: str) -> np.ndarray:
    return run.trunk[:, TRUNK_STATE_NAMES.index(name)]


def _finite(x):
    """JSON has no NaN or infinity: they become null."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def compute_metrics(run: RunResult) -> dict:
    """Everything ``metrics.json`` reports, from the logs of ``run`` (up to its end or its fall).

    * ``fell`` / ``fall_time`` / ``fall_reason``: the fall monitor's verdict; ``fall_criterion`` states it.
    * ``distance_m``: trunk x at the last log minus at the first.
    * ``mean_speed_mps``: overall and per gait band (the commanded speed inside the gait's plateau of
      eqs 11-13, its longest contiguous stretch): mean commanded speed, achieved (trunk displacement
      over that stretch divided by its duration) and achieved / commanded.
    * ``joint_rms_error_rad``: RMS of measured minus desired joint angle, per joint and over all 12.
    * ``contact_agreement``: fraction of logged samples whose measured contact equals the desired
      stance, per foot and over all feet; also per band.
    * ``footfalls``: per band, the measured footfall order and phases against Table 2's. A footfall is
      a contact onset after at least 30 ms off the ground in which the foot rose at least
      ``metrics.MIN_LIFT`` (a foot that loses its load in place has not stepped); ``footfall_criterion``;
      ``contact_onset_order``: the order of every contact onset after 30 ms off, lifted or not.
    * ``joint_rms_error_rad.per_band``: the overall RMS inside each gait band (its samples, as the
      per-band contact agreement).
    * ``reference_deviation_rad``: RMS of the references the joints were driven toward (the logged
      ``desired_state``: a retargeting's or a stance layer's output) minus the generator's, overall and per
      band; 0 where the generator's own references drive the joints (eq 27).
    * ``peak_torque_nm``: max |net actuation|, per joint and overall.
    * ``torque_saturation``: fraction of samples at the effort limit (|torque| >= 99.5 % of it), per
      joint and overall, with the limits (``effort_limit_nm``); a peak torque equal to the limit means the
      joint saturated, this says how often.
    * ``realtime_factor``: simulated seconds per wall-clock second spent in ``AdvanceTo``.
    * ``units``: the unit of every key (dotted paths, ``<gait>``/``<joint>``/``<leg>`` for the names).
    """
    loaded = run.loaded
    params = loaded.gait_params
    t, x, cmd = run.t, _col(run, "x"), run.command
    overall_cmd = float(np.mean(cmd)) if len(cmd) else math.nan
    overall_ach = metrics.mean_speed(t, x)
    bands = metrics.band_summary(t, cmd, x, run.contact, run.stance, params, height=run.foot_height)
    speed_bands: dict = {}
    agreement_bands: dict = {}
    footfalls: dict = {}
    for gait in GAITS:
        b = bands.get(gait)
        if b is None:
            speed_bands[gait] = agreement_bands[gait] = footfalls[gait] = None
            continue
        ratio = b["mean_speed"] / b["mean_command"] if b["mean_command"] > 0 else math.nan
        speed_bands[gait] = {"commanded": b["mean_command"], "achieved": b["mean_speed"], "ratio": ratio,
                             "window_s": list(b["window"])}
        agreement_bands[gait] = b["contact_agreement"]
        footfalls[gait] = {"measured_order": b["footfall_order"], "expected_order": b["expected_order"],
                           "measured_phases": b["footfall_phases"], "phase_errors": b["phase_errors"],
                           # every contact onset after 30 ms off, lifted or not (a contact lost in place too)
                           "contact_onset_order": metrics.footfall_order(run.contact, t, b["window"])}
    rms_all = metrics.joint_rms(run.q_measured, run.q_desired)
    masks = metrics.band_mask(cmd, params)
    rms_bands = {g: (metrics.joint_rms(run.q_measured, run.q_desired, masks[g])["overall"]
                     if bands.get(g) is not None else None) for g in GAITS}
    # the references actually tracked, paper convention (QUADRUPED_JOINT_MAP: the planar model's)
    ds = np.asarray(run.desired_state)
    q_ref = QUADRUPED_JOINT_MAP.to_paper(ds[:, :12]) if ds.ndim == 2 and ds.shape[1] == 24 else run.q_desired
    dev_all = metrics.joint_rms(q_ref, run.q_desired)
    dev_bands = {g: (metrics.joint_rms(q_ref, run.q_desired, masks[g])["overall"] if bands.get(g) is not None else None)
                 for g in GAITS}
    peak = np.abs(run.torque).max(axis=0) if len(run.torque) else np.full(len(JOINT_NAMES), np.nan)
    limit = effort_limits(run)
    sat = metrics.torque_saturation(run.torque, limit)
    agreement = metrics.contact_agreement(run.contact, run.stance)
    scenario = loaded.scenario
    return _finite({
        "scenario": loaded.name,
        "description": scenario.description,
        "profile": scenario.profile,
        "generator": scenario.generator,
        "base": scenario.plant.base,
        "duration_s": loaded.duration,
        "simulated_s": run.sim_time,
        "log_samples": len(t),
        "fell": bool(run.fall.fallen),
        "fall_time": run.fall.time if run.fall.fallen else None,
        "fall_reason": run.fall.reason or None,
        "fall_criterion": run.fall.criterion.describe(),
        "distance_m": metrics.distance(x),
        "mean_speed_mps": {"overall": {"commanded": overall_cmd, "achieved": overall_ach,
                                       "ratio": overall_ach / overall_cmd if overall_cmd > 0 else math.nan},
                           **speed_bands},
        "joint_rms_error_rad": {"overall": rms_all["overall"],
                                "per_joint": dict(zip(JOINT_NAMES, map(float, rms_all["per_joint"]), strict=True)),
                                "per_band": rms_bands},
        "reference_deviation_rad": {"overall": dev_all["overall"], "per_band": dev_bands},
        "contact_agreement": {"overall": agreement["overall"], "per_foot": agreement["per_foot"],
                              "per_band": agreement_bands},
        "footfalls": footfalls,
        "footfall_criterion": (f"contact onset after >= 0.03 s without contact in which the foot sphere rose >= "
                               f"{metrics.MIN_LIFT * 1000:g} mm above the ground (FootHeightSensor)"),
        "peak_torque_nm": {"overall": float(peak.max()), "per_joint": dict(zip(JOINT_NAMES, map(float, peak),
                                                                               strict=True))},
        "torque_saturation": {"overall": sat["overall"],
                              "per_joint": dict(zip(JOINT_NAMES, map(float, sat["per_joint"]), strict=True)),
                              "effort_limit_nm": dict(zip(JOINT_NAMES, map(float, limit), strict=True)),
                              "criterion": f"|net actuation| >= {metrics.SATURATION_FRACTION:.1%} of the joint's "
                                           "effort limit"},
        "realtime_factor": run.realtime_factor,
        "wall_time_s": run.wall_time,
        **({"three_d": three_d_metrics(run)} if scenario.plant.base == "free" else {}),
        "units": UNITS,
    })


def _commanded(run: RunResult, name: str) -> np.ndarray:
    """The logged ``yaw_rate`` / ``lateral_speed`` command (the 3-D stack's), else zeros (no such input)."""
    value = run.extras.get(f"{name}_command")
    return np.zeros(len(run.t)) if value is None else np.asarray(value, dtype=float)


def three_d_metrics(run: RunResult) -> dict:
    """metrics.json's ``three_d`` section for a free-base run (issue 13, items 4-5; every angle in rad):

    * ``attitude_rad``: trunk roll, pitch and yaw (Drake's roll-pitch-yaw of the trunk frame) min, max,
      max |.| and RMS over the run;
    * ``heading_change_rad``: yaw at the end minus at the start, unwrapped;
    * ``lateral_drift``: the displacement in the initial heading's frame (``along_m``, ``lateral_m``: + left)
      and ``ratio`` = |lateral| / |along| (issue 13 asks < 0.05 at zero yaw rate and lateral speed);
      ``path_length_m``: the x-y path's length;
    * ``yaw_rate_radps``: the yaw rate measured after ``metrics.YAW_RATE_SETTLE`` s (a line fitted to the
      unwrapped yaw over ``window_s``), the mean commanded one there and measured / commanded;
    * ``lateral_speed_mps``: the mean commanded and measured (heading frame, + left) lateral speed there;
    * ``fall_criterion``: the 3-D fall rule the run was checked against (the scenario's ``fall`` key);
    * ``mpc``: the 3-D stack's MPC solves and OSQP failures (null under another controller).
    """
    t = run.t
    roll, pitch, yaw = _col(run, "roll"), _col(run, "pitch"), _col(run, "yaw")
    settle = metrics.YAW_RATE_SETTLE
    late = t >= settle
    yaw_cmd = _commanded(run, "yaw_rate")
    lat_cmd = _commanded(run, "lateral_speed")
    measured_rate = metrics.yaw_rate(t, yaw, settle)
    commanded_rate = float(np.mean(yaw_cmd[late])) if late.any() else math.nan
    vx, vy = _col(run, "vx"), _col(run, "vy")
    v_lat = -np.sin(yaw) * vx + np.cos(yaw) * vy
    c = run.fall.criterion
    solves = run.extras.get("mpc_solves")
    return {
        "attitude_rad": {"roll": metrics.angle_stats(roll), "pitch": metrics.angle_stats(pitch),
                         "yaw": metrics.angle_stats(yaw)},
        "heading_change_rad": metrics.heading_change(yaw),
        "lateral_drift": metrics.lateral_drift(_col(run, "x"), _col(run, "y"), yaw) if len(t) else
        {"along_m": None, "lateral_m": None, "ratio": None},
        "path_length_m": metrics.path_length(_col(run, "x"), _col(run, "y")),
        "yaw_rate_radps": {"measured": measured_rate, "commanded": commanded_rate,
                           "ratio": measured_rate / commanded_rate if commanded_rate else math.nan,
                           "window_s": [settle, float(t[-1])] if late.any() else None},
        "lateral_speed_mps": {"measured": float(np.mean(v_lat[late])) if late.any() else math.nan,
                              "commanded": float(np.mean(lat_cmd[late])) if late.any() else math.nan},
        "fall_criterion": (f"|roll| > {c.max_abs_roll} rad or |pitch| > {c.max_abs_pitch} rad, trunk below "
                           f"{c.min_trunk_height} m" + (", or a body other than a foot on the ground" if c.body_contact
                                                        else "")),
        "mpc": None if solves is None else {"solves": solves, "failures": run.extras.get("mpc_failures")},
    }


#: the unit of every metrics.json key ("" for a count or a fraction, "text" for words)
UNITS = {
    "scenario": "text", "description": "text", "profile": "text (speeds m/s, times s)", "generator": "text",
    "base": "text", "duration_s": "s", "simulated_s": "s", "log_samples": "count", "fell": "true/false",
    "fall_time": "s", "fall_reason": "text", "fall_criterion": "text", "distance_m": "m",
    "mean_speed_mps.<overall|gait>.commanded": "m/s", "mean_speed_mps.<overall|gait>.achieved": "m/s",
    "mean_speed_mps.<overall|gait>.ratio": "achieved / commanded (1)", "mean_speed_mps.<gait>.window_s": "s",
    "joint_rms_error_rad.overall": "rad", "joint_rms_error_rad.per_joint.<joint>": "rad",
    "joint_rms_error_rad.per_band.<gait>": "rad",
    "reference_deviation_rad.overall": "rad", "reference_deviation_rad.per_band.<gait>": "rad",
    "contact_agreement.<overall|per_foot.<leg>>": "fraction of samples (0-1)",
    "contact_agreement.per_band.<gait>.<overall|per_foot.<leg>>": "fraction of the band's samples (0-1)",
    "contact_agreement.per_band.<gait>.samples": "count",
    "footfalls.<gait>.measured_order": "legs, first to last after LF",
    "footfalls.<gait>.expected_order": "legs, Table 2", "footfalls.<gait>.contact_onset_order": "legs",
    "footfalls.<gait>.measured_phases": "fraction of LF's stride (0-1), per leg LF LH RF RH",
    "footfalls.<gait>.phase_errors": "fraction of a stride (0-0.5, circular distance to Table 2)",
    "footfall_criterion": "text", "peak_torque_nm.<overall|per_joint.<joint>>": "N m",
    "torque_saturation.<overall|per_joint.<joint>>": "fraction of samples (0-1)",
    "torque_saturation.effort_limit_nm.<joint>": "N m", "torque_saturation.criterion": "text",
    "realtime_factor": "simulated s per wall-clock s", "wall_time_s": "s",
    # the free base only (three_d_metrics)
    "three_d.attitude_rad.<roll|pitch|yaw>.<min|max|max_abs|rms>": "rad",
    "three_d.heading_change_rad": "rad (unwrapped, + = left)",
    "three_d.lateral_drift.along_m": "m (along the initial heading)",
    "three_d.lateral_drift.lateral_m": "m (left of the initial heading)",
    "three_d.lateral_drift.ratio": "|lateral| / |along| (1)", "three_d.path_length_m": "m",
    "three_d.yaw_rate_radps.<measured|commanded>": "rad/s", "three_d.yaw_rate_radps.ratio": "measured / commanded (1)",
    "three_d.yaw_rate_radps.window_s": "s", "three_d.lateral_speed_mps.<measured|commanded>": "m/s (heading frame, + left)",
    "three_d.fall_criterion": "text", "three_d.mpc.<solves|failures>": "count",
}


def effort_limits(run: RunResult) -> np.ndarray:
    """The joints' effort limits, N m (12): the plant's, or for logs without them the model's table
    scaled by the scenario's ``plant.effort_scale`` (what closed_loop.build_closed_loop sets)."""
    if run.effort_limit is not None:
        return np.asarray(run.effort_limit, dtype=float)
    from .model import EFFORT_LIMITS

    scale = run.loaded.scenario.plant.effort_scale
    return np.array([EFFORT_LIMITS[name.split("_", 1)[1]] * scale for name in JOINT_NAMES])


# ---------------------------------------------------------------------------------------------
# Plots
# ---------------------------------------------------------------------------------------------


def _shade_bands(ax, run: RunResult, legend: bool = False) -> None:
    for (gait, mask), colour in zip(metrics.band_mask(run.command, run.loaded.gait_params).items(), _GAIT_COLOURS,
                                    strict=True):
        w = metrics.mask_window(run.t, mask)
        if w is not None and w[1] > w[0]:
            ax.axvspan(*w, color=colour, alpha=0.12, lw=0, label=gait.replace("_", " ") if legend else None)


def _mark_fall(ax, run: RunResult) -> None:
    if run.fall.fallen:
        ax.axvline(run.fall.time, color="#b00000", ls="--", lw=1.4, label=f"fall ({run.fall.time:.2f} s)")


def _time_axis(ax, run: RunResult) -> None:
    """x limits over the run, with room after a fall: the run ends at the fall, whose line would
    otherwise sit on the axis edge."""
    end = max(run.t[-1], run.t[0] + 1e-3) if len(run.t) else 1e-3
    span = end - (run.t[0] if len(run.t) else 0.0)
    pad = 0.04 * span if run.fall.fallen else 0.0
    ax.set_xlim(run.t[0] if len(run.t) else 0.0, end + pad)


def _moving_average(y: np.ndarray, n: int) -> np.ndarray:
    if n <= 1 or len(y) < n:
        return y
    c = np.cumsum(np.concatenate(([0.0], y)))
    out = np.full(len(y), np.nan)
    half = n // 2
    out[half:half + len(y) - n + 1] = (c[n:] - c[:-n]) / n
    return out


def plot_speed(run: RunResult, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(10, 4.8), layout="constrained")
    _shade_bands(ax, run, legend=True)
    vx = _col(run, "vx")
    n = max(1, int(round(0.5 / run.loaded.scenario.log_period)))
    ax.plot(run.t, vx, color="0.6", lw=0.6, label="achieved (trunk vx)")
    ax.plot(run.t, _moving_average(vx, n), color="C3", lw=1.8, label="achieved, 0.5 s moving mean")
    ax.plot(run.t, run.command, color="k", lw=1.6, label="commanded")
    _mark_fall(ax, run)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("forward speed (m/s)")
    ax.set_title(f"{run.loaded.name}: commanded vs achieved forward speed (shading: gait plateaus)")
    _time_axis(ax, run)
    # the raw trunk speed spikes at every touchdown: scale to the command, not to the spikes
    top = 1.25 * max(float(np.max(run.command)), float(np.nanmax(_moving_average(vx, n))), 0.1)
    ax.set_ylim(min(0.0, float(np.nanmin(_moving_average(vx, n)))) - 0.05, top)
    fig.legend(loc="outside lower center", fontsize=8, ncol=5, frameon=False)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_joints(run: RunResult, path: Path) -> Path:
    fig, axes = plt.subplots(4, 3, figsize=(13, 9.5), sharex=True, constrained_layout=True)
    for k, name in enumerate(JOINT_NAMES):
        ax = axes[k // 3, k % 3]
        ax.plot(run.t, run.q_desired[:, k], color="k", lw=0.8, label="desired")
        ax.plot(run.t, run.q_measured[:, k], color="C0", lw=0.8, alpha=0.85, label="measured")
        rms = float(np.sqrt(np.mean((run.q_measured[:, k] - run.q_desired[:, k]) ** 2)))
        ax.set_title(f"{name}  (RMS error {rms:.3f} rad)", fontsize=9)
        ax.grid(alpha=0.3)
        _mark_fall(ax, run)
        if k % 3 == 0:
            ax.set_ylabel("angle (rad)")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"{run.loaded.name}: desired vs measured joint angles (paper convention)")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _zoom_windows(run: RunResult, n_max: int = 5) -> list[tuple[float, float, str]]:
    """Windows of about three gait cycles, one per gait the generator actually ran (the paper's grey boxes
    of Figure 19): centred in the longest stretch where that gait's likelihood is at least 0.9."""
    params = run.loaded.gait_params
    t = run.t
    out = []
    for i, gait in enumerate(GAITS):
        w = metrics.mask_window(t, run.likelihoods[:, i] >= 0.9)
        if w is None:
            continue
        tc = 0.5 * (w[0] + w[1])
        v = max(float(np.interp(tc, t, run.command)), 1e-3)
        width = 3.0 * (params.stance_stride / v + params.swing_time)
        a, b = max(t[0], tc - width / 2), min(t[-1], tc + width / 2)
        if b > a:
            out.append((a, b, f"{gait.replace('_', ' ')} (command {v:.2f} m/s)"))
    return out[:n_max]


def _footfall_rows(ax, run: RunResult, sel: slice | np.ndarray, overview: bool = False) -> None:
    t = run.t[sel]
    # the footfalls metrics.json orders (metrics.touchdowns on the measured contact and foot heights)
    falls = metrics.touchdowns(run.contact, run.t, height=run.foot_height)
    # the overview spans the whole run, where a landing's chatter would draw as a solid block: it shows
    # contact with gaps under 30 ms filled (the footfall criterion's), the zooms the raw contact
    contact = metrics.debounce(run.contact, run.t) if overview else run.contact
    for i in range(len(LEGS)):
        y0 = (len(LEGS) - 1 - i) * 1.5
        # desired stance in the lower half of the row, measured contact in the upper: they never overlap
        ax.fill_between(t, y0, y0 + 0.5 * run.stance[sel, i], step="post", color="0.72", lw=0,
                        label="desired stance" if i == 0 else None)
        ax.fill_between(t, y0 + 0.55, y0 + 0.55 + 0.45 * contact[sel, i], step="post", color=f"C{i}", lw=0,
                        alpha=0.85, label=("measured contact (gaps < 30 ms filled)" if overview else "measured contact")
                        if i == 0 else None)
        if len(t):
            td = falls[i][(falls[i] >= t[0]) & (falls[i] <= t[-1])]
            ax.plot(td, np.full(len(td), y0 + 0.95), "v", color=f"C{i}", ms=4,
                    label="measured footfall" if i == 0 else None)
    ax.set_yticks([(len(LEGS) - 1 - i) * 1.5 + 0.5 for i in range(len(LEGS))], [leg.upper() for leg in LEGS])
    ax.set_ylim(-0.2, 1.5 * len(LEGS) - 0.3)
    # a short run's footfalls need no thinning; a long one's would hide the bars
    if overview and len(t) and t[-1] - t[0] > 8.0:
        for line in ax.lines:
            line.set_markersize(2.5)


def plot_footfalls(run: RunResult, path: Path) -> Path:
    windows = _zoom_windows(run)
    fig = plt.figure(figsize=(13, 7.8), layout="constrained")
    grid = fig.add_gridspec(2, max(1, len(windows)), height_ratios=(1.0, 1.1))
    top = fig.add_subplot(grid[0, :])
    _footfall_rows(top, run, slice(None), overview=True)
    _mark_fall(top, run)
    for j, (a, b, _) in enumerate(windows):
        # outlined and numbered like the zoom below it (a grey box would vanish in the grey stance bars)
        top.axvspan(a, b, facecolor="none", edgecolor=_GAIT_COLOURS[j % len(_GAIT_COLOURS)], lw=1.6)
        top.text(0.5 * (a + b), 1.5 * len(LEGS) - 0.35, str(j + 1), ha="center", va="top", fontsize=9,
                 fontweight="bold", color=_GAIT_COLOURS[j % len(_GAIT_COLOURS)])
    agreement = metrics.contact_agreement(run.contact, run.stance)
    top.set_title(f"{run.loaded.name}: desired stance (grey, lower half) vs measured foot contact (colour, upper half), "
                  f"agreement {agreement['overall']:.0%} (cf. the paper's Figure 19; "
                  f"{'box 1' if len(windows) == 1 else f'boxes 1-{len(windows)}'}: zoomed below)"
                  if windows else f"{run.loaded.name}: desired stance vs measured foot contact, agreement "
                  f"{agreement['overall']:.0%}", fontsize=10)
    top.set_xlabel("time (s)")
    _time_axis(top, run)
    fig.legend(*top.get_legend_handles_labels(), loc="outside lower center", fontsize=8, ncol=4, frameon=False)
    for j, (a, b, label) in enumerate(windows):
        ax = fig.add_subplot(grid[1, j])
        sel = (run.t >= a) & (run.t <= b)
        _footfall_rows(ax, run, sel)
        ax.set_title(f"{j + 1}: {label}", fontsize=9, color=_GAIT_COLOURS[j % len(_GAIT_COLOURS)])
        for side in ax.spines.values():
            side.set_edgecolor(_GAIT_COLOURS[j % len(_GAIT_COLOURS)])
        ax.set_xlabel("time (s)")
        if sel.any():
            ax.set_xlim(run.t[sel][0], run.t[sel][-1])
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_torque(run: RunResult, path: Path) -> Path:
    """Each joint's net actuation against its effort limit (dashed), its saturation in the title."""
    limit = effort_limits(run)
    sat = metrics.torque_saturation(run.torque, limit)["per_joint"]
    fig, axes = plt.subplots(4, 3, figsize=(13, 9.5), sharex=True, constrained_layout=True)
    for k, name in enumerate(JOINT_NAMES):
        ax = axes[k // 3, k % 3]
        ax.plot(run.t, run.torque[:, k], color="C0", lw=0.6)
        for sign in (1.0, -1.0):
            ax.axhline(sign * limit[k], color="C3", ls="--", lw=0.9, label="effort limit" if sign > 0 else None)
        ax.set_ylim(-1.15 * limit[k], 1.15 * limit[k])
        ax.set_title(f"{name}  (at the limit {_pct(sat[k])} of samples)", fontsize=9)
        ax.grid(alpha=0.3)
        _mark_fall(ax, run)
        _time_axis(ax, run)
        if k % 3 == 0:
            ax.set_ylabel("torque (N m)")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"{run.loaded.name}: joint torques (net actuation) and their effort limits")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _pct(v) -> str:
    return "n/a" if v is None or not np.isfinite(v) else f"{100.0 * v:.1f} %"


def plot_trunk(run: RunResult, path: Path) -> Path:
    """Trunk pitch with the fall criterion's bound (the run counts as a fall beyond it) and trunk height
    with its lower bound."""
    crit = run.loaded.scenario.fall
    fig, (ax_p, ax_z) = plt.subplots(2, 1, figsize=(10, 6.4), sharex=True, constrained_layout=True)
    _shade_bands(ax_p, run, legend=True)
    _shade_bands(ax_z, run)
    ax_p.plot(run.t, np.degrees(_col(run, "pitch")), color="C0", lw=0.9, label="trunk pitch")
    for sign in (1.0, -1.0):
        ax_p.axhline(sign * np.degrees(crit.max_abs_pitch), color="C3", ls="--", lw=1.0,
                     label=f"fall bound +-{np.degrees(crit.max_abs_pitch):.0f} deg" if sign > 0 else None)
    ax_p.set_ylabel("pitch (deg, nose down +)")
    reach = max(1.15 * np.degrees(crit.max_abs_pitch), 1.05 * float(np.nanmax(np.abs(np.degrees(_col(run, "pitch")))))
                if len(run.t) else 0.0)
    ax_p.set_ylim(-reach, reach)
    ax_z.plot(run.t, _col(run, "z"), color="C2", lw=0.9, label="trunk height")
    ax_z.axhline(crit.min_trunk_height, color="C3", ls="--", lw=1.0, label=f"fall bound {crit.min_trunk_height} m")
    ax_z.set_ylabel("height (m)")
    ax_z.set_xlabel("time (s)")
    for ax in (ax_p, ax_z):
        _mark_fall(ax, run)
        _time_axis(ax, run)
        ax.grid(alpha=0.3)
    ax_z.legend(fontsize=8, loc="lower left")
    ax_p.set_title(f"{run.loaded.name}: trunk pitch (the fall criterion) and height (shading: gait plateaus)")
    fig.legend(*ax_p.get_legend_handles_labels(), loc="outside lower center", fontsize=8, ncol=4, frameon=False)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_attitude(run: RunResult, path: Path) -> Path:
    """Trunk roll and pitch against the fall bounds, and yaw (unwrapped) against the commanded heading (the
    integral of the commanded yaw rate from the initial yaw): the free base's attitude."""
    crit = run.loaded.scenario.fall
    fig, (ax_r, ax_p, ax_y) = plt.subplots(3, 1, figsize=(10, 7.6), sharex=True, constrained_layout=True)
    for ax, name, bound in ((ax_r, "roll", crit.max_abs_roll), (ax_p, "pitch", crit.max_abs_pitch)):
        _shade_bands(ax, run, legend=ax is ax_r)
        ax.plot(run.t, _col(run, name), color="C0", lw=0.9, label=f"trunk {name}")
        for sign in (1.0, -1.0):
            ax.axhline(sign * bound, color="C3", ls="--", lw=1.0, label=f"fall bound +-{bound} rad" if sign > 0 else None)
        ax.set_ylabel(f"{name} (rad)")
        reach = max(1.15 * bound, 1.05 * float(np.nanmax(np.abs(_col(run, name)))) if len(run.t) else 0.0)
        ax.set_ylim(-reach, reach)
    yaw = np.unwrap(_col(run, "yaw")) if len(run.t) else _col(run, "yaw")
    ax_y.plot(run.t, yaw, color="C0", lw=0.9, label="trunk yaw (unwrapped)")
    if len(run.t):
        cmd = _commanded(run, "yaw_rate")
        heading = yaw[0] + np.concatenate([[0.0], np.cumsum(0.5 * (cmd[1:] + cmd[:-1]) * np.diff(run.t))])
        ax_y.plot(run.t, heading, color="k", lw=1.2, ls="--", label="commanded heading")
    ax_y.set_ylabel("yaw (rad, + left)")
    ax_y.set_xlabel("time (s)")
    for ax in (ax_r, ax_p, ax_y):
        _mark_fall(ax, run)
        _time_axis(ax, run)
        ax.grid(alpha=0.3)
    ax_y.legend(fontsize=8, loc="best")
    ax_r.set_title(f"{run.loaded.name}: trunk roll, pitch (the fall criterion) and yaw (shading: gait plateaus)")
    fig.legend(*ax_r.get_legend_handles_labels(), loc="outside lower center", fontsize=8, ncol=4, frameon=False)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_path(run: RunResult, path: Path) -> Path:
    """The trunk's path seen from above (world x forward, y left, equal axes), its heading marked every
    second, start, end and fall marked."""
    x, y, yaw = _col(run, "x"), _col(run, "y"), _col(run, "yaw")
    fig, ax = plt.subplots(figsize=(9, 7), layout="constrained")
    ax.plot(x, y, color="C0", lw=1.2, label="trunk path")
    if len(run.t):
        step = max(1, int(round(1.0 / run.loaded.scenario.log_period)))
        k = np.arange(0, len(run.t), step)
        ax.quiver(x[k], y[k], np.cos(yaw[k]), np.sin(yaw[k]), angles="xy", scale_units="xy", scale=4.0, width=0.004,
                  color="C1", label="heading, every 1 s")
        ax.plot(x[0], y[0], "o", color="k", label="start")
        end = "fall" if run.fall.fallen else "end"
        ax.plot(x[-1], y[-1], "X" if run.fall.fallen else "s", color="#b00000" if run.fall.fallen else "k", ms=9,
                label=f"{end} ({run.t[-1]:.2f} s)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m, world, forward at the start)")
    ax.set_ylabel("y (m, world, left)")
    drift = metrics.lateral_drift(x, y, yaw) if len(run.t) else {"lateral_m": math.nan}
    ax.set_title(f"{run.loaded.name}: trunk path from above (lateral offset {drift['lateral_m']:+.2f} m, heading change "
                 f"{metrics.heading_change(yaw) if len(run.t) else math.nan:+.2f} rad)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------------
# Files
# ---------------------------------------------------------------------------------------------


def write_diagram(run: RunResult, out_dir: Path) -> list[Path]:
    if run.diagram is None:  # logs without their diagram (a run rebuilt from logs.npz)
        return []
    dot_path = out_dir / "diagram.dot"
    dot_path.write_text(run.diagram.GetGraphvizString(max_depth=1))
    dot = shutil.which("dot")
    if dot is None:
        warnings.warn("Graphviz 'dot' is not installed (scripts/install-system-deps.sh installs it): "
                      "diagram.svg not written", stacklevel=2)
        return [dot_path]
    svg_path = out_dir / "diagram.svg"
    subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg_path)], check=True, capture_output=True)
    return [dot_path, svg_path]


def write_logs(run: RunResult, path: Path) -> Path:
    extra = {} if run.foot_height is None else {"foot_height": run.foot_height}
    np.savez_compressed(path, t=run.t, command=run.command, q_desired=run.q_desired, q_measured=run.q_measured,
                        desired_state=run.desired_state, likelihoods=run.likelihoods, stance=run.stance,
                        contact=run.contact, torque=run.torque, trunk=run.trunk,
                        trunk_columns=np.array(TRUNK_STATE_NAMES), joint_names=np.array(JOINT_NAMES), **extra)
    return path


def write_logs_csv(run: RunResult, path: Path) -> Path:
    """The logs of ``logs.npz`` as one CSV table: a row per log sample, a named column per signal (units
    in the header: s, m/s, rad, N m, m; stance/contact 1/0; the trunk as closed_loop.TRUNK_STATE_NAMES)."""
    cols: list[tuple[str, np.ndarray]] = [("t_s", run.t), ("command_mps", run.command)]
    cols += [(f"q_desired_{n}_rad", run.q_desired[:, k]) for k, n in enumerate(JOINT_NAMES)]
    cols += [(f"q_measured_{n}_rad", run.q_measured[:, k]) for k, n in enumerate(JOINT_NAMES)]
    cols += [(f"torque_{n}_nm", run.torque[:, k]) for k, n in enumerate(JOINT_NAMES)]
    cols += [(f"stance_desired_{leg}", run.stance[:, i]) for i, leg in enumerate(LEGS)]
    cols += [(f"contact_measured_{leg}", run.contact[:, i]) for i, leg in enumerate(LEGS)]
    if run.foot_height is not None:
        cols += [(f"foot_height_{leg}_m", run.foot_height[:, i]) for i, leg in enumerate(LEGS)]
    trunk_units = {"x": "m", "y": "m", "z": "m", "roll": "rad", "pitch": "rad", "yaw": "rad", "vx": "mps", "vy": "mps",
                   "vz": "mps", "wx": "radps", "wy": "radps", "wz": "radps"}
    cols += [(f"trunk_{n}_{trunk_units.get(n, '')}".rstrip("_"), run.trunk[:, k]) for k, n in enumerate(TRUNK_STATE_NAMES)]
    cols += [(f"likelihood_{g}", run.likelihoods[:, i]) for i, g in enumerate(GAITS)]
    cols += [(f"desired_state_{k}", run.desired_state[:, k]) for k in range(run.desired_state.shape[1])]
    table = np.column_stack([c for _, c in cols]) if len(run.t) else np.zeros((0, len(cols)))
    np.savetxt(path, table, delimiter=",", header=",".join(n for n, _ in cols), comments="", fmt="%.9g")
    return path


def _fmt(v) -> str:
    return "n/a" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))


def _index_html(run: RunResult, m: dict, files: list[str]) -> str:
    rows = "".join(f"<tr><td>{g.replace('_', ' ')}</td><td>{_fmt(b['commanded'])}</td><td>{_fmt(b['achieved'])}</td>"
                   f"<td>{_fmt(b['ratio'])}</td><td>{_fmt(m['joint_rms_error_rad']['per_band'].get(g))}</td></tr>"
                   for g, b in m["mean_speed_mps"].items() if b)
    sat = m["torque_saturation"]
    worst = max(sat["per_joint"], key=lambda j: sat["per_joint"][j] or 0.0)
    imgs = "".join(f'<h2>{f}</h2><img src="{f}" style="max-width:100%">' for f in files
                   if f.endswith(".png"))
    # the block diagram is far wider than the page: shown scrollable at full size, and linked
    diagram = ('<h2>diagram.svg</h2><p><a href="diagram.svg">open the block diagram at full size</a> '
               '(<a href="diagram.dot">Graphviz source</a>)</p><div style="overflow:auto;max-height:600px;'
               'border:1px solid #ccc"><img src="diagram.svg"></div>') if "diagram.svg" in files else (
               '<p><a href="diagram.dot">block diagram (Graphviz source; install Graphviz for the drawing)</a></p>')
    anim = '<p><a href="animation.html">3-D animation (Meshcat)</a></p>' if "animation.html" in files else ""
    fell = f"yes, at {m['fall_time']:.3f} s ({m['fall_reason']})" if m["fell"] else "no"
    d3 = m.get("three_d")
    three_d = "" if d3 is None else (
        f"<p>Free base: max |roll| {_fmt(d3['attitude_rad']['roll']['max_abs'])} rad, max |pitch| "
        f"{_fmt(d3['attitude_rad']['pitch']['max_abs'])} rad; heading change {_fmt(d3['heading_change_rad'])} rad; "
        f"lateral offset {_fmt(d3['lateral_drift']['lateral_m'])} m over {_fmt(d3['lateral_drift']['along_m'])} m "
        f"(ratio {_fmt(d3['lateral_drift']['ratio'])}); yaw rate after {metrics.YAW_RATE_SETTLE:g} s "
        f"{_fmt(d3['yaw_rate_radps']['measured'])} rad/s (commanded {_fmt(d3['yaw_rate_radps']['commanded'])}); "
        f"path {_fmt(d3['path_length_m'])} m (attitude.png, path.png).</p>")
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>{m['scenario']}</title></head>
<body style="font-family:sans-serif;max-width:1300px;margin:auto">
<h1>{m['scenario']}: {m['description']}</h1>
<p>profile <code>{m['profile']}</code>, {m['simulated_s']:.2f} of {m['duration_s']:.2f} s simulated,
generator {m['generator']}, {m['base']} base, {_fmt(m['realtime_factor'])}x real time.</p>
<p>Fell: {fell}. Criterion: {m['fall_criterion']}.</p>{three_d}
<p>Distance {_fmt(m['distance_m'])} m; joint RMS error {_fmt(m['joint_rms_error_rad']['overall'])} rad;
contact agreement {_fmt(m['contact_agreement']['overall'])}; speed achieved / commanded
{_fmt(m['mean_speed_mps']['overall']['ratio'])}; peak torque {_fmt(m['peak_torque_nm']['overall'])} N m;
at the effort limit {_pct(sat['overall'])} of joint samples (most: {worst} {_pct(sat['per_joint'][worst])}; torque.png).</p>
<table border="1" cellpadding="4"><tr><th>band</th><th>commanded (m/s)</th><th>achieved (m/s)</th>
<th>ratio</th><th>joint RMS error (rad)</th></tr>{rows}</table>
{anim}<p><a href="metrics.json">metrics.json</a> (units: its <code>units</code> map) · <a href="logs.npz">logs.npz</a>
· <a href="logs.csv">logs.csv</a></p>{imgs}{diagram}
</body></html>
"""


def write_report(run: RunResult, out_dir: Path, progress: bool = False) -> dict[str, Path]:
    """Write every artefact of ``run`` into ``out_dir``; returns them by file name. ``progress``: a bar on
    stderr when it is a terminal, else one line."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    m = compute_metrics(run)

    def animation():
        if run.meshcat_html is not None:
            p = out_dir / "animation.html"
            p.write_text(run.meshcat_html)
            written.append(p)

    def metrics_file():
        p = out_dir / "metrics.json"
        p.write_text(json.dumps(m, indent=2, allow_nan=False) + "\n")
        written.append(p)

    steps = [("animation.html", animation),
             ("diagram.svg", lambda: written.extend(write_diagram(run, out_dir))),
             ("speed.png", lambda: written.append(plot_speed(run, out_dir / "speed.png"))),
             ("joints.png", lambda: written.append(plot_joints(run, out_dir / "joints.png"))),
             ("footfalls.png", lambda: written.append(plot_footfalls(run, out_dir / "footfalls.png"))),
             ("torque.png", lambda: written.append(plot_torque(run, out_dir / "torque.png"))),
             ("trunk.png", lambda: written.append(plot_trunk(run, out_dir / "trunk.png"))),
             *([("attitude.png", lambda: written.append(plot_attitude(run, out_dir / "attitude.png"))),
                ("path.png", lambda: written.append(plot_path(run, out_dir / "path.png")))]
               if run.loaded.scenario.plant.base == "free" else []),
             ("metrics.json", metrics_file),
             ("logs.npz", lambda: written.append(write_logs(run, out_dir / "logs.npz"))),
             ("logs.csv", lambda: written.append(write_logs_csv(run, out_dir / "logs.csv")))]
    bar = None
    if progress and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=len(steps) + 1, desc=f"[{run.loaded.name}] writing the report", unit="file", file=sys.stderr)
    elif progress:
        print(f"[{run.loaded.name}] writing the report to {out_dir} ...", file=sys.stderr,
              flush=True)
    for name, step in steps:
        if bar is not None:
            bar.set_postfix_str(name)
        step()
        if bar is not None:
            bar.update()
    names = [w.name for w in written]
    p = out_dir / "index.html"
    p.write_text(_index_html(run, m, names))
    written.append(p)
    if bar is not None:
        bar.update()
        bar.close()
    return {w.name: w for w in written}


def comparison(metrics_by_name: dict[str, dict]) -> dict:
    """Side by side, from each run's ``metrics.json`` content (its :func:`compute_metrics`): the fall,
    distance, contact agreement (overall and per foot), joint RMS error, achieved / commanded speed, torque
    saturation (overall and the most saturated joint), real-time factor, and per gait band the contact
    agreement, whether the measured footfall order is Table 2's, achieved / commanded speed and joint RMS
    error."""
    out: dict = {}
    for name, m in metrics_by_name.items():
        bands = {}
        rms_bands = m["joint_rms_error_rad"].get("per_band", {})
        for gait in GAITS:
            f = m["footfalls"].get(gait)
            agree = m["contact_agreement"]["per_band"].get(gait)
            speed = m["mean_speed_mps"].get(gait)
            bands[gait] = None if f is None else {
                "contact_agreement": agree["overall"], "lowest_foot": min(agree["per_foot"].values()),
                "footfall_order": f["measured_order"], "table2_order": f["measured_order"] == f["expected_order"],
                "speed_ratio": speed["ratio"], "joint_rms_error_rad": rms_bands.get(gait),
                "reference_deviation_rad": (m.get("reference_deviation_rad") or {}).get("per_band", {}).get(gait)}
        sat = m.get("torque_saturation") or {"overall": None, "per_joint": {}}
        worst = max(sat["per_joint"], key=lambda j: sat["per_joint"][j] or 0.0) if sat["per_joint"] else None
        out[name] = {"description": m["description"], "fell": m["fell"], "fall_time": m["fall_time"],
                     "distance_m": m["distance_m"], "contact_agreement": m["contact_agreement"]["overall"],
                     "contact_agreement_per_foot": m["contact_agreement"]["per_foot"],
                     "joint_rms_error_rad": m["joint_rms_error_rad"]["overall"],
                     "reference_deviation_rad": (m.get("reference_deviation_rad") or {}).get("overall"),
                     "speed_ratio": m["mean_speed_mps"]["overall"]["ratio"],
                     "torque_saturation": sat["overall"],
                     "most_saturated_joint": None if worst is None else {"joint": worst,
                                                                          "fraction": sat["per_joint"][worst]},
                     "realtime_factor": m["realtime_factor"], "bands": bands,
                     "three_d": _three_d_summary(m.get("three_d"))}
    return out


def _three_d_summary(d3: dict | None) -> dict | None:
    """The comparison's free-base numbers (None for a planar run)."""
    if d3 is None:
        return None
    return {"max_abs_roll_rad": d3["attitude_rad"]["roll"]["max_abs"],
            "max_abs_pitch_rad": d3["attitude_rad"]["pitch"]["max_abs"],
            "heading_change_rad": d3["heading_change_rad"], "lateral_drift_ratio": d3["lateral_drift"]["ratio"],
            "yaw_rate_radps": d3["yaw_rate_radps"]["measured"]}


def _comparison_html(table: dict, links: dict[str, str]) -> str:
    names = list(table)
    head = "".join(f'<th><a href="{links[n]}">{n}</a></th>' for n in names)

    def row(label, cells, cls=""):
        return f"<tr{cls}><td>{label}</td>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"

    def worst(n):
        w = table[n]["most_saturated_joint"]
        return "n/a" if w is None else f"{w['joint']} {_pct(w['fraction'])}"

    rows = [row("fell", [f"at {_fmt(table[n]['fall_time'])} s" if table[n]["fell"] else "no" for n in names]),
            row("distance (m)", [_fmt(table[n]["distance_m"]) for n in names]),
            row("speed achieved / commanded", [_fmt(table[n]["speed_ratio"]) for n in names]),
            row("joint RMS error (rad)", [_fmt(table[n]["joint_rms_error_rad"]) for n in names]),
            row("tracked references minus the generator's, RMS (rad)",
                [_fmt(table[n]["reference_deviation_rad"]) for n in names]),
            row("contact agreement", [_fmt(table[n]["contact_agreement"]) for n in names]),
            row("per foot (" + " ".join(leg.upper() for leg in LEGS) + ")",
                [" ".join(_fmt(table[n]["contact_agreement_per_foot"][leg]) for leg in LEGS) for n in names]),
            row("torque at the effort limit (fraction of joint samples)", [_pct(table[n]["torque_saturation"])
                                                                           for n in names]),
            row("most saturated joint (its samples at the limit)", [worst(n) for n in names]),
            row("real-time factor", [_fmt(table[n]["realtime_factor"]) for n in names])]
    if any(table[n].get("three_d") for n in names):
        def d3(n, key):
            s = table[n].get("three_d")
            return "n/a (planar base)" if s is None else _fmt(s[key])

        rows += [row(label, [d3(n, key) for n in names]) for label, key in (
            ("free base: max |roll| (rad)", "max_abs_roll_rad"), ("free base: max |pitch| (rad)", "max_abs_pitch_rad"),
            ("free base: heading change (rad)", "heading_change_rad"),
            ("free base: lateral drift / distance", "lateral_drift_ratio"),
            (f"free base: yaw rate after {metrics.YAW_RATE_SETTLE:g} s (rad/s)", "yaw_rate_radps"))]

    def cells(gait, what):
        out = []
        for n in names:
            b = table[n]["bands"][gait]
            if b is None:
                out.append("not reached")
            elif what == "order":
                out.append("Table 2" if b["table2_order"] else
                           " ".join("+".join(g).upper() for g in b["footfall_order"]) or "none")
            elif what == "agreement":
                out.append(f"{_fmt(b['contact_agreement'])} (lowest foot {_fmt(b['lowest_foot'])})")
            else:
                out.append(_fmt(b[what]))
        return out

    for gait in GAITS:
        label = gait.replace("_", " ")
        rows.append(f'<tr style="background:#eee"><th colspan="{len(names) + 1}" align="left">{label} band</th></tr>')
        rows += [row(f"{label}: contact agreement", cells(gait, "agreement")),
                 row(f"{label}: footfall order", cells(gait, "order")),
                 row(f"{label}: speed achieved / commanded", cells(gait, "speed_ratio")),
                 row(f"{label}: joint RMS error (rad)", cells(gait, "joint_rms_error_rad")),
                 row(f"{label}: tracked references minus the generator's (rad)", cells(gait, "reference_deviation_rad"))]
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>side by side</title></head>
<body style="font-family:sans-serif;max-width:1300px;margin:auto">
<h1>Side by side</h1>
<p>Each column is one scenario's run (its report behind the link); every number comes from the plant's
contact results, joint angles and torques and trunk pose (metrics.json of each report). A joint is at its
effort limit when |torque| >= 99.5 % of it: the peak torque then only repeats the limit, the fraction says how
often it binds.</p>
<table border="1" cellpadding="4"><tr><th></th>{head}</tr>{''.join(rows)}</table>
<p><a href="comparison.json">comparison.json</a></p>
</body></html>
"""


def run_scenario_file(path: Path, out_dir: Path, progress: bool = True, compare=(), overrides=None,
                      where="override", live: bool = False) -> dict[str, Path]:
    """The ``drake-gait run`` command: load ``path``, simulate it (progress on stderr when ``progress``),
    write the report into ``out_dir``. Each scenario in ``compare`` is run too, its report written into
    ``out_dir/compare/<name>/``, and ``out_dir`` gets ``comparison.json`` and ``comparison.html``
    (:func:`comparison`: the runs side by side), linked from its index.html. ``overrides`` (dotted scenario
    keys, ``where`` naming their source: :func:`drake_gait.scenario.load_scenario`) apply to every run.
    ``live``: watch the runs in Meshcat (:func:`drake_gait.run.simulate`). Every file is loaded and checked
    before the first simulation."""
    compare = [Path(c) for c in compare]
    names = [Path(path).stem] + [c.stem for c in compare]
    if len(set(names)) < len(names):
        raise ValueError(f"--compare: scenario names {names} repeat (each run's report is named after its file)")
    # a bad file fails before the first simulation, not after it
    loaded = [load_scenario(p, overrides, where) for p in [Path(path), *compare]]
    files = _run_one(loaded[0], Path(out_dir), progress, live)
    if not compare:
        return files
    out_dir = Path(out_dir)
    main_metrics = json.loads(files["metrics.json"].read_text())
    table = {main_metrics["scenario"]: main_metrics}
    links = {main_metrics["scenario"]: "index.html"}
    for c, one in zip(compare, loaded[1:], strict=True):
        sub = out_dir / "compare" / c.stem
        m = json.loads(_run_one(one, sub, progress, live)["metrics.json"].read_text())
        table[m["scenario"]] = m
        links[m["scenario"]] = f"compare/{c.stem}/index.html"
    side = comparison(table)
    files["comparison.json"] = out_dir / "comparison.json"
    files["comparison.json"].write_text(json.dumps(side, indent=2, allow_nan=False) + "\n")
    files["comparison.html"] = out_dir / "comparison.html"
    files["comparison.html"].write_text(_comparison_html(side, links))
    index = files["index.html"]
    index.write_text(index.read_text().replace(
        "</body>", '<p><a href="comparison.html">side by side with ' + ", ".join(list(table)[1:]) + "</a></p>\n</body>"))
    return files


def _run_one(loaded, out_dir: Path, progress: bool, live: bool = False) -> dict[str, Path]:
    """Simulate one loaded scenario and write its report into ``out_dir``."""
    if progress:
        print(f"[{loaded.name}] {loaded.scenario.description or loaded.scenario.profile}: simulating "
              f"{loaded.duration:.2f} s ({loaded.scenario.generator} generator, {loaded.scenario.plant.base} base)",
              file=sys.stderr, flush=True)
    run = simulate(loaded, progress=progress, live=live)
    files = write_report(run, out_dir, progress=progress)
    if progress:
        m = json.loads(files["metrics.json"].read_text())
        print(f"[{loaded.name}] fell: {m['fell']}  distance {m['distance_m']:.2f} m  contact agreement "
              f"{m['contact_agreement']['overall']:.2f}  joint RMS {m['joint_rms_error_rad']['overall']:.3f} rad  "
              f"{m['realtime_factor']:.2f}x real time", file=sys.stderr)
        print(f"[{loaded.name}] wrote {len(files)} files to {out_dir}", file=sys.stderr)
    return files
