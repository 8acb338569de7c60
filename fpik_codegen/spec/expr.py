"""Safe parsing of the numeric expressions allowed in arm files.

A field such as ``alpha: -pi/2`` or ``d: L1 + 0.05`` is parsed with Python's :mod:`ast` and
translated node by node into a sympy expression. Only a whitelist is accepted: numbers, the
names of the arm's parameters, ``pi``, the operators ``+ - * / **``, parentheses and the
functions ``sqrt``, ``sin`` and ``cos`` with one argument. Nothing from the file is ever passed
to ``eval``, ``sympify`` or ``parse_expr``, so an arm file cannot run code.

Decimal numbers become exact rationals (``0.8`` -> ``4/5``) through their shortest decimal
representation, so ``pi`` and the numbers of a DH table stay exact through the derivation.

The work is bounded before sympy evaluates anything: at most :data:`MAX_LENGTH` characters and
:data:`MAX_DEPTH` levels of nesting, exponents of at most :data:`MAX_POWER` in magnitude, also
for a power of a power (``(9**16)**16`` is refused instead of becoming a 244-digit number, and a
47-character tower instead of running for minutes), and no exact number of more than
:data:`MAX_BITS` bits. Every value must be a finite real number: a constant expression where it is
parsed, an expression over the parameters at the parameters' defaults (:class:`Scope` carries
them), so ``(-1)**(1/3)``, ``sqrt(-L)`` or ``1/(L1 - L2)`` with ``L1 == L2`` are refused naming the
field, instead of generating code that fails when it runs.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping

import sympy

from fpik_codegen.errors import SpecError, quote
from fpik_codegen.spec.numbers import below_normal, literal_below_normal

_FUNCTIONS: dict[str, Callable[[sympy.Expr], object]] = {
    "sqrt": sympy.sqrt,
    "sin": sympy.sin,
    "cos": sympy.cos,
}
_CONSTANTS: dict[str, sympy.Expr] = {"pi": sympy.pi}
#: Longest expression, in characters.
MAX_LENGTH = 500
#: Deepest nesting of the expression's syntax tree (a chain of signs counts once): more than
#: MAX_LENGTH characters can write, so it only guards the recursion.
MAX_DEPTH = 260
#: Largest magnitude of an exponent, also the combined exponent of a power of a power.
MAX_POWER = 16
#: Largest exact integer (numerator or denominator) an expression may produce, in bits: far
#: beyond a double's range (1024 bits), far below what makes exact arithmetic slow.
MAX_BITS = 4096
#: Digits the value of an expression is evaluated with to check it is finite and real.
_DIGITS = 30
_MAX_POWER = MAX_POWER  # the old name
_SMALLEST_NORMAL = sympy.Float(2.2250738585072014e-308)


class Scope(dict[str, sympy.Symbol]):
    """The names an expression may use (parameter name -> symbol) and their default values.

    An expression over parameters is checked at these defaults: it must be a finite real number
    there, else the file is refused naming the field.
    """

    def __init__(self, defaults: Mapping[str, float]) -> None:
        super().__init__({name: sympy.Symbol(name) for name in defaults})
        self.defaults: dict[sympy.Symbol, sympy.Expr] = {
            self[name]: exact_number(value, f"parameters.{name}")
            for name, value in defaults.items()
        }


def exact_number(value: float | int, path: str) -> sympy.Expr:
    """An exact sympy number for a finite int or float from the file."""
    if isinstance(value, bool):
        raise SpecError(path, f"expected a number, got a boolean ({value!r})")
    if isinstance(value, int):
        if value.bit_length() > MAX_BITS:
            raise SpecError(path, f"integer with more than {MAX_BITS} bits")
        return sympy.Integer(value)
    if not math.isfinite(value):
        raise SpecError(path, f"number must be finite, got {value!r}")
    if below_normal(value):
        raise SpecError(path, f"number {value!r} is {TINY}")
    return sympy.Rational(repr(float(value)))


#: Why a tiny number is refused (:mod:`.numbers`).
TINY = "not zero but smaller than the smallest double (2.2e-308); write 0 if it means zero"


def parse_value(
    value: object, path: str, symbols: Mapping[str, sympy.Symbol] | None = None
) -> sympy.Expr:
    """Parse a number or an expression string into an exact sympy expression.

    ``symbols`` maps the names allowed in the expression (the arm's parameters) to their symbols;
    a :class:`Scope` also gives their defaults, at which the value must be finite and real.
    """
    symbols = symbols or {}
    if isinstance(value, (int, float)):
        number = exact_number(value, path)
        if isinstance(value, int) and not _fits_double(number):
            raise SpecError(path, f"number {quote(value)} is too large for a float")
        return number
    if not isinstance(value, str):
        kind = {dict: "mapping", list: "list", type(None): "nothing (null)"}.get(
            type(value), type(value).__name__
        )
        raise SpecError(path, f"expected a number or an expression string, got {kind}")
    text = value.strip()
    if not text:
        raise SpecError(path, "empty expression")
    if len(text) > MAX_LENGTH:
        raise SpecError(path, f"expression longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        raise SpecError(path, f"cannot parse expression {quote(text)}") from None
    result = _Translator(path, text, symbols).visit(tree.body, 0)
    if result.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo) or result.has(sympy.I):
        raise SpecError(path, f"expression {quote(text)} is not a finite real number")
    defaults = getattr(symbols, "defaults", None)
    if result.is_number:
        problem = value_problem(result)
        if problem:
            raise SpecError(path, f"expression {quote(text)} {problem}")
    elif isinstance(defaults, dict):
        problem = value_problem(result.xreplace(defaults))
        if problem:
            used = ", ".join(
                f"{s} = {float(defaults[s]):g}"
                for s in sorted(result.free_symbols, key=str)
                if s in defaults
            )
            raise SpecError(
                path, f"expression {quote(text)} {problem} at the parameters' defaults ({used})"
            )
    return result


def value_problem(expr: sympy.Expr) -> str | None:
    """Why the constant ``expr`` is not a finite real double, or None if it is one."""
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        return "is not a finite real number (undefined)"
    try:
        value = sympy.N(expr, _DIGITS)
    except (ValueError, TypeError, ArithmeticError, RecursionError):
        return "cannot be evaluated"
    if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        return "is not a finite real number (undefined)"
    if not value.is_number:
        return "is not a number"
    exact_real = value.as_real_imag()[0]  # 30 digits, any exponent: 1e-400 is not 0 here
    if exact_real != 0 and abs(exact_real) < _SMALLEST_NORMAL:
        return f"is {TINY}"
    try:
        real, imaginary = (float(part) for part in value.as_real_imag())
    except (TypeError, OverflowError):
        return "is not a finite real number"
    if not math.isfinite(real):
        return "is too large for a float"
    if below_normal(real):
        return f"is {TINY}"
    if not math.isfinite(imaginary) or abs(imaginary) > 1e-20 * max(1.0, abs(real)):
        return "is not a finite real number (complex)"
    return None


def _fits_double(number: sympy.Expr) -> bool:
    try:
        return math.isfinite(float(number))
    except OverflowError:
        return False


def _bits(number: sympy.Rational) -> int:
    return max(int(number.p).bit_length(), int(number.q).bit_length())


class _Translator:
    def __init__(self, path: str, text: str, symbols: Mapping[str, sympy.Symbol]) -> None:
        self.path = path
        self.text = text
        self.symbols = symbols

    def fail(self, what: str) -> SpecError:
        return SpecError(self.path, f"{what} in expression {quote(self.text)}")

    def visit(self, node: ast.AST, depth: int) -> sympy.Expr:
        if depth > MAX_DEPTH:
            raise self.fail(f"nested deeper than {MAX_DEPTH} levels")
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise self.fail(f"constant {quote(node.value)} not allowed")
            literal = ast.get_source_segment(self.text, node) or ""
            if node.value == 0 and literal_below_normal(literal):  # 1e-400: 0.0 in Python
                raise self.fail(f"number {quote(literal)} is {TINY}")
            return exact_number(node.value, self.path)
        if isinstance(node, ast.Name):
            if node.id in self.symbols:
                return self.symbols[node.id]
            if node.id in _CONSTANTS:
                return _CONSTANTS[node.id]
            known = sorted(self.symbols) + sorted(_CONSTANTS)
            raise self.fail(f"unknown name {quote(node.id)} (known: {', '.join(known)})")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            negative = False
            while isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
                negative ^= isinstance(node.op, ast.USub)  # a chain of signs: one level
                node = node.operand
            operand = self.visit(node, depth + 1)
            return -operand if negative else operand
        if isinstance(node, ast.BinOp):
            return self._binop(node, depth)
        if isinstance(node, ast.Call):
            return self._call(node, depth)
        raise self.fail(f"{type(node).__name__} not allowed")

    def _binop(self, node: ast.BinOp, depth: int) -> sympy.Expr:
        left = self.visit(node.left, depth + 1)
        right = self.visit(node.right, depth + 1)
        if isinstance(node.op, ast.Add):
            result = left + right
        elif isinstance(node.op, ast.Sub):
            result = left - right
        elif isinstance(node.op, ast.Mult):
            self._check_size(left, right)
            result = left * right
        elif isinstance(node.op, ast.Div):
            if right.is_zero:
                raise self.fail("division by zero")
            self._check_size(left, right)
            result = left / right
        elif isinstance(node.op, ast.Pow):
            result = self._power(left, right)
        else:
            raise self.fail(f"operator {type(node.op).__name__} not allowed")
        return self._bounded(result)

    def _power(self, base: sympy.Expr, exponent: sympy.Expr) -> sympy.Expr:
        """``base**exponent`` once the result is known to stay small: the exponent (combined with
        the base's own, for a power of a power) is at most MAX_POWER in magnitude and an exact
        rational base does not grow beyond MAX_BITS."""
        if exponent.is_number:  # a parameter's exponent is checked at the defaults
            size = _magnitude(exponent)
            if size is None:
                raise self.fail("exponent is not a finite real number")
            if size > MAX_POWER:
                raise self.fail(f"exponent larger than {MAX_POWER}")
            inner = base.exp if base.is_Pow else sympy.Integer(1)
            inner_size = _magnitude(inner) if inner.is_number else None
            if inner_size is not None and inner_size * size > MAX_POWER:
                raise self.fail(f"exponent larger than {MAX_POWER} (a power of a power)")
            if base.is_Rational and _bits(base) * size > MAX_BITS:
                raise self.fail(f"number larger than 2**{MAX_BITS}")
            if base.is_zero and exponent.is_negative:
                raise self.fail("division by zero")
        return base**exponent

    def _check_size(self, left: sympy.Expr, right: sympy.Expr) -> None:
        if left.is_Rational and right.is_Rational and _bits(left) + _bits(right) > MAX_BITS:
            raise self.fail(f"number larger than 2**{MAX_BITS}")

    def _bounded(self, result: sympy.Expr) -> sympy.Expr:
        if result.is_Rational and _bits(result) > MAX_BITS:
            raise self.fail(f"number larger than 2**{MAX_BITS}")
        return result

    def _call(self, node: ast.Call, depth: int) -> sympy.Expr:
        if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS:
            name = node.func.id if isinstance(node.func, ast.Name) else type(node.func).__name__
            raise self.fail(f"function {quote(name)} not allowed (allowed: sqrt, sin, cos)")
        if node.keywords or len(node.args) != 1:
            raise self.fail(f"{node.func.id}() takes exactly one argument")
        function = _FUNCTIONS[node.func.id]
        arg = self.visit(node.args[0], depth + 1)
        result = function(arg)
        assert isinstance(result, sympy.Expr)
        return result


def _magnitude(number: sympy.Expr) -> float | None:
    """|number| as a float, None if it is not a finite real number (or too large)."""
    try:
        value = complex(sympy.N(number, 15))
    except (TypeError, ValueError, OverflowError):
        return None
    if value.imag != 0 or not math.isfinite(value.real):
        return None
    return abs(value.real)
