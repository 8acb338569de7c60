"""CasADi emitter: ``<name>.casadi`` (serialized ``casadi.Function`` objects) and CasADi's own C.

Every generated function becomes a ``casadi.Function`` named like it (``position_tool``, ``pose``,
...) with inputs ``q`` (n x 1 joint values) and ``p`` (the parameter vector in arm-file order,
0 x 1 for an arm without parameters) and dense outputs ``pos`` (3 x 1), ``jac`` (3 x n), ``T``
(4 x 4), ``J`` (6 x n). The SX graph is built from the same CSE'd temporaries as the other
emitters, so it shares subexpressions. ``<name>.casadi`` holds all of them in order; read them
with ``casadi.FileDeserializer(path).unpack()`` (a list). ``<name>_casadi.c/.h`` is
``casadi.CodeGenerator`` output for the same functions, named ``<name>_casadi_<function>``; it is
always double precision (``casadi_real``), whatever ``--precision`` says (that option is for the
C emitter), and its matrices are column-major like every CasADi matrix.

Serialization and code generation are deterministic for a given CasADi version (tests check
byte-identical output across runs and hash seeds), which is why pyproject pins CasADi's minor
version like sympy's.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import casadi
import sympy

from fpik_codegen.catalogue import casadi_codegen_base as codegen_base
from fpik_codegen.catalogue import casadi_serialized_file as serialized_file
from fpik_codegen.codegen.emitters.common import ArmContext, header_lines
from fpik_codegen.codegen.functions import CseFunction
from fpik_codegen.codegen.render import RenderedFile

#: sympy function name -> CasADi function
FUNCTIONS: dict[str, Callable[..., Any]] = {
    "sin": casadi.sin,
    "cos": casadi.cos,
    "tan": casadi.tan,
    "atan2": casadi.atan2,
}


def to_casadi(expr: sympy.Expr, symbols: Mapping[sympy.Symbol, Any]) -> Any:
    """Translate a sympy expression into CasADi (SX or MX), with ``symbols`` bound to values.

    Dispatch on the expression class; numbers become Python floats. Raises ``ValueError`` for
    anything the kinematics never produces (so nothing is translated silently wrong).
    """
    if expr.is_Symbol:
        try:
            return symbols[expr]
        except KeyError:
            raise ValueError(f"unbound symbol {expr} in CasADi translation") from None
    if expr.is_Number:
        return float(expr)
    if expr.is_Add:
        terms = [to_casadi(a, symbols) for a in expr.args]
        total = terms[0]
        for term in terms[1:]:
            total = total + term
        return total
    if expr.is_Mul:
        coeff, factors = expr.as_coeff_mul()
        product = None
        for factor in factors:
            value = to_casadi(factor, symbols)
            product = value if product is None else product * value
        if product is None:
            return float(coeff)
        if coeff == -1:
            return -product
        if coeff != 1:
            return float(coeff) * product
        return product
    if expr.is_Pow:
        base, exponent = expr.args
        value = to_casadi(base, symbols)
        if exponent == sympy.S.Half or (exponent.is_Float and float(exponent) == 0.5):
            return casadi.sqrt(value)
        if exponent == -1:
            return 1.0 / value
        if exponent == 2:
            return value * value
        return value ** to_casadi(exponent, symbols)
    name = expr.func.__name__
    if name in FUNCTIONS:
        return FUNCTIONS[name](*(to_casadi(a, symbols) for a in expr.args))
    raise ValueError(f"no CasADi translation for {type(expr).__name__} {expr}")


def symbolic_inputs(context: ArmContext) -> tuple[Any, Any, dict[sympy.Symbol, Any]]:
    """SX inputs ``q`` (n x 1) and ``p`` (parameters x 1) and the sympy symbol -> SX binding."""
    q = casadi.SX.sym("q", context.n)
    p = casadi.SX.sym("p", len(context.model.parameters))
    binding: dict[sympy.Symbol, Any] = {}
    for i, symbol in enumerate(context.model.q):
        binding[symbol] = q[i]
    for i, symbol in enumerate(context.model.parameters):
        binding[symbol] = p[i]
    return q, p, binding


def function_outputs(f: CseFunction, binding: Mapping[sympy.Symbol, Any]) -> list[Any]:
    """The outputs of ``f`` as dense SX matrices, its temporaries evaluated once in order."""
    values = dict(binding)
    for symbol, expr in f.temporaries:
        values[symbol] = to_casadi(expr, values)
    outputs = []
    for out in f.outputs:
        rows, cols = out.shape if len(out.shape) == 2 else (out.shape[0], 1)
        matrix = casadi.SX.zeros(rows, cols)
        for index, expr in enumerate(out.entries):
            matrix[index // cols, index % cols] = to_casadi(expr, values)
        outputs.append(casadi.densify(matrix))
    return outputs


def casadi_functions(context: ArmContext, prefix: str = "") -> list[casadi.Function]:
    """One ``casadi.Function`` per generated function, named ``prefix + name``, inputs (q, p)."""
    q, p, binding = symbolic_inputs(context)
    functions = []
    for f in context.functions:
        functions.append(
            casadi.Function(
                prefix + f.name,
                [q, p],
                function_outputs(f, binding),
                ["q", "p"],
                [out.name for out in f.outputs],
            )
        )
    return functions


def _c_comment(context: ArmContext) -> bytes:
    lines = [f"/* {line} */" for line in header_lines(context)]
    return ("\n".join(lines) + "\n").encode("utf-8")


def render_casadi(context: ArmContext) -> tuple[RenderedFile, ...]:
    """``<name>.casadi``, ``<name>_casadi.c`` and ``<name>_casadi.h``.

    The serialized file is CasADi's own format (it cannot carry a comment header); its manifest
    entry and spec hash tie it to the arm file.
    """
    arm = context.name
    serializer = casadi.StringSerializer()
    serializer.pack(casadi_functions(context))
    serialized = serializer.encode().encode("ascii")

    base = codegen_base(arm)
    generator = casadi.CodeGenerator(base, {"with_header": True, "prefix": base})
    for function in casadi_functions(context, prefix=f"{base}_"):
        generator.add(function)
    with tempfile.TemporaryDirectory(prefix="fpik-casadi-") as tmp:
        generator.generate(str(Path(tmp)) + "/")
        source = (Path(tmp) / f"{base}.c").read_bytes()
        header = (Path(tmp) / f"{base}.h").read_bytes()
    comment = _c_comment(context)
    return (
        RenderedFile(serialized_file(arm), serialized),
        RenderedFile(f"{base}.c", comment + source),
        RenderedFile(f"{base}.h", comment + header),
    )
