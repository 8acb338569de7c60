"""The whitelist expression parser for numeric fields."""

from __future__ import annotations

import pytest
import sympy

from fpik_codegen.errors import SpecError
from fpik_codegen.spec.expr import parse_value

L1 = sympy.Symbol("L1")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("pi/2", sympy.pi / 2),
        ("-pi/2", -sympy.pi / 2),
        ("L1 + 0.05", L1 + sympy.Rational(1, 20)),
        ("2*L1**2", 2 * L1**2),
        ("sqrt(2)/2", sympy.sqrt(2) / 2),
        ("cos(pi/3)", sympy.Rational(1, 2)),
        ("sin(L1)", sympy.sin(L1)),
        ("(1 + 2) * 3", sympy.Integer(9)),
        ("+1.5", sympy.Rational(3, 2)),
    ],
)
def test_allowed_expressions_parse_exactly(text: str, expected: sympy.Expr) -> None:
    assert sympy.simplify(parse_value(text, "f", {"L1": L1}) - expected) == 0


def test_decimals_become_exact_rationals() -> None:
    assert parse_value(0.8, "f") == sympy.Rational(4, 5)
    assert parse_value(0.1, "f") == sympy.Rational(1, 10)
    assert parse_value(3, "f") == sympy.Integer(3)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("__import__('os')", "function '__import__' not allowed"),
        ("open('x')", "function 'open' not allowed"),
        ("x.real", "Attribute not allowed"),
        ("[1, 2]", "List not allowed"),
        ("'a'", "constant 'a' not allowed"),
        ("True", "constant True not allowed"),
        ("1 if L1 else 2", "IfExp not allowed"),
        ("L1 % 2", "operator Mod not allowed"),
        ("sqrt(1, 2)", "sqrt() takes exactly one argument"),
        ("sin(x=1)", "sin() takes exactly one argument"),
        ("L2", "unknown name 'L2' (known: L1, pi)"),
        ("1/(L1-L1)", "division by zero"),
        ("2**100", "exponent larger than 16"),
        ("sqrt(-1)", "not a finite real number"),
        ("", "empty expression"),
        ("1 +", "cannot parse expression"),
        ("a" * 600, "expression longer than"),
        ("1e308 * 10", "too large for a float"),
    ],
)
def test_everything_else_is_rejected_with_a_reason(text: str, message: str) -> None:
    with pytest.raises(SpecError) as exc:
        parse_value(text, "joints[0].d", {"L1": L1})
    assert message in str(exc.value)
    assert str(exc.value).startswith("joints[0].d: ")
