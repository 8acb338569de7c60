"""C99 kinematics emitter: ``<name>_kinematics.h`` and ``<name>_kinematics.c`` for embedded targets.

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
from fpik_codegen.codegen.opcount import operation_count as operation_count  # c_solver's
from fpik_codegen.codegen.printers import CPrinter, float_literal
from fpik_codegen.codegen.render import RenderedFile, render
from fpik_codegen.codegen.wrap import BODY, WIDTH, fill_items, wrap_call, wrap_terms, wrap_text

#: A function body's lines are indented by four spaces in the templates.


@dataclass(frozen=True)
class CFunction:
    """One C function and its batched variant, as lines ready for the templates (prototypes
    without their ``;``; every line fits :data:`WIDTH` columns with the template's indentation)."""

    name: str
    doc: tuple[str, ...]
    prototype: tuple[str, ...]
    cost: str
    body: tuple[str, ...]
    batch_doc: tuple[str, ...]
    batch_prototype: tuple[str, ...]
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
    return tuple(wrapped for line in lines for wrapped in wrap_text(line, WIDTH - 3))


def _batch_doc(context: ArmContext, f: CseFunction, name: str) -> tuple[str, ...]:
    n = context.n
    parts = [f"q[count*{n}]"] + [f"{o.name}[count*{_size(o.shape)}]" for o in f.outputs]
    lines = [
        f"{name} for count configurations stored one after another:",
        f"  {', '.join(parts)}; configuration k starts at q + {n}*k.",
    ]
    if context.spec.parameters:
        lines.append("  The same parameters p (or NULL) apply to every configuration.")
    return tuple(wrapped for line in lines for wrapped in wrap_text(line, WIDTH - 3))


def _statement(head: str, expr: sympy.Expr, printer: CPrinter) -> list[str]:
    """``head expr;`` broken between the terms of a long sum, continuation lines 8 spaces in."""
    return wrap_terms(printer.terms(expr), head, "        ", ";", BODY)


def _body(context: ArmContext, names: CNames, f: CseFunction, printer: CPrinter) -> list[str]:
    spec = context.spec
    real = names.real
    body: list[str] = []
    unused = [] if f.joints_used else ["(void)q;"]
    for i in f.joints_used:
        body.append(f"const {real} {spec.joints[i].identifier} = q[{i}];")
    trig, rest = f.temporaries[: f.hoisted], f.temporaries[f.hoisted :]
    for symbol, expr in trig:
        body += _statement(f"const {real} {symbol.name} =", expr, printer)
    if spec.parameters:
        if f.parameters_used:
            head = f"const {names.params} *const params ="
            body += wrap_terms([f"(p != NULL) ? p : &{names.default}"], head, "    ", ";", BODY)
            for param in f.parameters_used:
                body += wrap_terms(
                    [f"params->{param}"], f"const {real} {param} =", "    ", ";", BODY
                )
        else:
            unused.append("(void)p;")
    for symbol, expr in rest:
        body += _statement(f"const {real} {symbol.name} =", expr, printer)
    body += unused  # after the declarations, so the body also reads as C90
    for out in f.outputs:
        for index, expr in enumerate(out.entries):
            body += _statement(f"{out.name}[{index}] =", expr, printer)
    return body


def _batch_body(context: ArmContext, names: CNames, f: CseFunction) -> list[str]:
    strides = [("q", context.n)] + [(o.name, _size(o.shape)) for o in f.outputs]
    args = [f"{name} + i * {stride}" for name, stride in strides]
    if context.spec.parameters:
        args.insert(1, "p")
    call = wrap_call(args, f"    {names.arm}_{f.name}", ";", BODY)
    return ["size_t i;", "for (i = 0; i < count; ++i) {", *call, "}"]


def c_function(context: ArmContext, names: CNames, f: CseFunction, printer: CPrinter) -> CFunction:
    cost = str(operation_count(f))
    name = f"{names.arm}_{f.name}"
    batch = f"{names.arm}_{batch_name(f.name)}"
    return CFunction(
        name=name,
        doc=_doc(context, names, f, cost),
        prototype=tuple(
            wrap_call(_arguments(context, names, f, batch=False), f"void {name}", "", WIDTH - 1)
        ),
        cost=cost,
        body=tuple(_body(context, names, f, printer)),
        batch_doc=_batch_doc(context, f, name),
        batch_prototype=tuple(
            wrap_call(_arguments(context, names, f, batch=True), f"void {batch}", "", WIDTH - 1)
        ),
        batch_body=tuple(_batch_body(context, names, f)),
    )


def _defaults_macro(macro: str, literals: list[str]) -> list[str]:
    """``#define MACRO {a, b, c}``, continued with backslashes if it is long."""
    one = f"#define {macro} {{{', '.join(literals)}}}"
    if len(one) <= WIDTH:
        return [one]
    lines = fill_items(literals, "    {", "     ", "}", WIDTH - 2)
    return [f"#define {macro} \\", *(line + " \\" for line in lines[:-1]), lines[-1]]


def render_c(context: ArmContext, precision: str) -> tuple[RenderedFile, RenderedFile]:
    """The header and the source of an arm's C kinematics, for ``precision`` double or float."""
    spec = context.spec
    names = CNames(spec.name)
    printer = CPrinter(precision=precision)
    functions = [c_function(context, names, f, printer) for f in context.functions]
    parameters = [(p.name, float_literal(p.default)) for p in spec.parameters]
    defaults = _defaults_macro(
        f"{names.macro}_PARAMS_DEFAULT", [printer.literal(p.default) for p in spec.parameters]
    )
    header = header_file(spec.name)
    default_head = f"const {names.params} {names.default} ="
    common = {
        "header": header_lines(context),
        "intro": wrap_text(
            f"Kinematics of the arm '{spec.name}' ({spec.description}, {context.n} joints), C99 "
            f"in {precision}.",
            WIDTH - 3,
        ),
        "source_intro": wrap_text(
            f"Kinematics of the arm '{spec.name}' in {precision}: see {header} for the API.",
            WIDTH - 6,
        ),
        "default_definition": wrap_terms(
            [*default_head.split(), f"{names.macro}_PARAMS_DEFAULT"], "", "    ", ";", WIDTH
        ),
        "default_declaration": wrap_terms(
            ["extern", "const", names.params, names.default], "", "    ", ";", WIDTH
        ),
        "arm": spec.name,
        "names": names,
        "n": context.n,
        "precision": printer.spelling.real,
        "source": spec.description,
        "units": joint_units(context),
        "joints": [(j.identifier, j.type.value) for j in spec.joints],
        "points": [(p.name, str(p.frame)) for p in spec.points],
        "parameters": parameters,
        "defaults": defaults,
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
