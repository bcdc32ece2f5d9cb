"""The 3-D stack's configuration as typed-YAML dataclasses (issue 13; every value beyond the paper):
:class:`MpcConfig` (the centroidal MPC's horizon, weights and bounds; drake_gait.control.centroidal_mpc) and
:class:`Stack3dGains` (the stack's rates and gains; drake_gait.control.stack3d), which the scenario's
``controller: !Stack3d {gains: {...}}`` (drake_gait.controllers.Stack3d) loads with pydrake's
``yaml_load_typed``, so every field is a dotted override (``--set controller.gains.clearance=0.05``,
``controller.gains.mpc.f_min``).

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads the field types, which must be real
types; the vectors are lists, as pydrake's YAML has no tuples.)
"""

import math
from dataclasses import dataclass, field

import numpy as np


def _key(where: str | None, name: str) -> str:
    return f"{where}.{name}" if where else name


@dataclass
class MpcConfig:
    """The plan's horizon, weights and contact limits (every value beyond the paper; docs/paper-notes.md)."""

    #: knots and knot length, s: 10 x 0.03 s = 0.3 s, a trot's stance at 1.5-2.5 m/s
    horizon: int = 10
    dt: float = 0.03
    #: state weights Q in STATE_NAMES order: Cheetah 3's pattern ([DC18]: height and yaw heavy, velocities
    #: light), with roll/pitch raised because Table 3's trunk inertia (4-6 kg m^2) makes a tilt slow to undo
    weights: list[float] = field(default_factory=lambda: [25.0, 25.0, 10.0, 2.0, 2.0, 50.0, 1.0, 1.0, 0.3, 0.5, 0.5, 0.2])
    #: force regulariser r, N^-2 (about u_static: see centroidal_mpc's module docstring)
    force_weight: float = 1.0e-5
    #: Coulomb friction of the pyramid (the model's contact has 1.0; margin for slip)
    friction: float = 0.6
    #: per-foot normal force bounds, N: f_min > 0 keeps a stance foot loaded (no lift-off in stance);
    #: f_max ~ 2.5 m g / 2, a trot's diagonal pair carrying the full weight with margin
    f_min: float = 2.0
    f_max: float = 260.0
    #: OSQP tolerances: tight, because the forces feed the torques directly
    eps: float = 1.0e-6

    def validate(self, where: str | None = None) -> None:
        """Raise ValueError ``"<where>.<field> = <value> must ... (MpcConfig)"`` for a value out of its range
        (``where``: the dotted key that holds this config; None names the bare field)."""
        if not (isinstance(self.horizon, int) and not isinstance(self.horizon, bool) and self.horizon >= 1):
            raise ValueError(f"{_key(where, 'horizon')} = {self.horizon!r} must be an int >= 1 (MpcConfig, "
                             "drake_gait.control.centroidal_mpc)")
        if not (self.dt > 0.0 and math.isfinite(self.dt)):
            raise ValueError(f"{_key(where, 'dt')} = {self.dt!r} must be > 0 s (MpcConfig)")
        w = np.asarray(self.weights, dtype=float)
        if w.shape != (12,) or not np.all(np.isfinite(w)) or np.any(w < 0.0):
            raise ValueError(f"{_key(where, 'weights')} = {self.weights!r} must be 12 finite values >= 0 in STATE_NAMES "
                             "order (MpcConfig)")
        if not self.force_weight > 0.0:
            raise ValueError(f"{_key(where, 'force_weight')} = {self.force_weight!r} must be > 0 (MpcConfig: keeps the QP "
                             "strictly convex)")
        if not self.friction > 0.0:
            raise ValueError(f"{_key(where, 'friction')} = {self.friction!r} must be > 0 (MpcConfig: the pyramid's mu)")
        if not (0.0 <= self.f_min < self.f_max):
            raise ValueError(f"{_key(where, 'f_min')} = {self.f_min!r}, f_max = {self.f_max!r} must satisfy 0 <= f_min < "
                             "f_max, N (MpcConfig)")
        if not self.eps > 0.0:
            raise ValueError(f"{_key(where, 'eps')} = {self.eps!r} must be > 0 (MpcConfig: OSQP tolerance)")


@dataclass
class Stack3dGains:
    """The 3-D stack's rates and gains (every value beyond the paper; drake_gait.control.stack3d)."""

    #: MPC re-solve period, s (33 Hz, [DC18]'s 20-30 Hz)
    mpc_period: float = 0.03
    #: the plan's weights and bounds: MpcConfig's, with roll/pitch and the lateral position and speed weighed
    #: heavier (a walk's lateral-pair supports tip the trunk within 0.2 s: measured, experiments/stack3d) and a
    #: 15 N floor per stance foot (at 2 N the plan unloaded whole stance feet, which then lost contact)
    mpc: MpcConfig = field(default_factory=lambda: MpcConfig(
        weights=[50.0, 50.0, 10.0, 2.0, 20.0, 50.0, 2.0, 2.0, 0.3, 1.0, 2.0, 0.2], f_min=15.0))
    #: the plan's body inertia as a multiple of the whole robot's at the standing pose (table3_3d().inertia):
    #: Table 3's legs are 13 of its 21.4 kg, and a stance leg pivots about its foot rather than turning with
    #: the trunk, so the single rigid body of [DC18] is a coarse model of this robot
    #: 0.5 measured best on the paper ramp's start (experiments/stack3d/README.md)
    inertia_scale: float = 0.5
    #: swing joint PD (kinematic order: ab/adduction, then the sagittal joints proximal to distal), N m/rad and
    #: N m s/rad: about 0.8 of critical damping on the inertias the joints see (~1, 1, 0.3, 0.1 kg m^2)
    kp_swing: list[float] = field(default_factory=lambda: [600.0, 1000.0, 600.0, 300.0])
    kd_swing: list[float] = field(default_factory=lambda: [40.0, 50.0, 25.0, 8.0])
    #: swing foot clearance at mid-swing above the ground, m
    clearance: float = 0.06
    #: ab/adduction damping in stance, N m s/rad: 20 measured best of 5, 20, 40 over experiments/stack3d/robustness.py's
    #: eight perturbed runs (upright 65.4 of 88 s against 52.5 at 5; every walk kept up, the ramps unchanged on average)
    kd_abduction: float = 20.0
    #: stance posture PD in the foot Jacobian's null space, and the stance legs' joint damping
    kp_posture: float = 300.0
    kd_posture: float = 10.0
    kd_stance: float = 1.0
    #: Raibert feedback gain k, s; None = sqrt(h / g) (centroidal_mpc.raibert_foothold)
    foothold_gain: float | None = None
    #: the largest sagittal foothold shift, m (a clip: the swing reference stays the generator's shape)
    max_foothold_shift: float = 0.15
    #: lateral path feedback: m/s of lateral speed per m off the commanded path, and its largest value (track_path)
    k_lateral: float = 1.0
    max_lateral_correction: float = 0.3
    #: a scheduled-stance foot higher than this above the ground (m, sphere bottom) is not yet (or no longer)
    #: on it: the plan gives it no force and its leg reaches for the ground on the joint references
    touchdown_height: float = 0.03
    #: time constant of the height target's low-pass, s
    height_filter: float = 0.3
    #: COM height target, m (trunk at ~0.46 m); None = from the generator's stance legs
    #: (height_from_references), which at a trot is the straight leg's: the stance feet then lose the ground
    #: before their stance ends (measured: the trunk rose to 0.52 m, a leg's full reach)
    height: float | None = 0.34

    def validate(self, where: str | None = None) -> None:
        """Raise ValueError ``"<where>.<field> = <value> must ... (Stack3dGains)"`` for a value out of its range
        (``where``: the dotted key that holds these gains, e.g. ``controller.gains``; None names the bare field)."""
        if not (self.mpc_period > 0.0 and math.isfinite(self.mpc_period)):
            raise ValueError(f"{_key(where, 'mpc_period')} = {self.mpc_period!r} must be > 0 s (Stack3dGains)")
        for name in ("kp_swing", "kd_swing"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (4,) or not np.all(np.isfinite(v)) or np.any(v < 0.0):
                raise ValueError(f"{_key(where, name)} = {getattr(self, name)!r} must be 4 finite gains >= 0: "
                                 "ab/adduction, then proximal to distal (Stack3dGains)")
        for name in ("clearance", "kd_abduction", "kp_posture", "kd_posture", "kd_stance", "max_foothold_shift",
                     "height_filter", "k_lateral", "max_lateral_correction", "touchdown_height"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{_key(where, name)} = {v!r} must be a finite number >= 0 (Stack3dGains)")
        if not (math.isfinite(self.inertia_scale) and self.inertia_scale > 0.0):
            raise ValueError(f"{_key(where, 'inertia_scale')} = {self.inertia_scale!r} must be a finite number > 0 "
                             "(Stack3dGains)")
        if self.foothold_gain is not None and not (math.isfinite(self.foothold_gain) and self.foothold_gain >= 0.0):
            raise ValueError(f"{_key(where, 'foothold_gain')} = {self.foothold_gain!r} must be a finite number >= 0 s "
                             "or None (Stack3dGains)")
        if self.height is not None and not (math.isfinite(self.height) and self.height > 0.0):
            raise ValueError(f"{_key(where, 'height')} = {self.height!r} must be > 0 m or None (Stack3dGains)")
        self.mpc.validate(_key(where, "mpc") if where else None)


__all__ = ["MpcConfig", "Stack3dGains"]
