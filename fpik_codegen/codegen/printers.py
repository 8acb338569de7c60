"""Expression printers: sympy ``CodePrinter`` subclasses, one per target language.

Dispatch is by sympy's ``_print_<Class>`` methods; known functions are tables on the class. Numbers
are printed as round-trip float literals (``repr(float)``), so output is exact and deterministic.
"""

from __future__ import annotations

from typing import Any

import sympy
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pycode import PythonCodePrinter

_POW = PRECEDENCE["Pow"]
#: Literals up to half the smallest float subnormal (2^-150) round to 0 in float. URDF angles kept
#: as written give such constants: products of sin(3.14159265359) = -2.1e-13 and
#: cos(1.57079632679) = 4.9e-12 reach 1e-46.
FLOAT_ROUNDS_TO_ZERO = 2.0**-150


def float_literal(value: float) -> str:
    """Shortest round-trip literal, always with a decimal point or exponent."""
    text = repr(float(value))
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text


class NumpyPrinter(PythonCodePrinter):
    """Prints scalar expressions as NumPy code (``np.sin``, ``np.sqrt``); works on arrays too."""

    FUNCTIONS = {"sin": "np.sin", "cos": "np.cos", "tan": "np.tan", "atan2": "np.arctan2"}

    def __init__(self, settings: dict[str, Any] | None = None) -> None:
        super().__init__({"fully_qualified_modules": False, **(settings or {})})

    def _print_Integer(self, expr: sympy.Integer) -> str:
        return f"{int(expr)}.0" if abs(int(expr)) < 2**53 else float_literal(float(expr))

    def _print_Rational(self, expr: sympy.Rational) -> str:
        return float_literal(float(expr))

    def _print_Float(self, expr: sympy.Float) -> str:
        return float_literal(float(expr))

    def _print_Function(self, expr: sympy.Function) -> str:
        name = self.FUNCTIONS.get(expr.func.__name__)
        if name is None:
            raise ValueError(f"no NumPy translation for function {expr.func.__name__}")
        return f"{name}({', '.join(self._print(a) for a in expr.args)})"

    _print_sin = _print_cos = _print_tan = _print_atan2 = _print_Function

    def _print_Pow(self, expr: sympy.Pow, rational: bool = False) -> str:
        base, exponent = expr.args
        if exponent == sympy.S.Half:
            return f"np.sqrt({self._print(base)})"
        if exponent == -sympy.S.Half:
            return f"1.0/np.sqrt({self._print(base)})"
        if exponent == -1:
            return f"1.0/{self.parenthesize(base, _POW)}"
        if exponent == 2:
            b = self.parenthesize(base, _POW)
            return f"{b}*{b}"
        if exponent.is_Integer:
            return f"{self.parenthesize(base, _POW)}**{int(exponent)}"
        return f"{self.parenthesize(base, _POW)}**{self.parenthesize(exponent, _POW)}"

    def _print_Symbol(self, expr: sympy.Symbol) -> str:
        return str(expr.name)


class CPrinter(C99CodePrinter):
    """Prints scalar expressions as C99 for a ``real`` type that is double or float.

    With ``precision="float"`` functions get the ``f`` suffix (``sinf``) and literals the ``f``
    suffix, so no expression is promoted to double.
    """

    def __init__(self, precision: str = "double", real: str = "double") -> None:
        super().__init__({"math_macros": {}})
        if precision not in ("double", "float"):
            raise ValueError(f"precision must be 'double' or 'float', got {precision!r}")
        self.precision = precision
        self.real = real
        self.suffix = "f" if precision == "float" else ""

    def literal(self, value: float) -> str:
        if self.precision == "float" and value != 0.0 and abs(value) <= FLOAT_ROUNDS_TO_ZERO:
            value = 0.0  # what the compiler makes of it, written out (-Werror=overflow otherwise)
        text = float_literal(value)
        return f"{text}{self.suffix}"

    def _print_Integer(self, expr: sympy.Integer) -> str:
        return self.literal(float(expr))

    def _print_Rational(self, expr: sympy.Rational) -> str:
        return self.literal(float(expr))

    def _print_Float(self, expr: sympy.Float) -> str:
        return self.literal(float(expr))

    def _print_Function(self, expr: sympy.Function) -> str:
        name = expr.func.__name__
        if name not in ("sin", "cos", "tan", "atan2"):
            raise ValueError(f"no C translation for function {name}")
        return f"{name}{self.suffix}({', '.join(self._print(a) for a in expr.args)})"

    _print_sin = _print_cos = _print_tan = _print_atan2 = _print_Function

    def _print_Pow(self, expr: sympy.Pow, rational: bool = False) -> str:
        base, exponent = expr.args
        one = self.literal(1.0)
        if exponent.is_Float and float(exponent) in (0.5, -0.5):  # constants folded to floats
            exponent = sympy.S.Half if float(exponent) > 0 else -sympy.S.Half
        if exponent == sympy.S.Half:
            return f"sqrt{self.suffix}({self._print(base)})"
        if exponent == -sympy.S.Half:
            return f"{one}/sqrt{self.suffix}({self._print(base)})"
        if exponent == -1:
            return f"{one}/{self.parenthesize(base, _POW)}"
        if exponent.is_Integer and 1 < int(exponent) <= 4:
            b = self.parenthesize(base, _POW)
            return "*".join([b] * int(exponent))
        return f"pow{self.suffix}({self._print(base)}, {self._print(exponent)})"

    def _print_Symbol(self, expr: sympy.Symbol) -> str:
        return str(expr.name)
