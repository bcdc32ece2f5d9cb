"""The generator's parameters: one typed, validated source of truth.

Every default is the paper's value where the paper gives one; every other default is a choice that
`docs/paper-notes.md` justifies. The Drake system, the C FMU (its modelDescription.xml and its C
defaults header are generated from :func:`parameter_specs`) and the command line all read from here.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

LEGS: tuple[str, ...] = ("lf", "lh", "rf", "rh")
FRONT_JOINTS: tuple[str, ...] = ("shoulder", "elbow", "wrist")
HIND_JOINTS: tuple[str, ...] = ("hip", "knee", "hock")
BASIS_JOINTS: tuple[str, ...] = FRONT_JOINTS + HIND_JOINTS
GAITS: tuple[str, ...] = ("walk", "trot", "canter", "transverse_gallop", "rotary_gallop")
BASIS_FIELDS: tuple[str, ...] = ("offset", "scaled_offset", "a1", "phase1", "a2", "phase2")


def leg_is_front(leg: str) -> bool:
    return leg.endswith("f")


def leg_joints(leg: str) -> tuple[str, ...]:
    return FRONT_JOINTS if leg_is_front(leg) else HIND_JOINTS


#: The 12 joint names ``<leg>_<joint>``, ordered leg by leg (LF, LH, RF, RH).
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}" for leg in LEGS for j in leg_joints(leg))


class YamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's floats: ``1e9``, ``1.0e9``, ``-2E-3`` are numbers (YAML 1.1,
    which PyYAML follows, wants a dot and a sign in the exponent, ``1.0e+9``, and reads ``1e9`` as text)."""


YamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                   |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                   |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                   |[-+]?\.(?:inf|Inf|INF)
                   |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def yaml_load(text: str) -> Any:
    """``yaml.safe_load`` that reads ``1e9`` as the number people mean (:class:`YamlLoader`)."""
    return yaml.load(text, Loader=YamlLoader)  # a SafeLoader subclass: no arbitrary objects


def yaml_error_line(exc: Exception) -> str:
    """A YAML or JSON parse error as one line: what and where (PyYAML's own text spans several)."""
    if isinstance(exc, json.JSONDecodeError):
        return f"{exc.msg} at line {exc.lineno}, column {exc.colno}"
    problem = getattr(exc, "problem", None) or (str(exc).splitlines() or [type(exc).__name__])[0]
    mark = getattr(exc, "problem_mark", None)
    return f"{problem} at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else problem


class ParameterError(ValueError):
    """An invalid parameter: names the field, its value and the rule it breaks."""

    def __init__(self, name: str, value: Any, rule: str):
        self.name, self.value, self.rule = name, value, rule
        super().__init__(f"parameter '{name}' = {value!r} is invalid: {rule}")


@dataclass(frozen=True)
class JointBasis:
    """One joint's cyclic basis function (eqs 2-7):

    ``f(phi) = offset + s * (scaled_offset + a1 cos(phi + phase1) + a2 cos(2 phi + phase2))``

    ``scaled_offset`` exists because eq (7) puts the hock's constant inside the scaling factor.
    """

    offset: float
    scaled_offset: float
    a1: float
    phase1: float
    a2: float
    phase2: float


def _paper_basis() -> dict[str, JointBasis]:
    # eqs (2)-(7), radians
    return {
        "shoulder": JointBasis(-0.3, 0.0, 0.4, 0.0, 0.1, 0.6),
        "elbow": JointBasis(0.45, 0.0, 0.3, 1.1, 0.2, 2.9),
        "wrist": JointBasis(0.1, 0.0, 0.6, 1.8, 0.2, -2.3),
        "hip": JointBasis(-0.2, 0.0, 0.24, -0.2, 0.03, 0.9),
        "knee": JointBasis(0.4, 0.0, 0.1, 1.7, 0.1, -2.9),
        "hock": JointBasis(0.0, 0.35, 0.15, -0.2, 0.16, 2.9),
    }


def _paper_offsets() -> dict[str, tuple[float, float, float, float]]:
    # Table 2, rows [LF, LH, RF, RH] as in eq (10)
    return {
        "walk": (0.0, 0.75, 0.5, 0.25),
        "trot": (0.0, 0.5, 0.5, 0.0),
        "canter": (0.0, 0.7, 0.3, 0.0),
        "transverse_gallop": (0.0, 0.5, 0.2, 0.8),
        "rotary_gallop": (0.0, 0.6, 0.1, 0.5),
    }


@dataclass(frozen=True)
class GaitParams:
    """All parameters of the generator, SI units (speeds in m/s except where named ``_bl``)."""

    basis: Mapping[str, JointBasis] = field(default_factory=_paper_basis)
    #: eq (8) s_F = q_front * v + 1, in s/m
    q_front: float = 0.0
    #: eq (9) s_H = q_hind * v + 1, in s/m
    q_hind: float = 0.3
    #: Table 2, gait -> (LF, LH, RF, RH), fractions of a cycle in [0, 1)
    footfall_offsets: Mapping[str, tuple[float, ...]] = field(default_factory=_paper_offsets)
    #: v_1..v_5 in body lengths per second; v_1, v_2 and v_5 from Table 1, v_3, v_4 chosen
    characteristic_speeds_bl: tuple[float, ...] = (1.98, 4.48, 5.40, 6.31, 7.23)
    #: r of eqs (11)-(12), the fraction of each gap between characteristic speeds on each side
    #: of v_i that is a plateau; 0 <= r < 0.5
    transition_ratio: float = 0.25
    #: s of eq (14)
    sensitivity: float = 6.0
    #: T_sw of eq (18), s
    swing_time: float = 0.34
    #: l_leg * delta_theta_e of eq (19), m; fitted to Table 1's front duty factors
    stance_stride: float = 0.66
    #: body length (shoulder to hip) that turns m/s into body lengths per second, m
    body_length: float = 0.6
    #: generator sample period T of eq (25), s
    sample_period: float = 0.001
    #: speeds above this are clamped (with a warning), m/s
    max_speed: float = 6.0
    #: blend footfall offsets on the circle instead of eq (15)'s linear sum
    circular_blend: bool = False
    #: C1 phase kernel instead of eq (22)'s piecewise-linear one
    smooth_kernel: bool = False
    #: time constant of the critically damped 2nd-order speed-command smoother, s; 0 = off
    speed_filter_time_constant: float = 0.0

    def __post_init__(self) -> None:
        validate(self)

    # ---- derived arrays (cheap; callers that step at 1 kHz cache them via CompiledParams) ----
    def characteristic_speeds(self) -> tuple[float, ...]:
        """v_i in m/s."""
        return tuple(v * self.body_length for v in self.characteristic_speeds_bl)

    def replace(self, **changes: Any) -> GaitParams:
        return dataclasses.replace(self, **changes)

    # ---- serialisation ----
    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            val = getattr(self, f.name)
            if f.name == "basis":
                val = {j: dataclasses.asdict(val[j]) for j in BASIS_JOINTS}
            elif f.name == "footfall_offsets":
                val = {g: list(val[g]) for g in GAITS}
            elif isinstance(val, tuple):
                val = list(val)
            out[f.name] = val
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], _structured: bool = True) -> GaitParams:
        """Build from a (possibly partial) mapping; missing fields keep their defaults. Errors name values
        by their place in the mapping (``footfall_offsets.walk[3]``, ``basis.hip.a1``)."""
        if not isinstance(data, Mapping):
            raise ParameterError("<root>", data, "must be a mapping of parameter names to values")
        known = {f.name for f in dataclasses.fields(cls)}
        kwargs: dict[str, Any] = {}
        for key, val in data.items():
            if key not in known:
                raise ParameterError(key, val, f"unknown parameter (known: {', '.join(sorted(known))})")
            if key == "basis":
                kwargs[key] = _basis_from(val)
            elif key == "footfall_offsets":
                kwargs[key] = _offsets_from(val)
            elif key == "characteristic_speeds_bl":
                kwargs[key] = _float_tuple(key, val, 5)
            elif key in ("circular_blend", "smooth_kernel"):
                if not isinstance(val, bool):
                    raise ParameterError(key, val, "must be true or false")
                kwargs[key] = val
            else:
                kwargs[key] = _float(key, val)
        try:
            return cls(**kwargs)
        except ParameterError as exc:
            if not _structured:
                raise
            # validate() names values as the FMU does (footfall_offset_walk_rh); a file or a mapping
            # wrote them as footfall_offsets.walk[3]: name them that way
            raise ParameterError(_mapping_name(exc.name), exc.value, _FLAT_NAME.sub(
                lambda m: _mapping_name(m.group(0)), exc.rule)) from None

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    def save(self, path: str | Path) -> None:
        path = Path(path)
        text = self.to_json() if path.suffix.lower() == ".json" else self.to_yaml()
        path.write_text(text)

    @classmethod
    def load(cls, path: str | Path) -> GaitParams:
        path = Path(path)
        text = path.read_text()
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml_load(text)
        return cls.from_dict(data or {})


_FLAT_NAME = re.compile(r"\b(?:footfall_offset_[a-z_]+_(?:lf|lh|rf|rh)|characteristic_speed_[a-z_]+|basis_[a-z]+_[a-z0-9_]+)\b")


def _mapping_name(flat: str) -> str:
    """A flat parameter name (the FMU's) as its place in the mapping: ``footfall_offset_walk_rh`` ->
    ``footfall_offsets.walk[3]``, ``characteristic_speed_trot`` -> ``characteristic_speeds_bl[1]``,
    ``basis_hip_a1`` -> ``basis.hip.a1``; other names unchanged."""
    if flat.startswith("footfall_offset_"):
        gait, _, leg = flat[len("footfall_offset_"):].rpartition("_")
        if gait in GAITS and leg in LEGS:
            return f"footfall_offsets.{gait}[{LEGS.index(leg)}]"
    elif flat.startswith("characteristic_speed_") and flat[len("characteristic_speed_"):] in GAITS:
        return f"characteristic_speeds_bl[{GAITS.index(flat[len('characteristic_speed_'):])}]"
    elif flat.startswith("basis_"):
        for joint in BASIS_JOINTS:
            fld = flat[len(f"basis_{joint}_"):]
            if flat.startswith(f"basis_{joint}_") and fld in BASIS_FIELDS:
                return f"basis.{joint}.{fld}"
    return flat


def _float(name: str, val: Any) -> float:
    if isinstance(val, str):
        try:
            float(val)
        except ValueError:
            pass
        else:
            raise ParameterError(name, val, "must be a number, not text (it was read as text: quoted, or a YAML 1.1 "
                                            "reader's '1e9' without a dot; write it unquoted, e.g. 1.0e+9)")
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        raise ParameterError(name, val, "must be a number")
    return float(val)


def _float_tuple(name: str, val: Any, n: int) -> tuple[float, ...]:
    if not isinstance(val, (list, tuple)) or len(val) != n:
        raise ParameterError(name, val, f"must be a list of {n} numbers")
    return tuple(_float(f"{name}[{i}]", v) for i, v in enumerate(val))


def _basis_from(val: Any) -> dict[str, JointBasis]:
    if not isinstance(val, Mapping):
        raise ParameterError("basis", val, f"must map each of {BASIS_JOINTS} to its coefficients")
    out = dict(_paper_basis())
    for joint, coeffs in val.items():
        if joint not in BASIS_JOINTS:
            raise ParameterError(f"basis.{joint}", coeffs, f"unknown joint (known: {', '.join(BASIS_JOINTS)})")
        if isinstance(coeffs, JointBasis):
            out[joint] = coeffs
            continue
        if not isinstance(coeffs, Mapping):
            raise ParameterError(f"basis.{joint}", coeffs, f"must map {BASIS_FIELDS} to numbers")
        base = dataclasses.asdict(out[joint])
        for k, v in coeffs.items():
            if k not in BASIS_FIELDS:
                raise ParameterError(f"basis.{joint}.{k}", v, f"unknown coefficient (known: {', '.join(BASIS_FIELDS)})")
            base[k] = _float(f"basis.{joint}.{k}", v)
        out[joint] = JointBasis(**base)
    return out


def _offsets_from(val: Any) -> dict[str, tuple[float, ...]]:
    if not isinstance(val, Mapping):
        raise ParameterError("footfall_offsets", val, f"must map each of {GAITS} to 4 offsets")
    out = dict(_paper_offsets())
    for gait, offs in val.items():
        if gait not in GAITS:
            raise ParameterError(f"footfall_offsets.{gait}", offs, f"unknown gait (known: {', '.join(GAITS)})")
        out[gait] = _float_tuple(f"footfall_offsets.{gait}", offs, 4)
    return out


def _check(ok: bool, name: str, value: Any, rule: str) -> None:
    if not ok:
        raise ParameterError(name, value, rule)


def validate(p: GaitParams) -> None:
    """Raise :class:`ParameterError` for the first rule ``p`` breaks."""
    _check(set(p.basis) == set(BASIS_JOINTS), "basis", sorted(p.basis), f"must have exactly the joints {BASIS_JOINTS}")
    _check(set(p.footfall_offsets) == set(GAITS), "footfall_offsets", sorted(p.footfall_offsets),
           f"must have exactly the gaits {GAITS}")
    for gait in GAITS:
        offs = p.footfall_offsets[gait]
        _check(len(offs) == 4, f"footfall_offsets.{gait}", offs, "must have 4 entries (LF, LH, RF, RH)")
    _check(len(p.characteristic_speeds_bl) == 5, "characteristic_speeds_bl", p.characteristic_speeds_bl,
           "must have 5 entries (one per gait)")
    for name, value in flat_values(p):
        if isinstance(value, float):
            _check(math.isfinite(value), name, value, "must be finite (not NaN or infinite)")
    for gait in GAITS:
        for leg, o in zip(LEGS, p.footfall_offsets[gait]):
            _check(0.0 <= o < 1.0, f"footfall_offset_{gait}_{leg}", o, "must lie in [0, 1) (a fraction of one cycle)")
    v = p.characteristic_speeds_bl
    _check(v[0] > 0.0, "characteristic_speed_walk", v[0], "must be > 0 body lengths per second")
    for i in range(1, 5):
        _check(v[i] > v[i - 1], f"characteristic_speed_{GAITS[i]}", v[i],
               f"must be greater than characteristic_speed_{GAITS[i - 1]} = {v[i - 1]} (speeds strictly increasing)")
    _check(0.0 <= p.transition_ratio < 0.5, "transition_ratio", p.transition_ratio,
           "must satisfy 0 <= r < 0.5 (at r = 0.5 the plateaus of eqs 11-12 touch and eq 13 divides by zero)")
    _check(p.sensitivity > 0.0, "sensitivity", p.sensitivity, "must be > 0 (eq 14)")
    _check(p.swing_time > 0.0, "swing_time", p.swing_time, "must be > 0 s (eq 18)")
    _check(p.stance_stride > 0.0, "stance_stride", p.stance_stride, "must be > 0 m (eq 19)")
    _check(p.body_length > 0.0, "body_length", p.body_length, "must be > 0 m")
    _check(0.0 < p.sample_period <= 0.1, "sample_period", p.sample_period, "must satisfy 0 < T <= 0.1 s")
    _check(p.max_speed > 0.0, "max_speed", p.max_speed, "must be > 0 m/s")
    _check(p.speed_filter_time_constant >= 0.0, "speed_filter_time_constant", p.speed_filter_time_constant,
           "must be >= 0 s (0 switches the smoother off)")
    for name, q in (("q_front", p.q_front), ("q_hind", p.q_hind)):
        _check(q * p.max_speed + 1.0 > 0.0, name, q,
               f"must keep the scaling factor q*v + 1 positive up to max_speed = {p.max_speed} m/s (q > {-1.0 / p.max_speed:.6g})")
    if p.circular_blend:
        # the circular mean of two offsets half a cycle apart is undefined (eq 15, circular option)
        for a_gait, b_gait in zip(GAITS[:-1], GAITS[1:]):
            for leg, a, b in zip(LEGS, p.footfall_offsets[a_gait], p.footfall_offsets[b_gait]):
                _check(abs((b - a) % 1.0 - 0.5) >= 0.05, f"footfall_offset_{b_gait}_{leg}", b,
                       f"must not lie within 0.05 of half a cycle from footfall_offset_{a_gait}_{leg} = {a} when "
                       "circular_blend is on (the circular mean of opposite offsets is undefined)")


# ---------------------------------------------------------------------------------------------
# Flat view: the names the FMU uses, with units, descriptions and FMI variability.
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ParamSpec:
    name: str
    value: float | bool
    unit: str  # "" for dimensionless
    description: str
    variability: str  # "fixed" or "tunable"
    type: str  # "Real" or "Boolean"


_BASIS_DOC = {
    "offset": ("rad", "constant term outside the scaling factor"),
    "scaled_offset": ("rad", "constant term inside the scaling factor (eq 7's hock)"),
    "a1": ("rad", "amplitude of the first harmonic"),
    "phase1": ("rad", "phase of the first harmonic"),
    "a2": ("rad", "amplitude of the second harmonic"),
    "phase2": ("rad", "phase of the second harmonic"),
}

_EQ = {"shoulder": 2, "elbow": 3, "wrist": 4, "hip": 5, "knee": 6, "hock": 7}


def parameter_specs(p: GaitParams | None = None) -> list[ParamSpec]:
    """Every parameter as a flat, named, documented scalar, in a fixed order."""
    p = p or GaitParams()
    specs: list[ParamSpec] = []
    for joint in BASIS_JOINTS:
        b = p.basis[joint]
        for fld in BASIS_FIELDS:
            unit, doc = _BASIS_DOC[fld]
            specs.append(ParamSpec(f"basis_{joint}_{fld}", getattr(b, fld), unit,
                                   f"{joint} basis function, eq ({_EQ[joint]}): {doc}", "fixed", "Real"))
    specs.append(ParamSpec("q_front", p.q_front, "s/m", "front scaling gain, eq (8): s_F = q_front*v + 1", "tunable", "Real"))
    specs.append(ParamSpec("q_hind", p.q_hind, "s/m", "hind scaling gain, eq (9): s_H = q_hind*v + 1", "tunable", "Real"))
    for gait in GAITS:
        for leg, o in zip(LEGS, p.footfall_offsets[gait]):
            specs.append(ParamSpec(f"footfall_offset_{gait}_{leg}", o, "",
                                   f"Table 2: {gait} footfall offset of {leg.upper()} after LF, fraction of a cycle", "fixed", "Real"))
    for gait, v in zip(GAITS, p.characteristic_speeds_bl):
        specs.append(ParamSpec(f"characteristic_speed_{gait}", v, "1/s",
                               f"characteristic speed v_i of the {gait}, body lengths per second (eqs 11-13)", "fixed", "Real"))
    specs += [
        ParamSpec("transition_ratio", p.transition_ratio, "", "r of eqs (11)-(12), 0 <= r < 0.5", "fixed", "Real"),
        ParamSpec("sensitivity", p.sensitivity, "", "s of eq (14), > 0", "fixed", "Real"),
        ParamSpec("swing_time", p.swing_time, "s", "T_sw of eq (18), constant swing period", "fixed", "Real"),
        ParamSpec("stance_stride", p.stance_stride, "m", "l_leg*delta_theta_e of eq (19): T_st = stance_stride/v", "fixed", "Real"),
        ParamSpec("body_length", p.body_length, "m", "body length converting m/s to body lengths per second", "fixed", "Real"),
        ParamSpec("sample_period", p.sample_period, "s", "generator sample period T of eq (25)", "fixed", "Real"),
        ParamSpec("max_speed", p.max_speed, "m/s", "speeds above this are clamped with a warning", "fixed", "Real"),
        ParamSpec("circular_blend", p.circular_blend, "", "blend footfall offsets on the circle instead of eq (15)", "fixed", "Boolean"),
        ParamSpec("smooth_kernel", p.smooth_kernel, "", "C1 phase kernel instead of eq (22)'s piecewise-linear one", "fixed", "Boolean"),
        ParamSpec("speed_filter_time_constant", p.speed_filter_time_constant, "s",
                  "time constant of the critically damped speed smoother; 0 = off (paper-exact)", "tunable", "Real"),
    ]
    return specs


def flat_values(p: GaitParams) -> Iterable[tuple[str, float | bool]]:
    return ((s.name, s.value) for s in parameter_specs(p))


def from_flat(values: Mapping[str, float | bool], base: GaitParams | None = None) -> GaitParams:
    """Inverse of :func:`parameter_specs`: build a parameter set from flat names."""
    base = base or GaitParams()
    d = base.to_dict()
    known = {s.name for s in parameter_specs(base)}
    for name, val in values.items():
        if name not in known:
            raise ParameterError(name, val, "unknown flat parameter name")
        if name.startswith("basis_"):
            joint = next(j for j in BASIS_JOINTS if name.startswith(f"basis_{j}_"))
            d["basis"][joint][name[len(f"basis_{joint}_"):]] = val
        elif name.startswith("footfall_offset_"):
            gait, leg = name[len("footfall_offset_"):].rsplit("_", 1)
            d["footfall_offsets"][gait][LEGS.index(leg)] = val
        elif name.startswith("characteristic_speed_"):
            d["characteristic_speeds_bl"][GAITS.index(name[len("characteristic_speed_"):])] = val
        else:
            d[name] = val
    return GaitParams.from_dict(d, _structured=False)  # the FMU's names in its errors
