"""Closed-loop locomotion on the simulated quadruped (SAP, 1 ms): walk, trot, the paper's ramp,
the free-floating base, the explicit PD option and the fall monitor.

Every run goes through ``drake_gait.run.simulate`` on a scenario file of ``diagrams/`` (with overrides
for the duration or the controller), the path ``drake-gait run`` takes. Every metric comes from the
plant's contact results (FootContactSensor) and the trunk pose; the generator's desired stance is only
the reference the measured contact is compared with. The bounds are measured values rounded down, not
targets: the paper's open-loop references hop on Table 3's segments (experiments/locomotion/findings.md,
findings 1-3, explains why), and the tests marked xfail state the brief's targets this configuration
does not reach. The stance layer beyond the paper (``controller: !StanceLayer``) is tested in
tests/test_locomotion_balanced.py.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_gait import metrics as M
from drake_gait.closed_loop import (
    PlantConfig,
    add_fall_monitor,
    build_closed_loop,
    initialize,
    trajectory_generator,
)
from drake_gait.core.generator import generate
from drake_gait.core.params import GaitParams
from drake_gait.run import simulate, speed_source
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"
PARAMS = GaitParams()
SETTLE = 1.0  # s discarded at the start of constant-speed runs


def _scenario(name, duration=None, overrides=None):
    """The scenario file ``name`` with ``overrides``, simulated for its first ``duration`` s (the profile
    keeps its own length: the first 6 s of the 20 s ramp, not a ramp compressed into 6 s as the
    ``duration`` key would make it)."""
    loaded = load_scenario(DIAGRAMS / f"{name}.yaml", overrides)
    return loaded if duration is None else dataclasses.replace(loaded, duration=duration)


def _run(name, duration=None, overrides=None, generator=None):
    return simulate(_scenario(name, duration, overrides), record=False, generator=generator)


def _steady(run):
    sel = run.t >= SETTLE
    return sel, M.mean_speed(run.t[sel], run.column("x")[sel])


@pytest.fixture(scope="module")
def walk():
    return _run("walk", 3.0)


@pytest.fixture(scope="module")
def trot():
    return _run("trot", 3.0)


@pytest.fixture(scope="module")
def ramp():
    return _run("paper_ramp")


def test_walk_moves_forward_upright(walk):
    assert not walk.fall.fallen, walk.fall.reason
    sel, v = _steady(walk)
    assert v > 0.4  # measured 0.58 m/s for a 1.19 m/s command (the feet slip: findings 2-3)
    assert np.abs(walk.column("pitch")[sel]).max() < np.radians(10.0)
    agree = M.contact_agreement(walk.contact[sel], walk.stance[sel])
    assert agree["overall"] >= 0.5  # measured 0.58
    assert min(agree["per_foot"].values()) >= 0.4  # measured LF 0.487
    # no wall-clock bound here: speed depends on the machine's load (benchmarks/bench_drake.py measures it)


def test_trot_moves_forward_upright(trot):
    assert not trot.fall.fallen, trot.fall.reason
    sel, v = _steady(trot)
    assert v > 0.6  # measured 0.87 m/s for 2.69 m/s
    assert np.abs(trot.column("pitch")[sel]).max() < np.radians(35.0)  # measured 28 deg (fall: 40 deg)
    agree = M.contact_agreement(trot.contact[sel], trot.stance[sel])
    assert agree["overall"] >= 0.5  # measured 0.59


@pytest.mark.xfail(strict=True, reason="paper references hop on Table 3's legs: contact agreement ~0.6, not 0.9")
def test_walk_and_trot_reach_ninety_percent_contact_agreement(walk, trot):
    for run in (walk, trot):
        sel = run.t >= SETTLE
        assert M.contact_agreement(run.contact[sel], run.stance[sel])["overall"] >= 0.9


def test_ramp_survives_walk_and_trot_bands_moving_forward(ramp):
    bands = M.band_summary(ramp.t, ramp.command, ramp.column("x"), ramp.contact, ramp.stance, PARAMS,
                           height=ramp.foot_height)
    trot_end = bands["trot"]["window"][1]
    assert not ramp.fall.fallen or ramp.fall.time > trot_end, ramp.fall.reason
    assert bands["walk"]["mean_speed"] > 0.1  # measured 0.23 m/s (mean command 0.55)
    assert bands["trot"]["mean_speed"] > 0.5  # measured 0.94 m/s (mean command 2.57)
    assert bands["walk"]["contact_agreement"]["overall"] >= 0.42  # measured 0.47
    assert bands["trot"]["contact_agreement"]["overall"] >= 0.55  # measured 0.60


@pytest.mark.xfail(strict=True, reason="measured footfall order does not follow Table 2 (experiments/locomotion/findings.md)")
@pytest.mark.parametrize("gait_run", ["walk", "trot"])
def test_constant_speed_footfall_order_is_table2(gait_run, request):
    run = request.getfixturevalue(gait_run)
    order = M.footfall_order(run.contact, run.t, (SETTLE, run.t[-1]), height=run.foot_height)
    assert order == M.expected_order(gait_run)


@pytest.mark.xfail(strict=True, reason="measured footfall order does not follow Table 2 in every band")
def test_ramp_footfall_order_is_table2_in_every_band(ramp):
    bands = M.band_summary(ramp.t, ramp.command, ramp.column("x"), ramp.contact, ramp.stance, PARAMS,
                           height=ramp.foot_height)
    for gait, summary in bands.items():
        assert summary is not None, f"{gait} band not reached"
        assert summary["footfall_order"] == summary["expected_order"], gait


def test_ramp_first_failure_is_a_pitch_fall_after_the_trot_band(ramp):
    # documented behaviour of the paper-faithful configuration: it pitches over at gallop-range
    # speeds (measured at 17.44 s in the report); this pins it so that a change is noticed
    edges = M.band_edges(PARAMS)
    assert ramp.fall.fallen
    assert "pitch" in ramp.fall.reason
    v_at_fall = float(np.interp(ramp.fall.time, ramp.t, ramp.command))
    assert v_at_fall > edges["trot"][1]


@pytest.mark.xfail(strict=True, reason="the paper-faithful loop pitches over at canter/gallop speeds")
def test_ramp_never_falls(ramp):
    assert not ramp.fall.fallen


def test_free_base_rolls_over_early():
    run = _run("free_base", 6.0)
    assert run.fall.fallen
    assert "roll" in run.fall.reason
    assert run.fall.time < 6.0  # measured 3.5 s, in the walk band
    assert np.abs(run.column("roll")).max() > 0.6


def test_explicit_pd_block_walks():
    run = _run("walk", 2.0, {"controller": {"_tag": "!ExplicitPd"}})
    assert not run.fall.fallen, run.fall.reason
    _, v = _steady(run)
    assert v > 0.2  # measured 0.37 m/s with the default explicit gains


def test_explicit_pd_at_the_paper_gains_diverges_and_the_monitor_says_so():
    # eq (27)'s gains as an explicit block at 1 ms (effort limits lifted so that saturation does
    # not hide it): kd * dt / I = 2500 * 0.001 / 0.1 >> 2, the explicit update is unstable
    run = _run("walk", 0.5, {"controller": {"_tag": "!ExplicitPd", "kp": 15000.0, "kd": 2500.0},
                             "plant.effort_scale": 1000.0})
    assert run.fall.fallen
    assert "diverged" in run.fall.reason
    assert run.fall.time < 0.1


def test_fall_monitor_stops_a_fallen_robot_with_a_reason():
    traj = generate(np.zeros(1001), PARAMS)
    builder = DiagramBuilder()
    loop = build_closed_loop(builder, PlantConfig(initial_height=0.15), trajectory_generator(traj), PARAMS)
    simulator = Simulator(builder.Build())
    initialize(loop, simulator.get_mutable_context())
    monitor = add_fall_monitor(simulator, loop)
    status = simulator.AdvanceTo(1.0)
    assert monitor.fallen
    assert "trunk height" in monitor.reason or "touches the ground" in monitor.reason
    assert status.reason().name == "kReachedTerminationCondition"
    assert simulator.get_context().get_time() < 0.1
    assert "pitch" in monitor.criterion.describe()


def test_the_gait_generator_system_drives_the_same_loop_as_the_offline_reference():
    # the Drake GaitGenerator (systems/) and the TrajectorySource stand-in (closed_loop.trajectory_generator,
    # given to run.simulate in its place) give one physics: equal to round-off at first (the hopping gait
    # then amplifies round-off, so only 0.3 s is compared). The plant's unsampled output ports
    # (PlantConfig.sampled_output_ports = False) let its step at t_k read the generator's sample k, as the
    # first-order-hold stand-in does
    fine = {"log_period": 0.001}
    _, _, v = speed_source(_scenario("walk", 0.3))
    system_run = _run("walk", 0.3, fine)
    offline_run = _run("walk", 0.3, fine, generator=trajectory_generator(generate(v, PARAMS), hold="foh"))
    np.testing.assert_allclose(system_run.trunk[:10], offline_run.trunk[:10], atol=1e-9)
    pose = [0, 2, 4]  # x, z, pitch
    np.testing.assert_allclose(system_run.trunk[:, pose], offline_run.trunk[:, pose], atol=2e-3)
    # loggers publish before the generator's update at t_k: the system's stance log shows sample
    # k-1 where the stand-in's shows sample k
    np.testing.assert_array_equal(system_run.stance[1:], offline_run.stance[:-1])
    np.testing.assert_allclose(system_run.likelihoods[1:], offline_run.likelihoods[:-1], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(system_run.contact[:10], offline_run.contact[:10])
    # with Drake's sampled output ports the plant reads the previous sample: the zero-order-hold
    # stand-in reproduces that loop instead
    sampled = {"log_period": 0.001, "plant.sampled_output_ports": True}
    system_run = _run("walk", 0.05, sampled)
    offline_run = _run("walk", 0.05, sampled, generator=trajectory_generator(generate(v, PARAMS), hold="zoh"))
    np.testing.assert_allclose(system_run.trunk[:10], offline_run.trunk[:10], atol=1e-9)
