"""One solver's iteration in C: eq. 1 through F (or the Gauss-Newton step) from the accepted
iterate to a candidate, the projection onto the limits, the turn of sin/cos, and the candidate's
acceptance or rejection."""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_parts import PartsWriter
from fpik_codegen.codegen.backends.c_tracker.c_plan import copy_lines
from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.wrap import BODY, signature, wrap_words


class IterationWriter(PartsWriter):
    """``<prefix>_iterate``: one iteration of one solver, in place."""

    def _step_lines(self, real: str, n: int, m: str, d_size: int, sqrt: str) -> list[str]:
        """The iteration's step from the accepted iterate (q0: its copy) to the candidate st->q:
        eq. 1 through F, or the Gauss-Newton step (the predicted motion used once)."""
        if self.newton is not None:
            return [
                f"{self.prefix}_gn_step(st, cfg, d);",
                *copy_lines("q0", "st->q", n),
                *(f"st->q[{j}] = q0[{j}] + d[{j}];" for j in range(n)),
                *(f"st->v[{j}] = {self.lit(0.0)};" for j in range(n)),
            ]
        return [
            f"{self.prefix}_direction(st, d);",
            *copy_lines("q0", "st->q", n),
            f"#ifdef {m}_FP_LITERAL_F",
            "{",
            "    /* [F(A n + xi*) - xi*] / n with F(xi) = xi/2 + D, evaluated as written */",
            *wrap_words(
                [f"d[{j}] * d[{j}]" for j in range(d_size)],
                f"    const {real} norm = {sqrt}(",
                "        + ",
                " + ",
                ");",
                BODY,
            ),
            f"    {real} scale = {self.lit(0.0)};",
            f"    if (norm > {self.lit(0.0)}) {{",
            f"        const {real} xi_star = {self.lit(2.0)} * cfg->D;",
            f"        const {real} length = ((cfg->A * norm + xi_star) * {self.lit(0.5)} + cfg->D)"
            " - xi_star;",
            "        scale = length / norm;",
            "    }",
            *(f"    st->q[{j}] = q0[{j}] + scale * d[{j}];" for j in range(n)),
            "}",
            "#else",
            "{",
            "    /* F(A n + xi*) - xi* = A n / 2 exactly for F(xi) = xi/2 + D: step (A/2) d */",
            f"    const {real} half_a = cfg->A * {self.lit(0.5)};",
            *(f"    st->q[{j}] = q0[{j}] + half_a * d[{j}];" for j in range(n)),
            "}",
            "#endif",
        ]

    def iterate(self) -> CFunctionText:
        real, n, m = self.real, self.n, self.names.macro
        d_size = self.dim if self.plain else n
        size = 0 if self.turning is None else self.turning.plan.size
        sqrt = self.printer.function("sqrt")
        body = [f"{real} d[{d_size}];", f"{real} q0[{n}];"]
        if size:
            body.append(f"{real} sc0[{size}];")
        body += [
            f"{real} err;",
            "if (st->err <= cfg->tol) {",
            f"    *stop = {self.code('CONVERGED')};",
            "    return 0;",
            "}",
            "if (st->k >= cfg->max_iter) {",
            f"    *stop = {self.code('MAX_ITER')};",
            "    return 0;",
            "}",
            *self._step_lines(real, n, m, d_size, sqrt),
        ]
        if self.limits:
            body += ["if (cfg->clamp) {", f"    {self.arm}_fp_clamp(st->q);", "}"]
        body += [
            *self._finite(
                "st->q",
                n,
                [*copy_lines("st->q", "q0", n), f"*stop = {self.code('DIVERGED')};", "return 0;"],
            ),
            *copy_lines("sc0", "st->sc", size),
            *self._trig_update(),
            f"{self.prefix}_kinematics(st{self.PA});",
            f"err = {self.prefix}_residual(st, x);",
            "if (!(err <= limit)) {",
            "    /* drop the candidate: the accepted joints and sin/cos; their kinematics are",
            "     * recomputed, bit for bit, before they are used again (start_step) */",
            *("    " + line for line in copy_lines("st->q", "q0", n)),
            *("    " + line for line in copy_lines("st->sc", "sc0", size)),
            "    st->stale = 1;",
            f"    *stop = {self.code('DIVERGED')};",
            "    return 0;",
            "}",
            "st->err = err;",
            "st->k += 1;",
        ]
        if self.turning is not None:
            body.append(self._count_turn())
        body.append("return 1;")
        if self.plain and self.dim != n:
            raise ValueError("the plain variant needs a square task")
        return CFunctionText(
            (
                "/* One iteration from st (target x), in place; 1 to go on, or 0 with its stop",
                " * (CONVERGED, MAX_ITER, DIVERGED). A diverged candidate is dropped: st keeps",
                " * the accepted iterate. */",
            ),
            tuple(
                signature(
                    self.args(
                        f"{self.state} *st",
                        f"const {real} x[{self.dim}]",
                        f"{real} limit",
                        "P",
                        f"const {self.config} *cfg",
                        f"{self.status} *stop",
                    ),
                    f"{self.inline} int {self.prefix}_iterate",
                )
            ),
            tuple(body),
        )
