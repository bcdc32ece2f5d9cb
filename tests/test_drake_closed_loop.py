"""The generator systems inside the scenario diagram (speed source -> generator -> quadruped plant)."""

import dataclasses
from pathlib import Path

import numpy as np

from drake_gait.core import generate
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"


def _short(name: str, duration: float = 0.3):
    return dataclasses.replace(load_scenario(DIAGRAMS / f"{name}.yaml"), duration=duration)


def test_python_and_fmu_generators_drive_the_robot_identically():
    python = simulate(_short("walk"), record=False)
    fmu = simulate(_short("walk_fmu"), record=False)
    # the C FMU and the numpy core agree to round-off, sample for sample, with the same timing...
    np.testing.assert_allclose(fmu.desired_state, python.desired_state, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(fmu.stance, python.stance)
    # ...so the plant moves the same way
    np.testing.assert_allclose(fmu.trunk, python.trunk, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fmu.q_measured, python.q_measured, rtol=0, atol=1e-9)


def test_logged_references_are_the_generators_samples():
    run = simulate(_short("speed_step", 0.2), record=False)
    params = run.loaded.gait_params
    t = np.arange(int(round(0.2 / params.sample_period)) + 1) * params.sample_period
    traj = generate(run.loaded.profile(t), params)
    # a log at t_k holds the outputs before that instant's update: sample k - 1 (sample 0 at t0)
    k = np.round(run.t / params.sample_period).astype(int)
    prev = np.maximum(k - 1, 0)
    np.testing.assert_allclose(run.q_desired, traj.q[prev], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(run.stance, traj.stance[prev].astype(float))
    np.testing.assert_allclose(run.command, run.loaded.profile(run.t), rtol=0, atol=1e-12)
