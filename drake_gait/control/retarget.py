"""Retargeting: the generator's joint angles made ground-consistent, changed as little as the ground requires.

The paper's references on a given robot do not keep the stance feet on a common line nor moving at
one speed (experiments/locomotion/findings.md, findings 2-3). This step keeps the generator's timing (phases and
stance flags, hence the footfall order) and changes the joint angles by the least amount that makes
them followable with the feet on flat ground. "Least" is defined in two least-squares stages:

1. **Body trajectory.** The trunk's height ``z(t)``, pitch ``theta(t)`` and forward position
   ``x(t)`` are chosen to minimise, over the run,

       sum_k sum_{i stance at k} [ (z_k + theta_k X_ik + Z_ik - r)^2 + (x_k + X_ik - theta_k Z_ik - F_i)^2 ]
       + lambda * sum_k ( |z''_k|^2 + |theta''_k|^2 + |x''_k|^2 )   (+ flight: z'' = -g, theta'' = 0)

   where ``(X_ik, Z_ik)`` is the generator's foot i in the trunk frame at sample k (forward
   kinematics of its joint angles), ``r`` the foot radius and ``F_i`` the world foothold of the
   stance interval (one unknown per stance): the residuals are how far each stance foot would sit
   off the ground and how far it would slip. ``lambda = (2 pi f_c)^-4`` (``corner_frequency`` f_c):
   the body may bob and pitch with the stride, but not faster than f_c. Where one foot is down its
   residuals can vanish (nothing to agree with), where several are down they share the change.
2. **Joints.** Each stance foot is put exactly where the ground and its foothold say (height ``r``,
   world x ``F_i``) given the body trajectory, and each swing foot's correction is blended from its
   lift-off correction to its next touchdown correction over the swing (smoothstep in time); the
   joint angles are the nearest to the generator's that reach these feet
   (:func:`~drake_gait.control.kinematics.nearest_ik`, a minimum-norm change).

The result keeps every phase and stance flag, and its deviation from the generator (``q - q_gen``)
is the price of ground consistency on this robot. Small-angle pitch is assumed in stage 1 (the
ramp's trunk stays within a few degrees).

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads :class:`RetargetConfig`'s field types,
the ``retarget`` of the scenario's ``controller: !Stack``.)
"""

from dataclasses import dataclass

import numpy as np

from ..robots.spec import QuadrupedSpec
from .kinematics import foot_jacobian, foot_position, nearest_ik, two_link_ik

GRAVITY = 9.81
#: weight of the reach rows (per m): far above the joint-space metric's, a hard limit in effect
REACH_WEIGHT = 1.0e3


@dataclass
class RetargetConfig:
    """How the retargeting trades ground consistency against the body trajectory's smoothness."""

    #: the body trajectory's corner frequency, Hz (faster bobbing/pitching is penalised)
    corner_frequency: float = 3.0
    #: stage 1 is solved on samples this far apart, s (its body trajectory interpolated between)
    solve_period: float = 0.005
    #: a stance foot stays within this fraction of its leg's length from its hip/shoulder
    reach: float = 0.95
    #: the retargeted joints are averaged over this window, s (steps of the nearest IK made smooth)
    joint_smoothing: float = 0.015
    #: Gauss-Newton iterations of the nonlinear stage 1 (the joints eliminated by the nearest IK; 0: the
    #: linear stage alone)
    refine: int = 4
    #: weight of a stance target's miss (beyond reach), rad per m
    miss_weight: float = 100.0
    #: passes of stage 1 + 2, each re-linearising the joint-space metric at the last pass's joints
    iterations: int = 1
    #: the least-squares window, s (solved in overlapping windows; the middle half of each is kept)
    window: float = 2.0
    #: damping of the joint-space metric (J J^T + d I)^-1, m^2: bounds the cost of moving a straight
    #: leg's foot along the leg
    reach_damping: float = 1e-3
    #: a swing foot's least height above the ground in mid-swing, m (tapering to 0 at its ends)
    clearance: float = 0.03
    #: active-set passes that make the body's pose, not only the swing legs, lift low swing feet
    clearance_passes: int = 2
    #: weight of the flight rows (z'' = -g, theta'' = 0 while no foot is down), relative to lambda
    flight_weight: float = 1.0


@dataclass
class RetargetResult:
    """Offline retargeting of a trajectory: one row per sample."""

    q: np.ndarray  # (n, 12) paper convention, rad
    qdot: np.ndarray  # (n, 12) rad/s
    body_x: np.ndarray  # (n,) trunk forward position, m
    body_z: np.ndarray  # (n,) trunk height, m
    body_pitch: np.ndarray  # (n,) trunk pitch, rad, nose up positive
    feet: np.ndarray  # (n, 4, 2) retargeted foot centres in the trunk frame, m
    swing_clearance: np.ndarray  # (n,) lowest swing foot's height above the ground, m (inf: none in swing)


def _intervals(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index runs where ``flags`` is true."""
    f = np.concatenate([[False], flags.astype(bool), [False]])
    d = np.diff(f.astype(int))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _second_difference(n: int, dt: float) -> np.ndarray:
    d = np.zeros((max(n - 2, 0), n))
    for k in range(n - 2):
        d[k, k:k + 3] = (1.0, -2.0, 1.0)
    return d / dt ** 2


def _smoothness_rows(stance, nv: int, dt: float, lam: float, flight_weight: float):
    """The rows both stage-1 solvers share, over unknowns ``(z, theta, x)`` per sample then the footholds:
    ``sqrt(lam)`` times each second difference (heavier in flight), its target (``-g`` for z in flight:
    the trunk falls freely, keeping its pitch rate and forward speed, while no foot is down), and a weak
    anchor of x (defined up to a constant; the caller joins the windows)."""
    n = len(stance)
    d2 = _second_difference(n, dt) * np.sqrt(lam)
    flight = ~stance.any(axis=1)[1:-1]
    wf = np.where(flight, 1.0 + flight_weight, 1.0)[:, None]
    smooth = np.zeros((3 * (n - 2), nv))
    for block in range(3):
        smooth[block * (n - 2):(block + 1) * (n - 2), block * n:(block + 1) * n] = d2 * wf
    target = np.zeros(3 * (n - 2))
    target[: n - 2] = np.where(flight, -GRAVITY, 0.0) * np.sqrt(lam) * wf[:, 0]
    anchor = np.zeros(nv)
    anchor[2 * n] = 1e-3
    return smooth, target, anchor


def _solve_window(feet, metric, stance, r, dt, lam, flight_weight, lift=None, reach=None, hips=None):
    """Stage 1 over one window: (z, theta, x, holds [(leg, start, end)], footholds). ``lift`` (n, 4):
    per swing foot-sample, the height (above the foot radius) it is to be raised to by the body's
    pose, NaN where it is clear (the active set of the swing-clearance rows)."""
    n = len(stance)
    holds = [(i, a, b) for i in range(stance.shape[1]) for a, b in _intervals(stance[:, i])]
    m = len(holds)
    nv = 3 * n + m  # z, theta, x per sample, then one world foothold per stance interval
    rows, rhs = [], []
    for j, (i, a, b) in enumerate(holds):
        for k in range(a, b):
            # correction c = (c_x, c_z) the foot needs, linear in the unknowns: c = A u - c0
            ax = np.zeros(nv)
            ax[n + k], ax[2 * n + k], ax[3 * n + j] = feet[k, i, 1], -1.0, 1.0  # x: F - x + theta Z - X
            az = np.zeros(nv)
            az[k], az[n + k] = -1.0, -feet[k, i, 0]  # z: r - z - theta X - Z
            w = metric[k, i]  # c^T M c = |w c|^2: the joint-space size of the correction
            rows.extend(w @ np.stack([ax, az]))
            rhs.extend(w @ np.array([feet[k, i, 0], feet[k, i, 1] - r]))
            if reach is not None and np.isfinite(reach[k, i, 0]):
                # the stance foot's target is out of the leg's reach: hold it on the reach circle
                # (linearised along u, the unit vector from the hip to the target of the last pass)
                # the target point is p = (ax . v, az . v + r) (trunk frame): u . (p - hip) = radius
                u, radius = reach[k, i, :2], reach[k, i, 2]
                rows.append(REACH_WEIGHT * (u[0] * ax + u[1] * az))
                rhs.append(REACH_WEIGHT * (radius + u[0] * hips[i] - u[1] * r))
    if lift is not None:
        for k, i in zip(*np.nonzero(np.isfinite(lift))):
            az = np.zeros(nv)
            az[k], az[n + k] = -1.0, -feet[k, i, 0]  # the swing foot's height shortfall, made by the body
            rows.append(metric[k, i][1, 1] * az)
            rhs.append(metric[k, i][1, 1] * (feet[k, i, 1] - r - lift[k, i]))
    smooth, target, anchor = _smoothness_rows(stance, nv, dt, lam, flight_weight)
    a_mat = np.vstack([np.array(rows).reshape(-1, nv), smooth, anchor])
    b_vec = np.concatenate([np.array(rhs), target, [0.0]])
    sol = np.linalg.lstsq(a_mat, b_vec, rcond=None)[0]
    return sol[:n], sol[n:2 * n], sol[2 * n:3 * n], holds, sol[3 * n:]


def _metric(spec: QuadrupedSpec, qm: np.ndarray, damping: float) -> np.ndarray:
    """Per sample and leg, W with |W c|^2 = c^T (J J^T + damping I)^-1 c: the squared joint change of
    the minimum-norm correction c of the foot (first order), (n, 4, 2, 2)."""
    out = np.empty((len(qm), 4, 2, 2))
    for i, leg in enumerate(spec.legs):
        j = foot_jacobian(leg, qm[:, 3 * i:3 * i + 3])
        m = np.linalg.inv(j @ np.swapaxes(j, -1, -2) + damping * np.eye(2))
        out[:, i] = np.swapaxes(np.linalg.cholesky(m), -1, -2)
    return out


def body_trajectory(feet, metric, stance, spec: QuadrupedSpec, dt: float, cfg: RetargetConfig, qm=None):
    """Stage 1 over a whole run, in overlapping windows: (x, z, theta, footholds (n, 4) world x, NaN in swing)."""
    n = len(stance)
    lam = (2.0 * np.pi * cfg.corner_frequency) ** -4
    floors = np.stack([_clearance_floor(stance[:, i], cfg.clearance) for i in range(stance.shape[1])], axis=1)
    hips = [leg.hip_x for leg in spec.legs]
    radii = [cfg.reach * leg.length for leg in spec.legs]
    w = max(int(round(cfg.window / dt)), 8)
    keep = w // 2
    z = np.empty(n)
    th = np.empty(n)
    x = np.empty(n)
    hold = np.full(stance.shape, np.nan)
    start = 0
    while True:
        a = max(0, start - keep // 2)
        b = min(n, a + w)
        a = max(0, b - w)
        sl = slice(a, b)
        lift = None
        reach = np.full(feet[sl].shape[:2] + (3,), np.nan)
        for _ in range(cfg.clearance_passes + 1):
            zw, tw, xw, holds, fw = _solve_window(feet[sl], metric[sl], stance[sl], spec.foot_radius, dt, lam,
                                                  cfg.flight_weight, lift, reach, hips)
            floor = floors[sl]
            height = zw[:, None] + tw[:, None] * feet[sl, :, 0] + feet[sl, :, 1] - spec.foot_radius
            low = ~stance[sl] & (height < floor)
            # stance targets beyond the reach circle, from this pass's body (small-angle, as the rows)
            far = np.zeros_like(low)
            hold_w = _footholds(feet[sl], stance[sl], xw, tw)
            for i in range(4):
                st = stance[sl][:, i]
                pz = spec.foot_radius - zw - tw * feet[sl][:, i, 0]
                px = (hold_w[:, i] - xw) + tw * pz
                vec = np.stack([px - hips[i], pz], axis=-1)
                dist = np.linalg.norm(vec, axis=-1)
                far[:, i] = st & (dist > radii[i])
                new = far[:, i] & ~np.isfinite(reach[:, i, 0])
                reach[new, i, :2] = vec[new] / dist[new, None]
                reach[new, i, 2] = radii[i]
            if not low.any() and not (far & ~np.isfinite(reach[..., 0])).any() and lift is not None:
                break
            if low.any():
                lift = np.where(low, floor, np.nan) if lift is None else np.where(low | np.isfinite(lift), floor, np.nan)
        if cfg.refine:
            qsl = qm[sl] if qm is not None else None
            zw, tw, xw, fw = _refine_window(feet[sl], qsl, stance[sl], spec, dt, lam, cfg.flight_weight, zw, tw, xw,
                                            holds, fw, cfg.refine, cfg.miss_weight, cfg.reach_damping)
        lo, hi = start, min(n, start + keep) if b < n else n
        # the window's x is known up to a constant: join it to the kept part before it
        shift = x[lo - 1] - xw[lo - a - 1] if lo > 0 else -xw[0]
        z[lo:hi], th[lo:hi], x[lo:hi] = zw[lo - a:hi - a], tw[lo - a:hi - a], xw[lo - a:hi - a] + shift
        for (i, ia, ib), f in zip(holds, fw):
            ka, kb = max(ia + a, lo), min(ib + a, hi)
            if ka < kb:
                hold[ka:kb, i] = f + shift
        if hi >= n:
            break
        start = hi
    return x, z, th, hold


def _refine_window(feet, qm, stance, spec: QuadrupedSpec, dt, lam, flight_weight, z, th, x, holds, fw,
                   iterations: int, miss_weight: float, damping: float):
    """Stage 1 as a nonlinear least squares over one window, the joints eliminated per sample.

    For a body trajectory ``v = (z, theta, x, F)`` every stance foot's target point ``p(v)`` is
    reached by the joints nearest the generator's, ``q(v) = two_link_ik(q_gen, p(v))``; the cost is
    ``sum |q(v) - q_gen|^2 + miss_weight^2 |FK(q(v)) - p(v)|^2`` (the second term: a target beyond
    reach) plus the smoothness and flight rows of the linear stage. Gauss-Newton from the linear
    stage's solution, ``dq/dp`` the damped pseudo-inverse of the leg Jacobian at ``q(v)``: where the
    generator's nearly straight leg would have to reach further, this is where the cost rises.
    """
    n = len(stance)
    m = len(holds)
    nv = 3 * n + m
    v = np.concatenate([z, th, x, fw])
    r = spec.foot_radius
    smooth, target, anchor = _smoothness_rows(stance, nv, dt, lam, flight_weight)
    for _ in range(iterations):
        rows, rhs = [smooth], [target - smooth @ v]
        zk, tk, xk, fk = v[:n], v[n:2 * n], v[2 * n:3 * n], v[3 * n:]
        for j, (i, a, b) in enumerate(holds):
            leg = spec.legs[i]
            ks = np.arange(a, b)
            big_x = feet[ks, i, 0]
            pz = r - zk[ks] - tk[ks] * big_x
            px = fk[j] - xk[ks] + tk[ks] * pz
            p = np.stack([px, pz], axis=-1)
            q0 = qm[ks, 3 * i:3 * i + 3]
            q, _ = two_link_ik(leg, q0, p)
            jac = foot_jacobian(leg, q)
            pinv = np.swapaxes(jac, -1, -2) @ np.linalg.inv(jac @ np.swapaxes(jac, -1, -2) + damping * np.eye(2))
            miss = foot_position(leg, q) - p
            # dp/dv: p_x depends on F_j, x_k, theta_k; p_z on z_k, theta_k
            cnt = len(ks)
            a_rows = np.zeros((cnt, 2, nv))
            a_rows[np.arange(cnt), 0, 3 * n + j] = 1.0
            a_rows[np.arange(cnt), 0, 2 * n + ks] = -1.0
            a_rows[np.arange(cnt), 0, n + ks] = pz
            a_rows[np.arange(cnt), 1, ks] = -1.0
            a_rows[np.arange(cnt), 1, n + ks] = -big_x
            rows.append((pinv @ a_rows).reshape(-1, nv))
            rhs.append(-(q - q0).reshape(-1))
            far = np.linalg.norm(miss, axis=-1) > 1e-6
            if far.any():
                rows.append((-miss_weight * a_rows[far]).reshape(-1, nv))
                rhs.append((-miss_weight * miss[far]).reshape(-1))
        rows.append(anchor[None, :])
        rhs.append(np.zeros(1))
        dv = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
        v = v + dv
        if np.abs(dv).max() < 1e-5:
            break
    return v[:n], v[n:2 * n], v[2 * n:3 * n], v[3 * n:]


def _footholds(feet, stance, x, theta) -> np.ndarray:
    """Per stance interval, the world foothold nearest (least squares) to where the generator's foot
    would be over it given the body trajectory; (n, 4), NaN in swing."""
    hold = np.full(stance.shape, np.nan)
    for i in range(stance.shape[1]):
        world = x + feet[:, i, 0] - theta * feet[:, i, 1]
        for a, b in _intervals(stance[:, i]):
            hold[a:b, i] = world[a:b].mean()
    return hold


def _smooth(q: np.ndarray, width: int) -> np.ndarray:
    """A centred moving average over ``width`` samples (edges held): the nearest-IK answer can step where two
    paw angles cost nearly the same, and a stiff joint PD turns a step into an impulse."""
    if width <= 1:
        return q
    kernel = np.ones(width) / width
    pad = np.pad(q, ((width // 2, width - 1 - width // 2), (0, 0)), mode="edge")
    return np.stack([np.convolve(pad[:, j], kernel, mode="valid") for j in range(q.shape[1])], axis=1)


def _smoothstep(u):
    return u * u * (3.0 - 2.0 * u)


def _clearance_floor(stance: np.ndarray, height: float) -> np.ndarray:
    """Per sample, how high above the ground a swing foot must stay: ``height`` in mid-swing, rising
    from 0 over the swing's first quarter and back to 0 over its last (0 in stance)."""
    out = np.zeros(len(stance))
    for a, b in _intervals(~stance.astype(bool)):
        u = (np.arange(a, b) - a + 1) / (b - a + 1)
        out[a:b] = height * np.clip(np.minimum(u, 1.0 - u) / 0.25, 0.0, 1.0)
    return out


def retarget_offline(traj, spec: QuadrupedSpec, cfg: RetargetConfig | None = None) -> RetargetResult:
    """Retarget a :class:`~drake_gait.core.generator.GaitTrajectory` for ``spec`` (see the module docstring)."""
    cfg = cfg or RetargetConfig()
    dt = float(traj.t[1] - traj.t[0])
    qm = np.asarray(traj.q) * spec.sign
    stance = np.asarray(traj.stance, dtype=bool)
    n = len(stance)
    feet = np.stack([foot_position(leg, qm[:, 3 * i:3 * i + 3]) for i, leg in enumerate(spec.legs)], axis=1)
    d = max(1, int(round(cfg.solve_period / dt)))
    q_lin = qm
    for _ in range(cfg.iterations):
        # Gauss-Newton on the whole problem: linearised at the last pass's joints q_c, the foot the
        # generator's joints "are" is FK(q_c) + J_c (q_gen - q_c) and a correction costs what it costs
        # at q_c (a leg the last pass straightened makes moving along it expensive)
        lin = feet
        if q_lin is not qm:
            lin = np.stack([foot_position(leg, q_lin[:, 3 * i:3 * i + 3]) + np.einsum(
                "nij,nj->ni", foot_jacobian(leg, q_lin[:, 3 * i:3 * i + 3]), (qm - q_lin)[:, 3 * i:3 * i + 3])
                for i, leg in enumerate(spec.legs)], axis=1)
        x, z, th, hold_d = body_trajectory(lin[::d], _metric(spec, q_lin[::d], cfg.reach_damping), stance[::d], spec,
                                           dt * d, cfg, qm[::d])
        if d > 1:  # stage 1 on every d-th sample, its body trajectory interpolated back
            t = np.arange(n) * dt
            x, z, th = (np.interp(t, t[::d], y) for y in (x, z, th))
        hold = _footholds(feet, stance, x, th)
        # stage 1's own footholds where it has one inside the stance (the fallback: the mean above)
        idx = np.arange(n) // d
        for i in range(4):
            for a, b in _intervals(stance[:, i]):
                own = hold_d[np.unique(idx[a:b]), i]
                own = own[np.isfinite(own)]
                if own.size:
                    hold[a:b, i] = own.mean()
        q_lin = _joints(spec, qm, feet, stance, x, z, th, hold, cfg)
    q_new = _smooth(q_lin, max(1, int(round(cfg.joint_smoothing / dt))))
    reached = np.stack([foot_position(leg, q_new[:, 3 * i:3 * i + 3]) for i, leg in enumerate(spec.legs)], axis=1)
    height = z[:, None] + th[:, None] * reached[:, :, 0] + reached[:, :, 1] - spec.foot_radius
    clearance = np.where(~stance, height, np.inf).min(axis=1)
    q_paper = q_new * spec.sign
    return RetargetResult(q=q_paper, qdot=np.gradient(q_paper, dt, axis=0), body_x=x, body_z=z, body_pitch=th,
                          feet=reached, swing_clearance=clearance)


def _joints(spec, qm, feet, stance, x, z, th, hold, cfg) -> np.ndarray:
    """Stage 2: the joints nearest the generator's that put each foot where stage 1 says (model angles)."""
    n = len(stance)
    r = spec.foot_radius
    q_new = qm.copy()
    for i, leg in enumerate(spec.legs):
        cols = slice(3 * i, 3 * i + 3)
        st = stance[:, i]
        zt = r - z - th * feet[:, i, 0]  # small-angle: world z = z + theta X + Z
        target = np.stack([(hold[:, i] - x) + th * zt, zt], axis=-1)
        q_new[st, cols] = two_link_ik(leg, qm[st, cols], target[st])[0]
        # swing: the joint correction blended from lift-off to the next touchdown (joint space: a
        # folded swing leg would turn a small foot correction into a large joint one)
        corr = q_new[:, cols] - qm[:, cols]
        for a, b in _intervals(~st):
            before = corr[a - 1] if a > 0 else (corr[b] if b < n else np.zeros(3))
            after = corr[b] if b < n else before
            u = _smoothstep((np.arange(a, b) - a + 1) / (b - a + 1))[:, None]
            q_new[a:b, cols] = qm[a:b, cols] + before * (1.0 - u) + after * u
        # swing clear of the ground: lift the foot to the clearance floor only where it is below it
        reached = foot_position(leg, q_new[:, cols])
        floor = r + _clearance_floor(stance[:, i], cfg.clearance)
        height = z + th * reached[:, 0] + reached[:, 1]
        low = ~st & (height < floor)
        if low.any():
            # the minimum-norm lift from the blended swing (Gauss-Newton from it): continuous in time,
            # since both the blend and the shortfall are
            lifted = np.stack([reached[low, 0], reached[low, 1] + (floor - height)[low]], axis=-1)
            q_new[low, cols] = nearest_ik(leg, q_new[low, cols], lifted)
    return q_new
