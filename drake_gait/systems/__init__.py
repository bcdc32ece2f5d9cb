"""Drake systems wrapping the generator: the Python :class:`GaitGenerator` and the FMU-backed ``FmuGaitGenerator``.

``FmuGaitGenerator`` is imported on first use, so importing this package needs neither fmpy nor a built FMU.
"""

from .gait_generator import OUTPUT_PORTS, GaitGenerator, GaitGenerator_, GaitSpeedInputError

__all__ = ["OUTPUT_PORTS", "FmuGaitGenerator", "GaitGenerator", "GaitGenerator_", "GaitSpeedInputError"]


def __getattr__(name: str):
    if name == "FmuGaitGenerator":
        from .fmu_generator import FmuGaitGenerator

        return FmuGaitGenerator
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
