"""``drake-gait campaign`` and ``drake-gait tune`` (drake_gait/campaign.py, drake_gait/tune.py): runs on Dask equal
``drake-gait run``'s, a campaign resumes and survives a run that raises, an external cluster gives the same rows,
a study resumes without repeating trials, and bad specs fail in one line before any work.

Cheap on purpose: 1 s constant-speed runs of diagrams/trot.yaml and 0.5 s ones of walk.yaml, no Meshcat."""

import contextlib
import csv
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from drake_gait.campaign import load_spec, plan, smooth_profile, write_profile
from drake_gait.cli import main
from drake_gait.core.profiles import load_csv
from drake_gait.report import compute_metrics
from drake_gait.run import simulate
from drake_gait.scenario import apply_overrides, load_scenario
from drake_gait.tune import load_tune_spec, trial_score, write_point

ROOT = Path(__file__).resolve().parents[1]
TROT = ROOT / "diagrams" / "trot.yaml"
WALK = ROOT / "diagrams" / "walk.yaml"
DASK = Path(sys.executable).with_name("dask")
GRID = {"profile": ["constant:1.19", "constant:2.69"], "plant.friction": [0.6, 1.0]}
#: what a run's own machine and timing decide, not its physics
TIMING = ("wall_time_s", "realtime_factor", "sim_wall_time_s", "worker")
#: the row columns that come from the run's metrics
METRIC_COLUMNS = ("fell", "fall_time", "fall_reason", "distance_m", "speed_ratio", "contact_agreement",
                  "contact_agreement_lf", "contact_agreement_lh", "contact_agreement_rf", "contact_agreement_rh",
                  "joint_rms_rad")


def _spec(path: Path, **body) -> Path:
    # the base scenario relative to the spec file, as a user writes it
    body.setdefault("scenario", os.path.relpath(TROT, path.parent))
    path.write_text(yaml.safe_dump(body, sort_keys=False))
    return path


def _rows(out: Path) -> list[dict]:
    with (out / "results.csv").open() as fh:
        return list(csv.DictReader(fh))


def _without_timing(m: dict) -> dict:
    return {k: v for k, v in m.items() if k not in ("wall_time_s", "realtime_factor")}


def _row_value(text: str):
    return None if text == "" else {"True": True, "False": False}.get(text, text)


def _same(row: dict, m: dict) -> None:
    """A results.csv row against a run's metrics (floats written with repr: exact)."""
    feet = m["contact_agreement"]["per_foot"]
    want = {"fell": m["fell"], "fall_time": m["fall_time"], "fall_reason": m["fall_reason"],
            "distance_m": m["distance_m"], "speed_ratio": m["mean_speed_mps"]["overall"]["ratio"],
            "contact_agreement": m["contact_agreement"]["overall"],
            **{f"contact_agreement_{leg}": feet[leg] for leg in ("lf", "lh", "rf", "rh")},
            "joint_rms_rad": m["joint_rms_error_rad"]["overall"]}
    for key, value in want.items():
        got = _row_value(row[key])
        assert (float(got) if isinstance(value, float) else got) == value, key


@pytest.fixture(scope="module")
def grid_campaign(tmp_path_factory):
    """The 4-run grid on an embedded 2-worker LocalCluster (the default path of the command)."""
    tmp = tmp_path_factory.mktemp("grid")
    spec = _spec(tmp / "spec.yaml", duration=1.0, grid=GRID)
    out = tmp / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    return spec, out


def test_grid_campaign_rows_equal_drake_gait_run_and_a_second_call_runs_nothing(grid_campaign, tmp_path, capsys):
    spec, out = grid_campaign
    rows = _rows(out)
    assert [(r["profile"], float(r["plant.friction"])) for r in rows] == [
        ("constant:1.19", 0.6), ("constant:1.19", 1.0), ("constant:2.69", 0.6), ("constant:2.69", 1.0)]
    assert all(r["status"] == "ok" and r["worker"].startswith("tcp://") for r in rows)
    assert len({r["worker"] for r in rows}) == 2  # both workers ran
    for row in rows[:3]:  # the same variant through run.simulate and the report's metrics, in this process
        overrides = {"duration": 1.0, "profile": row["profile"], "plant.friction": float(row["plant.friction"])}
        m = compute_metrics(simulate(load_scenario(TROT, overrides), record=False))
        _same(row, m)
        stored = json.loads((out / "runs" / row["id"] / "metrics.json").read_text())
        assert _without_timing(stored) == _without_timing(m)
    # the last one through the `drake-gait run` command, on the base file with the variant's values set
    last = rows[3]
    variant = tmp_path / "trot.yaml"
    raw = apply_overrides(yaml.safe_load(TROT.read_text()), {
        "duration": 1.0, "profile": last["profile"], "plant.friction": float(last["plant.friction"]),
        "meshcat.record": False})
    variant.write_text(yaml.safe_dump(raw))
    assert main(["run", str(variant), "--out", str(tmp_path / "report"), "--quiet"]) == 0
    m = json.loads((tmp_path / "report" / "metrics.json").read_text())
    _same(last, m)
    assert _without_timing(json.loads((out / "runs" / last["id"] / "metrics.json").read_text())) == _without_timing(m)

    html = (out / "index.html").read_text()
    assert "Fall rate per gait" in html and "plant.friction" in html and "constant:2.69" in html
    for name in ("agreement.png", "speed_ratio.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    records = sorted((out / "runs").glob("*/run.json"))
    assert len(records) == 4
    before = {p: p.stat().st_mtime_ns for p in records}
    capsys.readouterr()
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 0
    assert "(0 run now, 4 already in" in capsys.readouterr().err
    assert {p: p.stat().st_mtime_ns for p in records} == before
    assert _rows(out) == rows


def test_a_run_that_raises_is_recorded_and_the_others_finish(tmp_path, capsys):
    # the trunk-pitch balance law on a free base passes the scenario's checks and is refused when the diagram is
    # built (closed_loop._apply_pitch_balance): a run that raises, without a test hook
    balance, pd = {"_tag": "!PitchBalance"}, {"_tag": "!PlantPd"}
    bad = {"duration": 1.0, "plant.base": "free", "controller": balance}
    assert type(load_scenario(TROT, bad).scenario.controller).__name__ == "PitchBalance", \
        "the scenario now refuses this at load: pick another"
    spec = _spec(tmp_path / "spec.yaml", duration=1.0, grid={"plant.base": ["planar", "free"], "controller": [balance, pd]})
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    rows = _rows(out)
    assert [r["status"] for r in rows] == ["ok", "ok", "error", "ok"]
    error = rows[2]["error"]
    assert error == "ValueError: PitchBalance needs PlantConfig.base = 'planar' (the law reads the planar joint's pitch)"
    assert all(r["fell"] in ("True", "False") and (out / "runs" / r["id"] / "metrics.json").is_file()
               for r in rows if r["status"] == "ok")
    assert rows[2]["fell"] == "" and not (out / "runs" / rows[2]["id"] / "metrics.json").exists()
    assert json.loads((out / "runs" / rows[2]["id"] / "run.json").read_text())["row"]["error"] == error
    assert "Runs that raised" in (out / "index.html").read_text()
    capsys.readouterr()
    # recorded errors count as done; --retry-failed runs exactly those again
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 0
    assert "(0 run now, 4 already in" in capsys.readouterr().err
    assert main(["campaign", str(spec), "--out", str(out), "--quiet", "--workers", "1", "--retry-failed"]) == 0
    assert "(1 run now, 3 already in" in capsys.readouterr().err


def _start(args: list[str], log: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    # a session of its own, so that the nanny and its worker process are stopped together
    return subprocess.Popen([str(DASK), *args], stdout=log.open("w"), stderr=subprocess.STDOUT, env=env,
                            start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is not None:
        return
    os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=20)


def test_the_same_campaign_on_a_running_cluster_gives_the_same_rows(grid_campaign, tmp_path):
    from distributed import Client

    spec, local_out = grid_campaign
    info = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(_start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                             "--scheduler-file", str(info)], tmp_path / "scheduler.log"))
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.2)
        address = json.loads(info.read_text())["address"]
        for i in range(2):
            procs.append(_start(["worker", address, "--nthreads", "1", "--no-dashboard", "--name", f"w{i}"],
                                tmp_path / f"worker{i}.log"))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            workers = set(client.scheduler_info()["workers"])
        out = tmp_path / "out"
        assert main(["campaign", str(spec), "--out", str(out), "--scheduler", address, "--quiet"]) == 0
    finally:
        for p in reversed(procs):
            _stop(p)
    remote, local = _rows(out), _rows(local_out)
    assert len(remote) == 4
    assert {r["worker"] for r in remote} <= workers and len(workers) == 2  # the running cluster's workers ran them
    strip = [{k: v for k, v in r.items() if k not in TIMING} for r in remote]
    assert strip == [{k: v for k, v in r.items() if k not in TIMING} for r in local]
    for r in remote:
        assert all(r[c] == next(x for x in local if x["id"] == r["id"])[c] for c in METRIC_COLUMNS)


def test_random_profiles_are_seeded_smooth_and_bounded(tmp_path):
    for seed in range(20):
        t, v = smooth_profile(np.random.default_rng([1, seed]), 4.5, 1.5, 20.0)
        assert t[0] == 0.0 and t[-1] == pytest.approx(20.0) and np.all(np.diff(t) > 0)
        assert v.min() >= 0.0 and v.max() <= 4.5
        assert np.all(np.abs(np.diff(v) / np.diff(t)) <= 1.5 + 1e-9)
    stops = [np.any(smooth_profile(np.random.default_rng([1, s]), 4.5, 1.5, 20.0)[1] == 0.0) for s in range(20)]
    assert 0 < sum(stops) < 20  # stops happen, not always
    spec = _spec(tmp_path / "spec.yaml", grid={"plant.friction": [0.6, 1.0]},
                 random={"samples": 3, "seed": 1, "profile": {"kind": "smooth", "max_speed": 4.5, "max_accel": 1.5,
                                                               "duration": 6}})
    variants = plan(load_spec(spec), tmp_path / "out")
    # on top of the grid: its 2 runs at the base profile, and each sample at each friction
    assert [v.values for v in variants[:2]] == [{"plant.friction": 0.6}, {"plant.friction": 1.0}]
    assert all(v.profile_csv is None and "profile" not in v.overrides for v in variants[:2])
    random = variants[2:]
    assert len(random) == 6 and len({v.id for v in variants}) == 8
    assert [v.id for v in plan(load_spec(spec), tmp_path / "elsewhere")] == [v.id for v in variants]  # stable
    v = random[4]
    assert v.values == {"plant.friction": 1.0, "profile": "random:smooth", "random.sample": 1}
    write_profile(v)
    path = Path(v.overrides["profile"][4:])
    assert path.parent == (tmp_path / "out" / "profiles").resolve()
    loaded = load_scenario(TROT, v.overrides)  # the scenario takes the written profile
    assert loaded.duration == 6.0 and loaded.scenario.plant.friction == 1.0
    assert np.array_equal(load_csv(path).speeds, v.profile_csv[2])
    # the same sample drives the same command at the other friction
    assert random[1].values["plant.friction"] == 0.6 and np.array_equal(random[1].profile_csv[2], v.profile_csv[2])
    # the example: a random profile and push replace the grid's profiles, the frictions stay
    both = _spec(tmp_path / "both.yaml", duration=4.0, grid=GRID, random={
        "samples": 20, "seed": 1, "profile": {"kind": "smooth", "max_speed": 4.5, "max_accel": 1.5, "duration": 20},
        "push": {"force": [-40, 40], "duration": 0.2}})
    variants = plan(load_spec(both), tmp_path / "out")
    assert len(variants) == 4 + 20 * 2
    assert all(v.overrides["duration"] == 4.0 for v in variants)
    pushed = [v for v in variants if "random.sample" in v.values]
    forces = [v.values["push.force_x"] for v in pushed]
    assert all(-40 <= f <= 40 for f in forces) and min(forces) < 0 < max(forces)
    assert all(1.0 <= v.values["push.start"] <= 3.0 for v in pushed)  # the middle half of the 4 s runs
    assert all("push.start" not in v.overrides for v in variants[:4])  # the grid's own runs are not pushed
    push = load_scenario(TROT, {**pushed[0].overrides, "profile": "constant:1"}).scenario.push
    assert push.active and push.duration == 0.2 and push.force_x == pushed[0].values["push.force_x"]
    # the same sample is the same push at both frictions, and adding the push left the profiles as they were
    assert pushed[0].values["push.force_x"] == pushed[20].values["push.force_x"]
    assert np.array_equal(pushed[1].profile_csv[2], smooth_profile(np.random.default_rng([1, 1]), 4.5, 1.5, 20.0)[1])


def _trials(storage: Path, name: str):
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    study = optuna.load_study(study_name=name, storage=JournalStorage(JournalFileBackend(str(storage))))
    return [t for t in study.trials if t.state.name == "COMPLETE"]


def test_a_study_resumes_without_repeating_trials_and_writes_its_best_point(tmp_path, capsys):
    spec = _spec(tmp_path / "study.yaml", scenario=os.path.relpath(WALK, tmp_path), duration=0.5, space={
        "plant.friction": {"low": 0.5, "high": 1.0},
        "controller.kd": {"low": 1500, "high": 3500, "log": True},
        "controller.kp": {"choices": [12000.0, 15000.0]}}, sampler={"kind": "tpe", "seed": 3})
    out = tmp_path / "out"
    assert main(["tune", str(spec), "--out", str(out), "--trials", "6", "--workers", "2", "--quiet"]) == 0
    first = _trials(out / "study.log", "study")
    assert len(first) == 6
    best_file = tmp_path / "elsewhere" / "best.yaml"
    assert main(["tune", str(spec), "--out", str(out), "--trials", "10", "--workers", "2", "--quiet",
                 "--write-best", str(best_file)]) == 0
    trials = _trials(out / "study.log", "study")
    assert len(trials) == 10
    assert [(t.number, t.params, t.value) for t in trials[:6]] == [(t.number, t.params, t.value) for t in first]
    points = {tuple(sorted(t.params.items())) for t in trials}
    assert len(points) == 10  # a resumed sampler does not propose the first session's points again
    assert len(list((out / "runs").glob("*/metrics.json"))) == 10  # one run per trial, none run twice
    for t in trials:  # each score is the stated one: the lowest per-foot agreement (no run falls here)
        (vid,) = t.user_attrs["runs"]
        row = json.loads((out / "runs" / vid / "run.json").read_text())["row"]
        assert t.value == trial_score([row])
        m = json.loads((out / "runs" / vid / "metrics.json").read_text())
        assert not m["fell"] and t.value == min(m["contact_agreement"]["per_foot"].values())
    best = max(trials, key=lambda t: t.value)
    loaded = load_scenario(best_file)
    assert loaded.scenario.plant == load_scenario(WALK, best.params).scenario.plant
    assert loaded.scenario.controller == load_scenario(WALK, best.params).scenario.controller
    assert loaded.scenario.plant.friction == best.params["plant.friction"]
    assert loaded.duration == load_scenario(WALK).duration  # the point, not the campaign's short runs
    assert best_file.read_text().startswith("# Constant walk")  # the base's header is kept
    capsys.readouterr()
    assert main(["tune", str(spec), "--out", str(out), "--trials", "10", "--quiet"]) == 0  # nothing left to run
    assert "10 complete trials (0 run now" in capsys.readouterr().err


def test_write_best_keeps_the_header_and_gives_the_plant_the_trial_scored(tmp_path):
    # what tests/test_tools_tune.py checked of the old tool's file round trip, for its replacement: the written
    # file is the base scenario with exactly the scored values (no rounding), its header comment kept
    ramp = tmp_path / "ramp.yaml"  # a tagged controller with a list of bands (the torque mode's layout)
    ramp.write_text("# paper_ramp.yaml with made-up torque-mode values\nprofile: paper-ramp\nplant: {base: planar}\n"
                    "controller: !WholeBody\n  gains: {kz: 3000.0}\n  joints: {traction_moment: 0.5}\n  bands:\n"
                    "  - start: 2.8\n    full: 3.2\n    gains: {sweep: 0.22}\n")
    spec = _spec(tmp_path / "s.yaml", scenario=str(ramp), space={
        "controller.joints.traction_moment": {"low": 0.0, "high": 1.0}, "controller.gains.kz": {"low": 1000, "high": 8000}})

    class Trial:
        number, value = 7, 0.5
        params = {"controller.joints.traction_moment": 0.123456, "controller.gains.kz": 2999.97}

    out = write_point(load_tune_spec(spec), Trial, tmp_path / "sub" / "best.yaml", "s", "study.log")
    written = load_scenario(out).scenario.controller
    assert written == load_scenario(ramp, Trial.params).scenario.controller
    assert written.joints.traction_moment == 0.123456 and written.gains.kz == 2999.97
    assert written.bands == load_scenario(ramp).scenario.controller.bands
    assert "controller: !WholeBody" in out.read_text()  # the tag is written as a tag
    assert out.read_text().startswith("# paper_ramp.yaml")


BAD = [
    ({"duration": 1.0, "gird": GRID}, "unknown key 'gird'"),
    ({"duration": 1.0, "grid": {"plant.frictio": [0.6]}}, "grid key 'plant.frictio': unknown key"),
    ({"duration": 1.0, "grid": {}}, "key 'grid' = {} must be a non-empty mapping"),
    ({"duration": 1.0, "grid": {"plant.friction": []}}, "grid key 'plant.friction' = [] must be a non-empty list"),
    ({"duration": 1.0, "grid": {"plant.friction": [0.6, "high"]}}, "variant (plant.friction=high)"),
    ({"duration": 1.0, "grid": {"plant.friction": [0.6, -1.0]}}, "key 'plant.friction'"),
    ({"duration": -1.0, "grid": GRID}, "key 'duration' = -1.0 must be > 0"),
    ({"duration": 1.0}, "varies nothing"),
    ({"grid": GRID, "random": {"samples": 2, "push": {"force": [40, -40], "duration": 0.2}}},
     "key 'random.push.force' = [40, -40] must have low < high"),
    ({"grid": GRID, "random": {"samples": 2, "push": {"force": [-4e5, 40], "duration": 0.2}}},
     "key 'push.force_x'"),  # the scenario's own rule, for the drawn force
    ({"random": {"samples": 2, "profile": {"kind": "smooth", "max_speed": 9.0, "max_accel": 1.5, "duration": 2}}},
     "random.profile.max_speed' = 9.0 must be <= the generator's max_speed"),
    ({"random": {"samples": 2, "profile": {"kind": "jerky", "max_speed": 2, "max_accel": 1.5, "duration": 2}}},
     "key 'random.profile.kind' = 'jerky' must be one of smooth"),
]


@pytest.mark.parametrize(("body", "message"), BAD, ids=[m for _, m in BAD])
def test_a_bad_spec_is_one_line_before_any_work(tmp_path, capsys, body, message):
    spec = _spec(tmp_path / "bad.yaml", **body)
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("drake-gait campaign: error: ") and "bad.yaml" in err
    assert not out.exists()


BAD_SPACE = [
    ({"plant.kdd": {"low": 1, "high": 2}}, "space key 'plant.kdd': unknown key"),
    ({"controller.kd": {"low": 0, "high": 2, "log": True}}, "log = true needs low > 0"),
    ({"controller.kd": {"low": 3, "high": 2}}, "low = 3 must be < high = 2"),
    # the base file (trot.yaml) names no controller: its keys are PlantPd's
    ({"controller.joints.kp_swing": {"low": 1, "high": 2}}, "space key 'controller.joints.kp_swing': unknown key "
                                                            "'controller.joints' (known in controller: kp, kd)"),
    ({"plant.base": {"choices": ["planar", "wobbly"]}}, "space key 'plant.base' = 'wobbly'"),
    ({}, "key 'space' = {} must be a non-empty mapping"),
]


@pytest.mark.parametrize(("space", "message"), BAD_SPACE, ids=[m for _, m in BAD_SPACE])
def test_a_bad_tune_space_is_one_line_before_any_work(tmp_path, capsys, space, message):
    spec = _spec(tmp_path / "bad.yaml", duration=1.0, space=space)
    out = tmp_path / "out"
    assert main(["tune", str(spec), "--out", str(out), "--trials", "2", "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and err.startswith("drake-gait tune: error: ")
    assert not out.exists()


@contextlib.contextmanager
def _listener(mode: str):
    """A TCP port on 127.0.0.1 where something that is no Dask scheduler listens: "silent" accepts and never
    answers, "garbage" answers bytes of another protocol."""
    server = socket.create_server(("127.0.0.1", 0))
    held = []

    def serve():
        with contextlib.suppress(OSError):  # the socket closed under accept(): the test is over
            while True:
                conn, _ = server.accept()
                if mode == "garbage":
                    conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 10)
                    conn.close()
                else:
                    held.append(conn)

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        server.close()
        for conn in held:
            conn.close()


@pytest.mark.parametrize(("listener", "address", "message"), [
    (None, "tcp://127.0.0.1:1", "no Dask scheduler answered within 2 s"),  # nothing listens on port 1
    ("silent", None, "no Dask scheduler answered within 2 s"),  # Client's own timeout would wait for ever here
    ("garbage", None, "what answered there is not a Dask scheduler"),
    (None, "tcp://127.0.0.1:notaport", "is not a scheduler address like tcp://HOST:PORT"),
])
def test_a_bad_scheduler_address_is_one_line(tmp_path, capsys, listener, address, message):
    spec = _spec(tmp_path / "spec.yaml", duration=1.0, grid=GRID)
    with _listener(listener) if listener else contextlib.nullcontext(address) as address:
        assert main(["campaign", str(spec), "--out", str(tmp_path / "out"), "--scheduler", address,
                     "--connect-timeout", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and err.startswith("drake-gait campaign: error: --scheduler")
    assert not (tmp_path / "out" / "runs").exists()


#: the lab's specs of the torque mode (experiments/locomotion/whole_body/), kept runnable beside the product's
LAB_SPECS = [ROOT / "experiments" / "locomotion" / "whole_body" / f"{n}.yaml"
             for n in ("whole_body_robustness", "trot_random_profiles", "tune_trot_whole_body")]


@pytest.mark.parametrize("path", sorted((ROOT / "campaigns").glob("*.yaml")) + LAB_SPECS, ids=lambda p: p.name)
def test_the_example_specs_are_valid(path, tmp_path):
    if "space" in yaml.safe_load(path.read_text()):
        tspec = load_tune_spec(path)
        assert tspec.space and plan(tspec.campaign, tmp_path)
    else:
        assert len(plan(load_spec(path), tmp_path)) > 1
