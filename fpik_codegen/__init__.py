"""fpik-codegen: robot-arm kinematics from a DH table, generated as NumPy, C and CasADi code, and
the inversion-free "quasi-differential" fixed-point IK of Faitli & Tar."""

__version__ = "0.1.0"

from .errors import GeneratedOutputError, SpecError
from .kinematics import Kinematics, load
from .loader import load_arm

__all__ = ["GeneratedOutputError", "Kinematics", "SpecError", "__version__", "load", "load_arm"]
