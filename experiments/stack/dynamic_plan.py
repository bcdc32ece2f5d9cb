"""Experiment: the stack's plan made dynamically consistent before the closed loop runs it.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/dynamic_plan.py SCENARIO DURATION [--off] [KEY=VALUE ...]

The retargeted plan is kinematic: its trunk follows the stance legs' geometry, and above the walk its pitch asks
more moment than the feet down can give in 37-88 % of samples (plan_feasibility.py). Here, after the retargeting,
the trunk's COM and pitch are replaced by the nearest trajectory that a single rigid body (the robot's mass and pitch
inertia, the planned legs' angular-momentum rate as a known moment) can follow with ground forces on the plan's
schedule and footholds, within friction and unilateral: one sparse QP over the whole run, the sagittal MPC's model
and weights over every 10 ms knot instead of a 0.3 s horizon (OSQP). The stance joints are then solved again by the
nearest IK to the generator's with the feet on their footholds under the new trunk, the swings blended and lifted
as the retargeting does. ``--off`` runs the same scenario with the kinematic plan (the product).

Needs ``osqp`` and ``scipy`` in the venv (``.venv/bin/pip install osqp==1.1.3``); the product does not depend on them.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import osqp
import scipy.sparse as sp
import yaml
from scipy.interpolate import CubicHermiteSpline

import drake_gait.control.stack as stack_module
from drake_gait.control.kinematics import foot_position, projected_ik
from drake_gait.control.retarget import RetargetConfig, RetargetResult, _lift_swing, _swing_blend, _targets, to_world
from drake_gait.model import QUADRUPED_JOINT_MAP
from drake_gait.report import compute_metrics
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario

G = 9.81
KNOT = 0.01
W_POSITION = np.array([50.0, 2000.0, 2000.0])
W_VELOCITY = np.array([100.0, 50.0, 20.0])
R_FZ, R_FX = 1.0e-4, 5.0e-4
MU, F_MAX = 0.5, 400.0
STATS: dict = {}


def dynamic_body(plan, spec) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) COM x, z and pitch, and their rates, of the single rigid body nearest the plan's target."""
    n, dt = len(plan.q), plan.dt
    step = max(1, int(round(KNOT / dt)))
    h = step * dt
    ks = np.arange(0, n - step, step)
    K = len(ks)
    mid = np.minimum(ks + step // 2, n - 1)
    m, inertia = spec.mass, spec.pitch_inertia
    down = plan.stance[mid]
    X = plan.feet[mid, :, 0] - plan.com[mid, None, 0]
    H = plan.com[mid, None, 1] - plan.feet[mid, :, 1]
    ldot = plan.leg_momentum_rate[mid] if plan.leg_momentum_rate is not None else np.zeros(K)
    ns, nu = 6 * (K + 1), 8 * K
    si = lambda k: 6 * k  # noqa: E731
    ui = lambda k: ns + 8 * k  # noqa: E731
    # cost
    ref_p = plan.target[np.minimum(ks + step, n - 1)]
    ref_v = plan.target_rate[np.minimum(ks + step, n - 1)]
    p_diag = np.zeros(ns + nu)
    q_lin = np.zeros(ns + nu)
    for k in range(K):
        j = si(k + 1)
        p_diag[j:j + 3] = 2 * W_POSITION
        p_diag[j + 3:j + 6] = 2 * W_VELOCITY
        q_lin[j:j + 3] = -2 * W_POSITION * ref_p[k]
        q_lin[j + 3:j + 6] = -2 * W_VELOCITY * ref_v[k]
        nd = max(int(down[k].sum()), 1)
        for i in range(4):
            u = ui(k) + 2 * i
            p_diag[u] = 2 * R_FX
            p_diag[u + 1] = 2 * R_FZ
            if down[k, i]:
                q_lin[u + 1] = -2 * R_FZ * m * G / nd
    P = sp.diags(p_diag, format="csc")
    rows, cols, vals, lo, hi = [], [], [], [], []

    def add(r, c, v):
        rows.append(r), cols.append(c), vals.append(v)

    r = 0
    s0 = np.array([plan.com[0, 0], plan.com[0, 1], plan.trunk[0, 2], plan.com_rate[0, 0], plan.com_rate[0, 1],
                   plan.pitch_rate[0]])
    for a in range(6):
        add(r, a, 1.0)
        lo.append(s0[a]), hi.append(s0[a])
        r += 1
    for k in range(K):
        # a = M u + g:  x: sum fx / m;  z: sum fz / m - g;  theta: (sum X fz + H fx - ldot) / I
        acc = [[(ui(k) + 2 * i, 1.0 / m) for i in range(4)],
               [(ui(k) + 2 * i + 1, 1.0 / m) for i in range(4)],
               [(ui(k) + 2 * i + 1, X[k, i] / inertia) for i in range(4)] + [(ui(k) + 2 * i, H[k, i] / inertia)
                                                                               for i in range(4)]]
        g = [0.0, -G, -ldot[k] / inertia]
        for a in range(3):
            # p+ - p - h v - h^2/2 a = 0
            add(r, si(k + 1) + a, 1.0), add(r, si(k) + a, -1.0), add(r, si(k) + 3 + a, -h)
            for c, v in acc[a]:
                add(r, c, -0.5 * h * h * v)
            lo.append(0.5 * h * h * g[a]), hi.append(0.5 * h * h * g[a])
            r += 1
            # v+ - v - h a = 0
            add(r, si(k + 1) + 3 + a, 1.0), add(r, si(k) + 3 + a, -1.0)
            for c, v in acc[a]:
                add(r, c, -h * v)
            lo.append(h * g[a]), hi.append(h * g[a])
            r += 1
        for i in range(4):
            fx, fz = ui(k) + 2 * i, ui(k) + 2 * i + 1
            add(r, fz, 1.0)
            lo.append(0.0), hi.append(F_MAX if down[k, i] else 0.0)
            r += 1
            add(r, fx, 1.0), add(r, fz, -MU)
            lo.append(-np.inf), hi.append(0.0)
            r += 1
            add(r, fx, -1.0), add(r, fz, -MU)
            lo.append(-np.inf), hi.append(0.0)
            r += 1
    A = sp.csc_matrix((vals, (rows, cols)), shape=(r, ns + nu))
    solver = osqp.OSQP()
    solver.setup(P, q_lin, A, np.array(lo), np.array(hi), verbose=False, eps_abs=1e-6, eps_rel=1e-6,
                 max_iter=20000, polishing=True)
    t0 = time.perf_counter()
    res = solver.solve()
    STATS.update(status=res.info.status, solve_s=time.perf_counter() - t0, knots=K)
    s = res.x[:ns].reshape(K + 1, 6)
    t_k = np.arange(K + 1) * h
    t = np.arange(n) * dt
    pos = np.empty((n, 3))
    vel = np.empty((n, 3))
    for a in range(3):
        spline = CubicHermiteSpline(t_k, s[:, a], s[:, 3 + a], extrapolate=True)
        pos[:, a] = spline(t)
        vel[:, a] = spline(t, 1)
    u = res.x[ns:].reshape(K, 4, 2)
    STATS.update(pitch_change_rms=float(np.sqrt(np.mean((pos[:, 2] - plan.trunk[:, 2]) ** 2))),
                 z_change_rms=float(np.sqrt(np.mean((pos[:, 1] - plan.com[:, 1]) ** 2))),
                 x_change_rms=float(np.sqrt(np.mean((pos[:, 0] - plan.com[:, 0]) ** 2))),
                 fz_max=float(u[..., 1].max()))
    return pos, vel


def rejoint(rt: RetargetResult, traj, spec, body_x, body_z, body_pitch, cfg: RetargetConfig) -> RetargetResult:
    """``rt`` with its trunk replaced and the joints solved again: stance feet on their footholds, swings blended
    and lifted (the retargeting's stage 2 on the new trunk)."""
    dt = float(traj.t[1] - traj.t[0])
    qm = np.asarray(traj.q, dtype=float) * spec.sign
    q_old = np.asarray(rt.q, dtype=float) * spec.sign
    stance = np.asarray(traj.stance, dtype=bool)
    r = spec.foot_radius
    body = np.stack([body_z, body_pitch, body_x], axis=1)
    q_new = q_old.copy()
    miss = np.zeros((len(q_new), 4))
    for i, leg in enumerate(spec.legs):
        cols = slice(3 * i, 3 * i + 3)
        st = stance[:, i]
        ks = np.flatnonzero(st)
        if len(ks):
            p, _, _ = _targets(body[ks], rt.footholds[ks, i], r)
            q_new[ks, cols], miss[ks, i] = projected_ik(leg, q_old[ks, cols], p, q_start=q_old[ks, cols], iterations=40,
                                                        tol=1e-11)
        q_new[:, cols] = _swing_blend(q_new[:, cols], qm[:, cols], st, dt, cfg.blend_time)
        q_new[:, cols] = _lift_swing(leg, q_new[:, cols], st, body_z, body_pitch, r, cfg.clearance,
                                      cfg.clearance_shape)
    feet = np.stack([foot_position(leg, q_new[:, 3 * i:3 * i + 3]) for i, leg in enumerate(spec.legs)], axis=1)
    world = to_world(body_x, body_z, body_pitch, feet)
    clearance = np.where(~stance, world[..., 1] - r, np.inf).min(axis=1)
    q_paper = q_new * spec.sign
    STATS.update(stance_miss_max=float(miss.max()), swing_clearance_min=float(clearance.min()))
    return RetargetResult(q=q_paper, qdot=np.gradient(q_paper, dt, axis=0), body_x=body_x, body_z=body_z,
                          body_pitch=body_pitch, feet=feet, swing_clearance=clearance,
                          body_xdot=np.gradient(body_x, dt), body_zdot=np.gradient(body_z, dt),
                          body_pitchdot=np.gradient(body_pitch, dt), feet_world=world, footholds=rt.footholds,
                          stance_miss=miss)


_kinematic_plan = stack_module._plan
#: the clearance floor of the stance joints' second solve (main sets it from the scenario's controller.retarget)
REJOINT = RetargetConfig()


def _dynamic_plan(rt, traj, spec, plant, model, smoothing, com_stride):
    p0 = _kinematic_plan(rt, traj, spec, plant, model, smoothing, com_stride)
    pos, _ = dynamic_body(p0, spec)
    x0 = float(rt.body_x[0])
    # the trunk moves with the COM (the legs' COM offset in the trunk frame kept from the kinematic plan)
    body_x = p0.trunk[:, 0] + (pos[:, 0] - p0.com[:, 0]) + x0
    body_z = p0.trunk[:, 1] + (pos[:, 1] - p0.com[:, 1])
    rt2 = rejoint(rt, traj, spec, body_x, body_z, pos[:, 2], REJOINT)
    plan = _kinematic_plan(rt2, traj, spec, plant, model, smoothing, com_stride)
    STATS.update(deviation_kinematic=float(np.sqrt(np.mean((p0.q - p0.q_generator) ** 2))),
                 deviation_dynamic=float(np.sqrt(np.mean((plan.q - plan.q_generator) ** 2))))
    return plan


def main(argv: list[str]) -> None:
    scenario, duration, rest = argv[0], float(argv[1]), argv[2:]
    if "--off" not in rest:
        stack_module._plan = _dynamic_plan
    overrides = {"meshcat.record": False, "controller": {"_tag": "!Stack"}, "duration": duration}
    for item in (r for r in rest if r != "--off"):
        key, value = item.split("=", 1)
        overrides[key] = yaml.safe_load(value)
    loaded = load_scenario(scenario, overrides)
    REJOINT.clearance = loaded.scenario.controller.retarget.clearance
    REJOINT.clearance_shape = loaded.scenario.controller.retarget.clearance_shape
    run = simulate(loaded)
    m = compute_metrics(run)
    x = run.column("x")
    ratio = (x[-1] - x[0]) / (run.t[-1] - run.t[0]) / max(float(run.command.mean()), 1e-9)
    bands = {k: (round(v, 3) if v is not None else None) for k, v in m["joint_rms_error_rad"]["per_band"].items()}
    down = [round(float(np.mean(run.contact[run.stance[:, i] > 0.5, i] > 0.5)), 2) for i in range(4)]
    q_rt = QUADRUPED_JOINT_MAP.to_paper(run.desired_state[:, :12])
    print(scenario, rest, {k: (round(v, 4) if isinstance(v, float) else v) for k, v in STATS.items()})
    print("fall", m["fall_time"], "joints", round(m["joint_rms_error_rad"]["overall"], 3), bands, "vs plan",
          round(float(np.sqrt(np.mean((run.q_measured - q_rt) ** 2))), 3), "agreement",
          {k: round(v, 2) for k, v in m["contact_agreement"]["per_foot"].items()}, "down in stance", down,
          "speed ratio", round(ratio, 2), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
