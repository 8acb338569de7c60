"""One solver's track steps in C: a trajectory's start (``begin``, a lane's ``open``), a
step's start (predictor, stale kinematics) and its written result, the loop over the steps of one
trajectory (``follow``), and a pose target from a frame."""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_parts import PartsWriter
from fpik_codegen.codegen.backends.c_tracker.c_plan import copy_lines
from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.target import Target
from fpik_codegen.codegen.wrap import BODY, signature, wrap_words
from fpik_codegen.solver.newton import MOMENTUM_DECAY


class StepWriter(PartsWriter):
    """The start and end of one solver's track steps and the loop over them."""

    def begin(self) -> CFunctionText:
        n = self.n
        body = [*copy_lines("st->q", "q0", n), "st->k = 0;", "st->stale = 0;"]
        if self.newton is not None:
            body += [f"st->v[{j}] = {self.lit(0.0)};" for j in range(n)]
            if self.newton.plan.null_space:
                body += [f"st->m[{j}] = {self.lit(0.0)};" for j in range(n)]
                body += [f"st->avoided[{j}] = {self.lit(0.0)};" for j in range(n)]
        if self.turning is not None:
            body += ["st->turns = 0;", f"{self.prefix}_trig(st->q, st->sc);"]
        body += [
            f"{self.prefix}_kinematics(st{self.PA});",
            *self._finite("st->pos", self.dim, ["return 0;"]),
            f"st->err = {self.prefix}_residual(st, x);",
            f"return st->err <= {self.reference_bound()};",
        ]
        return CFunctionText(
            (
                "/* Start st at q0 (target x); 0 if the kinematics at q0 are not finite or the",
                " * error there is beyond the scale where squared errors overflow. */",
            ),
            tuple(
                signature(
                    self.args(
                        f"{self.state} *st",
                        f"const {self.real} q0[{n}]",
                        f"const {self.real} x[{self.dim}]",
                        "P",
                    ),
                    f"static int {self.prefix}_begin",
                )
            ),
            tuple(body),
        )

    def open(self) -> CFunctionText:
        real, n, dim = self.real, self.n, self.dim
        body = [
            "ln->active = 0;",
            "ln->valid = 0;",
            f"ln->limit = {self.lit(0.0)};",
            f"ln->status = {self.code('BAD_INPUT')};",
            f"if ({self.arm}_fp_finite(q0, {n}) && {self.arm}_fp_finite(x, steps * {dim})",
            f"    && {self.prefix}_begin(&ln->st, q0, x{self.PA})) {{",
            f"    const {real} e_ref = {self.arm}_fp_e_ref(steps, x, {dim}, ln->st.err);",
            f"    ln->limit = {self.arm}_fp_limit(e_ref);",
            f"    ln->valid = e_ref <= {self.reference_bound()};",
            "}",
            "return ln->valid;",
        ]
        return CFunctionText(
            (
                "/* Start a lane on trajectory x[steps] from q0 and set its divergence limit;",
                " * 0 (lane not valid) for non-finite input or an error beyond the overflow",
                " * scale. */",
            ),
            tuple(
                signature(
                    self.args(
                        f"{self.lane} *ln",
                        "size_t steps",
                        f"const {real} *x",
                        f"const {real} q0[{n}]",
                        "P",
                    ),
                    f"static int {self.prefix}_open",
                )
            ),
            tuple(body),
        )

    def start_step(self) -> CFunctionText:
        real, n = self.real, self.n
        size = 0 if self.turning is None else self.turning.plan.size
        if self.newton is not None:
            return self._newton_start_step()
        body = [
            "st->k = 0;",
            "if (cfg->predictor == 1 && k >= 2) {",
            f"    const {real} *last = q_traj + (k - 1) * {n};",
            f"    const {real} *before = q_traj + (k - 2) * {n};",
        ]
        if size:
            body += [
                f"    {real} q0[{n}];",
                f"    {real} sc0[{size}];",
                *("    " + line for line in copy_lines("q0", "st->q", n)),
                *("    " + line for line in copy_lines("sc0", "st->sc", size)),
            ]
        body += [f"    st->q[{j}] = {self.lit(2.0)} * last[{j}] - before[{j}];" for j in range(n)]
        if self.limits:
            body += ["    if (cfg->clamp) {", f"        {self.arm}_fp_clamp(st->q);", "    }"]
        if self.turning is not None:
            body.append("    /* the jump from the last result is turned like an iteration's */")
            body += self._trig_update("    ")
            body.append(f"    {self._count_turn()}")
        body += [
            "    st->stale = 1;",
            "}",
            "if (st->stale) {",
            f"    {self.prefix}_kinematics(st{self.PA});",
            "    st->stale = 0;",
            "}",
            f"st->err = {self.prefix}_residual(st, x);",
        ]
        return CFunctionText(
            (
                "/* Start track step k (target x): from the last result, or with the linear",
                " * predictor from 2 q[k-1] - q[k-2] (k >= 2; q_traj holds the results so far). */",
            ),
            tuple(
                signature(
                    self.args(
                        f"{self.state} *st",
                        "size_t k",
                        f"const {real} x[{self.dim}]",
                        f"const {real} *q_traj",
                        "P",
                        f"const {self.config} *cfg",
                    ),
                    f"{self.inline} void {self.prefix}_start_step",
                )
            ),
            tuple(body),
        )

    def _newton_start_step(self) -> CFunctionText:
        """Gauss-Newton: step k starts from the last result; the linear predictor's motion
        q[k-1] - q[k-2] (k >= 2) becomes the first iteration's damping target st->v."""
        real, n, zero = self.real, self.n, self.lit(0.0)
        assert self.newton is not None
        if self.newton.plan.null_space:
            forget = self.lit(1.0 - MOMENTUM_DECAY)
            predict = [
                f"    st->m[{j}] = last[{j}] - before[{j}] - st->avoided[{j}]"
                f" - {forget} * st->m[{j}];"
                for j in range(n)
            ] + [f"    st->v[{j}] = st->m[{j}];" for j in range(n)]
            reset = [f"    st->m[{j}] = {zero};" for j in range(n)]
            reset += [f"    st->v[{j}] = {zero};" for j in range(n)]
            after = [f"st->avoided[{j}] = {zero};" for j in range(n)]
        else:
            predict = [f"    st->v[{j}] = last[{j}] - before[{j}];" for j in range(n)]
            reset = [f"    st->v[{j}] = {zero};" for j in range(n)]
            after = []
        body = [
            "st->k = 0;",
            "if (cfg->predictor == 1 && k >= 2) {",
            f"    const {real} *last = q_traj + (k - 1) * {n};",
            f"    const {real} *before = q_traj + (k - 2) * {n};",
            *predict,
            "} else {",
            *reset,
            "}",
            *after,
            "if (st->stale) {",
            f"    {self.prefix}_kinematics(st{self.PA});",
            "    st->stale = 0;",
            "}",
            f"st->err = {self.prefix}_residual(st, x);",
        ]
        return CFunctionText(
            (
                "/* Start track step k (target x) from the last result; with the linear predictor",
                " * (k >= 2) the first iteration is damped towards the motion q[k-1] - q[k-2]. */",
            ),
            tuple(
                signature(
                    self.args(
                        f"{self.state} *st",
                        "size_t k",
                        f"const {real} x[{self.dim}]",
                        f"const {real} *q_traj",
                        "P",
                        f"const {self.config} *cfg",
                    ),
                    f"{self.inline} void {self.prefix}_start_step",
                )
            ),
            tuple(body),
        )

    def finish(self) -> CFunctionText:
        n = self.n
        limited = f"{self.arm}_fp_limited(st->q)" if self.limits else "0"
        body = [
            *(f"q_traj[k * {n} + {j}] = st->q[{j}];" for j in range(n)),
            "if (err != NULL) {",
            "    err[k] = st->err;",
            "}",
            *wrap_words(
                ["reports,", "k,", "st->k,", "st->err,", "status,", f"{limited});"],
                f"{self.arm}_fp_set_report(",
                "    ",
                " ",
                "",
                BODY,
            ),
        ]
        return CFunctionText(
            ("/* Write step k's result (joints, error, report with its stop `status`). */",),
            tuple(
                signature(
                    [
                        f"const {self.state} *st",
                        "size_t k",
                        f"{self.real} *q_traj",
                        f"{self.real} *err",
                        f"{self.report} *reports",
                        f"{self.status} status",
                    ],
                    f"{self.inline} void {self.prefix}_finish",
                )
            ),
            tuple(body),
        )

    def follow(self) -> CFunctionText:
        """One trajectory with its state in a local (registers), the lanes' steps otherwise. On a
        microcontroller (inlining left to the compiler) the state stays in the lane: one copy
        on the stack instead of two."""
        real, dim = self.real, self.dim
        local = self.target_kind is Target.HOST
        st = "&st" if local else "st"
        body = [
            f"{self.lane} lane;",
            f"{self.state} st;" if local else f"{self.state} *st;",
            f"{self.status} worst = {self.code('CONVERGED')};",
            "size_t k;",
            f"if (!{self.prefix}_open(&lane, steps, x_traj, q0{self.PA})) {{",
            f"    return {self.code('BAD_INPUT')};",
            "}",
            "st = lane.st;" if local else "st = &lane.st;",
            "for (k = 0; k < steps; ++k) {",
            f"    const {real} *x = x_traj + k * {dim};",
            f"    {self.status} stop = {self.code('CONVERGED')};",
            f"    {self.prefix}_start_step({st}, k, x, q_traj{self.PA}, cfg);",
            f"    while ({self.prefix}_iterate({st}, x, lane.limit{self.PA}, cfg, &stop)) {{",
            "    }",
            f"    {self.prefix}_finish({st}, k, q_traj, err, reports, stop);",
            "    if (stop > worst) {",
            "        worst = stop;",
            "    }",
            "}",
            "return worst;",
        ]
        return CFunctionText(
            (
                "/* Track one trajectory (inputs already checked except finiteness): the lanes'",
                " * steps on a state of its own, which the compiler keeps in registers. */",
            ),
            tuple(
                signature(
                    self.args(
                        "size_t steps",
                        f"const {real} *x_traj",
                        f"const {real} q0[{self.n}]",
                        f"{real} *q_traj",
                        f"{real} *err",
                        "P",
                        f"const {self.config} *cfg",
                        f"{self.report} *reports",
                    ),
                    f"static {self.status} {self.prefix}_follow",
                )
            ),
            tuple(body),
        )

    def target(self) -> CFunctionText:
        length = self.lit(float(self.solver.length or 0.0))
        body = []
        for i in range(3):
            body.append(f"x[{i}] = T[{4 * i + 3}];")
        for axis, base in ((0, 3), (1, 6)):
            for i in range(3):
                body.append(f"x[{base + i}] = T[{4 * i + 3}] + {length} * T[{4 * i + axis}];")
        return CFunctionText(
            (),
            tuple(
                signature(
                    [f"const {self.real} T[16]", f"{self.real} x[{self.macro}_DIM]"],
                    f"void {self.prefix}_target",
                )
            ),
            tuple(body),
        )
