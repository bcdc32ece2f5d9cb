"""The receding window (drake_gait/control/receding.py): its config's errors and when a window is solved. The trot
through it is in tests/test_dynamic_plan.py (one run for the plan's tests and the window's)."""

from __future__ import annotations

import pytest

from drake_gait.control.receding import RecedingConfig, window_due


def test_config_errors_are_one_line_and_name_the_key():
    RecedingConfig().validate()
    with pytest.raises(ValueError, match=r"^receding.knots = 1 is invalid: must be an integer in \[2, 200\] "
                                         r"\(RecedingConfig\)$"):
        RecedingConfig(knots=1).validate()
    with pytest.raises(ValueError, match=r"^receding.every = 40 is invalid: must be at most knots = 30"):
        RecedingConfig(every=40).validate()
    with pytest.raises(ValueError, match=r"^x.joint_frequency = inf is invalid: must be in \(0, 50\] Hz"):
        RecedingConfig(joint_frequency=float("inf")).validate("x")
    with pytest.raises(ValueError, match=r"^receding.swing_frequency = -1.0 is invalid: must be in \[0, 50\] Hz"):
        RecedingConfig(swing_frequency=-1.0).validate()
    with pytest.raises(ValueError, match=r"^receding.lift_resolve = 0.1 is invalid: must be in \[0, 0.05\] m \(0: off\)"):
        RecedingConfig(lift_resolve=0.1).validate()
    with pytest.raises(ValueError, match=r"^receding.policy = 'tables' is invalid: must be 'solve' or 'table'"):
        RecedingConfig(policy="tables").validate()
    with pytest.raises(ValueError, match=r"^receding.table_gain = 1.5 is invalid: must be in \[0, 1\]"):
        RecedingConfig(table_gain=1.5).validate()
    with pytest.raises(ValueError, match=r"^receding.table_trust = -0.1 is invalid: must be in \[0, 10\] rad"):
        RecedingConfig(table_trust=-0.1).validate()
    with pytest.raises(ValueError, match=r"^receding.lift_resolve = 0.002 is invalid: must be 0 under policy 'table'"):
        RecedingConfig(policy="table", lift_resolve=0.002).validate()
    from drake_gait.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match=r"controller.receding.enabled' \(from override\) = True is invalid: the "
                                            r"receding window re-solves the dynamic plan, so it needs "
                                            r"controller.dynamic_plan.enabled: true"):
        load_scenario("diagrams/trot_stack.yaml", {"controller.receding.enabled": True})


def test_a_window_is_due_every_few_knots_and_when_a_stance_foot_is_up():
    down, up = [True, False, False, True], [0.0, 0.05, 0.0, 0.003]  # RH down by the schedule, 3 mm up
    assert window_due(3, 3, down, [0.0] * 4, 0.0)  # the regular solve
    assert not window_due(1, 3, down, up, 0.0)  # lift_resolve off
    assert window_due(1, 3, down, up, 0.002)  # RH is 3 mm up
    assert not window_due(1, 3, down, up, 0.004)  # ... under 4 mm
    assert not window_due(1, 3, [True, False, False, False], up, 0.002)  # only the swing foot (LH) is up
    assert not window_due(0, 3, down, up, 0.002)  # the knot of the last solve
