"""Fit the cyclic basis functions (eqs 2-7) and their speed scaling (eqs 8-9) to measured joint angles.

The paper obtained eqs (2)-(7) by scaling each measured gait cycle so that stance fills [0, pi) and
swing [pi, 2 pi) (section 2.4) and describing the curves with two harmonics. :func:`fit` does the
same for anyone's data: it maps every sample of every leg to the scaled cycle, then fits, per joint
and pooled over the left and right leg of a pair (they share a basis in eqs 2-7),

    q = offset + s (scaled_offset + a1 cos(phi + phase1) + a2 cos(2 phi + phase2)),  s = q_pair v + 1,

by least squares. For a fixed ``q_pair`` the model is linear in its coefficients (the harmonics as
cos/sin pairs), so ``q_front`` and ``q_hind`` are found by a bounded 1-D search over the residual
left after the linear solve (variable projection), each pair's three joints sharing one ``q``.
Pure numpy: no Drake import here. The choices the paper leaves open (how cycles are segmented, how
a cycle is mapped to phi, when offset and scaled_offset can be told apart) are in
``docs/paper-notes.md``, section "Fitting the basis to data".
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import equations
from .generator import _accumulate_phase
from .params import BASIS_JOINTS, FRONT_JOINTS, HIND_JOINTS, LEGS, GaitParams, JointBasis, leg_is_front, leg_joints

#: The fit needs this many complete cycles (touchdown to touchdown) per leg it uses.
MIN_CYCLES = 2
#: Below this spread of the used speeds (m/s) q_front / q_hind cannot be told from the amplitudes:
#: they keep the base value.
MIN_SPEED_SPAN = 0.05
#: offset and scaled_offset are separable only through the speed-dependence of s = q v + 1; when
#: |q| (v_max - v_min) is below this (s varies by less than 1 %), scaled_offset keeps the base value.
MIN_SCALE_SPAN = 0.01
#: Upper end of the q search, s/m (the lower end is the validity bound q > -1/max_speed).
Q_MAX = 3.0
SEGMENT_MODES = ("auto", "stance", "timing")


class FitDataError(ValueError):
    """Data the fit cannot use; the message names the value, the rule and where it came from."""


def _at(source: str, column: str | None = None, row: int | None = None) -> str:
    parts = [source]
    if column is not None:
        parts.append(f"column '{column}'")
    if row is not None:
        parts.append(f"row {row}")
    return ", ".join(parts)


def _q_column(leg: str, joint: str) -> str:
    return f"q_{leg}_{joint}"


@dataclass(frozen=True)
class FitData:
    """Samples to fit: times (s), speeds (m/s), joint angles (rad) and optional stance flags.

    ``q`` maps column names ``q_<leg>_<joint>`` (the names ``drake-gait trajectory --csv`` writes) to
    arrays; ``stance`` maps legs (``lf``, ...) to 0/1 arrays. ``source`` names the origin in errors;
    rows are counted from 1 (the first sample; in a CSV, the first line after the header).
    """

    t: np.ndarray
    speed: np.ndarray
    q: Mapping[str, np.ndarray]
    stance: Mapping[str, np.ndarray] = field(default_factory=dict)
    source: str = "<arrays>"

    @classmethod
    def from_arrays(cls, t, speed, q: Mapping[str, Sequence[float]], stance: Mapping[str, Sequence[float]] | None = None,
                    source: str = "<arrays>") -> FitData:
        t = np.asarray(t, dtype=float).ravel()
        cols = {"speed": np.asarray(speed, dtype=float).ravel()}
        cols.update({k: np.asarray(v, dtype=float).ravel() for k, v in q.items()})
        st = {k: np.asarray(v, dtype=float).ravel() for k, v in (stance or {}).items()}
        for name, arr in list(cols.items()) + [(f"stance_{k}", v) for k, v in st.items()]:
            if len(arr) != len(t):
                raise FitDataError(f"{_at(source, name)}: has {len(arr)} values but column 't' has {len(t)}: "
                                   "every column needs one value per sample")
        speed_arr = cols.pop("speed")
        for name in cols:
            _known_q_column(name, source)
        for leg in st:
            if leg not in LEGS:
                raise FitDataError(f"{_at(source, f'stance_{leg}')}: unknown leg '{leg}' (legs: {', '.join(LEGS)})")
        return cls(t, speed_arr, cols, st, source)


def _known_q_column(name: str, source: str) -> tuple[str, str]:
    parts = name.split("_", 2)
    if len(parts) != 3 or parts[0] != "q" or parts[1] not in LEGS or parts[2] not in leg_joints(parts[1]):
        known = ", ".join(_q_column(leg, j) for leg in LEGS for j in leg_joints(leg))
        raise FitDataError(f"{_at(source, name)}: not a joint-angle column (known: {known})")
    return parts[1], parts[2]


def read_fit_csv(path: str | Path) -> FitData:
    """Read a CSV with a header: ``t``, ``speed``, any ``q_<leg>_<joint>``, optional ``stance_<leg>``.

    Other columns (``drake-gait trajectory --csv`` also writes qdot, phases, offsets ...) are ignored.
    """
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise FitDataError(f"{src}: no such file")
    with path.open(newline="") as fh:
        reader = csv.reader(fh)
        header = [h.strip() for h in next(reader, [])]
        rows = list(reader)
    if not header:
        raise FitDataError(f"{src}: empty file (the fit needs a header with columns t, speed and q_<leg>_<joint>)")
    for name in ("t", "speed"):
        if name not in header:
            raise FitDataError(f"{_at(src, name)}: missing (the fit needs columns t, speed and at least one "
                               "q_<leg>_<joint>)")
    q_names = [h for h in header if h.startswith("q_")]
    for name in q_names:
        _known_q_column(name, src)
    if not q_names:
        raise FitDataError(f"{src}: no joint-angle column (the fit needs at least one q_<leg>_<joint>, e.g. q_lf_shoulder)")
    stance_names = [h for h in header if h.startswith("stance_")]
    wanted = ["t", "speed"] + q_names + stance_names
    index = {h: i for i, h in enumerate(header)}
    if len(index) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise FitDataError(f"{_at(src, dup)}: appears twice in the header")
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise FitDataError(f"{src}: no data rows after the header")
    for r, cells in enumerate(rows, start=1):
        if len(cells) != len(header):
            raise FitDataError(f"{_at(src, row=r)}: has {len(cells)} fields but the header has {len(header)}")
    cols_at = [index[name] for name in wanted]
    try:  # numpy's own string conversion: one C loop for the whole table
        values = np.array([[cells[i] for i in cols_at] for cells in rows]).astype(float)
    except ValueError:  # find the offending cell, to name it
        for r, cells in enumerate(rows, start=1):
            for name, i in zip(wanted, cols_at):
                try:
                    float(cells[i])
                except ValueError:
                    raise FitDataError(f"{_at(src, name, r)}: value {cells[i].strip()!r} is invalid: must be a number") from None
        raise
    col = {name: values[:, i] for i, name in enumerate(wanted)}
    stance = {name[len("stance_"):]: col[name] for name in stance_names}
    return FitData.from_arrays(col["t"], col["speed"], {n: col[n] for n in q_names}, stance, src)


def check_data(data: FitData, base: GaitParams) -> None:
    """Raise :class:`FitDataError` for the first value the fit cannot use."""
    src = data.source
    if len(data.t) < 2:
        raise FitDataError(f"{src}: {len(data.t)} sample(s): the fit needs at least {MIN_CYCLES} gait cycles")
    if not data.q:
        raise FitDataError(f"{src}: no joint-angle column (the fit needs at least one q_<leg>_<joint>)")
    for name, arr, unit in [("t", data.t, "s"), ("speed", data.speed, "m/s")] + [(k, v, "rad") for k, v in data.q.items()] \
            + [(f"stance_{k}", v, "") for k, v in data.stance.items()]:
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.argmax(bad))
            raise FitDataError(f"{_at(src, name, i + 1)}: value {float(arr[i])!r} {unit} is invalid: must be a finite number"
                               .replace("  ", " "))
    dt = np.diff(data.t)
    if (dt <= 0.0).any():
        i = int(np.argmax(dt <= 0.0)) + 1
        raise FitDataError(f"{_at(src, 't', i + 1)}: value {float(data.t[i])!r} s is invalid: times must be strictly "
                           f"increasing (row {i}: {float(data.t[i - 1])!r} s)")
    out = (data.speed < 0.0) | (data.speed > base.max_speed)
    if out.any():
        i = int(np.argmax(out))
        raise FitDataError(f"{_at(src, 'speed', i + 1)}: value {float(data.speed[i])!r} m/s is invalid: speeds must lie "
                           f"in the model's range [0, max_speed = {base.max_speed}] m/s (max_speed of the base parameters)")
    for leg, arr in data.stance.items():
        bad = (arr != 0.0) & (arr != 1.0)
        if bad.any():
            i = int(np.argmax(bad))
            raise FitDataError(f"{_at(src, f'stance_{leg}', i + 1)}: value {float(arr[i])!r} is invalid: stance flags "
                               "must be 0 (swing) or 1 (stance)")


# ---------------------------------------------------------------------------------------------
# From samples to the scaled gait cycle
# ---------------------------------------------------------------------------------------------


def timing_phases(t: np.ndarray, speed: np.ndarray, p: GaitParams) -> tuple[np.ndarray, np.ndarray]:
    """eqs (13)-(25): the generator's own leg phases phi (n, 4) and stance flags for the speeds ``speed``.

    The master phase starts at 0 (LF touchdown) at the first sample and advances by
    ``(t_{k+1} - t_k) / T_cycle(v_k)`` (eq 25 with the data's own sample times), so for data the
    generator wrote (its ``speed`` column is the speed the equations used) the phases are the
    generator's to round-off.
    """
    rate = equations.timing(speed, p)[0]  # eqs (18)-(21) as 1 / T_cycle
    inc = np.concatenate((np.diff(t) * rate[:-1], [0.0]))
    master, _ = _accumulate_phase(0.0, inc)  # eq (25)
    out = equations.evaluate(master, speed, np.zeros_like(speed), equations.CompiledParams.build(p))  # eqs (13)-(24)
    return out["phases"], out["stance"]


def _edges(stance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = stance.astype(bool)
    return np.flatnonzero(~s[:-1] & s[1:]) + 1, np.flatnonzero(s[:-1] & ~s[1:]) + 1


def flag_events(t: np.ndarray, stance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Touchdown times and, for each, the following lift-off (NaN if the data ends first) from 0/1
    flags. An event sits halfway between the last sample before and the first after it: the
    unbiased guess when all the flags say is which side of it a sample lies."""
    on, off = _edges(stance)
    t_on = 0.5 * (t[on - 1] + t[on])
    j = np.searchsorted(off, on)
    t_off = np.full(len(on), np.nan)
    has = j < len(off)
    t_off[has] = 0.5 * (t[off[j[has]] - 1] + t[off[j[has]]])
    return t_on, t_off


def event_phases(t: np.ndarray, speed: np.ndarray, t_on: np.ndarray, t_off: np.ndarray) -> tuple[np.ndarray, int]:
    """eqs (20)-(22) between measured events: phi (n,) of one leg (NaN outside complete cycles) and
    the number of complete cycles.

    Cycle i runs from touchdown ``t_on[i]`` through lift-off ``t_off[i]`` to ``t_on[i + 1]``; it is
    complete if both touchdowns lie within the samples' times. Within stance phi grows with the
    distance travelled (eq 20: omega_st = pi v / (l_leg dtheta_e)), within swing with time (eq 21:
    omega_sw constant), each piece scaled to end exactly at its measured event, as eq (22) does at
    a constant speed.
    """
    phi = np.full(len(t), np.nan)
    dist = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))))
    n = 0
    for i in range(len(t_on) - 1):
        a, b, c = t_on[i], t_off[i], t_on[i + 1]
        if not (t[0] <= a and c <= t[-1]):
            continue
        n += 1
        k0, k1, k2 = np.searchsorted(t, [a, b, c])
        d0, d1 = np.interp([a, b], t, dist)
        ks = np.arange(k0, k1)
        if d1 > d0:
            phi[ks] = np.pi * (dist[ks] - d0) / (d1 - d0)
        else:  # standing still through the stance: distance cannot order it, time can
            phi[ks] = np.pi * (t[ks] - a) / (b - a)
        kw = np.arange(k1, k2)
        phi[kw] = np.pi + np.pi * (t[kw] - b) / (c - b)
    return phi, n


def stance_phases(t: np.ndarray, speed: np.ndarray, stance: np.ndarray) -> tuple[np.ndarray, int]:
    """:func:`event_phases` with the events of 0/1 stance flags (:func:`flag_events`)."""
    return event_phases(t, speed, *flag_events(t, stance))


def _complete_cycles(stance: np.ndarray) -> int:
    return max(0, len(_edges(stance)[0]) - 1)


def read_footfalls_csv(path: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Footfall times: a CSV with columns ``leg`` (lf, lh, rf, rh), ``touchdown`` and ``liftoff`` (s),
    one row per stance. Returns leg -> (touchdowns, lift-offs), in time order."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise FitDataError(f"{src}: no such file")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh, skipinitialspace=True))
    if not rows:
        raise FitDataError(f"{src}: no footfalls (the file needs a header leg,touchdown,liftoff and one row per stance)")
    for name in ("leg", "touchdown", "liftoff"):
        if name not in rows[0]:
            raise FitDataError(f"{_at(src, name)}: missing (footfall files need columns leg, touchdown, liftoff)")
    per_leg: dict[str, list[tuple[float, float, int]]] = {}
    for r, row in enumerate(rows, start=1):
        leg = (row["leg"] or "").strip().lower()
        if leg not in LEGS:
            raise FitDataError(f"{_at(src, 'leg', r)}: value {row['leg']!r} is invalid: must be one of {', '.join(LEGS)}")
        vals = []
        for name in ("touchdown", "liftoff"):
            cell = (row[name] or "").strip()
            try:
                x = float(cell)
            except ValueError:
                raise FitDataError(f"{_at(src, name, r)}: value {cell!r} is invalid: must be a number (s)") from None
            if not math.isfinite(x):
                raise FitDataError(f"{_at(src, name, r)}: value {x!r} s is invalid: must be a finite number")
            vals.append(x)
        if not vals[0] < vals[1]:
            raise FitDataError(f"{_at(src, 'liftoff', r)}: value {vals[1]!r} s is invalid: a lift-off must come after its "
                               f"touchdown ({vals[0]!r} s)")
        per_leg.setdefault(leg, []).append((vals[0], vals[1], r))
    out = {}
    for leg, events in per_leg.items():
        events.sort()
        for (_, lo, r0), (td, _, r1) in zip(events[:-1], events[1:]):
            if not lo < td:
                raise FitDataError(f"{_at(src, 'touchdown', r1)}: value {td!r} s is invalid: {leg.upper()}'s stances must "
                                   f"not overlap (row {r0} lifts off at {lo!r} s)")
        out[leg] = (np.array([e[0] for e in events]), np.array([e[1] for e in events]))
    return out


# ---------------------------------------------------------------------------------------------
# The least-squares problem
# ---------------------------------------------------------------------------------------------


@dataclass
class _JointProblem:
    """One joint's rows as ``y0 + q y1 ~ (X0 + q X1) c``: the model is affine in the pair's q."""

    joint: str
    free_split: bool  # columns [1, v, s H] (offset and scaled_offset both fitted) or [1, s H]
    X0: np.ndarray
    X1: np.ndarray
    y0: np.ndarray
    y1: np.ndarray

    def __post_init__(self) -> None:
        # Gram blocks, so that each q of the search costs one small solve
        self.g00, self.g01, self.g11 = self.X0.T @ self.X0, self.X0.T @ self.X1, self.X1.T @ self.X1
        self.b00, self.b01 = self.X0.T @ self.y0, self.X0.T @ self.y1
        self.b10, self.b11 = self.X1.T @ self.y0, self.X1.T @ self.y1
        self.yy = (self.y0 @ self.y0, self.y0 @ self.y1, self.y1 @ self.y1)

    def sse(self, q: float) -> float:
        a = self.g00 + q * (self.g01 + self.g01.T) + q * q * self.g11
        b = self.b00 + q * (self.b01 + self.b10) + q * q * self.b11
        c = np.linalg.lstsq(a, b, rcond=None)[0]
        return float(self.yy[0] + 2.0 * q * self.yy[1] + q * q * self.yy[2] - b @ c)

    def solve(self, q: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Coefficients at ``q`` (QR on the rows, not the Gram matrix: no squared condition number), the
        residual per row, and an orthonormal basis of the columns (for projections)."""
        x = self.X0 + q * self.X1
        y = self.y0 + q * self.y1
        basis, r = np.linalg.qr(x)
        d = np.abs(np.diag(r))
        if d.min() <= 1e-12 * d.max():  # rank-deficient columns: the minimum-norm solution
            c = np.linalg.lstsq(x, y, rcond=None)[0]
            basis = np.linalg.svd(x, full_matrices=False)[0][:, : np.linalg.matrix_rank(x)]
        else:
            c = np.linalg.solve(r, basis.T @ y)
        return c, y - x @ c, basis


def _harmonics(phi: np.ndarray) -> np.ndarray:
    # eqs (2)-(7): a cos(k phi + p) = (a cos p) cos(k phi) + (-a sin p) sin(k phi)
    return np.column_stack((np.cos(phi), np.sin(phi), np.cos(2.0 * phi), np.sin(2.0 * phi)))


def _problem(joint: str, y: np.ndarray, phi: np.ndarray, v: np.ndarray, free_split: bool, scaled_offset: float) -> _JointProblem:
    """eqs (2)-(9) for one joint as an affine-in-q least-squares problem."""
    h = _harmonics(phi)
    one, zero = np.ones_like(v), np.zeros_like(v)
    vh = v[:, None] * h
    if free_split:
        # angle = (offset + so) + (q so) v + (1 + q v) H c: linear in [offset + so, q so, c] for a given q;
        # this form, not [1, s, s H], keeps its columns independent as q -> 0
        return _JointProblem(joint, True, np.column_stack((one, v, h)), np.column_stack((zero, zero, vh)), y, zero)
    # scaled_offset held: angle - (1 + q v) so = offset + (1 + q v) H c
    return _JointProblem(joint, False, np.column_stack((one, h)), np.column_stack((zero, vh)),
                         y - scaled_offset, -scaled_offset * v)


def _golden(f, lo: float, hi: float, tol: float = 1e-12) -> float:
    g = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol * max(1.0, abs(a) + abs(b)):
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


def _search_q(problems: Sequence[_JointProblem], lo: float, hi: float) -> float:
    """The q in [lo, hi] minimising the pair's pooled residual: a grid, then golden section around its best."""
    def total(q: float) -> float:
        return sum(pr.sse(q) for pr in problems)

    grid = np.linspace(lo, hi, 161)
    vals = np.array([total(q) for q in grid])
    i = int(np.argmin(vals))
    q = _golden(total, float(grid[max(i - 1, 0)]), float(grid[min(i + 1, len(grid) - 1)]))
    return _polish(problems, q, lo, hi)


def _polish(problems: Sequence[_JointProblem], q: float, lo: float, hi: float, steps: int = 3) -> float:
    """Gauss-Newton on the reduced problem (variable projection): the Gram residual the search
    minimises loses digits to cancellation on near-exact data; these steps work on the rows."""
    def direct(q: float) -> tuple[float, float, float]:
        sse = num = den = 0.0
        for pr in problems:
            c, r, basis = pr.solve(q)
            g = pr.X1 @ c - pr.y1  # d(model - data)/dq at fixed coefficients
            g_perp = g - basis @ (basis.T @ g)
            sse += float(r @ r)
            num += float(g_perp @ r)  # r = data - model, so the step is +num / den
            den += float(g_perp @ g_perp)
        return sse, num, den

    sse, num, den = direct(q)
    for _ in range(steps):
        if den <= 0.0:
            break
        q_new = min(max(q + num / den, lo), hi)
        sse_new, num_new, den_new = direct(q_new)
        if sse_new > sse:
            break
        q, sse, num, den = q_new, sse_new, num_new, den_new
    return q


def _basis_from(c: np.ndarray, q: float, free_split: bool, base: JointBasis) -> JointBasis:
    """eqs (2)-(7): the linear coefficients of :func:`_problem` back to offsets, amplitudes and phases."""
    if free_split:
        so = float(c[1] / q)
        off = float(c[0]) - so
        h = c[2:]
    else:
        so, off, h = base.scaled_offset, float(c[0]), c[1:]
    amps, phases = [], []
    for k, base_phase in ((0, base.phase1), (2, base.phase2)):
        a = math.hypot(h[k], h[k + 1])
        amps.append(a)
        # amplitudes kept >= 0, phases in (-pi, pi] as eqs (2)-(7) print them; a vanishing harmonic has no phase
        phases.append(math.atan2(-h[k + 1], h[k]) if a > 1e-12 else base_phase)
    return JointBasis(offset=off, scaled_offset=so, a1=amps[0], phase1=phases[0], a2=amps[1], phase2=phases[1])


def basis_value(b: JointBasis, q_scale: float, phi, v):
    """eqs (2)-(9): one joint's angle (rad) at phases ``phi`` and speeds ``v`` (m/s)."""
    s = q_scale * np.asarray(v, dtype=float) + 1.0
    phi = np.asarray(phi, dtype=float)
    return b.offset + s * (b.scaled_offset + b.a1 * np.cos(phi + b.phase1) + b.a2 * np.cos(2.0 * phi + b.phase2))


# ---------------------------------------------------------------------------------------------
# The fit
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FitResult:
    """What :func:`fit` found. ``params`` is ready for ``GaitParams.save`` / ``drake-gait trajectory --params``."""

    params: GaitParams
    #: per fitted basis joint: RMS of data - fit over the legs pooled, rad
    residual_rms: dict[str, float]
    #: per fitted column ``q_<leg>_<joint>``: RMS of data - fit, rad
    residual_rms_by_column: dict[str, float]
    #: per fitted basis joint: the number of samples used (both legs)
    samples: dict[str, int]
    #: per used leg: complete cycles (touchdown to touchdown)
    cycles: dict[str, int]
    #: per used leg: "footfalls" (its footfall times), "stance" (its stance column) or "timing" (the
    #: generator's timing on the speeds)
    segmentation: dict[str, str]
    #: per pair ("front", "hind"): True if its q was fitted, False if it kept the base value
    q_fitted: dict[str, bool]
    #: per fitted basis joint: True if scaled_offset was fitted, False if it kept the base value
    scaled_offset_fitted: dict[str, bool]
    #: per used leg: phi (n,) of every sample, NaN where the sample is outside a complete cycle
    phases: dict[str, np.ndarray]
    #: the data that was fitted (for plotting against the fit)
    data: FitData
    #: things a user should know about this fit (a q at its search bound, ...), one sentence each
    notes: tuple[str, ...] = ()

    def summary(self) -> str:
        """A table of the fit, one line per joint, for people."""
        p = self.params
        lines = [f"{'joint':<9} {'samples':>8} {'residual RMS (rad)':>19}  offset scaled_offset a1 phase1 a2 phase2"]
        for j in BASIS_JOINTS:
            if j not in self.residual_rms:
                continue
            b = p.basis[j]
            held = "" if self.scaled_offset_fitted[j] else " (scaled_offset held)"
            lines.append(f"{j:<9} {self.samples[j]:>8} {self.residual_rms[j]:>19.6f}  {b.offset:.6g} {b.scaled_offset:.6g} "
                         f"{b.a1:.6g} {b.phase1:.6g} {b.a2:.6g} {b.phase2:.6g}{held}")
        for pair, name, val in (("front", "q_front", p.q_front), ("hind", "q_hind", p.q_hind)):
            if pair in self.q_fitted:
                lines.append(f"{name} = {val:.6g} s/m" + ("" if self.q_fitted[pair] else " (held: speeds barely vary)"))
        legs = ", ".join(f"{leg.upper()} {self.cycles[leg]} cycles ({self.segmentation[leg]})" for leg in self.cycles)
        lines.append(f"legs: {legs}")
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)


def fit(data: FitData | str | Path, base: GaitParams | None = None, joints: Sequence[str] | None = None,
        segment: str = "auto", footfalls: Mapping[str, tuple[Sequence[float], Sequence[float]]] | str | Path | None = None
        ) -> FitResult:
    """Fit ``basis.<joint>.*`` and ``q_front`` / ``q_hind`` (eqs 2-9) to ``data``.

    ``data`` is a :class:`FitData` or a CSV path (:func:`read_fit_csv`). ``base`` supplies the timing
    and footfall parameters used to place samples on the cycle when there are no stance flags (eqs
    13-25), the speed range, and every value the fit leaves alone. ``joints`` restricts the fitted
    basis joints (default: every joint with a column). ``footfalls``: measured touchdown and lift-off
    times per leg (a mapping leg -> (touchdowns, lift-offs) in s, or a CSV for
    :func:`read_footfalls_csv`). ``segment``: ``"auto"`` takes a leg's footfall times, else its
    ``stance_<leg>`` flags, else the generator's timing; ``"stance"`` requires footfalls or flags for
    every leg it fits; ``"timing"`` ignores both. Raises :class:`FitDataError` for data it cannot use.
    """
    base = base or GaitParams()
    if not isinstance(data, FitData):
        data = read_fit_csv(data)
    if segment not in SEGMENT_MODES:
        raise ValueError(f"segment = {segment!r} is invalid: must be one of {', '.join(SEGMENT_MODES)}")
    check_data(data, base)
    src = data.source
    foot_src = "footfalls" if footfalls is None or isinstance(footfalls, Mapping) else str(footfalls)
    if footfalls is not None and not isinstance(footfalls, Mapping):
        footfalls = read_footfalls_csv(footfalls)
    events = {leg: (np.asarray(a, dtype=float), np.asarray(b, dtype=float)) for leg, (a, b) in (footfalls or {}).items()}
    for leg, (a, b) in events.items():
        if leg not in LEGS:
            raise FitDataError(f"{foot_src}: leg {leg!r} is unknown (legs: {', '.join(LEGS)})")
        if a.shape != b.shape or a.ndim != 1 or not (np.isfinite(a).all() and np.isfinite(b).all()):
            raise FitDataError(f"{foot_src}: leg {leg}: touchdowns and lift-offs must be two equally long lists of finite times")
        if not ((a < b).all() and (b[:-1] < a[1:]).all()):
            raise FitDataError(f"{foot_src}: leg {leg}: events must run touchdown < lift-off < next touchdown")
    present = {_known_q_column(name, src): arr for name, arr in data.q.items()}  # (leg, joint) -> samples
    have = [j for j in BASIS_JOINTS if any(jj == j for _, jj in present)]
    if joints is None:
        chosen = have
    else:
        for j in joints:
            if j not in BASIS_JOINTS:
                raise FitDataError(f"joint '{j}' is unknown (joints: {', '.join(BASIS_JOINTS)})")
            if j not in have:
                cols = " or ".join(_q_column(leg, j) for leg in LEGS if j in leg_joints(leg))
                raise FitDataError(f"{src}: joint '{j}' was asked for but there is no column {cols}")
        chosen = [j for j in BASIS_JOINTS if j in joints]
    legs = [leg for leg in LEGS if any((leg, j) in present for j in chosen)]

    # each used leg on the scaled cycle
    phases: dict[str, np.ndarray] = {}
    cycles: dict[str, int] = {}
    how: dict[str, str] = {}
    timing = None
    for leg in legs:
        if segment == "stance" and leg not in data.stance and leg not in events:
            raise FitDataError(f"{_at(src, f'stance_{leg}')}: missing (segment = 'stance' needs footfall times or the "
                               "stance flags of every leg it fits)")
        if segment != "timing" and leg in events:
            phases[leg], cycles[leg] = event_phases(data.t, data.speed, *events[leg])
            how[leg] = "footfalls"
            origin = f"the footfall times of {leg.upper()} in {foot_src}"
        elif segment != "timing" and leg in data.stance:
            phases[leg], cycles[leg] = stance_phases(data.t, data.speed, data.stance[leg])
            how[leg] = "stance"
            origin = f"column 'stance_{leg}'"
        else:
            if timing is None:
                timing = timing_phases(data.t, data.speed, base)
            i = LEGS.index(leg)
            phases[leg] = timing[0][:, i]
            cycles[leg] = _complete_cycles(timing[1][:, i])
            how[leg] = "timing"
            origin = "the generator's timing (eqs 13-25 with the base parameters) applied to column 'speed'"
        if cycles[leg] < MIN_CYCLES:
            raise FitDataError(f"{src}: leg {leg.upper()} has {cycles[leg]} complete gait cycle(s) (touchdown to touchdown, "
                               f"from {origin}); the fit needs at least {MIN_CYCLES}")

    new_basis = dict(base.basis)
    qs = {"front": base.q_front, "hind": base.q_hind}
    residual_rms: dict[str, float] = {}
    by_column: dict[str, float] = {}
    samples: dict[str, int] = {}
    q_fitted: dict[str, bool] = {}
    so_fitted: dict[str, bool] = {}
    notes: list[str] = []
    q_lo = (-1.0 + 1e-3) / base.max_speed  # keeps q v + 1 > 0 up to max_speed, as GaitParams requires
    for pair, pair_joints in (("front", FRONT_JOINTS), ("hind", HIND_JOINTS)):
        js = [j for j in pair_joints if j in chosen]
        if not js:
            continue
        rows: dict[str, list[tuple[str, np.ndarray]]] = {}
        for j in js:
            rows[j] = []
            for leg in legs:
                if (leg, j) in present and leg_is_front(leg) == (pair == "front"):
                    rows[j].append((leg, np.flatnonzero(np.isfinite(phases[leg]))))
        stacked = {j: (np.concatenate([present[(leg, j)][k] for leg, k in rows[j]]),
                       np.concatenate([phases[leg][k] for leg, k in rows[j]]),
                       np.concatenate([data.speed[k] for _, k in rows[j]])) for j in js}
        v_all = np.concatenate([v for _, _, v in stacked.values()])
        span = float(v_all.max() - v_all.min())
        fit_q = span >= MIN_SPEED_SPAN
        q = qs[pair]
        problems = [_problem(j, *stacked[j], True, base.basis[j].scaled_offset) for j in js]
        if fit_q:
            q = _search_q(problems, q_lo, Q_MAX)
        if abs(q) * span < MIN_SCALE_SPAN:
            # s = q v + 1 barely varies: offset and scaled_offset act as one constant, so keep the base's split
            problems = [_problem(j, *stacked[j], False, base.basis[j].scaled_offset) for j in js]
            if fit_q:
                q = _search_q(problems, q_lo, Q_MAX)
        qs[pair] = q
        q_fitted[pair] = fit_q
        name = f"q_{pair}"
        if fit_q and q >= Q_MAX * (1.0 - 1e-9):
            notes.append(f"{name} = {q:.6g} s/m is the search's upper end: the data want a stronger speed scaling "
                         "than the fit allows (check the speed column's unit: m/s)")
        elif fit_q and q <= q_lo * (1.0 - 1e-9):
            notes.append(f"{name} = {q:.6g} s/m is the search's lower end (s = q v + 1 must stay > 0 up to max_speed)")
        for pr in problems:
            c, r, _ = pr.solve(q)
            new_basis[pr.joint] = _basis_from(c, q, pr.free_split, base.basis[pr.joint])
            so_fitted[pr.joint] = pr.free_split
            residual_rms[pr.joint] = float(np.sqrt(np.mean(r * r)))
            samples[pr.joint] = len(r)
            start = 0
            for leg, k in rows[pr.joint]:
                part = r[start:start + len(k)]
                by_column[_q_column(leg, pr.joint)] = float(np.sqrt(np.mean(part * part)))
                start += len(k)
    params = base.replace(basis=new_basis, q_front=qs["front"], q_hind=qs["hind"])
    return FitResult(params=params, residual_rms=residual_rms, residual_rms_by_column=by_column, samples=samples,
                     cycles=cycles, segmentation=how, q_fitted=q_fitted, scaled_offset_fitted=so_fitted,
                     phases=phases, data=data, notes=tuple(notes))
