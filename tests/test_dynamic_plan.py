"""The dynamic retargeting (drake_gait/control/dynamic_plan.py): its model against Drake's, its plan's constraints,
its config's errors, a window from a measured state, and a trot through the receding window
(drake_gait/control/receding.py) on the planar base."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from drake_gait.closed_loop import ground_stiffness
from drake_gait.control.dynamic_plan import DynamicPlanConfig
from drake_gait.control.planar_dynamics import build, check
from drake_gait.model import add_quadruped
from drake_gait.robots import table3


def _plant():
    plant = MultibodyPlant(0.0)
    model = add_quadruped(plant, "planar")
    plant.Finalize()
    return plant, model


def _window_parts(trot):
    """The trot fixture's scenario, Table 3's spec, the planar model, the dynamic plan's config and its plan."""
    loaded, run, _ = trot
    spec = table3()
    plant, model = _plant()
    return (loaded, spec, build(plant, model, spec), loaded.scenario.controller.dynamic_plan,
            run.diagram.GetSubsystemByName("stack").plan.dynamic)


def test_the_casadi_model_is_drakes():
    # M, C v, tau_g, the feet, their Jacobians, the COM and the inverse dynamics over 20 random states
    assert check() < 1e-9


def test_config_errors_are_one_line_and_name_the_key():
    DynamicPlanConfig().validate()
    with pytest.raises(ValueError, match=r"^dynamic_plan.knot = 0.0 is invalid: must be in \[0.005, 0.05\] s "
                                         r"\(DynamicPlanConfig\)$"):
        DynamicPlanConfig(knot=0.0).validate()
    with pytest.raises(ValueError, match=r"^dynamic_plan.step = 2.0 is invalid: must be within \(0, window = 1.2\]"):
        DynamicPlanConfig(step=2.0).validate()
    with pytest.raises(ValueError, match=r"^x.enabled = 'yes' is invalid: must be true or false"):
        DynamicPlanConfig(enabled="yes").validate("x")
    with pytest.raises(ValueError, match=r"^dynamic_plan.landing_speed = nan is invalid: must be > 0 m/s"):
        DynamicPlanConfig(landing_speed=float("nan")).validate()
    with pytest.raises(ValueError, match=r"^dynamic_plan.min_load = 0.5 is invalid: must be in \[0, 0.25\] \(a fraction"):
        DynamicPlanConfig(min_load=0.5).validate()
    with pytest.raises(ValueError, match=r"^dynamic_plan.speed_reference = -1.0 is invalid: must be in \[0, 10\] m/s"):
        DynamicPlanConfig(speed_reference=-1.0).validate()
    with pytest.raises(ValueError, match=r"^dynamic_plan.compliant_ground = 1 is invalid: must be true or false"):
        DynamicPlanConfig(compliant_ground=1).validate()
    with pytest.raises(ValueError, match=r"^dynamic_plan.landing_steps = 0 is invalid: must be an integer in \[1, 10\]"):
        DynamicPlanConfig(landing_steps=0).validate()
    from drake_gait.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match="controller.dynamic_plan.friction"):
        load_scenario("diagrams/trot_stack.yaml", {"controller.dynamic_plan.friction": -1.0})


def test_the_swing_floor_clears_the_landing_steps_before_a_touchdown():
    from drake_gait.control.dynamic_plan import swing_floor

    stance = np.array([1, 1] + [0] * 10 + [1, 1], bool)[:, None]
    one, three = swing_floor(stance, 0.03)[:, 0], swing_floor(stance, 0.03, 3)[:, 0]
    assert one[11] == 0.0 and one[10] > 0.02  # the swing's last knot: the landing bound's
    np.testing.assert_array_equal(three[9:12], 0.0)  # its last three
    np.testing.assert_array_equal(three[:9], one[:9])
    assert 0.0299 < one.max() <= 0.03 and (one[stance[:, 0]] == 0.0).all()


def test_the_speed_weight_below_the_reference_counts_the_relative_error():
    from drake_gait.control.dynamic_plan import speed_weights

    w = speed_weights([0.0, 0.4, 0.8, 1.6, 3.2, -0.8], 0.3, 1.6)
    # 9x at a third of the reference and below, (1.6 / v)^2 between, the weight itself from the reference up
    assert w == pytest.approx([2.7, 2.7, 1.2, 0.3, 0.3, 1.2])
    # 0.1 m/s off at 0.8 m/s costs as 0.2 m/s off at 1.6 m/s
    assert w[2] * 0.1 ** 2 == pytest.approx(w[3] * 0.2 ** 2)


@pytest.fixture(scope="module")
def trot():
    """The 2.69 m/s trot, 3 s, through the stack on the dynamic plan with the receding window
    (diagrams/trot_receding_stack.yaml; one run for this module's plan tests and the window's): (loaded scenario,
    run, metrics)."""
    from drake_gait.report import compute_metrics
    from drake_gait.run import simulate
    from drake_gait.scenario import load_scenario

    loaded = load_scenario("diagrams/trot_receding_stack.yaml", {"duration": 3.0, "meshcat.record": False})
    run = simulate(loaded)
    return loaded, run, compute_metrics(run)


@pytest.mark.slow
def test_a_trot_plan_keeps_its_constraints_near_the_generators_joints(trot):
    loaded, run, _ = trot
    spec = table3()
    plant, model = _plant()
    cfg = loaded.scenario.controller.dynamic_plan
    dyn = run.diagram.GetSubsystemByName("stack").plan.dynamic
    assert dyn is not None and dyn.t[-1] >= 3.0
    assert dyn.not_solved == []
    assert dyn.residual < 1e-4  # N: the base's rows of the dynamics hold
    assert dyn.deviation < 0.2  # rad: the bound per band (the kinematic plan's is 0.12)
    effort = np.concatenate([np.asarray(leg.effort, dtype=float) for leg in spec.legs])
    assert np.all(np.abs(dyn.tau[1:]) <= effort * (1 + 1e-6))
    pm = build(plant, model, spec)
    feet = np.array([np.asarray(pm.feet(q)) for q in dyn.q])  # (n, 2, 4)
    r, h = spec.foot_radius, cfg.knot
    down = dyn.stance
    # a foot down sits its load's deflection deep on the compliant ground (closed_loop.ground_stiffness)
    sink = dyn.forces[:, 1::2] / ground_stiffness(loaded.scenario.plant) if cfg.compliant_ground else 0.0
    np.testing.assert_allclose((feet[:, 1, :] + sink)[1:][down[1:]], r, atol=1e-6)  # (knot 0 records no force)
    assert np.all(feet[:, 1, :][~down] >= r - 1e-6)
    both = down[1:] & down[:-1]
    np.testing.assert_allclose(np.diff(feet[:, 0, :], axis=0)[both], 0.0, atol=1e-6)  # no slip
    land = down[1:] & ~down[:-1]
    step = np.abs(np.diff(feet, axis=0)).transpose(0, 2, 1)[land]  # (landings, 2)
    assert np.all(step <= cfg.landing_speed * h + 1e-6)
    fx, fz = dyn.forces[:, 0::2], dyn.forces[:, 1::2]
    assert np.all(np.abs(fx) <= cfg.friction * fz + 1e-6)
    assert np.all(fz[1:][down[1:]] >= cfg.min_load * spec.mass * 9.81 - 1e-6)  # a foot down carries its share
    assert np.all(np.abs(dyn.forces[1:].reshape(-1, 4, 2)[~down[1:]]) < 1e-6)


@pytest.mark.slow
def test_a_trot_through_the_receding_window_stays_up_on_its_feet(trot):
    # trot_receding_stack.yaml (stance_stride 0.28 m, min_load 0.1, compliant_ground, a window every 2 knots and
    # when a stance foot is 2 mm up, the swing legs' PD at 12 Hz): measured 0.92 0.95 0.88 0.96 at 0.92 of the
    # command, joints 0.134 rad, 80 windows all solved; every 3 knots alone and one PD (session 18): 0.89 0.98 0.89
    # 0.98 at 0.93, joints 0.133, 51 windows; on a rigid ground in the plan 0.88 0.97 0.87
    # 0.97 at 0.90, joints 0.160. At stance_stride 0.48 without min_load (session 14): 0.86
    # 0.97 0.86 0.96 at 0.79, joints 0.167. The stack on the same dynamic plan without the window (the 3 s trot of
    # commit 6af2f2f): 0.89 0.92 0.91 0.91 at 0.76; on the kinematic plan (4 s): 0.75 0.73 0.68 0.72 at 0.33
    _, run, m = trot
    agreement = list(m["contact_agreement"]["per_foot"].values())
    x = run.column("x")
    speed = (x[-1] - x[0]) / (run.t[-1] - run.t[0]) / float(run.command.mean())
    solves, failed = run.extras["mpc_solves"], run.extras["mpc_failures"]
    print(f"receding window, 3 s trot: fall {m['fall_time']}, agreement {np.round(agreement, 2).tolist()}, speed "
          f"{speed:.2f} of the command, joints {m['joint_rms_error_rad']['overall']:.3f} rad, windows {solves} "
          f"({failed} not solved)")
    assert m["fall_time"] is None
    assert min(agreement) >= 0.85
    assert speed >= 0.85
    assert m["joint_rms_error_rad"]["overall"] < 0.2
    assert solves >= int(3.0 / 0.06) and failed <= 0.05 * solves


@pytest.mark.slow
def test_a_window_from_a_measured_state_off_the_plan_solves_and_lands_its_feet(trot):
    # a receding window (drake_gait/control/receding.py) starts from the simulation's state: here the
    # plan's at a knot where a foot lands next, with the trunk 8 mm higher (its stance feet off the ground)
    import casadi as ca

    from drake_gait.control.dynamic_plan import WindowProblem, swing_floor

    loaded, spec, pm, cfg, dyn = _window_parts(trot)
    n = 10
    a = int(np.flatnonzero((dyn.stance[1:] & ~dyn.stance[:-1]).any(axis=1))[5])  # knot a + 1: a landing
    sl = np.arange(a, a + n + 1)
    q0, v0 = dyn.q[a].copy(), dyn.v[a].copy()
    q0[pm.base_start + 1] += 0.008
    stance = dyn.stance[sl]
    floor = swing_floor(stance, cfg.clearance)
    k = ground_stiffness(loaded.scenario.plant)
    prob = WindowProblem(pm, spec, cfg, n, k)
    q, v, f, status = prob.solve(dyn.q_generator[sl], np.full(n + 1, 2.69), stance, floor, (q0, v0),
                                 (dyn.q[sl], dyn.v[sl], dyn.forces[sl]), (0.0, 0.0, 0.0), measured=True)
    assert status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    np.testing.assert_allclose(q[0], q0, atol=1e-8)
    np.testing.assert_allclose(v[0], v0, atol=1e-8)
    feet = np.array([np.asarray(pm.feet(qk)) for qk in q])
    sink = f[:, 1::2] / k if cfg.compliant_ground else 0.0
    np.testing.assert_allclose((feet[:, 1, :] + sink)[1:][stance[1:]], spec.foot_radius, atol=1e-6)
    # the cost is the sum of squares of its residuals (WindowProblem.cost_residuals, a Gauss-Newton model's)
    o = prob.opti
    cost = float(o.value(o.f))
    assert cost > 0.0
    assert float(o.value(ca.sumsqr(prob.cost_residuals))) == pytest.approx(cost, rel=1e-9)
    # the measured window alone may not be solved as a plan's: the same start refused without `measured`
    _, _, _, status = prob.solve(dyn.q_generator[sl], np.full(n + 1, 2.69), stance, floor, (q0, v0),
                                 (dyn.q[sl], dyn.v[sl], dyn.forces[sl]), (0.0, 0.0, 0.0))
    assert status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@pytest.mark.slow
def test_a_window_tables_affine_model_is_the_windows_first_order_response(trot):
    # drake_gait/control/window_table.py: the window solved at the plan's state and its derivatives in the start
    # (the KKT system with its active rows held) predict the window re-solved from a nearby measured state; the
    # model's error is second order (it shrinks 5x faster than the step)
    from drake_gait.control.dynamic_plan import WindowProblem, swing_floor
    from drake_gait.control.receding import window_guess
    from drake_gait.control.window_table import window_table

    loaded, spec, pm, cfg, dyn = _window_parts(trot)
    prob = WindowProblem(pm, spec, cfg, 10, ground_stiffness(loaded.scenario.plant))
    floor = swing_floor(dyn.stance, cfg.clearance, cfg.landing_steps)
    table = window_table(prob, dyn, floor, 2, last=4)
    assert list(table.starts) == [0, 2, 4] and table.not_solved == 0
    assert table.w.shape == (3, 3, 2 * pm.nq + 20) and table.dw.shape == (3, 3, 2 * pm.nq + 20, 2 * pm.nq)
    a, nq = 4, pm.nq
    x0 = np.concatenate([dyn.q[a], dyn.v[a]])
    np.testing.assert_allclose(table.window(a, x0, 1.0), table.w[2])  # at the plan's state: the solution
    np.testing.assert_allclose(table.window(5, x0, 0.3), table.w[2])  # a knot between: the window before it
    step = np.zeros(2 * nq)
    step[nq] = 0.02  # the trunk 2 cm/s faster
    step[nq + 5] = 0.1  # a joint 0.1 rad/s faster
    errors = []
    for scale in (1.0, 0.2):
        x = x0 + scale * step
        sl, guess = window_guess(dyn, a, 10, x, None)
        q, v, f, status = prob.solve(dyn.q_generator[sl], dyn.command[sl], dyn.stance[sl], floor[sl], (x[:nq], x[nq:]),
                                     guess, (0.0, 0.0, 0.0), measured=True)
        assert status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        true = np.hstack([q[1], v[1], f[1]])
        model = table.window(a, x, 1.0)[1]
        model = np.hstack([model[:2 * nq], model[2 * nq + 12:]])
        change = np.abs(true - np.hstack([table.w[2, 1, :2 * nq], table.w[2, 1, 2 * nq + 12:]])).max()
        errors.append(np.abs(true - model).max())
        assert errors[-1] < 0.25 * change
    assert errors[1] < errors[0] / 10.0
    # start_states: a window solved and linearised about a given state instead of the plan's
    moved = x0 + 0.2 * step
    other = window_table(prob, dyn, floor, 2, last=4, start_states={4: moved})
    np.testing.assert_allclose(other.x0[2], moved)
    np.testing.assert_allclose(other.w[2, 0, :2 * nq], moved, atol=1e-6)
    np.testing.assert_allclose(other.x0[:2], table.x0[:2])


def test_a_foot_at_rest_sits_its_load_over_the_ground_stiffness_deep():
    # closed_loop.ground_stiffness, the compliant ground the plan assumes (dynamic_plan.compliant_ground): a
    # 5.25 kg sphere with the feet's contact properties resting on the loop's ground, SAP at the loop's time step
    from pydrake.geometry import ProximityProperties, Sphere
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_gait.closed_loop import PlantConfig, _add_ground

    config = PlantConfig()
    c = config.contact_params()
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=config.time_step, discrete_contact_approximation="sap",
                                                      contact_model="point",
                                                      sap_near_rigid_threshold=config.sap_near_rigid_threshold),
                                 builder)
    mass, r = 5.25, table3().foot_radius
    body = plant.AddRigidBody("foot", SpatialInertia.SolidSphereWithMass(mass, r))
    props = ProximityProperties()
    props.AddProperty("material", "point_contact_stiffness", c.stiffness)
    props.AddProperty("material", "hunt_crossley_dissipation", c.dissipation)
    props.AddProperty("material", "relaxation_time", c.relaxation_time)
    props.AddProperty("material", "coulomb_friction", CoulombFriction(c.friction, c.friction))
    plant.RegisterCollisionGeometry(body, RigidTransform(), Sphere(r), "foot", props)
    _add_ground(plant, config)
    plant.Finalize()
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetFreeBodyPose(ctx, body, RigidTransform([0.0, 0.0, r]))
    sim.AdvanceTo(1.0)
    depth = r - plant.EvalBodyPoseInWorld(ctx, body).translation()[2]
    print(f"depth {depth * 1e3:.3f} mm: k depth {depth * ground_stiffness(config):.2f} N for m g {mass * 9.81:.2f} N")
    assert depth * ground_stiffness(config) == pytest.approx(mass * 9.81, rel=0.02)
