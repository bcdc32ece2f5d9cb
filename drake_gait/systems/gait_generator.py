"""The paper's generator as a Drake discrete-time system wrapping :class:`drake_gait.core.TrajectoryGenerator`."""

from __future__ import annotations

import logging
import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..core.generator import GeneratorState, SpeedInputError, TrajectoryGenerator
from ..core.params import GAITS, JOINT_NAMES, LEGS, GaitParams
from ..joint_map import IDENTITY, JointMap

_log = logging.getLogger(__name__)

#: Output ports in the order their discrete state groups are declared (group 0 is the memory).
OUTPUT_PORTS: tuple[tuple[str, int], ...] = (
    ("desired_state", 2 * len(JOINT_NAMES)),
    ("q_desired", len(JOINT_NAMES)),
    ("qdot_desired", len(JOINT_NAMES)),
    ("gait_likelihoods", len(GAITS)),
    ("footfall_offsets", len(LEGS)),
    ("leg_phases", len(LEGS)),
    ("stance", len(LEGS)),
)
#: Group 0 (the memory) holds the five floats of :class:`GeneratorState` and the time of the last sample
#: taken (NaN: none yet).
#: How the periodic sample is taken: "unrestricted" (the default; a discrete plant stepping at t_k sees
#: sample k) or "discrete" (it sees sample k - 1; no other state is touched, so it is cheaper in a loop).
UPDATE_KINDS: tuple[str, ...] = ("unrestricted", "discrete")


class GaitSpeedInputError(SpeedInputError):
    """A NaN or infinite value on a GaitGenerator's ``speed`` input, with where and when it came."""

    def __init__(self, value: float, index: int, time: float, system: str):
        super().__init__(value, index)
        self.time = time
        self.system = system
        self.args = (f"GaitGenerator '{system}': speed input = {value!r} m/s at t = {time:.6g} s (sample {index}) "
                     "is invalid: it must be a finite number",)

    def __str__(self) -> str:
        return self.args[0]


def _outputs(sample, joint_map: JointMap) -> tuple[np.ndarray, ...]:
    return (joint_map.desired_state(sample.q, sample.qdot), sample.q, sample.qdot, sample.likelihoods,
            sample.offsets, sample.phases, sample.stance.astype(float))


class GeneratorPorts:
    """What :class:`GaitGenerator` and ``FmuGaitGenerator`` share, as a mixin of their ``LeafSystem_[T]``:
    the ``speed`` input, discrete group 0 as the generator's memory, one state output port per output
    group (so evaluating an output runs no Python), the speed check and the output writer."""

    def _declare_ports(self, memory: np.ndarray, defaults) -> None:
        self._speed_port = self.DeclareVectorInputPort("speed", 1)
        self._memory_index = self.DeclareDiscreteState(memory)
        self._group_indices = []
        for (name, size), value in zip(OUTPUT_PORTS, defaults, strict=True):
            if np.shape(value) != (size,):
                raise ValueError(f"output '{name}' must have {size} entries, not {np.shape(value)}")
            index = self.DeclareDiscreteState(np.asarray(value, dtype=float))
            self._group_indices.append(index)
            self.DeclareStateOutputPort(name, index)

    @property
    def gait_params(self) -> GaitParams:
        return self._params

    @property
    def joint_map(self) -> JointMap:
        return self._joint_map

    def get_speed_input_port(self):
        return self._speed_port

    def get_desired_state_output_port(self):
        return self.GetOutputPort("desired_state")

    def _speed(self, context, index: int) -> float:
        u = float(self._speed_port.Eval(context)[0])
        if not math.isfinite(u):
            raise GaitSpeedInputError(u, index, context.get_time(), self.get_name())
        # The live port is fed by another system at run time: out of range it is clamped (as the core
        # would), said once per system and bound through logging, so a caller can route or silence it.
        high = self._params.max_speed
        if u < 0.0 or u > high:
            bound = "low" if u < 0.0 else "high"
            warned = getattr(self, "_warned_bounds", None)
            if warned is None:
                warned = self._warned_bounds = set()
            if bound not in warned:
                warned.add(bound)
                _log.warning("%s: speed input %r m/s at t = %.6g s %s; clamped to %g m/s (further values beyond "
                             "this bound are clamped silently)", self.get_name() or "GaitGenerator", u,
                             context.get_time(), "is negative" if u < 0.0 else f"is above max_speed = {high:g} m/s",
                             0.0 if u < 0.0 else high)
            u = 0.0 if u < 0.0 else high
        return u

    def _write_outputs(self, values, groups) -> None:
        """Write the output groups into ``groups`` (the DiscreteValues being updated)."""
        for index, value in zip(self._group_indices, values, strict=True):
            groups.get_mutable_value(index)[:] = value


@TemplateSystem.define("GaitGenerator_", T_list=(float, AutoDiffXd))
def GaitGenerator_(T):
    class Impl(GeneratorPorts, LeafSystem_[T]):
        """Speed-driven multi-gait joint-angle trajectories (Choi 2021) as a discrete-time Drake system.

        .. pydrake_system::

            name: GaitGenerator
            input_ports:
            - speed
            output_ports:
            - desired_state
            - q_desired
            - qdot_desired
            - gait_likelihoods
            - footfall_offsets
            - leg_phases
            - stance

        Ports (all vectors; SI units; joints in ``JOINT_NAMES`` order, legs in ``LEGS`` order, gaits in
        ``GAITS`` order):

        * ``speed`` (1): commanded forward speed, m/s. NaN or infinity raises :class:`GaitSpeedInputError`
          out of the simulation; values outside [0, max_speed] are clamped (said once per bound through ``logging``).
        * ``desired_state`` (24): ``joint_map.desired_state(q, qdot)`` -- the model's joint angles then
          rates, laid out for a MultibodyPlant's desired-state input (actuators in ``JOINT_NAMES`` order).
        * ``q_desired`` / ``qdot_desired`` (12): the core's ``q`` and ``qdot``, paper convention, rad, rad/s.
        * ``gait_likelihoods`` (5), ``footfall_offsets`` (4), ``leg_phases`` (4, rad in [0, 2 pi)).
        * ``stance`` (4): 1.0 for a leg in stance, 0.0 in swing.

        Timing: one periodic update at ``params.sample_period`` (offset 0) is the only Python callback. The
        update at t_k reads ``speed(t_k)``, takes the core's sample k (``TrajectoryGenerator.step``) and
        writes every discrete state group; all outputs are state output ports, so evaluating them runs no
        Python. After the update at t_k the outputs equal the core's sample k. By default (``update=
        "unrestricted"``) the update is an unrestricted one (as FmuGaitGenerator's): Drake applies those
        before the discrete updates of the same instant, so a discrete system that reads its input in its
        update at t_k uses sample k, at the price of Drake treating the whole diagram state as changed (a
        plant's state-dependent caches are then computed again in its step). ``update="discrete"`` takes
        the sample in a discrete update, computed from the same context as every other discrete update of
        t_k: systems updated at t_k then see sample k-1 (one sample of latency, as with any discrete
        controller) and the closed loop runs somewhat faster (benchmarks/bench_drake.py). With the
        default, a discrete system that reads its input in its update at t_k uses sample k -- e.g.
        a MultibodyPlant with ``use_sampled_output_ports=False``, which then moves exactly as when fed by a
        TrajectorySource of the offline trajectory with knots at t_k. A MultibodyPlant with sampled output
        ports (``MultibodyPlantConfig``'s default) steps from its inputs as they were before the updates
        of t_k, so it uses sample k-1 (one sample period of delay; a TrajectorySource reproduces it with
        knots at t_(k+1)). Publish events at t_k (loggers) also run before the updates of t_k: they record
        sample k-1.

        Before the first update: a freshly allocated context holds the outputs of ``peek(0)`` (the pose at
        standstill for the initial state). ``Simulator.Initialize()`` runs an initialization event that
        replaces them by ``peek(speed(t0))``, so from t0 on the outputs are sample 0 of the actual command
        both before and after the update at t0 (which then only advances the phase). The event does nothing
        to a context that has already taken a sample, so a saved context restored into a simulator and
        re-initialised continues exactly where it left off.

        State: group 0 holds the generator's memory (``GeneratorState.as_array()`` and the time of the
        last sample taken); groups 1-7 hold the outputs. ``generator_state(context)`` /
        ``set_generator_state(context, state)`` read and write the memory.

        Clone() works through Drake's scalar conversion: ``GaitGenerator_[AutoDiffXd]`` exists so the
        clone can round-trip through it, but the generator computes in double only and its AutoDiffXd
        instantiation raises if it is ever updated. pydrake hands the clone of a Python leaf system back
        inside a one-system ``_WrappedSystem`` diagram (ports in the same order, named ``wrapped_<port>``);
        ``.unwrap()`` is the GaitGenerator itself. Diagrams holding a GaitGenerator clone as usual.
        """

        def _construct(self, params: GaitParams | None = None, joint_map: JointMap | None = None,
                       initial_state: GeneratorState | None = None, update: str = "unrestricted", converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            if update not in UPDATE_KINDS:
                raise ValueError(f"GaitGenerator update = {update!r} must be one of {UPDATE_KINDS}")
            self._update_kind = update
            self._params = params or GaitParams()
            self._joint_map = joint_map or IDENTITY
            self._initial_state = initial_state or GeneratorState()
            # The core object is a calculator only: its state is loaded from the context at every
            # update, so several contexts (and clones) never share memory through it.
            self._gen = TrajectoryGenerator(self._params, self._initial_state)
            defaults = _outputs(self._gen.peek(0.0), self._joint_map)
            self._declare_ports(np.append(self._initial_state.as_array(), math.nan), defaults)
            double = T is float
            update_cb = self._update if double else self._refuse
            init_cb = self._initialize if double else self._refuse
            if update == "unrestricted":
                # Applied before the discrete updates of the same instant: a discrete plant stepping at
                # t_k from its input sees sample k. Drake then treats the whole state as changed, so the
                # plant's state-dependent caches are computed again in its step (benchmarks/bench_drake.py).
                self.DeclarePeriodicUnrestrictedUpdateEvent(self._params.sample_period, 0.0, update_cb)
                self.DeclareInitializationUnrestrictedUpdateEvent(init_cb)
            else:
                # Computed from the same context as the other discrete updates of t_k: a plant stepping at
                # t_k sees sample k - 1 (one sample of latency, as any discrete controller), and nothing but
                # discrete state is touched.
                self.DeclarePeriodicDiscreteUpdateEvent(
                    self._params.sample_period, 0.0,
                    (lambda context, discrete: update_cb(context, discrete)) if double else self._refuse)
                self.DeclareInitializationDiscreteUpdateEvent(
                    (lambda context, discrete: init_cb(context, discrete)) if double else self._refuse)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._joint_map, other._initial_state, other._update_kind,
                            converter=converter)

        @property
        def update_kind(self) -> str:
            return self._update_kind

        def _groups(self, state):
            return state if self._update_kind == "discrete" else state.get_mutable_discrete_state()

        # ---- accessors -------------------------------------------------------------------------
        @property
        def initial_state(self) -> GeneratorState:
            return self._initial_state

        def generator_state(self, context) -> GeneratorState:
            """The core's state held in ``context`` (the next sample's index, phase, speed memory)."""
            return GeneratorState.from_array(context.get_discrete_state(self._memory_index).value()[:5])

        def set_generator_state(self, context, state: GeneratorState) -> None:
            """Load ``state`` into ``context``; the next update (and initialization) start from it."""
            self._gen.state = state  # validates
            context.SetDiscreteState(self._memory_index, np.append(state.as_array(), math.nan))

        # ---- events ----------------------------------------------------------------------------
        def _refuse(self, context, state):
            raise TypeError(f"GaitGenerator_[{T.__name__}] cannot be updated: the generator computes in "
                            "double only (this instantiation exists for Clone())")

        def _update(self, context, state):
            memory = context.get_discrete_state(self._memory_index).value()
            t = context.get_time()
            if memory[5] == t:
                return  # this instant's sample is already in the state (re-initialised at t)
            self._gen.state = GeneratorState.from_array(memory[:5])
            sample = self._gen.step(self._speed(context, self._gen.state.step))
            groups = self._groups(state)
            memory = groups.get_mutable_value(self._memory_index)
            memory[:5] = self._gen.state.as_array()
            memory[5] = t
            self._write_outputs(_outputs(sample, self._joint_map), groups)

        def _initialize(self, context, state):
            memory = context.get_discrete_state(self._memory_index).value()
            if not math.isnan(memory[5]):
                return  # a context that has run keeps its outputs
            self._gen.state = GeneratorState.from_array(memory[:5])
            self._write_outputs(_outputs(self._gen.peek(self._speed(context, self._gen.state.step)), self._joint_map),
                                self._groups(state))

    return Impl


#: The double instantiation, the one to use: ``GaitGenerator(params, joint_map, initial_state)``.
GaitGenerator = GaitGenerator_[None]
