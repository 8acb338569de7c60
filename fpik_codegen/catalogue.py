"""What a generated folder holds, by name: file names, function names and output shapes.

The one place that spells these out. The emitters (generation time) write files and functions
under these names; the run-time loaders (``runtime/``) find them here. Importing this module loads
nothing but the standard library.
"""

from __future__ import annotations

from dataclasses import dataclass

MANIFEST_FILE = "manifest.json"
#: The shape of an arm name (and of point and solver names): lower-case words joined by single
#: underscores. Every file of a folder is named after the arm, so a manifest whose name has this
#: shape names files inside its folder only.
WORDS_PATTERN = r"[a-z][a-z0-9]*(?:_[a-z0-9]+)*"


def numpy_module_file(arm: str) -> str:
    return f"{arm}_kinematics.py"


def c_header_file(arm: str) -> str:
    return f"{arm}_kinematics.h"


def c_source_file(arm: str) -> str:
    return f"{arm}_kinematics.c"


def solver_header_file(arm: str) -> str:
    return f"{arm}_solver.h"


def solver_source_file(arm: str) -> str:
    return f"{arm}_solver.c"


def solver_batch_file(arm: str) -> str:
    """track_batch's packs and lanes (host target): compiled instead of the solver source, which
    it includes."""
    return f"{arm}_solver_batch.c"


def casadi_serialized_file(arm: str) -> str:
    return f"{arm}.casadi"


def casadi_codegen_base(arm: str) -> str:
    return f"{arm}_casadi"


def batch_name(function: str) -> str:
    """The name of the batched C variant of ``function``."""
    return f"{function}_batch"


@dataclass(frozen=True)
class OutputShape:
    """One output array of a generated function: C/NumPy argument name and shape (no batch)."""

    name: str
    shape: tuple[int, ...]


@dataclass(frozen=True)
class FunctionEntry:
    """A generated function: its name, the point it belongs to (if any), and its outputs."""

    name: str
    point: str | None
    outputs: tuple[OutputShape, ...]


def point_functions(point: str, n: int) -> tuple[FunctionEntry, ...]:
    """The three functions generated per task point, in output order."""
    pos = OutputShape("pos", (3,))
    jac = OutputShape("jac", (3, n))
    return (
        FunctionEntry(f"position_{point}", point, (pos,)),
        FunctionEntry(f"jacobian_{point}", point, (jac,)),
        FunctionEntry(f"position_jacobian_{point}", point, (pos, jac)),
    )


def tool_functions(n: int) -> tuple[FunctionEntry, ...]:
    """The functions generated once per arm, after the point functions."""
    return (
        FunctionEntry("pose", None, (OutputShape("T", (4, 4)),)),
        FunctionEntry("geometric_jacobian", None, (OutputShape("J", (6, n)),)),
    )


def catalogue(points: tuple[str, ...], n: int) -> tuple[FunctionEntry, ...]:
    """Every generated kinematics function of an arm with these points and n joints, in order."""
    entries: list[FunctionEntry] = []
    for point in points:
        entries.extend(point_functions(point, n))
    entries.extend(tool_functions(n))
    return tuple(entries)


#: Name parts of every generated solver function ``<arm>_<solver>_<part>`` (name-collision checks):
#: the public ones, then the file-local helpers of ``<arm>_solver.c``.
SOLVER_FUNCTION_PARTS = (
    "solve",
    "track",
    "track_report",
    "track_batch",
    "track_batch_report",
    "limits",
    "target",
    "lane",
    "trig",
    "turn",
    "task",
    "kinematics",
    "residual",
    "direction",
    "begin",
    "open",
    "state",
    "iterate",
    "advance",
    "follow",
    "start_step",
    "finish",
    "run",
    "config",
    "pack",
    "vtask",
    "vturn",
    "vresidual",
    "vdirection",
    "vclamp",
    "pack_stop",
    "pack_iterate",
    "pack_load",
    "pack_start",
    "pack_run",
    "solve_restarts",
    "inputs_ok",
    "limit",
    "solver",
)

#: Arm-level names of the solver C ``<arm>_<name>`` (types and file-local helpers).
ARM_SOLVER_NAMES = (
    "fp_config",
    "fp_report",
    "fp_status",
    "fp_config_default",
    "fp_inline",
    "fp_finite",
    "fp_inputs_ok",
    "fp_set_report",
    "fp_limit",
    "fp_e_ref",
    "fp_turn",
    "fp_vec",
    "fp_mask",
    "fp_splat",
    "fp_blend",
    "fp_any",
    "fp_sqrt",
    "fp_vturn",
    "fp_halton",
    "fp_seed",
    "fp_clamp",
    "fp_limited",
    "fp_solver",
    "fp_solve",
    "fp_solve_restarts",
    "fp_track",
    "fp_track_batch",
    "fp_limits",
)

#: Compile-time options of the generated solver source, ``-D<ARM>_FP_<OPTION>``: evaluate F as
#: written (a flag), the largest angle change turned rather than evaluated (0: evaluate every
#: iterate), trajectories track_batch interleaves per thread on scalars, track_batch on vectors
#: (1, where the compiler offers them) or on scalars (0).
SOLVER_BUILD_OPTIONS = ("LITERAL_F", "TURN_MAX", "LANES", "SIMD")
