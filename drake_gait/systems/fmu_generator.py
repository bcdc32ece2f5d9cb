"""The C generator, through its FMI 2.0 co-simulation FMU, as a Drake system with the ports of
:class:`drake_gait.systems.GaitGenerator`.

:class:`GaitFmu` is the thin Python driver (fmpy's ``FMU2Slave`` plus variable names, captured log
messages and FMU-state bytes); :class:`FmuGaitGenerator` is the Drake system built on it.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import struct
import warnings
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2FMUstate,
)
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..core.generator import GeneratorState, TrajectoryGenerator
from ..core.params import GAITS, JOINT_NAMES, LEGS, GaitParams, parameter_specs
from ..joint_map import IDENTITY, JointMap
from .gait_generator import GeneratorPorts

#: the Real outputs in the order GaitFmu.sample() returns them
REAL_OUTPUTS: tuple[str, ...] = (tuple(f"q_{j}" for j in JOINT_NAMES) + tuple(f"qdot_{j}" for j in JOINT_NAMES)
                                 + tuple(f"likelihood_{g}" for g in GAITS) + tuple(f"offset_{leg}" for leg in LEGS)
                                 + tuple(f"phi_{leg}" for leg in LEGS) + ("t_cycle", "duty"))
BOOL_OUTPUTS: tuple[str, ...] = tuple(f"stance_{leg}" for leg in LEGS)


class FmuError(RuntimeError):
    """An FMI call that the FMU refused; the message is the FMU's own log message."""


class GaitFmu:
    """One instance of the FMI 2 FMU, initialised with ``params`` at ``start_time``.

    ``log`` collects every ``(status, category, message)`` the FMU logs; warnings (clamped speeds) are
    also re-issued as Python warnings, as the core issues them.
    """

    def __init__(self, fmu_path: Path, params: GaitParams | None = None, start_time: float = 0.0,
                 instance_name: str = "gait", unzip_dir: Path | None = None):
        self.fmu_path = Path(fmu_path)
        self.model_description = read_model_description(str(self.fmu_path))
        self._own_dir = unzip_dir is None
        self.unzip_dir = Path(unzip_dir) if unzip_dir else Path(extract(str(self.fmu_path)))
        self.vr = {v.name: v.valueReference for v in self.model_description.modelVariables}
        self.types = {v.name: v.type for v in self.model_description.modelVariables}
        self.log: list[tuple[int, str, str]] = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._on_log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(_free)
        self.slave = FMU2Slave(guid=self.model_description.guid, unzipDirectory=str(self.unzip_dir),
                               modelIdentifier=self.model_description.coSimulation.modelIdentifier,
                               instanceName=instance_name)
        self.slave.instantiate(callbacks=self._callbacks)
        self._real_vrs = [self.vr[n] for n in REAL_OUTPUTS]
        self._bool_vrs = [self.vr[n] for n in BOOL_OUTPUTS]
        self._speed_vr = [self.vr["speed"]]
        self._state = fmi2FMUstate()
        self.params = params or GaitParams()
        self.sample_period = self.params.sample_period
        self.start_time = float(start_time)
        self.initialize(self.params, start_time)

    def _on_log(self, env, instance, status, category, message):
        text = message.decode("utf-8", "replace").replace("%%", "%") if message else ""  # FMI 2: a printf format
        self.log.append((int(status), category.decode() if category else "", text))
        if status == 1:
            warnings.warn(text, stacklevel=2)

    def call(self, fn, *args):
        """Run an FMI call; an error status raises :class:`FmuError` with the FMU's message."""
        n = len(self.log)
        try:
            return fn(*args)
        except FMICallException as exc:
            msgs = [m for s, _, m in self.log[n:] if s >= 3]
            raise FmuError("; ".join(msgs) or str(exc)) from None

    def set_parameters(self, params: GaitParams) -> None:
        default = {s.name: s.value for s in parameter_specs()}
        for spec in parameter_specs(params):
            if spec.value == default[spec.name]:
                continue
            if spec.type == "Boolean":
                self.call(self.slave.setBoolean, [self.vr[spec.name]], [bool(spec.value)])
            else:
                self.call(self.slave.setReal, [self.vr[spec.name]], [float(spec.value)])

    def initialize(self, params: GaitParams, start_time: float = 0.0) -> None:
        self.call(self.slave.setupExperiment, None, start_time)
        self.call(self.slave.enterInitializationMode)
        self.set_parameters(params)
        self.call(self.slave.exitInitializationMode)

    def reset(self) -> None:
        self.call(self.slave.reset)
        self.initialize(self.params, self.start_time)

    # ---- stepping ----
    def set_speed(self, u: float) -> None:
        self.call(self.slave.setReal, self._speed_vr, [float(u)])

    def outputs(self) -> tuple[np.ndarray, np.ndarray]:
        """``(reals in REAL_OUTPUTS order, stance flags)`` at the current communication point."""
        return (np.array(self.call(self.slave.getReal, self._real_vrs)),
                np.array(self.call(self.slave.getBoolean, self._bool_vrs), dtype=bool))

    def do_step(self, t: float, h: float) -> None:
        self.call(self.slave.doStep, t, h)

    def sample(self, k: int, u: float) -> tuple[np.ndarray, np.ndarray]:
        """Sample k from command ``u`` (the FMU must be at t_k), then commit it (doStep over one period)."""
        t = self.start_time + k * self.sample_period
        self.set_speed(u)
        out = self.outputs()
        self.do_step(t, self.sample_period)
        return out

    # ---- FMU state ----
    def get_state_bytes(self) -> bytes:
        self.call(self.slave.fmi2GetFMUstate, self.slave.component, ctypes.byref(self._state))
        return self.call(self.slave.serializeFMUstate, self._state)

    def set_state_bytes(self, data: bytes) -> None:
        self.call(self.slave.deSerializeFMUstate, data, self._state)
        self.call(self.slave.setFMUstate, self._state)

    def close(self) -> None:
        slave, self.slave = getattr(self, "slave", None), None
        if slave is not None:
            try:
                if self._state:
                    slave.freeFMUstate(self._state)
                slave.freeInstance()
            except Exception:  # noqa: BLE001 - freeing during interpreter shutdown must not raise
                pass
        if getattr(self, "_own_dir", False) and getattr(self, "unzip_dir", None):
            shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __del__(self):
        self.close()


_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_libc.free.argtypes = [ctypes.c_void_p]


def _calloc(n, size):
    return _libc.calloc(n, size)


def _free(ptr):
    _libc.free(ptr)


def decode_generator_state(data: bytes) -> GeneratorState:
    """The tick counter and core state in a serialized FMU state (layout: docs/fmu.md)."""
    n_params = len(parameter_specs())
    if len(data) < 52 + 8 * (n_params + 8) or data[:8] != b"QGaitFMU":
        raise ValueError(f"not a serialized QuadrupedGait FMU state ({len(data)} bytes)")
    (n,) = struct.unpack_from("<q", data, 44)
    phase, last_speed, filter_speed, filter_accel = struct.unpack_from("<4d", data, 52 + 8 * (n_params + 4))
    return GeneratorState(n, phase, last_speed, filter_speed, filter_accel)


def default_fmu_path() -> Path:
    """The FMI 2 FMU of the current sources, built into the user cache on first use."""
    from ..fmu_build import cached_fmu

    return cached_fmu(2)


def _unpack(reals: np.ndarray, stance: np.ndarray, joint_map: JointMap) -> tuple[np.ndarray, ...]:
    q, qdot = reals[:12], reals[12:24]
    return (joint_map.desired_state(q, qdot), q, qdot, reals[24:29], reals[29:33], reals[33:37],
            stance.astype(float))


@TemplateSystem.define("FmuGaitGenerator_", T_list=(float, AutoDiffXd))
def FmuGaitGenerator_(T):
    class Impl(GeneratorPorts, LeafSystem_[T]):
        """:class:`GaitGenerator`'s twin computed by the C FMU; a drop-in with the same ports and timing.

        .. pydrake_system::

            name: FmuGaitGenerator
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

        Ports, units and timing are those of :class:`drake_gait.systems.GaitGenerator`. One periodic
        unrestricted update at ``sample_period`` (offset 0) sets the FMU's ``speed`` to ``speed(t_k)``, reads
        sample k's outputs into the discrete state (all outputs are state output ports), and commits the
        sample with ``fmi2DoStep(t_k, T)``. An initialization event writes sample 0 of ``speed(t0)`` (a
        peek, nothing committed) so the outputs are right from t0 on, as in GaitGenerator.

        State: discrete group 0 is ``[k, t_last]`` (samples taken, time of the last one; NaN: none yet),
        groups 1-7 the outputs, and one abstract state holds the FMU's serialized FMU state (bytes). The
        single FMU instance of this system is a calculator: before each update it is loaded from the
        context's bytes (skipped when they are the bytes it already holds), so several contexts, saved and
        restored contexts and Clone()s never share memory through it.

        Clone() works through Drake's scalar conversion, as for GaitGenerator (the AutoDiffXd instantiation
        holds no FMU and raises if updated); every double instance loads its own FMU instance.
        """

        def _construct(self, params: GaitParams | None = None, joint_map: JointMap | None = None,
                       fmu_path: Path | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self._params = params or GaitParams()
            self._joint_map = joint_map or IDENTITY
            self._fmu_path = Path(fmu_path) if fmu_path is not None else None
            double = T is float
            self._fmu = None
            if double:
                self._fmu_path = self._fmu_path or default_fmu_path()
                self._fmu = GaitFmu(self._fmu_path, self._params, 0.0, instance_name="FmuGaitGenerator")
                initial = self._fmu.get_state_bytes()
                self._fmu.set_speed(0.0)
                defaults = _unpack(*self._fmu.outputs(), self._joint_map)
                self._loaded = initial
            else:
                initial = b""
                defaults = _unpack_core(TrajectoryGenerator(self._params).peek(0.0), self._joint_map)
                self._loaded = None
            self._declare_ports(np.array([0.0, math.nan]), defaults)
            self._fmu_state_index = self.DeclareAbstractState(AbstractValue.Make(initial))
            self.DeclarePeriodicUnrestrictedUpdateEvent(self._params.sample_period, 0.0,
                                                        self._update if double else self._refuse)
            self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize if double else self._refuse)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._joint_map, other._fmu_path, converter=converter)

        # ---- accessors -------------------------------------------------------------------------
        @property
        def fmu_path(self) -> Path | None:
            return self._fmu_path

        def samples_taken(self, context) -> int:
            return int(context.get_discrete_state(self._memory_index).value()[0])

        def fmu_state(self, context) -> bytes:
            """The serialized FMU state held in ``context``."""
            return context.get_abstract_state(self._fmu_state_index).get_value()

        def generator_state(self, context) -> GeneratorState:
            """The core's state inside the FMU state held in ``context`` (as ``GaitGenerator.generator_state``)."""
            return decode_generator_state(self.fmu_state(context))

        # ---- events ----------------------------------------------------------------------------
        def _refuse(self, context, state):
            raise TypeError(f"FmuGaitGenerator_[{T.__name__}] cannot be updated: the FMU computes in double "
                            "only (this instantiation exists for Clone())")

        def _load(self, context) -> None:
            data = self.fmu_state(context)
            if data is not self._loaded and data != self._loaded:
                self._fmu.set_state_bytes(data)
                self._loaded = data

        def _update(self, context, state):
            k_taken, t_last = context.get_discrete_state(self._memory_index).value()
            t = context.get_time()
            if t_last == t:
                return  # this instant's sample is already in the state
            k = int(k_taken)
            u = self._speed(context, k)
            self._load(context)
            reals, stance = self._fmu.sample(k, u)
            data = self._fmu.get_state_bytes()
            self._loaded = data
            state.get_mutable_abstract_state(self._fmu_state_index).set_value(data)
            state.get_mutable_discrete_state(self._memory_index).SetFromVector(np.array([k + 1.0, t]))
            self._write_outputs(_unpack(reals, stance, self._joint_map), state.get_mutable_discrete_state())

        def _initialize(self, context, state):
            k_taken, t_last = context.get_discrete_state(self._memory_index).value()
            if not math.isnan(t_last):
                return  # a context that has run keeps its outputs
            u = self._speed(context, int(k_taken))
            self._load(context)
            self._fmu.set_speed(u)  # a peek: sample k from the current input, nothing committed
            self._loaded = None  # the instance's input now differs from the context's bytes
            self._write_outputs(_unpack(*self._fmu.outputs(), self._joint_map), state.get_mutable_discrete_state())

    return Impl


def _unpack_core(sample, joint_map: JointMap) -> tuple[np.ndarray, ...]:
    return (joint_map.desired_state(sample.q, sample.qdot), sample.q, sample.qdot, sample.likelihoods,
            sample.offsets, sample.phases, sample.stance.astype(float))


#: The double instantiation: ``FmuGaitGenerator(params, joint_map, fmu_path)``.
FmuGaitGenerator = FmuGaitGenerator_[None]

__all__ = ["BOOL_OUTPUTS", "FmuError", "FmuGaitGenerator", "FmuGaitGenerator_", "GaitFmu", "REAL_OUTPUTS",
           "decode_generator_state", "default_fmu_path"]
