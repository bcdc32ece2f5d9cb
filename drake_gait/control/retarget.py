"""Retargeting: the generator's joint angles made ground-consistent, changed as little as the ground requires.

The paper's references on a given robot do not keep the stance feet on a common line nor moving at
one speed (experiments/locomotion/findings.md, findings 2-3). This step keeps the generator's timing (phases and
stance flags, hence the footfall order) and changes the joint angles by the least amount that makes
them followable with the feet on flat ground.

**"As close as possible"** is the least-squares deviation from the generator's joints subject to the
contact constraints:

    minimise   sum_k sum_{i stance at k} |q_ik - q_gen,ik|^2  +  lambda sum_k ( z''_k^2 + theta''_k^2 + x''_k^2 )
    subject to foot i at world (F_j, r) for every sample k of its stance j       (on the ground, no slip)

over the trunk's trajectory (height ``z``, pitch ``theta`` nose up, forward position ``x``: a uniform
cubic B-spline, knots ``solve_period`` apart), one world foothold ``F_j`` per stance interval and the
stance joints ``q`` (model convention), with ``r`` the foot radius. ``lambda = (2 pi f_c)^-4``
(``corner_frequency`` f_c): the body may bob and pitch with the stride, but not faster than f_c; while no
foot is down the rows ask ``z'' = -g, theta'' = 0, x'' = 0`` instead (ballistic flight, weighted
``1 + flight_weight``). The pitch enters through the exact rotation (no small-angle assumption).

What else "the ground requires", each a row per knot and off at weight 0: ``force_weight`` adds hinge rows that
keep the trunk's acceleration one the ground can give with a foot down (push only, ``z'' + g >= 0``; within
friction, ``|x''| <= friction (z'' + g)``; at most ``max_support`` body weights) and makes the flight rows that
heavy; ``speed_weight`` holds the trunk's forward speed to the commanded one (``traj.speed``); ``pitch_weight``
bounds the pitch acceleration to caller-given limits (``pitch_bounds``: what the feet can balance of the legs'
reaction, :func:`drake_gait.control.stack.pitch_bounds`). They are linear (speed) or piecewise linear (hinges) in
the spline's control points, so they join the same banded normal equations.

* **Stage 1** solves it with the joints eliminated: for a body trajectory and footholds each stance
  foot's target point ``p`` (the foothold in the trunk frame) is reached by the joints nearest the
  generator's (:func:`~drake_gait.control.kinematics.projected_ik`, the constraint exact), so the cost
  is a nonlinear least squares in the body and the footholds alone. Gauss-Newton with ``dq/dp`` the
  leg Jacobian's pseudo-inverse; where the generator's nearly straight leg would have to reach
  further, this is where the cost rises. Two extra rows keep every target reachable: a miss term
  (``miss_weight``, beyond reach) and a hinge on the hip-to-target distance beyond ``reach`` times the
  leg's length. The normal equations are banded in the spline's control points and bordered by the
  footholds: one block-tridiagonal Cholesky and a small Schur complement per iteration.
* **Stage 2** evaluates the spline at every sample and puts each stance foot exactly on its foothold
  (the same nearest IK). A swing leg's joint correction ``q - q_gen`` is a cubic Hermite blend from its
  lift-off correction to its touchdown correction whose end rates make the joints' rate continuous
  across lift-off and touchdown (so the feet leave and meet the ground without a kick and no slip
  appears at the stance ends; no smoothing crosses a phase change). A swing foot lower than the
  clearance floor ``clearance * sin^2(pi u)`` (``u`` its swing's fraction; ``clearance_shape``) is lifted by a smooth
  world-vertical lift that clears the floor, with zero value and rate at the swing's ends (:func:`_lift_profile`:
  a greedy cover by quartic windows, smoothed), the joints the nearest to the blend that reach it.

The result keeps every phase and stance flag, and its deviation from the generator (``q - q_gen``)
is the price of ground consistency on this robot. Swing joints are not in stage 1's cost: their
deviation is the blend of the stance corrections at their ends plus the clearance lift.

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads :class:`RetargetConfig`'s field types,
the ``retarget`` of the scenario's ``controller: !Stack``.)
"""

from dataclasses import dataclass, fields

import numpy as np

from ..robots.spec import QuadrupedSpec
from .kinematics import foot_jacobian, foot_position, projected_ik

GRAVITY = 9.81
#: weight of the reach hinge, rad per m beyond the reach circle: a hard limit in effect
REACH_WEIGHT = 1.0e3


@dataclass
class RetargetConfig:
    """How the retargeting trades ground consistency against the body trajectory's smoothness."""

    #: the body trajectory's corner frequency, Hz (faster bobbing/pitching is penalised)
    corner_frequency: float = 3.0
    #: the forward position's own corner frequency, Hz (0: ``corner_frequency``): the trunk's forward speed
    #: may change only as fast as ground forces within friction make it change (a 1.19 m/s walk at 3 Hz
    #: swings it 0-2.3 m/s within a stride: 30 m/s^2, three times what friction 0.5 allows)
    forward_corner_frequency: float = 0.0
    #: knot spacing of the body trajectory's cubic B-spline, s
    solve_period: float = 0.01
    #: stage 1's stance rows are taken this far apart, s, plus each stance's first and last sample
    #: (0: every sample); each row is weighted by the samples it stands for
    row_period: float = 0.005
    #: a stance target stays within this fraction of its leg's length from its hip/shoulder
    reach: float = 0.99
    #: Gauss-Newton iterations of stage 1 (at most; it stops when the cost settles)
    iterations: int = 20
    #: stage 1 stops when an iteration lowers the cost by less than this fraction
    tolerance: float = 1e-5
    #: weight of stage 1's contact penalty W |FK(q) - p|, rad per m (the foot's residual there is about
    #: |q - q_gen| / (W^2 l); stage 2 makes the contact exact)
    contact_weight: float = 1.0e3
    #: a swing's joint rate is matched to its stance's at lift-off and touchdown, the match fading within
    #: this time, s
    blend_time: float = 0.08
    #: a swing foot's least height above the ground in mid-swing, m (the floor ``clearance * sin^2(pi u)``, or the
    #: shape ``clearance_shape`` gives)
    clearance: float = 0.01
    #: the flight and ground rows hold the whole robot rather than its trunk (``retarget_offline(legs=...)``: the
    #: legs' share of the COM's and the pitch's acceleration): in flight the COM is ballistic and the legs'
    #: angular momentum turns the trunk, with a foot down the COM's acceleration is what the ground can give. On
    #: Table 3's robot (legs 62 % of its mass) the trunk-only rows leave the trot's COM at -5.4 m/s^2 in flight
    #: (experiments/stack/README.md)
    whole_body_rows: bool = False
    #: the floor's shape over the swing's fraction u: "sin2" (``sin^2(pi u)``) or "late" (``1 - (2u - 1)^4``,
    #: near its full height until the swing's last tenth, so a swing foot does not skim the ground before its
    #: touchdown)
    clearance_shape: str = "sin2"
    #: weight of the flight rows (z'' = -g, theta'' = 0 while no foot is down), relative to lambda
    flight_weight: float = 1.0
    #: weight of the trunk's forward speed against the commanded speed (the generator's smoothed ``speed``)
    #: at every knot, rad per m/s (0: off): without it the nearest joints sweep the trunk at 0.46-0.76 of the
    #: command (the generator's stance sweep on this robot's legs is shorter than eq 19's stride)
    speed_weight: float = 0.0
    #: weight of the ground's limits on the trunk's acceleration, rad per m/s^2 (0: off): with a foot down the
    #: ground can only push (z'' + g >= 0) within friction (|x''| <= friction (z'' + g)) and up to
    #: ``max_support``; with none down the trunk is ballistic (z'' = -g, x'' = 0, theta'' = 0, at this weight
    #: instead of ``flight_weight``'s)
    force_weight: float = 0.0
    #: friction coefficient of those limits (the force plan's, MpcWeights.friction)
    friction: float = 0.5
    #: and the most the ground may carry, in body weights (z'' + g <= max_support g): the legs' push is bounded
    max_support: float = 3.0
    #: weight of the trunk's pitch acceleration against the bounds ``retarget_offline(pitch_bounds=...)`` gives
    #: (what the feet down can balance of the swinging legs' reaction), rad per rad/s^2 (0: off)
    pitch_weight: float = 0.0

    def validate(self, where: str = "retarget") -> None:
        """Raise ValueError (one line: the field, its value, the rule) for the first value out of range."""
        rules = {
            "corner_frequency": (lambda v: v > 0.0, "must be > 0 Hz"),
            "forward_corner_frequency": (lambda v: v >= 0.0, "must be >= 0 Hz (0: corner_frequency)"),
            "solve_period": (lambda v: 0.0 < v <= 0.1, "must be in (0, 0.1] s"),
            "row_period": (lambda v: 0.0 <= v <= 0.1, "must be in [0, 0.1] s"),
            "reach": (lambda v: 0.5 <= v <= 1.0, "must be in [0.5, 1] (a fraction of the leg's length)"),
            "iterations": (lambda v: int(v) == v and v >= 0, "must be an integer >= 0"),
            "tolerance": (lambda v: 0.0 <= v < 1.0, "must be in [0, 1)"),
            "contact_weight": (lambda v: 1.0 <= v <= 1.0e6, "must be in [1, 1e6] rad/m"),
            "blend_time": (lambda v: 0.0 < v <= 1.0, "must be in (0, 1] s"),
            "clearance": (lambda v: 0.0 <= v <= 0.2, "must be in [0, 0.2] m"),
            "flight_weight": (lambda v: v >= 0.0, "must be >= 0"),
            "speed_weight": (lambda v: v >= 0.0, "must be >= 0 rad per m/s (0: off)"),
            "force_weight": (lambda v: v >= 0.0, "must be >= 0 rad per m/s^2 (0: off)"),
            "friction": (lambda v: 0.0 < v <= 2.0, "must be in (0, 2]"),
            "max_support": (lambda v: v >= 1.0, "must be >= 1 body weight"),
            "pitch_weight": (lambda v: v >= 0.0, "must be >= 0 rad per rad/s^2 (0: off)"),
        }
        if self.clearance_shape not in ("sin2", "late"):
            raise ValueError(f"{where}.clearance_shape = {self.clearance_shape!r} is invalid: must be 'sin2' or "
                             "'late' (RetargetConfig)")
        if not isinstance(self.whole_body_rows, bool):
            raise ValueError(f"{where}.whole_body_rows = {self.whole_body_rows!r} is invalid: must be true or false "
                             "(RetargetConfig)")
        for f in fields(self):
            if f.name in ("clearance_shape", "whole_body_rows"):
                continue
            ok, rule = rules[f.name]
            value = getattr(self, f.name)
            if not (np.isfinite(value) and ok(value)):
                raise ValueError(f"{where}.{f.name} = {value!r} is invalid: {rule} (RetargetConfig)")


@dataclass
class RetargetResult:
    """Offline retargeting of a trajectory: one row per sample of the generator's."""

    q: np.ndarray  # (n, 12) paper convention, rad
    qdot: np.ndarray  # (n, 12) rad/s
    body_x: np.ndarray  # (n,) trunk forward position, m
    body_z: np.ndarray  # (n,) trunk height, m
    body_pitch: np.ndarray  # (n,) trunk pitch, rad, nose up positive
    feet: np.ndarray  # (n, 4, 2) retargeted foot centres in the trunk frame, m
    swing_clearance: np.ndarray  # (n,) lowest swing foot's height above the ground, m (inf: none in swing)
    body_xdot: np.ndarray  # (n,) d body_x / dt, m/s (the spline's derivative)
    body_zdot: np.ndarray  # (n,) m/s
    body_pitchdot: np.ndarray  # (n,) rad/s
    feet_world: np.ndarray  # (n, 4, 2) foot centres in the world (x forward, z up), m
    footholds: np.ndarray  # (n, 4) world x of the foot's stance foothold, m (NaN in swing)
    stance_miss: np.ndarray  # (n, 4) distance of a stance foot from its foothold, m (0 in swing)


def _intervals(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index runs where ``flags`` is true."""
    f = np.concatenate([[False], np.asarray(flags).astype(bool), [False]])
    d = np.diff(f.astype(int))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def to_world(body_x, body_z, body_pitch, feet) -> np.ndarray:
    """Trunk-frame points ``feet`` (n, ..., 2) in the world, given the trunk's pose per sample (n,)."""
    c = np.cos(body_pitch).reshape((-1,) + (1,) * (feet.ndim - 2))
    s = np.sin(body_pitch).reshape(c.shape)
    bx = np.asarray(body_x).reshape(c.shape)
    bz = np.asarray(body_z).reshape(c.shape)
    return np.stack([bx + c * feet[..., 0] - s * feet[..., 1], bz + s * feet[..., 0] + c * feet[..., 1]], axis=-1)


# --- the body trajectory: a uniform cubic B-spline ------------------------------------------------------


@dataclass
class _Spline:
    t0: float
    h: float
    count: int  # control points

    @classmethod
    def over(cls, t: np.ndarray, h: float) -> "_Spline":
        span = float(t[-1] - t[0])
        return cls(float(t[0]), h, max(1, int(np.ceil(span / h - 1e-9))) + 3)

    def basis(self, t, order: int = 0):
        """(first control point index (m,), weights (m, 4)) of the value (order 0) or its derivatives."""
        s = (np.asarray(t, dtype=float) - self.t0) / self.h
        seg = np.clip(np.floor(s).astype(int), 0, self.count - 4)
        u = s - seg
        if order == 0:
            w = [(1 - u) ** 3, 3 * u ** 3 - 6 * u ** 2 + 4, -3 * u ** 3 + 3 * u ** 2 + 3 * u + 1, u ** 3]
            w = np.stack(w, axis=-1) / 6.0
        elif order == 1:
            w = [-(1 - u) ** 2, 3 * u ** 2 - 4 * u, -3 * u ** 2 + 2 * u + 1, u ** 2]
            w = np.stack(w, axis=-1) / (2.0 * self.h)
        else:
            w = np.stack([1 - u, 3 * u - 2, -3 * u + 1, u], axis=-1) / self.h ** 2
        return seg, w

    def evaluate(self, ctrl, t, order: int = 0) -> np.ndarray:
        """Values (m, dims) at ``t`` of the spline with control points ``ctrl`` (count, dims)."""
        seg, w = self.basis(t, order)
        idx = seg[:, None] + np.arange(4)
        return np.einsum("mj,mjd->md", w, ctrl[idx])


# --- the banded, bordered normal equations ----------------------------------------------------------------

_BLOCK = 12  # unknowns per block: four control points of (z, theta, x); a row touches at most two blocks


class _Normal:
    """``[[B, C], [C^T, D]]`` with B block-tridiagonal (the spline), C dense (spline x footholds), D diagonal."""

    def __init__(self, nb: int, m: int):
        self.nu = nb
        self.m = m
        self.band = np.zeros(nb * (2 * _BLOCK - 1))  # B[u, u + o], o in [-11, 11], flattened
        self.c = np.zeros(nb * m)
        self.d = np.zeros(m)
        self.gb = np.zeros(nb)
        self.gh = np.zeros(m)

    def add(self, ub, hb, ab, ah, res):
        """Add rows ``a = [ab over unknowns ub, ah on foothold hb]`` (m rows, L local) with residuals res: the
        normal matrix gains a^T a and the gradient a^T res. ``ub`` (m, L) unknown indices, ``hb`` (m,) foothold
        index or -1, ``ab`` (m, L), ``ah`` (m,), ``res`` (m,)."""
        w = 2 * _BLOCK - 1
        off = ub[:, None, :] - ub[:, :, None]
        flat = ub[:, :, None] * w + off + (_BLOCK - 1)
        self.band += np.bincount(flat.ravel(), (ab[:, :, None] * ab[:, None, :]).ravel(), minlength=self.band.size)
        self.gb += np.bincount(ub.ravel(), (ab * res[:, None]).ravel(), minlength=self.nu)
        has = hb >= 0
        if has.any():
            ubh, abh, ahh, hbh = ub[has], ab[has], ah[has], hb[has]
            self.c += np.bincount((ubh * self.m + hbh[:, None]).ravel(), (abh * ahh[:, None]).ravel(),
                                  minlength=self.c.size)
            self.d += np.bincount(hbh, ahh * ahh, minlength=self.m)
            self.gh += np.bincount(hbh, ahh * res[has], minlength=self.m)

    def add_quadratic(self, u0, hold, mb, mbh, mhh, gb, gh):
        """Add per-row quadratic forms directly: for row r with local unknowns ``u0[r] + arange(L)``,
        ``mb`` (m, L, L) body-body, ``mbh`` (m, L) body-foothold, ``mhh`` (m,) foothold-foothold, gradients
        ``gb`` (m, L), ``gh`` (m,)."""
        w = 2 * _BLOCK - 1
        big_l = mb.shape[1]
        ub = u0[:, None] + np.arange(big_l)
        off = ub[:, None, :] - ub[:, :, None]
        flat = ub[:, :, None] * w + off + (_BLOCK - 1)
        self.band += np.bincount(flat.ravel(), mb.ravel(), minlength=self.band.size)
        self.gb += np.bincount(ub.ravel(), gb.ravel(), minlength=self.nu)
        self.c += np.bincount((ub * self.m + hold[:, None]).ravel(), mbh.ravel(), minlength=self.c.size)
        self.d += np.bincount(hold, mhh, minlength=self.m)
        self.gh += np.bincount(hold, gh, minlength=self.m)

    def solve(self, mu: float):
        """The step ``-(N + mu I)^-1 g``: (body (nu,), footholds (m,))."""
        nu, m, s = self.nu, self.m, _BLOCK
        w = 2 * s - 1
        band = self.band.reshape(nu, w)
        nblk = -(-nu // s)
        pad = nblk * s
        bandp = np.zeros((pad, w))
        bandp[:nu] = band
        bandp[nu:, s - 1] = 1.0  # padding unknowns: identity
        a_i = np.arange(s)
        off_d = a_i[None, :] - a_i[:, None] + (s - 1)  # diagonal block: column b - row a
        rows = np.arange(nblk)[:, None, None] * s + a_i[:, None]
        diag = bandp[rows, off_d[None]]  # (nblk, s, s)
        off_s = a_i[None, :] - a_i[:, None] - s + (s - 1)  # sub-diagonal block: row 12(i+1)+a, col 12 i + b
        valid = off_s >= 0
        sub = np.where(valid[None], bandp[rows[1:], np.where(valid, off_s, 0)[None]], 0.0)  # (nblk-1, s, s)
        diag = diag + mu * np.eye(s)
        rhs = np.zeros((pad, m + 1))
        rhs[:nu, :m] = self.c.reshape(nu, m)
        rhs[:nu, m] = self.gb
        rhs = rhs.reshape(nblk, s, m + 1)
        # block Cholesky N = L L^T and the forward solve, then the backward one
        chol = np.empty_like(diag)
        cross = np.empty_like(sub)
        y = np.empty_like(rhs)
        for i in range(nblk):
            a = diag[i]
            r = rhs[i]
            if i:
                cross[i - 1] = np.linalg.solve(chol[i - 1], sub[i - 1].T).T  # sub L_{i-1}^-T
                a = a - cross[i - 1] @ cross[i - 1].T
                r = r - cross[i - 1] @ y[i - 1]
            chol[i] = np.linalg.cholesky(a)
            y[i] = np.linalg.solve(chol[i], r)
        x = np.empty_like(y)
        for i in range(nblk - 1, -1, -1):
            r = y[i]
            if i < nblk - 1:
                r = r - cross[i].T @ x[i + 1]
            x[i] = np.linalg.solve(chol[i].T, r)
        x = x.reshape(pad, m + 1)[:nu]
        xc, xg = x[:, :m], x[:, m]  # B^-1 C, B^-1 g_b
        cm = self.c.reshape(nu, m)
        schur = np.diag(self.d + mu) - cm.T @ xc
        dh = np.linalg.solve(schur, self.gh - cm.T @ xg) if m else np.zeros(0)
        db = xg - xc @ dh
        return -db, -dh


# --- stage 1 ----------------------------------------------------------------------------------------------


@dataclass
class _Rows:
    """Stage 1's stance rows: one per (sample, leg) kept, with what the residuals need."""

    k: np.ndarray  # sample index
    leg: np.ndarray
    hold: np.ndarray  # foothold (stance interval) index
    weight: np.ndarray  # samples the row stands for
    seg: np.ndarray  # spline segment
    w: np.ndarray  # (m, 4) spline weights
    q0: np.ndarray  # (m, 3) the generator's joints (model)
    q: np.ndarray  # (m, 3) the last evaluation's joints (warm start)


def _stance_rows(stance, holds, t, spline: _Spline, qm, every: int) -> _Rows:
    ks, legs, hs, ws = [], [], [], []
    for j, (i, a, b) in enumerate(holds):
        k = np.arange(a, b, every)
        wt = np.full(len(k), float(every))
        wt[-1] = b - k[-1]
        if k[-1] != b - 1:  # the stance's last sample gets its own row (its reach matters most)
            wt[-1] -= 1.0
            k = np.append(k, b - 1)
            wt = np.append(wt, 1.0)
        ks.append(k)
        legs.append(np.full(len(k), i))
        hs.append(np.full(len(k), j))
        ws.append(wt)
    k = np.concatenate(ks) if ks else np.zeros(0, int)
    leg = np.concatenate(legs) if legs else np.zeros(0, int)
    seg, w = spline.basis(t[k])
    q0 = qm.reshape(len(qm), 4, 3)[k, leg]
    return _Rows(k, leg, np.concatenate(hs) if hs else np.zeros(0, int), np.concatenate(ws) if ws else np.zeros(0),
                 seg, w, q0, q0.copy())


def _targets(body, hold_x, r):
    """Trunk-frame target (m, 2) of a foot at world (hold_x, r) for body rows (z, theta, x) (m, 3), and
    d target / d(z, theta, x) (m, 2, 3) and d target / d hold (m, 2)."""
    z, th, x = body[:, 0], body[:, 1], body[:, 2]
    c, s = np.cos(th), np.sin(th)
    dx, dz = hold_x - x, r - z
    px = c * dx + s * dz
    pz = -s * dx + c * dz
    p = np.stack([px, pz], axis=-1)
    e = np.empty((len(z), 2, 3))
    e[:, 0, 0], e[:, 1, 0] = -s, -c  # d/dz
    e[:, 0, 1], e[:, 1, 1] = pz, -px  # d/dtheta
    e[:, 0, 2], e[:, 1, 2] = -c, s  # d/dx
    ef = np.stack([c, -s], axis=-1)
    return p, e, ef


class _Stage1:
    def __init__(self, spec, cfg, t, qm, stance, speed=None, pitch_bounds=None, legs=None):
        self.spec, self.cfg = spec, cfg
        self.t = t
        dt = float(t[1] - t[0])
        self.spline = _Spline.over(t, cfg.solve_period)
        self.holds = [(i, a, b) for i in range(4) for a, b in _intervals(stance[:, i])]
        self.holds.sort(key=lambda h: h[1])
        every = max(1, int(round(cfg.row_period / dt))) if cfg.row_period > 0 else 1
        self.rows = _stance_rows(stance, self.holds, t, self.spline, qm, every)
        self.hips = np.array([[leg.hip_x, 0.0] for leg in spec.legs])
        self.radius = np.array([cfg.reach * leg.length for leg in spec.legs])
        # smoothness rows: the spline's second derivative at each knot, one per knot per coordinate
        kc = self.spline.count
        knots = self.spline.t0 + self.spline.h * np.arange(kc - 2)
        near = np.clip(np.round((knots - t[0]) / dt).astype(int), 0, len(t) - 1)
        flight = ~stance[near].any(axis=1) & (knots <= t[-1])
        corners = np.array([cfg.corner_frequency, cfg.corner_frequency,
                            cfg.forward_corner_frequency or cfg.corner_frequency])  # z, theta, x
        lam = (2.0 * np.pi * corners) ** -4
        self.smooth_w = np.sqrt(lam[None, :] * self.spline.h / dt) * np.where(flight, 1.0 + cfg.flight_weight, 1.0)[:, None]
        self.smooth_target = np.zeros((kc - 2, 3))
        self.smooth_target[flight, 0] = -GRAVITY
        # the legs' share of the whole robot's (z'', theta'', x'') at each knot: the trunk's rows then hold the sum
        self.legs = np.zeros((kc - 2, 3))
        if legs is not None:
            lg = np.asarray(legs, dtype=float)
            self.legs = np.stack([np.interp(knots, t, lg[:, c]) for c in range(3)], axis=1)
            self.smooth_target[flight] -= self.legs[flight]
        per_knot = np.sqrt(self.spline.h / dt)  # a knot's rows stand for h / dt samples
        inside = knots <= t[-1]
        if cfg.force_weight > 0.0:
            self.smooth_w[flight] = np.maximum(self.smooth_w[flight], cfg.force_weight * per_knot)
        self.force_w = np.where(~flight & inside, cfg.force_weight * per_knot, 0.0)
        self.pitch_b = None
        if cfg.pitch_weight > 0.0 and pitch_bounds is not None:
            pb = np.asarray(pitch_bounds, dtype=float)
            self.pitch_b = np.stack([np.interp(knots, t, pb[:, 0]), np.interp(knots, t, pb[:, 1])], axis=1)
            self.pitch_w = np.where(inside, cfg.pitch_weight * per_knot, 0.0)
            # in flight the bounds meet (no foot to balance the legs): the flight row asks their middle
            # (the bounds already hold the legs' momentum rate)
            self.smooth_target[flight, 1] = self.pitch_b[flight].mean(axis=1)
        self.speed_rows = None
        if cfg.speed_weight > 0.0 and speed is not None:
            seg, w = self.spline.basis(knots[inside], order=1)
            v = np.interp(knots[inside], t, np.asarray(speed, dtype=float))
            self.speed_rows = (seg, w, v, cfg.speed_weight * per_knot)

    def _ground_rows(self, ctrl):
        """The ground's limit rows (:attr:`RetargetConfig.force_weight`) at each knot with a foot down: hinge
        residuals (knots, 4) of ``-(z'' + g)``, ``x'' - mu (z'' + g)``, ``-x'' - mu (z'' + g)``,
        ``z'' + g - max_support g`` where positive, and their coefficients on the knot's (z'', x'') (4, 2)."""
        h2 = self.spline.h ** 2
        dd = (ctrl[:-2] - 2.0 * ctrl[1:-1] + ctrl[2:]) / h2 + self.legs
        support = dd[:, 0] + GRAVITY
        mu = self.cfg.friction
        viol = np.stack([-support, dd[:, 2] - mu * support, -dd[:, 2] - mu * support,
                         support - self.cfg.max_support * GRAVITY], axis=1)
        coef = np.array([[-1.0, 0.0], [-mu, 1.0], [-mu, -1.0], [1.0, 0.0]])  # on (z'', x'')
        active = (viol > 0.0) & (self.force_w[:, None] > 0.0)
        res = np.where(active, viol, 0.0) * self.force_w[:, None]
        return res, active, coef

    def _pitch_rows(self, ctrl):
        """Hinge residuals (knots, 2) of ``theta'' - upper`` and ``lower - theta''`` where positive (weighted), the
        rows' sign on theta'' (2,) and which are active (knots, 2)."""
        dd = (ctrl[:-2, 1] - 2.0 * ctrl[1:-1, 1] + ctrl[2:, 1]) / self.spline.h ** 2
        viol = np.stack([dd - self.pitch_b[:, 1], self.pitch_b[:, 0] - dd], axis=1)
        active = (viol > 0.0) & (self.pitch_w[:, None] > 0.0)
        return np.where(active, viol, 0.0) * self.pitch_w[:, None], np.array([1.0, -1.0]), active

    def _speed_residuals(self, ctrl):
        seg, w, v, wt = self.speed_rows
        xd = np.einsum("mj,mj->m", w, ctrl[seg[:, None] + np.arange(4), 2])
        return wt * (xd - v)

    def residuals(self, ctrl, holds_x, q, jacobian: bool):
        """Cost at (control points, footholds, stance-row joints ``q`` (m, 3)) and, with ``jacobian``, the
        Gauss-Newton normal equations with the joints eliminated row by row (Schur complement) and the
        joints' own step as a function of the others': (cost, normal, back) with ``dq = back(dv_rows)``.

        Residuals per stance row (times sqrt of its weight): ``q - q_gen`` (3), ``W (FK(q) - p(v))`` (2, the
        contact constraint as a stiff penalty, ``W = contact_weight``; exact in stage 2) and the reach
        hinge ``REACH_WEIGHT max(0, |p - hip| - reach L)``; then the smoothness and flight rows."""
        spec, cfg, rw = self.spec, self.cfg, self.rows
        body = np.einsum("mj,mjd->md", rw.w, ctrl[rw.seg[:, None] + np.arange(4)])
        p, e, ef = _targets(body, holds_x[rw.hold], spec.foot_radius)
        big_w = cfg.contact_weight
        cost = 0.0
        m = len(p)
        m2 = np.zeros((m, 2, 2))
        g2 = np.zeros((m, 2))
        aqq_inv = np.zeros((m, 3, 3))
        gq = np.zeros((m, 3))
        jw = np.zeros((m, 3, 2))  # W^2 J^T: how a foot step pulls the joints
        for i, leg in enumerate(spec.legs):
            sel = rw.leg == i
            if not sel.any():
                continue
            qi = q[sel]
            dq = qi - rw.q0[sel]
            err = foot_position(leg, qi) - p[sel]
            d = p[sel] - self.hips[i]
            dist = np.linalg.norm(d, axis=-1)
            over = np.maximum(dist - self.radius[i], 0.0)
            wsel = rw.weight[sel]
            cost += np.sum(wsel * (np.sum(dq ** 2, -1) + big_w ** 2 * np.sum(err ** 2, -1) + REACH_WEIGHT ** 2 * over ** 2))
            if jacobian:
                j = foot_jacobian(leg, qi)
                jt = np.swapaxes(j, -1, -2)
                a_qq = np.eye(3) + big_w ** 2 * jt @ j
                inv = np.linalg.inv(a_qq)
                g_q = dq + big_w ** 2 * np.einsum("mji,mj->mi", j, err)
                # eliminating dq: the foot's 2x2 metric and gradient seen by the target point p
                jinv = j @ inv
                mm = big_w ** 2 * np.eye(2) - big_w ** 4 * jinv @ jt
                gg = -big_w ** 2 * err + big_w ** 2 * np.einsum("mij,mj->mi", jinv, g_q)
                u = d / np.maximum(dist, 1e-12)[:, None]
                mm += (REACH_WEIGHT ** 2 * (over > 0))[:, None, None] * u[:, :, None] * u[:, None, :]
                gg += (REACH_WEIGHT ** 2 * over)[:, None] * u
                m2[sel] = mm * wsel[:, None, None]
                g2[sel] = gg * wsel[:, None]
                aqq_inv[sel], gq[sel], jw[sel] = inv, g_q, big_w ** 2 * jt
        smooth = (ctrl[:-2] - 2.0 * ctrl[1:-1] + ctrl[2:]) / self.spline.h ** 2 - self.smooth_target
        sres = self.smooth_w * smooth
        cost += float(np.sum(sres ** 2))
        ground = self._ground_rows(ctrl) if self.cfg.force_weight > 0.0 else None
        if ground is not None:
            gres, gactive, gcoef = ground
            cost += float(np.sum(gres ** 2))
        vres = self._speed_residuals(ctrl) if self.speed_rows is not None else None
        if vres is not None:
            cost += float(np.sum(vres ** 2))
        pres = self._pitch_rows(ctrl) if self.pitch_b is not None else None
        if pres is not None:
            cost += float(np.sum(pres[0] ** 2))
        if not jacobian:
            return cost, None, None
        nu = 3 * self.spline.count
        ne = _Normal(nu, len(self.holds))
        # stance rows: dp/dv = e (2x3 over z, theta, x) x spline weights, ef over the foothold
        big_e = np.einsum("mab,mj->majb", e, rw.w).reshape(m, 2, 12)
        mb = np.swapaxes(big_e, 1, 2) @ m2 @ big_e
        mbh = np.einsum("mai,mab,mb->mi", big_e, m2, ef)
        mhh = np.einsum("ma,mab,mb->m", ef, m2, ef)
        gb = np.einsum("mai,ma->mi", big_e, g2)
        gh = np.einsum("ma,ma->m", ef, g2)
        ne.add_quadratic(3 * rw.seg, rw.hold, mb, mbh, mhh, gb, gh)
        # smoothness rows: control points k, k+1, k+2 of one coordinate
        kk = np.arange(self.spline.count - 2)
        for c in range(3):
            ub = 3 * (kk[:, None] + np.arange(3)) + c
            ab = self.smooth_w[:, c:c + 1] * np.array([1.0, -2.0, 1.0]) / self.spline.h ** 2
            ne.add(ub, np.full(len(kk), -1), ab, np.zeros(len(kk)), sres[:, c])
        # the ground's limits: rows on the z and x second differences of knots k, k+1, k+2
        second = np.array([1.0, -2.0, 1.0]) / self.spline.h ** 2
        for r in range(4 if ground is not None else 0):
            on = gactive[:, r]
            if not on.any():
                continue
            kr = kk[on]
            ub = np.concatenate([3 * (kr[:, None] + np.arange(3)) + 0, 3 * (kr[:, None] + np.arange(3)) + 2], axis=1)
            wt = self.force_w[on][:, None]
            ab = np.concatenate([wt * gcoef[r, 0] * second, wt * gcoef[r, 1] * second], axis=1)
            ne.add(ub, np.full(len(kr), -1), ab, np.zeros(len(kr)), gres[on, r])
        if pres is not None:
            for r in range(2):
                on = pres[2][:, r]
                if on.any():
                    kr = kk[on]
                    ab = self.pitch_w[on][:, None] * pres[1][r] * second
                    ne.add(3 * (kr[:, None] + np.arange(3)) + 1, np.full(len(kr), -1), ab, np.zeros(len(kr)), pres[0][on, r])
        if vres is not None:
            seg, w, _, wt = self.speed_rows
            ne.add(3 * (seg[:, None] + np.arange(4)) + 2, np.full(len(seg), -1), wt * w, np.zeros(len(seg)), vres)

        def back(db, dh):
            """The joints' Gauss-Newton step given the body's and footholds': dq = A_qq^-1 (W^2 J^T dp - g_q)."""
            ub = 3 * rw.seg[:, None] + np.arange(12)
            dp = np.einsum("mai,mi->ma", big_e, db[ub]) + ef * dh[rw.hold][:, None]
            return np.einsum("mij,mj->mi", aqq_inv, np.einsum("mia,ma->mi", jw, dp) - gq)

        return cost, ne, back

    def initial(self, feet, stance, qm):
        """A body trajectory from the generator's feet: the height that puts the stance feet's mean on the
        ground, level, the forward speed the stance feet's mean backward sweep implies; footholds the mean
        world foot over each stance."""
        t = self.t
        n = len(t)
        r = self.spec.foot_radius
        down = stance.sum(axis=1)
        zs = np.where(down > 0, np.sum(np.where(stance, r - feet[:, :, 1], 0.0), axis=1) / np.maximum(down, 1), np.nan)
        sweep = -np.gradient(feet[:, :, 0], t, axis=0)
        inner = stance & np.roll(stance, 1, axis=0) & np.roll(stance, -1, axis=0)
        cnt = inner.sum(axis=1)
        vs = np.where(cnt > 0, np.sum(np.where(inner, sweep, 0.0), axis=1) / np.maximum(cnt, 1), np.nan)
        ok_z, ok_v = np.isfinite(zs), np.isfinite(vs)
        zs = np.interp(t, t[ok_z], zs[ok_z]) if ok_z.any() else np.full(n, r + 0.45)
        vs = np.interp(t, t[ok_v], vs[ok_v]) if ok_v.any() else np.zeros(n)
        xs = np.concatenate([[0.0], np.cumsum(0.5 * (vs[1:] + vs[:-1]) * np.diff(t))])
        sp = self.spline
        tc = np.clip(sp.t0 + sp.h * (np.arange(sp.count) - 1), t[0], t[-1])
        ctrl = np.stack([np.interp(tc, t, zs), np.zeros(sp.count), np.interp(tc, t, xs)], axis=1)
        body = sp.evaluate(ctrl, t)
        world = body[:, 2, None] + feet[:, :, 0]
        holds_x = np.array([world[a:b, i].mean() for i, a, b in self.holds])
        return ctrl, holds_x

    def solve(self, feet, stance, qm):
        """Gauss-Newton (a backtracking line search on the full cost) from :meth:`initial`: (ctrl, footholds)."""
        ctrl, holds_x = self.initial(feet, stance, qm)
        q = self.rows.q0.copy()
        cost, ne, back = self.residuals(ctrl, holds_x, q, True)
        self.history = [cost]
        for _ in range(self.cfg.iterations):
            db, dh = ne.solve(1e-9)
            dq = back(db, dh)
            step = 1.0
            for _ in range(8):
                trial = (ctrl + step * db.reshape(-1, 3), holds_x + step * dh, q + step * dq)
                cost_new, _, _ = self.residuals(*trial, False)
                if cost_new <= cost:
                    break
                step *= 0.5
            else:
                break
            ctrl, holds_x, q = trial
            settled = cost - cost_new < self.cfg.tolerance * cost
            cost, ne, back = self.residuals(ctrl, holds_x, q, True)
            self.history.append(cost)
            if settled:
                break
        self.rows.q = q
        return ctrl, holds_x


# --- stage 2 ----------------------------------------------------------------------------------------------


def _stance_joints(leg, qm, st, body, hold, r, rows: _Rows, i: int):
    """The stance samples' joints of one leg (exact contact): the nearest IK started from stage 1's own
    joints (its correction interpolated between its rows), so that every sample lands on the solution
    stage 1 chose; a stance in which the answer still steps (two minima of the leg's self-motion swapping
    near a straight leg) is solved again sample by sample, each from the last, so it stays on one."""
    ks = np.flatnonzero(st)
    p, _, _ = _targets(body[ks], hold[ks], r)
    sel = rows.leg == i
    start = qm[ks].copy()
    if sel.sum() >= 2:
        corr = rows.q[sel] - rows.q0[sel]
        start += np.stack([np.interp(ks, rows.k[sel], corr[:, c]) for c in range(3)], axis=1)
    q, miss = projected_ik(leg, qm[ks], p, q_start=start, iterations=40, tol=1e-11)
    pos = {k: j for j, k in enumerate(ks)}
    for a, b in _intervals(st):
        ja, jb = pos[a], pos[b - 1] + 1
        steps = np.abs(np.diff(q[ja:jb], axis=0)).max(axis=1) if jb - ja > 1 else np.zeros(0)
        gen = np.abs(np.diff(qm[a:b], axis=0)).max(axis=1) if b - a > 1 else np.zeros(0)
        if steps.size and (steps > 0.02 + 5.0 * gen).any():
            j0 = ja + int(np.argmin(np.abs(q[ja:jb] - qm[a:b]).max(axis=1)))  # from the sample nearest the generator
            for j in list(range(j0 + 1, jb)) + list(range(j0 - 1, ja - 1, -1)):
                prev = q[j - 1] if j > j0 else q[j + 1]
                q[j], miss[j] = projected_ik(leg, qm[ks[j]], p[j], q_start=prev, iterations=40, tol=1e-11)
    return q, miss


def _rate_bump(s, tau):
    """``s (1 - s / tau)^2`` on [0, tau), 0 beyond: value 0 and rate 1 at s = 0, value and rate 0 from tau on."""
    return np.where(s < tau, s * (1.0 - np.minimum(s, tau) / tau) ** 2, 0.0)


def _swing_blend(q, qm, st, dt, tau):
    """Fill the swing samples of one leg's joints ``q`` (n, 3; stance rows already retargeted) with the
    generator's swing plus a correction: smoothstep from the lift-off correction to the touchdown one, plus
    rate terms that make q's rate continuous at both ends and fade within ``tau`` s of them."""
    n = len(st)
    corr = q - qm
    for a, b in _intervals(~st):
        if a == 0 and b == n:
            continue  # never down: the generator's own swing
        if a > 0:
            c0 = corr[a - 1]
            # the stance's own rate at lift-off minus the generator's swing rate leaving it
            rate_st = (q[a - 1] - q[a - 2]) / dt if a >= 2 and st[a - 2] else np.zeros(3)
            d0 = rate_st - (qm[a] - qm[a - 1]) / dt
        if b < n:
            c1 = corr[b]
            rate_st = (q[b + 1] - q[b]) / dt if b + 1 < n and st[b + 1] else np.zeros(3)
            d1 = rate_st - (qm[b] - qm[b - 1]) / dt
        if a == 0:
            c0, d0 = c1, np.zeros(3)
        if b == n:
            c1, d1 = c0, np.zeros(3)
        # u = 0 at the last stance sample, 1 at the next touchdown sample
        span = (b - a + 1) * dt
        u = ((np.arange(a, b) - a + 1) / (b - a + 1))[:, None]
        tt = min(tau, 0.5 * span)
        q[a:b] = (qm[a:b] + c0 + (c1 - c0) * _smoothstep(u) + d0 * _rate_bump(u * span, tt)
                  - d1 * _rate_bump((1.0 - u) * span, tt))
    return q


def _smoothstep(u):
    return u * u * (3.0 - 2.0 * u)


#: the lift's windows over a swing, (start, end) fractions: dyadic, and half-shifted, down to 1/16
_WINDOWS = np.array([(k / m, (k + 1) / m) for m in (1, 2, 4, 8, 16) for k in range(m)]
                    + [((k + 0.5) / m, (k + 1.5) / m) for m in (2, 4, 8, 16) for k in range(m - 1)])


def _lift_profile(u, need):
    """A lift ``>= need`` (m) over a swing's fractions ``u``, vanishing with its rate at u = 0 and 1: the greedy
    cover of :func:`_greedy_lift` smoothed by a Gaussian of 1/32 of the swing (:func:`_smooth_lift`), plus the
    greedy cover of what the smoothing left uncovered. The greedy sum of windows down to 1/16 of the swing ripples
    at their width (a hind knee's lifted swing +-0.02 rad and +-15 rad/s at a 9 ms period on the paper ramp's slow
    walk), which a computed torque or an acceleration task would follow; the second cover is small, and so is
    its ripple."""
    smooth_part = _smooth_lift(_greedy_lift(u, need), u)
    return smooth_part + _greedy_lift(u, need - smooth_part)


def _greedy_lift(u, need):
    """A lift ``sum_w a_w phi_w(u) >= need`` (m), each ``phi_w`` a quartic window (zero value and rate at its
    ends) over one of :data:`_WINDOWS`; greedy: the most violated sample is covered by the window that
    costs the least squared lift. Vanishes with its rate at u = 0 and 1."""
    u0, u1 = _WINDOWS[:, 0], _WINDOWS[:, 1]
    inside = (u[:, None] > u0) & (u[:, None] < u1)
    phi = np.where(inside, 16.0 * ((u[:, None] - u0) * (u1 - u[:, None])) ** 2 / (u1 - u0) ** 4, 0.0)
    area = (u1 - u0) * (128.0 / 315.0)  # integral of phi^2 over its window
    lift = np.zeros(len(u))
    for _ in range(200):
        viol = need - lift
        k = int(np.argmax(viol))
        if viol[k] <= 1e-5:
            break
        ok = phi[k] > 1e-3
        da = np.where(ok, viol[k] / np.where(ok, phi[k], 1.0), np.inf)
        w = int(np.argmin(da ** 2 * area))
        lift += da[w] * phi[:, w]
    return lift


def _smooth_lift(lift, u):
    """``lift`` (over a swing's interior samples ``u``) smoothed by a Gaussian of 1/32 of the swing, reflected oddly
    about u = 0 and 1 and tapered by a smoothstep over the first and last 1/16: it still vanishes there, with its
    rate."""
    n = len(lift)
    if n < 8 or not np.any(lift > 0.0):
        return np.zeros(n) if n < 8 else lift
    du = float(np.mean(np.diff(u)))
    sigma = (1.0 / 32.0) / max(du, 1e-12)  # samples
    half = int(np.ceil(3.0 * sigma))
    if half < 1:
        return lift
    k = np.arange(-half, half + 1)
    kernel = np.exp(-0.5 * (k / sigma) ** 2)
    kernel /= kernel.sum()
    pad = min(half, n - 1)
    # the samples exclude the swing's end points (u = 0 and 1, where the lift is 0): reflected about them
    ext = np.concatenate([-lift[pad - 1::-1], [0.0], lift, [0.0], -lift[:-pad - 1:-1]])
    out = np.convolve(ext, kernel, mode="same")[pad + 1:pad + 1 + n]
    edge = np.clip(np.minimum(u, 1.0 - u) * 16.0, 0.0, 1.0)
    return out * _smoothstep(edge)


def _floor(u, shape: str):
    """The clearance floor's shape (0 at the swing's ends, 1 at most) over its fractions ``u``."""
    if shape == "late":
        return 1.0 - (2.0 * u - 1.0) ** 4
    return np.sin(np.pi * u) ** 2


def _lift_swing(leg, q, st, body_z, body_pitch, r, clearance, shape: str = "sin2"):
    """Lift each swing of one leg that dips below ``r + clearance * floor(u)`` (``u`` its fraction, ``floor``
    :func:`_floor` of ``shape``) by a
    smooth world-vertical lift (:func:`_lift_profile`), the joints the nearest to the blend's that reach it."""
    n = len(st)
    swings = _intervals(~st)
    inner = [b - a for a, b in swings if a > 0 and b < n]
    for a, b in swings:
        if a == 0 and b == n:
            continue
        ks = np.arange(a, b)
        # a swing cut by the trajectory's start or end: its fraction as if it had the leg's longest swing
        span = max([b - a] + inner) if (a == 0 or b == n) else b - a
        u = (ks - a + 1) / (span + 1) if a > 0 else 1.0 - (b - ks) / (span + 1)
        f = foot_position(leg, q[ks])
        height = body_z[ks] + np.sin(body_pitch[ks]) * f[:, 0] + np.cos(body_pitch[ks]) * f[:, 1] - r
        need = clearance * _floor(u, shape) - height
        if need.max() <= 0.0:
            continue
        lift = _lift_profile(u, need) if b - a >= 3 else np.maximum(need, 0.0)
        up = np.stack([np.sin(body_pitch[ks]), np.cos(body_pitch[ks])], axis=-1)  # world up in the trunk frame
        q[ks], _ = projected_ik(leg, q[ks], f + lift[:, None] * up, iterations=30, tol=1e-10)
    return q


def retarget_offline(traj, spec: QuadrupedSpec, cfg: RetargetConfig | None = None, pitch_bounds=None,
                     legs=None) -> RetargetResult:
    """Retarget a :class:`~drake_gait.core.generator.GaitTrajectory` for ``spec`` (see the module docstring).

    ``pitch_bounds`` (n, 2: lower, upper per sample, rad/s^2), with ``cfg.pitch_weight`` > 0, bounds the trunk's
    pitch acceleration (the caller's balance of the legs' reaction: :func:`drake_gait.control.stack.reference_plan`).
    ``legs`` (n, 3: z'', theta'', x'' per sample; m/s^2, rad/s^2), with ``cfg.whole_body_rows``, is what the legs'
    motion adds to the whole robot's accelerations over the trunk's (its COM's offset from the trunk, and the legs'
    angular-momentum rate over the pitch inertia): the flight and ground rows then hold the whole robot's.
    Keeps ``traj``'s samples, phases and stance flags; raises ValueError for an invalid ``cfg`` or a
    trajectory of fewer than 4 samples."""
    cfg = cfg or RetargetConfig()
    cfg.validate()
    t = np.asarray(traj.t, dtype=float)
    if len(t) < 4:
        raise ValueError(f"traj has {len(t)} samples: retargeting needs at least 4 (retarget_offline)")
    dt = float(t[1] - t[0])
    qm = np.asarray(traj.q, dtype=float) * spec.sign
    stance = np.asarray(traj.stance, dtype=bool)
    n = len(t)
    r = spec.foot_radius
    feet = np.stack([foot_position(leg, qm[:, 3 * i:3 * i + 3]) for i, leg in enumerate(spec.legs)], axis=1)
    if pitch_bounds is not None and np.shape(pitch_bounds) != (len(t), 2):
        raise ValueError(f"pitch_bounds has shape {np.shape(pitch_bounds)}: it must be ({len(t)}, 2), one (lower, upper) "
                         "per sample (retarget_offline)")
    if cfg.whole_body_rows != (legs is not None):
        raise ValueError(f"retarget.whole_body_rows = {cfg.whole_body_rows} with legs "
                         f"{'given' if legs is not None else 'not given'}: the whole-body rows need the legs' share "
                         "(drake_gait.control.stack.legs_share) and only they use it (retarget_offline)")
    if legs is not None and np.shape(legs) != (len(t), 3):
        raise ValueError(f"legs has shape {np.shape(legs)}: it must be ({len(t)}, 3), the legs' share of (z'', "
                         "theta'', x'') per sample (retarget_offline)")
    stage = _Stage1(spec, cfg, t, qm, stance, getattr(traj, "speed", None), pitch_bounds, legs)
    ctrl, holds_x = stage.solve(feet, stance, qm)
    body = stage.spline.evaluate(ctrl, t)
    rate = stage.spline.evaluate(ctrl, t, order=1)
    z, th, x = body[:, 0], body[:, 1], body[:, 2]
    hold = np.full((n, 4), np.nan)
    for (i, a, b), f in zip(stage.holds, holds_x):
        hold[a:b, i] = f
    q_new = qm.copy()
    miss = np.zeros((n, 4))
    for i, leg in enumerate(spec.legs):
        cols = slice(3 * i, 3 * i + 3)
        st = stance[:, i]
        if st.any():
            q_new[st, cols], miss[st, i] = _stance_joints(leg, qm[:, cols], st, body, hold[:, i], r, stage.rows, i)
        q_new[:, cols] = _swing_blend(q_new[:, cols], qm[:, cols], st, dt, cfg.blend_time)
        q_new[:, cols] = _lift_swing(leg, q_new[:, cols], st, z, th, r, cfg.clearance, cfg.clearance_shape)
    reached = np.stack([foot_position(leg, q_new[:, 3 * i:3 * i + 3]) for i, leg in enumerate(spec.legs)], axis=1)
    world = to_world(x, z, th, reached)
    clearance = np.where(~stance, world[..., 1] - r, np.inf).min(axis=1)
    q_paper = q_new * spec.sign
    return RetargetResult(q=q_paper, qdot=np.gradient(q_paper, dt, axis=0), body_x=x, body_z=z, body_pitch=th,
                          feet=reached, swing_clearance=clearance, body_xdot=rate[:, 2], body_zdot=rate[:, 0],
                          body_pitchdot=rate[:, 1], feet_world=world, footholds=hold, stance_miss=miss)


# --- the check -------------------------------------------------------------------------------------------


@dataclass
class Consistency:
    """How ground-consistent a retargeting is, measured on its own output fields (exact pitch rotation)."""

    height: np.ndarray  # (n, 4) foot centre height above the ground minus the foot radius, m
    slip: np.ndarray  # (n, 4) world forward velocity of each foot (central differences across samples), m/s
    stance: np.ndarray  # (n, 4) bool

    def select(self, mask=None) -> dict:
        """Worst values over the stance and swing intervals that start inside ``mask`` (all if None):
        ``height_max`` (stance |height|), ``slip_rms_max`` (the worst stance's RMS slip), ``slip_peak``,
        ``swing_min`` (lowest swing foot), ``midswing_min`` (the lowest of each swing's highest point over
        its middle third), m and m/s."""
        n = len(self.stance)
        mask = np.ones(n, bool) if mask is None else np.asarray(mask, bool)
        h_max, s_rms, s_pk, sw_min, mid_min = 0.0, 0.0, 0.0, np.inf, np.inf
        for i in range(self.stance.shape[1]):
            for a, b in _intervals(self.stance[:, i]):
                if mask[a]:
                    h_max = max(h_max, float(np.abs(self.height[a:b, i]).max()))
                    s_rms = max(s_rms, float(np.sqrt(np.mean(self.slip[a:b, i] ** 2))))
                    s_pk = max(s_pk, float(np.abs(self.slip[a:b, i]).max()))
            for a, b in _intervals(~self.stance[:, i]):
                if mask[a] and a > 0 and b < n:
                    sw_min = min(sw_min, float(self.height[a:b, i].min()))
                    third = slice(a + (b - a) // 3, b - (b - a) // 3)
                    if third.stop > third.start:
                        mid_min = min(mid_min, float(self.height[third, i].max()))
        return {"height_max": h_max, "slip_rms_max": s_rms, "slip_peak": s_pk, "swing_min": sw_min,
                "midswing_min": mid_min}


def consistency(result: RetargetResult, traj, spec: QuadrupedSpec) -> Consistency:
    """Measure ``result``'s ground consistency from its joints and body trajectory alone (forward kinematics
    of ``result.q``, exact rotation by ``result.body_pitch``); stance flags from ``traj``."""
    qm = np.asarray(result.q) * spec.sign
    f = np.stack([foot_position(leg, qm[:, 3 * i:3 * i + 3]) for i, leg in enumerate(spec.legs)], axis=1)
    world = to_world(result.body_x, result.body_z, result.body_pitch, f)
    t = np.asarray(traj.t, dtype=float)
    return Consistency(height=world[..., 1] - spec.foot_radius, slip=np.gradient(world[..., 0], t, axis=0),
                       stance=np.asarray(traj.stance, bool))
