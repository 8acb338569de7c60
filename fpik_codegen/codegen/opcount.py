"""Floating-point operation counts of straight-line code, as the printers write it.

The counts are what the generated C's ``/* N mul, ... */`` comments state, and what the CSE
post-pass (:mod:`.functions`) minimises when it chooses the sign of a temporary.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import sympy


class _Outputs(Protocol):
    @property
    def entries(self) -> tuple[sympy.Expr, ...]: ...


class CountedFunction(Protocol):
    @property
    def temporaries(self) -> tuple[tuple[sympy.Symbol, sympy.Expr], ...]: ...

    @property
    def outputs(self) -> tuple[_Outputs, ...]: ...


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

    @property
    def total(self) -> int:
        return self.mul + self.add + self.neg + self.div + self.sqrt + self.pow + self.trig


def is_negative_term(expr: sympy.Expr) -> bool:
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
        if all(is_negative_term(t) for t in terms):
            ops.neg += 1
        for term in terms:
            _count(term, ops, absorbed=True)
        return
    if expr.is_Mul:
        coeff, rest = expr.as_coeff_Mul()
        factors = sympy.Mul.make_args(rest)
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
        elif coeff != 1:  # a negative literal carries its sign: -0.263*x costs no negation
            numerator.append(abs(coeff))
        ops.mul += max(len(numerator) - 1, 0) + max(len(denominator) - 1, 0)
        ops.div += 1 if denominator else 0
        for factor in numerator + denominator:
            _count(factor, ops)
        return
    if expr.is_Pow:
        base, exponent = expr.args
        if exponent.is_Float and float(exponent) in (0.5, -0.5):  # printed as sqrt
            exponent = sympy.S.Half if float(exponent) > 0 else -sympy.S.Half
        if exponent.is_Number and exponent < 0:  # printed as 1.0/(base**-exponent)
            ops.div += 1
            _count(base ** (-exponent), ops)
            return
        if exponent == sympy.S.Half:
            ops.sqrt += 1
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


def operation_count(f: CountedFunction) -> OpCount:
    """Operations of ``f`` counted on its CSE'd temporaries and outputs (each computed once)."""
    ops = OpCount()
    for _, expr in f.temporaries:
        _count(expr, ops)
    for out in f.outputs:
        for expr in out.entries:
            _count(expr, ops)
    return ops


def expression_cost(expr: sympy.Expr) -> int:
    """All operations of one expression, summed (a sin or cos counts as one)."""
    ops = OpCount()
    _count(expr, ops)
    return ops.total
