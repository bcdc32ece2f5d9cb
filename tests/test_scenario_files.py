"""Scenario files: the shipped ones load, and every kind of mistake is reported by key or path."""

from pathlib import Path

import pytest

from drake_gait.closed_loop import PlantConfig
from drake_gait.controllers import PlantPd, WholeBody
from drake_gait.core.params import GaitParams
from drake_gait.core.profiles import Constant, SmoothRamp, Step, Tabulated
from drake_gait.scenario import ScenarioError, load_scenario, parse_scenario

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"
EXPECTED = {"paper_ramp", "walk", "trot", "gallop", "speed_step", "free_base", "walk_fmu"}


#: a tagged controller with nested groups and a list of speed bands (the torque mode's layout, its values made up)
WHOLE_BODY_BANDS = """profile: paper-ramp
plant: {base: planar}
controller: !WholeBody
  gains: {kz: 3000.0, height: 0.45}
  joints: {kp_swing: 4000.0, plan: 0.5}
  bands:
  - start: 2.8
    full: 3.2
    gains: {sweep: 0.22, kz: 1800.0}
    joints: {kp_swing: 4100.0}
"""


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_shipped_scenario_loads():
    names = {p.stem for p in DIAGRAMS.glob("*.yaml")}
    assert EXPECTED <= names
    loaded = {n: load_scenario(DIAGRAMS / f"{n}.yaml") for n in names}
    ramp = loaded["paper_ramp"]
    assert isinstance(ramp.profile, SmoothRamp) and ramp.profile.v_top == pytest.approx(7.5 * 0.6)
    assert ramp.duration == ramp.profile.duration and ramp.scenario.plant.base == "planar"
    for name, speed in (("walk", 1.19), ("trot", 2.69), ("gallop", 4.34)):
        assert isinstance(loaded[name].profile, Constant) and loaded[name].profile.speed == speed
    step = loaded["speed_step"]
    assert isinstance(step.profile, Step) and step.profile.v1 > step.profile.v0
    assert step.gait_params.speed_filter_time_constant > 0.0
    free = loaded["free_base"]
    assert free.scenario.plant.base == "free" and isinstance(free.profile, SmoothRamp)
    fmu = loaded["walk_fmu"]
    assert fmu.scenario.generator == "fmu" and fmu.fmu_path.is_file() and fmu.profile == loaded["walk"].profile
    for name, s in loaded.items():
        assert s.scenario.generator == ("fmu" if name == "walk_fmu" else "python") and s.duration > 0.0


def test_defaults_and_typed_fields(tmp_path):
    s = load_scenario(_write(tmp_path, "profile: constant:2.0\nduration: 3\nplant: {time_step: 0.0005}\n"))
    assert s.name == "s" and s.duration == 3.0 and isinstance(s.duration, float)
    assert isinstance(s.scenario.plant, PlantConfig) and s.scenario.plant.time_step == 0.0005
    assert s.scenario.plant.friction == PlantConfig().friction  # unspecified fields keep their defaults
    assert s.scenario.controller == PlantPd() and s.scenario.robot == "table3"  # eq 27's PD on Table 3's robot
    assert s.gait_params == GaitParams()
    empty = load_scenario(_write(tmp_path, "", "empty.yaml"))
    assert isinstance(empty.profile, SmoothRamp) and empty.duration == 20.0


def test_params_as_mapping_or_file(tmp_path):
    s = parse_scenario("params: {q_hind: 0.2, basis: {hip: {a1: 0.3}}}\n", tmp_path / "a.yaml")
    assert s.gait_params.q_hind == 0.2 and s.gait_params.basis["hip"].a1 == 0.3
    GaitParams(swing_time=0.3).save(tmp_path / "p.json")
    (tmp_path / "sub").mkdir()
    # relative paths are relative to the scenario file's folder
    s = parse_scenario("params: ../p.json\n", tmp_path / "sub" / "b.yaml")
    assert s.gait_params.swing_time == 0.3


def test_csv_profile_relative_to_the_scenario(tmp_path):
    (tmp_path / "v.csv").write_text("t,speed\n0,0.5\n2,1.5\n")
    s = load_scenario(_write(tmp_path, "profile: csv:v.csv\n"))
    assert isinstance(s.profile, Tabulated) and s.profile.speeds == (0.5, 1.5) and s.duration == 2.0


@pytest.mark.parametrize("text, message", [
    ("profil: paper-ramp\n", r"unknown key 'profil' \(did you mean profile\? \d+ keys; `drake-gait run --help-keys`"),
    ("plant: {base: planar, tim_step: 0.001}\n", r"unknown key 'plant.tim_step' \(did you mean time_step\? 13 keys in plant"),
    # no close match among few keys: every key
    ("meshcat: {colour: red}\n", r"unknown key 'meshcat.colour' \(known in meshcat: record, frames_per_second\)"),
    # the stance gains have some thirty keys: the closest matches and where to see them all, on one short line
    ("controller: !WholeBody {gains: {hieght: 0.4}}\n",
     r"unknown key 'controller.gains.hieght' \(did you mean height\? \d+ keys in controller.gains; `drake-gait run "
     r"--help-keys` lists"),
    # a key of another choice than the tag names
    ("controller: !PlantPd {gains: {height: 0.4}}\n", r"unknown key 'controller.gains' \(known in controller: kp, kd\)"),
    ("controller: {kp: 1000, joints: {}}\n", r"unknown key 'controller.joints' \(known in controller: kp, kd\)"),
    ("controller: !WholeBody {bands: [{start: 2.0, gains: {kz: 1.0, kzz: 2.0}}]}\n",
     r"unknown key 'controller.bands\[0\].gains.kzz'"),
    ("meshcat: {recrd: true}\n", r"unknown key 'meshcat.recrd'"),
    ("fall: {max_pitch: 1}\n", r"unknown key 'fall.max_pitch'"),
    ("params: {q_hnd: 0.2}\n", r"key 'params.q_hnd'.*unknown parameter"),
    ("params: {basis: {hip: {a7: 0.2}}}\n", r"key 'params.basis.hip.a7'"),
])
def test_unknown_keys_are_named(tmp_path, text, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(_write(tmp_path, text))


@pytest.mark.parametrize("text, message", [
    ("duration: ten\n", r"key 'duration' = 'ten' must be a number"),
    ("duration: .inf\n", r"key 'duration' = inf must be finite"),
    ("duration: -1\n", r"key 'duration' = -1.0 must be > 0 s"),
    ("profile: 3\n", r"key 'profile' = 3 must be a str"),
    ("plant: {time_step: fast}\n", r"key 'plant.time_step' = 'fast' must be a number"),
    ("plant: [1, 2]\n", r"key 'plant' must be a mapping"),
    ("plant: {base: flying}\n", r"key 'plant.base' = 'flying' must be 'planar' or 'free'"),
    ("meshcat: {record: 1}\n", r"key 'meshcat.record' = 1 must be a bool"),
    ("controller: !WholeBody {bands: [{gains: {kz: fast}}]}\n", r"key 'controller.bands\[0\].gains.kz' = 'fast' must be a number"),
    ("controller: !WholeBody {bands: {gains: {}}}\n", r"key 'controller.bands' = \{'gains': \{\}\} must be a list"),
    ("controller: !WholeBody {bands: [{}, {}]}\n", r"key 'controller.bands' has 2 entries; the layer blends its gains into one band"),
    ("controller: !WholeBody {bands: [{start: 3.0, full: 2.0}]}\n",
     r"key 'controller.bands\[0\].full' = 2.0 must be > controller.bands\[0\].start = 3.0 \(m/s\)"),
    ("controller: !StanceLayer {bands: [{gains: {pitch: 0.5}}]}\n",
     r"key 'controller.bands\[0\].gains.pitch' = 0.5 must be within \+-0.3 rad"),
    ("controller: !WholeBody {bands: [{joints: {plan: 2.0}}]}\n",
     r"key 'controller.bands\[0\].joints.plan' = 2.0 must be in \[0, 1\]"),
    ("controller: !WholeBody {joints: {kd_stance: -2}}\n", r"key 'controller.joints.kd_stance' = -2.0 must be a finite number >= 0"),
    ("controller: !StanceLayer {gains: {kz: -1}}\n", r"key 'controller.gains.kz' = -1.0 must be a finite number >= 0"),
    ("controller: !PlantPd {kp: -1}\n", r"key 'controller.kp' = -1.0 must be >= 0"),
    ("controller: !StanceLayer {pd: {kd: -1}}\n", r"key 'controller.pd.kd' = -1.0 must be >= 0"),
    ("controller: !Torque {kp: 1}\n", r"key 'controller' has tag !Torque but must be one of !PlantPd, !ExplicitPd, "
     r"!PitchBalance, !StanceLayer, !WholeBody"),
    ("controller: whole_body\n", r"key 'controller' = 'whole_body' must be a mapping, tagged with one of !PlantPd"),
    ("controller: !WholeBody [1]\n", r"the tag !WholeBody must tag a mapping"),
    ("plant: {base: free}\ncontroller: !WholeBody {}\n", r"key 'plant.base' = 'free' must be 'planar' under controller !WholeBody"),
    ("robot: spot\n", r"key 'robot' = 'spot' must be one of table3"),
    ("generator: matlab\n", r"key 'generator' = 'matlab' must be one of python, fmu"),
    ("generator_update: eventually\n", r"key 'generator_update' = 'eventually' must be one of unrestricted, discrete"),
    ("generator: fmu\ngenerator_update: discrete\n", r"key 'generator_update' applies to generator 'python' only"),
    ("params: {q_hind: fast}\n", r"key 'params.q_hind'.*must be a number"),
    ("params: 7\n", r"key 'params' = 7 must be a mapping of GaitParams fields or a params file path"),
    ("params: {transition_ratio: 0.7}\n", r"key 'params.transition_ratio'"),
    ("profile: constant:fast\n", r"key 'profile':.*not all numbers"),
    ("profile: warp:9\n", r"key 'profile': profile 'warp:9': unknown profile"),
    ("profile: constant:-1\n", r"key 'profile': profile 'constant:-1': speed V = -1 m/s must be >= 0"),
    ("profile: constant:100\n", r"key 'profile': profile 'constant:100': speed V = 100 m/s must be <= max_speed = 6"),
    ("profile: step:1:2:-1\n", r"step time T = -1 s must be >= 0"),
    ("duration: 1.0e+9\n", r"key 'duration' = 1e\+09 s is 1e\+12 samples .* at most 2,000,000"),
    ("plant: {friction: -0.5}\n", r"key 'plant.friction' = -0.5 must be >= 0"),
    ("plant: {time_step: 0}\n", r"key 'plant.time_step' = 0.0 must be > 0 s"),
    ("- a\n- b\n", r"the scenario must be a mapping"),
    ("duration: [\n", r"is not valid YAML"),
])
def test_wrong_types_and_values_are_named(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError, match=message) as info:
        load_scenario(path)
    assert str(path) in str(info.value)  # every message names the file too


@pytest.mark.parametrize("text, missing", [
    ("params: no_such_params.yaml\n", "no_such_params.yaml"),
    ("profile: csv:no_such_speeds.csv\n", "no_such_speeds.csv"),
    ("generator: fmu\nfmu: no_such_generator.fmu\n", "no_such_generator.fmu"),
])
def test_missing_files_are_named_with_their_path(tmp_path, text, missing):
    with pytest.raises(ScenarioError, match="does not exist") as info:
        load_scenario(_write(tmp_path, text))
    assert str(tmp_path / missing) in str(info.value)


def test_missing_scenario_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"scenario file '.*nowhere.yaml' does not exist"):
        load_scenario(tmp_path / "nowhere.yaml")


def test_fmu_key_without_fmu_generator(tmp_path):
    (tmp_path / "g.fmu").write_text("")
    with pytest.raises(ScenarioError, match="key 'fmu' is set but key 'generator' is not 'fmu'"):
        load_scenario(_write(tmp_path, "fmu: g.fmu\n"))


def test_numbers_written_as_people_write_them(tmp_path):
    # YAML 1.1 (PyYAML) reads 1e9 as the text '1e9'; the scenario reader takes it as the number
    s = load_scenario(_write(tmp_path, "params: {max_speed: 1e9}\nplant: {time_step: 5e-4}\n"))
    assert s.gait_params.max_speed == 1e9 and s.scenario.plant.time_step == 5e-4


def test_help_keys_lists_every_dotted_key():
    from drake_gait.scenario import scenario_keys

    keys = {k: (tp, default) for k, tp, default in scenario_keys()}
    assert keys["plant.friction"] == ("float", 1.0) and keys["profile"] == ("str", "paper-ramp")
    assert "meshcat.record" in keys and "fall.max_pitch" not in keys
    # every choice of the tagged controller, under its tag
    assert keys["controller (!PlantPd).kp"] == ("float", 15000.0)
    assert keys["controller (!WholeBody).gains.kz"] == ("float", 4000.0)
    assert keys["controller (!WholeBody).bands"] == ("list[WholeBodyBand]", "[{start: 2.8, full: 3.2, gains: {sweep: 0.34}}]")
    assert keys["controller (!WholeBody).bands.N.joints.plan"] == ("float | None", None)  # None: the base value


def test_controller_is_a_tagged_union(tmp_path):
    s = load_scenario(_write(tmp_path, "controller: !WholeBody\n  gains: {kz: 3000}\n  joints: {plan: 0.5}\n"
                                       "  bands: [{start: 2.0, full: 2.5, gains: {sweep: 0.3, kz: 1000}, joints: {plan: 0.7}}]\n"))
    c = s.scenario.controller
    assert isinstance(c, WholeBody) and c.gains.kz == 3000.0 and c.joints.plan == 0.5
    band = c.bands[0]
    assert (band.start, band.full, band.gains.sweep, band.gains.kz, band.joints.plan) == (2.0, 2.5, 0.3, 1000.0, 0.7)
    assert band.gains.height is None  # left out: the base value holds in the band
    fast = band.stance(c.gains)
    assert fast.kz == 1000.0 and fast.height == c.gains.height and fast.sweep == c.gains.sweep  # the sweep's own schedule
    assert band.sweep_at(c.gains, 2.25) == pytest.approx((0.42 + 0.3) / 2.0)
    # the default WholeBody keeps the stance layer's default band: the sweep 0.42 -> 0.34 m from 2.8 to 3.2 m/s
    d = load_scenario(_write(tmp_path, "controller: !WholeBody {}\n", "d.yaml")).scenario.controller
    assert [(b.start, b.full, b.gains.sweep, b.stance(d.gains)) for b in d.bands] == [(2.8, 3.2, 0.34, None)]
    none = load_scenario(_write(tmp_path, "controller: !StanceLayer {bands: []}\n", "n.yaml")).scenario.controller
    assert none.bands == []


def test_overrides_reach_into_the_tagged_controller(tmp_path):
    from drake_gait.scenario import apply_overrides

    ramp = _write(tmp_path, WHOLE_BODY_BANDS)
    s = load_scenario(ramp, {"controller.gains.kz": 1234.0, "controller.bands.0.joints.kp_swing": 99.0,
                             "plant.friction": 0.8})
    c = s.scenario.controller
    assert (c.gains.kz, c.bands[0].joints.kp_swing, s.scenario.plant.friction) == (1234.0, 99.0, 0.8)
    # no tag in the file: the first choice (PlantPd), as yaml_load_typed reads it
    assert load_scenario(DIAGRAMS / "walk.yaml", {"controller.kp": 12000.0}).scenario.controller == PlantPd(kp=12000.0)
    # the tag itself: set the whole value
    wb = load_scenario(DIAGRAMS / "walk.yaml", {"controller": {"_tag": "!WholeBody", "joints": {"plan": 0.2}}})
    assert isinstance(wb.scenario.controller, WholeBody) and wb.scenario.controller.joints.plan == 0.2
    with pytest.raises(ScenarioError, match=r"unknown key 'controller.gains' \(known in controller: kp, kd\)"):
        load_scenario(DIAGRAMS / "walk.yaml", {"controller.gains.kz": 1.0})
    with pytest.raises(ScenarioError, match=r"'7' is not an index of 'controller.bands' \(it has 1 entries: 0 to 0\)"):
        apply_overrides({"controller": {"_tag": "!WholeBody", "bands": [{}]}}, {"controller.bands.7.gains.kz": 1.0})
    with pytest.raises(ScenarioError, match=r"'controller.bands' is not given as a list in the file"):
        apply_overrides({"controller": {"_tag": "!WholeBody"}}, {"controller.bands.0.gains.kz": 1.0})


def test_tagged_scenario_round_trips_through_yaml(tmp_path):
    from drake_gait.scenario import yaml_dump_scenario, yaml_load_scenario

    ramp = _write(tmp_path, WHOLE_BODY_BANDS, "wb.yaml")
    raw = yaml_load_scenario(ramp.read_text())
    text = yaml_dump_scenario(raw)
    assert "controller: !WholeBody" in text and "_tag" not in text
    assert load_scenario(_write(tmp_path, text)).scenario == load_scenario(ramp).scenario
