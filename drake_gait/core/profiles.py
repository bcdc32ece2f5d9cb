"""Speed profiles: functions of time (s) returning commanded forward speed (m/s).

``parse_profile`` understands the command line's ``--profile`` syntax:
``paper-ramp``, ``constant:V``, ``step:V0:V1:T``, ``ramp:V0:V1:T``, ``csv:PATH``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The paper's Figure 11: 0 to 7.5 body lengths per second (4.5 m/s for 0.6 m).
PAPER_RAMP_TOP_BL = 7.5
#: Our choice of its duration (Figure 11's axis is lost); see docs/paper-notes.md.
PAPER_RAMP_DURATION = 20.0


#: The most samples a profile may be cut into: every consumer (the offline generator, the closed loop's
#: speed source and logs) holds a few hundred bytes per sample, so this keeps a run within a few GB.
MAX_SAMPLES = 2_000_000


class ProfileError(ValueError):
    """A speed profile that cannot be run; the message names the profile (or the option) and the rule."""


def check_length(duration: float, dt: float, where: str = "duration") -> None:
    """Refuse a ``duration`` (s) that cut at ``dt`` (s) makes more than :data:`MAX_SAMPLES` samples."""
    n = duration / dt
    if not n <= MAX_SAMPLES:
        raise ProfileError(f"{where} = {duration:g} s is {n:.3g} samples at the {dt:g} s sample period: at most "
                           f"{MAX_SAMPLES:,} are allowed ({MAX_SAMPLES * dt:g} s; the samples would not fit in memory)")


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
        check_length(d, dt)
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


def load_csv(path: str | Path, max_speed: float | None = None) -> Tabulated:
    """CSV with a header naming columns ``t`` (s, >= 0, strictly increasing) and ``speed`` (m/s, in
    [0, ``max_speed``])."""
    path = Path(path)
    if not path.is_file():
        raise ProfileError(f"speed profile CSV '{path}' does not exist")
    try:
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ProfileError(f"speed profile CSV '{path}' cannot be read: {exc}") from None
    if not rows or "t" not in rows[0] or "speed" not in rows[0]:
        raise ProfileError(f"speed profile CSV '{path}' needs a header with columns 't' and 'speed'")
    t, v = [], []
    for line, r in enumerate(rows, start=2):
        try:
            t.append(float(r["t"]))
            v.append(float(r["speed"]))
        except (TypeError, ValueError):
            raise ProfileError(f"speed profile CSV '{path}' line {line}: t = {r['t']!r}, speed = {r['speed']!r} "
                               "must both be numbers") from None
        if not (math.isfinite(t[-1]) and math.isfinite(v[-1])):
            raise ProfileError(f"speed profile CSV '{path}' line {line}: t = {t[-1]!r}, speed = {v[-1]!r} "
                               "has a NaN or infinite value")
        if t[-1] < 0.0:
            raise ProfileError(f"speed profile CSV '{path}' line {line}: t = {t[-1]!r} s must be >= 0")
        _check_speed(v[-1], f"speed profile CSV '{path}' line {line}: speed", max_speed)
        if len(t) > 1 and t[-1] <= t[-2]:
            raise ProfileError(f"speed profile CSV '{path}' line {line}: t = {t[-1]!r} s must be greater than the "
                               f"previous t = {t[-2]!r} s (times strictly increasing)")
    return Tabulated("csv", float(t[-1]), tuple(t), tuple(v))


def _check_speed(v: float, what: str, max_speed: float | None) -> None:
    # A profile is the user's own command: out of range it is refused (only the live ``speed`` port,
    # fed by another system at run time, clamps).
    if v < 0.0:
        raise ProfileError(f"{what} = {v:g} m/s must be >= 0 (the generator runs forward only)")
    if max_speed is not None and v > max_speed:
        raise ProfileError(f"{what} = {v:g} m/s must be <= max_speed = {max_speed:g} m/s (the parameters' max_speed)")


def parse_profile(spec: str, duration: float | None = None, body_length: float = 0.6,
                  max_speed: float | None = None, sample_period: float | None = None,
                  where: str = "profile") -> SpeedProfile:
    """Parse ``--profile``; ``duration`` sets the paper ramp's length and the others' run time.

    Checked like parameters: every speed of the profile >= 0 (and <= ``max_speed`` when given), times
    >= 0, ``duration`` > 0, and with ``sample_period`` at most :data:`MAX_SAMPLES` samples. ``where``
    names the source in the messages (``--profile``, a scenario key)."""
    name = f"{where} '{spec}'"
    if duration is not None:
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (
                math.isfinite(duration) and duration > 0.0):
            raise ProfileError(f"{name}: duration = {duration!r} s must be a finite number > 0")
        if sample_period is not None:
            check_length(float(duration), sample_period, f"{name}: duration")
    prof = _parse(spec, where, duration, body_length, max_speed)
    if sample_period is not None:
        check_length(prof.duration, sample_period, f"{name}: duration")
    return prof


def _parse(spec: str, where: str, duration: float | None, body_length: float, max_speed: float | None) -> SpeedProfile:
    name = f"{where} '{spec}'"
    kind, _, rest = spec.partition(":")
    args = rest.split(":") if rest else []

    def nums(n: int) -> list[float]:
        if len(args) != n:
            raise ProfileError(f"{name}: '{kind}' takes {n} number(s) separated by ':'")
        try:
            vals = [float(a) for a in args]
        except ValueError:
            raise ProfileError(f"{name}: '{rest}' are not all numbers") from None
        if not all(np.isfinite(vals)):
            raise ProfileError(f"{name}: values must be finite")
        return vals

    def speeds(*vs: float) -> None:
        for label, v in zip(("speed V0", "speed V1"), vs) if len(vs) > 1 else (("speed V", vs[0]),):
            _check_speed(v, f"{name}: {label}", max_speed)

    if kind == "paper-ramp":
        if args:
            raise ProfileError(f"{name}: 'paper-ramp' takes no values (use --duration)")
        prof = paper_ramp(duration or PAPER_RAMP_DURATION, body_length)
        _check_speed(prof.v_top, f"{name}: top speed ({PAPER_RAMP_TOP_BL} body lengths/s)", max_speed)
        return prof
    if kind == "constant":
        (v,) = nums(1)
        speeds(v)
        return Constant(spec, duration or 10.0, v)
    if kind == "step":
        v0, v1, ts = nums(3)
        speeds(v0, v1)
        if ts < 0:
            raise ProfileError(f"{name}: step time T = {ts:g} s must be >= 0")
        return Step(spec, duration or 2.0 * ts if ts > 0 else (duration or 10.0), v0, v1, ts)
    if kind == "ramp":
        v0, v1, tr = nums(3)
        speeds(v0, v1)
        if tr <= 0:
            raise ProfileError(f"{name}: ramp time {tr} s must be > 0")
        return Ramp(spec, duration or tr, v0, v1, tr)
    if kind == "csv":
        if not rest:
            raise ProfileError(f"{name}: 'csv' needs a path, as csv:PATH")
        try:
            prof = load_csv(rest, max_speed)
        except ProfileError as exc:
            raise ProfileError(f"{where}: {exc}") from None
        return Tabulated(prof.name, duration or prof.duration, prof.times, prof.speeds)
    raise ProfileError(f"{name}: unknown profile (use paper-ramp, constant:V, step:V0:V1:T, ramp:V0:V1:T or csv:PATH)")
