"""``drake-gait run SCENARIO --out DIR``: simulate a scenario and write its report folder.

The folder holds:

* ``animation.html`` -- the run as a self-contained Meshcat animation (when the scenario records);
* ``diagram.svg`` / ``diagram.dot`` -- the block diagram (Graphviz);
* ``speed.png``, ``joints.png``, ``footfalls.png`` -- commanded vs achieved forward speed, desired vs
  measured joint angles, desired stance vs measured foot contact (the paper's Figure 19);
* ``metrics.json`` -- the numbers (see :func:`compute_metrics`), ``logs.npz`` -- the logged signals;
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
from .run import RunResult, simulate  # noqa: E402
from .scenario import load_scenario  # noqa: E402

ARTEFACTS = ("animation.html", "diagram.svg", "diagram.dot", "speed.png", "joints.png", "footfalls.png",
             "metrics.json", "logs.npz", "index.html")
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
    * ``peak_torque_nm``: max |net actuation|, per joint and overall.
    * ``realtime_factor``: simulated seconds per wall-clock second spent in ``AdvanceTo``.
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
    err = run.q_measured - run.q_desired
    rms = np.sqrt(np.mean(err * err, axis=0))
    peak = np.abs(run.torque).max(axis=0)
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
        "joint_rms_error_rad": {"overall": float(np.sqrt(np.mean(err * err))),
                                "per_joint": dict(zip(JOINT_NAMES, map(float, rms), strict=True))},
        "contact_agreement": {"overall": agreement["overall"], "per_foot": agreement["per_foot"],
                              "per_band": agreement_bands},
        "footfalls": footfalls,
        "footfall_criterion": (f"contact onset after >= 0.03 s without contact in which the foot sphere rose >= "
                               f"{metrics.MIN_LIFT * 1000:g} mm above the ground (FootHeightSensor)"),
        "peak_torque_nm": {"overall": float(peak.max()), "per_joint": dict(zip(JOINT_NAMES, map(float, peak),
                                                                               strict=True))},
        "realtime_factor": run.realtime_factor,
        "wall_time_s": run.wall_time,
    })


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
        ax.axvline(run.fall.time, color="k", ls=":", lw=1.2, label=f"fall ({run.fall.time:.2f} s)")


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
    ax.set_xlim(run.t[0], max(run.t[-1], run.t[0] + 1e-3))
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


def _footfall_rows(ax, run: RunResult, sel: slice | np.ndarray) -> None:
    t = run.t[sel]
    # the footfalls metrics.json orders (metrics.touchdowns on the measured contact and foot heights)
    falls = metrics.touchdowns(run.contact, run.t, height=run.foot_height)
    for i in range(len(LEGS)):
        y0 = (len(LEGS) - 1 - i) * 1.5
        ax.fill_between(t, y0, y0 + run.stance[sel, i], step="post", color="0.75", lw=0,
                        label="desired stance" if i == 0 else None)
        ax.step(t, y0 + 0.15 + 0.7 * run.contact[sel, i], where="post", color=f"C{i}", lw=1.0,
                label="measured contact" if i == 0 else None)
        if len(t):
            td = falls[i][(falls[i] >= t[0]) & (falls[i] <= t[-1])]
            ax.plot(td, np.full(len(td), y0 + 0.95), "v", color=f"C{i}", ms=4,
                    label="measured footfall" if i == 0 else None)
    ax.set_yticks([(len(LEGS) - 1 - i) * 1.5 + 0.5 for i in range(len(LEGS))], [leg.upper() for leg in LEGS])
    ax.set_ylim(-0.2, 1.5 * len(LEGS) - 0.3)


def plot_footfalls(run: RunResult, path: Path) -> Path:
    windows = _zoom_windows(run)
    fig = plt.figure(figsize=(13, 7.8), layout="constrained")
    grid = fig.add_gridspec(2, max(1, len(windows)), height_ratios=(1.0, 1.1))
    top = fig.add_subplot(grid[0, :])
    _footfall_rows(top, run, slice(None))
    _mark_fall(top, run)
    for a, b, _ in windows:
        top.axvspan(a, b, color="k", alpha=0.08, lw=0)
    agreement = metrics.contact_agreement(run.contact, run.stance)
    top.set_title(f"{run.loaded.name}: desired stance vs measured foot contact, agreement {agreement['overall']:.0%} "
                  "(cf. the paper's Figure 19; shaded: the windows zoomed below)")
    top.set_xlabel("time (s)")
    top.set_xlim(run.t[0], max(run.t[-1], run.t[0] + 1e-3))
    fig.legend(*top.get_legend_handles_labels(), loc="outside lower center", fontsize=8, ncol=3, frameon=False)
    for j, (a, b, label) in enumerate(windows):
        ax = fig.add_subplot(grid[1, j])
        sel = (run.t >= a) & (run.t <= b)
        _footfall_rows(ax, run, sel)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("time (s)")
        if sel.any():
            ax.set_xlim(run.t[sel][0], run.t[sel][-1])
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------------
# Files
# ---------------------------------------------------------------------------------------------


def write_diagram(run: RunResult, out_dir: Path) -> list[Path]:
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


def _fmt(v) -> str:
    return "n/a" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))


def _index_html(run: RunResult, m: dict, files: list[str]) -> str:
    rows = "".join(f"<tr><td>{g.replace('_', ' ')}</td><td>{_fmt(b['commanded'])}</td><td>{_fmt(b['achieved'])}</td>"
                   f"<td>{_fmt(b['ratio'])}</td></tr>" for g, b in m["mean_speed_mps"].items() if b)
    imgs = "".join(f'<h2>{f}</h2><img src="{f}" style="max-width:100%">' for f in files if f.endswith((".png", ".svg")))
    anim = '<p><a href="animation.html">3-D animation (Meshcat)</a></p>' if "animation.html" in files else ""
    fell = f"yes, at {m['fall_time']:.3f} s ({m['fall_reason']})" if m["fell"] else "no"
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>{m['scenario']}</title></head>
<body style="font-family:sans-serif;max-width:1300px;margin:auto">
<h1>{m['scenario']}: {m['description']}</h1>
<p>profile <code>{m['profile']}</code>, {m['simulated_s']:.2f} of {m['duration_s']:.2f} s simulated,
generator {m['generator']}, {m['base']} base, {_fmt(m['realtime_factor'])}x real time.</p>
<p>Fell: {fell}. Criterion: {m['fall_criterion']}.</p>
<p>Distance {_fmt(m['distance_m'])} m; joint RMS error {_fmt(m['joint_rms_error_rad']['overall'])} rad;
contact agreement {_fmt(m['contact_agreement']['overall'])}; peak torque {_fmt(m['peak_torque_nm']['overall'])} N m.</p>
<table border="1" cellpadding="4"><tr><th>band</th><th>commanded (m/s)</th><th>achieved (m/s)</th>
<th>ratio</th></tr>{rows}</table>
{anim}<p><a href="metrics.json">metrics.json</a> · <a href="logs.npz">logs.npz</a></p>{imgs}
</body></html>
"""


def write_report(run: RunResult, out_dir: Path) -> dict[str, Path]:
    """Write every artefact of ``run`` into ``out_dir``; returns them by file name."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if run.meshcat_html is not None:
        p = out_dir / "animation.html"
        p.write_text(run.meshcat_html)
        written.append(p)
    written += write_diagram(run, out_dir)
    written += [plot_speed(run, out_dir / "speed.png"), plot_joints(run, out_dir / "joints.png"),
                plot_footfalls(run, out_dir / "footfalls.png")]
    m = compute_metrics(run)
    p = out_dir / "metrics.json"
    p.write_text(json.dumps(m, indent=2, allow_nan=False) + "\n")
    written += [p, write_logs(run, out_dir / "logs.npz")]
    names = [w.name for w in written]
    p = out_dir / "index.html"
    p.write_text(_index_html(run, m, names))
    written.append(p)
    return {w.name: w for w in written}


def comparison(metrics_by_name: dict[str, dict]) -> dict:
    """Side by side, from each run's ``metrics.json`` content (its :func:`compute_metrics`): the fall,
    distance, contact agreement (overall and per foot), real-time factor, and per gait band the contact
    agreement, whether the measured footfall order is Table 2's, and achieved / commanded speed."""
    out: dict = {}
    for name, m in metrics_by_name.items():
        bands = {}
        for gait in GAITS:
            f = m["footfalls"].get(gait)
            agree = m["contact_agreement"]["per_band"].get(gait)
            speed = m["mean_speed_mps"].get(gait)
            bands[gait] = None if f is None else {
                "contact_agreement": agree["overall"], "lowest_foot": min(agree["per_foot"].values()),
                "footfall_order": f["measured_order"], "table2_order": f["measured_order"] == f["expected_order"],
                "speed_ratio": speed["ratio"]}
        out[name] = {"description": m["description"], "fell": m["fell"], "fall_time": m["fall_time"],
                     "distance_m": m["distance_m"], "contact_agreement": m["contact_agreement"]["overall"],
                     "contact_agreement_per_foot": m["contact_agreement"]["per_foot"],
                     "realtime_factor": m["realtime_factor"], "bands": bands}
    return out


def _comparison_html(table: dict, links: dict[str, str]) -> str:
    names = list(table)
    head = "".join(f'<th><a href="{links[n]}">{n}</a></th>' for n in names)

    def row(label, cells):
        return f"<tr><td>{label}</td>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"

    rows = [row("fell", [f"at {_fmt(table[n]['fall_time'])} s" if table[n]["fell"] else "no" for n in names]),
            row("distance (m)", [_fmt(table[n]["distance_m"]) for n in names]),
            row("contact agreement", [_fmt(table[n]["contact_agreement"]) for n in names]),
            row("per foot (" + " ".join(leg.upper() for leg in LEGS) + ")",
                [" ".join(_fmt(table[n]["contact_agreement_per_foot"][leg]) for leg in LEGS) for n in names]),
            row("real-time factor", [_fmt(table[n]["realtime_factor"]) for n in names])]
    def cell(n, gait):
        b = table[n]["bands"][gait]
        if b is None:
            return "not reached"
        order = "Table 2" if b["table2_order"] else " ".join("+".join(g).upper() for g in b["footfall_order"]) or "none"
        return (f"agreement {_fmt(b['contact_agreement'])} (lowest foot {_fmt(b['lowest_foot'])}), order {order}, "
                f"speed {_fmt(b['speed_ratio'])} of the command")

    rows += [row(gait.replace("_", " "), [cell(n, gait) for n in names]) for gait in GAITS]
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>side by side</title></head>
<body style="font-family:sans-serif;max-width:1300px;margin:auto">
<h1>Side by side</h1>
<p>Each column is one scenario's run (its report behind the link); every number comes from the plant's
contact results and trunk pose (metrics.json of each report).</p>
<table border="1" cellpadding="4"><tr><th></th>{head}</tr>{''.join(rows)}</table>
<p><a href="comparison.json">comparison.json</a></p>
</body></html>
"""


def run_scenario_file(path: Path, out_dir: Path, progress: bool = True, compare=()) -> dict[str, Path]:
    """The ``drake-gait run`` command: load ``path``, simulate it (a progress line per simulated second on
    stderr when ``progress``), write the report into ``out_dir``. Each scenario in ``compare`` is run
    too, its report written into ``out_dir/compare/<name>/``, and ``out_dir`` gets ``comparison.json``
    and ``comparison.html`` (:func:`comparison`: the runs side by side), linked from its index.html."""
    compare = [Path(c) for c in compare]
    names = [Path(path).stem] + [c.stem for c in compare]
    if len(set(names)) < len(names):
        raise ValueError(f"--compare: scenario names {names} repeat (each run's report is named after its file)")
    for c in compare:
        load_scenario(c)  # a bad file fails before the first simulation, not after it
    files = _run_one(Path(path), Path(out_dir), progress)
    if not compare:
        return files
    out_dir = Path(out_dir)
    main_metrics = json.loads(files["metrics.json"].read_text())
    table = {main_metrics["scenario"]: main_metrics}
    links = {main_metrics["scenario"]: "index.html"}
    for c in compare:
        sub = out_dir / "compare" / c.stem
        m = json.loads(_run_one(c, sub, progress)["metrics.json"].read_text())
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


def _run_one(path: Path, out_dir: Path, progress: bool) -> dict[str, Path]:
    """Simulate one scenario file and write its report into ``out_dir``."""
    loaded = load_scenario(path)
    if progress:
        print(f"[{loaded.name}] {loaded.scenario.description or loaded.scenario.profile}: simulating "
              f"{loaded.duration:.2f} s ({loaded.scenario.generator} generator, {loaded.scenario.plant.base} base)",
              file=sys.stderr, flush=True)
    run = simulate(loaded, progress=progress)
    files = write_report(run, out_dir)
    if progress:
        m = json.loads(files["metrics.json"].read_text())
        print(f"[{loaded.name}] fell: {m['fell']}  distance {m['distance_m']:.2f} m  contact agreement "
              f"{m['contact_agreement']['overall']:.2f}  joint RMS {m['joint_rms_error_rad']['overall']:.3f} rad  "
              f"{m['realtime_factor']:.2f}x real time", file=sys.stderr)
        print(f"[{loaded.name}] wrote {len(files)} files to {out_dir}", file=sys.stderr)
    return files
