"""``fpik-gen``: generate kinematics code for an arm file or a URDF.

``ARM.yaml`` is an arm file (a DH table, or ``urdf:`` naming a URDF); a file ending in ``.urdf``
or ``.xml`` is read as a URDF itself (``--base``/``--tip``/``--name`` apply to it only), and
``.xacro`` is refused (run ``xacro`` first).

Exit status: 0 written (or up to date with --check), 1 stale (--check), 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from fpik_codegen import __version__
from fpik_codegen.codegen.output import check_output, write_output
from fpik_codegen.codegen.pipeline import Options, Precision, generate
from fpik_codegen.codegen.render import RenderedFile
from fpik_codegen.errors import GeneratedOutputError, SpecError, one_line
from fpik_codegen.settings import Method
from fpik_codegen.spec.arm import ArmSpec
from fpik_codegen.spec.loader import load_arm

URDF_SUFFIXES = (".urdf", ".xml", ".xacro")  #: read as a URDF (a .xacro is refused there)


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
            "with a standalone NumPy module, C, CasADi and manifest.json."
        ),
        epilog="Exit status: 0 ok, 1 stale output (--check), 2 bad input.",
    )
    parser.add_argument(
        "arm", metavar="ARM.yaml|ROBOT.urdf", help="arm description (YAML) or a URDF file"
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
        choices=[p.value for p in Precision],
        default=Precision.DOUBLE.value,
        help="scalar type of generated C code (default: double)",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    parser.add_argument("--version", action="version", version=f"fpik-gen {__version__}")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        spec = _load(args)
        options = Options(precision=Precision(args.precision))
        files = generate(spec, options)
        out: Path = args.out if args.out is not None else Path("generated") / spec.name
        if args.check:
            staleness = check_output(files, out)
            if staleness.up_to_date:
                if not args.quiet:
                    print(f"{out}: up to date ({len(files)} files)")
                return 0
            for line in staleness.lines():
                print(f"{out}: {line}")
            return 1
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
        _solver_summary(spec)
    return 0


def _load(args: argparse.Namespace) -> ArmSpec:
    """The arm of ``args.arm``: a URDF by its suffix, else an arm file."""
    if Path(args.arm).name.lower().endswith(URDF_SUFFIXES):
        from fpik_codegen.spec.urdf import load_urdf  # noqa: PLC0415 - only for URDF input

        return load_urdf(args.arm, base=args.base, tip=args.tip, name=args.name)
    for flag in ("base", "tip", "name"):
        if getattr(args, flag) is not None:
            where = "urdf: {base: ..., tip: ...}" if flag != "name" else "name:"
            raise SpecError(
                f"--{flag}",
                f"only for a URDF input; an arm file gives it as {where}",
                str(args.arm),
            )
    return load_arm(args.arm)


def _summary(
    name: str, out: Path, files: Sequence[RenderedFile], n: int, points: list[str], solvers: int
) -> None:
    print(f"{name}: {n} joints, points {', '.join(points)}, {solvers} solver(s) -> {out}/")
    for f in files:
        print(f"  {f.name:<40} {len(f.content):>8} bytes")


def _solver_summary(spec: ArmSpec) -> None:
    """Per solver: S (the bound of sigma_max(J_w)^2 over the joint box) and the A in use."""
    from fpik_codegen.codegen.gain_bound import solver_bounds  # noqa: PLC0415

    bounds = solver_bounds(spec)
    for solver in spec.solvers:
        bound = bounds[solver.name]
        if solver.method is Method.GAUSS_NEWTON:
            print(
                f"  solver {solver.name}: gauss_newton, damping {solver.damping:g} m/rad, "
                f"max_step {solver.max_step:g} rad, {solver.iterations} iteration(s) per step"
            )
            continue
        a_value = solver.resolved_a(bound.value if bound else None)
        source = "file" if solver.A is not None else ("-2/S" if bound else "paper")
        gain = f"A = {a_value:.6g} ({source})"
        if bound is not None:
            gain += f", S = {bound.value:.6g} m^2/rad^2, |A| < 4/S = {4.0 / bound.value:.6g}"
        print(f"  solver {solver.name}: {gain}")


if __name__ == "__main__":
    sys.exit(main())
