"""The Gauss-Newton step of a generated C tracker (``method: gauss_newton``).

The C computes what :mod:`fpik_codegen.solver.newton` documents, in the same order of
operations: the weighted residual and the damping ``lambda^2 = lambda_0^2 + mu ||e_w||^2``; for a
task with a null space the joint-limit avoidance step s and ``x0 = v + s`` (v: the predicted
motion, which decays from step to step for such a task); else ``x0 = v``; then
``dq = x0 + CGLS_K(J_w, -(e_w + J_w x0), lambda^2)`` and the cap ``||dq|| <= max_step``.
Products with J_w are two loops over the stored (unweighted) Jacobian with the point weights
applied to the rows, so nothing larger than the Jacobian is stored and nothing is inverted or
factorised. Every loop has a fixed trip count (no early exit): the work of an iteration is
the same every time.

Per solver this emits ``<prefix>_jmul`` (J_w p), ``<prefix>_jtmul`` (J_w^T r), ``<prefix>_cgls``,
``<prefix>_avoid`` (null-space solvers) and ``<prefix>_gn_step``; the writer of the iteration
(:mod:`.c_solver`) calls ``<prefix>_gn_step`` where eq. 1 takes its step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.wrap import BODY, signature, wrap_words
from fpik_codegen.settings import GN_ERROR_DAMPING, GN_ZONE_FRACTION, GN_ZONE_MAX, GN_ZONE_MIN


@dataclass(frozen=True)
class NewtonPlan:
    """What the Gauss-Newton kernel of one solver is built from (all fixed at generation)."""

    prefix: str  #: ``<arm>_<solver>``
    inline: str  #: the storage class macro of the iteration's helpers
    real: str  #: the C scalar type
    state: str  #: the state struct's type name
    config: str  #: the config struct's type name
    n: int  #: joints
    dim: int  #: task rows
    cg_steps: int  #: K
    null_space: bool  #: the task leaves a null space (decaying prediction and avoidance)
    row_weights: tuple[float, ...]  #: one weight per task row
    limits: tuple[tuple[int, float, float], ...]  #: (joint, lower, upper), finite limits only
    literal: Callable[[float], str]  #: the printer's literal of a number
    sqrt: str  #: sqrt or sqrtf


def zone(lower: float, upper: float) -> float:
    """The avoidance zone of a joint with limits [lower, upper] (fpik_codegen.solver.newton)."""
    return min(max(GN_ZONE_FRACTION * (upper - lower), GN_ZONE_MIN), GN_ZONE_MAX)


class NewtonWriter:
    """The C functions of a Gauss-Newton solver's step."""

    def __init__(self, plan: NewtonPlan) -> None:
        self.plan = plan

    # -- small pieces ------------------------------------------------------------------------------
    def _lit(self, value: float) -> str:
        return self.plan.literal(value)

    def _weighted_rows(self) -> list[tuple[int, str]]:
        """(row, literal) of the rows whose weight is not 1."""
        return [(i, self._lit(w)) for i, w in enumerate(self.plan.row_weights) if w != 1.0]

    def _head(
        self, result: str, name: str, args: list[str], storage: str | None = None
    ) -> tuple[str, ...]:
        p = self.plan
        return tuple(signature(args, f"{storage or p.inline} {result} {p.prefix}_{name}"))

    # -- functions -------------------------------------------------------------------------------
    def functions(self) -> list[CFunctionText]:
        out = [self.jmul(), self.jtmul(), self.cgls()]
        if self.plan.null_space and self.plan.limits:
            out.append(self.avoid())
        out.append(self.step())
        return out

    def jmul(self) -> CFunctionText:
        p = self.plan
        real, n, dim = p.real, p.n, p.dim
        weighted = dict(self._weighted_rows())
        body: list[str] = []
        for i in range(dim):
            terms = [f"jac[{i * n + j}] * v[{j}]" for j in range(n)]
            if i in weighted:
                body += wrap_words(
                    terms, f"gn_t[{i}] = {weighted[i]} * ( ", "    + ", " + ", ";", BODY
                )
                body[-1] = body[-1][:-1] + ");"
            else:
                body += wrap_words(terms, f"gn_t[{i}] = ", "    + ", " + ", ";", BODY)
        return CFunctionText(
            ("/* t = J_w v: the Jacobian's rows times v, each row scaled by its weight. */",),
            self._head(
                "void",
                "jmul",
                [f"const {real} jac[{dim * n}]", f"const {real} v[{n}]", f"{real} gn_t[{dim}]"],
            ),
            tuple(body),
        )

    def jtmul(self) -> CFunctionText:
        p = self.plan
        real, n, dim = p.real, p.n, p.dim
        weighted = dict(self._weighted_rows())
        body = [
            f"const {real} rw{i} = r[{i}] * {weighted[i]};"
            if i in weighted
            else f"const {real} rw{i} = r[{i}];"
            for i in range(dim)
        ]
        for j in range(n):
            terms = [f"jac[{i * n + j}] * rw{i}" for i in range(dim)]
            body += wrap_words(terms, f"gn_s[{j}] = ", "    + ", " + ", ";", BODY)
        return CFunctionText(
            ("/* s = J_w^T r: the weighted rows of r through the Jacobian's columns. */",),
            self._head(
                "void",
                "jtmul",
                [f"const {real} jac[{dim * n}]", f"const {real} r[{dim}]", f"{real} gn_s[{n}]"],
            ),
            tuple(body),
        )

    def _sum(self, lhs: str, terms: list[str], indent: str = "") -> list[str]:
        return wrap_words(terms, f"{indent}{lhs} ", f"{indent}    + ", " + ", ";", BODY)

    def _dot_terms(self, a: str, b: str, count: int) -> list[str]:
        return [f"{a}[{i}] * {b}[{i}]" for i in range(count)]

    def cgls(self) -> CFunctionText:
        p = self.plan
        real, n, dim, zero = p.real, p.n, p.dim, self._lit(0.0)
        inner = "    "
        body = [
            f"{real} r[{dim}];",
            f"{real} gn_t[{dim}];",
            f"{real} gn_s[{n}];",
            f"{real} d[{n}];",
            f"{real} gn_gamma;",
            "int k;",
            *(f"r[{i}] = b[{i}];" for i in range(dim)),
            f"{p.prefix}_jtmul(jac, r, gn_s);",
            *(f"x[{j}] = {zero};" for j in range(n)),
            *(f"d[{j}] = gn_s[{j}];" for j in range(n)),
            *self._sum("gn_gamma =", self._dot_terms("gn_s", "gn_s", n)),
            "for (k = 0; k < steps; ++k) {",
            f"    {real} gn_tt;",
            f"    {real} gn_dd;",
            f"    {real} gn_curvature;",
            f"    {real} gn_alpha;",
            f"    {real} gn_gamma_next;",
            f"    {real} gn_beta;",
            f"    {p.prefix}_jmul(jac, d, gn_t);",
            *self._sum("gn_tt =", self._dot_terms("gn_t", "gn_t", dim), inner),
            *self._sum("gn_dd =", self._dot_terms("d", "d", n), inner),
            "    gn_curvature = gn_tt + gn_lam2 * gn_dd;",
            f"    gn_alpha = gn_curvature > {zero} ? gn_gamma / gn_curvature : {zero};",
            *(f"    x[{j}] += gn_alpha * d[{j}];" for j in range(n)),
            *(f"    r[{i}] -= gn_alpha * gn_t[{i}];" for i in range(dim)),
            f"    {p.prefix}_jtmul(jac, r, gn_s);",
            *(f"    gn_s[{j}] -= gn_lam2 * x[{j}];" for j in range(n)),
            *self._sum("gn_gamma_next =", self._dot_terms("gn_s", "gn_s", n), inner),
            f"    gn_beta = gn_gamma > {zero} ? gn_gamma_next / gn_gamma : {zero};",
            *(f"    d[{j}] = gn_s[{j}] + gn_beta * d[{j}];" for j in range(n)),
            "    gn_gamma = gn_gamma_next;",
            "}",
        ]
        return CFunctionText(
            (
                "/* x = argmin ||J_w x - b||^2 + lam2 ||x||^2 by `steps` conjugate-gradient steps",
                " * on the normal equations (CGLS) from x = 0: products with J_w and J_w^T only,",
                " * a fixed number of steps, a zero curvature or residual adds nothing. */",
            ),
            self._head(
                "void",
                "cgls",
                [
                    f"const {real} jac[{dim * n}]",
                    f"const {real} b[{dim}]",
                    f"{real} gn_lam2",
                    "int steps",
                    f"{real} x[{n}]",
                ],
            ),
            tuple(body),
        )

    def avoid(self) -> CFunctionText:
        p = self.plan
        real, zero, one = p.real, self._lit(0.0), self._lit(1.0)
        body = [f"{real} gn_near;", f"{real} gn_push;"]
        limited = {j for j, _, _ in p.limits}
        body += [f"gn_s[{j}] = {zero};" for j in range(p.n) if j not in limited]
        for j, lower, upper in p.limits:
            m = zone(lower, upper)
            body += [
                f"gn_near = {one} - (q[{j}] - {self._lit(lower)}) / {self._lit(m)};",
                f"gn_push = gn_near > {zero} ? gn_near * gn_near : {zero};",
                f"gn_near = {one} - ({self._lit(upper)} - q[{j}]) / {self._lit(m)};",
                f"gn_push -= gn_near > {zero} ? gn_near * gn_near : {zero};",
                f"gn_s[{j}] = (gn_weight * {self._lit(m)}) * gn_push;",
            ]
        return CFunctionText(
            (
                "/* The joint-limit avoidance step s [rad]: within a joint's zone of a limit it",
                " * pushes away, (weight m) ((1 - (q - lo)/m)^2 - (1 - (hi - q)/m)^2), else 0. */",
            ),
            self._head(
                "void",
                "avoid",
                [f"const {real} q[{p.n}]", f"{real} gn_weight", f"{real} gn_s[{p.n}]"],
            ),
            tuple(body),
        )

    def step(self) -> CFunctionText:
        p = self.plan
        real, n, dim, zero = p.real, p.n, p.dim, self._lit(0.0)
        body = [f"{real} e[{dim}];", f"{real} b[{dim}];", f"{real} x0[{n}];"]
        if p.null_space:
            body.append(f"{real} gn_s[{n}];")
        body += [f"{real} gn_lam2;", f"{real} norm;", "int i;", "int gn_j;"]
        weighted = dict(self._weighted_rows())
        body += [
            f"e[{i}] = st->r[{i}] * {weighted[i]};" if i in weighted else f"e[{i}] = st->r[{i}];"
            for i in range(dim)
        ]
        body += self._sum("gn_lam2 =", self._dot_terms("e", "e", dim))
        error = "gn_lam2" if GN_ERROR_DAMPING == 1.0 else f"{self._lit(GN_ERROR_DAMPING)} * gn_lam2"
        body.append(f"gn_lam2 = cfg->damping * cfg->damping + {error};")
        if p.null_space:
            if p.limits:
                body.append(f"{p.prefix}_avoid(st->q, cfg->avoid, gn_s);")
            else:
                body += [f"for (gn_j = 0; gn_j < {n}; ++gn_j) {{", f"    gn_s[gn_j] = {zero};", "}"]
            body += [
                "/* x0 = v + s: the (decaying) predicted motion and the limit avoidance */",
                f"for (gn_j = 0; gn_j < {n}; ++gn_j) {{",
                "    x0[gn_j] = st->v[gn_j] + gn_s[gn_j];",
                "    st->avoided[gn_j] += gn_s[gn_j];",
                "}",
            ]
        else:
            body += [f"for (gn_j = 0; gn_j < {n}; ++gn_j) {{", "    x0[gn_j] = st->v[gn_j];", "}"]
        body += [
            "/* dq = x0 + argmin ||J_w d + e_w + J_w x0||^2 + lam2 ||d||^2 */",
            f"{p.prefix}_jmul(st->jac, x0, b);",
            f"for (i = 0; i < {dim}; ++i) {{",
            "    b[i] = -(e[i] + b[i]);",
            "}",
            f"{p.prefix}_cgls(st->jac, b, gn_lam2, {p.cg_steps}, gn_dq);",
            f"for (gn_j = 0; gn_j < {n}; ++gn_j) {{",
            "    gn_dq[gn_j] = x0[gn_j] + gn_dq[gn_j];",
            "}",
            *self._sum("norm =", self._dot_terms("gn_dq", "gn_dq", n)),
            f"norm = {p.sqrt}(norm);",
            "if (norm > cfg->max_step) {",
            f"    const {real} scale = cfg->max_step / norm;",
            f"    for (gn_j = 0; gn_j < {n}; ++gn_j) {{",
            "        gn_dq[gn_j] = gn_dq[gn_j] * scale;",
            "    }",
            "}",
        ]
        return CFunctionText(
            (
                "/* The Gauss-Newton step dq [rad] at the accepted iterate: the damped linearised",
                " * problem, solved by conjugate gradients, its length capped at cfg->max_step",
                " * (one copy, called by every copy of the iteration: its work dwarfs a call). */",
            ),
            self._head(
                "void",
                "gn_step",
                [
                    f"{'' if p.null_space else 'const '}{p.state} *st",
                    f"const {p.config} *cfg",
                    f"{real} gn_dq[{n}]",
                ],
                "static",
            ),
            tuple(body),
        )

    # -- what the header states ------------------------------------------------------------------
    def operations(self) -> tuple[int, int, int, int]:
        """mul, add, div, sqrt of one step, counted from the emitted arithmetic (the compiler
        may fold a few)."""
        p = self.plan
        n, dim, k = p.n, p.dim, p.cg_steps
        weighted = len(self._weighted_rows())

        def dot(count: int) -> tuple[int, int]:
            return count, count

        def jmul() -> tuple[int, int]:
            return dim * n + weighted, dim * n

        def jtmul() -> tuple[int, int]:
            return dim * n + weighted, dim * n

        def cgls(steps: int) -> tuple[int, int, int]:
            mul, add = jtmul()
            mul, add = mul + dot(n)[0], add + dot(n)[1]
            per_mul = jmul()[0] + dot(dim)[0] + dot(n)[0] + 1 + n + dim + jtmul()[0] + n
            per_mul += dot(n)[0] + n
            per_add = jmul()[1] + dot(dim)[1] + dot(n)[1] + 1 + n + dim + jtmul()[1] + n
            per_add += dot(n)[1] + n
            return mul + steps * per_mul, add + steps * per_add, 2 * steps

        mul, add, div = weighted, 0, 0
        mul, add = mul + dim + 1, add + dim + 1  # lam2
        if p.null_space:
            if p.limits:
                mul += 3 * len(p.limits)
                add += 5 * len(p.limits)
                div += 2 * len(p.limits)
            add += 2 * n
        m1, a1 = jmul()
        m2, a2, d2 = cgls(k)
        mul, add, div = mul + m1 + m2, add + a1 + a2 + dim + n, div + d2
        mul, add = mul + n + n, add + n
        return mul, add, div + 1, 1

    def cost(self) -> str:
        mul, add, div, sqrt = self.operations()
        p = self.plan
        what = "the limit avoidance, " if p.null_space and p.limits else ""
        return (
            f"the Gauss-Newton step ({what}{p.cg_steps} CGLS steps): about {mul} mul, {add} add,"
            f" {div} div, {sqrt} sqrt"
        )

    def checks(self) -> list[str]:
        """The config fields a Gauss-Newton solver reads, as C conditions on cfg."""
        zero = self._lit(0.0)
        return [
            "isfinite(cfg->damping)",
            f"cfg->damping >= {zero}",
            "isfinite(cfg->max_step)",
            f"cfg->max_step > {zero}",
            "isfinite(cfg->avoid)",
            f"cfg->avoid >= {zero}",
        ]

    def ok_expression(self, cfg: str) -> list[str]:
        return [c.replace("cfg->", f"{cfg}->") for c in self.checks()]


def wrapped_checks(conditions: list[str]) -> list[str]:
    """``return a && b ...;`` wrapped to the body width."""
    return wrap_words(conditions, "return ", "    && ", " && ", ";", BODY)
