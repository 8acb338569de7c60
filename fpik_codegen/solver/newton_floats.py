"""The Gauss-Newton step of :mod:`.newton` for one problem, on Python floats.

A tracking step of the Python solver takes one iteration on a Jacobian of at most a few dozen
entries; NumPy spends about a microsecond per call on arrays that small, and CGLS makes some
ten calls per conjugate-gradient step. This module computes the same step as
:func:`~fpik_codegen.solver.newton.gauss_newton_step` with lists of floats: the same formulas
in the order of operations of the generated C (each product with J_w a left-to-right sum of
the row's or column's terms), no matrix formed, factorised or inverted. It agrees with the NumPy
step to rounding (NumPy's sums may group terms differently).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from operator import mul

from fpik_codegen.settings import GN_ERROR_DAMPING
from fpik_codegen.solver.newton import GaussNewtonSettings, avoidance_step_one

Vector = list[float]
Rows = Sequence[Sequence[float]]


def dot(a: Sequence[float], b: Sequence[float]) -> float:
    """``a . b``, summed left to right."""
    return float(sum(map(mul, a, b)))


def cgls(rows: Rows, columns: Rows, rhs: Vector, lam2: float, steps: int) -> Vector:
    """:func:`~fpik_codegen.solver.newton.cgls` on floats: ``steps`` CGLS steps from 0 on
    ``min ||J x - b||^2 + lam2 ||x||^2``, with J given by its ``rows`` and its ``columns``.
    (The dot products are written out, ``sum(map(mul, a, b))``: a call of :func:`dot` per
    product would cost a third of the time.)"""
    r = rhs
    s = [sum(map(mul, column, r)) for column in columns]
    x = [0.0] * len(columns)
    p = s
    gamma = sum(map(mul, s, s))
    for _ in range(steps):
        t = [sum(map(mul, row, p)) for row in rows]
        curvature = sum(map(mul, t, t)) + lam2 * sum(map(mul, p, p))
        alpha = gamma / curvature if curvature > 0.0 else 0.0
        x = [xj + alpha * pj for xj, pj in zip(x, p, strict=True)]
        r = [ri - alpha * ti for ri, ti in zip(r, t, strict=True)]
        s = [sum(map(mul, column, r)) - lam2 * xj for column, xj in zip(columns, x, strict=True)]
        gamma_next = sum(map(mul, s, s))
        beta = gamma_next / gamma if gamma > 0.0 else 0.0
        p = [sj + beta * pj for sj, pj in zip(s, p, strict=True)]
        gamma = gamma_next
    return x


def gauss_newton_step(
    residual_w: Vector,
    rows: Rows,
    q: Vector,
    momentum: Vector | None,
    settings: GaussNewtonSettings,
    box: tuple[Vector, Vector, Vector] | None,
) -> tuple[Vector, Vector | None]:
    """:func:`~fpik_codegen.solver.newton.gauss_newton_step` of one problem: the increment dq
    [rad] and the avoidance step it contains (None where the avoidance does not act).

    ``rows``: the weighted Jacobian J_w by rows; ``box``: the joints' lower and upper limits and
    the avoidance zones, or None when the kinematics has no limits.
    """
    lam2 = settings.damping * settings.damping + GN_ERROR_DAMPING * dot(residual_w, residual_w)
    s: Vector | None = None
    if settings.null_space and settings.limit_avoidance > 0.0 and box is not None:
        s = avoidance_step_one(q, box[0], box[1], box[2], settings.limit_avoidance)
    if momentum is None:
        start = s
    else:
        start = momentum if s is None else [v + a for v, a in zip(momentum, s, strict=True)]
    columns = list(zip(*rows, strict=True))
    if start is None:
        rhs = [-e for e in residual_w]
        dq = cgls(rows, columns, rhs, lam2, settings.cg_steps)
    else:
        rhs = [-(e + dot(row, start)) for e, row in zip(residual_w, rows, strict=True)]
        delta = cgls(rows, columns, rhs, lam2, settings.cg_steps)
        dq = [a + b for a, b in zip(start, delta, strict=True)]
    norm = math.sqrt(dot(dq, dq))
    if norm > settings.max_step:
        scale = settings.max_step / max(norm, 1e-300)
        dq = [value * scale for value in dq]
    return dq, s
