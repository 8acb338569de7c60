"""spec -> symbolic model -> printable functions -> rendered files (in memory, no disk access)."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum

from . import __version__
from .backends.c_backend import render_c
from .backends.c_solver_backend import render_c_solvers
from .backends.casadi_backend import render_casadi
from .backends.common import ArmContext
from .backends.numpy_backend import render_numpy
from .functions import arm_functions
from .model import build_model
from .render import RenderedFile
from .spec import ArmSpec

MANIFEST = "manifest.json"
MANIFEST_FORMAT = 1


class Precision(Enum):
    """Scalar type of generated C code."""

    DOUBLE = "double"
    FLOAT = "float"


@dataclass(frozen=True)
class Options:
    precision: Precision = Precision.DOUBLE


Backend = Callable[[ArmContext, Options], Sequence[RenderedFile]]


def _numpy(context: ArmContext, options: Options) -> Sequence[RenderedFile]:
    return (render_numpy(context),)


def _c(context: ArmContext, options: Options) -> Sequence[RenderedFile]:
    return render_c(context, options.precision.value)


def _c_solver(context: ArmContext, options: Options) -> Sequence[RenderedFile]:
    return render_c_solvers(context, options.precision.value)


def _casadi(context: ArmContext, options: Options) -> Sequence[RenderedFile]:
    return render_casadi(context)


#: The backends that render files, in output order. Later backends register here.
BACKENDS: list[tuple[str, Backend]] = [
    ("numpy", _numpy),
    ("c", _c),
    ("c_solver", _c_solver),
    ("casadi", _casadi),
]


def arm_context(spec: ArmSpec) -> ArmContext:
    model = build_model(spec)
    return ArmContext(spec, spec.sha256(), model, arm_functions(model))


def generate(
    spec: ArmSpec, options: Options | None = None, backends: Sequence[str] | None = None
) -> tuple[RenderedFile, ...]:
    """Every file of the output folder, manifest last, as bytes.

    ``backends`` restricts the output to some of :data:`BACKENDS` by name (default: all), e.g.
    ``("numpy",)`` when only the NumPy module is wanted.
    """
    options = options or Options()
    known = [name for name, _ in BACKENDS]
    wanted = known if backends is None else list(backends)
    unknown = sorted(set(wanted) - set(known))
    if unknown:
        raise ValueError(f"unknown backends {unknown} (available: {', '.join(known)})")
    context = arm_context(spec)
    files: list[RenderedFile] = []
    used = []
    for name, backend in BACKENDS:
        if name in wanted:
            files.extend(backend(context, options))
            used.append(name)
    names = [f.name for f in files]
    if len(set(names)) != len(names):
        raise RuntimeError(f"backends produced duplicate file names: {names}")
    files.append(_manifest(context, options, files, used))
    return tuple(files)


def _limit(value: float) -> float | str:
    return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")


def _manifest(
    context: ArmContext, options: Options, files: Sequence[RenderedFile], backends: list[str]
) -> RenderedFile:
    spec = context.spec
    data = {
        "format": MANIFEST_FORMAT,
        "generator": "fpik-codegen",
        "generator_version": __version__,
        "name": spec.name,
        "spec_sha256": context.spec_hash,
        "convention": spec.convention.value,
        "n_joints": spec.n_joints,
        "joints": [
            {
                "name": j.name,
                "type": j.type.value,
                "limits": [_limit(v) for v in (j.limits or (-math.inf, math.inf))],
            }
            for j in spec.joints
        ],
        "points": [
            {"name": p.name, "frame": p.frame, "offset": [str(v) for v in p.offset]}
            for p in spec.points
        ],
        "parameters": {p.name: p.default for p in spec.parameters},
        "solvers": [s.as_dict() for s in spec.solvers],
        "precision": options.precision.value,
        "backends": backends,
        "functions": [f.name for f in context.functions],
        "files": [{"name": f.name, "sha256": hashlib.sha256(f.content).hexdigest()} for f in files],
    }
    text = json.dumps(data, indent=2, sort_keys=False) + "\n"
    return RenderedFile(MANIFEST, text.encode("utf-8"))
