"""The functions every backend emits, as language-neutral data: outputs plus CSE'd assignments.

:func:`arm_functions` turns a :class:`~fpik_codegen.model.SymbolicModel` into a tuple of
:class:`CseFunction`: named outputs (row-major, shapes stated), the joint and parameter symbols
they read, and a straight-line list of temporaries found by common-subexpression elimination.
Printers for NumPy and C consume exactly this; nothing here knows a target language.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from fpik_codegen.codegen.model import SymbolicModel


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


def fold_constants(
    expr: sympy.Expr, memo: dict[sympy.Expr, sympy.Expr] | None = None
) -> sympy.Expr:
    """Replace every non-integer numeric subexpression (``cos(3/10)``, ``pi/2``) by a Float.

    ``memo`` caches results by subexpression: the nested kinematics share subtrees heavily, and
    walking the expression as a tree instead of a DAG takes exponential time.
    """
    memo = {} if memo is None else memo
    cached = memo.get(expr)
    if cached is not None:
        return cached
    if expr.is_Integer or expr.is_Symbol:
        result = expr
    elif expr.is_Atom:  # Rational, Float, pi, E, ...
        result = sympy.Float(float(sympy.N(expr, 30)), 17) if expr.is_number else expr
    else:
        args = [fold_constants(a, memo) for a in expr.args]
        if all(a.is_Number for a in args):  # numeric subexpression: evaluate it exactly
            result = sympy.Float(float(sympy.N(expr, 30)), 17)
            if expr.is_Integer:
                result = expr
        else:
            result = expr.func(*args)
    memo[expr] = result
    return result


def cse_outputs(
    outputs: tuple[Output, ...],
) -> tuple[tuple[tuple[sympy.Symbol, sympy.Expr], ...], tuple[Output, ...]]:
    """Run CSE over all entries of all outputs together, so they share subexpressions."""
    memo: dict[sympy.Expr, sympy.Expr] = {}
    flat = [fold_constants(e, memo) for out in outputs for e in out.entries]
    temporaries, reduced = sympy.cse(flat, symbols=sympy.numbered_symbols("x"), order="canonical")
    rebuilt = []
    position = 0
    for out in outputs:
        size = len(out.entries)
        rebuilt.append(
            Output(out.name, out.shape, tuple(reduced[position : position + size]), out.doc)
        )
        position += size
    return tuple(temporaries), tuple(rebuilt)


def select(
    name: str,
    summary: str,
    temporaries: tuple[tuple[sympy.Symbol, sympy.Expr], ...],
    outputs: tuple[Output, ...],
    model: SymbolicModel,
    point: str | None,
) -> CseFunction:
    """A function computing ``outputs`` with only the temporaries they need (dead code removed)."""
    needed: set[sympy.Symbol] = set()
    for out in outputs:
        for expr in out.entries:
            needed |= expr.free_symbols
    kept = []
    for symbol, expr in reversed(temporaries):
        if symbol in needed:
            kept.append((symbol, expr))
            needed |= expr.free_symbols
    kept.reverse()
    joints = tuple(i for i, s in enumerate(model.q) if s in needed)
    params = tuple(str(s) for s in model.parameters if s in needed)
    return CseFunction(name, summary, outputs, tuple(kept), joints, params, point)


def _entries(matrix: sympy.Matrix) -> tuple[sympy.Expr, ...]:
    return tuple(matrix[i, j] for i in range(matrix.rows) for j in range(matrix.cols))


def arm_functions(model: SymbolicModel) -> tuple[CseFunction, ...]:
    """All generated functions of an arm, in a fixed order: per point, then pose and geometric J.

    CSE runs once per group (a point's position with its Jacobian; the pose with the geometric
    Jacobian); each function then keeps just the temporaries its outputs need.
    """
    n = len(model.q)
    functions = []
    for (point, p), (_, jac) in zip(model.positions, model.jacobians, strict=True):
        temporaries, (pos, jacobian) = cse_outputs(
            (
                Output(
                    "pos", (3,), _entries(p), f"position of point '{point}' in the world frame [m]"
                ),
                Output(
                    "jac",
                    (3, n),
                    _entries(jac),
                    f"d position / d q of point '{point}' (m/rad for revolute, m/m for prismatic)",
                ),
            )
        )
        functions += [
            select(
                f"position_{point}",
                f"World position of point '{point}'.",
                temporaries,
                (pos,),
                model,
                point,
            ),
            select(
                f"jacobian_{point}",
                f"Position Jacobian of point '{point}'.",
                temporaries,
                (jacobian,),
                model,
                point,
            ),
            select(
                f"position_jacobian_{point}",
                f"Position and position Jacobian of point '{point}', sharing subexpressions.",
                temporaries,
                (pos, jacobian),
                model,
                point,
            ),
        ]
    temporaries, (pose, geometric) = cse_outputs(
        (
            Output(
                "T",
                (4, 4),
                _entries(model.tool_pose),
                "homogeneous transform of the tool frame in the world frame (translation in m)",
            ),
            Output(
                "J",
                (6, n),
                _entries(model.geometric_jacobian),
                "rows 0-2: linear velocity of the tool origin [m/s per joint rate], rows 3-5: "
                "angular velocity [rad/s per joint rate], world frame",
            ),
        )
    )
    functions.append(
        select(
            "pose", "Pose of the tool frame in the world frame.", temporaries, (pose,), model, None
        )
    )
    functions.append(
        select(
            "geometric_jacobian",
            "Geometric Jacobian of the tool frame (the convention of roboticstoolbox's jacob0).",
            temporaries,
            (geometric,),
            model,
            None,
        )
    )
    return tuple(functions)
