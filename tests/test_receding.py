"""The receding window (drake_gait/control/receding.py): its config's errors and a trot through it on the planar
base (the dynamic plan re-solved from the measured state every 60 ms)."""

from __future__ import annotations

import numpy as np
import pytest

from drake_gait.control.receding import RecedingConfig


def test_config_errors_are_one_line_and_name_the_key():
    RecedingConfig().validate()
    with pytest.raises(ValueError, match=r"^receding.knots = 1 is invalid: must be an integer in \[2, 200\] "
                                         r"\(RecedingConfig\)$"):
        RecedingConfig(knots=1).validate()
    with pytest.raises(ValueError, match=r"^receding.every = 40 is invalid: must be at most knots = 30"):
        RecedingConfig(every=40).validate()
    with pytest.raises(ValueError, match=r"^x.joint_frequency = inf is invalid: must be in \(0, 50\] Hz"):
        RecedingConfig(joint_frequency=float("inf")).validate("x")
    from drake_gait.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match=r"controller.receding.enabled' \(from override\) = True is invalid: the "
                                            r"receding window re-solves the dynamic plan, so it needs "
                                            r"controller.dynamic_plan.enabled: true"):
        load_scenario("diagrams/trot_stack.yaml", {"controller.receding.enabled": True})


@pytest.mark.slow
def test_a_trot_through_the_receding_window_stays_up_on_its_feet():
    # the 2.69 m/s trot, 3 s: measured 0.86 0.97 0.86 0.96 at 0.79 of the command, joints 0.167 rad (over 2 s the
    # right front foot's start weighs more: 0.84); the stack on the dynamic plan without the window: 0.89 0.92 0.91
    # 0.91 at 0.76
    from drake_gait.report import compute_metrics
    from drake_gait.run import simulate
    from drake_gait.scenario import load_scenario

    run = simulate(load_scenario("diagrams/trot_stack.yaml", {
        "duration": 3.0, "meshcat.record": False, "controller.dynamic_plan.enabled": True,
        "controller.receding.enabled": True}))
    m = compute_metrics(run)
    agreement = list(m["contact_agreement"]["per_foot"].values())
    x = run.column("x")
    speed = (x[-1] - x[0]) / (run.t[-1] - run.t[0]) / float(run.command.mean())
    solves, failed = run.extras["mpc_solves"], run.extras["mpc_failures"]
    print(f"receding window, 3 s trot: fall {m['fall_time']}, agreement {np.round(agreement, 2).tolist()}, speed "
          f"{speed:.2f} of the command, joints {m['joint_rms_error_rad']['overall']:.3f} rad, windows {solves} "
          f"({failed} not solved)")
    assert m["fall_time"] is None
    assert min(agreement) >= 0.85
    assert speed >= 0.75
    assert m["joint_rms_error_rad"]["overall"] < 0.2
    assert solves >= int(3.0 / 0.06) and failed <= 0.05 * solves
