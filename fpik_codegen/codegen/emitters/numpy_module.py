"""NumPy backend: ``<name>_kinematics.py``, a standalone module that imports only numpy."""

from __future__ import annotations

import math
from dataclasses import dataclass

from fpik_codegen.catalogue import numpy_module_file
from fpik_codegen.codegen.emitters.common import ArmContext, header_lines, joint_units
from fpik_codegen.codegen.functions import CseFunction
from fpik_codegen.codegen.printers import NumpyPrinter, float_literal
from fpik_codegen.codegen.render import RenderedFile, render


@dataclass(frozen=True)
class PyFunction:
    name: str
    signature: str
    doc: tuple[str, ...]
    body: tuple[str, ...]


def _float_or_inf(value: float) -> str:
    if math.isinf(value):
        return "np.inf" if value > 0 else "-np.inf"
    return float_literal(value)


def _function(context: ArmContext, f: CseFunction, printer: NumpyPrinter) -> PyFunction:
    spec = context.spec
    keyword = [f"{p.name}={float_literal(p.default)}" for p in spec.parameters]
    signature = ", ".join(["q", *(["*", *keyword] if keyword else [])])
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
    body = ["q = _joints(q)", "batch = q.shape[:-1]"]
    for i in f.joints_used:
        body.append(f"{spec.joints[i].identifier} = q[..., {i}]")
    for symbol, expr in f.temporaries:
        body.append(f"{symbol.name} = {printer.doprint(expr)}")
    for out in f.outputs:
        body.append(f"{out.name} = np.empty(batch + {tuple(out.shape)!r})")
        for flat, expr in enumerate(out.entries):
            index = _index(flat, out.shape)
            body.append(f"{out.name}[..., {index}] = {printer.doprint(expr)}")
    body.append("return " + ", ".join(out.name for out in f.outputs))
    return PyFunction(f.name, signature, tuple(doc), tuple(body))


def _index(flat: int, shape: tuple[int, ...]) -> str:
    if len(shape) == 1:
        return str(flat)
    return f"{flat // shape[1]}, {flat % shape[1]}"


def render_numpy(context: ArmContext) -> RenderedFile:
    printer = NumpyPrinter()
    spec = context.spec
    limits = [(j.limits if j.limits is not None else (-math.inf, math.inf)) for j in spec.joints]
    return render(
        "numpy/kinematics.py.jinja",
        numpy_module_file(spec.name),
        header=header_lines(context),
        arm=spec.name,
        n=context.n,
        units=joint_units(context),
        source=spec.description,
        joint_names=[j.name for j in spec.joints],
        joint_types=[j.type.value for j in spec.joints],
        points=[p.name for p in spec.points],
        parameters=[(p.name, float_literal(p.default)) for p in spec.parameters],
        limits=[(_float_or_inf(lo), _float_or_inf(hi)) for lo, hi in limits],
        functions=[_function(context, f, printer) for f in context.functions],
    )
