"""PNG reproductions of the paper's figures 4, 5, 7, 11-19 (Choi 2021), plus a kernel check.

Every figure is drawn from the reference generator (``drake_gait.core``) run on the commanded
speeds the caller gives, so the pictures show what this implementation does, not a re-derivation.
The only maths done here is locating things in time (when the speed passes the transition bounds of
eqs 11-12, which cycle to highlight, the order of footfalls inside it); those helpers are pure and
unit-tested.

Matplotlib is used through ``Figure`` objects on the Agg canvas (no pyplot state), so this module is
safe to call from a server or a test run.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .core import equations  # noqa: E402
from .core.generator import GaitTrajectory, generate  # noqa: E402
from .core.params import BASIS_JOINTS, GAITS, JOINT_NAMES, LEGS, GaitParams  # noqa: E402
from .metrics import TIE, order_groups, order_ranks  # noqa: E402

LEG_LABELS = tuple(leg.upper() for leg in LEGS)
GAIT_LABELS = ("walk", "trot", "canter", "transverse gallop", "rotary gallop")
GAIT_SHORT = ("walk", "trot", "canter", "T. gallop", "R. gallop")
LEG_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
GAIT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")
CIRCLED = "①②③④"
DPI = 110

#: Table 1: (speed in body lengths/s, front (stance, swing) s, hind (stance, swing) s). Drawn over
#: Fig 13 so the reader can see how far eqs 18-19 are from the dog's measurements.
TABLE1 = ((1.98, (0.55, 0.32), (0.48, 0.37)),
          (4.48, (0.23, 0.34), (0.21, 0.34)),
          (7.23, (0.14, 0.31), (0.16, 0.32)))


# ---------------------------------------------------------------------------------------------
# Pure helpers: where things happen in time
# ---------------------------------------------------------------------------------------------


def crossing_time(t: np.ndarray, v: np.ndarray, level: float) -> float | None:
    """First time the sampled speed ``v(t)`` reaches ``level`` (either direction), interpolated
    linearly between samples; ``None`` if it never does. A sample exactly at the level counts."""
    d = np.asarray(v, dtype=float) - level
    if d.size == 0:
        return None
    hit = np.flatnonzero(d == 0.0)
    change = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0) + 1
    cands = []
    if hit.size:
        cands.append(float(t[hit[0]]))
    if change.size:
        k = int(change[0])
        frac = -d[k - 1] / (d[k] - d[k - 1])
        cands.append(float(t[k - 1] + frac * (t[k] - t[k - 1])))
    return min(cands) if cands else None


@dataclass(frozen=True)
class Window:
    """A time window ``[t0, t1]`` in which the speed passes from ``v_from`` to ``v_to`` (body
    lengths/s) without leaving the band between them; ``rising`` tells the direction."""

    t0: float
    t1: float
    v_from: float
    v_to: float
    rising: bool


def passage_window(t: np.ndarray, v_bl: np.ndarray, v_lo: float, v_hi: float) -> Window | None:
    """The first passage of the speed through the band ``[v_lo, v_hi]`` (body lengths/s): the span
    from when it last leaves one edge to when it reaches the other. An upward passage (the paper's
    ramp, Figs 14-18) is preferred; a downward one is returned if there is no upward one; ``None``
    if the speed never crosses the whole band (a transition the profile does not perform)."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v_bl, dtype=float)
    for rising in (True, False):
        start_ok = v <= v_lo if rising else v >= v_hi
        end_ok = v >= v_hi if rising else v <= v_lo
        seen = np.maximum.accumulate(start_ok)
        ends = np.flatnonzero(end_ok & seen)
        if ends.size == 0:
            continue
        k1 = int(ends[0])
        k0 = int(np.flatnonzero(start_ok[:k1])[-1])
        # refine both edges by interpolation so the window does not depend on the sample period
        lvl0, lvl1 = (v_lo, v_hi) if rising else (v_hi, v_lo)
        t0 = crossing_time(t[k0:k0 + 2], v[k0:k0 + 2], lvl0) if k0 + 1 <= k1 else None
        t1 = crossing_time(t[k1 - 1:k1 + 1], v[k1 - 1:k1 + 1], lvl1) if k1 >= 1 else None
        return Window(float(t[k0]) if t0 is None else t0, float(t[k1]) if t1 is None else t1,
                      lvl0, lvl1, rising)
    return None


def transition_levels(params: GaitParams) -> tuple[np.ndarray, np.ndarray]:
    """eqs (11)-(12): ``(v_iS, v_iE)`` in body lengths/s, straight from the core."""
    return equations.transition_bounds(np.array(params.characteristic_speeds_bl), params.transition_ratio)


def touchdowns(t: np.ndarray, stance: np.ndarray) -> list[np.ndarray]:
    """Per leg, the times of heel-strike (swing -> stance edges of the stance indicator)."""
    s = np.asarray(stance, dtype=bool)
    return [t[1:][s[1:, j] & ~s[:-1, j]] for j in range(s.shape[1])]


def highlight_cycle(t: np.ndarray, stance: np.ndarray, t_center: float) -> tuple[float, float] | None:
    """The gait cycle to box in Fig 19: from one LF heel-strike to the next, the pair whose midpoint
    is closest to ``t_center``. The paper measures every interval from LF (Table 2), so a box that
    opens on LF's footfall makes LF ① and the others follow in Table 2's order."""
    lf = touchdowns(t, stance)[0]
    if lf.size < 2:
        return None
    mids = 0.5 * (lf[:-1] + lf[1:])
    k = int(np.argmin(np.abs(mids - t_center)))
    return float(lf[k]), float(lf[k + 1])


def table2_order(offsets: Sequence[float], tol: float = TIE) -> dict[str, int]:
    """Footfall numbers (1 = first) that Table 2's offsets imply: a leg with offset R touches down
    R cycles after LF, so the order is ascending R, ties (within ``tol`` of a cycle) sharing a
    number. An offset just below 1 is LF's own footfall of the next cycle, i.e. simultaneous.
    (``drake_gait.metrics.order_groups``, the one footfall ranker, numbered.)"""
    return order_ranks(order_groups(np.mod(np.asarray(offsets, dtype=float), 1.0), tol))


@dataclass(frozen=True)
class CycleFootfalls:
    t0: float
    t1: float
    times: dict[str, float]  # leg -> heel-strike time inside the box
    order: dict[str, int]  # leg -> footfall number (1 = first)


def footfall_order(t: np.ndarray, stance: np.ndarray, cycle: tuple[float, float],
                   tol: float = TIE) -> CycleFootfalls | None:
    """The heel-strikes inside one highlighted cycle and their order (Fig 19's ①②③④).

    A leg whose offset is a hair below a whole cycle strikes just before the box closes, i.e.
    together with LF; the search window is therefore shifted back by ``tol`` of a cycle so such a
    footfall is found at the box's start. ``None`` if some leg does not strike in the cycle (at
    standstill, or when the speed changes so fast that a leg skips)."""
    t0, t1 = cycle
    period = t1 - t0
    lo, hi = t0 - tol * period, t1 - tol * period
    times: dict[str, float] = {}
    for leg, td in zip(LEGS, touchdowns(t, stance), strict=True):
        inside = td[(td >= lo) & (td < hi)]
        if inside.size == 0:
            return None
        times[leg] = float(inside[0])
    # the fraction of the cycle after the box opens on LF's heel-strike is each leg's phase from LF
    phases = np.mod([(times[leg] - t0) / period for leg in LEGS], 1.0)
    return CycleFootfalls(t0, t1, times, order_ranks(order_groups(phases, tol)))


def swing_durations(t: np.ndarray, stance: np.ndarray) -> list[np.ndarray]:
    """Per leg, the complete swings as rows ``(lift-off time, duration)``: the paper (Sec 2.3,
    Fig 19) holds the swing time constant, T_sw, while the stance shrinks with speed."""
    s = np.asarray(stance, dtype=bool)
    out = []
    for j in range(s.shape[1]):
        lift = t[1:][~s[1:, j] & s[:-1, j]]
        land = t[1:][s[1:, j] & ~s[:-1, j]]
        rows = []
        for t_up in lift:
            after = land[land > t_up]
            if after.size:
                rows.append((t_up, after[0] - t_up))
        out.append(np.array(rows, dtype=float).reshape(-1, 2))
    return out


def characteristic_times(t: np.ndarray, v_bl: np.ndarray, params: GaitParams) -> list[float | None]:
    """Per gait, the time at which Fig 19 highlights a cycle: when the speed first passes v_i, or,
    for a profile that never passes it exactly, the first time it is closest to v_i inside the
    gait's plateau [v_iS, v_iE] (eqs 11-12) - where that gait alone is selected. ``None`` when
    the profile never enters the plateau."""
    vs, ve = transition_levels(params)
    out: list[float | None] = []
    for i, vi in enumerate(params.characteristic_speeds_bl):
        tc = crossing_time(t, v_bl, vi)
        if tc is None:
            lo = vs[i] if i > 0 else -np.inf
            hi = ve[i] if i < len(GAITS) - 1 else np.inf
            inside = np.flatnonzero((v_bl >= lo) & (v_bl <= hi))
            if inside.size:
                tc = float(t[inside[np.argmin(np.abs(v_bl[inside] - vi))]])
        out.append(tc)
    return out


def basis_curves(phi: np.ndarray, params: GaitParams, speed: float) -> dict[str, np.ndarray]:
    """eqs (2)-(9): the six joints' cyclic basis functions at ``phi`` for a speed (m/s).

    Written from the coefficients rather than through ``equations.basis`` so the figure does not
    depend on that function's array layout; ``tests/test_plots.py`` checks the two agree on a
    generated trajectory."""
    s_f, s_h = equations.scaling_factors(speed, params)
    out = {}
    for joint in BASIS_JOINTS:
        b = params.basis[joint]
        s = s_f if joint in BASIS_JOINTS[:3] else s_h
        out[joint] = b.offset + s * (b.scaled_offset + b.a1 * np.cos(phi + b.phase1)
                                     + b.a2 * np.cos(2.0 * phi + b.phase2))
    return out


# ---------------------------------------------------------------------------------------------
# Drawing helpers
# ---------------------------------------------------------------------------------------------


def _pi_ticks(ax, axis: str = "x") -> None:
    ticks = np.arange(5) * np.pi / 2
    labels = ["0", "π/2", "π", "3π/2", "2π"]
    if axis == "x":
        ax.set_xticks(ticks, labels)
    else:
        ax.set_yticks(ticks, labels)


def _shade_transitions(ax, t: np.ndarray, v_bl: np.ndarray, params: GaitParams, label: bool = False) -> None:
    # Between v_iE and v_{i+1,S} no gait is certain (eq 13's ramps): shade those times, whatever
    # the profile's shape, by masking on speed rather than on crossing times.
    vs, ve = transition_levels(params)
    mask = np.zeros(len(t), dtype=bool)
    for i in range(len(GAITS) - 1):
        mask |= (v_bl > ve[i]) & (v_bl < vs[i + 1])
    if mask.any():
        ax.fill_between(t, 0, 1, where=mask, transform=ax.get_xaxis_transform(), color="0.88", lw=0,
                        label="gait transition ($v_{iE} < v < v_{i+1,S}$)" if label else None, zorder=0)


def _gait_labels(ax, t: np.ndarray, v_bl: np.ndarray, params: GaitParams, y: float = 1.01) -> None:
    # Name each gait over the middle of the first stretch where it alone is selected.
    vs, ve = transition_levels(params)
    x0, x1 = ax.get_xlim()
    for i in range(len(GAITS)):
        lo = vs[i] if i > 0 else -np.inf
        hi = ve[i] if i < len(GAITS) - 1 else np.inf
        inside = (v_bl >= lo) & (v_bl <= hi) & (v_bl > 0) & (t >= x0) & (t <= x1)
        idx = np.flatnonzero(inside)
        if idx.size == 0:
            continue
        last = int(np.argmax(np.append(np.diff(idx) > 1, True)))  # end of the first contiguous run
        tm = 0.5 * (t[idx[0]] + t[idx[last]])
        ax.text(tm, y, GAIT_SHORT[i], transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                fontsize=8, color=GAIT_COLORS[i])


def _save(fig: Figure, out_dir: Path, name: str) -> Path:
    path = out_dir / name
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": 1})  # fast zlib: encoding was 10 % of the run
    return path



# ---------------------------------------------------------------------------------------------
# The figures
# ---------------------------------------------------------------------------------------------


def fig_basis(params: GaitParams, out_dir: Path) -> Path:
    """Fig 4: eqs (2)-(7) over the scaled cycle, stance [0, π) shaded, at Table 1's three speeds."""
    phi = np.linspace(0.0, 2 * np.pi, 361)
    speeds_bl = [1.98, 4.48, 7.23]
    fig = Figure(figsize=(12, 6.5), layout="constrained")
    axs = fig.subplots(2, 3, sharex=True)
    for j, joint in enumerate(BASIS_JOINTS):
        ax = axs.flat[j]
        ax.axvspan(0, np.pi, color="0.9", zorder=0, label="stance [0, π)" if j == 0 else None)
        for k, vb in enumerate(speeds_bl):
            v = min(vb * params.body_length, params.max_speed)
            s_f, s_h = equations.scaling_factors(v, params)
            s = s_f if j < 3 else s_h
            ax.plot(phi, basis_curves(phi, params, v)[joint], color=GAIT_COLORS[(0, 1, 4)[k]],
                    ls=("-", "--", "-.")[k], label=f"v = {vb:.2f} BL/s ({v:.2f} m/s), s = {s:.2f}")
        ax.set_title(f"({'abcdef'[j]}) {joint}, eq ({j + 2})" + (" — $s_F$" if j < 3 else " — $s_H$"), fontsize=10)
        _pi_ticks(ax)
        ax.set_xlim(0, 2 * np.pi)
        ax.set_ylabel("joint angle (rad)")
        if j >= 3:
            ax.set_xlabel("scaled gait cycle φ (rad): stance [0, π), swing [π, 2π)")
        ax.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=7, loc="best")
    if params.q_front == 0.0:
        # eq (8) with q_F = 0: the front curves are the same at every speed, drawn on top of each other
        axs[0, 1].text(0.02, 0.97, "$q_F$ = 0: front curves coincide", transform=axs[0, 1].transAxes, fontsize=8,
                       va="top")
    axs[1, 0].legend(*axs[1, 0].get_legend_handles_labels(), fontsize=7, loc="best")
    fig.suptitle(f"Fig. 4 — cyclic basis functions, eqs (2)-(7), scaled by eqs (8)-(9) "
                 f"($q_F$ = {params.q_front} s/m, $q_H$ = {params.q_hind} s/m)")
    return _save(fig, out_dir, "fig04_basis.png")


def fig_polar(params: GaitParams, out_dir: Path) -> Path:
    """Fig 5: the basis functions as radii r(φ); the polar origin is below every value because
    several joint angles are negative."""
    phi = np.linspace(0.0, 2 * np.pi, 361)
    v = min(params.characteristic_speeds_bl[0] * params.body_length, params.max_speed)
    curves = basis_curves(phi, params, v)
    fig = Figure(figsize=(11, 5.5), layout="constrained")
    for k, (title, joints) in enumerate((("(a) front leg", BASIS_JOINTS[:3]), ("(b) hind leg", BASIS_JOINTS[3:]))):
        ax = fig.add_subplot(1, 2, k + 1, projection="polar")
        vals = np.concatenate([curves[j] for j in joints])
        rmin, rmax = np.floor(vals.min() * 5) / 5 - 0.2, np.ceil(vals.max() * 5) / 5
        ax.fill_between(np.linspace(0, np.pi, 90), rmin, rmax, color="0.88", zorder=0, label="stance [0, π)")
        for j, joint in enumerate(joints):
            ax.plot(phi, curves[joint], color=GAIT_COLORS[j], lw=1.6, label=joint)
        ax.set_rlim(rmin, rmax)
        ax.set_rticks(np.round(np.linspace(rmin + 0.2, rmax, 4), 1))
        ax.set_rlabel_position(250)  # in the swing half, away from the stance shading
        ax.tick_params(axis="y", labelsize=8)
        ax.set_xticks(np.arange(8) * np.pi / 4, ["0", "π/4", "π/2", "3π/4", "π", "5π/4", "3π/2", "7π/4"])
        ax.set_title(f"{title}: r = joint angle (rad), θ = φ", fontsize=10)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.95, 1.05))
    fig.suptitle(f"Fig. 5 — cyclic basis functions in the r-φ plane, eqs (2)-(7) at v = {v:.2f} m/s "
                 f"(centre r = {rmin:.1f} rad)")
    return _save(fig, out_dir, "fig05_basis_polar.png")


def fig_likelihoods(params: GaitParams, out_dir: Path) -> Path:
    """Fig 7: eq (13) (with its rising-branch erratum fixed in the core) and eq (14)."""
    c = equations.CompiledParams.build(params)
    vmax = params.characteristic_speeds_bl[-1] * 1.15
    v = np.linspace(0.0, vmax, 1201)
    mu, dmu = equations.memberships(v, c)
    big_m, _ = equations.likelihoods(mu, dmu, params.sensitivity)
    vs, ve = transition_levels(params)
    fig = Figure(figsize=(11, 7), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True)
    for ax, y, title in ((axs[0], mu, "(a) membership functions $\\mu_i$, eq (13) (rising branch corrected)"),
                         (axs[1], big_m, f"(b) smoothed likelihoods $M_i$, eq (14), s = {params.sensitivity}")):
        for i in range(len(GAITS)):
            ax.plot(v, y[:, i], color=GAIT_COLORS[i], lw=1.8, label=f"{GAIT_LABELS[i]} (i = {i + 1})")
            ax.axvline(params.characteristic_speeds_bl[i], color=GAIT_COLORS[i], ls="--", lw=0.8)
            for b, nm in ((vs[i], "S"), (ve[i], "E")):
                if (nm == "S" and i > 0) or (nm == "E" and i < len(GAITS) - 1):
                    ax.axvline(b, color="0.6", ls=":", lw=0.8)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("likelihood (–)")
        ax.set_ylim(-0.05, 1.12)
        ax.grid(alpha=0.3)
    sec = axs[0].secondary_xaxis("top")
    sec.set_xticks(list(params.characteristic_speeds_bl), [f"$v_{i + 1}$" for i in range(5)])
    marks = np.concatenate([[0.0], vs[1:], ve[:-1], params.characteristic_speeds_bl, [vmax]])
    axs[1].set_xticks(sorted(set(np.round(marks, 2))))
    axs[1].set_xlim(0, vmax)
    axs[1].tick_params(axis="x", labelrotation=60, labelsize=8)
    axs[1].set_xlabel("speed v (body lengths/s); dashed: $v_i$, dotted: $v_{iS}$, $v_{iE}$ (eqs 11-12, "
                      f"r = {params.transition_ratio})")
    axs[0].legend(fontsize=8, loc="center right", bbox_to_anchor=(1.0, 0.45))
    fig.suptitle("Fig. 7 — gait transition by fuzzy logic")
    return _save(fig, out_dir, "fig07_likelihoods.png")


def fig_speed(traj: GaitTrajectory, params: GaitParams, out_dir: Path) -> Path:
    """Fig 11: the speed profile, with the characteristic speeds and their plateaus."""
    vs, ve = transition_levels(params)
    bl = params.body_length
    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax = fig.subplots()
    for i in range(len(GAITS)):
        lo = vs[i] if i > 0 else 0.0
        hi = ve[i] if i < len(GAITS) - 1 else max(ve[i], traj.speed.max() / bl) * 1.05
        ax.axhspan(lo * bl, hi * bl, color=GAIT_COLORS[i], alpha=0.12, lw=0)
        ax.axhline(params.characteristic_speeds_bl[i] * bl, color=GAIT_COLORS[i], ls="--", lw=0.8)
        ax.text(0.01, params.characteristic_speeds_bl[i] * bl, f"$v_{i + 1}$ = {params.characteristic_speeds_bl[i]} "
                f"BL/s, {GAIT_LABELS[i]}", transform=ax.get_yaxis_transform(), fontsize=8, va="bottom",
                color=GAIT_COLORS[i])
    if not np.array_equal(traj.command, traj.speed):
        ax.plot(traj.t, traj.command, color="0.5", lw=1.0, label="commanded speed")
    ax.plot(traj.t, traj.speed, color="k", lw=1.8, label="speed v(t) used by the generator")
    top = max(traj.speed.max(), traj.command.max(), params.characteristic_speeds_bl[-1] * bl) * 1.08
    ax.set_ylim(0, top)
    ax.set_xlim(traj.t[0], traj.t[-1] if len(traj) > 1 else traj.t[0] + 1)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("speed v (m/s)")
    sec = ax.secondary_yaxis("right", functions=(lambda x: x / bl, lambda x: x * bl))
    sec.set_ylabel("speed (body lengths/s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("Fig. 11 — speed profile; bands: each gait's plateau $[v_{iS}, v_{iE}]$ (eqs 11-12)", fontsize=10)
    return _save(fig, out_dir, "fig11_speed.png")


def _break_wraps(y: np.ndarray) -> np.ndarray:
    # The circular blend lives on [0, 1) with 0 ≡ 1; a jump of a whole cycle is not motion.
    y = y.astype(float).copy()
    y[1:][np.abs(np.diff(y)) > 0.5] = np.nan
    return y


def fig_offsets(traj: GaitTrajectory, traj_circ: GaitTrajectory, params: GaitParams, out_dir: Path) -> Path:
    """Fig 12: the four components of R_df(v(t)), eq (15), and the circular alternative."""
    v_bl = traj.speed / params.body_length
    fig = Figure(figsize=(11, 5), layout="constrained")
    ax = fig.subplots()
    _shade_transitions(ax, traj.t, v_bl, params, label=True)
    for j in range(4):
        ax.plot(traj.t, traj.offsets[:, j], color=LEG_COLORS[j], lw=1.8, label=f"$R_{{df}}^{{{LEGS[j]}}}$ "
                f"({LEG_LABELS[j]}), eq (15)")
    for j in range(1, 4):
        ax.plot(traj_circ.t, _break_wraps(traj_circ.offsets[:, j]), color=LEG_COLORS[j], lw=1.2, ls="--",
                label=f"{LEG_LABELS[j]}, circular blend" if j == 1 else None)
    ax.plot([], [], color="0.3", ls="--", label="dashed: circular mean (0 ≡ 1)")
    ax.set_xlim(traj.t[0], traj.t[-1] if len(traj) > 1 else traj.t[0] + 1)
    ax.set_ylim(-0.02, 1.02)
    _gait_labels(ax, traj.t, v_bl, params)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("footfall offset after LF (fraction of a cycle)")
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    keep = [k for k, lab in enumerate(labels) if "circular blend" not in lab]
    ax.legend([handles[k] for k in keep], [labels[k] for k in keep], fontsize=8, loc="upper left")
    ax.set_title("Fig. 12 — components of $R_{df}$ vs time: solid eq (15) (linear sum), dashed circular blend\n",
                 fontsize=10)
    return _save(fig, out_dir, "fig12_offsets.png")


def fig_cycle(traj: GaitTrajectory, params: GaitParams, out_dir: Path) -> Path:
    """Fig 13: T_cycle (eq 18) and the stance ratio T_st/T_cycle, with Table 1's measurements."""
    v_bl = traj.speed / params.body_length
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True)
    finite = np.isfinite(traj.t_cycle)
    tc = np.where(finite, traj.t_cycle, np.nan)
    axs[0].plot(traj.t, tc, color="k", lw=1.8, label="$T_{cycle} = T_{st} + T_{sw}$, eqs (18)-(19)")
    axs[0].axhline(params.swing_time, color="tab:gray", ls="--", lw=1, label=f"$T_{{sw}}$ = {params.swing_time} s")
    axs[1].plot(traj.t, traj.duty, color="k", lw=1.8, label="$T_{st}/T_{cycle}$")
    for k, (vb, front, hind) in enumerate(TABLE1):
        tk = crossing_time(traj.t, v_bl, vb)
        if tk is None:
            continue
        for data, mk, nm in ((front, "o", "front"), (hind, "s", "hind")):
            lab = f"Table 1, {nm} leg (dog)" if k == 0 else None
            axs[0].plot(tk, sum(data), mk, mfc="none", color="tab:red" if nm == "front" else "tab:blue", label=lab)
            axs[1].plot(tk, data[0] / sum(data), mk, mfc="none", color="tab:red" if nm == "front" else "tab:blue",
                        label=lab)
    for ax in axs:
        _shade_transitions(ax, traj.t, v_bl, params)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    top = np.nanmax(tc) if finite.any() else 1.0
    if not finite.all():
        axs[0].text(0.01, 0.95, f"$T_{{cycle}}$ = ∞ (standstill) for {np.count_nonzero(~finite)} of {len(tc)} samples",
                    transform=axs[0].transAxes, fontsize=8, va="top")
    axs[0].set_ylim(0, min(top, 5 * params.swing_time) * 1.05)
    axs[0].set_ylabel("$T_{cycle}$ (s)")
    axs[0].set_title("(a) total period of one gait cycle (→ ∞ as v → 0)", fontsize=10, pad=14)
    axs[1].set_ylim(0, 1.02)
    axs[1].set_ylabel("stance ratio (–)")
    axs[1].set_title("(b) ratio of the stance", fontsize=10)
    axs[1].set_xlabel("time t (s)")
    axs[1].set_xlim(traj.t[0], traj.t[-1] if len(traj) > 1 else traj.t[0] + 1)
    _gait_labels(axs[0], traj.t, v_bl, params)
    fig.suptitle(f"Fig. 13 — cycle period and stance ratio ($T_{{sw}}$ = {params.swing_time} s, "
                 f"$l_{{leg}}Δθ_e$ = {params.stance_stride} m)")
    return _save(fig, out_dir, "fig13_cycle.png")


def _window_names(w: Window, i: int, j: int, tex: bool) -> tuple[str, str]:
    """Names of the window's two edges in the order the speed passes them."""
    lo, hi = (f"$v_{{{i + 1}E}}$", f"$v_{{{j + 1}S}}$") if tex else (f"v{i + 1}E", f"v{j + 1}S")
    return (lo, hi) if w.rising else (hi, lo)


def transition_name(i: int, j: int, rising: bool = True) -> str:
    """``"walk → canter via trot"``; reversed for a decelerating profile."""
    ends = (GAIT_LABELS[i], GAIT_LABELS[j]) if rising else (GAIT_LABELS[j], GAIT_LABELS[i])
    via = [GAIT_LABELS[g] for g in range(i + 1, j)]
    return f"{ends[0]} → {ends[1]}" + (f" via {', '.join(via if rising else via[::-1])}" if via else "")


def _window_bounds(w: Window, i: int, j: int, sample_period: float) -> str:
    n0, n1 = _window_names(w, i, j, tex=False)
    text = f"{n0} = {w.v_from:.2f} → {n1} = {w.v_to:.2f} BL/s, t = {min(w.t0, w.t1):.2f}–{max(w.t0, w.t1):.2f} s"
    if abs(w.t1 - w.t0) <= 1.5 * sample_period:
        # a step profile: the window has no width, only the margin around it is drawn
        text += " (a jump: the speed crosses the window within one sample)"
    return text


def _window_text(w: Window, i: int, j: int, sample_period: float) -> str:
    return f"{transition_name(i, j, w.rising)}: {_window_bounds(w, i, j, sample_period)}"


def _padded(w: Window, traj: GaitTrajectory) -> tuple[float, float]:
    # One gait cycle either side of the paper's window, so the steady gaits before and after the
    # transition are visible (Fig 17's window is shorter than two cycles on the paper ramp).
    a, b = sorted((w.t0, w.t1))
    tc = np.interp([a, b], traj.t, np.where(np.isfinite(traj.t_cycle), traj.t_cycle, 0.0))
    return max(traj.t[0], a - min(tc[0], 2.0)), min(traj.t[-1], b + min(tc[1], 2.0))


def _mark_window(ax, traj: GaitTrajectory, params: GaitParams, w: Window, i: int, j: int, label: bool) -> None:
    """Dotted: the window's edges (eqs 11-12); dash-dotted: plateau edges of the gaits passed on the
    way (Fig 16 crosses the trot's plateau [v_2S, v_2E])."""
    marks = list(zip((w.t0, w.t1), _window_names(w, i, j, tex=True), (":", ":"), strict=True))
    vs, ve = transition_levels(params)
    v_bl = traj.speed / params.body_length
    a, b = sorted((w.t0, w.t1))
    sel = (traj.t >= a) & (traj.t <= b)
    for g in range(i + 1, j):
        for lvl, nm in ((vs[g], f"$v_{{{g + 1}S}}$"), (ve[g], f"$v_{{{g + 1}E}}$")):
            tl = crossing_time(traj.t[sel], v_bl[sel], lvl)
            if tl is not None:
                marks.append((tl, nm, "-."))
    for tx, _nm, ls in marks:
        ax.axvline(tx, color="k" if ls == ":" else "0.4", ls=ls, lw=1.0)
    if label:
        # as ticks of a top axis: outside the data, so no legend or curve can hide them
        top = ax.secondary_xaxis("top")
        top.set_xticks([m[0] for m in marks], [m[1] for m in marks])
        top.tick_params(labelsize=8, length=3)


def _window(traj: GaitTrajectory, params: GaitParams, i: int, j: int) -> Window | None:
    """The paper's window for a transition from gait i to gait j > i: v_iE to v_jS (eqs 11-12)."""
    vs, ve = transition_levels(params)
    return passage_window(traj.t, traj.speed / params.body_length, ve[i], vs[j])


def _headroom(ax, frac: float = 0.28) -> None:
    # Room above the curves for the legend and the window labels, so neither hides data.
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + frac * (hi - lo))


def fig_time_offsets(traj: GaitTrajectory, params: GaitParams, out_dir: Path,
                     windows: Sequence[tuple[str, int, int, Window | None]]) -> Path:
    """Fig 14: τ = T_cycle R_df (eq 17) in the walk→trot and trot→transverse-gallop windows."""
    v_bl = traj.speed / params.body_length
    present = [w for w in windows if w[3] is not None]
    fig = Figure(figsize=(6.5 * len(present), 5), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, len(present)))
    tau = np.where(np.isfinite(traj.t_cycle), traj.t_cycle, np.nan)[:, None] * traj.offsets
    for ax, (title, i, j, w) in zip(axs, present, strict=True):
        a, b = _padded(w, traj)
        sel = (traj.t >= a) & (traj.t <= b)
        _shade_transitions(ax, traj.t[sel], v_bl[sel], params)
        for k in range(4):
            ax.plot(traj.t[sel], tau[sel, k], color=LEG_COLORS[k], lw=1.8,
                    label=f"$τ^{{{LEGS[k]}}}$ ({LEG_LABELS[k]})")
        ax.set_xlim(a, b)
        _headroom(ax, 0.2)
        _mark_window(ax, traj, params, w, i, j, label=True)
        ax.set_title(f"{title} {_window_text(w, i, j, params.sample_period)}", fontsize=9, wrap=True)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("desired time interval τ after LF (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper center", ncol=4)
    fig.suptitle("Fig. 14 — desired time intervals τ = $T_{cycle}(v) R_{df}(v)$, eq (17); grey: transition; dotted: "
                 "the window's edges; dash-dotted: plateau edges (eqs 11-12)", fontsize=10)
    return _save(fig, out_dir, "fig14_time_offsets.png")


def backward_phase(t: np.ndarray, phases: np.ndarray) -> list[tuple[float, float] | None]:
    """Per leg, the first stretch ``(t_start, t_end)`` during which φ decreases (ignoring the wrap
    from 2π to 0), or ``None``. With eq (15)'s linear blend a footfall offset can move faster than
    the cycle advances (trot → transverse gallop, RH: 0 → 0.8), and then the leg's phase runs
    backwards; the paper's Fig 15 text says the indexes "continuously increased"."""
    d = np.diff(np.asarray(phases, dtype=float), axis=0)
    out: list[tuple[float, float] | None] = []
    for k in range(d.shape[1]):
        back = (d[:, k] < 0.0) & (d[:, k] > -np.pi)
        idx = np.flatnonzero(back)
        if idx.size == 0:
            out.append(None)
            continue
        gaps = np.flatnonzero(np.diff(idx) > 1)
        last = idx[gaps[0]] if gaps.size else idx[-1]
        out.append((float(t[idx[0]]), float(t[last + 1])))
    return out


def fig_phases(traj: GaitTrajectory, params: GaitParams, out_dir: Path,
               windows: Sequence[tuple[str, int, int, Window | None]]) -> Path:
    """Fig 15: the wrapped leg phases φ (eqs 22-24), one row per leg so the sawtooths do not overlap."""
    present = [w for w in windows if w[3] is not None]
    fig = Figure(figsize=(7 * len(present), 8.5), layout="constrained")
    axs = fig.subplots(4, len(present), sharex="col", squeeze=False)
    for col, (title, i, j, w) in enumerate(present):
        a, b = _padded(w, traj)
        sel = (traj.t >= a) & (traj.t <= b)
        back = backward_phase(traj.t[sel], traj.phases[sel])
        for k in range(4):
            ax = axs[k, col]
            ax.axhspan(0, np.pi, color="0.92", zorder=0)
            ax.plot(traj.t[sel], _break_wraps(traj.phases[sel, k] / (2 * np.pi)) * 2 * np.pi,
                    color=LEG_COLORS[k], lw=1.4, label=f"$φ^{{{LEGS[k]}}}$ ({LEG_LABELS[k]})")
            if back[k] is not None:
                b0, b1 = back[k]
                ax.axvspan(b0, b1, color="gold", alpha=0.4, lw=0)
                ax.text(b0, 2 * np.pi * 1.14, f"φ decreases {b0:.2f}–{b1:.2f} s: $R_{{df}}^{{{LEGS[k]}}}$ "
                        "(eq 15) moves faster than the cycle ", fontsize=7, va="center", ha="right",
                        bbox=dict(boxstyle="round,pad=0.2", fc="lightyellow", ec="0.6"))
            ax.set_ylim(0, 2 * np.pi * 1.3)
            ax.set_yticks(np.arange(5) * np.pi / 2, ["0", "π/2", "π", "3π/2", "2π"])
            ax.set_ylabel(f"φ {LEG_LABELS[k]} (rad)")
            ax.set_xlim(a, b)
            _mark_window(ax, traj, params, w, i, j, label=k == 0)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper right", framealpha=0.9, ncol=1)
        axs[0, col].set_title(f"{title} {_window_text(w, i, j, params.sample_period)}", fontsize=9, wrap=True)
        axs[3, col].set_xlabel("time t (s)")
    fig.suptitle("Fig. 15 — leg phase indices φ on the scaled cycle, wrapped to [0, 2π), eqs (22)-(24); "
                 "grey band: stance [0, π)", fontsize=11)
    return _save(fig, out_dir, "fig15_phases.png")


def fig_joints(traj: GaitTrajectory, params: GaitParams, out_dir: Path, name: str, fig_no: int,
               i: int, j: int, w: Window) -> Path:
    """Figs 16-18: the twelve joint angles through one transition, (a) front legs, (b) hind legs."""
    v_bl = traj.speed / params.body_length
    a, b = _padded(w, traj)
    sel = (traj.t >= a) & (traj.t <= b)
    back = backward_phase(traj.t[sel], traj.phases[sel])
    fig = Figure(figsize=(14, 8.5), layout="constrained")
    axs = fig.subplots(3, 2, sharex=True)
    for col, (side, legs) in enumerate((("(a) front legs", ("lf", "rf")), ("(b) hind legs", ("lh", "rh")))):
        joints = BASIS_JOINTS[:3] if col == 0 else BASIS_JOINTS[3:]
        reversed_legs = [leg for leg in legs if back[LEGS.index(leg)] is not None]
        for row in range(3):
            ax = axs[row, col]
            _shade_transitions(ax, traj.t[sel], v_bl[sel], params)
            for leg in reversed_legs:
                ax.axvspan(*back[LEGS.index(leg)], color="gold", alpha=0.45, lw=0)
            for leg, ls in zip(legs, ("-", "--"), strict=True):
                k = JOINT_NAMES.index(f"{leg}_{joints[row]}")
                ax.plot(traj.t[sel], traj.q[sel, k], color=LEG_COLORS[LEGS.index(leg)], ls=ls, lw=1.4,
                        label=f"{leg.upper()} {joints[row]}")
            ax.set_xlim(a, b)
            _headroom(ax)
            _mark_window(ax, traj, params, w, i, j, label=row == 0)
            ax.set_ylabel(f"{joints[row]} angle (rad)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper right", ncol=2, framealpha=0.9)
        notes = [f"gold: φ of {leg.upper()} runs backwards {back[LEGS.index(leg)][0]:.2f}–"
                 f"{back[LEGS.index(leg)][1]:.2f} s (eq 15's linear blend, see Fig. 15)" for leg in reversed_legs]
        axs[0, col].set_title("\n".join([side, *notes]), fontsize=10)
        axs[2, col].set_xlabel("time t (s)")
    fig.suptitle(f"Fig. {fig_no} — joint-angle trajectories, {transition_name(i, j, w.rising)} "
                 f"({_window_bounds(w, i, j, params.sample_period)})\n"
                 "eqs (2)-(9) at φ from eqs (22)-(24); dotted: the paper's window (one cycle of margin each side), "
                 "dash-dotted: plateau edges; grey: transition", fontsize=10)
    return _save(fig, out_dir, name)


def fig_footfalls(traj: GaitTrajectory, params: GaitParams, out_dir: Path) -> tuple[Path, list[str]]:
    """Fig 19: stance (1) / swing (0) of each foot; at each characteristic speed one cycle, from an
    LF heel-strike to the next, is boxed and its heel-strikes numbered ①-④ (Table 2's order)."""
    v_bl = traj.speed / params.body_length
    t_char = characteristic_times(traj.t, v_bl, params)
    boxes: list[tuple[int, CycleFootfalls]] = []
    notes: list[str] = []
    for g, tc in enumerate(t_char):
        cyc = highlight_cycle(traj.t, traj.stance, tc) if tc is not None else None
        ff = footfall_order(traj.t, traj.stance, cyc) if cyc is not None else None
        if ff is None:
            notes.append(f"no {GAIT_LABELS[g]} cycle")
            continue
        boxes.append((g, ff))
    fig = Figure(figsize=(15, 9), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=(1.15, 1.0))
    axs = top.subplots(4, 1, sharex=True)
    xlim = (traj.t[0], traj.t[-1] if len(traj) > 1 else traj.t[0] + 1)
    for k in range(4):
        ax = axs[k]
        s = traj.stance[:, k].astype(float)
        ax.fill_between(traj.t, 0, s, step="post", color=LEG_COLORS[k], alpha=0.35, lw=0)
        ax.step(traj.t, s, where="post", color=LEG_COLORS[k], lw=0.7)
        for _g, ff in boxes:
            ax.axvspan(ff.t0, ff.t1, color="0.45", alpha=0.35, lw=0)
            ax.text(ff.times[LEGS[k]], 0.5, CIRCLED[ff.order[LEGS[k]] - 1], fontsize=9, ha="left", va="center")
        ax.set_ylim(-0.1, 1.15)
        ax.set_yticks([0, 1])
        ax.set_ylabel(LEG_LABELS[k], rotation=0, ha="right", va="center")
        ax.set_xlim(*xlim)
    for g, ff in boxes:
        axs[0].text(0.5 * (ff.t0 + ff.t1), 1.2, f"$v_{g + 1}$", ha="center", va="bottom", fontsize=8)
    # Sec 5.2: the swing width should stay T_sw while the stance shrinks; flag the swings that do not.
    swings = swing_durations(traj.t, traj.stance)
    long_limit = 1.2 * params.swing_time
    longest = None
    for k, sw in enumerate(swings):
        for t_up, dur in sw[sw[:, 1] > long_limit]:
            axs[k].axvspan(t_up, t_up + dur, ymin=0.0, ymax=0.12, color="gold", lw=0)
            if longest is None or dur > longest[1]:
                longest = (k, dur, t_up)
    all_sw = np.concatenate([sw[:, 1] for sw in swings]) if any(len(sw) for sw in swings) else np.array([])
    if all_sw.size:
        txt = (f"swings: median {np.median(all_sw):.3f} s, range {all_sw.min():.3f}–{all_sw.max():.3f} s "
               f"($T_{{sw}}$ = {params.swing_time} s)")
        if longest is not None:
            txt += (f"; gold: swings > 1.2 $T_{{sw}}$, longest {LEG_LABELS[longest[0]]} {longest[1]:.2f} s "
                    f"at t = {longest[2]:.2f} s")
        axs[3].text(0.0, -0.55, txt, transform=axs[3].transAxes, fontsize=8, va="top")
    axs[3].set_xlabel("time t (s)")
    top.suptitle("Fig. 19 — ground contact indicators (1 = stance, 0 = swing); grey boxes: one cycle "
                 "(LF heel-strike to the next) at each characteristic speed $v_i$, numbers: order of heel-strikes",
                 fontsize=10)
    # always five zoom panels, one per gait, so a missing gait reads as "not reached", not as a gap
    zaxs = np.atleast_1d(bottom.subplots(1, len(GAITS)))
    by_gait = dict(boxes)
    for g, ax in enumerate(zaxs):
        ff = by_gait.get(g)
        if ff is None:
            ax.text(0.5, 0.5, f"$v_{g + 1}$ {GAIT_LABELS[g]}:\nno full cycle in the profile", ha="center",
                    va="center", transform=ax.transAxes, fontsize=9, color="0.4")
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        period = ff.t1 - ff.t0
        a, b = ff.t0 - 0.35 * period, ff.t1 + 0.35 * period
        sel = (traj.t >= a) & (traj.t <= b)
        ax.axvspan(ff.t0, ff.t1, color="0.8", zorder=0)
        for k in range(4):
            y0 = 3 - k
            ax.fill_between(traj.t[sel], y0 + 0.1, y0 + 0.1 + 0.7 * traj.stance[sel, k], step="post",
                            color=LEG_COLORS[k], alpha=0.8, lw=0)
            ax.text(ff.times[LEGS[k]] + 0.01 * period, y0 + 0.45, CIRCLED[ff.order[LEGS[k]] - 1],
                    fontsize=13, ha="left", va="center", color="k")
        ax.set_yticks([3.45, 2.45, 1.45, 0.45], LEG_LABELS)
        ax.set_ylim(0, 4)
        ax.set_xlim(a, b)
        ax.set_xlabel("time t (s)")
        expect = table2_order(params.footfall_offsets[GAITS[g]])
        seq = " ".join(f"{leg.upper()}{ff.order[leg]}" for leg in sorted(LEGS, key=lambda x: ff.order[x]))
        ok = "= Table 2" if expect == ff.order else "≠ Table 2!"
        v_here = float(np.interp(0.5 * (ff.t0 + ff.t1), traj.t, v_bl))
        ax.set_title(f"$v_{g + 1}$ {GAIT_LABELS[g]}, v ≈ {v_here:.2f} BL/s\n"
                     f"T = {period:.3f} s, duty {np.interp(ff.t0, traj.t, traj.duty):.2f}\n{seq} {ok}",
                     fontsize=9)
    bottom.suptitle("zoom on each boxed cycle (±35 % of a cycle); bars: stance", fontsize=10)
    return _save(fig, out_dir, "fig19_footfalls.png"), notes


def kernel_jumps(params: GaitParams, speed: float, joint: str = "lf_wrist", cycles: float = 2.0):
    """Run ``cycles`` gait cycles at a constant ``speed`` (m/s) with eq (22)'s piecewise-linear
    kernel and with ``smooth_kernel=True``. Returns ``(linear, smooth, edges, jump_linear,
    jump_smooth)``: the two trajectories, the sample indices of LF's lift-offs and touch-downs,
    and per kernel the largest change of the joint's q̇ across one of those samples (rad/s)."""
    _, _, _, _, t_cycle = equations.timing(speed, params)
    n = int(np.ceil(cycles * float(t_cycle) / params.sample_period)) + 1
    k = JOINT_NAMES.index(joint)
    base = params.replace(speed_filter_time_constant=0.0)
    lin = generate(np.full(n, speed), base.replace(smooth_kernel=False))
    smo = generate(np.full(n, speed), base.replace(smooth_kernel=True))
    leg = LEGS.index(joint.split("_")[0])
    edges = np.flatnonzero(np.diff(lin.stance[:, leg].astype(int)) != 0) + 1

    def jump(tr: GaitTrajectory) -> float:
        return float(np.max(np.abs(tr.qdot[edges, k] - tr.qdot[edges - 1, k]))) if edges.size else 0.0

    return lin, smo, edges, jump(lin), jump(smo)


def fig_kernel(params: GaitParams, out_dir: Path, joint: str = "lf_wrist") -> tuple[Path, float, float]:
    """The phase kernel's velocity jump: eq (22) is piecewise linear, so dφ/dt (and with it q̇)
    jumps where stance meets swing; ``smooth_kernel=True`` (C1 Hermite) removes the jump. Drawn at
    the rotary gallop's speed, where the stance and swing rates of eqs (20)-(21) differ most."""
    v = min(params.characteristic_speeds_bl[-1] * params.body_length, params.max_speed)
    lin, smo, edges, j_lin, j_smo = kernel_jumps(params, v, joint)
    k = JOINT_NAMES.index(joint)
    leg = LEGS.index(joint.split("_")[0])
    fig = Figure(figsize=(11, 7), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True)
    for tr, ls, col, lab, jmp in ((lin, "-", "tab:red", "eq (22), piecewise linear", j_lin),
                                  (smo, "--", "tab:blue", "smooth_kernel = True (C1 Hermite)", j_smo)):
        axs[0].plot(tr.t, _break_wraps(tr.phases[:, leg] / (2 * np.pi)) * 2 * np.pi, ls=ls, color=col, lw=1.6,
                    label=lab)
        axs[1].plot(tr.t, tr.qdot[:, k], ls=ls, color=col, lw=1.6,
                    label=f"{lab}: |Δq̇| across lift-off/touch-down ≤ {jmp:.2f} rad/s")
    for e in edges:
        for ax in axs:
            ax.axvline(lin.t[e], color="0.5", ls=":", lw=0.9)
    axs[0].set_ylabel(f"φ of {LEG_LABELS[leg]} (rad)")
    axs[0].set_ylim(-0.2, 2 * np.pi * 1.25)
    _pi_ticks(axs[0], "y")
    axs[0].set_title("(a) leg phase index: the linear kernel bends at φ = π (lift-off) and 2π ≡ 0 (touch-down)",
                     fontsize=10)
    axs[1].set_ylabel(f"q̇ {joint.replace('_', ' ').upper()} (rad/s)")
    axs[1].set_xlabel(f"time t (s); dotted: lift-off / touch-down of {LEG_LABELS[leg]}")
    axs[1].set_title("(b) joint velocity", fontsize=10)
    _headroom(axs[1], 0.3)
    for ax in axs:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", ncol=2 if ax is axs[0] else 1)
    _, duty, _, _, _ = equations.timing(v, params)
    fig.suptitle(f"Phase-kernel velocity jump (eqs 20-22) at constant v = {v:.2f} m/s "
                 f"({v / params.body_length:.2f} BL/s, duty {float(duty):.2f}), two cycles, "
                 f"sample period {params.sample_period * 1e3:g} ms")
    return _save(fig, out_dir, "kernel_velocity_jump.png"), j_lin, j_smo


# ---------------------------------------------------------------------------------------------
# Entry point used by `drake-gait plot`
# ---------------------------------------------------------------------------------------------

#: (file, figure number, title, from gait, to gait) for Figs 16-18, windows v_iE .. v_jS.
JOINT_FIGURES = (
    ("fig16_walk_to_canter.png", 16, "walk → canter via trot", 0, 2),
    ("fig17_canter_to_transverse.png", 17, "canter → transverse gallop", 2, 3),
    ("fig18_transverse_to_rotary.png", 18, "transverse → rotary gallop", 3, 4),
)
#: Figs 14-15 subfigures: (title, from gait, to gait).
PHASE_WINDOWS = (("(a)", 0, 1), ("(b)", 1, 3))


def write_figures(params: GaitParams, speeds: np.ndarray, out_dir: Path,
                  progress: Callable[[str], None] = lambda _msg: None) -> list[Path]:
    """Write the paper's figures for the commanded ``speeds`` (m/s, one per sample period) into
    ``out_dir``; returns the files written. Transition figures the profile never reaches are
    skipped (or drawn with the part that exists), each with a message through ``progress``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    speeds = np.asarray(speeds, dtype=float).ravel()
    if speeds.size == 0:
        raise ValueError("no speed samples to plot (duration 0?)")
    traj = generate(speeds, params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the clamping warnings were already given by the first run
        other = generate(speeds, params.replace(circular_blend=not params.circular_blend))
    traj_lin, traj_circ = (other, traj) if params.circular_blend else (traj, other)
    v_bl = traj.speed / params.body_length
    span = f"{v_bl.min():.2f}–{v_bl.max():.2f} BL/s"
    paths: list[Path] = []

    def done(path: Path, what: str) -> None:
        paths.append(path)
        progress(f"{path.name}: {what}")

    done(fig_basis(params, out_dir), "cyclic basis functions, eqs (2)-(9), at 1.98/4.48/7.23 BL/s")
    done(fig_polar(params, out_dir), "basis functions in polar r-φ form (Fig 5)")
    done(fig_likelihoods(params, out_dir), "membership functions μ_i (eq 13) and likelihoods M_i (eq 14)")
    done(fig_speed(traj, params, out_dir), f"speed profile, {traj.t[-1]:.2f} s, {span}")
    done(fig_offsets(traj_lin, traj_circ, params, out_dir), "R_df vs time, eq (15) solid, circular blend dashed")
    done(fig_cycle(traj, params, out_dir), "T_cycle and stance ratio vs time (eqs 18-19, Table 1 marked)")

    windows = [(title, i, j, _window(traj, params, i, j)) for title, i, j in PHASE_WINDOWS]
    missing = [f"{title} {transition_name(i, j)}" for title, i, j, w in windows if w is None]
    for fname, fn, what in (("fig14_time_offsets.png", fig_time_offsets, "time intervals τ (eq 17)"),
                            ("fig15_phases.png", fig_phases, "wrapped leg phases φ (eqs 22-24)")):
        if len(missing) == len(windows):
            progress(f"{fname}: skipped — the profile ({span}) passes neither walk→trot nor trot→transverse gallop")
            continue
        note = f"; {', '.join(missing)} skipped (not reached, profile {span})" if missing else ""
        done(fn(traj, params, out_dir, windows), f"{what} in the transition windows{note}")

    vs, ve = transition_levels(params)
    for fname, fn, title, i, j in JOINT_FIGURES:
        w = _window(traj, params, i, j)
        if w is None:
            progress(f"{fname}: skipped — the profile ({span}) never passes from v_{i + 1}E = {ve[i]:.2f} "
                     f"to v_{j + 1}S = {vs[j]:.2f} BL/s ({title})")
            continue
        done(fig_joints(traj, params, out_dir, fname, fn, i, j, w),
             f"joint angles, {transition_name(i, j, w.rising)}, {_window_bounds(w, i, j, params.sample_period)}")

    path, notes = fig_footfalls(traj, params, out_dir)
    done(path, "footfall diagram" + (f" ({'; '.join(notes)}: not reached)" if notes else ", five cycles boxed"))
    path, j_lin, j_smooth = fig_kernel(params, out_dir)
    done(path, f"kernel velocity jump: |Δq̇| at lift-off/touch-down {j_lin:.2f} rad/s (eq 22) vs {j_smooth:.2f} rad/s "
             "(smooth)")
    return paths
