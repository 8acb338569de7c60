"""``fpik-gen``: generate kinematics code for an arm file or a URDF.

``ARM.yaml`` is an arm file (a DH table, or ``urdf:`` naming a URDF); a file ending in ``.urdf``
or ``.xml`` is read as a URDF itself (``--base``/``--tip``/``--name`` apply to it only), and
``.xacro`` is refused (run ``xacro`` first).

``--emit numpy,c`` writes only some of the backends (``numpy``, ``c``: the C kinematics and
solvers, ``casadi``; default all), recorded in the manifest; the folder holds exactly what is
written (files of backends left out are removed, and printed).

``--inspect ROBOT.urdf`` prints the URDF's tree, leaves and chains instead of generating;
``--schema`` prints the arm files' JSON Schema; ``-v`` prints each stage with its time.

Exit status: 0 written (or up to date with --check), 1 stale (--check), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from fpik_codegen import __version__
from fpik_codegen.catalogue import BACKEND_NAMES, MANIFEST_FILE, emitters_of
from fpik_codegen.codegen.output import check_output, write_output
from fpik_codegen.codegen.pipeline import Options, generate
from fpik_codegen.codegen.render import RenderedFile
from fpik_codegen.codegen.stages import Stages
from fpik_codegen.codegen.target import Target
from fpik_codegen.errors import GeneratedOutputError, SpecError, one_line
from fpik_codegen.manifest import GaussNewtonEntry, Manifest, parse_manifest, read_manifest
from fpik_codegen.settings import GainSource, Precision, precision_of
from fpik_codegen.spec.arm import ArmSpec
from fpik_codegen.spec.loader import load_arm

URDF_SUFFIXES = (".urdf", ".xml", ".xacro")  #: read as a URDF (a .xacro is refused there)
#: ``--solver`` choices for a URDF: the tool point's position, or the tool frame's pose
URDF_SOLVERS = ("tool", "pose")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="fpik-gen",
        description=(
            "Generate forward kinematics, Jacobians and fixed-point IK solvers for the arm "
            "described in ARM.yaml (a DH table or a URDF chain) or in ROBOT.urdf. Writes a folder "
            "with a standalone NumPy module, C, CasADi (or those --emit names) and manifest.json."
        ),
        epilog="Exit status: 0 ok, 1 stale output (--check), 2 bad input.",
    )
    parser.add_argument(
        "arm",
        nargs="?",
        metavar="ARM.yaml|ROBOT.urdf",
        help="arm description (YAML) or a URDF file",
    )
    parser.add_argument(
        "--base", metavar="LINK", help="URDF only: base link of the chain (default: the root link)"
    )
    parser.add_argument(
        "--tip",
        metavar="LINK",
        help="URDF only: tip link of the chain (default: the single leaf link below the base)",
    )
    parser.add_argument(
        "--name",
        metavar="NAME",
        help="URDF only: arm name (default: the robot's name, lower case, [a-z0-9_])",
    )
    parser.add_argument(
        "--solver",
        action="append",
        choices=URDF_SOLVERS,
        metavar="{tool,pose}",
        help=(
            "URDF only: add a solver: 'pose' tracks the tool frame's pose (9 rows), 'tool' its "
            "position (always generated); may be repeated"
        ),
    )
    parser.add_argument(
        "--snap-angles",
        metavar="TOL",
        type=_tolerance,
        help=(
            "URDF only: snap every constant angle within TOL rad of a multiple of pi/2 to it "
            '(e.g. rpy="1.5708" -> pi/2) and print the largest frame deviation this causes'
        ),
    )
    parser.add_argument(
        "--inspect",
        action="store_true",
        help="URDF only: print the tree, leaves and chains (--base/--tip) and generate nothing",
    )
    parser.add_argument(
        "--schema", action="store_true", help="print the JSON Schema of arm files and exit"
    )
    parser.add_argument(
        "-o",
        "--out",
        metavar="OUT",
        type=Path,
        help="output folder (default: generated/<name>/)",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 listing the stale files if OUT is not what would be written",
    )
    parser.add_argument(
        "--precision",
        type=_precision,
        metavar="{double,float}",
        default=Precision.DOUBLE,
        help="scalar type of generated C code (default: double)",
    )
    parser.add_argument(
        "--emit",
        type=_backends,
        metavar="LIST",
        default=BACKEND_NAMES,
        help=(
            f"comma-separated backends to write, of {', '.join(BACKEND_NAMES)} ('c': the C "
            "kinematics and solvers; default: all); files of the others are removed from OUT"
        ),
    )
    parser.add_argument(
        "--target",
        choices=[t.value for t in Target],
        default=Target.HOST.value,
        help="the C tracker's machine: host (default; track_batch on vectors in "
        "<name>_solver_batch.c) or embedded (the two-file drop-in <name>_kinematics.c + "
        "<name>_solver.c, inlining left to the compiler)",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    parser.add_argument(
        "-v", "--verbose", action="store_true", help="print each stage and its time (stderr)"
    )
    parser.add_argument("--version", action="version", version=f"fpik-gen {__version__}")
    return parser


def _tolerance(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of radians, got {text!r}") from None
    if not (math.isfinite(value) and 0 <= value < math.pi / 4):
        raise argparse.ArgumentTypeError(f"expected 0 <= TOL < pi/4 rad, got {text!r}")
    return value


def _precision(text: str) -> Precision:
    try:
        return precision_of(text)
    except ValueError:
        choices = ", ".join(repr(p.value) for p in Precision)
        raise argparse.ArgumentTypeError(
            f"invalid choice: {text!r} (choose from {choices})"
        ) from None


def _backends(text: str) -> tuple[str, ...]:
    """``--emit``: a comma-separated list of distinct backend names, in output order."""
    names = [part.strip() for part in text.split(",")]
    known = ", ".join(BACKEND_NAMES)
    if not any(names):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of {known}, got ''")
    for name in names:
        if not name:
            raise argparse.ArgumentTypeError(f"an empty name in {text!r} (a stray comma?)")
        if name not in BACKEND_NAMES:
            raise argparse.ArgumentTypeError(f"unknown backend {name!r} (choose from {known})")
        if names.count(name) > 1:
            raise argparse.ArgumentTypeError(f"{name!r} is given twice in {text!r}")
    return tuple(b for b in BACKEND_NAMES if b in names)


def _stage_printer(name: str, seconds: float) -> None:
    print(f"fpik-gen: {name:<16} {seconds:8.3f} s", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.schema:
        from fpik_codegen.spec.schema import schema_text  # noqa: PLC0415

        sys.stdout.write(schema_text())
        return 0
    if args.arm is None:
        parser.error("the following arguments are required: ARM.yaml|ROBOT.urdf")
    stages = Stages(_stage_printer if args.verbose else None)
    notes: list[str] = []
    try:
        if args.inspect:
            return _inspect(args)
        with stages("parse"):
            spec = _load(args, notes)
        options = Options(precision=args.precision, target=Target(args.target))
        files = generate(spec, options, emitters_of(args.emit), stages=stages)
        out: Path = args.out if args.out is not None else Path("generated") / spec.name
        if args.check:
            staleness = check_output(files, out)
            _total(stages, args.verbose)
            if staleness.up_to_date:
                if not args.quiet:
                    print(f"{out}: up to date ({len(files)} files)")
                return 0
            for line in staleness.lines():
                print(f"{out}: {line}")
            _selection_note(out, args.emit)
            return 1
        removed = _left_over(out, files)
        with stages("write"):
            write_output(files, out)
    except SpecError as exc:  # generation's errors (the constants' range) name no file yet
        print((exc if exc.source else exc.with_source(args.arm)).format(), file=sys.stderr)
        return 2
    except GeneratedOutputError as exc:
        print(f"fpik-gen: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = exc.filename or ""
        print(f"fpik-gen: {one_line(f'{where}: {exc.strerror}')}", file=sys.stderr)
        return 2
    if not args.quiet:
        _summary(
            spec.name, out, files, spec.n_joints, [p.name for p in spec.points], len(spec.solvers)
        )
        for name in removed:
            print(f"  removed {name} (not emitted)")
        _solver_summary(_written_manifest(files, out))
        for note in notes:
            print(f"  {note}")
    _total(stages, args.verbose)
    return 0


def _total(stages: Stages, verbose: bool) -> None:
    if verbose:
        _stage_printer("total", sum(seconds for _, seconds in stages.done))


def _left_over(out: Path, files: Sequence[RenderedFile]) -> list[str]:
    """The files of an existing ``out`` that the new folder will not hold (the write removes
    them: files of backends no longer emitted, or anything else put there)."""
    if not out.is_dir():
        return []
    names = {f.name for f in files}
    try:
        return sorted(p.name for p in out.iterdir() if p.name not in names)
    except OSError:
        return []


def _selection_note(out: Path, backends: tuple[str, ...]) -> None:
    """After a stale ``--check``: name the folder's own ``--emit`` if it differs from the one
    checked, the likely cause."""
    try:
        held = read_manifest(out).backends
    except GeneratedOutputError:
        return
    if held != backends:
        print(
            f"{out}: note: the folder was generated with --emit {','.join(held) or '(none)'}, "
            f"checked against --emit {','.join(backends)}"
        )


def _written_manifest(files: Sequence[RenderedFile], out: Path) -> Manifest:
    """The manifest just written (the last of ``files``)."""
    (manifest,) = [f for f in files if f.name == MANIFEST_FILE]
    return parse_manifest(json.loads(manifest.content), out / MANIFEST_FILE)


def _is_urdf(arm: str) -> bool:
    return Path(arm).name.lower().endswith(URDF_SUFFIXES)


def _inspect(args: argparse.Namespace) -> int:
    from fpik_codegen.spec.urdf_inspect import inspect_text  # noqa: PLC0415

    if not _is_urdf(args.arm):
        raise SpecError("--inspect", "only for a URDF input (ROBOT.urdf)", str(args.arm))
    sys.stdout.write(inspect_text(args.arm, base=args.base, tip=args.tip))
    return 0


def _load_urdf(args: argparse.Namespace, notes: list[str]) -> ArmSpec:
    """``fpik-gen ROBOT.urdf``: the chain, optionally snapped, its tool point, the ``tool``
    solver and the ``--solver`` ones (``pose``: the tool frame's pose, the default settings)."""
    # only for URDF input:
    from fpik_codegen.spec.loader import parse_arm  # noqa: PLC0415
    from fpik_codegen.spec.urdf import arm_data, read_chain  # noqa: PLC0415
    from fpik_codegen.spec.urdf_inspect import default_tip_warning  # noqa: PLC0415

    chain = read_chain(args.arm, args.base, args.tip)
    if args.tip is None:
        warning = default_tip_warning(args.arm, args.base)
        if warning is not None:
            print(warning, file=sys.stderr)
    if args.snap_angles is not None:
        from fpik_codegen.spec.urdf_snap import snap_chain  # noqa: PLC0415

        chain, report = snap_chain(chain, args.snap_angles)
        notes.append(report.summary())
    data = arm_data(chain, args.name)
    if "pose" in (args.solver or ()):
        data["solvers"]["pose"] = {"pose": "tool"}
    try:
        return parse_arm(data, chain=chain)
    except SpecError as exc:
        raise exc.with_source(str(args.arm)) from None


def _load(args: argparse.Namespace, notes: list[str]) -> ArmSpec:
    """The arm of ``args.arm``: a URDF by its suffix, else an arm file."""
    if _is_urdf(args.arm):
        return _load_urdf(args, notes)
    for flag in ("base", "tip", "name", "solver", "snap_angles"):
        if getattr(args, flag) is not None:
            where = {
                "name": "name:",
                "solver": "solvers:",
                "snap_angles": "angles in the DH table",
            }.get(flag, "urdf: {base: ..., tip: ...}")
            raise SpecError(
                f"--{flag.replace('_', '-')}",
                f"only for a URDF input; an arm file gives it as {where}",
                str(args.arm),
            )
    spec = load_arm(args.arm)
    if spec.source == "urdf":
        _urdf_section_warning(Path(args.arm))
    return spec


def _urdf_section_warning(path: Path) -> None:
    """The default-tip warning for an arm file whose ``urdf:`` section gives no ``tip``."""
    from fpik_codegen.spec.urdf_inspect import default_tip_warning  # noqa: PLC0415
    from fpik_codegen.spec.yaml_reader import read_yaml  # noqa: PLC0415

    section = read_yaml(path.read_text(encoding="utf-8")).get("urdf", {})  # loaded above
    if section.get("tip") is None:
        warning = default_tip_warning(path.parent / section["file"], section.get("base"))
        if warning is not None:
            print(f"{path}: urdf.tip: {warning}", file=sys.stderr)


def _summary(
    name: str, out: Path, files: Sequence[RenderedFile], n: int, points: list[str], solvers: int
) -> None:
    print(f"{name}: {n} joints, points {', '.join(points)}, {solvers} solver(s) -> {out}/")
    for f in files:
        print(f"  {f.name:<40} {len(f.content):>8} bytes")


def _solver_summary(manifest: Manifest) -> None:
    """Per solver as the manifest records it: S (the bound of sigma_max(J_w)^2 over the joint
    box) and the A in use, or the Gauss-Newton settings."""
    sources = {GainSource.FILE: "file", GainSource.CERTIFIED: "-2/S", GainSource.PAPER: "paper"}
    for solver in manifest.solvers:
        s = solver.method_settings
        if isinstance(s, GaussNewtonEntry):
            print(
                f"  solver {solver.name}: gauss_newton, damping {s.damping:g} m/rad, "
                f"max_step {s.max_step:g} rad, {solver.iterations} iteration(s) per step"
            )
            continue
        gain = f"A = {s.A:.6g} ({sources[s.A_source]})"
        if s.sigma2_bound is not None and s.a_max is not None:
            gain += f", S = {s.sigma2_bound:.6g} m^2/rad^2, |A| < 4/S = {s.a_max:.6g}"
        print(f"  solver {solver.name}: {gain}")


if __name__ == "__main__":
    sys.exit(main())
