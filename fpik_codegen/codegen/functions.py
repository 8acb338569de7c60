"""The functions every emitter writes, as language-neutral data: outputs plus CSE'd assignments.

:func:`arm_functions` turns a :class:`~fpik_codegen.model.SymbolicModel` into a tuple of
:class:`CseFunction`: named outputs (row-major, shapes stated), the joint and parameter symbols
they read, and a straight-line list of temporaries found by common-subexpression elimination.
Printers for NumPy and C consume exactly this; nothing here knows a target language.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import sympy

from fpik_codegen.codegen import dag
from fpik_codegen.codegen.dag import Interner
from fpik_codegen.codegen.model import SymbolicModel
from fpik_codegen.codegen.opcount import operation_count
from fpik_codegen.codegen.tidy import angles_first, share_pairs, tidy_signs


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
    hoisted: int = 0  #: the leading temporaries that read joint values only (angles, sin/cos)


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
        result = _float(expr) if expr.is_number else expr
    else:
        args = [fold_constants(a, memo) for a in expr.args]
        numeric = all(a.is_Number for a in args)  # a numeric subexpression: evaluate it exactly
        result = _float_or_folded(expr, args) if numeric else expr.func(*args)
    memo[expr] = result
    return result


def _float_or_folded(expr: sympy.Expr, args: list[sympy.Expr]) -> sympy.Expr:
    """The exact value of ``expr`` rounded once, if ``expr`` is a constant. Its arguments fold to
    numbers also when a factor underflows to 0.0 and absorbs a symbol (``1e-600 * cos(q)`` is
    ``0.0 * cos(q)`` = 0 in double, as in the generated code): then the folded arguments give
    the value."""
    try:
        return _float(expr)
    except TypeError:  # expr has a symbol: not a constant, only its folded form is
        folded = expr.func(*args)
        return _float(folded) if folded.is_Number else folded


def _float(expr: sympy.Expr) -> sympy.Expr:
    """The double nearest to the exact constant ``expr``; +-1 as integers, so that a constant
    that rounds to exactly one (``cos(3.14159265359)`` in a URDF) is not multiplied at run time
    (``1.0*x`` is ``x`` bit for bit)."""
    if expr.is_Integer:
        return expr
    value = float(sympy.N(expr, 30))
    if value in (1.0, -1.0):
        return sympy.Integer(int(value))
    return sympy.Float(value, 17)


def _hide_constants(
    expr: sympy.Expr, memo: dict[sympy.Expr, sympy.Expr], names: dict[sympy.Float, sympy.Symbol]
) -> sympy.Expr:
    """``expr`` with every Float ``c`` replaced by ``sign(c) * k`` for a placeholder symbol ``k``
    per magnitude, so that CSE sees ``-0.263*a*b`` and ``0.263*a`` as sharing ``k*a``: sympy
    merges a sign into a numeric coefficient, and CSE then matches neither."""
    cached = memo.get(expr)
    if cached is not None:
        return cached
    if expr.is_Float:
        magnitude = sympy.Float(abs(expr), 17)
        symbol = names.setdefault(magnitude, sympy.Symbol(f"k#{len(names)}"))
        result = symbol if expr > 0 else -symbol
    elif expr.is_Atom:
        result = expr
    else:
        result = expr.func(*(_hide_constants(a, memo, names) for a in expr.args))
    memo[expr] = result
    return result


def cse_outputs(
    outputs: tuple[Output, ...],
    folded: dict[sympy.Expr, sympy.Expr] | None = None,
    interner: Interner | None = None,
) -> tuple[tuple[tuple[sympy.Symbol, sympy.Expr], ...], tuple[Output, ...]]:
    """Run CSE over all entries of all outputs together, so they share subexpressions.

    Constants are folded to doubles, then hidden from sympy's ``cse`` behind a symbol per
    magnitude (so ``-0.263*a*b`` shares ``k*a`` with ``0.263*a``); after it, pairs of factors or
    terms still repeated get temporaries (:func:`~.tidy.share_pairs`), signs are tidied
    (:func:`~.tidy.tidy_signs`), and pairs are shared once more where the signs now agree.
    ``folded``: the memo of :func:`fold_constants`, and ``interner``, the
    :class:`~.dag.Interner`, both shared by the groups of one arm (their expressions share
    subtrees).

    The entries are interned first and cut at their large shared subexpressions
    (:func:`~.dag.cut_shared`): each such subexpression becomes a temporary of its own, its
    definition CSE'd together with the entries, so that sympy never walks an exponentially
    large tree (a long chain's nested rotations). A definition that folds to a number is
    substituted into its readers.
    """
    memo: dict[sympy.Expr, sympy.Expr] = {} if folded is None else folded
    canonical = Interner() if interner is None else interner
    entries = [canonical(e) for out in outputs for e in out.entries]
    placeholders = (sympy.Dummy(f"cut{i}") for i in itertools.count())
    definitions, entries = dag.cut_shared(entries, placeholders, dag.CUT_SIZE)
    numbers: dict[sympy.Expr, sympy.Expr] = {}  # placeholders whose definitions fold to numbers
    kept: list[tuple[sympy.Symbol, sympy.Expr]] = []
    for symbol, expr in definitions:
        value = fold_constants(expr.xreplace(numbers) if numbers else expr, memo)
        if value.is_Number:
            numbers[symbol] = value
        else:
            kept.append((symbol, value))
    constants = [fold_constants(e.xreplace(numbers) if numbers else e, memo) for e in entries]
    hidden: dict[sympy.Expr, sympy.Expr] = {}
    names: dict[sympy.Float, sympy.Symbol] = {}
    flat = [_hide_constants(e, hidden, names) for e in [*(e for _, e in kept), *constants]]
    symbols = sympy.numbered_symbols("x")
    found, reduced = sympy.cse(flat, symbols=symbols, order="none")
    if kept:
        found = _in_order(found, list(zip((s for s, _ in kept), reduced, strict=False)))
        reduced = reduced[len(kept) :]
    found, reduced = share_pairs(found, reduced, symbols)
    values = {symbol: value for value, symbol in names.items()}
    temporaries = [(symbol, expr.xreplace(values)) for symbol, expr in found]
    reduced = [expr.xreplace(values) for expr in reduced]
    temporaries, reduced = tidy_signs(temporaries, reduced)
    temporaries, reduced = share_pairs(temporaries, reduced, symbols)
    temporaries, reduced = tidy_signs(temporaries, reduced)
    rebuilt = []
    position = 0
    for out in outputs:
        size = len(out.entries)
        rebuilt.append(
            Output(out.name, out.shape, tuple(reduced[position : position + size]), out.doc)
        )
        position += size
    return tuple(temporaries), tuple(rebuilt)


def _in_order(
    found: list[tuple[sympy.Symbol, sympy.Expr]], defined: list[tuple[sympy.Symbol, sympy.Expr]]
) -> list[tuple[sympy.Symbol, sympy.Expr]]:
    """The temporaries ``found`` by CSE and the placeholders' reduced definitions ``defined`` as
    one list in which each is computed before it is read: the placeholders in their order, each
    preceded by the temporaries it needs not yet computed, then the remaining temporaries."""
    pending = dict(found)
    ordered: list[tuple[sympy.Symbol, sympy.Expr]] = []

    def emit(expr: sympy.Expr) -> None:
        for symbol in sorted(expr.free_symbols & pending.keys(), key=position.__getitem__):
            value = pending.pop(symbol, None)
            if value is not None:
                emit(value)
                ordered.append((symbol, value))

    position = {symbol: i for i, (symbol, _) in enumerate(found)}
    for symbol, expr in defined:
        emit(expr)
        ordered.append((symbol, expr))
    for symbol, expr in found:
        if symbol in pending:
            emit(expr)
            ordered.append((symbol, pending.pop(symbol)))
    return ordered


def select(
    name: str,
    summary: str,
    temporaries: tuple[tuple[sympy.Symbol, sympy.Expr], ...],
    outputs: tuple[Output, ...],
    model: SymbolicModel,
    point: str | None,
) -> CseFunction:
    """A function computing ``outputs`` with only the temporaries they need (dead code removed),
    signs tidied again for what is left (:func:`~.tidy.tidy_signs`; exact, as the printers'
    order of terms ignores signs, so a point's position is the same bit for bit in
    ``position_<point>`` and ``position_jacobian_<point>``), the angles and their sin/cos first
    (:func:`~.tidy.angles_first`) and the temporaries renumbered ``x0, x1, ...`` in the order
    they are computed."""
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
    results = [e for out in outputs for e in out.entries]
    if len(kept) < len(temporaries):  # exact: the printers' order ignores signs
        kept, results = tidy_signs(kept, results)
    fresh = (sympy.Symbol(f"t#{i}") for i in itertools.count())
    ordered, results, hoisted = angles_first(kept, results, frozenset(model.q), fresh)
    leading = {symbol for symbol, _ in ordered[:hoisted]}
    ordered, results = tidy_signs(ordered, results)  # a lifted call can leave x = -x6
    hoisted = sum(1 for symbol, _ in ordered if symbol in leading)
    names = {old: sympy.Symbol(f"x{i}") for i, (old, _) in enumerate(ordered)}
    numbered = tuple((names[old], expr.xreplace(names)) for old, expr in ordered)
    rebuilt = []
    position = 0
    for out in outputs:
        size = len(out.entries)
        part = tuple(e.xreplace(names) for e in results[position : position + size])
        rebuilt.append(Output(out.name, out.shape, part, out.doc))
        position += size
    used: set[sympy.Symbol] = set()
    for _, expr in numbered:
        used |= expr.free_symbols
    for expr in results:
        used |= expr.free_symbols
    joints = tuple(i for i, s in enumerate(model.q) if s in used)
    params = tuple(str(s) for s in model.parameters if s in used)
    return CseFunction(name, summary, tuple(rebuilt), numbered, joints, params, point, hoisted)


def _entries(matrix: sympy.Matrix) -> tuple[sympy.Expr, ...]:
    return tuple(matrix[i, j] for i in range(matrix.rows) for j in range(matrix.cols))


JACOBIAN_DOC = "d position / d q of point '{}' (m/rad for revolute, m/m for prismatic)"
POSE_DOC = "homogeneous transform of the tool frame in the world frame (translation in m)"
GEOMETRIC_DOC = (
    "rows 0-2: linear velocity of the tool origin [m/s per joint rate], rows 3-5: angular "
    "velocity [rad/s per joint rate], world frame"
)


def arm_functions(model: SymbolicModel) -> tuple[CseFunction, ...]:
    """All generated functions of an arm, in a fixed order: per point, then pose and geometric J.

    CSE runs once per group (a point's position with its Jacobian; the pose with the geometric
    Jacobian); each function then keeps just the temporaries its outputs need.
    """
    functions: list[CseFunction] = []
    folded: dict[sympy.Expr, sympy.Expr] = {}
    interner = Interner()
    for (point, p), (_, jac) in zip(model.positions, model.jacobians, strict=True):
        functions += point_functions(model, point, p, jac, folded, interner)
    return (*functions, *tool_functions(model, folded, interner))


def point_functions(
    model: SymbolicModel,
    point: str,
    p: sympy.Matrix,
    jac: sympy.Matrix,
    folded: dict[sympy.Expr, sympy.Expr] | None = None,
    interner: Interner | None = None,
) -> list[CseFunction]:
    """``position_<point>``, ``jacobian_<point>`` and ``position_jacobian_<point>``, from one CSE
    (so the position is computed alike, bit for bit, in the first and the third)."""
    doc = f"position of point '{point}' in the world frame [m]"
    temporaries, (pos, jacobian) = cse_outputs(
        (
            Output("pos", (3,), _entries(p), doc),
            Output("jac", jac.shape, _entries(jac), JACOBIAN_DOC.format(point)),
        ),
        folded,
        interner,
    )
    both = f"Position and position Jacobian of point '{point}', sharing subexpressions."
    return [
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
        select(f"position_jacobian_{point}", both, temporaries, (pos, jacobian), model, point),
    ]


def tool_functions(
    model: SymbolicModel,
    folded: dict[sympy.Expr, sympy.Expr] | None = None,
    interner: Interner | None = None,
) -> list[CseFunction]:
    """``pose`` and ``geometric_jacobian``, CSE'd together. The pose's translation is derived two
    ways (tip to base like the points, and base to tip with the rotations the pose multiplies
    anyway, better where the constant rotations are dense, as in a URDF with rpy angles such as
    1.5708); the one with fewer operations is emitted."""
    n = len(model.q)
    summary = "Pose of the tool frame in the world frame."
    temporaries, (pose, geometric) = cse_outputs(
        (
            Output("T", (4, 4), _entries(model.tool_pose), POSE_DOC),
            Output("J", (6, n), _entries(model.geometric_jacobian), GEOMETRIC_DOC),
        ),
        folded,
        interner,
    )
    candidates = [select("pose", summary, temporaries, (pose,), model, None)]
    if model.tool_pose_forward != model.tool_pose:
        forward, (other,) = cse_outputs(
            (Output("T", (4, 4), _entries(model.tool_pose_forward), POSE_DOC),),
            folded,
            interner,
        )
        candidates.append(select("pose", summary, forward, (other,), model, None))
    jacobian_summary = (
        "Geometric Jacobian of the tool frame (the convention of roboticstoolbox's jacob0)."
    )
    return [
        min(candidates, key=lambda f: operation_count(f).total),
        select("geometric_jacobian", jacobian_summary, temporaries, (geometric,), model, None),
    ]
