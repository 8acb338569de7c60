"""Safe parsing of the numeric expressions allowed in arm files.

A field such as ``alpha: -pi/2`` or ``d: L1 + 0.05`` is parsed with Python's :mod:`ast` and
translated node by node into a sympy expression. Only a whitelist is accepted: numbers, the
names of the arm's parameters, ``pi``, the operators ``+ - * / **``, parentheses and the
functions ``sqrt``, ``sin`` and ``cos`` with one argument. Nothing from the file is ever passed
to ``eval``, ``sympify`` or ``parse_expr``, so an arm file cannot run code.

Decimal numbers become exact rationals (``0.8`` -> ``4/5``) through their shortest decimal
representation, so ``pi`` and the numbers of a DH table stay exact through the derivation.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Mapping

import sympy

from fpik_codegen.errors import SpecError

_FUNCTIONS: dict[str, type[sympy.Function] | object] = {
    "sqrt": sympy.sqrt,
    "sin": sympy.sin,
    "cos": sympy.cos,
}
_CONSTANTS: dict[str, sympy.Expr] = {"pi": sympy.pi}
_MAX_LENGTH = 500
_MAX_POWER = 16


def exact_number(value: float | int, path: str) -> sympy.Expr:
    """An exact sympy number for a finite int or float from the file."""
    if isinstance(value, bool):
        raise SpecError(path, f"expected a number, got a boolean ({value!r})")
    if isinstance(value, int):
        return sympy.Integer(value)
    if not math.isfinite(value):
        raise SpecError(path, f"number must be finite, got {value!r}")
    return sympy.Rational(repr(float(value)))


def parse_value(
    value: object, path: str, symbols: Mapping[str, sympy.Symbol] | None = None
) -> sympy.Expr:
    """Parse a number or an expression string into an exact sympy expression.

    ``symbols`` maps the names allowed in the expression (the arm's parameters) to their symbols.
    """
    symbols = symbols or {}
    if isinstance(value, (int, float)):
        return exact_number(value, path)
    if not isinstance(value, str):
        kind = {dict: "mapping", list: "list", type(None): "nothing (null)"}.get(
            type(value), type(value).__name__
        )
        raise SpecError(path, f"expected a number or an expression string, got {kind}")
    text = value.strip()
    if not text:
        raise SpecError(path, "empty expression")
    if len(text) > _MAX_LENGTH:
        raise SpecError(path, f"expression longer than {_MAX_LENGTH} characters")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise SpecError(path, f"cannot parse expression {text!r}") from None
    result = _Translator(path, text, symbols).visit(tree.body)
    if result.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo) or result.has(sympy.I):
        raise SpecError(path, f"expression {text!r} is not a finite real number")
    if result.is_number and not math.isfinite(float(result)):
        raise SpecError(path, f"expression {text!r} is too large for a float")
    return result


class _Translator:
    def __init__(self, path: str, text: str, symbols: Mapping[str, sympy.Symbol]) -> None:
        self.path = path
        self.text = text
        self.symbols = symbols

    def fail(self, what: str) -> SpecError:
        return SpecError(self.path, f"{what} in expression {self.text!r}")

    def visit(self, node: ast.AST) -> sympy.Expr:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise self.fail(f"constant {node.value!r} not allowed")
            return exact_number(node.value, self.path)
        if isinstance(node, ast.Name):
            if node.id in self.symbols:
                return self.symbols[node.id]
            if node.id in _CONSTANTS:
                return _CONSTANTS[node.id]
            known = sorted(self.symbols) + sorted(_CONSTANTS)
            raise self.fail(f"unknown name {node.id!r} (known: {', '.join(known)})")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            operand = self.visit(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.BinOp):
            return self._binop(node)
        if isinstance(node, ast.Call):
            return self._call(node)
        raise self.fail(f"{type(node).__name__} not allowed")

    def _binop(self, node: ast.BinOp) -> sympy.Expr:
        left = self.visit(node.left)
        right = self.visit(node.right)
        if isinstance(node.op, ast.Add):
            return left + right
        if isinstance(node.op, ast.Sub):
            return left - right
        if isinstance(node.op, ast.Mult):
            return left * right
        if isinstance(node.op, ast.Div):
            if right.is_zero:
                raise self.fail("division by zero")
            return left / right
        if isinstance(node.op, ast.Pow):
            if right.is_number and abs(float(right)) > _MAX_POWER:
                raise self.fail(f"exponent larger than {_MAX_POWER}")
            return left**right
        raise self.fail(f"operator {type(node.op).__name__} not allowed")

    def _call(self, node: ast.Call) -> sympy.Expr:
        if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS:
            name = node.func.id if isinstance(node.func, ast.Name) else type(node.func).__name__
            raise self.fail(f"function {name!r} not allowed (allowed: sqrt, sin, cos)")
        if node.keywords or len(node.args) != 1:
            raise self.fail(f"{node.func.id}() takes exactly one argument")
        function = _FUNCTIONS[node.func.id]
        arg = self.visit(node.args[0])
        result = function(arg)  # type: ignore[operator]
        assert isinstance(result, sympy.Expr)
        return result
