"""C99 backend: ``<name>_kinematics.h`` and ``<name>_kinematics.c`` for embedded targets.

The generated C includes only ``<stddef.h>`` and ``<math.h>``, allocates nothing, keeps no mutable
static state and prints nothing; every symbol starts with the arm name. The scalar type is the
typedef ``<name>_real`` (double, or float with ``--precision float``: then ``sinf``/``cosf`` and
``f``-suffixed literals, so nothing is promoted to double). Python prepares every line here; the
templates only loop over them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy

from fpik_codegen.catalogue import batch_name
from fpik_codegen.catalogue import c_header_file as header_file
from fpik_codegen.catalogue import c_source_file as source_file
from fpik_codegen.codegen.emitters.common import ArmContext, header_lines, joint_units
from fpik_codegen.codegen.functions import CseFunction, Output
from fpik_codegen.codegen.printers import CPrinter, float_literal
from fpik_codegen.codegen.render import RenderedFile, render

TRIG = frozenset({"sin", "cos", "tan", "atan2"})


@dataclass
class OpCount:
    """Floating-point operations of a straight-line function, as the C printer writes them.

    ``add`` counts additions and subtractions, ``neg`` unary minus signs that are not absorbed
    into a subtraction, ``trig`` calls of sin/cos/tan/atan2.
    """

    mul: int = 0
    add: int = 0
    neg: int = 0
    div: int = 0
    sqrt: int = 0
    pow: int = 0
    trig: int = 0

    def __str__(self) -> str:
        parts = [
            f"{value} {label}"
            for label, value in (
                ("mul", self.mul),
                ("add", self.add),
                ("neg", self.neg),
                ("div", self.div),
                ("sqrt", self.sqrt),
                ("pow", self.pow),
                ("trig", self.trig),
            )
            if value
        ]
        return ", ".join(parts) if parts else "no arithmetic"


def _is_negative_term(expr: sympy.Expr) -> bool:
    return bool(expr.is_Mul and expr.args[0].is_Number and expr.args[0] < 0) or bool(
        expr.is_Number and expr < 0
    )


def _count(expr: sympy.Expr, ops: OpCount, absorbed: bool = False) -> None:
    """Add the operations of ``expr`` to ``ops``; ``absorbed``: a leading minus costs nothing."""
    if expr.is_Atom:  # symbols and literals (a negative literal is a constant, not an op)
        return
    if expr.is_Add:
        terms = expr.args
        ops.add += len(terms) - 1
        if all(_is_negative_term(t) for t in terms):
            ops.neg += 1
        for term in terms:
            _count(term, ops, absorbed=True)
        return
    if expr.is_Mul:
        coeff, factors = expr.as_coeff_mul()
        numerator: list[sympy.Expr] = []
        denominator: list[sympy.Expr] = []
        for factor in factors:
            if factor.is_Pow and factor.exp.is_Number and factor.exp < 0:
                denominator.append(factor.base ** (-factor.exp))
            else:
                numerator.append(factor)
        if coeff == -1:
            if not absorbed:
                ops.neg += 1
        elif coeff != 1:
            numerator.append(abs(coeff))
            if coeff < 0 and not absorbed:
                ops.neg += 1
        ops.mul += max(len(numerator) - 1, 0) + max(len(denominator) - 1, 0)
        ops.div += 1 if denominator else 0
        for factor in numerator + denominator:
            _count(factor, ops)
        return
    if expr.is_Pow:
        base, exponent = expr.args
        if exponent.is_Float and float(exponent) in (0.5, -0.5):  # printed as sqrt
            exponent = sympy.S.Half if float(exponent) > 0 else -sympy.S.Half
        if exponent == sympy.S.Half:
            ops.sqrt += 1
        elif exponent == -sympy.S.Half:
            ops.sqrt += 1
            ops.div += 1
        elif exponent == -1:
            ops.div += 1
        elif exponent.is_Integer and 1 < int(exponent) <= 4:
            ops.mul += int(exponent) - 1
        else:
            ops.pow += 1
            _count(exponent, ops)
        _count(base, ops)
        return
    if expr.func.__name__ in TRIG:
        ops.trig += 1
    for arg in expr.args:
        _count(arg, ops)


def operation_count(f: CseFunction) -> OpCount:
    """Operations of ``f`` counted on its CSE'd temporaries and outputs (each computed once)."""
    ops = OpCount()
    for _, expr in f.temporaries:
        _count(expr, ops)
    for out in f.outputs:
        for expr in out.entries:
            _count(expr, ops)
    return ops


@dataclass(frozen=True)
class CFunction:
    """One C function and its batched variant, as lines ready for the templates."""

    name: str
    doc: tuple[str, ...]
    prototype: str
    cost: str
    body: tuple[str, ...]
    batch_doc: tuple[str, ...]
    batch_prototype: str
    batch_body: tuple[str, ...]


@dataclass(frozen=True)
class CNames:
    """The C identifiers of one arm: prefix, scalar type, macros."""

    arm: str
    real: str = field(init=False)
    macro: str = field(init=False)
    params: str = field(init=False)
    default: str = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "real", f"{self.arm}_real")
        object.__setattr__(self, "macro", self.arm.upper())
        object.__setattr__(self, "params", f"{self.arm}_params")
        object.__setattr__(self, "default", f"{self.arm}_params_default")


def _size(shape: tuple[int, ...]) -> int:
    size = 1
    for s in shape:
        size *= s
    return size


def _layout(out: Output) -> str:
    if len(out.shape) == 1:
        return f"[{out.shape[0]}]"
    rows, cols = out.shape
    return f"[{rows} x {cols}] row-major, {out.name}[{cols}*i + j] is row i, column j"


def _arguments(context: ArmContext, names: CNames, f: CseFunction, batch: bool) -> list[str]:
    n = context.n
    args = [f"const {names.real} *q" if batch else f"const {names.real} q[{n}]"]
    if context.spec.parameters:
        args.append(f"const {names.params} *p")
    for out in f.outputs:
        size = _size(out.shape)
        args.append(f"{names.real} *{out.name}" if batch else f"{names.real} {out.name}[{size}]")
    return (["size_t count"] if batch else []) + args


def _doc(context: ArmContext, names: CNames, f: CseFunction, cost: str) -> tuple[str, ...]:
    spec = context.spec
    joints = ", ".join(j.identifier for j in spec.joints)
    lines = [f.summary]
    lines.append(f"  q    in  [{context.n}] joint values ({joints}) [{joint_units(context)}]")
    if spec.parameters:
        lines.append(f"  p    in  parameters, or NULL for {names.default}")
    for out in f.outputs:
        lines.append(f"  {out.name:<4} out {_layout(out)}")
        lines.append(f"            {out.doc}")
    lines.append(f"Cost: {cost} (CSE'd, each subexpression once).")
    return tuple(lines)


def _batch_doc(context: ArmContext, f: CseFunction, name: str) -> tuple[str, ...]:
    n = context.n
    parts = [f"q[count*{n}]"] + [f"{o.name}[count*{_size(o.shape)}]" for o in f.outputs]
    lines = [
        f"{name} for count configurations stored one after another:",
        f"  {', '.join(parts)}; configuration k starts at q + {n}*k.",
    ]
    if context.spec.parameters:
        lines.append("  The same parameters p (or NULL) apply to every configuration.")
    return tuple(lines)


def _trig_first(
    context: ArmContext, f: CseFunction
) -> tuple[list[tuple[sympy.Symbol, sympy.Expr]], list[tuple[sympy.Symbol, sympy.Expr]]]:
    """Split the temporaries into the sin/cos/tan of joint values, hoisted to the top with the
    sine and cosine of one angle adjacent (compilers fuse them into one ``sincos``), and the rest
    in CSE order. Nothing else is live across the math calls then, so nothing is spilled."""
    joints = set(context.model.q)
    hoisted = [
        (symbol, expr)
        for symbol, expr in f.temporaries
        if expr.func.__name__ in TRIG and len(expr.args) == 1 and expr.free_symbols <= joints
    ]
    first: dict[sympy.Expr, int] = {}
    for index, (_, expr) in enumerate(hoisted):
        first.setdefault(expr.args[0], index)
    hoisted.sort(key=lambda item: (first[item[1].args[0]], item[1].func.__name__))
    kept = {symbol for symbol, _ in hoisted}
    return hoisted, [(s, e) for s, e in f.temporaries if s not in kept]


def _body(context: ArmContext, names: CNames, f: CseFunction, printer: CPrinter) -> list[str]:
    spec = context.spec
    body: list[str] = []
    unused = [] if f.joints_used else ["(void)q;"]
    for i in f.joints_used:
        body.append(f"const {names.real} {spec.joints[i].identifier} = q[{i}];")
    trig, rest = _trig_first(context, f)
    for symbol, expr in trig:
        body.append(f"const {names.real} {symbol.name} = {printer.doprint(expr)};")
    if spec.parameters:
        if f.parameters_used:
            body.append(f"const {names.params} *const params = (p != NULL) ? p : &{names.default};")
            for param in f.parameters_used:
                body.append(f"const {names.real} {param} = params->{param};")
        else:
            unused.append("(void)p;")
    for symbol, expr in rest:
        body.append(f"const {names.real} {symbol.name} = {printer.doprint(expr)};")
    body += unused  # after the declarations, so the body also reads as C90
    for out in f.outputs:
        for index, expr in enumerate(out.entries):
            body.append(f"{out.name}[{index}] = {printer.doprint(expr)};")
    return body


def _batch_body(context: ArmContext, names: CNames, f: CseFunction) -> list[str]:
    strides = [("q", context.n)] + [(o.name, _size(o.shape)) for o in f.outputs]
    args = [f"{name} + i * {stride}" for name, stride in strides]
    if context.spec.parameters:
        args.insert(1, "p")
    return [
        "size_t i;",
        "for (i = 0; i < count; ++i) {",
        f"    {names.arm}_{f.name}({', '.join(args)});",
        "}",
    ]


def c_function(context: ArmContext, names: CNames, f: CseFunction, printer: CPrinter) -> CFunction:
    cost = str(operation_count(f))
    name = f"{names.arm}_{f.name}"
    batch = f"{names.arm}_{batch_name(f.name)}"
    return CFunction(
        name=name,
        doc=_doc(context, names, f, cost),
        prototype=f"void {name}({', '.join(_arguments(context, names, f, batch=False))})",
        cost=cost,
        body=tuple(_body(context, names, f, printer)),
        batch_doc=_batch_doc(context, f, name),
        batch_prototype=f"void {batch}({', '.join(_arguments(context, names, f, batch=True))})",
        batch_body=tuple(_batch_body(context, names, f)),
    )


def render_c(context: ArmContext, precision: str) -> tuple[RenderedFile, RenderedFile]:
    """The header and the source of an arm's C kinematics, for ``precision`` double or float."""
    spec = context.spec
    names = CNames(spec.name)
    printer = CPrinter(precision=precision, real=names.real)
    functions = [c_function(context, names, f, printer) for f in context.functions]
    parameters = [
        (p.name, printer.literal(p.default), float_literal(p.default)) for p in spec.parameters
    ]
    common = {
        "header": header_lines(context),
        "arm": spec.name,
        "names": names,
        "n": context.n,
        "precision": precision,
        "source": spec.description,
        "units": joint_units(context),
        "joints": [(j.identifier, j.type.value) for j in spec.joints],
        "points": [(p.name, str(p.frame)) for p in spec.points],
        "parameters": parameters,
        "functions": functions,
    }
    return (
        render(
            "c/kinematics.h.jinja",
            header_file(spec.name),
            guard=f"{names.macro}_KINEMATICS_H",
            **common,
        ),
        render(
            "c/kinematics.c.jinja", source_file(spec.name), include=header_file(spec.name), **common
        ),
    )
