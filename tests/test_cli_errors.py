"""Every user error of the command line: one line on stderr naming the value, the rule and where it came
from, a non-zero exit, no traceback, nothing left behind; and the checks run before any work."""

import json
import os
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import drake_gait.report as report
from drake_gait.cli import main

ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "drake_gait.cli"]
WALK = "description: short walk\nprofile: constant:1.19\nduration: 0.2\nmeshcat: {record: false}\n"


def _one_error(capsys, code, *needles, rc=2):
    """The command exited ``rc`` with exactly one line on stderr, holding every needle, and no traceback."""
    assert code == rc
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


@pytest.fixture
def walk(tmp_path):
    path = tmp_path / "walk.yaml"
    path.write_text(WALK)
    return path


@pytest.fixture
def no_simulation(monkeypatch):
    """Fails the test if anything simulates (the checks must come first)."""
    calls = []

    def refuse(*args, **kwargs):
        calls.append(args)
        raise AssertionError("simulate() was called")

    monkeypatch.setattr(report, "simulate", refuse)
    return calls


@pytest.fixture
def unwritable(tmp_path):
    """A folder in which nothing can be created: /sys for root (it ignores permission bits), else a
    read-only folder."""
    if os.geteuid() == 0:
        place = Path("/sys")
        try:
            fd, name = tempfile.mkstemp(dir=place)
        except OSError:
            yield place
            return
        os.close(fd)
        os.unlink(name)
        pytest.skip("no unwritable folder on this machine (root, and /sys is writable)")
    place = tmp_path / "read_only"
    place.mkdir()
    place.chmod(stat.S_IRUSR | stat.S_IXUSR)
    yield place
    place.chmod(stat.S_IRWXU)


# ---- output places ------------------------------------------------------------------------------


def test_run_out_unwritable_fails_before_simulating(walk, unwritable, no_simulation, capsys):
    out = unwritable / "report"
    line = _one_error(capsys, main(["run", str(walk), "--out", str(out)]), f"--out '{out}'", "not writable")
    assert "simulating" not in line and not no_simulation and not out.exists()


def test_run_out_is_a_file(walk, tmp_path, no_simulation, capsys):
    out = tmp_path / "report.txt"
    out.write_text("mine")
    _one_error(capsys, main(["run", str(walk), "--out", str(out)]), f"--out '{out}'", "exists and is a file, not a folder")
    assert out.read_text() == "mine" and not no_simulation


def test_run_out_below_a_file(walk, tmp_path, no_simulation, capsys):
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "report"
    _one_error(capsys, main(["run", str(walk), "--out", str(out)]), f"--out '{out}'", "is a file, so the folder cannot be created")
    assert not no_simulation


def test_run_compare_folder_in_the_way(walk, tmp_path, no_simulation, capsys):
    out = tmp_path / "report"
    (out / "compare").mkdir(parents=True)
    (out / "compare" / "walk_stack").write_text("x")
    _one_error(capsys, main(["run", str(walk), "--compare", str(ROOT / "diagrams" / "walk_stack.yaml"),
                             "--out", str(out)]), "exists and is a file, not a folder")
    assert not no_simulation


def test_build_fmu_out_checked_before_building(tmp_path, unwritable, monkeypatch, capsys):
    import drake_gait.fmu_build as fmu_build

    monkeypatch.setattr(fmu_build, "build_fmus", lambda out: pytest.fail("build_fmus() was called"))
    _one_error(capsys, main(["build-fmu", "--out", str(unwritable / "fmu")]), "--out", "not writable")
    (tmp_path / "f").write_text("x")
    _one_error(capsys, main(["build-fmu", "--out", str(tmp_path / "f")]), "exists and is a file")


def test_build_fmu_help_states_its_default_folder(capsys):
    assert main(["build-fmu", "--help"]) == 0
    assert "default: build/fmu" in capsys.readouterr().out


def test_trajectory_csv_checked_before_generating(tmp_path, unwritable, monkeypatch, capsys):
    import drake_gait.core.generator as generator

    monkeypatch.setattr(generator, "generate", lambda *a, **k: pytest.fail("generate() was called"))
    _one_error(capsys, main(["trajectory", "--csv", str(tmp_path)]), f"--csv '{tmp_path}'", "is a folder, not a file")
    csv = unwritable / "traj.csv"
    _one_error(capsys, main(["trajectory", "--csv", str(csv)]), f"--csv '{csv}'", "not writable")


def test_trajectory_creates_the_csv_folder(tmp_path, capsys):
    csv = tmp_path / "new" / "traj.csv"
    assert main(["trajectory", "--profile", "constant:1.0", "--duration", "0.01", "--csv", str(csv), "--quiet"]) == 0
    assert csv.read_text().startswith("t") and capsys.readouterr().err == ""


def test_plot_out_is_a_file(tmp_path, capsys):
    out = tmp_path / "figs"
    out.write_text("x")
    _one_error(capsys, main(["plot", "--out", str(out)]), f"--out '{out}'", "exists and is a file")


# ---- inputs -------------------------------------------------------------------------------------


def test_params_broken_yaml_is_one_line(tmp_path, capsys):
    bad = tmp_path / "broken.yaml"
    bad.write_text("max_speed: 5\nbasis: {hip: [1, 2}\n")
    line = _one_error(capsys, main(["params", "--params", str(bad)]), f"--params '{bad}'", "not valid YAML", "line 2")
    assert len(line) < 200


def test_params_broken_yaml_through_the_console_script(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("a: b: c\n")
    res = subprocess.run([*CLI, "params", "--params", str(bad)], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr and "not valid YAML" in res.stderr


@pytest.mark.parametrize("text, needles", [
    (None, ["file does not exist"]),
    ("footfall_offsets: {walk: [0, 0.75, 0.5, 1.25]}\n", ["'footfall_offsets.walk[3]' = 1.25", "[0, 1)"]),
    ("max_speed: '1e9'\n", ["'max_speed' = '1e9'", "read as text"]),
    ("swing_time: -1\n", ["'swing_time' = -1.0", "must be > 0 s"]),
])
def test_params_file_errors(tmp_path, capsys, text, needles):
    path = tmp_path / "p.yaml"
    if text is not None:
        path.write_text(text)
    _one_error(capsys, main(["params", "--params", str(path)]), f"--params '{path}'", *needles)


def test_params_file_with_1e9(tmp_path, capsys):
    path = tmp_path / "p.yaml"
    path.write_text("max_speed: 1e9\n")
    assert main(["params", "--params", str(path), "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["max_speed"] == 1e9


def _csv(tmp_path, rows):
    path = tmp_path / "speeds.csv"
    path.write_text("t,speed\n" + "".join(f"{t},{v}\n" for t, v in rows))
    return path


@pytest.mark.parametrize("args, needles", [
    (["--profile", "constant:-1"], ["--profile 'constant:-1'", "speed V = -1 m/s must be >= 0"]),
    (["--profile", "constant:100"], ["--profile 'constant:100'", "speed V = 100 m/s must be <= max_speed = 6 m/s"]),
    (["--profile", "step:1:2:-1"], ["--profile 'step:1:2:-1'", "step time T = -1 s must be >= 0"]),
    (["--profile", "ramp:0:9:2"], ["speed V1 = 9 m/s must be <= max_speed"]),
    (["--profile", "warp:3"], ["--profile 'warp:3'", "unknown profile"]),
    (["--profile", "constant:1", "--duration", "1e9"], ["duration = 1e+09 s is 1e+12 samples", "at most 2,000,000"]),
    (["--profile", "constant:1", "--duration", "-2"], ["duration = -2.0 s must be a finite number > 0"]),
    (["--dt", "5"], ["--dt 5", "'sample_period' = 5.0", "0 < T <= 0.1 s"]),
    (["--duration", "abc"], ["argument --duration: invalid float value: 'abc'"]),
])
def test_trajectory_profile_errors(tmp_path, capsys, args, needles):
    csv = tmp_path / "traj.csv"
    _one_error(capsys, main(["trajectory", *args, "--csv", str(csv)]), *needles)
    assert not csv.exists()


@pytest.mark.parametrize("rows, needles", [
    ([(0, 0), (1, -2)], ["line 3: speed = -2 m/s must be >= 0"]),
    ([(0, 0), (1, 50)], ["line 3: speed = 50 m/s must be <= max_speed = 6 m/s"]),
    ([(-1, 0), (1, 1)], ["line 2: t = -1.0 s must be >= 0"]),
    ([(0, 0), (0, 1)], ["line 3: t = 0.0 s must be greater than the previous t = 0.0 s"]),
])
def test_csv_profile_errors(tmp_path, capsys, rows, needles):
    speeds = _csv(tmp_path, rows)
    out = tmp_path / "figs"
    _one_error(capsys, main(["plot", "--profile", f"csv:{speeds}", "--out", str(out)]), "--profile", str(speeds),
               *needles)
    assert not out.exists()


# ---- run: overrides -----------------------------------------------------------------------------


@pytest.mark.parametrize("args, needles", [
    (["--profile", "constant:-1"], ["key 'profile' (from --profile)", "speed V = -1 m/s must be >= 0"]),
    (["--profile", "constant:100"], ["key 'profile' (from --profile)", "must be <= max_speed = 6 m/s"]),
    (["--duration", "1e9"], ["key 'duration' (from --duration) = 1e+09 s", "at most 2,000,000"]),
    (["--duration", "0"], ["key 'duration' (from --duration) = 0.0 must be > 0 s"]),
    (["--set", "plant.friction=-1"], ["key 'plant.friction' (from --set) = -1.0 must be >= 0"]),
    (["--set", "plant.friction=slippery"], ["key 'plant.friction' (from --set) = 'slippery' must be a number"]),
    (["--set", "plant.frction=0.8"], ["--set 'plant.frction': unknown key 'plant.frction'", "did you mean friction?",
                                      "drake-gait run --help-keys"]),
    (["--set", "controller.kpp=1"], ["--set 'controller.kpp': unknown key 'controller.kpp'", "did you mean kp?"]),
    (["--set", "controller.gains=1"], ["--set 'controller.gains': unknown key 'controller.gains'",
                                       "(known in controller: kp, kd)"]),
    (["--set", "controller.kp=-1"], ["key 'controller.kp' (from --set) = -1.0 must be >= 0"]),
    (["--set", "plant.friction"], ["--set 'plant.friction': must be KEY=VALUE"]),
    (["--set", "plant.friction=[0.8"], ["--set 'plant.friction=[0.8': the value is not valid YAML"]),
    (["--set", "plant.friction=0.8", "--set", "plant.friction=0.9"], ["key 'plant.friction' is set twice"]),
    (["--set", "profile=constant:1", "--profile", "constant:2"], ["'profile' is already given by --profile"]),
    (["--set", "params.max_speed='1e9'"], ["key 'params.max_speed' (from --set)", "read as text"]),
    (["--params", "/nonexistent/p.yaml"], ["--params '/nonexistent/p.yaml': file does not exist"]),
])
def test_run_override_errors(walk, tmp_path, no_simulation, capsys, args, needles):
    out = tmp_path / "report"
    line = _one_error(capsys, main(["run", str(walk), "--out", str(out), *args]), *needles)
    assert len(line.replace(str(walk), "")) < 260, line  # a readable line, not every key of plant
    assert not out.exists() and not no_simulation


def test_run_params_file_errors_name_the_file(walk, tmp_path, no_simulation, capsys):
    params = tmp_path / "p.yaml"
    params.write_text("footfall_offsets: {walk: [0, 0.75, 0.5, 1.25]}\n")
    out = tmp_path / "report"
    _one_error(capsys, main(["run", str(walk), "--out", str(out), "--params", str(params)]),
               "key 'params' (from --params)", str(params), "'footfall_offsets.walk[3]' = 1.25")
    assert not out.exists()


def test_run_overrides_reach_the_simulation(walk, tmp_path, monkeypatch, capsys):
    seen = []

    def fake(loaded, **kwargs):
        seen.append(loaded)
        raise KeyboardInterrupt  # stop here: what was loaded is the point

    monkeypatch.setattr(report, "simulate", fake)
    params = tmp_path / "p.yaml"
    params.write_text("max_speed: 1e9\n")
    speeds = _csv(tmp_path, [(0, 0.5), (2, 1.5)])
    rc = main(["run", str(walk), "--out", str(tmp_path / "r"), "--quiet", "--profile", f"csv:{speeds}",
               "--duration", "1.5", "--params", str(params), "--set", "plant.friction=0.8",
               "--set", "fall.max_abs_pitch=0.6", "--set", "meshcat.record=true"])
    assert rc == 130 and capsys.readouterr().err.strip() == "drake-gait run: interrupted"
    (loaded,) = seen
    assert loaded.scenario.plant.friction == 0.8 and loaded.scenario.fall.max_abs_pitch == 0.6
    assert loaded.scenario.meshcat.record is True
    assert loaded.duration == 1.5 and loaded.profile(1.0) == pytest.approx(1.0)
    assert loaded.gait_params.max_speed == 1e9


@pytest.mark.slow
def test_run_with_overrides_end_to_end(walk, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["run", str(walk), "--out", str(out), "--quiet", "--duration", "0.1",
                 "--profile", "constant:0.8", "--set", "plant.friction=0.8"]) == 0
    assert capsys.readouterr().err == ""
    m = json.loads((out / "metrics.json").read_text())
    assert m["simulated_s"] == pytest.approx(0.1) and m["profile"] == "constant:0.8"
    assert m["mean_speed_mps"]["overall"]["commanded"] == pytest.approx(0.8)


def test_help_keys_lists_the_scenario_keys(capsys):
    assert main(["run", "--help-keys"]) == 0
    out = capsys.readouterr().out
    assert "plant.friction" in out and "meshcat.record" in out and "profile" in out


def test_run_needs_a_scenario_and_out(walk, capsys):
    _one_error(capsys, main(["run", "--out", "x"]), "a scenario file is needed")
    _one_error(capsys, main(["run", str(walk)]), "--out DIR is needed")


# ---- the rest -----------------------------------------------------------------------------------


def test_version(capsys):
    assert main(["--version"]) == 0 and capsys.readouterr().out.startswith("drake-gait 0.")


def test_debug_shows_the_error_itself(tmp_path):
    from drake_gait.cli import CliError

    with pytest.raises(CliError, match="file does not exist"):
        main(["params", "--params", str(tmp_path / "none.yaml"), "--debug"])


def test_a_bug_is_one_line_too(walk, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(report, "simulate", lambda *a, **k: [][1])
    _one_error(capsys, main(["run", str(walk), "--out", str(tmp_path / "r"), "--quiet"]), "internal error: IndexError",
               "rerun with --debug", rc=1)


@pytest.mark.slow
def test_quiet_run_prints_nothing(tmp_path):
    # recording (a Meshcat lives) on the HalfSpace ground: none of Drake's irrelevant lines, no progress
    scenario = tmp_path / "walk.yaml"
    scenario.write_text(WALK.replace("record: false", "record: true, frames_per_second: 8"))
    res = subprocess.run([*CLI, "run", str(scenario), "--out", str(tmp_path / "r"), "--quiet"], capture_output=True,
                         text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert res.stderr == "" and res.stdout == ""
    assert (tmp_path / "r" / "animation.html").stat().st_size > 0


def test_live_speed_port_clamps_through_logging(caplog):
    import warnings

    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_gait.systems import GaitGenerator

    builder = DiagramBuilder()
    gen = builder.AddSystem(GaitGenerator())
    gen.set_name("gen")
    src = builder.AddSystem(ConstantVectorSource([9.0]))
    builder.Connect(src.get_output_port(), gen.GetInputPort("speed"))
    sim = Simulator(builder.Build())
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warnings.warn on the way
        with caplog.at_level("WARNING", logger="drake_gait.systems.gait_generator"):
            sim.AdvanceTo(0.01)
    msgs = [r.getMessage() for r in caplog.records if r.name == "drake_gait.systems.gait_generator"]
    assert len(msgs) == 1 and "9.0 m/s" in msgs[0] and "above max_speed = 6 m/s; clamped to 6 m/s" in msgs[0]
    q = gen.GetOutputPort("q_desired").Eval(gen.GetMyContextFromRoot(sim.get_context()))
    assert all(map(lambda v: v == v, q))  # finite references at the clamped speed
