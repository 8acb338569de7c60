"""C fixed-point solvers: ``<name>_solver.h`` and ``<name>_solver.c``, one tracker per solver of the
arm file's ``solvers:`` section.

The C follows the loop documented in :mod:`fpik_codegen.solver` step for step (eq. 1 through the
paper's linear F with runtime A and D, the transposed or plain variant and the file's weights), so
that in double precision it reproduces the Python solver's iterates. It calls the generated
``<name>_position_jacobian_<point>`` (or ``<name>_position_<point>`` for the plain variant) and
accumulates ``J_w^T e_w`` row by row: nothing larger than one point's 3 x n Jacobian is formed.
Python prepares every line; the templates only loop.
"""

from __future__ import annotations

from dataclasses import dataclass

from fpik_codegen.catalogue import solver_header_file as solver_header
from fpik_codegen.catalogue import solver_source_file as solver_source
from fpik_codegen.codegen.emitters.c_kinematics import CNames, header_file, operation_count
from fpik_codegen.codegen.emitters.common import ArmContext, header_lines, joint_units
from fpik_codegen.codegen.printers import CPrinter
from fpik_codegen.codegen.render import RenderedFile, render
from fpik_codegen.settings import (
    DIVERGENCE_FLOOR,
    DIVERGENCE_RATIO,
    PAPER_A,
    PAPER_D,
    SolverVariant,
)
from fpik_codegen.solver.results import C_STATUS_CODES as STATUS_CODES


@dataclass(frozen=True)
class CPoint:
    """One task point of a solver: the kinematics call and where its 3 rows sit in x."""

    name: str
    call: str  #: C function computing pos (and jac) of the point
    offset: int  #: first row of the point in the stacked task vector
    weight: str | None  #: C literal, None for weight 1 (no multiplication emitted)


@dataclass(frozen=True)
class CSolver:
    name: str  #: solver name from the arm file
    prefix: str  #: <arm>_<solver>
    macro: str  #: <ARM>_<SOLVER>
    dim: int
    variant: str
    points: tuple[CPoint, ...]
    doc_points: str
    cost: str


def _iteration_cost(context: ArmContext, dim: int, weighted: int, plain: bool, calls: str) -> str:
    """Operation count of one iteration: the kinematics calls plus the solver's own arithmetic
    (the default (A/2) d step; the literal F adds a step norm, the length and a division)."""
    n = context.n
    mul = dim + n  # error norm, step (A/2) d
    add = (dim - 1) + dim + n  # error norm, residual, update
    if plain:
        mul += weighted * 3
    else:
        mul += weighted * (3 + 3 * n) + dim * n  # weights on e and J, then J_w^T e_w
        add += dim * (n - 1) + (dim // 3 - 1) * n  # J^T e per point, summed over points
    literal = f"{n + 2} mul, {n + 2} add, 1 sqrt, 1 div"
    return f"{calls}; then {mul} mul, {add} add, 1 sqrt (literal F: {literal} more)"


def c_solvers(context: ArmContext, printer: CPrinter) -> tuple[CSolver, ...]:
    spec = context.spec
    costs = {f.name: operation_count(f) for f in context.functions}
    result = []
    for solver in spec.solvers:
        plain = solver.variant is SolverVariant.PLAIN
        kind = "position" if plain else "position_jacobian"
        weights = solver.weights or tuple(1.0 for _ in solver.points)
        points = tuple(
            CPoint(
                name=point,
                call=f"{spec.name}_{kind}_{point}",
                offset=3 * index,
                weight=None if weight == 1.0 else printer.literal(weight),
            )
            for index, (point, weight) in enumerate(zip(solver.points, weights, strict=True))
        )
        calls = " + ".join(f"{kind}_{p} ({costs[f'{kind}_{p}']})" for p in solver.points)
        weighted = sum(1 for p in points if p.weight is not None)
        described = ", ".join(
            f"{p} (rows {3 * i}-{3 * i + 2}, weight {w:g})"
            for i, (p, w) in enumerate(zip(solver.points, weights, strict=True))
        )
        result.append(
            CSolver(
                name=solver.name,
                prefix=f"{spec.name}_{solver.name}",
                macro=f"{spec.name}_{solver.name}".upper(),
                dim=3 * len(points),
                variant=solver.variant.value,
                points=points,
                doc_points=described,
                cost=_iteration_cost(context, 3 * len(points), weighted, plain, calls),
            )
        )
    return tuple(result)


def render_c_solvers(context: ArmContext, precision: str) -> tuple[RenderedFile, ...]:
    """The solver header and source, or nothing if the arm file defines no solvers."""
    spec = context.spec
    if not spec.solvers:
        return ()
    names = CNames(spec.name)
    printer = CPrinter(precision=precision, real=names.real)
    common = {
        "header": header_lines(context),
        "arm": spec.name,
        "names": names,
        "n": context.n,
        "precision": precision,
        "units": joint_units(context),
        "has_params": bool(spec.parameters),
        "param_fields": [p.name for p in spec.parameters],
        "solvers": c_solvers(context, printer),
        "status_codes": STATUS_CODES,
        "kinematics_header": header_file(spec.name),
        "lit": {
            "zero": printer.literal(0.0),
            "half": printer.literal(0.5),
            "two": printer.literal(2.0),
            "ratio": printer.literal(DIVERGENCE_RATIO),
            "floor": printer.literal(DIVERGENCE_FLOOR),
            "A": printer.literal(PAPER_A),
            "D": printer.literal(PAPER_D),
            "tol": printer.literal(0.0),
        },
        "sqrt": "sqrtf" if precision == "float" else "sqrt",
        "ratio": f"{DIVERGENCE_RATIO:g}",
        "floor": f"{DIVERGENCE_FLOOR:g}",
    }
    return (
        render(
            "c/solver.h.jinja",
            solver_header(spec.name),
            guard=f"{names.macro}_SOLVER_H",
            **common,
        ),
        render(
            "c/solver.c.jinja", solver_source(spec.name), include=solver_header(spec.name), **common
        ),
    )
