"""3-D stance-force planning: convex MPC on the single-rigid-body (centroidal) model (beyond the paper).

The formulation is MIT Cheetah 3's (Di Carlo, Wensing, Katz, Bledt, Kim 2018, "Dynamic Locomotion in the
MIT Cheetah 3 Through Convex Model-Predictive Control", IROS; cited below as [DC18]):

* state ``x = (Theta, p, omega, v, g)`` (13): roll-pitch-yaw ``Theta`` (Z-Y-X, rad), COM position ``p``
  (world, m), angular velocity ``omega`` (world, rad/s), COM velocity ``v`` (world, m/s), and the
  gravity state ``g = -9.81`` that makes the dynamics linear rather than affine ([DC18], the simplified dynamics);
* inputs: the ground reaction force on each stance foot (world, N), ``u = (f_1, ..., f_n)``;
* dynamics linearised about the yaw only ([DC18], the simplified dynamics' small roll/pitch approximations):
  ``Theta' = R_z(psi)^T omega``, ``p' = v``, ``omega' = I_W^-1 sum r_i x f_i`` with
  ``I_W = R_z(psi) I_B R_z(psi)^T`` (the body inertia ``I_B`` turned by the yaw), ``v' = sum f_i / m + g``;
  ``psi`` and the lever arms ``r_i = foot_i - p`` are taken from the reference at each knot, so the model is
  linear time-varying and the problem stays a QP;
* exact zero-order-hold discretisation over knots of ``dt`` ([DC18], the discretised model: the continuous one held
  constant over each step). Here the augmented matrix ``[[A, B], [0, 0]]`` is nilpotent of order 3, so its
  exponential is the three-term series, exactly;
* cost ``sum_k ||x_k - x_ref,k||^2_Q + r ||u_k - u_static,k||^2`` ([DC18], the QP's cost, with one change: the
  force regulariser is centred on the static distribution ``u_static`` -- the least-norm vertical stance
  forces that carry the weight with no roll or pitch moment about the COM -- rather than on zero, so that
  the regulariser does not bend the standing plan away from the weight: centred on zero, it put the
  first knot's support 13 N (r = 1e-5) or 28 N (r = 4e-5, Cheetah 3's) off m g = 210 N for this robot);
* constraints: swing feet carry no force (their variables are left out), ``f_min <= f_z <= f_max``,
  friction pyramids ``|f_x| <= mu f_z``, ``|f_y| <= mu f_z`` ([DC18], the QP's constraints; flat ground, normal +z);
* the QP is condensed to the forces alone ([DC18], the condensed QP: ``X = A_qp x_0 + B_qp U``) and solved with OSQP
  through pydrake's MathematicalProgram.

Contract. :meth:`CentroidalMpc.solve` takes the current :class:`BodyState`, a reference (``(H, 12)``:
the first 12 state entries at the ends of the H knots; :func:`reference_from_command` builds one from
forward/lateral speed, yaw rate and height commands), the contact schedule (``(H, 4)`` bool, LEGS order
LF, LH, RF, RH, True = stance during the knot) and the feet's world positions (``(4, 3)`` for the whole
horizon, or ``(H, 4, 3)`` when the caller predicts footholds); mass and body inertia come with the
planner. It returns a :class:`MpcPlan`: the first knot's forces per foot ``(4, 3)`` (world, zero for a
swing foot), all knots' forces and the predicted states.

Rate. The plan is meant to be re-solved once per knot (``dt`` = 0.03 s: 33 Hz) and its first knot's
forces applied until the next solve ([DC18]'s abstract: solved at 20-30 Hz). One solve (10 knots, four feet: 120
variables, 160 pyramid rows) measured ~5 ms of CPU on this project's machine, ~2 ms of it in OSQP (~50
iterations), with single-threaded BLAS (``OPENBLAS_NUM_THREADS=1``); OpenBLAS's default threads on two busy
cores made it ~20 ms. At 33 Hz that is 0.2-0.7 s of CPU per simulated second (benchmarks, not tests,
should track it).

Foot placement: :func:`raibert_foothold` (Raibert 1986; the form used with [DC18], Bledt et al. 2018,
"MIT Cheetah 3: Design and Control of a Robust, Dynamic Quadruped Robot", IROS). The force -> torque map is
:func:`drake_gait.control.leg3d.stance_torques`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions

from ..stride_plan import leg_schedule
from .config3d import MpcConfig

GRAVITY = 9.81
N_LEGS = 4
#: names of the 12 tracked state entries (the 13th, gravity, is not tracked)
STATE_NAMES = ("roll", "pitch", "yaw", "x", "y", "z", "wx", "wy", "wz", "vx", "vy", "vz")


@dataclass(frozen=True)
class BodyState:
    """The trunk's centroidal state, world frame: roll-pitch-yaw (rad, Z-Y-X), COM position (m), angular
    velocity (rad/s) and COM velocity (m/s)."""

    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    omega: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def vector(self) -> np.ndarray:
        """The 13-state ``(Theta, p, omega, v, g)`` of [DC18]."""
        x = np.concatenate([self.rpy, self.position, self.omega, self.velocity, [-GRAVITY]]).astype(float)
        if x.shape != (13,) or not np.all(np.isfinite(x)):
            raise ValueError(f"BodyState {self!r} must hold four finite 3-vectors (drake_gait.control.centroidal_mpc)")
        return x


@dataclass(frozen=True)
class MpcPlan:
    """A solved plan: ``forces`` (H, 4, 3) per knot and foot (world, N, zero in swing), ``states`` (H, 12) the
    predicted states at the knots' ends, ``success`` (False: OSQP failed and ``forces`` are the static
    distribution, clipped to the bounds, a plan that at least carries the weight)."""

    forces: np.ndarray
    states: np.ndarray
    success: bool
    cost: float = field(default=float("nan"))

    @property
    def first(self) -> np.ndarray:
        """The forces to apply now, (4, 3), world frame, zero for swing feet."""
        return self.forces[0]


def rot_z(psi: float) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _skew(r) -> np.ndarray:
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@dataclass(frozen=True)
class VelocityCommand:
    """Body commands: forward and lateral speed in the heading frame (m/s), yaw rate (rad/s, + = left turn),
    trunk COM height (m); roll and pitch are held at zero."""

    vx: float = 0.0
    vy: float = 0.0
    yaw_rate: float = 0.0
    height: float = 0.5


def reference_from_command(state: BodyState, command: VelocityCommand, horizon: int, dt: float) -> np.ndarray:
    """The (H, 12) reference at the ends of the knots for ``command`` from ``state``: the yaw advances at the
    yaw rate from the current yaw, the position integrates the commanded velocity turned by that yaw from
    the current position, the height and roll/pitch are held at their targets ([DC18], the reference trajectory: the
    reference is integrated from the robot's current state and the commanded velocities). Only velocities
    are therefore fed back: a sideways or heading drift stays (it is the foot placement's to correct)."""
    x0 = state.vector()
    vals = (command.vx, command.vy, command.yaw_rate, command.height)
    if not all(math.isfinite(v) for v in vals) or command.height <= 0.0:
        raise ValueError(f"command {command!r} must be finite with height > 0 m (drake_gait.control.centroidal_mpc)")
    ref = np.zeros((horizon, 12))
    pos = x0[3:6].copy()
    for k in range(horizon):
        yaw = x0[2] + command.yaw_rate * (k + 1) * dt
        # the velocity of the knot's midpoint heading (trapezoid on the yaw)
        vel = rot_z(x0[2] + command.yaw_rate * (k + 0.5) * dt) @ np.array([command.vx, command.vy, 0.0])
        pos = pos + vel * dt
        ref[k, 0:3] = (0.0, 0.0, yaw)
        ref[k, 3:6] = (pos[0], pos[1], command.height)
        ref[k, 6:9] = (0.0, 0.0, command.yaw_rate)
        ref[k, 9:12] = rot_z(yaw) @ np.array([command.vx, command.vy, 0.0])
    return ref


def contact_schedule(phases, stance_time: float, swing_time: float, horizon: int, dt: float) -> np.ndarray:
    """(H, 4) stance flags at the knots' starts from each leg's phase now (rad, LEGS order; stance in
    [0, pi), eq 22) advancing at the generator's stance and swing rates (eqs 18-21: ``pi / T_st``,
    ``pi / T_sw``): the generator's own contact schedule over the horizon (as drake_gait.stride_plan)."""
    if not (stance_time > 0.0 and swing_time > 0.0):
        raise ValueError(f"stance_time = {stance_time!r}, swing_time = {swing_time!r} must be > 0 s (contact_schedule)")
    st, _ = leg_schedule(phases, 1.0 / stance_time, 1.0 / swing_time, dt * np.arange(horizon))
    return st


def raibert_foothold(hip_world, velocity, velocity_des, stance_time: float, gain: float | None = None,
                     height: float = 0.5, yaw_rate_des: float = 0.0, time_to_touchdown: float = 0.0,
                     ground_z: float = 0.0) -> np.ndarray:
    """Touchdown point (world, (..., 3)) of a swing foot: Raibert's heuristic in the form used with [DC18]
    (Bledt et al. 2018, MIT Cheetah 3, its step-location heuristic: ``p = p_hip + v T_st / 2 + k (v - v_des)
    + (h / 2g) v x omega_des``).

    ``hip_world`` (..., 3): the hip (or shoulder) now; it moves on by ``v * time_to_touchdown``. ``v T_st / 2``
    centres the stance sweep under the hip (neutral point); ``k (v - v_des)`` steps ahead of a body that is
    too fast, which slows it (``gain`` k, s; default ``sqrt(h / g)``, the capture-point time of a pendulum of
    the trunk height); the last term leans the step into a turn. Only the horizontal components of the
    velocities count; the point is put on the ground at ``ground_z``. Ab/adduction references come from
    its lateral component (drake_gait.control.leg3d.abduction_angle).
    """
    hip = np.asarray(hip_world, dtype=float)
    v = np.asarray(velocity, dtype=float)
    v_des = np.asarray(velocity_des, dtype=float)
    for name, a in (("hip_world", hip), ("velocity", v), ("velocity_des", v_des)):
        if a.shape[-1:] != (3,) or not np.all(np.isfinite(a)):
            raise ValueError(f"{name} has shape {a.shape} or non-finite values: expected finite (..., 3), world frame (raibert_foothold)")
    if not stance_time > 0.0:
        raise ValueError(f"stance_time = {stance_time!r} must be > 0 s (raibert_foothold)")
    if not height > 0.0:
        raise ValueError(f"height = {height!r} must be > 0 m (raibert_foothold)")
    k = math.sqrt(height / GRAVITY) if gain is None else float(gain)
    if not k >= 0.0:
        raise ValueError(f"gain = {gain!r} must be >= 0 s (raibert_foothold)")
    vh = v.copy()
    vh[..., 2] = 0.0
    vdh = v_des.copy()
    vdh[..., 2] = 0.0
    turn = 0.5 * height / GRAVITY * np.cross(vh, np.array([0.0, 0.0, yaw_rate_des]))
    p = hip + vh * time_to_touchdown + 0.5 * stance_time * vh + k * (vh - vdh) + turn
    p[..., 2] = ground_z
    return p


def static_forces(mass: float, levers, stance) -> np.ndarray:
    """The least-norm vertical stance forces (4, 3) that carry ``mass`` with no roll or pitch moment about the
    COM (the standing equilibrium ``sum f_z = m g``, ``sum r_y f_z = sum r_x f_z = 0``; least-squares if the
    feet cannot do it exactly, e.g. a diagonal pair off the COM). Vertical only, so the regulariser's centre
    holds no horizontal push; the full six-component least-squares split has some where the feet cannot
    balance the moments, but on the rigid-body trot tests the two give the same motion to within 1 mm.
    ``levers`` (4, 3): foot minus COM."""
    idx = np.flatnonzero(stance)
    out = np.zeros((N_LEGS, 3))
    if idx.size == 0:
        return out
    # vertical forces only: sum f_z = m g and no roll or pitch moment, r_y f_z and r_x f_z summing to zero
    g = np.vstack([np.ones(idx.size), levers[idx, 1], levers[idx, 0]])
    out[idx, 2] = np.linalg.lstsq(g, np.array([mass * GRAVITY, 0.0, 0.0]), rcond=None)[0]
    return out


class CentroidalMpc:
    """The convex MPC of the module docstring for a body of ``mass`` (kg) and rotational inertia
    ``inertia`` (3 x 3, body axes, about the COM, kg m^2; e.g. drake_gait.robots.table3_3d().inertia)."""

    def __init__(self, mass: float, inertia, config: MpcConfig | None = None):
        if not (math.isfinite(mass) and mass > 0.0):
            raise ValueError(f"mass = {mass!r} must be > 0 kg (CentroidalMpc)")
        i_b = np.asarray(inertia, dtype=float)
        if i_b.shape != (3, 3) or not np.all(np.isfinite(i_b)) or not np.allclose(i_b, i_b.T) \
                or np.any(np.linalg.eigvalsh(0.5 * (i_b + i_b.T)) <= 0.0):
            raise ValueError(f"inertia = {inertia!r} must be a symmetric positive-definite 3 x 3, kg m^2 (CentroidalMpc)")
        self.config = config or MpcConfig()
        self.config.validate()
        self.mass = float(mass)
        self.inertia = 0.5 * (i_b + i_b.T)
        self._solver = OsqpSolver()
        self._options = SolverOptions()
        for key, val in (("verbose", 0), ("polishing", 0), ("eps_abs", self.config.eps), ("eps_rel", self.config.eps),
                         ("max_iter", 20000)):
            self._options.SetOption(OsqpSolver.id(), key, val)

    def discrete_model(self, yaw: float, levers) -> tuple[np.ndarray, np.ndarray]:
        """(A_d 13 x 13, B_d 13 x 12) of one knot: the continuous model at ``yaw`` with lever arms ``levers``
        (4, 3; foot minus COM, world), held over ``dt`` (zero-order hold, exact; see the module docstring)."""
        rz = rot_z(yaw)
        a = np.zeros((13, 13))
        a[0:3, 6:9] = rz.T  # [DC18]: Theta' = R_z(psi)^T omega (roll, pitch small)
        a[3:6, 9:12] = np.eye(3)
        a[11, 12] = 1.0  # v_z' gets the gravity state
        i_w_inv = np.linalg.inv(rz @ self.inertia @ rz.T)
        b = np.zeros((13, 3 * N_LEGS))
        for i in range(N_LEGS):
            b[6:9, 3 * i:3 * i + 3] = i_w_inv @ _skew(levers[i])
            b[9:12, 3 * i:3 * i + 3] = np.eye(3) / self.mass
        m = np.zeros((25, 25))
        m[:13, :13] = a * self.config.dt
        m[:13, 13:] = b * self.config.dt
        # omega -> Theta, v -> p, g -> v -> p, u -> (omega, v) -> (Theta, p): M^3 = 0, so exp(M) = I + M + M^2/2
        e = np.eye(25) + m + 0.5 * m @ m
        return e[:13, :13], e[:13, 13:]

    def solve(self, state: BodyState, reference, schedule, feet) -> MpcPlan:
        """The plan for ``reference`` (H, 12), ``schedule`` (H, 4) bool and ``feet`` ((4, 3) or (H, 4, 3),
        world, m) from ``state`` (see the module docstring's contract)."""
        cfg = self.config
        x0 = state.vector()
        ref = np.asarray(reference, dtype=float)
        sched = np.asarray(schedule)
        if sched.ndim != 2 or sched.shape[1] != N_LEGS or sched.shape[0] < 1 or sched.dtype != bool:
            raise ValueError(f"schedule has shape {sched.shape}, dtype {sched.dtype}: expected (H, 4) bool, LEGS order "
                             "(CentroidalMpc.solve)")
        n_k = sched.shape[0]
        if ref.shape != (n_k, 12) or not np.all(np.isfinite(ref)):
            raise ValueError(f"reference has shape {ref.shape}: expected finite ({n_k}, 12) in STATE_NAMES order (CentroidalMpc.solve)")
        p_feet = np.asarray(feet, dtype=float)
        if p_feet.shape == (N_LEGS, 3):
            p_feet = np.broadcast_to(p_feet, (n_k, N_LEGS, 3))
        if p_feet.shape != (n_k, N_LEGS, 3) or not np.all(np.isfinite(p_feet)):
            raise ValueError(f"feet has shape {np.shape(feet)}: expected finite (4, 3) or ({n_k}, 4, 3), world, m (CentroidalMpc.solve)")

        # lever arms from the reference COM at each knot's start: the feet stay put while the body moves
        com_start = np.vstack([x0[3:6], ref[:-1, 3:6]])
        yaw_start = np.concatenate([[x0[2]], ref[:-1, 2]])
        levers = p_feet - com_start[:, None, :]
        legs = [np.flatnonzero(sched[k]) for k in range(n_k)]
        offset = np.cumsum([0] + [3 * len(lk) for lk in legs])
        n = int(offset[-1])
        forces = np.zeros((n_k, N_LEGS, 3))
        u_static = np.zeros(n)
        for k, lk in enumerate(legs):
            u_static[offset[k]:offset[k + 1]] = static_forces(self.mass, levers[k], sched[k])[lk].ravel()

        # condensed prediction X = A_qp x0 + B_qp U ([DC18], the condensed QP), columns only for stance feet
        a_qp = np.zeros((13 * n_k, 13))
        b_qp = np.zeros((13 * n_k, n))
        a_prod = np.eye(13)
        blocks = []
        for k in range(n_k):
            a_d, b_d = self.discrete_model(yaw_start[k], levers[k])
            cols = np.concatenate([np.arange(3 * i, 3 * i + 3) for i in legs[k]]) if legs[k].size else np.zeros(0, int)
            blocks.append((a_d, b_d[:, cols]))
        for k in range(n_k):
            a_prod = blocks[k][0] @ a_prod
            a_qp[13 * k:13 * k + 13] = a_prod
            # x_{k+1} = A_k x_k + B_k u_k: u_j enters through A_k ... A_{j+1} B_j
            gain = np.eye(13)
            for j in range(k, -1, -1):
                b_qp[13 * k:13 * k + 13, offset[j]:offset[j + 1]] = gain @ blocks[j][1]
                gain = gain @ blocks[j][0]
        q_diag = np.tile(np.concatenate([np.asarray(cfg.weights, dtype=float), [0.0]]), n_k)
        x_ref = np.hstack([ref, np.full((n_k, 1), -GRAVITY)]).ravel()
        free = a_qp @ x0 - x_ref
        if n == 0:  # flight over the whole horizon: nothing to plan
            states = (a_qp @ x0).reshape(n_k, 13)[:, :12]
            return MpcPlan(forces=forces, states=states, success=True, cost=float(free @ (q_diag * free)))
        bq = b_qp * q_diag[:, None]
        hess = 2.0 * (b_qp.T @ bq + cfg.force_weight * np.eye(n))
        grad = 2.0 * (bq.T @ free - cfg.force_weight * u_static)

        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        lo[2::3], hi[2::3] = cfg.f_min, cfg.f_max
        # friction pyramid per stance foot: +-f_x - mu f_z <= 0, +-f_y - mu f_z <= 0
        n_f = n // 3
        rows = np.zeros((4 * n_f, n))
        for j in range(n_f):
            for r, (axis, sign) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
                rows[4 * j + r, 3 * j + axis] = sign
                rows[4 * j + r, 3 * j + 2] = -cfg.friction
        # solve for the forces in units of the weight: unit-sized variables take OSQP ~50 iterations rather than ~300
        scale = self.mass * GRAVITY
        prog = MathematicalProgram()
        u = prog.NewContinuousVariables(n, "f")
        prog.AddQuadraticCost(scale * scale * hess, scale * grad, u, is_convex=True)
        prog.AddBoundingBoxConstraint(lo / scale, hi / scale, u)
        prog.AddLinearConstraint(rows, np.full(len(rows), -np.inf), np.zeros(len(rows)), u)
        result = self._solver.Solve(prog, None, self._options)
        ok = bool(result.is_success())
        if ok:
            sol = scale * result.GetSolution(u)
        else:
            # carry the weight at least: the static split, inside the bounds and the pyramid
            sol = u_static.copy()
            sol[2::3] = np.clip(sol[2::3], cfg.f_min, cfg.f_max)
            for axis in (0, 1):
                sol[axis::3] = np.clip(sol[axis::3], -cfg.friction * sol[2::3], cfg.friction * sol[2::3])
        for k, lk in enumerate(legs):
            forces[k, lk] = sol[offset[k]:offset[k + 1]].reshape(-1, 3)
        x_pred = a_qp @ x0 + b_qp @ sol
        err = x_pred - x_ref
        cost = float(err @ (q_diag * err) + cfg.force_weight * np.sum((sol - u_static) ** 2))
        return MpcPlan(forces=forces, states=x_pred.reshape(n_k, 13)[:, :12], success=ok, cost=cost)


__all__ = ["BodyState", "CentroidalMpc", "MpcConfig", "MpcPlan", "STATE_NAMES", "VelocityCommand", "contact_schedule",
           "raibert_foothold", "reference_from_command", "rot_z", "static_forces"]
