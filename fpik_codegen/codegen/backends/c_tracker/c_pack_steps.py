"""The steps of a pack (:mod:`.c_pack`): its stops, its iteration on vectors, loading lanes,
the start of a track step and the run over a trajectory's steps."""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_pack_layout import PackLayout
from fpik_codegen.codegen.backends.c_tracker.c_plan import copy_lines
from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.backends.c_tracker.c_turn import REFRESH
from fpik_codegen.codegen.wrap import BODY, comment_lines, signature, wrap_words


class PackSteps(PackLayout):
    """The pack's stops, iteration, load, step start and run."""

    def _stop(self, lanes: str, code: str) -> list[str]:
        """Stop the lanes of ``lanes`` with ``code`` at the step's iteration count."""
        return [f"{self.prefix}_pack_stop(pk, {lanes}, {self.p.code(code)});"]

    def _count_turns(self, lanes: str, indent: str = "") -> list[str]:
        """One more update of sc where ``lanes`` is set (back to 0 after the REFRESH-th), at
        ``indent``."""
        blend, turns = f"{self.arm}_fp_blend", "pk->turns"
        text = (
            f"{turns} = {blend}({lanes}, {blend}({self._refresh()},"
            f" {self.arm}_fp_splat({self.p.literal(0.0)}), {turns} + {self.p.literal(1.0)}),"
            f" {turns});"
        )
        return wrap_words(text.split(" "), indent, indent + "        ", " ", "", BODY)

    def _refresh(self) -> str:
        return f"pk->turns == {self.p.literal(REFRESH - 1)}"

    def stop(self) -> CFunctionText:
        return CFunctionText(
            ("/* The lanes of m stop with `status` after pk->it iterations. */",),
            tuple(
                signature(
                    [f"{self.pack} *pk", f"{self.mask} m", f"{self.p.status} status"],
                    f"{self.macro}_FP_INLINE void {self.prefix}_pack_stop",
                )
            ),
            (
                "int l;",
                f"if (!{self.arm}_fp_any(m)) {{",
                "    return;",
                "}",
                *self._lanes(
                    ["if (m[l]) {", "    pk->status[l] = status;", "    pk->k[l] = pk->it;", "}"]
                ),
            ),
        )

    def iterate(self) -> CFunctionText:
        w, vec, mask, n, size = self.p, self.vec, self.mask, self.n, self.size
        zero = w.literal(0.0)
        any_ = f"{self.arm}_fp_any"
        body = [
            f"{vec} d[{self.d_size}];",
            f"{vec} q0[{n}];",
            f"{vec} sc0[{size}];",
            f"{vec} err;",
            f"const {mask} converged = pk->live & (pk->err <= cfg->tol);",
            f"{mask} go = pk->live & ~converged;",
            f"{mask} failed;",
            f"{mask} accepted;",
            *self._stop("converged", "CONVERGED"),
            "if (pk->it >= cfg->max_iter) {",
            *("    " + line for line in self._stop("go", "MAX_ITER")),
            f"    go = ({mask}){{0}};",
            "}",
            "pk->live = go;",
            f"if (!{any_}(go)) {{",
            "    return 0;",
            "}",
            f"{self.prefix}_vdirection(pk, d);",
            *copy_lines("q0", "pk->q", n),
            "{",
            f"    const {w.real} half_a = cfg->A * {w.literal(0.5)};",
            *(f"    pk->q[{j}] = q0[{j}] + half_a * d[{j}];" for j in range(n)),
            "}",
        ]
        if w.limits:
            body += ["if (cfg->clamp) {", f"    {self.prefix}_vclamp(pk->q);", "}"]
        body += wrap_words(
            [f"(pk->q[{j}] - pk->q[{j}] == {zero})" for j in range(n)],
            "failed = go & ~(",
            "    & ",
            " & ",
            ");",
            BODY,
        )
        body += [
            *self._stop("failed", "DIVERGED"),
            "go &= ~failed;",
            *copy_lines("sc0", "pk->sc", size),
            f"{self.prefix}_vturn(q0, pk->q, sc0, pk->sc, go, {self._refresh()});",
            *self._task_call(),
            f"err = {self.prefix}_vresidual(pk->pos, x, pk->r);",
            "accepted = go & (err <= pk->limit);",
            "failed = go & ~accepted;",
            *self._select("pk->q", n, "accepted", "q0"),
            *self._select("pk->sc", size, "accepted", "sc0"),
            f"pk->err = {self.arm}_fp_blend(accepted, err, pk->err);",
            *self._stop("failed", "DIVERGED"),
            *self._count_turns("accepted"),
            "pk->live = accepted;",
            "pk->it += 1;",
            f"if ({any_}(pk->valid & ~accepted)) {{",
            "    /* their kinematics are the candidate's: recomputed by the next start */",
            "    pk->stale = 1;",
            "}",
            f"return {any_}(accepted);",
        ]
        return CFunctionText(
            tuple(
                comment_lines(
                    (
                        f"One iteration of every live lane of pk (targets x), lane by lane the"
                        f" operations of {self.prefix}_iterate; 1 while a lane goes on.",
                    )
                )
            ),
            tuple(
                signature(
                    w.args(
                        f"{self.pack} *pk",
                        f"const {vec} x[{self.dim}]",
                        "P",
                        f"const {w.config} *cfg",
                    ),
                    f"{self.macro}_FP_INLINE int {self.prefix}_pack_iterate",
                )
            ),
            tuple(body),
        )

    def _task_call(self) -> list[str]:
        jac = [] if self.p.plain else ["pk->jac"]
        return signature(
            ["pk->q", "pk->sc" + self.p.pa, "pk->pos", *jac], f"{self.prefix}_vtask", ";"
        )

    def load(self) -> CFunctionText:
        w, n, size, dim = self.p, self.n, self.size, self.dim
        zero = w.literal(0.0)
        arrays = [("q", n), ("sc", size), ("pos", dim)]
        if not w.plain:
            arrays.append(("jac", dim * n))
        arrays.append(("r", dim))
        copy, clear = [], []
        for name, count in arrays:
            copy += [
                f"for (i = 0; i < {count}; ++i) {{",
                f"    pk->{name}[i][l] = ln->st.{name}[i];",
                "}",
            ]
            clear += [f"for (i = 0; i < {count}; ++i) {{", f"    pk->{name}[i][l] = {zero};", "}"]
        copy += [
            "pk->err[l] = ln->st.err;",
            "pk->limit[l] = ln->limit;",
            f"pk->turns[l] = ({w.real})ln->st.turns;",
            "pk->valid[l] = -1;",
        ]
        clear += [
            f"pk->err[l] = {zero};",
            f"pk->limit[l] = {zero};",
            f"pk->turns[l] = {zero};",
            "pk->valid[l] = 0;",
        ]
        body = [
            "int i;",
            "pk->k[l] = 0;",
            f"pk->status[l] = {w.code('BAD_INPUT')}; /* an opened lane's, until its first stop */",
            "pk->live[l] = 0;",
            "if (ln != NULL && ln->valid) {",
            *("    " + line for line in copy),
            "} else {",
            *("    " + line for line in clear),
            "}",
        ]
        return CFunctionText(
            ("/* Lane l of pk from an opened lane (NULL or not valid: zeros, not valid). */",),
            tuple(
                signature(
                    [f"{self.pack} *pk", "int l", f"const {w.lane} *ln"],
                    f"static void {self.prefix}_pack_load",
                )
            ),
            tuple(body),
        )

    def start(self) -> CFunctionText:
        w, vec, real, n, size = self.p, self.vec, self.real, self.n, self.size
        body = [
            "if (cfg->predictor == 1 && k >= 2) {",
            f"    {vec} q0[{n}];",
            f"    {vec} sc0[{size}];",
            "    int l;",
            *("    " + line for line in copy_lines("q0", "pk->q", n)),
            *("    " + line for line in copy_lines("sc0", "pk->sc", size)),
            *(
                "    " + line
                for line in self._lanes(
                    [
                        "if (pk->valid[l]) {",
                        f"    const {real} *traj = q_trajs + (first + (size_t)l) * steps * {n};",
                        f"    const {real} *last = traj + (k - 1) * {n};",
                        f"    const {real} *before = traj + (k - 2) * {n};",
                        *(
                            f"    pk->q[{j}][l] = {w.literal(2.0)} * last[{j}] - before[{j}];"
                            for j in range(n)
                        ),
                        "}",
                    ]
                )
            ),
        ]
        if w.limits:
            body += ["    if (cfg->clamp) {", f"        {self.prefix}_vclamp(pk->q);", "    }"]
        body += [
            "    /* the jump from the last result is turned like an iteration's */",
            f"    {self.prefix}_vturn(q0, pk->q, sc0, pk->sc, pk->valid, {self._refresh()});",
            *self._count_turns("pk->valid", "    "),
            "    pk->stale = 1;",
            "}",
            "if (pk->stale) {",
            *("    " + line for line in self._task_call()),
            "    pk->stale = 0;",
            "}",
            f"pk->err = {self.prefix}_vresidual(pk->pos, x, pk->r);",
            "pk->it = 0;",
            "pk->live = pk->valid;",
        ]
        return CFunctionText(
            tuple(
                comment_lines(
                    (
                        f"Start step k of every valid lane (targets x) as {self.prefix}_start_step"
                        " (lane l: trajectory first + l of q_trajs[count][steps], its results so"
                        " far).",
                    )
                )
            ),
            tuple(
                signature(
                    w.args(
                        f"{self.pack} *pk",
                        "size_t k",
                        f"const {vec} x[{self.dim}]",
                        f"const {real} *q_trajs",
                        "size_t first",
                        "size_t steps",
                        "P",
                        f"const {w.config} *cfg",
                    ),
                    f"{self.macro}_FP_INLINE void {self.prefix}_pack_start",
                )
            ),
            tuple(body),
        )

    def run(self) -> CFunctionText:
        w, real, n, dim, width = self.p, self.real, self.n, self.dim, self.width
        packs = f"{self.macro}_FP_PACKS"
        limited = "0"
        if w.limits:
            limited = f"{self.arm}_fp_limited(ql)"
        finish = [
            "if (pk[g].valid[l]) {",
            f"    const size_t b = first + (size_t)(g * {width} + l);",
            f"    {real} *q_out = q_trajs + (b * steps + k) * {n};",
            f"    {real} ql[{n}];",
            *(f"    ql[{j}] = pk[g].q[{j}][l];" for j in range(n)),
            *(f"    q_out[{j}] = ql[{j}];" for j in range(n)),
            "    if (err != NULL) {",
            "        err[b * steps + k] = pk[g].err[l];",
            "    }",
            *wrap_words(
                [
                    "reports != NULL ? reports + b * steps : NULL,",
                    "k,",
                    "pk[g].k[l],",
                    "pk[g].err[l],",
                    "pk[g].status[l],",
                    f"{limited});",
                ],
                f"    {w.arm}_fp_set_report(",
                "        ",
                " ",
                "",
                BODY - 16,  # the lines go 16 deeper: in the loops over steps, packs and lanes
            ),
            "    if (pk[g].status[l] > worst) {",
            "        worst = pk[g].status[l];",
            "    }",
            "}",
        ]
        open_lane = [
            f"const size_t b = first + (size_t)(g * {width} + l);",
            "if (b >= count) {",
            f"    {self.prefix}_pack_load(&pk[g], l, NULL);",
            "    continue;",
            "}",
            f"if (!{self.prefix}_open(&ln, steps, x_trajs + b * steps * {dim},"
            f" q0s + b * {n}{w.pa})) {{",
            f"    worst = {w.code('BAD_INPUT')};",
            "}",
            f"{self.prefix}_pack_load(&pk[g], l, &ln);",
        ]
        gather = [
            *self._lanes(
                [
                    "if (pk[g].valid[l]) {",
                    f"    const size_t b = first + (size_t)(g * {width} + l);",
                    f"    const {real} *target = x_trajs + (b * steps + k) * {dim};",
                    f"    for (i = 0; i < {dim}; ++i) {{",
                    "        x[g][i][l] = target[i];",
                    "    }",
                    "} else {",
                    f"    for (i = 0; i < {dim}; ++i) {{",
                    f"        x[g][i][l] = {w.literal(0.0)};",
                    "    }",
                    "}",
                ]
            ),
            *wrap_words(
                [
                    "&pk[g],",
                    "k,",
                    "x[g],",
                    "q_trajs,",
                    f"first + (size_t)(g * {width}),",
                    "steps,",
                    *(["p,"] if w.params else []),
                    "cfg);",
                ],
                f"{self.prefix}_pack_start(",
                "    ",
                " ",
                "",
                BODY - 12,  # inside the loops over steps and packs
            ),
            "busy[g] = 1;",
        ]
        body = [
            f"{w.lane} ln;",
            f"{self.pack} pk[{packs}];",
            f"const size_t group = (size_t)({packs} * {width});",
            f"{w.status} worst = {w.code('CONVERGED')};",
            "size_t first;",
            "for (first = 0; first < count; first += group) {",
            "    size_t k;",
            "    int g;",
            "    int l;",
            f"    for (g = 0; g < {packs}; ++g) {{",
            *("        " + line for line in self._lanes(open_lane)),
            "        pk[g].stale = 0;",
            "    }",
            "    for (k = 0; k < steps; ++k) {",
            f"        {self.vec} x[{packs}][{dim}];",
            f"        int busy[{packs}];",
            "        int more = 1;",
            "        int i;",
            f"        for (g = 0; g < {packs}; ++g) {{",
            *("            " + line for line in gather),
            "        }",
            "        while (more) {",
            "            more = 0;",
            f"            for (g = 0; g < {packs}; ++g) {{",
            "                if (busy[g]) {",
            f"                    busy[g] = {self.prefix}_pack_iterate(&pk[g], x[g]{w.pa}, cfg);",
            "                    more |= busy[g];",
            "                }",
            "            }",
            "        }",
            f"        for (g = 0; g < {packs}; ++g) {{",
            *("            " + line for line in self._lanes(finish)),
            "        }",
            "    }",
            "}",
            "return worst;",
        ]
        return CFunctionText(
            tuple(
                comment_lines(
                    (
                        f"Track count trajectories, {packs} packs of {width} at a time in lock"
                        " step (inputs already checked except per-trajectory finiteness); each"
                        " gets what track gives it.",
                    )
                )
            ),
            tuple(
                signature(
                    w.args(
                        "size_t count",
                        "size_t steps",
                        f"const {real} *x_trajs",
                        f"const {real} *q0s",
                        f"{real} *q_trajs",
                        f"{real} *err",
                        "P",
                        f"const {w.config} *cfg",
                        f"{w.report} *reports",
                    ),
                    f"static {w.status} {self.prefix}_pack_run",
                )
            ),
            tuple(body),
        )
