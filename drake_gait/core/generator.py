"""The stateful gait generator (stepping at the sample period) and its offline, vectorised twin.

Semantics, shared by the Drake system and the C FMU:

* Sample k sits at t_k = k T. Its input is the commanded speed u_k (m/s). u_k must be finite;
  it is clamped to [0, max_speed] with a warning.
* Speed used by the equations: v_k = clamp(u_k) when the smoother is off, and the state of a
  critically damped 2nd-order filter of the clamped command when it is on (time constant tau,
  exact zero-order-hold discretisation, so v_k depends on u_0..u_{k-1}; the filter starts at
  rest at the first command). Its derivative vdot_k is the filter's own state when on, and the
  backward difference (v_k - v_{k-1}) / T when off (0 at the first sample).
* One master cycle phase p_k in [0, 1) advances p_{k+1} = wrap(p_k + T / T_cycle(v_k)); every
  leg's phase is derived from p_k and R_df(v_k), so a change of speed changes rates, never the
  phase itself.
* Outputs of sample k are :func:`equations.evaluate` (p_k, v_k, vdot_k).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .equations import CompiledParams, evaluate
from .params import GaitParams
from .scalar import ScalarTables, as_arrays, evaluate_scalar


class SpeedInputError(ValueError):
    """A speed command that cannot be used (NaN or infinite)."""

    def __init__(self, value, index=None):
        where = "" if index is None else f" at sample {index}"
        super().__init__(f"speed command{where} = {value!r} m/s is invalid: it must be a finite number")
        self.value = value
        self.index = index


@dataclass(frozen=True)
class GeneratorState:
    """Everything the generator remembers between samples (plain floats: easy to save)."""

    step: int = 0  # index k of the next sample
    phase: float = 0.0  # master cycle phase p_k in [0, 1)
    last_speed: float = math.nan  # v_{k-1} (NaN before the first sample)
    filter_speed: float = math.nan  # smoother state v at t_k (NaN until the first command)
    filter_accel: float = 0.0  # smoother state dv/dt at t_k

    def as_array(self) -> np.ndarray:
        return np.array([self.step, self.phase, self.last_speed, self.filter_speed, self.filter_accel])

    @classmethod
    def from_array(cls, a: Sequence[float]) -> GeneratorState:
        return cls(int(round(a[0])), float(a[1]), float(a[2]), float(a[3]), float(a[4]))


@dataclass(frozen=True)
class GaitSample:
    """The outputs of one sample; arrays ordered as in ``params.JOINT_NAMES`` / ``LEGS`` / ``GAITS``."""

    t: float
    speed: float  # the speed the equations used (clamped, smoothed), m/s
    q: np.ndarray  # (12,) rad
    qdot: np.ndarray  # (12,) rad/s
    likelihoods: np.ndarray  # (5,)
    offsets: np.ndarray  # (4,) R_df
    phases: np.ndarray  # (4,) phi in [0, 2 pi)
    stance: np.ndarray  # (4,) bool
    t_cycle: float  # s (inf at standstill)
    duty: float  # stance ratio T_st / T_cycle


def smoother_matrix(tau: float, h: float) -> tuple[float, float, float, float]:
    """Exact ZOH transition of v'' = (u - v)/tau^2 - 2 v'/tau over h: e^{A h} = e^{-h/tau}(I + h(A + I/tau))."""
    e = math.exp(-h / tau)
    return (e * (1.0 + h / tau), e * h, -e * h / (tau * tau), e * (1.0 - h / tau))


def _clamp_speeds(u: np.ndarray, p: GaitParams, first_index: int = 0) -> np.ndarray:
    bad = ~np.isfinite(u)
    if bad.any():
        i = int(np.argmax(bad))
        raise SpeedInputError(float(u[i]), first_index + i)
    if (u < 0.0).any():
        warnings.warn(f"negative speed command {float(u.min())!r} m/s clamped to 0", stacklevel=3)
    if (u > p.max_speed).any():
        warnings.warn(f"speed command {float(u.max())!r} m/s above max_speed = {p.max_speed} m/s clamped to it",
                      stacklevel=3)
    return np.clip(u, 0.0, p.max_speed)


def _advance_filter(p: GaitParams, c0: float, state: GeneratorState, u: float, mat) -> tuple[float, float, float, float]:
    """One sample of speed handling: returns (v_k, vdot_k, next filter v, next filter a)."""
    if p.speed_filter_time_constant > 0.0:
        fv = u if math.isnan(state.filter_speed) else state.filter_speed
        fa = 0.0 if math.isnan(state.filter_speed) else state.filter_accel
        m11, m12, m21, m22 = mat
        dv = fv - u
        nv = u + m11 * dv + m12 * fa
        na = m21 * dv + m22 * fa
        v = fv if fv > 0.0 else 0.0
        vdot = fa if fv > 0.0 else 0.0
        return v, vdot, nv, na
    v = u
    vdot = 0.0 if math.isnan(state.last_speed) else (v - state.last_speed) / c0
    return v, vdot, state.filter_speed, state.filter_accel


class TrajectoryGenerator:
    """The paper's generator as a discrete-time system with period ``params.sample_period``.

    >>> gen = TrajectoryGenerator()
    >>> s = gen.step(1.19)   # sample 0 at the walk speed
    >>> s.q.shape, round(s.duty, 2)
    ((12,), 0.62)
    """

    def __init__(self, params: GaitParams | None = None, state: GeneratorState | None = None):
        self.params = params or GaitParams()
        self._c = CompiledParams.build(self.params)
        self._tables = ScalarTables.build(self._c)
        self._mat = (smoother_matrix(self.params.speed_filter_time_constant, self.params.sample_period)
                     if self.params.speed_filter_time_constant > 0.0 else None)
        self._state = state or GeneratorState()
        self._warned: set[str] = set()

    @property
    def compiled(self) -> CompiledParams:
        return self._c

    @property
    def state(self) -> GeneratorState:
        return self._state

    @state.setter
    def state(self, s: GeneratorState) -> None:
        if not (0.0 <= s.phase < 1.0) or s.step < 0:
            raise ValueError(f"invalid generator state {s}: phase must be in [0, 1) and step >= 0")
        self._state = s

    def reset(self) -> None:
        self._state = GeneratorState()

    @property
    def time(self) -> float:
        return self._state.step * self.params.sample_period

    def _checked(self, u: float) -> float:
        u = float(u)
        if not math.isfinite(u):
            raise SpeedInputError(u, self._state.step)
        if u < 0.0:
            if "neg" not in self._warned:
                warnings.warn(f"negative speed command {u!r} m/s clamped to 0", stacklevel=3)
                self._warned.add("neg")
            return 0.0
        if u > self.params.max_speed:
            if "max" not in self._warned:
                warnings.warn(f"speed command {u!r} m/s above max_speed = {self.params.max_speed} m/s clamped to it",
                              stacklevel=3)
                self._warned.add("max")
            return self.params.max_speed
        return u

    def _sample(self, u: float) -> tuple[GaitSample, GeneratorState]:
        st = self._state
        p = self.params
        v, vdot, nfv, nfa = _advance_filter(p, p.sample_period, st, self._checked(u), self._mat)
        q, qdot, lik, offs, phases, stance, t_cycle, duty, rate = as_arrays(
            evaluate_scalar(st.phase, v, vdot, self._tables))
        nxt = st.phase + p.sample_period * rate
        if nxt >= 1.0:
            nxt -= 1.0
        sample = GaitSample(t=st.step * p.sample_period, speed=v, q=q, qdot=qdot, likelihoods=lik, offsets=offs,
                            phases=phases, stance=stance, t_cycle=t_cycle, duty=duty)
        return sample, GeneratorState(st.step + 1, nxt, v, nfv, nfa)

    def step(self, speed: float) -> GaitSample:
        """Compute sample k from the command ``speed`` (m/s) and advance to k + 1."""
        sample, self._state = self._sample(speed)
        return sample

    def peek(self, speed: float) -> GaitSample:
        """Sample k's outputs for ``speed`` without advancing (for a system's initial output)."""
        return self._sample(speed)[0]

    def clone(self) -> TrajectoryGenerator:
        return TrajectoryGenerator(self.params, dataclasses.replace(self._state))


@dataclass(frozen=True)
class GaitTrajectory:
    """Offline result: arrays with one row per sample."""

    t: np.ndarray  # (n,)
    command: np.ndarray  # (n,) commanded speed, m/s (as given)
    speed: np.ndarray  # (n,) speed used by the equations, m/s
    q: np.ndarray  # (n, 12)
    qdot: np.ndarray  # (n, 12)
    likelihoods: np.ndarray  # (n, 5)
    offsets: np.ndarray  # (n, 4)
    phases: np.ndarray  # (n, 4)
    stance: np.ndarray  # (n, 4) bool
    t_cycle: np.ndarray  # (n,)
    duty: np.ndarray  # (n,)
    master_phase: np.ndarray  # (n,) p_k
    final_state: GeneratorState

    def __len__(self) -> int:
        return len(self.t)


def _accumulate_phase(p0: float, inc: np.ndarray, chunk: int = 4096) -> tuple[np.ndarray, float]:
    """p_{k+1} = wrap(p_k + inc_k) exactly as the stepping loop rounds it.

    ``np.cumsum`` adds sequentially, so between two wraps it reproduces the loop bit for bit; at
    each wrap we subtract 1 (exact for p in [1, 2)) and restart the sum from there.
    """
    n = len(inc)
    out = np.empty(n)
    p = p0
    i = 0
    while i < n:
        seg = inc[i:i + chunk]
        acc = np.cumsum(np.concatenate(([p], seg)))  # acc[j] = phase before sample i + j
        over = np.flatnonzero(acc[1:] >= 1.0)
        if over.size == 0:
            out[i:i + len(seg)] = acc[:-1]
            p = acc[-1]
            i += len(seg)
            continue
        j = int(over[0])  # sample i + j carries the phase past 1
        out[i:i + j + 1] = acc[:j + 1]
        p = acc[j + 1] - 1.0
        i += j + 1
    return out, p


_CHUNK = 2048  # samples per evaluate() call: temporaries stay in cache and on the heap (no mmap faults)


@contextlib.contextmanager
def _plain_pages():
    """Allocate the large output arrays without numpy's MADV_HUGEPAGE hint.

    Where the kernel's transparent-hugepage defrag mode is "madvise" (this project's machines),
    the hint makes every first touch of a fresh array compact memory synchronously: filling the
    1.3 GB of a 1-hour trajectory took 6.8 s with it and about 1.5 s without. The setting is
    restored on exit.
    """
    setter = getattr(getattr(np, "_core", np).multiarray, "_set_madvise_hugepage", None)
    if setter is None:
        yield
        return
    previous = setter(False)
    try:
        yield
    finally:
        setter(previous)


def _evaluate_chunked(master: np.ndarray, v: np.ndarray, vdot: np.ndarray, c: CompiledParams) -> dict:
    n = len(master)
    if n <= _CHUNK:
        return evaluate(master, v, vdot, c)
    q, qdot = np.empty((n, 12)), np.empty((n, 12))
    out: dict = {}
    for i in range(0, n, _CHUNK):
        j = min(i + _CHUNK, n)
        part = evaluate(master[i:j], v[i:j], vdot[i:j], c, q_out=q[i:j], qdot_out=qdot[i:j])
        if not out:
            out = {k: np.empty((n,) + a.shape[1:], dtype=a.dtype) for k, a in part.items() if k not in ("q", "qdot")}
        for k, dst in out.items():
            dst[i:j] = part[k]
    return {"q": q, "qdot": qdot, **out}


def generate(speeds, params: GaitParams | None = None, state: GeneratorState | None = None) -> GaitTrajectory:
    """Generate a whole speed profile (commands at successive samples, m/s) in one go.

    Equal to calling :meth:`TrajectoryGenerator.step` for each command, to round-off.
    """
    p = params or GaitParams()
    c = CompiledParams.build(p)
    st = state or GeneratorState()
    u = _clamp_speeds(np.asarray(speeds, dtype=float).ravel(), p, st.step)
    n = len(u)
    T = p.sample_period
    if p.speed_filter_time_constant > 0.0:
        mat = smoother_matrix(p.speed_filter_time_constant, T)
        v = np.empty(n)
        vdot = np.empty(n)
        s = st
        for k in range(n):  # a 2-state recursion: cheap in plain floats, and bit-equal to step()
            v[k], vdot[k], fv, fa = _advance_filter(p, T, s, float(u[k]), mat)
            s = GeneratorState(s.step, s.phase, v[k], fv, fa)
        last = (s.filter_speed, s.filter_accel)
    else:
        v = u
        prev = np.concatenate(([u[0] if math.isnan(st.last_speed) else st.last_speed], u[:-1])) if n else u
        vdot = (v - prev) / T
        last = (st.filter_speed, st.filter_accel)
    rate = v / (p.stance_stride + p.swing_time * v)  # eq 18 as 1 / T_cycle, finite at v = 0
    master, p_end = _accumulate_phase(st.phase, T * rate)
    with _plain_pages():
        out = _evaluate_chunked(master, v, vdot, c)
    final = GeneratorState(st.step + n, p_end, float(v[-1]) if n else st.last_speed, *last)
    return GaitTrajectory(
        t=(st.step + np.arange(n)) * T, command=np.asarray(speeds, dtype=float).ravel(), speed=v,
        q=out["q"], qdot=out["qdot"], likelihoods=out["likelihoods"], offsets=out["offsets"],
        phases=out["phases"], stance=out["stance"], t_cycle=out["t_cycle"], duty=out["duty"],
        master_phase=master, final_state=final,
    )
