"""What-if: a hand on the trunk. An external wrench pulls the trunk toward the stack's own plan; does the stack then
keep its feet down as scheduled?

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/whatif/assist.py SCENARIO DURATION AXES HZ [KEY=VALUE ...]

AXES is any of ``x``, ``z``, ``p`` (pitch), e.g. ``xzp`` or ``zp``; HZ the assist's natural frequency (damping
ratio 1), with gains from the robot's mass and pitch inertia (``m w^2``, ``2 m w``; ``I w^2``, ``2 I w``), so a
gain is "the trunk held to its plan at HZ". The wrench acts at the trunk frame's origin (world frame), where the
plan's trunk pose is defined. The stack's controller does not know about it (its disturbance estimate sees it).

Why: the trot's feet are down for a third of their stance because the trunk leaves its plan (it hops 25-40 mm
over it and pitches 0.05-0.24 rad). If a held trunk brings the feet down as scheduled, the fault is in how the
stack stabilises the trunk; if the feet still lose the ground with the trunk on its plan, it is in the legs'
references or their joint control. Prints the fall, the joints against the generator's, contact agreement, the
fraction of each stance with the foot down, the speed ratio, and the assist's RMS and peak force and moment.
"""

from __future__ import annotations

import sys

import numpy as np
import yaml
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

import drake_gait.run as run_module
from drake_gait.report import compute_metrics
from drake_gait.scenario import load_scenario

_original = run_module.build_closed_loop
_SETTINGS: dict = {}
_LOG: list = []


class TrunkAssist(LeafSystem):
    """Output: a wrench on the trunk toward the plan's trunk (x, z, nose-up pitch) at the plan's sample."""

    def __init__(self, plant, model, plan, mass: float, inertia: float, axes: str, hz: float):
        super().__init__()
        self._plant, self._ctx = plant, plant.CreateDefaultContext()
        self._body = plant.GetBodyByName("trunk", model)
        self._plan = plan
        rate = np.gradient(plan.trunk, plan.dt, axis=0)
        self._rate = rate
        w = 2 * np.pi * hz
        on = np.array([a in axes for a in "xzp"], dtype=float)
        self._kp = on * np.array([mass, mass, inertia]) * w * w
        self._kd = on * np.array([mass, mass, inertia]) * 2 * w
        self._x0 = None
        self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self.DeclareAbstractOutputPort("spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
                                       self._calc)

    def _calc(self, context, output) -> None:
        self._plant.SetPositionsAndVelocities(self._ctx, self.get_input_port().Eval(context))
        pose = self._plant.EvalBodyPoseInWorld(self._ctx, self._body)
        vel = self._plant.EvalBodySpatialVelocityInWorld(self._ctx, self._body)
        R = pose.rotation().matrix()
        p = pose.translation()
        if self._x0 is None:
            self._x0 = p[0] - self._plan.trunk[0, 0]
        k = self._plan.index(context.get_time())
        meas = np.array([p[0] - self._x0, p[2], np.arctan2(R[2, 0], R[0, 0])])
        meas_rate = np.array([vel.translational()[0], vel.translational()[2], -vel.rotational()[1]])
        u = self._kp * (self._plan.trunk[k] - meas) + self._kd * (self._rate[k] - meas_rate)
        _LOG.append(u)
        f = ExternallyAppliedSpatialForce()
        f.body_index = self._body.index()
        f.p_BoBq_B = np.zeros(3)
        # nose-up moment is about -y
        f.F_Bq_W = SpatialForce(np.array([0.0, -u[2], 0.0]), np.array([u[0], 0.0, u[1]]))
        output.set_value([f])


def _build_closed_loop(builder, *args, **kwargs):
    loop = _original(builder, *args, **kwargs)
    spec = args[-1] if args else kwargs["spec"]
    assist = builder.AddSystem(TrunkAssist(loop.plant, loop.model, loop.stack.plan, spec.mass, spec.pitch_inertia,
                                           _SETTINGS["axes"], _SETTINGS["hz"]))
    assist.set_name("trunk_assist")
    builder.Connect(loop.plant.get_state_output_port(), assist.get_input_port())
    builder.Connect(assist.get_output_port(), loop.plant.get_applied_spatial_force_input_port())
    return loop


def main(argv: list[str]) -> None:
    scenario, duration, axes, hz = argv[0], float(argv[1]), argv[2], float(argv[3])
    _SETTINGS.update(axes=axes, hz=hz)
    if axes != "none":
        run_module.build_closed_loop = _build_closed_loop
    overrides = {"meshcat.record": False, "duration": duration, "controller": {"_tag": "!Stack"}}
    for item in argv[4:]:
        key, value = item.split("=", 1)
        overrides[key] = yaml.safe_load(value)
    run = run_module.simulate(load_scenario(scenario, overrides))
    m = compute_metrics(run)
    x = run.column("x")
    ratio = (x[-1] - x[0]) / (run.t[-1] - run.t[0]) / max(float(run.command.mean()), 1e-9)
    down = [round(float(np.mean(run.contact[run.stance[:, i] > 0.5, i] > 0.5)), 2) for i in range(4)]
    plan = run.diagram.GetSubsystemByName("stack").plan
    k = np.minimum(np.round(run.t / plan.dt).astype(int), len(plan.q) - 1)
    dz = 1000 * (run.column("z") - plan.trunk[k, 1])
    dp = 1000 * (-run.column("pitch") - plan.trunk[k, 2])
    u = np.array(_LOG) if _LOG else np.zeros((1, 3))
    import os

    start = float(os.environ.get("ASSIST_FROM", "nan"))
    if np.isfinite(start):
        sel = run.t >= start
        agree = [round(float(np.mean((run.contact[sel, i] > 0.5) == (run.stance[sel, i] > 0.5))), 2) for i in range(4)]
        xs = run.column("x")[sel]
        ratio_w = (xs[-1] - xs[0]) / (run.t[sel][-1] - run.t[sel][0]) / max(float(run.command[sel].mean()), 1e-9)
        joints_w = float(np.sqrt(np.mean((run.q_measured[sel] - run.q_desired[sel]) ** 2)))
        print(f"from {start} s: agreement {agree} speed ratio {ratio_w:.2f} joints {joints_w:.3f} dz mm rms "
              f"{np.sqrt(np.mean(dz[sel] ** 2)):.1f} dpitch mrad rms {np.sqrt(np.mean(dp[sel] ** 2)):.1f}")
    print(scenario, axes, hz, argv[4:], "fall", m["fall_time"], "joints", round(m["joint_rms_error_rad"]["overall"], 3),
          "agreement", [round(v, 2) for v in m["contact_agreement"]["per_foot"].values()], "down in stance", down,
          "speed ratio", round(float(ratio), 2), "dz mm rms", round(float(np.sqrt(np.mean(dz ** 2))), 1),
          "dpitch mrad rms", round(float(np.sqrt(np.mean(dp ** 2))), 1),
          "assist rms Fx Fz M", np.round(np.sqrt(np.mean(u ** 2, axis=0)), 1).tolist(),
          "peak", np.round(np.max(np.abs(u), axis=0), 1).tolist())
    if os.environ.get("PER_SECOND"):
        dx = run.column("x") - run.column("x")[0] - plan.trunk[k, 0]
        for a in np.arange(0.0, run.t[-1], float(os.environ["PER_SECOND"])):
            sel = (run.t >= a) & (run.t < a + float(os.environ["PER_SECOND"]))
            agree = [round(float(np.mean((run.contact[sel, i] > 0.5) == (run.stance[sel, i] > 0.5))), 2) for i in range(4)]
            joints = float(np.sqrt(np.mean((run.q_measured[sel] - run.q_desired[sel]) ** 2)))
            print(f"  {a:5.1f} s: command {run.command[sel].mean():.2f} agreement {agree} joints {joints:.3f} trunk - plan: "
                  f"x {1000 * dx[sel].mean():.0f} mm, z {np.sqrt(np.mean(dz[sel] ** 2)):.0f} mm rms, pitch "
                  f"{np.sqrt(np.mean(dp[sel] ** 2)):.0f} mrad rms")
    if os.environ.get("BANDS"):
        for g, band in (m["contact_agreement"].get("per_band") or {}).items():
            if not band or not band.get("per_foot"):
                continue
            feet = [round(float(v), 2) for v in band["per_foot"].values()]
            print(f"  band {g}: agreement {feet} joints {m['joint_rms_error_rad']['per_band'].get(g, float('nan')):.3f}")
    from drake_gait.control.stack import world_feet
    from drake_gait.model import QUADRUPED_JOINT_MAP
    from drake_gait.robots import ROBOTS

    spec = ROBOTS[run.loaded.scenario.robot]() if hasattr(run, "loaded") else ROBOTS["table3"]()
    q_meas = QUADRUPED_JOINT_MAP.to_model(run.q_measured)
    rel = np.array([world_feet(spec, q_meas[r], (0.0, 0.0, 0.0)) - world_feet(spec, run.desired_state[r, :12],
                                                                             (0.0, 0.0, 0.0)) for r in range(len(run.t))])
    for i in range(4):
        stance, contact = run.stance[:, i] > 0.5, run.contact[:, i] > 0.5
        edges = np.flatnonzero(np.diff(np.r_[0, stance.astype(int), 0]))
        down, count, height = np.zeros(10), np.zeros(10), np.zeros(10)
        planned, ground, dx, dzf = np.zeros(10), np.zeros(10), np.zeros(10), np.zeros(10)
        for a, b in zip(edges[::2], edges[1::2]):
            if b - a < 5:
                continue
            decile = ((np.arange(a, b) - a) / (b - a) * 10).astype(int)
            np.add.at(down, decile, contact[a:b])
            np.add.at(height, decile, run.foot_height[a:b, i])
            np.add.at(count, decile, 1)
            np.add.at(planned, decile, run.mpc_forces[a:b, 2 * i + 1])
            np.add.at(dx, decile, rel[a:b, i, 0])
            np.add.at(dzf, decile, rel[a:b, i, 1])
            np.add.at(ground, decile, run.foot_force[a:b, 2 * i + 1])
        print(" leg", i, "contact by stance decile", np.round(down / np.maximum(count, 1), 2).tolist(),
              "foot height mm", np.round(1000 * height / np.maximum(count, 1), 1).tolist())
        print("      fz planned", np.round(planned / np.maximum(count, 1)).astype(int).tolist(),
              "ground", np.round(ground / np.maximum(count, 1)).astype(int).tolist())
        sw = np.flatnonzero(np.diff(np.r_[0, (~stance).astype(int), 0]))
        sx, sn, sc, sh, sp = np.zeros(10), np.zeros(10), np.zeros(10), np.zeros(10), np.zeros(10)
        for a, b in zip(sw[::2], sw[1::2]):
            if b - a < 5:
                continue
            decile = ((np.arange(a, b) - a) / (b - a) * 10).astype(int)
            np.add.at(sx, decile, rel[a:b, i, 0])
            np.add.at(sc, decile, contact[a:b])
            np.add.at(sh, decile, run.foot_height[a:b, i])
            np.add.at(sp, decile, plan.feet[k[a:b], i, 1] - spec.foot_radius)
            np.add.at(sn, decile, 1)
        print("      swing: foot - reference x, mm", np.round(1000 * sx / np.maximum(sn, 1), 1).tolist(), "contact",
              np.round(sc / np.maximum(sn, 1), 2).tolist())
        print("      swing: foot height mm", np.round(1000 * sh / np.maximum(sn, 1), 1).tolist(), "plan's",
              np.round(1000 * sp / np.maximum(sn, 1), 1).tolist())
        print("      foot - reference in the trunk frame, mm: x", np.round(1000 * dx / np.maximum(count, 1), 1).tolist(),
              "z", np.round(1000 * dzf / np.maximum(count, 1), 1).tolist())


if __name__ == "__main__":
    main(sys.argv[1:])
