"""Deformation functions F for the fixed-point iteration (eq. 1 of Faitli & Tar).

Eq. 1 moves the joints by ``[F(A ||d|| + xi*) - xi*] d / ||d||`` where ``xi*`` is an attractive
fixed point of F (``F(xi*) = xi*``, ``|F'(xi*)| < 1``). For small ||d|| the step is
``A F'(xi*) d``: only the product ``A F'(xi*)`` matters, and the solver's *effective gain* is
``-A F'(xi*)``. ``xi`` is dimensionless in the paper; in the solver ``A ||d||`` is added to it, so
with the transposed variant ``F(A ||d|| + xi*) - xi*`` is the step length in joint units [rad].

Presets:

- :func:`linear` -- the paper's ``F(xi) = xi/2 + D``: fixed point ``xi* = 2 D``, slope 1/2, and
  ``F(A n + xi*) - xi* = A n / 2`` exactly, so D has no effect on the iterates (only on rounding).
- :func:`saturating` -- ``F(xi) = D + s tanh((xi - D) / (2 s))``: fixed point ``xi* = D``, slope
  1/2 (the same small-error behaviour as :func:`linear`), but no step is longer than ``s``
  [rad] (up to the rounding of adding and removing xi*), whatever the error.
- :func:`deformation` -- any callable: its fixed point is found by iterating F from ``xi0`` and
  must be attractive (checked with a central difference), else ``ValueError``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from fpik_codegen.settings import PAPER_D
from fpik_codegen.solver.checks import finite_number, real_array, real_number

FloatArray = NDArray[np.float64]
#: A deformation function: maps an array of xi values elementwise to F(xi).
DeformFunction = Callable[[FloatArray], FloatArray]

#: Relative tolerance of the fixed-point search: stop once |F(xi) - xi| <= tol (1 + |xi|).
FIXED_POINT_TOL = 1e-13


class DeformKind(Enum):
    """Which family F belongs to; LINEAR and SATURATING are fully described by ``parameters``."""

    LINEAR = "linear"
    SATURATING = "saturating"
    CUSTOM = "custom"


@dataclass(frozen=True)
class Deformation:
    """A deformation F with its attractive fixed point.

    Attributes:
        kind: the family of F.
        function: F itself, applied elementwise to a float array of any shape.
        xi_star: the fixed point, ``F(xi_star) == xi_star``.
        slope: ``F'(xi_star)``, with ``0 < |slope| < 1``.
        parameters: the preset's parameters as (name, value) pairs, e.g. (("D", 0.3),).
    """

    kind: DeformKind
    function: DeformFunction
    xi_star: float
    slope: float
    parameters: tuple[tuple[str, float], ...] = ()

    def __call__(self, xi: FloatArray) -> FloatArray:
        """F(xi), elementwise."""
        return self.function(np.asarray(xi, dtype=np.float64))

    def step_lengths(self, A: float, norms: FloatArray | float) -> FloatArray:  # noqa: N803
        """``F(A n + xi*) - xi*`` for each n in ``norms`` (any shape, or one float): the signed
        step lengths."""
        return self.function(A * norms + self.xi_star) - self.xi_star  # type: ignore[arg-type]

    def describe(self) -> str:
        args = ", ".join(f"{name}={value:g}" for name, value in self.parameters)
        return f"{self.kind.value}({args})"


def linear(D: float = PAPER_D) -> Deformation:  # noqa: N803
    """The paper's ``F(xi) = xi/2 + D`` (Table 1: D = 0.3); fixed point ``2 D``, slope 1/2."""
    d = finite_number(D, "D")

    def function(xi: FloatArray) -> FloatArray:
        return xi * 0.5 + d

    return Deformation(DeformKind.LINEAR, function, 2.0 * d, 0.5, (("D", d),))


def saturating(max_step: float = 0.1, D: float = PAPER_D) -> Deformation:  # noqa: N803
    """``F(xi) = D + s tanh((xi - D) / (2 s))`` with ``s = max_step``: fixed point D, slope 1/2.

    Behaves like :func:`linear` for small errors (step ``A n / 2``) but ``|F(xi) - xi*| < s``, so
    no step of the solver is longer than ``max_step`` [rad] (plus rounding, ~1e-16) however large
    the error.
    """
    s = finite_number(max_step, "max_step")
    if s <= 0.0:
        raise ValueError(f"max_step must be > 0 (the largest step length, rad), got {max_step!r}")
    d = finite_number(D, "D")

    def function(xi: FloatArray) -> FloatArray:
        return d + s * np.tanh((xi - d) / (2.0 * s))

    return Deformation(DeformKind.SATURATING, function, d, 0.5, (("max_step", s), ("D", d)))


def _vectorized(F: Callable[..., object]) -> DeformFunction:  # noqa: N803
    """F itself if it maps float arrays elementwise, else an elementwise wrapper around it.

    Either way every value F returns is checked: real numbers of the shape of xi, else a
    ValueError naming F (not a bare TypeError from inside the solver)."""
    label = f"deform {getattr(F, '__name__', type(F).__name__)!r}"
    probe = np.array([0.0, 1.0])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = np.asarray(F(probe))
        elementwise = out.shape == probe.shape
    except (TypeError, ValueError, ArithmeticError):
        elementwise = False
    if elementwise:

        def function(xi: FloatArray) -> FloatArray:
            value = real_array(F(xi), f"the value of {label}")
            if value.shape != np.shape(xi):
                raise ValueError(
                    f"{label} returned shape {value.shape} for xi of shape {np.shape(xi)}; "
                    "F must map xi elementwise"
                )
            return value

        return function

    def scalar(v: float) -> float:
        return real_number(F(float(v)), f"the value of {label} at xi={float(v):g}")

    elementwise_scalar = np.vectorize(scalar, otypes=[np.float64])
    return lambda xi: np.asarray(elementwise_scalar(xi), dtype=np.float64)


def find_fixed_point(F: DeformFunction, xi0: float = 0.0, max_iter: int = 10_000) -> float:  # noqa: N803
    """Iterate ``xi <- F(xi)`` from ``xi0`` until ``|F(xi) - xi| <= FIXED_POINT_TOL (1 + |xi|)``.

    Raises ValueError if the iteration produces a non-finite value or does not settle.
    """
    xi = finite_number(xi0, "xi0")
    for _ in range(max_iter):
        with np.errstate(over="ignore", invalid="ignore"):
            nxt = float(F(np.array([xi]))[0])
        if not math.isfinite(nxt):
            raise ValueError(
                f"F has no attractive fixed point reachable from xi0={xi0!r}: "
                f"iterating F gave {nxt}"
            )
        if abs(nxt - xi) <= FIXED_POINT_TOL * (1.0 + abs(xi)):
            return nxt
        xi = nxt
    raise ValueError(
        f"F has no attractive fixed point reachable from xi0={xi0!r}: xi <- F(xi) did not settle "
        f"in {max_iter} iterations (last xi = {xi:g})"
    )


def deformation(F: Callable[..., object], xi0: float = 0.0) -> Deformation:  # noqa: N803
    """Wrap any callable F: find its fixed point from ``xi0`` and check it is attractive.

    F may map arrays elementwise or take one float. Raises ValueError if F is not callable, the
    iteration does not settle, or ``|F'(xi*)|`` (central difference) is not in (0, 1).
    """
    if isinstance(F, Deformation):
        return F
    if not callable(F):
        raise ValueError(
            f"deform must be a Deformation or a callable F(xi), got {type(F).__name__}"
        )
    function = _vectorized(F)
    xi_star = find_fixed_point(function, xi0)
    h = 1e-6 * (1.0 + abs(xi_star))
    ends = function(np.array([xi_star - h, xi_star + h]))
    slope = float(ends[1] - ends[0]) / (2.0 * h)
    if not math.isfinite(slope) or abs(slope) >= 1.0:
        raise ValueError(
            f"F's fixed point xi* = {xi_star:g} is not attractive: |F'(xi*)| = {abs(slope):g}, "
            "expected < 1"
        )
    if abs(slope) < 1e-12:
        raise ValueError(
            f"F'(xi*) = {slope:g} at the fixed point xi* = {xi_star:g}: every step would be zero"
        )
    return Deformation(DeformKind.CUSTOM, function, xi_star, slope)
