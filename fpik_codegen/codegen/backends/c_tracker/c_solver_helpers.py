"""The values of the arm's tracker runtime (``templates/c/runtime.c.jinja``), emitted once per
arm and shared by every solver: the input checks, the restart seeds over the joint box, the
projection onto the joint limits, and the literals of the divergence limit."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from fpik_codegen.codegen.emitters.c_kinematics import CNames
from fpik_codegen.codegen.wrap import BODY, wrap_expression, wrap_words
from fpik_codegen.settings import DIVERGENCE_FLOOR, DIVERGENCE_RATIO
from fpik_codegen.solver.seeds import primes

Literal = Callable[[float], str]


def runtime_context(
    names: CNames,
    literal: Literal,
    sqrt: str,
    parameters: tuple[str, ...],
    limits: tuple[tuple[int, float, float], ...],
    n: int,
) -> dict[str, Any]:
    """The runtime template's variables: ``parameters`` the arm's parameter names (checked
    finite), ``limits`` its limited joints (index, lower, upper)."""
    arm = names.arm
    ok = [
        "isfinite(cfg->A)",
        "isfinite(cfg->D)",
        "isfinite(cfg->tol)",
        f"cfg->tol >= {literal(0.0)}",
        "cfg->max_iter >= 0",
        "(cfg->predictor == 0 || cfg->predictor == 1)",
        "(cfg->clamp == 0 || cfg->clamp == 1)",
    ]
    checks: list[str] = []
    if parameters:
        finite = [f"isfinite(p->{name})" for name in parameters]
        checks += ["if (p != NULL) {"]
        checks += wrap_words(finite, "    if (!(", "        && ", " && ", ")) {", BODY)
        checks += ["        return 0;", "    }", "}"]
    checks += wrap_words(ok, "return ", "    && ", " && ", ";", BODY)
    box = {j: (lo, hi) for j, lo, hi in limits}
    bases = primes(n)
    seed: list[str] = []
    for j in range(n):
        lo, hi = box.get(j, (-math.pi, math.pi))
        seed += wrap_expression(
            f"q[{j}] =",
            f"{literal(lo)} + {literal(hi - lo)} * {arm}_fp_halton(gn_index, {bases[j]})",
        )
    clamp: list[str] = []
    for j, lo, hi in limits:
        clamp += [
            f"if (q[{j}] < {literal(lo)}) {{",
            f"    q[{j}] = {literal(lo)};",
            f"}} else if (q[{j}] > {literal(hi)}) {{",
            f"    q[{j}] = {literal(hi)};",
            "}",
        ]
    tests = [f"q[{j}] <= {literal(lo)} || q[{j}] >= {literal(hi)}" for j, lo, hi in limits]
    return {
        "P": f", const {names.params} *p" if parameters else "",
        "PA": ", p" if parameters else "",
        "input_checks": checks,
        "zero": literal(0.0),
        "one": literal(1.0),
        "sqrt": sqrt,
        "n": n,
        "seed": seed,
        "clamp": clamp,
        "limited": wrap_words(tests, "return ", "    || ", " || ", ";", BODY) if limits else [],
        "ratio_literal": literal(DIVERGENCE_RATIO),
        "floor_literal": literal(DIVERGENCE_FLOOR),
    }
