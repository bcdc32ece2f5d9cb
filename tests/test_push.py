"""The scenario's ``push`` key: a horizontal force on the trunk over a window, through ``drake-gait run``'s simulate."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_gait.disturbance import PushConfig, TrunkPush
from drake_gait.model import add_quadruped
from drake_gait.run import simulate
from drake_gait.scenario import ScenarioError, load_scenario


def test_push_force_is_on_only_inside_its_window():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.001)
    model = add_quadruped(plant, base="planar")
    plant.Finalize()
    push = TrunkPush(plant.GetBodyByName("trunk", model), PushConfig(start=0.5, duration=0.2, force_x=-40.0))
    ctx = push.CreateDefaultContext()
    for t, expected in ((0.49, 0.0), (0.5, -40.0), (0.69, -40.0), (0.7, 0.0)):
        ctx.SetTime(t)
        (f,) = push.get_output_port().Eval(ctx)
        assert f.F_Bq_W.translational()[0] == pytest.approx(expected)
        assert f.body_index == plant.GetBodyByName("trunk", model).index()


@pytest.mark.parametrize("key,value,rule", [("push.start", -1.0, ">= 0 s"), ("push.duration", 0.0, "> 0 s"),
                                            ("push.force_x", float("nan"), "finite")])
def test_bad_push_is_named(key, value, rule):
    with pytest.raises(ScenarioError, match=rf"'{key}'.*{rule}"):
        load_scenario("diagrams/walk.yaml", {key: value, "push.force_x" if key != "push.force_x" else "push.start": 1.0})


def test_forward_push_moves_the_trunk_ahead_of_the_unpushed_run():
    base = {"duration": 1.2, "meshcat.record": False}
    free = simulate(load_scenario("diagrams/walk.yaml", base))
    pushed = simulate(load_scenario("diagrams/walk.yaml", {**base, "push.start": 0.5, "push.duration": 0.2,
                                                           "push.force_x": 150.0}))
    assert not free.fall.fallen
    i = np.searchsorted(free.t, 0.49)
    # identical up to the push, ahead after it (150 N on 21 kg for 0.2 s: ~1.4 m/s of impulse)
    assert pushed.trunk[i, 0] == pytest.approx(free.trunk[i, 0], abs=1e-9)
    assert pushed.extras["final_trunk_x"] > free.extras["final_trunk_x"] + 0.05
