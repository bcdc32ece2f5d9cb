"""Parameters (one source of truth), profiles, CLI of the core, and the lint rule."""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from drake_gait.cli import main
from drake_gait.core import GaitParams, ParameterError, from_flat, parameter_specs
from drake_gait.core.export import trajectory_columns
from drake_gait.core.profiles import ProfileError, paper_ramp, parse_profile

ROOT = Path(__file__).resolve().parents[1]


def test_defaults_are_the_papers():
    p = GaitParams()
    assert (p.q_front, p.q_hind, p.sensitivity, p.swing_time, p.body_length, p.sample_period) == (0.0, 0.3, 6.0, 0.34,
                                                                                                  0.6, 0.001)
    assert p.characteristic_speeds_bl[0] == 1.98 and p.characteristic_speeds_bl[1] == 4.48  # Table 1
    assert p.characteristic_speeds()[1] == pytest.approx(2.688)
    assert p.basis["hock"].scaled_offset == 0.35 and p.basis["elbow"].phase2 == 2.9


def test_stance_stride_is_the_least_squares_fit_to_table_1():
    # d = L / (L + T_sw v) for Table 1's three front duty factors
    v = np.array([1.19, 2.69, 4.34])
    d = np.array([0.63, 0.41, 0.31])
    grid = np.linspace(0.5, 0.8, 30001)
    sse = ((grid[:, None] / (grid[:, None] + 0.34 * v) - d) ** 2).sum(axis=1)
    assert GaitParams().stance_stride == pytest.approx(grid[np.argmin(sse)], abs=0.005)


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_save_load_round_trip(tmp_path, suffix):
    p = GaitParams(q_hind=0.25, circular_blend=True, transition_ratio=0.1)
    path = tmp_path / f"p{suffix}"
    p.save(path)
    assert GaitParams.load(path) == p
    if suffix == ".json":
        json.loads(path.read_text())
    else:
        yaml.safe_load(path.read_text())


def test_partial_file_keeps_defaults(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("sensitivity: 4.0\nbasis:\n  knee: {a1: 0.2}\nfootfall_offsets:\n  trot: [0, 0.5, 0.5, 0.05]\n")
    p = GaitParams.load(path)
    assert p.sensitivity == 4.0 and p.basis["knee"].a1 == 0.2 and p.basis["knee"].a2 == 0.1
    assert p.footfall_offsets["trot"][3] == 0.05 and p.footfall_offsets["walk"] == GaitParams().footfall_offsets["walk"]


def test_flat_specs_round_trip_and_metadata():
    specs = parameter_specs()
    names = [s.name for s in specs]
    assert len(names) == len(set(names)) == 36 + 2 + 20 + 5 + 10
    assert all(s.variability in ("fixed", "tunable") for s in specs)
    assert {s.name for s in specs if s.variability == "tunable"} == {"q_front", "q_hind", "speed_filter_time_constant"}
    units = {s.name: s.unit for s in specs}
    assert units["swing_time"] == "s" and units["basis_knee_a1"] == "rad" and units["q_hind"] == "s/m"
    p = GaitParams(q_hind=0.2, smooth_kernel=True)
    assert from_flat({s.name: s.value for s in parameter_specs(p)}) == p
    assert from_flat({"footfall_offset_canter_rh": 0.1}).footfall_offsets["canter"] == (0.0, 0.7, 0.3, 0.1)


INVALID = [
    (dict(characteristic_speeds_bl=(1.98, 4.48, 4.0, 6.31, 7.23)), "characteristic_speed_canter", "strictly increasing"),
    (dict(characteristic_speeds_bl=(0.0, 4.48, 5.4, 6.31, 7.23)), "characteristic_speed_walk", "> 0"),
    (dict(transition_ratio=0.5), "transition_ratio", "0 <= r < 0.5"),
    (dict(transition_ratio=-0.1), "transition_ratio", "0 <= r < 0.5"),
    (dict(sensitivity=0.0), "sensitivity", "> 0"),
    (dict(swing_time=-0.34), "swing_time", "> 0"),
    (dict(stance_stride=0.0), "stance_stride", "> 0"),
    (dict(body_length=0.0), "body_length", "> 0"),
    (dict(sample_period=0.0), "sample_period", "0 < T"),
    (dict(max_speed=-1.0), "max_speed", "> 0"),
    (dict(speed_filter_time_constant=-0.1), "speed_filter_time_constant", ">= 0"),
    (dict(q_hind=-0.5), "q_hind", "positive up to max_speed"),
    (dict(sensitivity=math.nan), "sensitivity", "finite"),
    (dict(swing_time=math.inf), "swing_time", "finite"),
    (dict(footfall_offsets={**GaitParams().footfall_offsets, "trot": (0.0, 0.5, 1.0, 0.0)}),
     "footfall_offset_trot_rf", "[0, 1)"),
    (dict(footfall_offsets={**GaitParams().footfall_offsets, "walk": (0.0, -0.25, 0.5, 0.25)}),
     "footfall_offset_walk_lh", "[0, 1)"),
    (dict(circular_blend=True, footfall_offsets={**GaitParams().footfall_offsets, "trot": (0.0, 0.5, 0.5, 0.72)}),
     "footfall_offset_trot_rh", "within 0.05 of half a cycle from footfall_offset_walk_rh = 0.25"),
]


@pytest.mark.parametrize("changes,field,rule", INVALID, ids=[i[1] + "-" + str(n) for n, i in enumerate(INVALID)])
def test_invalid_parameters_name_field_value_and_rule(changes, field, rule):
    with pytest.raises(ParameterError) as err:
        GaitParams(**changes)
    assert err.value.name == field
    msg = str(err.value)
    assert f"'{field}'" in msg and rule in msg


def test_invalid_file_contents(tmp_path):
    path = tmp_path / "bad.yaml"
    for text, needle in [("sensitivty: 6\n", "unknown parameter"), ("sensitivity: fast\n", "must be a number"),
                         ("circular_blend: 1\n", "true or false"), ("basis: {tail: {a1: 1}}\n", "unknown joint"),
                         ("characteristic_speeds_bl: [1, 2]\n", "list of 5"), ("swing_time: .nan\n", "finite")]:
        path.write_text(text)
        with pytest.raises(ParameterError, match=needle):
            GaitParams.load(path)


def test_profiles():
    t, v = paper_ramp().sample(0.001)
    assert v[0] == 0.0 and v[-1] == pytest.approx(4.5) and np.all(np.diff(v) >= 0)
    assert np.abs(np.diff(v, 2)).max() < 1e-6  # smooth
    assert parse_profile("constant:1.5")(2.0) == 1.5
    s = parse_profile("step:1:2:0.5")
    assert s(0.4) == 1 and s(0.5) == 2 and s.duration == 1.0
    r = parse_profile("ramp:0:3:2")
    assert r(1.0) == pytest.approx(1.5) and r(5.0) == 3.0
    assert parse_profile("paper-ramp", duration=10.0).duration == 10.0
    for bad, needle in [("walk:1", "unknown profile"), ("constant:a", "not all numbers"), ("step:1:2", "takes 3"),
                        ("ramp:0:1:0", "must be > 0"), ("csv:/nonexistent.csv", "does not exist"),
                        ("constant:nan", "finite")]:
        with pytest.raises(ProfileError, match=needle):
            parse_profile(bad)


def test_csv_profile(tmp_path):
    path = tmp_path / "v.csv"
    path.write_text("t,speed\n0,0\n1,2\n2,2\n")
    prof = parse_profile(f"csv:{path}")
    assert prof(0.5) == pytest.approx(1.0) and prof.duration == 2.0
    path.write_text("time,v\n0,0\n")
    with pytest.raises(ProfileError, match="columns 't' and 'speed'"):
        parse_profile(f"csv:{path}")


def test_cli_params(capsys):
    assert main(["params", "--format", "json"]) == 0
    assert GaitParams.from_dict(json.loads(capsys.readouterr().out)) == GaitParams()
    assert main(["params"]) == 0
    assert GaitParams.from_dict(yaml.safe_load(capsys.readouterr().out)) == GaitParams()


def test_cli_trajectory_csv(tmp_path):
    out = tmp_path / "traj.csv"
    assert main(["trajectory", "--profile", "paper-ramp", "--duration", "2", "--csv", str(out)]) == 0
    with out.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == trajectory_columns()
    assert len(rows) == 2002
    header = rows[0]
    for col in ("q_lf_shoulder", "qdot_rh_hock", "phi_lh", "stance_rf", "offset_rh", "likelihood_transverse_gallop",
                "t_cycle", "duty"):
        assert col in header
    assert rows[1][header.index("stance_lf")] == "1"


def test_cli_errors_are_clear(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("transition_ratio: 0.7\n")
    assert main(["trajectory", "--params", str(bad), "--csv", str(tmp_path / "x.csv")]) == 2
    assert "transition_ratio" in capsys.readouterr().err
    assert main(["trajectory", "--profile", "step:1", "--csv", str(tmp_path / "x.csv")]) == 2
    assert "takes 3" in capsys.readouterr().err


def test_console_script_runs():
    res = subprocess.run([sys.executable, "-m", "drake_gait.cli", "params", "--format", "json"], capture_output=True,
                         text=True, check=True)
    assert json.loads(res.stdout)["swing_time"] == 0.34


def test_core_imports_no_drake():
    code = "import sys, drake_gait.core, drake_gait.joint_map; assert 'pydrake' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_lint_is_clean():
    res = subprocess.run([sys.executable, "-m", "ruff", "check", str(ROOT)], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stdout + res.stderr


def test_params_file_reads_1e9_as_a_number_and_names_text(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("max_speed: 1e9\nswing_time: 3.4E-1\n")
    p = GaitParams.load(path)
    assert p.max_speed == 1e9 and p.swing_time == 0.34
    # a quoted number stays text, and the message says so
    with pytest.raises(ParameterError, match=r"'max_speed' = '1e9' is invalid: must be a number, not text \(it was read as text"):
        GaitParams.from_dict({"max_speed": "1e9"})


@pytest.mark.parametrize("data, name, rule", [
    ({"footfall_offsets": {"walk": [0.0, 0.75, 0.5, 1.25]}}, "footfall_offsets.walk[3]", r"\[0, 1\)"),
    ({"characteristic_speeds_bl": [1.98, 4.48, 4.0, 6.31, 7.23]}, "characteristic_speeds_bl[2]",
     r"greater than characteristic_speeds_bl\[1\] = 4.48"),
    ({"circular_blend": True, "footfall_offsets": {"trot": [0.0, 0.5, 0.5, 0.74]}}, "footfall_offsets.trot[3]",
     r"from footfall_offsets.walk\[3\] = 0.25"),
])
def test_mapping_errors_name_values_as_the_file_writes_them(tmp_path, data, name, rule):
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ParameterError, match=rule) as exc:
        GaitParams.load(path)
    assert exc.value.name == name and f"'{name}'" in str(exc.value)
    # the flat names (the FMU's) keep their own: from_flat reports footfall_offset_walk_rh
    with pytest.raises(ParameterError) as flat:
        from_flat({"footfall_offset_walk_rh": 1.25})
    assert flat.value.name == "footfall_offset_walk_rh"


def test_profiles_out_of_range_are_errors(tmp_path):
    for spec, needle in [("constant:-1", r"speed V = -1 m/s must be >= 0"),
                         ("constant:100", r"speed V = 100 m/s must be <= max_speed = 6 m/s"),
                         ("step:1:2:-1", r"step time T = -1 s must be >= 0"),
                         ("ramp:0:7:2", r"speed V1 = 7 m/s must be <= max_speed")]:
        with pytest.raises(ProfileError, match=needle):
            parse_profile(spec, max_speed=6.0)
    with pytest.raises(ProfileError, match=r"1e\+12 samples at the 0.001 s sample period: at most 2,000,000"):
        parse_profile("constant:1", 1e9, max_speed=6.0, sample_period=0.001)
    with pytest.raises(ProfileError, match=r"at most 2,000,000"):  # the guard of every sampling
        parse_profile("constant:1", 1e9).sample(0.001)
    path = tmp_path / "v.csv"
    path.write_text("t,speed\n0,0\n1,-2\n")
    with pytest.raises(ProfileError, match=r"v.csv' line 3: speed = -2 m/s must be >= 0"):
        parse_profile(f"csv:{path}", max_speed=6.0)
    path.write_text("t,speed\n0,0\n1,7\n")
    with pytest.raises(ProfileError, match=r"line 3: speed = 7 m/s must be <= max_speed = 6"):
        parse_profile(f"csv:{path}", max_speed=6.0)
    path.write_text("t,speed\n-1,0\n1,1\n")
    with pytest.raises(ProfileError, match=r"line 2: t = -1.0 s must be >= 0"):
        parse_profile(f"csv:{path}")
