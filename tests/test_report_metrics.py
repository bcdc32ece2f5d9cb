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
