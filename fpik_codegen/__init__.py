"""fpik-codegen: robot-arm kinematics from a DH table or a URDF, generated as NumPy, C and CasADi
code, and the inversion-free "quasi-differential" fixed-point IK of Faitli & Tar.

The package has four layers (see the README's "How it is built"): ``spec`` reads arm files and
URDFs, ``codegen`` derives and writes code (sympy, jinja2, casadi), ``runtime`` loads generated
folders (numpy, ctypes), ``solver`` is the Python fixed-point solver. Importing the package loads
none of them: each public name below is imported on first use, so evaluating generated code
never pulls in the generator.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.2.0"

#: public name -> module that defines it
_EXPORTS = {
    "CTracker": "fpik_codegen.runtime.c_tracker",
    "load_solver": "fpik_codegen.runtime.c_tracker",
    "Kinematics": "fpik_codegen.runtime.kinematics",
    "load": "fpik_codegen.runtime.kinematics",
    "load_arm": "fpik_codegen.spec.loader",
    "GeneratedOutputError": "fpik_codegen.errors",
    "SpecError": "fpik_codegen.errors",
    "Deformation": "fpik_codegen.solver.deform",
    "deformation": "fpik_codegen.solver.deform",
    "linear": "fpik_codegen.solver.deform",
    "saturating": "fpik_codegen.solver.deform",
    "BatchSolveResult": "fpik_codegen.solver.results",
    "SolveResult": "fpik_codegen.solver.results",
    "Status": "fpik_codegen.solver.results",
    "TrackResult": "fpik_codegen.solver.results",
    "FixedPointSolver": "fpik_codegen.solver.loop",
    "KinematicsLike": "fpik_codegen.solver.loop",
    "GainCheck": "fpik_codegen.solver.diagnostics",
    "GainWarning": "fpik_codegen.solver.diagnostics",
    "Predictor": "fpik_codegen.settings",
    "SolverVariant": "fpik_codegen.settings",
}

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
    "Predictor",
    "SolveResult",
    "SolverVariant",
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

if TYPE_CHECKING:
    from fpik_codegen.errors import GeneratedOutputError, SpecError
    from fpik_codegen.runtime.c_tracker import CTracker, load_solver
    from fpik_codegen.runtime.kinematics import Kinematics, load
    from fpik_codegen.settings import Predictor, SolverVariant
    from fpik_codegen.solver.deform import Deformation, deformation, linear, saturating
    from fpik_codegen.solver.diagnostics import GainCheck, GainWarning
    from fpik_codegen.solver.loop import FixedPointSolver, KinematicsLike
    from fpik_codegen.solver.results import BatchSolveResult, SolveResult, Status, TrackResult
    from fpik_codegen.spec.loader import load_arm


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'fpik_codegen' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
