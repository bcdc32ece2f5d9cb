"""Pure-numpy reference of the paper's generator (no Drake import here, nor below)."""

from . import equations
from .generator import GaitSample, GaitTrajectory, GeneratorState, SpeedInputError, TrajectoryGenerator, generate
from .params import BASIS_JOINTS, GAITS, JOINT_NAMES, LEGS, GaitParams, JointBasis, ParameterError, ParamSpec, from_flat, parameter_specs
from .profiles import ProfileError, SpeedProfile, paper_ramp, parse_profile

__all__ = [
    "BASIS_JOINTS", "GAITS", "JOINT_NAMES", "LEGS", "GaitParams", "GaitSample", "GaitTrajectory",
    "GeneratorState", "JointBasis", "ParamSpec", "ParameterError", "ProfileError", "SpeedInputError",
    "SpeedProfile", "TrajectoryGenerator", "equations", "from_flat", "generate", "paper_ramp",
    "parameter_specs", "parse_profile",
]

# fitting the basis to data (issue 17)
from .fitting import FitData, FitDataError, FitResult, fit, read_fit_csv  # noqa: E402

__all__ += ["FitData", "FitDataError", "FitResult", "fit", "read_fit_csv"]
