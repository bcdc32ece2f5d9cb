"""Scenario files (``diagrams/*.yaml``): one runnable closed-loop diagram each, loaded into typed dataclasses.

A scenario names a speed profile in the command line's syntax, how long to run, which generator drives
the robot (the Python :class:`~drake_gait.systems.GaitGenerator` or the FMU), the generator's parameters
(a partial mapping of :class:`~drake_gait.core.GaitParams` fields or the path of a params file), the
physics (:class:`~drake_gait.closed_loop.PlantConfig`), the fall criterion and what to record.

Relative paths (``csv:PATH`` profiles, params files, FMUs) are resolved against the scenario file's
folder. Every error names the offending key (``plant.time_step``, ``controller.bands[0].gains.kz``) or path.

(No ``from __future__ import annotations`` here: ``yaml_load_typed`` reads the dataclass field types,
which must be real types, not strings.)
"""

import copy
import csv
import dataclasses
import difflib
import json
import math
import re
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed

from .closed_loop import FallCriterion, PlantConfig, validate_controller
from .controllers import Controller, PlantPd, Stack3d
from .core.params import GaitParams, ParameterError, YamlLoader, yaml_error_line
from .core.profiles import ProfileError, SpeedProfile, check_length, parse_profile
from .disturbance import PushConfig
from .robots import ROBOTS, ROBOTS_3D
from .systems.gait_generator import UPDATE_KINDS

GENERATORS = ("python", "fmu")



class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the file and the key or path at fault."""


@dataclass
class MeshcatConfig:
    """The report's 3-D animation."""

    #: record the run and write it as a self-contained HTML page
    record: bool = True
    #: frames per second of the recording (also the visualizer's publish rate)
    frames_per_second: float = 32.0


@dataclass
class Scenario:
    """One closed-loop run. Load with :func:`load_scenario`."""

    #: one line for the report's title
    description: str = ""
    #: speed profile, m/s: paper-ramp | constant:V | step:V0:V1:T | ramp:V0:V1:T | csv:PATH
    profile: str = "paper-ramp"
    #: simulated time, s; null = the profile's own length (paper-ramp: its ramp time, 20 s)
    duration: float | None = None
    #: "python" (GaitGenerator) or "fmu" (FmuGaitGenerator)
    generator: str = "python"
    #: the FMU for generator "fmu" (relative to the scenario file); "" = the FMU of the current C sources
    fmu: str = ""
    #: how the Python generator takes its samples: "unrestricted" (the plant steps on sample k) or
    #: "discrete" (on sample k - 1, one sample of latency; cheaper, see GaitGenerator)
    generator_update: str = "unrestricted"
    #: generator parameters: a partial GaitParams mapping, or the path of a params file (YAML/JSON);
    #: checked by GaitParams.from_dict / GaitParams.load (yaml_load_typed never sees this key)
    params: Any = None
    #: the robot: a key of :data:`drake_gait.robots.ROBOTS` (its spec goes to the builder, controller and sensors)
    #: or of :data:`~drake_gait.robots.ROBOTS_3D` (``table3_3d``: controller ``!Stack3d``, ``plant.base: free``)
    robot: str = "table3"
    #: the plant: physics, contact, base, pose
    plant: PlantConfig = field(default_factory=PlantConfig)
    #: what drives the joints: a tagged choice (:mod:`drake_gait.controllers`), ``!PlantPd`` (default),
    #: ``!ExplicitPd``, ``!PitchBalance``, ``!StanceLayer`` or ``!WholeBody``
    controller: Controller = field(default_factory=PlantPd)
    #: when the run counts as a fall (the run stops there)
    fall: FallCriterion = field(default_factory=FallCriterion)
    #: period of the logs behind the plots and metrics, s
    log_period: float = 0.002
    meshcat: MeshcatConfig = field(default_factory=MeshcatConfig)
    #: a horizontal push on the trunk (world frame; start null: none)
    push: PushConfig = field(default_factory=PushConfig)
    #: commanded yaw rate, rad/s (+ = turn left), constant; or a ``yaw_rate`` column of a ``csv:`` profile.
    #: An input of controller ``!Stack3d`` only
    yaw_rate: float = 0.0
    #: commanded lateral speed, m/s (+ = left, heading frame), constant; or a ``lateral_speed`` column of a
    #: ``csv:`` profile. An input of controller ``!Stack3d`` only
    lateral_speed: float = 0.0


@dataclass(frozen=True)
class LoadedScenario:
    """A validated scenario with everything it refers to resolved."""

    path: Path
    name: str
    scenario: Scenario
    gait_params: GaitParams
    profile: SpeedProfile
    duration: float
    fmu_path: Path | None
    #: the ``csv:`` profile's command columns beyond ``speed``: name (:data:`COMMANDS`) -> (times s, values)
    commands: dict = field(default_factory=dict)

    def command(self, name: str) -> "float | tuple[np.ndarray, np.ndarray]":
        """The scenario's ``name`` command (:data:`COMMANDS`: ``yaw_rate`` rad/s, ``lateral_speed`` m/s): the
        profile CSV's column as ``(times, values)`` when it has one, else the scenario key's constant."""
        if name not in COMMANDS:
            raise KeyError(f"command {name!r} must be one of {', '.join(COMMANDS)}")
        if name in self.commands:
            t, v = self.commands[name]
            # (a one-row CSV holds its value)
            return (np.asarray(t, dtype=float), np.asarray(v, dtype=float)) if len(t) > 1 else float(v[0])
        return float(getattr(self.scenario, name))


#: the commands besides the forward speed (the 3-D stack's inputs): scenario key and CSV column -> unit
COMMANDS = {"yaw_rate": "rad/s", "lateral_speed": "m/s"}


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def _check_value(key: str, value: Any, tp) -> None:
    """Raise ScenarioError when ``value`` does not fit the annotation ``tp`` (the subset the schema uses)."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType) and any(dataclasses.is_dataclass(o) for o in typing.get_args(tp)):
        _check_mapping(key, value, union_option(key, value, tp))
        return
    if origin is list:
        (item_type,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ScenarioError(f"key '{key}' = {value!r} must be a list")
        for i, item in enumerate(value):
            _check_value(f"{key}[{i}]", item, item_type)
        return
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(tp)
        if value is None and type(None) in options:
            return
        errors = []
        for opt in options:
            if opt is type(None):
                continue
            try:
                _check_value(key, value, opt)
                return
            except ScenarioError as exc:
                errors.append(str(exc))
        raise ScenarioError(errors[0] if len(errors) == 1 else
                            f"key '{key}' = {value!r} must be one of {', '.join(map(_type_name, options))}")
    if tp is Any:
        return
    if dataclasses.is_dataclass(tp):
        _check_mapping(key, value, tp)
        return
    if origin is dict:
        key_type, value_type = typing.get_args(tp)
        if not isinstance(value, Mapping):
            raise ScenarioError(f"key '{key}' must be a mapping, not {value!r}")
        for k, v in value.items():
            _check_value(f"{key}.{k}", k, key_type)
            _check_value(f"{key}.{k}", v, value_type)
        return
    if tp is bool:
        ok = isinstance(value, bool)
    elif tp is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif tp is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif tp is str:
        ok = isinstance(value, str)
    else:  # pragma: no cover - the schema uses only the types above
        raise TypeError(f"scenario schema: unsupported annotation {tp!r} for '{key}'")
    if not ok:
        raise ScenarioError(f"key '{key}' = {value!r} must be {'a number' if tp is float else 'a ' + _type_name(tp)}")
    if tp is float and not math.isfinite(float(value)):
        raise ScenarioError(f"key '{key}' = {value!r} must be finite")


#: the key of a mapping that holds its YAML tag (pydrake.common.yaml's representation of ``!Tag {...}``)
TAG = "_tag"


def union_option(key: str, value: Any, tp):
    """The dataclass of the Union ``tp`` that ``value`` (a mapping) selects by its tag, as yaml_load_typed
    picks it: the tag's class, or the first option when the mapping has no tag."""
    options = [o for o in typing.get_args(tp) if o is not type(None)]
    if not isinstance(value, Mapping):
        raise ScenarioError(f"key '{key}' = {value!r} must be a mapping, tagged with one of "
                            f"{', '.join('!' + o.__name__ for o in options)}")
    tag = value.get(TAG)
    if tag is None:
        return options[0]
    for o in options:
        if f"!{o.__name__}" == tag:
            return o
    raise ScenarioError(f"key '{key}' has tag {tag} but must be one of {', '.join('!' + o.__name__ for o in options)}")


class ScenarioLoader(YamlLoader):
    """:class:`~drake_gait.core.params.YamlLoader` that reads a local tag (``!WholeBody {...}``) as a mapping
    with a ``_tag`` key, as ``pydrake.common.yaml`` does."""


def _tagged(loader, suffix, node):
    tag = "!" + suffix
    if not isinstance(node, yaml.MappingNode):
        raise yaml.constructor.ConstructorError(None, None, f"the tag {tag} must tag a mapping ({tag} {{...}})",
                                                node.start_mark)
    out = loader.construct_mapping(node, deep=True)
    out[TAG] = tag
    return out


ScenarioLoader.add_multi_constructor("!", _tagged)


def yaml_load_scenario(text: str) -> Any:
    """A scenario file's YAML as plain data, each ``!Tag {...}`` a mapping with a ``_tag`` key."""
    return yaml.load(text, Loader=ScenarioLoader)  # a SafeLoader subclass: no arbitrary objects


class _ScenarioDumper(yaml.SafeDumper):
    pass


def _represent_dict(dumper, data):
    if TAG in data:
        return dumper.represent_mapping(data[TAG], {k: v for k, v in data.items() if k != TAG})
    return dumper.represent_dict(data)


_ScenarioDumper.add_representer(dict, _represent_dict)


def yaml_dump_scenario(raw: Any) -> str:
    """``raw`` (as :func:`yaml_load_scenario` reads it) as YAML text, each ``_tag`` written as its tag."""
    return yaml.dump(raw, Dumper=_ScenarioDumper, sort_keys=False)


#: schemas with more keys than this name the closest matches instead of listing every key
_LIST_KEYS_UP_TO = 12


def unknown_key(full: str, key: str, prefix: str, names: list[str]) -> str:
    """The one-line message for an unknown ``key`` (at dotted path ``full``) among the ``names`` of the
    schema at ``prefix``: the closest matches and where to see every key, or, with no close match
    among few keys, every known key."""
    where = f" in {prefix}" if prefix else ""
    close = difflib.get_close_matches(str(key), names, n=3, cutoff=0.6)
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    if len(names) <= _LIST_KEYS_UP_TO and not close:
        return f"unknown key '{full}' (known{where}: {', '.join(names)})"
    return (f"unknown key '{full}' ({hint}{len(names)} keys{where}; `drake-gait run --help-keys` lists every "
            "scenario key)")


def scenario_keys(schema=None, prefix: str = "", default=None) -> list[tuple[str, str, Any]]:
    """Every dotted scenario key below ``schema`` (default :class:`Scenario`) with its type and default,
    as ``(key, type, default)``: what ``drake-gait run --help-keys`` prints. ``default``: the instance whose
    values are the defaults (a nested field's are its parent's, which may differ from its own class's:
    Stack3dGains' ``mpc``); None = ``schema()``."""
    schema = schema or Scenario
    hints = typing.get_type_hints(schema)
    out = []
    default = schema() if default is None else default
    for f in dataclasses.fields(schema):
        key = f"{prefix}{f.name}"
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            out += scenario_keys(tp, key + ".", getattr(default, f.name))
        elif _is_tagged_union(tp):
            # each choice's keys, under its tag: "controller (!WholeBody).gains.kz"
            for option in typing.get_args(tp):
                out += scenario_keys(option, f"{key} (!{option.__name__}).")
        elif _list_item(tp) is not None:
            # the list as a whole (its default as YAML would write it), then an entry's keys by index N
            item = _list_item(tp)
            shown = [_set_values(v) for v in getattr(default, f.name)]
            out.append((key, f"list[{item.__name__}]", json.dumps(shown).replace('"', "")))
            out += scenario_keys(item, key + ".N.")
        else:
            out.append((key, _type_name(tp), getattr(default, f.name)))
    return out


def _set_values(obj) -> Any:
    """A dataclass as a mapping of the values it sets (None, a band's "left out", dropped)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: _set_values(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if getattr(obj, f.name) is not None and _set_values(getattr(obj, f.name)) != {}}
    return obj


def _is_tagged_union(tp) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType) and \
        all(dataclasses.is_dataclass(o) for o in typing.get_args(tp))


def _list_item(tp):
    """The item dataclass of ``list[X]`` (X a dataclass), else None."""
    if typing.get_origin(tp) is list and dataclasses.is_dataclass(typing.get_args(tp)[0]):
        return typing.get_args(tp)[0]
    return None


def _check_mapping(prefix: str, data: Any, schema) -> None:
    where = f"key '{prefix}'" if prefix else "the scenario"
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{where} must be a mapping of keys to values, not {data!r}")
    hints = typing.get_type_hints(schema)
    names = [f.name for f in dataclasses.fields(schema)]
    for key, value in data.items():
        full = f"{prefix}.{key}" if prefix else str(key)
        if key == TAG:
            continue  # (union_option checked it)
        if key not in hints:
            raise ScenarioError(unknown_key(full, key, prefix, names))
        _check_value(full, value, hints[key])


#: PlantConfig's physical fields that PlantConfig.validate leaves to Drake (it checks base and time_step):
#: name -> (lower bound, whether the bound itself is allowed)
_PHYSICS_BOUNDS = {
    "effort_scale": (0.0, False), "friction": (0.0, True), "contact_stiffness": (0.0, False),
    "contact_dissipation": (0.0, True), "contact_relaxation_time": (0.0, True),
    "sap_near_rigid_threshold": (0.0, True), "contact_force_threshold": (0.0, True),
}


def _check_physics(plant: PlantConfig) -> None:
    # Drake would refuse these deep inside the diagram's build (a negative friction), or run nonsense
    for name, (low, inclusive) in _PHYSICS_BOUNDS.items():
        value = getattr(plant, name, None)
        if value is None:
            continue
        if not (value >= low if inclusive else value > low):
            raise ScenarioError(f"key 'plant.{name}' = {value!r} must be {'>=' if inclusive else '>'} {low:g}")


def _resolve(base: Path, path: str) -> Path:
    p = Path(path).expanduser()
    return p if p.is_absolute() else base / p


def _gait_params(raw: Any, base: Path) -> GaitParams:
    if raw is None:
        return GaitParams()
    if isinstance(raw, str):
        path = _resolve(base, raw)
        if not path.is_file():
            raise ScenarioError(f"key 'params': parameter file '{path}' does not exist")
        try:
            return GaitParams.load(path)
        except ParameterError as exc:
            raise ScenarioError(f"key 'params' (file '{path}'): {exc}") from None
        except (yaml.YAMLError, json.JSONDecodeError) as exc:
            raise ScenarioError(f"key 'params': parameter file '{path}' is not valid YAML/JSON "
                                f"({yaml_error_line(exc)})") from None
        except UnicodeDecodeError:
            raise ScenarioError(f"key 'params': parameter file '{path}' is not a text file") from None
    if isinstance(raw, Mapping):
        try:
            return GaitParams.from_dict(raw)
        except ParameterError as exc:
            raise ScenarioError(f"key 'params.{exc.name}': {exc}") from None
    raise ScenarioError(f"key 'params' = {raw!r} must be a mapping of GaitParams fields or a params file path")


def _profile(spec: str, duration: float | None, base: Path, params: GaitParams) -> SpeedProfile:
    if spec.startswith("csv:"):
        path = _resolve(base, spec[4:])
        if not path.is_file():
            raise ScenarioError(f"key 'profile': speed profile CSV '{path}' does not exist")
        spec = f"csv:{path}"
    try:
        return parse_profile(spec, duration, params.body_length, max_speed=params.max_speed,
                             sample_period=params.sample_period)
    except ProfileError as exc:
        raise ScenarioError(f"key 'profile': {exc}") from None


def _command_columns(spec: str, base: Path) -> dict:
    """The :data:`COMMANDS` columns of a ``csv:`` profile (beside ``t`` and ``speed``, which
    core.profiles.load_csv has checked): name -> (times, values), each value a finite number."""
    if not spec.startswith("csv:"):
        return {}
    path = _resolve(base, spec[4:])
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    names = [n for n in COMMANDS if n in (rows[0] if rows else {})]
    out = {}
    for name in names:
        t, v = [], []
        for line, row in enumerate(rows, start=2):
            raw = row[name]
            try:
                value = float(raw)
            except (TypeError, ValueError):
                value = math.nan
            if not math.isfinite(value):
                raise ScenarioError(f"key 'profile': speed profile CSV '{path}' line {line}: {name} = {raw!r} must be a "
                                    f"finite number ({COMMANDS[name]})")
            t.append(float(row["t"]))
            v.append(value)
        out[name] = (tuple(t), tuple(v))
    return out


def _check_robot_and_commands(scenario: Scenario, commands: Mapping, params: GaitParams) -> None:
    """The 3-D stack's combinations: ``!Stack3d`` with a 3-D robot on the free base, a 3-D robot only under
    ``!Stack3d``, and the yaw-rate and lateral-speed commands (keys or CSV columns) only to ``!Stack3d``."""
    controller = scenario.controller
    tag = f"!{type(controller).__name__}"
    stack3d = isinstance(controller, Stack3d)
    if stack3d and scenario.robot not in ROBOTS_3D:
        raise ScenarioError(f"key 'robot' = {scenario.robot!r} must be one of {', '.join(ROBOTS_3D)} under controller "
                            "!Stack3d (the 3-D stack drives the ab/adduction joints too)")
    if scenario.robot in ROBOTS_3D and not stack3d:
        raise ScenarioError(f"key 'robot' = {scenario.robot!r} (16 joints, with ab/adduction) runs only under controller "
                            f"!Stack3d, not {tag} (the planar controllers drive the 12 sagittal joints)")
    if stack3d and scenario.plant.base != "free":
        raise ScenarioError(f"key 'plant.base' = {scenario.plant.base!r} must be 'free' under controller !Stack3d "
                            "(the 3-D robot's trunk floats in 6 dof)")
    for name, unit in COMMANDS.items():
        value = getattr(scenario, name)
        if value != 0.0 and not stack3d:
            raise ScenarioError(f"key '{name}' = {value!r} {unit} needs controller !Stack3d, not {tag} (only the 3-D "
                                f"stack has a {name} input)")
        if name in commands and not stack3d:
            raise ScenarioError(f"key 'profile': the CSV's '{name}' column needs controller !Stack3d, not {tag} (only "
                                f"the 3-D stack has a {name} input)")
        if name in commands and value != 0.0:
            raise ScenarioError(f"key '{name}' = {value!r} {unit} and the profile CSV's '{name}' column both set the "
                                "command: give one of them")
    if abs(scenario.lateral_speed) > params.max_speed:
        raise ScenarioError(f"key 'lateral_speed' = {scenario.lateral_speed!r} m/s must be within +-max_speed = "
                            f"{params.max_speed:g} m/s (the parameters' max_speed)")
    if "lateral_speed" in commands and np.max(np.abs(commands["lateral_speed"][1])) > params.max_speed:
        raise ScenarioError(f"key 'profile': the CSV's 'lateral_speed' column reaches "
                            f"{np.max(np.abs(commands['lateral_speed'][1])):g} m/s: it must stay within +-max_speed = "
                            f"{params.max_speed:g} m/s (the parameters' max_speed)")


def _source(where: "str | Mapping[str, str]", dotted: str) -> str:
    return where.get(dotted, "override") if isinstance(where, Mapping) else where


def apply_overrides(raw: Mapping[str, Any], overrides: Mapping[str, Any],
                    where: "str | Mapping[str, str]" = "override") -> dict:
    """``raw`` (a scenario file's mapping) with each dotted scenario path of ``overrides`` set.

    Keys are paths into :class:`Scenario`: ``profile``, ``duration``, ``plant.friction``,
    ``params.max_speed`` (below a field that is no dataclass, such as the inline ``params`` mapping,
    sub-keys are set as given and checked by that field's own validation; a params *file* is
    replaced only whole, by ``params``). Into the tagged ``controller`` a path follows the type the
    file's tag names (the first choice, ``PlantPd``, when it names none): ``controller.kp``,
    ``controller.gains.kz``, ``controller.bands.0.gains.kz`` (a list entry by its index, which must
    exist). The tag itself changes only with the whole value: ``controller`` set to
    ``{_tag: "!WholeBody", ...}``. Values are taken as given (YAML scalars from the command line are
    parsed by the caller). The result is validated like the file itself by :func:`parse_scenario`; a
    path that names no scenario field fails here with the path and the known keys, ``where`` naming the
    source (one name for all, or per dotted path: ``{"profile": "--profile", "plant.friction": "--set"}``).
    """
    out = copy.deepcopy(dict(raw))
    for dotted, value in overrides.items():
        where_from = _source(where, dotted)
        parts = str(dotted).split(".")
        if not all(parts):
            raise ScenarioError(f"{where_from} '{dotted}': empty key in the path")
        schema: Any = Scenario
        node: Any = out
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            here = ".".join(parts[:i + 1])
            if isinstance(node, list):
                # a list of dataclasses (a controller's bands): an existing entry by its index
                if not (part.isdigit() and int(part) < len(node)):
                    raise ScenarioError(f"{where_from} '{dotted}': '{part}' is not an index of "
                                        f"'{'.'.join(parts[:i])}' (it has {len(node)} entries: 0 to {len(node) - 1})")
                index = int(part)
                if last:
                    node[index] = value
                    break
                if not isinstance(node[index], Mapping):
                    raise ScenarioError(f"{where_from} '{dotted}': '{here}' is {node[index]!r}, not a mapping")
                node[index] = dict(node[index])
                node = node[index]
                continue
            if schema is not None:
                names = [f.name for f in dataclasses.fields(schema)]
                if part not in names:
                    prefix = ".".join(parts[:i])
                    raise ScenarioError(f"{where_from} '{dotted}': " + unknown_key(here, part, prefix, names))
                hint = typing.get_type_hints(schema)[part]
                if _is_tagged_union(hint) and not last:
                    child = node.get(part)
                    schema = union_option(here, child if child is not None else {}, hint)
                elif _list_item(hint) is not None and not last:
                    schema = _list_item(hint)
                    if not isinstance(node.get(part), list):
                        raise ScenarioError(f"{where_from} '{dotted}': '{here}' is not given as a list in the file "
                                            "(set it whole instead)")
                    node[part] = list(node[part])
                    node = node[part]
                    continue
                else:
                    schema = hint if dataclasses.is_dataclass(hint) else None
            if last:
                node[part] = value
            else:
                child = node.get(part)
                if child is None:
                    child = {}
                elif not isinstance(child, Mapping):
                    raise ScenarioError(f"{where_from} '{dotted}': '{here}' is {child!r}, not a mapping "
                                        "(set it whole instead)")
                node[part] = dict(child)
                node = node[part]
    return out


def check_override_path(dotted: str, scenario: Path, where: str) -> None:
    """Raise ScenarioError when ``dotted`` names no key of the scenario file ``scenario`` (its tagged
    ``controller`` read as the file tags it); the value is left to :func:`load_scenario`."""
    try:
        raw = yaml_load_scenario(Path(scenario).read_text()) or {}
    except (OSError, yaml.YAMLError):
        raw = {}  # (load_scenario names what is wrong with the file itself)
    apply_overrides(raw if isinstance(raw, Mapping) else {}, {dotted: None}, where=where)


def parse_scenario(text: str, path: Path, overrides: Mapping[str, Any] | None = None,
                   where: "str | Mapping[str, str]" = "override") -> LoadedScenario:
    """Validate and resolve scenario YAML ``text`` (``path`` names it and anchors relative paths), with
    ``overrides`` (dotted scenario paths, :func:`apply_overrides`) applied before validation."""
    path = Path(path)
    base = path.resolve().parent
    try:
        raw = yaml_load_scenario(text)  # 1e9 is a number, as people write it; !Tag {...} a tagged mapping
    except yaml.YAMLError as exc:
        raise ScenarioError(f"scenario '{path}' is not valid YAML ({yaml_error_line(exc)})") from None
    raw = {} if raw is None else raw
    try:
        if overrides:
            if not isinstance(raw, Mapping):
                raise ScenarioError(f"the scenario must be a mapping of keys to values, not {raw!r}")
            raw = apply_overrides(raw, overrides, where)
        _check_mapping("", raw, Scenario)
        params_raw = raw.pop("params", None)
        scenario = yaml_load_typed(schema=Scenario, data=yaml.safe_dump(raw))
        scenario.params = params_raw
        if scenario.generator not in GENERATORS:
            raise ScenarioError(f"key 'generator' = {scenario.generator!r} must be one of {', '.join(GENERATORS)}")
        if scenario.generator_update not in UPDATE_KINDS:
            raise ScenarioError(f"key 'generator_update' = {scenario.generator_update!r} must be one of "
                                f"{', '.join(UPDATE_KINDS)}")
        if scenario.generator == "fmu" and scenario.generator_update != "unrestricted":
            raise ScenarioError("key 'generator_update' applies to generator 'python' only")
        if scenario.duration is not None and not scenario.duration > 0.0:
            raise ScenarioError(f"key 'duration' = {scenario.duration!r} must be > 0 s (or null)")
        if not scenario.log_period > 0.0:
            raise ScenarioError(f"key 'log_period' = {scenario.log_period!r} must be > 0 s")
        if not scenario.meshcat.frames_per_second > 0.0:
            raise ScenarioError(f"key 'meshcat.frames_per_second' = {scenario.meshcat.frames_per_second!r} must be > 0")
        try:
            scenario.plant.validate()
        except ValueError as exc:
            # "PlantConfig.friction = ..." -> "key 'plant.friction' = ...": the key as the file writes it
            m = re.match(r"PlantConfig\.(\w+) (.*)", str(exc))
            raise ScenarioError(f"key 'plant.{m[1]}' {m[2]}" if m else f"key 'plant': {exc}") from None
        try:
            validate_controller(scenario.controller, scenario.plant)
        except ValueError as exc:
            # "controller.gains.kz = ..." -> "key 'controller.gains.kz' = ...", as for the plant's keys
            m = re.match(r"(controller[\w.\[\]]*) (.*)", str(exc))
            p = re.match(r"PlantConfig\.(\w+) (.*)", str(exc))
            raise ScenarioError(f"key '{m[1]}' {m[2]}" if m else f"key 'plant.{p[1]}' {p[2]}" if p
                                else f"key 'controller': {exc}") from None
        if scenario.robot not in ROBOTS and scenario.robot not in ROBOTS_3D:
            raise ScenarioError(f"key 'robot' = {scenario.robot!r} must be one of {', '.join([*ROBOTS, *ROBOTS_3D])}")
        try:
            scenario.push.validate()
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        _check_physics(scenario.plant)
        gait_params = _gait_params(params_raw, base)
        if scenario.duration is not None:
            try:
                check_length(scenario.duration, gait_params.sample_period, "key 'duration'")
            except ProfileError as exc:
                raise ScenarioError(str(exc)) from None
        profile = _profile(scenario.profile, scenario.duration, base, gait_params)
        commands = _command_columns(scenario.profile, base)
        _check_robot_and_commands(scenario, commands, gait_params)
        fmu_path = None
        if scenario.generator == "fmu":
            fmu_path = _fmu_path(scenario.fmu, base)
        elif scenario.fmu:
            raise ScenarioError("key 'fmu' is set but key 'generator' is not 'fmu'")
    except ScenarioError as exc:
        msg = str(exc)
        for dotted in overrides or ():
            # a value that came from the command line says so where the message names its key
            msg = msg.replace(f"key '{dotted}'", f"key '{dotted}' (from {_source(where, dotted)})", 1)
        raise ScenarioError(f"scenario '{path}': {msg}") from None
    duration = scenario.duration if scenario.duration is not None else profile.duration
    return LoadedScenario(path=path, name=path.stem, scenario=scenario, gait_params=gait_params, profile=profile,
                          duration=float(duration), fmu_path=fmu_path, commands=commands)


def _fmu_path(spec: str, base: Path) -> Path:
    if spec:
        path = _resolve(base, spec)
    else:
        from .systems.fmu_generator import default_fmu_path

        path = default_fmu_path()  # the FMU of the current C sources, built into the user cache once
    if not path.is_file():
        raise ScenarioError(f"key 'fmu': FMU '{path}' does not exist (build it with `drake-gait build-fmu`)")
    return path


def load_scenario(path: str | Path, overrides: Mapping[str, Any] | None = None,
                  where: "str | Mapping[str, str]" = "override") -> LoadedScenario:
    """Read, validate and resolve a scenario file, with ``overrides`` (dotted scenario paths such as
    ``plant.friction``; :func:`apply_overrides`) applied before validation."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file '{path}' does not exist")
    return parse_scenario(path.read_text(), path, overrides, where)
