"""drake-gait: speed-driven multi-gait joint-angle trajectories for quadrupeds (Choi 2021).

``drake_gait.core`` is the pure-numpy reference; ``drake_gait.systems`` (Drake) and ``fmu/`` (C)
wrap or port it.
"""

from .core import *  # noqa: F401,F403
from .core import __all__  # noqa: F401

__version__ = "0.1.0"
