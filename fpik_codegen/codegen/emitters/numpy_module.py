"""NumPy emitter: ``<name>_kinematics.py``, a standalone module that imports only numpy.

The module is written in ``ruff format`` style (line length 100) by the emitter itself, so
generation needs no formatter: the printer spaces operators as ruff does, and :func:`assignment`
breaks a long statement the way ruff does (tests run ``ruff format --check`` on the examples and
on random arms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy

from fpik_codegen.catalogue import numpy_module_file
from fpik_codegen.codegen.emitters.common import ArmContext, header_lines, joint_units
from fpik_codegen.codegen.functions import CseFunction
from fpik_codegen.codegen.printers import NumpyPrinter, float_literal
from fpik_codegen.codegen.render import RenderedFile, render
from fpik_codegen.codegen.wrap import WIDTH, wrap_text

INDENT = "    "  #: a function body's indentation


@dataclass(frozen=True)
class PyFunction:
    name: str
    signature: tuple[str, ...]  #: the ``def`` line(s)
    doc: tuple[str, ...]
    body: tuple[str, ...]  #: lines without the body's indentation


def _float_or_inf(value: float) -> str:
    if math.isinf(value):
        return "np.inf" if value > 0 else "-np.inf"
    return float_literal(value)


def bracketed(
    head: str, items: list[str], tail: str, indent: str = "", is_tuple: bool = False
) -> list[str]:
    """``head(items)tail`` as ruff writes it: on one line if it fits, else one item per line with
    a trailing comma. ``head`` ends with the opening bracket, ``tail`` starts with the closing
    one. A one-item tuple keeps its comma (``("q1",)``)."""
    one = head + ", ".join(items) + ("," if is_tuple and len(items) == 1 else "") + tail
    if len(indent + one) <= WIDTH:
        return [one]
    return [head, *(f"{INDENT}{item}," for item in items), tail]


def assignment(target: str, expr: sympy.Expr, printer: NumpyPrinter) -> list[str]:
    """``target = expr`` in a function body, broken as ``ruff format`` breaks it (the rules of
    Black's right-hand split for a lone arithmetic expression):

    * on one line if it fits;
    * else, if the expression has a single top-level operator and ends with a parenthesis whose
      opening line fits, split inside that last pair of parentheses;
    * else wrapped in parentheses, on one line inside them if it fits, else one operand per line,
      each with its leading operator.
    """
    head = f"{target} = "
    text = printer.doprint(expr)
    if len(INDENT + head + text) <= WIDTH:
        return [head + text]
    terms = printer.terms(expr)
    inner = INDENT * 2
    if len(terms) == 2 and text.endswith(")"):
        opening = _last_group(text)
        if len(INDENT + head + text[: opening + 1]) <= WIDTH:
            body = text[opening + 1 : -1]
            if len(inner + body) <= WIDTH:
                return [head + text[: opening + 1], INDENT + body, ")"]
    if len(inner + text) <= WIDTH:
        return [head + "(", INDENT + text, ")"]
    return [head + "(", *(INDENT + term for term in terms), ")"]


def _last_group(text: str) -> int:
    """Index of the parenthesis that opens the group closed by ``text``'s last character."""
    depth = 0
    for index in range(len(text) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(text[index], 0)
        if depth == 0:
            return index
    raise ValueError(f"unbalanced parentheses in {text!r}")


def _function(context: ArmContext, f: CseFunction, printer: NumpyPrinter) -> PyFunction:
    spec = context.spec
    keyword = [f"{p.name}={float_literal(p.default)}" for p in spec.parameters]
    arguments = ["q", *(["*", *keyword] if keyword else [])]
    signature = bracketed(f"def {f.name}(", arguments, "):")
    doc = [f.summary, "", "Args:"]
    doc.append(
        f"    q: joint values, shape ({context.n},) or (..., {context.n}), in the order of "
        f"JOINT_NAMES [{joint_units(context)}]."
    )
    for p in spec.parameters:
        doc.append(f"    {p.name}: parameter (default {float_literal(p.default)}), a float.")
    doc.append("")
    doc.append("Returns:")
    for out in f.outputs:
        shape = ", ".join(str(s) for s in out.shape)
        doc.append(f"    {out.name}: shape (..., {shape}), {out.doc}.")
    wrapped = [piece for line in doc for piece in (wrap_text(line, WIDTH - 8) if line else [""])]
    body = ["q = _joints(q)", "batch = q.shape[:-1]"]
    for i in f.joints_used:
        body.append(f"{spec.joints[i].identifier} = q[..., {i}]")
    for symbol, expr in f.temporaries:
        body += assignment(symbol.name, expr, printer)
    for out in f.outputs:
        shape = ", ".join(str(s) for s in out.shape) + ("," if len(out.shape) == 1 else "")
        body.append(f"{out.name} = np.empty(batch + ({shape}))")
        for flat, expr in enumerate(out.entries):
            body += assignment(f"{out.name}[..., {_index(flat, out.shape)}]", expr, printer)
    body.append("return " + ", ".join(out.name for out in f.outputs))
    return PyFunction(f.name, tuple(signature), tuple(wrapped), tuple(body))


def _index(flat: int, shape: tuple[int, ...]) -> str:
    if len(shape) == 1:
        return str(flat)
    return f"{flat // shape[1]}, {flat % shape[1]}"


def _json(text: str) -> str:
    """A Python string literal as ruff format writes it: double quotes, unless the text holds
    more double quotes than single ones."""
    escaped = text.encode("unicode_escape").decode("ascii")
    if text.count('"') > text.count("'"):
        return "'" + escaped.replace("'", "\\'") + "'"
    return '"' + escaped.replace('"', '\\"') + '"'


def _summary(context: ArmContext) -> list[str]:
    """The module docstring's lines."""
    spec, n = context.spec, context.n
    first = f"Kinematics of the arm '{spec.name}' ({spec.description}, {n} joints), for NumPy."
    text = (
        f"Standalone: imports only numpy. Every function takes joint values q of shape ({n},) or "
        f"a batch (..., {n}) [{joint_units(context)}] and returns arrays with the same leading "
        f"batch shape. Positions are in the world frame [m]; frame 0 is the base transform, "
        f"frame i follows joint i, and the tool frame is frame {n} followed by the tool "
        "transform. Parameters are keyword-only floats with the arm file's defaults."
    )
    return [*wrap_text(first, WIDTH - 3), "", *wrap_text(text, WIDTH)]


def render_numpy(context: ArmContext) -> RenderedFile:
    printer = NumpyPrinter()
    spec = context.spec
    limits = [(j.limits if j.limits is not None else (-math.inf, math.inf)) for j in spec.joints]
    parameters = [f"{_json(p.name)}: {float_literal(p.default)}" for p in spec.parameters]
    constants = [
        *bracketed("JOINT_NAMES = (", [_json(j.name) for j in spec.joints], ")", is_tuple=True),
        *bracketed(
            "JOINT_TYPES = (", [_json(j.type.value) for j in spec.joints], ")", is_tuple=True
        ),
        *bracketed("POINTS = (", [_json(p.name) for p in spec.points], ")", is_tuple=True),
        *bracketed("PARAMETERS = {", parameters, "}"),
    ]
    return render(
        "numpy/kinematics.py.jinja",
        numpy_module_file(spec.name),
        header=header_lines(context),
        summary=_summary(context),
        arm=_json(spec.name),
        n=context.n,
        constants=constants,
        limits=[(_float_or_inf(lo), _float_or_inf(hi)) for lo, hi in limits],
        functions=[_function(context, f, printer) for f in context.functions],
    )
