"""metrics.json from logs whose answers are known: synthetic runs, and a short real one."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drake_gait.closed_loop import TRUNK_STATE_NAMES, FallCriterion, FallMonitor
from drake_gait.core.params import GAITS, JOINT_NAMES, LEGS
from drake_gait.report import compute_metrics
from drake_gait.run import RunResult, simulate
from drake_gait.scenario import parse_scenario

DT = 0.002


def _synthetic(t, command, x, stance, contact, q_desired, q_measured, torque, fall=None, text=""):
    loaded = parse_scenario(text or "profile: constant:1.19\nduration: 4\n", Path("/tmp/synthetic.yaml"))
    n = len(t)
    trunk = np.zeros((n, len(TRUNK_STATE_NAMES)))
    trunk[:, TRUNK_STATE_NAMES.index("x")] = x
    trunk[:, TRUNK_STATE_NAMES.index("vx")] = np.gradient(x, t)
    return RunResult(loaded=loaded, t=t, command=command, q_desired=q_desired, q_measured=q_measured,
                     desired_state=np.zeros((n, 24)), likelihoods=np.zeros((n, 5)), stance=stance, contact=contact,
                     torque=torque, trunk=trunk, fall=fall or FallMonitor(FallCriterion()), sim_time=float(t[-1]),
                     wall_time=float(t[-1]) / 2.0, diagram=None)


def test_metrics_of_a_synthetic_walk_with_known_answers():
    t = np.arange(2001) * DT  # 0 .. 4 s
    n = len(t)
    command = np.full(n, 1.19)
    x = 0.1 + 0.5 * t  # achieved 0.5 m/s, 2.0 m
    phase = np.mod(t / 0.8, 1.0)
    stance = np.stack([(np.mod(phase - o, 1.0) < 0.6).astype(float) for o in (0.0, 0.75, 0.5, 0.25)], axis=1)
    contact = stance.copy()
    flips = [0, 500, 1000, 200]  # samples where each foot disagrees
    for i, k in enumerate(flips):
        contact[:k, i] = 1.0 - contact[:k, i]
    rng = np.random.default_rng(3)
    q_des = rng.normal(size=(n, 12))
    err = np.linspace(0.01, 0.12, 12)
    signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)[:, None]
    q_meas = q_des + signs * err  # |error| constant per joint: RMS = err
    torque = 30.0 * np.sin(np.outer(t, np.arange(1, 13)))
    torque[1234, 7] = -321.5
    fall = FallMonitor(FallCriterion(), fallen=True, time=3.5, reason="trunk pitch beyond")
    m = compute_metrics(_synthetic(t, command, x, stance, contact, q_des, q_meas, torque, fall))

    assert m["fell"] is True and m["fall_time"] == 3.5 and m["fall_reason"] == "trunk pitch beyond"
    assert "pitch" in m["fall_criterion"]
    assert m["distance_m"] == pytest.approx(2.0, abs=1e-12)
    assert m["mean_speed_mps"]["overall"]["achieved"] == pytest.approx(0.5)
    walk = m["mean_speed_mps"]["walk"]
    assert walk["commanded"] == pytest.approx(1.19) and walk["achieved"] == pytest.approx(0.5)
    assert walk["ratio"] == pytest.approx(0.5 / 1.19) and walk["window_s"] == [0.0, pytest.approx(4.0)]
    assert all(m["mean_speed_mps"][g] is None for g in GAITS[1:])
    for leg, k in zip(LEGS, flips, strict=True):
        assert m["contact_agreement"]["per_foot"][leg] == pytest.approx((n - k) / n)
    assert m["contact_agreement"]["overall"] == pytest.approx(1.0 - sum(flips) / (4 * n))
    for name, e in zip(JOINT_NAMES, err, strict=True):
        assert m["joint_rms_error_rad"]["per_joint"][name] == pytest.approx(e)
    assert m["joint_rms_error_rad"]["overall"] == pytest.approx(math.sqrt(np.mean(err ** 2)))
    assert m["peak_torque_nm"]["overall"] == pytest.approx(321.5)
    assert m["peak_torque_nm"]["per_joint"][JOINT_NAMES[7]] == pytest.approx(321.5)
    assert m["peak_torque_nm"]["per_joint"][JOINT_NAMES[0]] == pytest.approx(30.0, rel=1e-3)
    assert m["realtime_factor"] == pytest.approx(2.0)
    json.dumps(m, allow_nan=False)  # valid JSON: no NaN or infinity anywhere


def test_metrics_footfalls_count_steps_not_contact_lost_in_place():
    t = np.arange(2001) * DT
    n = len(t)
    phase = np.mod(t / 0.8, 1.0)
    stance = np.stack([(np.mod(phase - o, 1.0) < 0.6).astype(float) for o in (0.0, 0.75, 0.5, 0.25)], axis=1)
    contact = stance.copy()
    height = np.where(contact > 0.5, -0.001, 0.04)
    # LF loses its load for 50 ms in the middle of each stance, hovering 1 mm above the ground
    lost = (phase > 0.3) & (phase < 0.3625)
    contact[lost, 0] = 0.0
    height[lost, 0] = 0.001
    zeros = np.zeros((n, 12))
    run = _synthetic(t, np.full(n, 1.19), 0.5 * t, stance, contact, zeros, zeros, zeros)
    run.foot_height = height
    m = compute_metrics(run)
    walk = m["footfalls"]["walk"]
    assert walk["measured_order"] == walk["expected_order"] == [["lf"], ["rh"], ["rf"], ["lh"]]
    assert walk["contact_onset_order"] != walk["expected_order"]  # LF's returns counted as footfalls
    assert "5 mm" in m["footfall_criterion"]
    assert m["contact_agreement"]["per_foot"]["lf"] < 1.0  # the lost contact still counts as a miss
    json.dumps(m, allow_nan=False)


def test_band_speeds_of_a_synthetic_ramp():
    # command ramps 0 -> 4.5 m/s; the trunk covers 80 % of the commanded distance, so every band's
    # achieved / commanded is 0.8
    t = np.arange(10001) * DT
    a = 4.5 / t[-1]
    command = a * t
    x = 0.8 * a * t ** 2 / 2.0
    zeros4, zeros12 = np.zeros((len(t), 4)), np.zeros((len(t), 12))
    m = compute_metrics(_synthetic(t, command, x, zeros4, zeros4, zeros12, zeros12, zeros12,
                                   text="profile: paper-ramp\n"))
    assert m["fell"] is False and m["fall_time"] is None
    for gait in GAITS:
        band = m["mean_speed_mps"][gait]
        assert band is not None, gait
        assert band["ratio"] == pytest.approx(0.8, rel=1e-6), gait
    # bands are ordered in speed and contiguous pieces of the run
    lows = [m["mean_speed_mps"][g]["window_s"][0] for g in GAITS]
    assert lows == sorted(lows)
    assert m["contact_agreement"]["overall"] == 1.0 and m["joint_rms_error_rad"]["overall"] == 0.0


def test_short_real_run_distance_is_the_trunk_displacement():
    loaded = parse_scenario("profile: constant:2.69\nduration: 0.5\nmeshcat: {record: false}\n",
                            Path("/tmp/short_trot.yaml"))
    run = simulate(loaded)
    assert run.meshcat_html is None and run.sim_time == pytest.approx(0.5)
    m = compute_metrics(run)
    # the trunk starts at x = 0: the distance is where the plant has the trunk at the end
    assert m["distance_m"] == pytest.approx(run.extras["final_trunk_x"], abs=1e-9)
    assert m["distance_m"] > 0.2  # it moved forward
    assert m["log_samples"] == len(run.t) == 251
    # the logs are the simulation's: desired stance is the generator's, contact the sensor's
    assert set(np.unique(run.stance)) <= {0.0, 1.0} and set(np.unique(run.contact)) <= {0.0, 1.0}
    assert 0.0 <= m["contact_agreement"]["overall"] <= 1.0
    assert m["peak_torque_nm"]["overall"] > 0.0
    assert m["joint_rms_error_rad"]["overall"] == pytest.approx(
        float(np.sqrt(np.mean((run.q_measured - run.q_desired) ** 2))))


def test_footfall_zooms_sit_in_each_gait_the_generator_ran():
    from drake_gait.report import _zoom_windows

    t = np.arange(3001) * DT  # 6 s: walk for 3 s, then trot
    n = len(t)
    lik = np.zeros((n, 5))
    walk = t < 3.0
    lik[walk, 0], lik[~walk, 1] = 1.0, 1.0
    command = np.where(walk, 1.19, 2.69)
    zeros4, zeros12 = np.zeros((n, 4)), np.zeros((n, 12))
    run = _synthetic(t, command, 0.5 * t, zeros4, zeros4, zeros12, zeros12, zeros12)
    run.likelihoods[:] = lik
    windows = _zoom_windows(run)
    assert [label.split(" (")[0] for *_, label in windows] == ["walk", "trot"]
    (a0, b0, _), (a1, b1, _) = windows
    assert (a0 + b0) / 2 == pytest.approx(1.5, abs=DT) and (a1 + b1) / 2 == pytest.approx(4.5, abs=DT)
    p = run.loaded.gait_params
    for (a, b, _), v in ((windows[0], 1.19), (windows[1], 2.69)):
        assert b - a == pytest.approx(3 * (p.stance_stride / v + p.swing_time))  # three cycles, eq 18


def _two_band_run(effort_limit=None):
    """4 s: a walk command for 2 s, then a trot command, with known joint errors and torques per band."""
    t = np.arange(2001) * DT
    n = len(t)
    walk = t < 2.0
    command = np.where(walk, 1.19, 2.69)
    q_des = np.zeros((n, 12))
    signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    q_meas = np.zeros((n, 12))
    q_meas[walk] = 0.02 * signs[walk, None]  # |error| 0.02 rad in the walk band, 0.1 rad in the trot band
    q_meas[~walk] = 0.1 * signs[~walk, None]
    torque = np.zeros((n, 12))
    torque[:100, 0] = 250.0  # lf_shoulder at its 250 N m limit in 100 of 2001 samples
    torque[100:200, 0] = 240.0  # near it, below 99.5 %: not saturated
    torque[:400, 5] = -120.0  # lh_hock at -120 N m (its limit) in 400 samples
    ones = np.ones((n, 4))
    run = _synthetic(t, command, 0.5 * t, ones, ones, q_des, q_meas, torque)
    run.effort_limit = effort_limit
    return run, walk


def test_joint_rms_per_band_and_torque_saturation_have_known_answers():
    run, walk = _two_band_run()
    m = compute_metrics(run)
    rms = m["joint_rms_error_rad"]
    assert rms["per_band"]["walk"] == pytest.approx(0.02) and rms["per_band"]["trot"] == pytest.approx(0.1)
    assert all(rms["per_band"][g] is None for g in GAITS[2:])  # bands not reached
    # the overall RMS mixes both bands by their sample counts
    k = walk.sum()
    assert rms["overall"] == pytest.approx(math.sqrt((k * 0.02 ** 2 + (len(walk) - k) * 0.1 ** 2) / len(walk)))
    sat = m["torque_saturation"]
    assert sat["effort_limit_nm"]["lf_shoulder"] == 250.0 and sat["effort_limit_nm"]["lh_hock"] == 120.0
    assert sat["per_joint"]["lf_shoulder"] == pytest.approx(100 / 2001)
    assert sat["per_joint"]["lh_hock"] == pytest.approx(400 / 2001)
    assert sat["per_joint"]["rf_elbow"] == 0.0
    assert sat["overall"] == pytest.approx(500 / (12 * 2001))
    assert "99.5" in sat["criterion"]
    # the plant's own limits win over the model's table (a scaled robot, another controller)
    run2, _ = _two_band_run(effort_limit=np.full(12, 245.0))
    sat2 = compute_metrics(run2)["torque_saturation"]
    assert sat2["per_joint"]["lf_shoulder"] == pytest.approx(100 / 2001) and sat2["per_joint"]["lh_hock"] == 0.0


def _flat(d, prefix=""):
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and k != "units":
            yield from _flat(v, key + ".")
        else:
            yield key, v


def test_every_metrics_key_has_a_unit():
    import re

    from drake_gait.report import UNITS

    run, _ = _two_band_run()
    m = compute_metrics(run)
    names = "|".join(GAITS + JOINT_NAMES + LEGS + ("overall",))

    def pattern(unit_key):
        # <gait>, <joint>, <leg>, <overall|gait> and nested alternatives stand for the names
        out, i = "", 0
        while i < len(unit_key):
            if unit_key[i] == "<":
                depth, j = 0, i
                while True:
                    depth += {"<": 1, ">": -1}.get(unit_key[j], 0)
                    if depth == 0:
                        break
                    j += 1
                out += r"[\w.]+"
                i = j + 1
            else:
                out += re.escape(unit_key[i])
                i += 1
        return re.compile(out + "$")

    patterns = [pattern(k) for k in UNITS]
    # a band not reached is null: its unit is that of the fields it would hold
    def parent(unit_key):  # the key without its last part (a dot outside <...>)
        depth, cut = 0, -1
        for i, ch in enumerate(unit_key):
            depth += {"<": 1, ">": -1}.get(ch, 0)
            if ch == "." and depth == 0:
                cut = i
        return unit_key[:cut] if cut > 0 else None

    prefixes = [pattern(parent(k)) for k in UNITS if parent(k)]
    assert m["units"] == UNITS
    flat = dict(_flat(m))
    for key, value in flat.items():
        if key == "units":
            continue
        ok = any(p.match(key) for p in patterns) or (value is None and any(p.match(key) for p in prefixes))
        assert ok, f"metrics.json key {key} has no unit"
    assert set(names.split("|")) >= {"walk", "lf_shoulder", "lf"}


def test_report_files_of_a_known_run(tmp_path):
    import csv

    from drake_gait.report import ARTEFACTS, comparison, write_report

    run, _ = _two_band_run()
    run.fall = FallMonitor(FallCriterion(), fallen=True, time=float(run.t[-1]), reason="trunk pitch")
    files = write_report(run, tmp_path)
    for name in ("torque.png", "trunk.png", "speed.png", "footfalls.png", "logs.csv"):
        assert files[name].stat().st_size > 0, name
    with files["logs.csv"].open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(run.t)
    assert float(rows[50]["torque_lf_shoulder_nm"]) == 250.0 and float(rows[150]["torque_lf_shoulder_nm"]) == 240.0
    assert float(rows[-1]["t_s"]) == pytest.approx(4.0) and float(rows[-1]["command_mps"]) == pytest.approx(2.69)
    assert float(rows[1]["q_measured_rh_hock_rad"]) == pytest.approx(-0.02)
    assert {"trunk_pitch_rad", "contact_measured_lf", "stance_desired_rh", "likelihood_walk"} <= set(rows[0])
    index = files["index.html"].read_text()
    assert 'href="diagram.svg"' in index or "diagram.dot" in index
    assert "logs.csv" in index and "torque.png" in index and "trunk.png" in index
    assert set(files) <= set(ARTEFACTS) - {"animation.html"}
    # the comparison's new rows, from two runs with known numbers
    m = json.loads(files["metrics.json"].read_text())
    side = comparison({"a": m, "b": m})
    assert side["a"]["joint_rms_error_rad"] == pytest.approx(m["joint_rms_error_rad"]["overall"])
    assert side["a"]["speed_ratio"] == pytest.approx(0.5 / m["mean_speed_mps"]["overall"]["commanded"])
    assert side["a"]["torque_saturation"] == pytest.approx(500 / (12 * 2001))
    assert side["a"]["most_saturated_joint"] == {"joint": "lh_hock", "fraction": pytest.approx(400 / 2001)}
    assert side["a"]["bands"]["walk"]["joint_rms_error_rad"] == pytest.approx(0.02)
    assert side["a"]["bands"]["trot"]["joint_rms_error_rad"] == pytest.approx(0.1)
    from drake_gait.report import _comparison_html

    html = _comparison_html(side, {"a": "index.html", "b": "b/index.html"})
    for row in ("speed achieved / commanded", "joint RMS error (rad)", "torque at the effort limit",
                "most saturated joint", "walk: joint RMS error (rad)", "trot: footfall order",
                "rotary gallop: contact agreement"):
        assert row in html, row
    assert "lh_hock 20.0 %" in html and "0.020" in html and "0.100" in html


def test_the_fall_line_is_inside_the_time_axis():
    import matplotlib.pyplot as plt

    from drake_gait.report import _mark_fall, _time_axis

    run, _ = _two_band_run()
    run.fall = FallMonitor(FallCriterion(), fallen=True, time=float(run.t[-1]), reason="trunk pitch")
    fig, ax = plt.subplots()
    _mark_fall(ax, run)
    _time_axis(ax, run)
    lo, hi = ax.get_xlim()
    assert lo == 0.0 and hi > run.fall.time + 0.1  # room after the run's last sample, where it fell
    plt.close(fig)
