"""Speed profiles: functions of time (s) returning commanded forward speed (m/s).

``parse_profile`` understands the command line's ``--profile`` syntax:
``paper-ramp``, ``constant:V``, ``step:V0:V1:T``, ``ramp:V0:V1:T``, ``csv:PATH``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The paper's Figure 11: 0 to 7.5 body lengths per second (4.5 m/s for 0.6 m).
PAPER_RAMP_TOP_BL = 7.5
#: Our choice of its duration (Figure 11's axis is lost); see docs/paper-notes.md.
PAPER_RAMP_DURATION = 20.0


class ProfileError(ValueError):
    pass


@dataclass(frozen=True)
class SpeedProfile:
    """A speed profile with a natural duration (s)."""

    name: str
    duration: float

    def __call__(self, t):  # pragma: no cover - overridden
        raise NotImplementedError

    def sample(self, dt: float, duration: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Times ``k dt`` for ``k = 0 .. round(duration/dt)`` and the speeds there."""
        d = self.duration if duration is None else duration
        if not (dt > 0.0 and np.isfinite(dt)):
            raise ProfileError(f"dt = {dt!r} s must be a positive finite number")
        if not (d >= 0.0 and np.isfinite(d)):
            raise ProfileError(f"duration = {d!r} s must be a non-negative finite number")
        n = int(round(d / dt)) + 1
        t = np.arange(n) * dt
        return t, np.asarray(self(t), dtype=float) * np.ones_like(t)


@dataclass(frozen=True)
class Constant(SpeedProfile):
    speed: float = 0.0

    def __call__(self, t):
        return np.full_like(np.asarray(t, dtype=float), self.speed)


@dataclass(frozen=True)
class Step(SpeedProfile):
    v0: float = 0.0
    v1: float = 0.0
    t_step: float = 0.0

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return np.where(t < self.t_step, self.v0, self.v1)


@dataclass(frozen=True)
class Ramp(SpeedProfile):
    """Linear from v0 at t = 0 to v1 at t = t_ramp, then held."""

    v0: float = 0.0
    v1: float = 0.0
    t_ramp: float = 1.0

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        a = np.clip(t / self.t_ramp, 0.0, 1.0) if self.t_ramp > 0 else (t >= 0).astype(float)
        return self.v0 + (self.v1 - self.v0) * a


@dataclass(frozen=True)
class SmoothRamp(SpeedProfile):
    """Cosine ramp: v_top (1 - cos(pi t / t_ramp)) / 2, zero slope at both ends, then held."""

    v_top: float = 0.0
    t_ramp: float = 1.0

    def __call__(self, t):
        a = np.clip(np.asarray(t, dtype=float) / self.t_ramp, 0.0, 1.0)
        return self.v_top * 0.5 * (1.0 - np.cos(np.pi * a))


@dataclass(frozen=True)
class Tabulated(SpeedProfile):
    """Piecewise-linear through (time, speed) points, held outside them."""

    times: tuple[float, ...] = ()
    speeds: tuple[float, ...] = ()

    def __call__(self, t):
        return np.interp(np.asarray(t, dtype=float), self.times, self.speeds)


def paper_ramp(duration: float = PAPER_RAMP_DURATION, body_length: float = 0.6) -> SmoothRamp:
    """Figure 11: a smooth rise from 0 to 7.5 body lengths per second over ``duration``."""
    return SmoothRamp("paper-ramp", duration, PAPER_RAMP_TOP_BL * body_length, duration)


def load_csv(path: str | Path) -> Tabulated:
    """CSV with a header naming columns ``t`` (s) and ``speed`` (m/s)."""
    path = Path(path)
    if not path.is_file():
        raise ProfileError(f"speed profile CSV '{path}' does not exist")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or "t" not in rows[0] or "speed" not in rows[0]:
        raise ProfileError(f"speed profile CSV '{path}' needs a header with columns 't' and 'speed'")
    try:
        t = np.array([float(r["t"]) for r in rows])
        v = np.array([float(r["speed"]) for r in rows])
    except ValueError as exc:
        raise ProfileError(f"speed profile CSV '{path}': {exc}") from None
    if not np.all(np.isfinite(t)) or not np.all(np.isfinite(v)):
        raise ProfileError(f"speed profile CSV '{path}' has a NaN or infinite value")
    if np.any(np.diff(t) <= 0):
        raise ProfileError(f"speed profile CSV '{path}': times must be strictly increasing")
    return Tabulated("csv", float(t[-1] - min(t[0], 0.0)), tuple(t), tuple(v))


def parse_profile(spec: str, duration: float | None = None, body_length: float = 0.6) -> SpeedProfile:
    """Parse ``--profile``; ``duration`` sets the paper ramp's length and the others' run time."""
    kind, _, rest = spec.partition(":")
    args = rest.split(":") if rest else []

    def nums(n: int) -> list[float]:
        if len(args) != n:
            raise ProfileError(f"profile '{spec}': '{kind}' takes {n} number(s) separated by ':'")
        try:
            vals = [float(a) for a in args]
        except ValueError:
            raise ProfileError(f"profile '{spec}': '{rest}' are not all numbers") from None
        if not all(np.isfinite(vals)):
            raise ProfileError(f"profile '{spec}': values must be finite")
        return vals

    if kind == "paper-ramp":
        if args:
            raise ProfileError(f"profile '{spec}': 'paper-ramp' takes no values (use --duration)")
        return paper_ramp(duration or PAPER_RAMP_DURATION, body_length)
    if kind == "constant":
        (v,) = nums(1)
        return Constant(spec, duration or 10.0, v)
    if kind == "step":
        v0, v1, ts = nums(3)
        return Step(spec, duration or 2.0 * ts if ts > 0 else (duration or 10.0), v0, v1, ts)
    if kind == "ramp":
        v0, v1, tr = nums(3)
        if tr <= 0:
            raise ProfileError(f"profile '{spec}': ramp time {tr} s must be > 0")
        return Ramp(spec, duration or tr, v0, v1, tr)
    if kind == "csv":
        if not rest:
            raise ProfileError(f"profile '{spec}': 'csv' needs a path, as csv:PATH")
        prof = load_csv(rest)
        return Tabulated(prof.name, duration or prof.duration, prof.times, prof.speeds)
    raise ProfileError(f"unknown profile '{spec}' (use paper-ramp, constant:V, step:V0:V1:T, ramp:V0:V1:T or csv:PATH)")
