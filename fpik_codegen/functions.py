"""The functions every backend emits, as language-neutral data: outputs plus CSE'd assignments.

:func:`arm_functions` turns a :class:`~fpik_codegen.model.SymbolicModel` into a tuple of
:class:`CseFunction` — named outputs (row-major, shapes stated), the joint and parameter symbols they
read, and a straight-line list of temporaries found by common-subexpression elimination. Printers for
NumPy and C consume exactly this; nothing here knows a target language.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from .model import SymbolicModel


@dataclass(frozen=True)
class Output:
    """One output array: ``name``, ``shape`` and its entries in row-major order."""

    name: str
    shape: tuple[int, ...]
    entries: tuple[sympy.Expr, ...]
    doc: str


@dataclass(frozen=True)
class CseFunction:
    """A function ready to print: ``temporaries`` are assigned in order, then outputs filled."""

    name: str
    summary: str
    outputs: tuple[Output, ...]
    temporaries: tuple[tuple[sympy.Symbol, sympy.Expr], ...]
    joints_used: tuple[int, ...]  #: indices into the joint vector, ascending
    parameters_used: tuple[str, ...]  #: in file order
    point: str | None = None


def fold_constants(expr: sympy.Expr) -> sympy.Expr:
    """Replace every non-integer numeric subexpression (``cos(3/10)``, ``pi/2``) by a Float."""
    if expr.is_Integer or expr.is_Symbol:
        return expr
    if expr.is_number:
        return sympy.Float(float(sympy.N(expr, 30)), 17)
    if not expr.args:
        return expr
    return expr.func(*(fold_constants(a) for a in expr.args))


def cse_function(
    name: str, summary: str, outputs: tuple[Output, ...], model: SymbolicModel, point: str | None
) -> CseFunction:
    """Run CSE over all entries of all outputs together, so they share subexpressions."""
    flat = [fold_constants(e) for out in outputs for e in out.entries]
    temporaries, reduced = sympy.cse(
        flat, symbols=sympy.numbered_symbols("x", real=True), order="canonical"
    )
    rebuilt = []
    position = 0
    for out in outputs:
        size = len(out.entries)
        rebuilt.append(
            Output(out.name, out.shape, tuple(reduced[position : position + size]), out.doc)
        )
        position += size
    used: set[sympy.Symbol] = set()
    for expr in flat:
        used |= expr.free_symbols
    joints = tuple(i for i, s in enumerate(model.q) if s in used)
    params = tuple(str(s) for s in model.parameters if s in used)
    return CseFunction(name, summary, tuple(rebuilt), tuple(temporaries), joints, params, point)


def _entries(matrix: sympy.Matrix) -> tuple[sympy.Expr, ...]:
    return tuple(matrix[i, j] for i in range(matrix.rows) for j in range(matrix.cols))


def arm_functions(model: SymbolicModel) -> tuple[CseFunction, ...]:
    """All generated functions of an arm, in a fixed order: per point, then pose and geometric J."""
    n = len(model.q)
    functions = []
    for (point, p), (_, jac) in zip(model.positions, model.jacobians):
        pos = Output("pos", (3,), _entries(p), f"position of point '{point}' in the world frame [m]")
        jacobian = Output(
            "jac",
            (3, n),
            _entries(jac),
            f"d position / d q of point '{point}' (m/rad for revolute, m/m for prismatic joints)",
        )
        functions.append(
            cse_function(
                f"position_{point}", f"World position of point '{point}'.", (pos,), model, point
            )
        )
        functions.append(
            cse_function(
                f"jacobian_{point}",
                f"Position Jacobian of point '{point}'.",
                (jacobian,),
                model,
                point,
            )
        )
        functions.append(
            cse_function(
                f"position_jacobian_{point}",
                f"Position and position Jacobian of point '{point}', sharing subexpressions.",
                (pos, jacobian),
                model,
                point,
            )
        )
    pose = Output(
        "T",
        (4, 4),
        _entries(model.tool_pose),
        "homogeneous transform of the tool frame in the world frame (rotation, translation [m])",
    )
    functions.append(cse_function("pose", "Pose of the tool frame in the world frame.", (pose,), model, None))
    geometric = Output(
        "J",
        (6, n),
        _entries(model.geometric_jacobian),
        "rows 0-2: linear velocity of the tool origin, rows 3-5: angular velocity, world frame",
    )
    functions.append(
        cse_function(
            "geometric_jacobian",
            "Geometric Jacobian of the tool frame (as roboticstoolbox's jacob0).",
            (geometric,),
            model,
            None,
        )
    )
    return tuple(functions)
