"""The 3-D stack's scenario wiring (issue 13, items 3-4): the shipped diagrams/*_3d.yaml load, the controller's
gains are dotted keys, the yaw-rate and lateral-speed commands come from scenario keys or profile CSV columns
into the stack's input ports, every bad combination is one line naming the key before any work, and the
free-base metrics are right on known signals. No simulation here (tests/test_3d_runs.py runs them)."""

import math
from pathlib import Path

import numpy as np
import pytest

import drake_gait.report as report
from drake_gait import metrics
from drake_gait.cli import main
from drake_gait.controllers import Stack3d
from drake_gait.core.profiles import Constant, Ramp, SmoothRamp
from drake_gait.scenario import ScenarioError, load_scenario, parse_scenario, scenario_keys

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"
FILES_3D = ("paper_ramp_3d", "walk_3d", "trot_3d", "gallop_3d", "turn_3d", "push_3d")
HEAD_3D = "robot: table3_3d\nplant: {base: free}\ncontroller: !Stack3d {}\nmeshcat: {record: false}\n"


@pytest.fixture
def no_simulation(monkeypatch):
    """Fails the test if anything simulates (the checks must come first)."""

    def refuse(*args, **kwargs):
        raise AssertionError("simulate() was called")

    monkeypatch.setattr(report, "simulate", refuse)


def _one_error(capsys, code, *needles):
    assert code == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def test_every_3d_scenario_file_loads_on_the_free_3d_robot_and_says_it_is_beyond_the_paper():
    loaded = {n: load_scenario(DIAGRAMS / f"{n}.yaml") for n in FILES_3D}
    for name, s in loaded.items():
        assert s.scenario.robot == "table3_3d" and s.scenario.plant.base == "free", name
        assert isinstance(s.scenario.controller, Stack3d), name
        header = " ".join(line.lstrip("# ") for line in (DIAGRAMS / f"{name}.yaml").read_text().split("\ndescription:")[0]
                          .splitlines())
        assert "BEYOND THE PAPER" in header and "issue 13" in header, name
        assert "beyond the paper" in s.scenario.description, name
    ramp = loaded["paper_ramp_3d"]
    assert isinstance(ramp.profile, SmoothRamp) and ramp.duration == 20.0
    assert ramp.command("yaw_rate") == 0.0 and ramp.command("lateral_speed") == 0.0
    for name, speed, duration in (("walk_3d", 1.19, 8.0), ("trot_3d", 2.69, 8.0)):
        assert isinstance(loaded[name].profile, Constant) and loaded[name].profile.speed == speed, name
        assert loaded[name].duration == duration
    # the gallop held: 0 -> 4.34 m/s in 10 s, then 10 s more
    gallop = loaded["gallop_3d"]
    assert isinstance(gallop.profile, Ramp) and (gallop.profile.v0, gallop.profile.v1, gallop.profile.t_ramp) == (
        0.0, 4.34, 10.0) and gallop.duration == 20.0
    turn = loaded["turn_3d"]
    assert turn.profile.speed == 1.5 and turn.command("yaw_rate") == 0.5 and turn.command("lateral_speed") == 0.0
    push = loaded["push_3d"].scenario.push
    assert push.active and push.duration == 0.2 and push.force_y == 40.0 and push.force_x == 0.0
    assert 0.0 < push.start < loaded["push_3d"].duration


def test_stack3d_gains_are_dotted_scenario_keys():
    s = load_scenario(DIAGRAMS / "walk_3d.yaml", {"controller.gains.clearance": 0.05, "controller.gains.mpc.f_min": 10.0,
                                                  "controller.gains.kp_swing": [500, 900, 500, 250],
                                                  "controller.gains.height": None})
    g = s.scenario.controller.gains
    assert g.clearance == 0.05 and g.mpc.f_min == 10.0 and g.kp_swing == [500, 900, 500, 250] and g.height is None
    # a field the file does not set keeps the stack's default, inside the MPC's config too
    assert g.mpc.weights[0] == 50.0 and g.mpc_period == 0.03
    keys = {k: default for k, _, default in scenario_keys()}
    assert {"controller (!Stack3d).gains.clearance", "controller (!Stack3d).gains.mpc.f_max", "yaw_rate",
            "lateral_speed"} <= set(keys)
    # --help-keys shows the stack's own MPC defaults, not MpcConfig's bare ones
    assert keys["controller (!Stack3d).gains.mpc.f_min"] == 15.0 and keys["yaw_rate"] == 0.0
    assert keys["controller (!Stack3d).gains.mpc.weights"][0] == 50.0 and keys["plant.friction"] == 1.0


def test_profile_csv_columns_feed_the_stacks_command_ports(tmp_path):
    from drake_gait.run import build

    (tmp_path / "v.csv").write_text("t,speed,yaw_rate,lateral_speed\n0,1.0,0.0,0.0\n1,1.2,0.4,-0.1\n2,1.2,0.4,0.2\n")
    s = load_scenario(_write(tmp_path, HEAD_3D + "profile: csv:v.csv\n"))
    t, v = s.command("yaw_rate")
    np.testing.assert_array_equal(t, [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(v, [0.0, 0.4, 0.4])
    np.testing.assert_array_equal(s.command("lateral_speed")[1], [0.0, -0.1, 0.2])
    built = build(s)
    stack = built.stack
    ctx = built.diagram.CreateDefaultContext()
    for time, yaw, lateral in ((0.5, 0.2, -0.05), (1.5, 0.4, 0.05), (3.0, 0.4, 0.2)):
        ctx.SetTime(time)
        sctx = stack.GetMyContextFromRoot(ctx)
        assert stack.GetInputPort("yaw_rate").Eval(sctx)[0] == pytest.approx(yaw)
        assert stack.GetInputPort("lateral_speed").Eval(sctx)[0] == pytest.approx(lateral)
    # a speed-only CSV and the constant keys
    (tmp_path / "w.csv").write_text("t,speed\n0,1.0\n2,1.2\n")
    s = load_scenario(_write(tmp_path, HEAD_3D + "profile: csv:w.csv\nyaw_rate: -0.3\n", "w.yaml"))
    assert s.command("yaw_rate") == -0.3 and s.command("lateral_speed") == 0.0 and s.commands == {}


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, csv, needles", [
    # !Stack3d on the planar base, on the planar robot; a planar controller on the 3-D robot
    ("robot: table3_3d\ncontroller: !Stack3d {}\n", None, ("key 'plant.base' = 'planar' must be 'free'", "!Stack3d")),
    ("plant: {base: free}\ncontroller: !Stack3d {}\n", None, ("key 'robot' = 'table3' must be one of table3_3d",)),
    ("robot: table3_3d\nplant: {base: free}\n", None, ("key 'robot' = 'table3_3d'", "only under controller !Stack3d",
                                                       "not !PlantPd")),
    ("robot: table3_3d\nplant: {base: free}\ncontroller: !WholeBody {}\n", None, ("must be 'planar'", "!WholeBody")),
    # the commands belong to the 3-D stack only, and are finite, and given once
    ("yaw_rate: 0.5\n", None, ("key 'yaw_rate' = 0.5 rad/s needs controller !Stack3d, not !PlantPd",)),
    ("lateral_speed: 0.2\nplant: {base: free}\n", None, ("key 'lateral_speed' = 0.2 m/s needs controller !Stack3d",)),
    (HEAD_3D + "yaw_rate: .nan\n", None, ("key 'yaw_rate' = nan must be finite",)),
    (HEAD_3D + "yaw_rate: fast\n", None, ("key 'yaw_rate' = 'fast' must be a number",)),
    (HEAD_3D + "lateral_speed: 9.0\n", None, ("key 'lateral_speed' = 9.0 m/s must be within +-max_speed",)),
    ("profile: csv:c.csv\n", "t,speed,yaw_rate\n0,1,0.1\n1,1,0.1\n", ("the CSV's 'yaw_rate' column needs controller "
                                                                       "!Stack3d",)),
    (HEAD_3D + "profile: csv:c.csv\n", "t,speed,yaw_rate\n0,1,0.1\n1,1,abc\n", ("c.csv' line 3: yaw_rate = 'abc' must be "
                                                                                  "a finite number (rad/s)",)),
    (HEAD_3D + "profile: csv:c.csv\n", "t,speed,lateral_speed\n0,1,0.1\n1,1,inf\n", ("line 3: lateral_speed = 'inf' must "
                                                                                       "be a finite number (m/s)",)),
    (HEAD_3D + "profile: csv:c.csv\nyaw_rate: 0.2\n", "t,speed,yaw_rate\n0,1,0.1\n1,1,0.1\n",
     ("key 'yaw_rate' = 0.2 rad/s and the profile CSV's 'yaw_rate' column both set", "give one")),
    # the gains, by their dotted key
    (HEAD_3D.replace("!Stack3d {}", "!Stack3d {gains: {clearance: -0.01}}"), None,
     ("key 'controller.gains.clearance' = -0.01 must be a finite number >= 0",)),
    (HEAD_3D.replace("!Stack3d {}", "!Stack3d {gains: {mpc: {horizon: 0}}}"), None,
     ("key 'controller.gains.mpc.horizon' = 0 must be an int >= 1",)),
    (HEAD_3D.replace("!Stack3d {}", "!Stack3d {gains: {kp_swing: [1, 2]}}"), None,
     ("key 'controller.gains.kp_swing' = [1.0, 2.0] must be 4 finite gains",)),
    (HEAD_3D.replace("!Stack3d {}", "!Stack3d {gains: {clearence: 0.05}}"), None,
     ("unknown key 'controller.gains.clearence' (did you mean clearance?",)),
])
def test_bad_3d_combinations_are_one_line_before_any_work(tmp_path, capsys, no_simulation, text, csv, needles):
    if csv is not None:
        (tmp_path / "c.csv").write_text(csv)
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    line = _one_error(capsys, main(["run", str(path), "--out", str(out)]), *needles)
    assert line.startswith(f"drake-gait run: error: scenario '{path}': ")
    assert not out.exists()


def test_an_override_names_its_source(capsys, no_simulation, tmp_path):
    code = main(["run", str(DIAGRAMS / "walk.yaml"), "--out", str(tmp_path / "o"), "--set", "robot=table3_3d"])
    _one_error(capsys, code, "key 'robot' (from --set) = 'table3_3d'", "!Stack3d")
    code = main(["run", str(DIAGRAMS / "walk_3d.yaml"), "--out", str(tmp_path / "o"), "--set", "plant.base=planar"])
    _one_error(capsys, code, "key 'plant.base' (from --set) = 'planar' must be 'free' under controller !Stack3d")


def test_scenario_error_is_a_value_error_naming_the_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"^scenario '.*x.yaml': key 'yaw_rate'"):
        parse_scenario("yaw_rate: 1.0\n", tmp_path / "x.yaml")


# ------------------------------------------------------------------------------------------------
# the free-base metrics on known signals
# ------------------------------------------------------------------------------------------------


def test_heading_drift_and_yaw_rate_metrics():
    t = np.linspace(0.0, 6.0, 601)
    # a turn at 0.5 rad/s across +-pi: the heading change is unwrapped, the fit after 2 s is the rate
    yaw = np.angle(np.exp(1j * (3.0 + 0.5 * t)))
    assert metrics.heading_change(yaw) == pytest.approx(3.0)
    assert metrics.yaw_rate(t, yaw) == pytest.approx(0.5)
    # the first 2 s are left out: a start-up at another rate does not count
    yaw2 = np.where(t < 2.0, 0.0, 0.3 * (t - 2.0))
    assert metrics.yaw_rate(t, yaw2) == pytest.approx(0.3)
    assert math.isnan(metrics.yaw_rate(t[:220], yaw2[:220]))  # 0.19 s after 2 s: too short to fit
    # 3 m along a heading of 30 deg and 0.1 m to its left
    h = math.radians(30.0)
    x = np.array([1.0, 1.0 + 3.0 * math.cos(h) - 0.1 * math.sin(h)])
    y = np.array([2.0, 2.0 + 3.0 * math.sin(h) + 0.1 * math.cos(h)])
    d = metrics.lateral_drift(x, y, np.array([h, 0.7]))
    assert d["along_m"] == pytest.approx(3.0) and d["lateral_m"] == pytest.approx(0.1) and d["ratio"] == pytest.approx(0.1 / 3)
    assert math.isnan(metrics.lateral_drift([0.0, 0.01], [0.0, 0.03], [0.0, 0.0])["ratio"])  # it did not go anywhere
    assert metrics.path_length([0.0, 3.0, 3.0], [0.0, 4.0, 5.0]) == pytest.approx(6.0)
    s = metrics.angle_stats([-0.3, 0.1, 0.2])
    assert s["min"] == -0.3 and s["max"] == 0.2 and s["max_abs"] == 0.3 and s["rms"] == pytest.approx(math.sqrt(0.14 / 3))
