"""``drake-gait run SCENARIO --out DIR`` writes every artefact of the report."""

import dataclasses
import json
from pathlib import Path

import pytest

from drake_gait.cli import main
from drake_gait.report import ARTEFACTS, run_scenario_file

PNG = b"\x89PNG\r\n\x1a\n"


def test_run_command_writes_every_artefact(tmp_path, capsys):
    scenario = tmp_path / "short_walk.yaml"
    scenario.write_text("description: short walk\nprofile: constant:1.19\nduration: 1.2\n"
                        "meshcat: {record: true, frames_per_second: 16}\n")
    out = tmp_path / "report"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(ARTEFACTS)
    for name in ARTEFACTS:
        assert (out / name).stat().st_size > 0, name
    for name in ("speed.png", "joints.png", "footfalls.png", "torque.png", "trunk.png"):
        assert (out / name).read_bytes()[:8] == PNG, name
    svg = (out / "diagram.svg").read_text()
    assert "<svg" in svg and "gait_generator" in svg and "plant" in svg
    assert "digraph" in (out / "diagram.dot").read_text()
    html = (out / "animation.html").read_text()
    # self-contained: the recorded animation is inlined, no server needed
    assert "<html" in html.lower() and "animation" in html.lower() and "localhost:" not in html
    m = json.loads((out / "metrics.json").read_text())
    for key in ("fell", "fall_time", "fall_criterion", "distance_m", "mean_speed_mps", "joint_rms_error_rad",
                "contact_agreement", "peak_torque_nm", "realtime_factor"):
        assert key in m, key
    assert m["simulated_s"] == pytest.approx(1.2) and m["fell"] is False
    sat = m["torque_saturation"]
    assert 0.0 <= sat["overall"] <= 1.0 and set(sat["per_joint"]) == set(m["peak_torque_nm"]["per_joint"])
    assert sat["effort_limit_nm"]["lf_shoulder"] == 250.0 and "units" in m
    # a constant walk command: every sample is in the walk band
    assert m["joint_rms_error_rad"]["per_band"]["walk"] == pytest.approx(m["joint_rms_error_rad"]["overall"])
    header = (out / "logs.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["t_s", "command_mps"] and "torque_lf_shoulder_nm" in header
    assert len((out / "logs.csv").read_text().splitlines()) == m["log_samples"] + 1
    assert set(m["contact_agreement"]["per_foot"]) == {"lf", "lh", "rf", "rh"}
    assert "metrics.json" in (out / "index.html").read_text()
    # a progress line per simulated second, on stderr
    err = capsys.readouterr().err
    assert "t =   1.00 / 1.20 s" in err and "t =   1.20 / 1.20 s" in err
    assert f"wrote {len(ARTEFACTS)} files" in err


def test_a_fall_stops_the_run_and_is_reported(tmp_path):
    # the rotary gallop on this robot falls (its trunk pitches over) a little after 1 s
    scenario = tmp_path / "gallop.yaml"
    scenario.write_text("profile: constant:4.34\nduration: 3.0\nmeshcat: {record: false}\n")
    files = run_scenario_file(scenario, tmp_path / "out", progress=False)
    assert "animation.html" not in files
    m = json.loads(files["metrics.json"].read_text())
    assert m["fell"] is True and 0.0 < m["fall_time"] < 3.0
    assert m["simulated_s"] == pytest.approx(m["fall_time"], abs=0.01)
    assert m["fall_reason"]


def test_run_command_compares_scenarios_side_by_side(tmp_path, capsys):
    paper = tmp_path / "walk.yaml"
    paper.write_text("description: paper walk\nprofile: constant:1.19\nduration: 1.2\nmeshcat: {record: false}\n")
    layer = tmp_path / "walk_layer.yaml"
    layer.write_text("description: walk with the stance layer\nprofile: constant:1.19\nduration: 1.2\n"
                     "meshcat: {record: false}\ncontroller: !WholeBody {}\n")
    out = tmp_path / "report"
    assert main(["run", str(paper), "--compare", str(layer), "--out", str(out), "--quiet"]) == 0
    side = json.loads((out / "comparison.json").read_text())
    assert list(side) == ["walk", "walk_layer"]
    for name, sub in (("walk", out), ("walk_layer", out / "compare" / "walk_layer")):
        m = json.loads((sub / "metrics.json").read_text())  # each column is its own report's numbers
        assert side[name]["contact_agreement"] == pytest.approx(m["contact_agreement"]["overall"])
        assert side[name]["fell"] == m["fell"] and side[name]["distance_m"] == pytest.approx(m["distance_m"])
        walk = side[name]["bands"]["walk"]
        assert walk["table2_order"] == (m["footfalls"]["walk"]["measured_order"]
                                        == m["footfalls"]["walk"]["expected_order"])
        assert side[name]["bands"]["rotary_gallop"] is None  # a walk never reaches it
    html = (out / "comparison.html").read_text()
    assert "compare/walk_layer/index.html" in html and "not reached" in html
    for row in ("joint RMS error (rad)", "speed achieved / commanded", "torque at the effort limit",
                "walk: joint RMS error (rad)"):
        assert row in html, row
    for name, sub in (("walk", out), ("walk_layer", out / "compare" / "walk_layer")):
        m = json.loads((sub / "metrics.json").read_text())
        assert side[name]["joint_rms_error_rad"] == pytest.approx(m["joint_rms_error_rad"]["overall"])
        assert side[name]["torque_saturation"] == pytest.approx(m["torque_saturation"]["overall"])
    assert "comparison.html" in (out / "index.html").read_text()
    # a bad comparison file is refused before anything runs
    bad = tmp_path / "bad.yaml"
    bad.write_text("profile: constant:1\nplant: {bse: free}\n")
    assert main(["run", str(paper), "--compare", str(bad), "--out", str(tmp_path / "out2")]) == 2
    assert not (tmp_path / "out2").exists()
    assert main(["run", str(paper), "--compare", str(paper), "--out", str(tmp_path / "out3")]) == 2
    assert "repeat" in capsys.readouterr().err and not (tmp_path / "out3").exists()


def test_run_command_reports_scenario_errors(tmp_path, capsys):
    scenario = tmp_path / "bad.yaml"
    scenario.write_text("profile: constant:1\nplant: {bse: free}\n")
    assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 2
    assert "unknown key 'plant.bse'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_shipped_scenarios_are_runnable_for_a_moment(tmp_path):
    # every diagrams/*.yaml builds and simulates (briefly: the full runs are `make report`'s job)
    from drake_gait.run import simulate
    from drake_gait.scenario import load_scenario

    for path in sorted((Path(__file__).resolve().parent.parent / "diagrams").glob("*.yaml")):
        loaded = load_scenario(path)
        short = dataclasses.replace(loaded, duration=0.05)
        run = simulate(short, record=False)
        assert run.sim_time == pytest.approx(0.05), path.name
