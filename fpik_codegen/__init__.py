"""fpik-codegen: robot-arm kinematics from a DH table, generated as NumPy, C and CasADi code, and
the inversion-free "quasi-differential" fixed-point IK of Faitli & Tar."""

__version__ = "0.1.0"

from .c_solver import CTracker, load_solver
from .deform import Deformation, deformation, linear, saturating
from .errors import GeneratedOutputError, SpecError
from .kinematics import Kinematics, load
from .loader import load_arm
from .solver import (
    BatchSolveResult,
    FixedPointSolver,
    GainCheck,
    GainWarning,
    KinematicsLike,
    SolveResult,
    Status,
    TrackResult,
)

__all__ = [
    "BatchSolveResult",
    "CTracker",
    "Deformation",
    "FixedPointSolver",
    "GainCheck",
    "GainWarning",
    "GeneratedOutputError",
    "Kinematics",
    "KinematicsLike",
    "SolveResult",
    "SpecError",
    "Status",
    "TrackResult",
    "__version__",
    "deformation",
    "linear",
    "load",
    "load_arm",
    "load_solver",
    "saturating",
]
