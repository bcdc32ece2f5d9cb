"""The receding window as a table (drake_gait/control/window_table.py, ``receding.policy: table``) in the closed
loop: a trot through it on the planar base. (Its affine model against re-solves is in test_dynamic_plan.py, beside
the trot fixture it shares.)"""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.slow
def test_a_trot_through_the_window_table_stays_up_on_its_feet():
    # receding.policy table (drake_gait/control/window_table.py): the windows solved before the run from the plan's
    # states, the loop evaluating their affine models (gain 0.25); 1.2 s of the trot (the 3 s trot measured 0.93
    # 0.97 0.88 0.96 at 1.02 of the command, joints 0.131 rad)
    from drake_gait.report import compute_metrics
    from drake_gait.run import simulate
    from drake_gait.scenario import load_scenario

    loaded = load_scenario("diagrams/trot_receding_stack.yaml",
                           {"duration": 1.2, "meshcat.record": False, "controller.receding.policy": "table",
                            "controller.receding.lift_resolve": 0.0})
    run = simulate(loaded)
    m = compute_metrics(run)
    table = run.diagram.GetSubsystemByName("stack")._table
    x = run.column("x")
    speed = (x[-1] - x[0]) / (run.t[-1] - run.t[0]) / float(run.command.mean())
    agreement = list(m["contact_agreement"]["per_foot"].values())
    print(f"window table, 1.2 s trot: fall {m['fall_time']}, {len(table.starts)} windows in {table.seconds:.0f} s "
          f"before the run ({table.not_solved} not solved), agreement {np.round(agreement, 2).tolist()}, speed "
          f"{speed:.2f}, joints {m['joint_rms_error_rad']['overall']:.3f} rad, real time {run.realtime_factor:.2f}x")
    assert m["fall_time"] is None
    assert table.not_solved == 0 and run.extras["mpc_solves"] >= int(1.2 / 0.04) and run.extras["mpc_failures"] == 0
    assert min(agreement) >= 0.85
    assert speed >= 0.85
    assert m["joint_rms_error_rad"]["overall"] < 0.2
