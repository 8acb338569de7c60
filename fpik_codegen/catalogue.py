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


#: The emitters of the generator, in output order (the manifest's ``emitters`` names those run).
EMITTER_NAMES = ("numpy", "c", "c_solver", "casadi")
#: What ``fpik-gen --emit`` chooses from -- the backends -- and the emitters each one runs: ``c``
#: is the C kinematics and the C solvers (the trackers), in output order.
BACKEND_EMITTERS: dict[str, tuple[str, ...]] = {
    "numpy": ("numpy",),
    "c": ("c", "c_solver"),
    "casadi": ("casadi",),
}
BACKEND_NAMES = tuple(BACKEND_EMITTERS)


def emitters_of(backends: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """The emitters that ``backends`` (names of :data:`BACKEND_NAMES`) run, in output order."""
    wanted = {e for b in backends for e in BACKEND_EMITTERS[b]}
    return tuple(e for e in EMITTER_NAMES if e in wanted)


def backends_of(emitters: tuple[str, ...]) -> tuple[str, ...]:
    """The backends whose every emitter is among ``emitters``, in :data:`BACKEND_NAMES` order."""
    return tuple(b for b, own in BACKEND_EMITTERS.items() if set(own) <= set(emitters))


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


#: The functions ``<arm>_<solver>_<part>`` that ``<arm>_solver.h`` declares for every solver
#: (``target``: pose tasks only).
SOLVER_PUBLIC_PARTS = (
    "solve",
    "solve_restarts",
    "track",
    "track_report",
    "track_batch",
    "track_batch_report",
    "limits",
    "target",
)
#: Name parts of every generated solver function ``<arm>_<solver>_<part>`` (name-collision checks):
#: the public ones, then the file-local helpers of ``<arm>_solver.c``.
SOLVER_FUNCTION_PARTS = (
    *SOLVER_PUBLIC_PARTS,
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
