"""Expression printers for the generated C and NumPy: one small printer for the expressions the
generator emits (sums, products, integer and square-root powers, sin/cos/tan/atan2, symbols and
numbers), with a table per target language.

Written here rather than taken from sympy's code printers so that the text is exactly what the
operation counts (:mod:`.opcount`) describe and what a reviewer expects:

* Numbers are round-trip float literals (``repr(float)``), so output is exact and deterministic.
* A sum's terms and a product's factors are printed in an order that does not depend on their
  signs (sympy's monomial order; numeric coefficients aside), so changing the sign of a temporary
  (:func:`~fpik_codegen.codegen.tidy.tidy_signs`) changes no rounding: ``-a + b`` and ``b - a``
  are the same IEEE operation, and so are ``-(a*b)`` and ``(-a)*b``.
* A minus sign is written once, where it is absorbed: ``a - b*c``, ``-0.263*x``; never ``-(-x)``.
* NumPy text is already in ``ruff format`` style (spaces around ``*``, ``x**2`` hugged), so the
  generated module needs no formatter at generation time.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

import numpy
import sympy

from fpik_codegen.solver.checks import DOUBLE_MAX, FLOAT_MAX

ADD, MUL, NEG, POW, ATOM = 1, 2, 3, 4, 5  #: precedence of what a printed piece ends with
_SIMPLE = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*|[0-9.]+(e[-+]?[0-9]+)?")


def float_literal(value: float) -> str:
    """Shortest round-trip literal, always with a decimal point or exponent."""
    text = repr(float(value))
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text


#: Entries remembered by :func:`_sign_free` and :func:`_ordered_terms`: the functions of an arm
#: share temporaries and every backend prints them, so the same terms and sums come up again and
#: again (ordering a sum builds and sorts another one, the slowest part of printing long chains).
REMEMBERED = 1 << 14


@functools.lru_cache(maxsize=REMEMBERED)
def _sign_free(term: sympy.Expr) -> tuple[sympy.Expr, bool]:
    """``term`` without its sign, and whether it was negative (``-3*x`` -> ``3*x``, True)."""
    coeff, rest = term.as_coeff_Mul()
    if coeff.is_negative:
        return -coeff * rest if coeff != -1 else rest, True
    return term, False


def _ordered_terms(expr: sympy.Expr) -> list[sympy.Expr]:
    """The terms of a sum in sympy's printing order of the same sum with every sign removed, so
    the order is the same whatever the signs (sympy moves a leading minus: ``0.5 - x``)."""
    return list(_ordered_terms_of(expr))


@functools.lru_cache(maxsize=REMEMBERED)
def _ordered_terms_of(expr: sympy.Expr) -> tuple[sympy.Expr, ...]:
    signless = {_sign_free(term)[0]: term for term in expr.args}
    return tuple(signless[term] for term in sympy.Add(*signless).as_ordered_terms())


@dataclass(frozen=True)
class Piece:
    """Printed text and the precedence of its outermost operation."""

    text: str
    level: int


class ExpressionPrinter:
    """The printer proper; subclasses set the language's tables."""

    times = "*"  #: between factors
    divide = "/"  #: before a denominator
    functions: dict[str, str] = {}  #: sympy function name -> printed name

    def literal(self, value: float) -> str:
        return float_literal(value)

    def doprint(self, expr: sympy.Expr) -> str:
        return self.piece(sympy.sympify(expr)).text

    def terms(self, expr: sympy.Expr) -> list[str]:
        """The top-level operands of ``expr`` as printed, each but the first with its leading
        operator (``["a*b", "+ c", "- d"]``), for breaking long lines between them."""
        expr = sympy.sympify(expr)
        if not expr.is_Add:
            return [self.doprint(expr)]
        ordered = _ordered_terms(expr)
        parts = [self.piece(ordered[0]).text]
        for term in ordered[1:]:
            positive, negative = _sign_free(term)
            parts.append(("- " if negative else "+ ") + self._operand(positive, ADD + 1))
        return parts

    # -- dispatch ------------------------------------------------------------------------------

    def piece(self, expr: sympy.Expr) -> Piece:
        if expr.is_Symbol:
            return Piece(expr.name, ATOM)
        if expr.is_Number:
            value = float(expr)
            text = self.literal(abs(value))
            return Piece(f"-{text}", NEG) if value < 0 else Piece(text, ATOM)
        if expr.is_Add:
            return Piece(" ".join(self.terms(expr)), ADD)
        if expr.is_Mul:
            return self._mul(expr)
        if expr.is_Pow:
            return self._pow(expr)
        name = expr.func.__name__
        if name in self.functions:
            args = ", ".join(self.doprint(a) for a in expr.args)
            return Piece(f"{self.functions[name]}({args})", ATOM)
        raise ValueError(f"cannot print {type(expr).__name__} ({name}) as code")

    def _operand(self, expr: sympy.Expr, level: int) -> str:
        piece = self.piece(expr)
        return piece.text if piece.level >= level else f"({piece.text})"

    def _mul(self, expr: sympy.Expr) -> Piece:
        positive, negative = _sign_free(expr)
        coeff, rest = positive.as_coeff_Mul()
        factors = sympy.Mul.make_args(rest) if rest != 1 else ()
        numerator: list[sympy.Expr] = []
        denominator: list[sympy.Expr] = []
        for factor in sorted(factors, key=sympy.default_sort_key):
            if factor.is_Pow and factor.exp.is_Number and factor.exp < 0:
                denominator.append(factor.base ** (-factor.exp))
            else:
                numerator.append(factor)
        parts = [self.literal(float(coeff))] if coeff != 1 else []
        parts += [self._operand(f, MUL) for f in numerator]
        text = self.times.join(parts) if parts else self.literal(1.0)
        if len(denominator) > 1:
            under = self.times.join(self._operand(d, MUL) for d in denominator)
            text = f"{text}{self.divide}({under})"
        elif denominator:
            text = f"{text}{self.divide}{self._operand(denominator[0], POW)}"
        return Piece(f"-{text}", NEG) if negative else Piece(text, MUL)

    def _pow(self, expr: sympy.Expr) -> Piece:
        base, exponent = expr.args
        if exponent.is_Float and float(exponent) in (0.5, -0.5):  # constants folded to floats
            exponent = sympy.S.Half if float(exponent) > 0 else -sympy.S.Half
        if exponent == sympy.S.Half:
            return Piece(self.sqrt(self.doprint(base)), ATOM)
        if exponent.is_Number and exponent < 0:
            below = self._operand(base ** (-exponent), POW)
            return Piece(f"{self.literal(1.0)}{self.divide}{below}", MUL)
        if exponent == 2:
            b = self._operand(base, MUL + 1)
            return Piece(self.times.join([b, b]), MUL)
        return self.power(self._operand(base, POW + 1), exponent)

    # -- language hooks ------------------------------------------------------------------------

    def sqrt(self, argument: str) -> str:
        raise NotImplementedError

    def power(self, base: str, exponent: sympy.Expr) -> Piece:
        raise NotImplementedError


class NumpyPrinter(ExpressionPrinter):
    """Scalar expressions as NumPy code (``np.sin``, ``np.sqrt``); they work on arrays too."""

    times = " * "
    divide = " / "
    functions = {"sin": "np.sin", "cos": "np.cos", "tan": "np.tan", "atan2": "np.arctan2"}

    def sqrt(self, argument: str) -> str:
        return f"np.sqrt({argument})"

    def power(self, base: str, exponent: sympy.Expr) -> Piece:
        power = self.literal(float(exponent)) if not exponent.is_Integer else str(int(exponent))
        hug = _SIMPLE.fullmatch(base) and _SIMPLE.fullmatch(power)  # ruff's rule for **
        return Piece(f"{base}**{power}" if hug else f"{base} ** {power}", POW)


@dataclass(frozen=True)
class CSpelling:
    """How generated C spells one precision: the one place a float/double choice becomes text
    (:class:`CPrinter` owns it; the emitters read it from their printer)."""

    real: str  #: the C type (``double``, ``float``)
    suffix: str  #: of math functions and literals (``sinf``, ``1.0f``)
    lane_int: str  #: a vector mask's lane: the signed integer of a real's width
    packed: str  #: the x86 intrinsics' packed suffix (``_mm256_sqrt_pd``, ``_ps``)
    vector: str  #: the x86 vector type's suffix (``__m256d``, ``__m256``)
    largest: float  #: the largest finite value


#: The spelling of each precision ``CPrinter`` accepts.
C_SPELLINGS = {
    "double": CSpelling("double", "", "__INT64_TYPE__", "pd", "d", DOUBLE_MAX),
    "float": CSpelling("float", "f", "__INT32_TYPE__", "ps", "", FLOAT_MAX),
}


class CPrinter(ExpressionPrinter):
    """Scalar expressions as C99 for a ``real`` type that is double or float.

    With ``precision="float"`` functions get the ``f`` suffix (``sinf``) and literals the ``f``
    suffix, so no expression is promoted to double; :attr:`spelling` is every other spelling of
    the precision the C needs.
    """

    def __init__(self, precision: str = "double") -> None:
        if precision not in C_SPELLINGS:
            raise ValueError(f"precision must be 'double' or 'float', got {precision!r}")
        self.precision = precision
        self.spelling = C_SPELLINGS[precision]
        self.suffix = self.spelling.suffix
        self.functions = {name: name + self.suffix for name in ("sin", "cos", "tan", "atan2")}

    def literal(self, value: float) -> str:
        """A double's round-trip literal; for float, the shortest literal of the float nearest to
        ``value`` (what the compiler would round it to: ``3.1415927f``, and ``0.0f`` for a
        constant below float's range, which the compiler would otherwise warn about)."""
        if self.precision == "double":
            return float_literal(value)
        text = str(numpy.float32(value))
        if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
            text += ".0"
        return f"{text}f"

    def function(self, name: str) -> str:
        """The C math function ``name`` of this precision (``sqrt`` -> ``sqrtf`` for float):
        the one place the emitters get a function's float or double spelling."""
        return name + self.suffix

    def sqrt(self, argument: str) -> str:
        return f"{self.function('sqrt')}({argument})"

    def power(self, base: str, exponent: sympy.Expr) -> Piece:
        if exponent.is_Integer and 1 < int(exponent) <= 4:
            return Piece(self.times.join([base] * int(exponent)), MUL)
        return Piece(f"pow{self.suffix}({base}, {self.doprint(exponent)})", ATOM)
