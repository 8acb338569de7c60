"""spec -> symbolic model -> printable functions -> rendered files (in memory, no disk access)."""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from fpik_codegen import __version__
from fpik_codegen.catalogue import EMITTER_NAMES, MANIFEST_FILE
from fpik_codegen.codegen.backends.c_tracker.c_solver import render_c_solvers
from fpik_codegen.codegen.emitters.c_kinematics import render_c
from fpik_codegen.codegen.emitters.casadi_functions import render_casadi
from fpik_codegen.codegen.emitters.common import ArmContext
from fpik_codegen.codegen.emitters.numpy_module import render_numpy
from fpik_codegen.codegen.functions import arm_functions
from fpik_codegen.codegen.gain_bound import solver_bounds, task_null_space
from fpik_codegen.codegen.guards import check_constants, check_gain_bounds, check_spec
from fpik_codegen.codegen.model import build_model
from fpik_codegen.codegen.render import RenderedFile
from fpik_codegen.codegen.stages import Stages
from fpik_codegen.codegen.target import Target
from fpik_codegen.manifest import FileEntry, JointEntry, Manifest, PointEntry
from fpik_codegen.settings import Precision
from fpik_codegen.spec.arm import ArmSpec, Point


@dataclass(frozen=True)
class Options:
    precision: Precision = Precision.DOUBLE
    target: Target = Target.HOST


Emitter = Callable[[ArmContext, Options], Sequence[RenderedFile]]


def _numpy(context: ArmContext, options: Options) -> Sequence[RenderedFile]:
    return (render_numpy(context),)


def _c(context: ArmContext, options: Options) -> Sequence[RenderedFile]:
    return render_c(context, options.precision.value)


def _c_solver(context: ArmContext, options: Options) -> Sequence[RenderedFile]:
    return render_c_solvers(context, options.precision.value, options.target)


def _casadi(context: ArmContext, options: Options) -> Sequence[RenderedFile]:
    return render_casadi(context)


#: The emitters that render files, in output order (their names: catalogue.EMITTER_NAMES, which
#: the manifest and the loaders know). A new emitter registers here and there.
EMITTERS: list[tuple[str, Emitter]] = [
    ("numpy", _numpy),
    ("c", _c),
    ("c_solver", _c_solver),
    ("casadi", _casadi),
]


def arm_context(spec: ArmSpec) -> ArmContext:
    """The kinematics' context of ``spec`` (no gain bounds: :func:`generate` computes those)."""
    model = build_model(spec)
    return ArmContext(spec, spec.sha256(), model, arm_functions(model))


def generate(
    spec: ArmSpec,
    options: Options | None = None,
    emitters: Sequence[str] | None = None,
    stages: Stages | None = None,
) -> tuple[RenderedFile, ...]:
    """Every file of the output folder, manifest last, as bytes.

    ``emitters`` restricts the output to some of :data:`EMITTERS` by name (default: all), e.g.
    ``("numpy",)`` when only the NumPy module is wanted (``catalogue.emitters_of`` gives those of
    ``fpik-gen --emit``); the manifest records them. ``stages`` times each stage (checks,
    derive, CSE, gain bound, one per emitter: ``fpik-gen -v``).
    """
    options = options or Options()
    stage = stages if stages is not None else Stages()
    known = list(EMITTER_NAMES)
    wanted = known if emitters is None else list(emitters)
    unknown = sorted(set(wanted) - set(known))
    if unknown:
        raise ValueError(f"unknown emitters {unknown} (available: {', '.join(known)})")
    with stage("check numbers"):
        check_spec(spec, options.precision)  # numbers and reach fit the precision
    with stage("gain bound"):  # each solver's S, computed once: the context carries it
        bounds = solver_bounds(spec)
        check_gain_bounds(spec, bounds, options.precision)
    with stage("derive"):
        model = build_model(spec)
    with stage("CSE"):
        context = ArmContext(spec, spec.sha256(), model, arm_functions(model), bounds=bounds)
    with stage("check constants"):
        check_constants(context.functions, options.precision)  # no inf in the code
    used = [name for name, _ in EMITTERS if name in wanted]
    record = _manifest(context, options, used)
    # every header records the manifest's content hash: loaders refuse an edited manifest.json
    context = dataclasses.replace(context, manifest_hash=record.content_sha256())
    files: list[RenderedFile] = []
    for name, emit in EMITTERS:
        if name in used:
            with stage(f"emit {name}"):
                files.extend(emit(context, options))
    names = [f.name for f in files]
    if len(set(names)) != len(names):
        raise RuntimeError(f"emitters produced duplicate file names: {names}")
    entries = tuple(FileEntry(f.name, hashlib.sha256(f.content).hexdigest()) for f in files)
    files.append(RenderedFile(MANIFEST_FILE, dataclasses.replace(record, files=entries).to_json()))
    return tuple(files)


def _bound(context: ArmContext, solver: str) -> float | None:
    bound = context.bounds[solver]
    return bound.value if bound is not None else None


def _point_entry(point: Point) -> PointEntry:
    x, y, z = point.offset
    return PointEntry(point.name, point.frame, (str(x), str(y), str(z)))


def _manifest(context: ArmContext, options: Options, emitters: list[str]) -> Manifest:
    """The manifest without its list of files (those are rendered with its content's hash)."""
    spec = context.spec
    return Manifest(
        name=spec.name,
        generator_version=__version__,
        spec_sha256=context.spec_hash,
        source=spec.source,
        joints=tuple(
            JointEntry(j.name, j.identifier, j.type.value, j.limits or (-math.inf, math.inf))
            for j in spec.joints
        ),
        points=tuple(_point_entry(p) for p in spec.points),
        parameters={p.name: p.default for p in spec.parameters},
        solvers=tuple(
            s.manifest_entry(_bound(context, s.name), spec.n_joints, task_null_space(spec, s))
            for s in spec.solvers
        ),
        precision=options.precision,
        emitters=tuple(emitters),
        functions=tuple(f.name for f in context.functions),
    )
