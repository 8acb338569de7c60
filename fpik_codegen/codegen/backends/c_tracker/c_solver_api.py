"""The public functions of one C tracker over the arm's runtime (``solve``, ``solve_restarts``,
``track``, ``track_report``, ``track_batch``, ``track_batch_report``, ``limits``, each a call of
``<arm>_fp_<part>`` with the solver's table), the table itself, and the batch source's functions
(interleaved scalar lanes and the ``track_batch_report`` that runs them or the vector packs)."""

from __future__ import annotations

import re
from collections.abc import Callable

from fpik_codegen.codegen.backends.c_tracker.c_plan import TrackerPlan
from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.wrap import BODY, signature, wrap_words
from fpik_codegen.settings import Method


class ApiWriter:
    """One solver's public functions and batch functions, from its plan."""

    def __init__(
        self, plan: TrackerPlan, inputs_ok: Callable[[str], str], guard: str | None
    ) -> None:
        #: ``inputs_ok(cfg)``: the C call that checks a public function's inputs; ``guard``:
        #: the macro that compiles the vector packs (None: the solver has none)
        self.plan = plan
        self.inputs_ok = inputs_ok
        self.guard = guard
        self.prefix, self.arm, self.real = plan.prefix, plan.arm, plan.real
        self.n, self.dim = plan.n, plan.dim
        self.config, self.status, self.report = plan.config, plan.status, plan.report
        self.lane, self.state, self.PA = plan.lane, plan.state, plan.pa

    def advance(self) -> CFunctionText:
        return CFunctionText(
            (
                "/* One iteration of a lane (its state in memory; one copy of the iteration for",
                " * all lanes). */",
            ),
            tuple(
                signature(
                    self.plan.args(
                        f"{self.lane} *ln",
                        f"const {self.real} x[{self.dim}]",
                        "P",
                        f"const {self.config} *cfg",
                    ),
                    f"static void {self.prefix}_advance",
                )
            ),
            tuple(
                wrap_words(
                    [
                        "&ln->st,",
                        "x,",
                        "ln->limit,",
                        *(["p,"] if (self.plan.params is not None) else []),
                        "cfg,",
                        "&ln->status);",
                    ],
                    f"ln->active = {self.prefix}_iterate(",
                    "    ",
                    " ",
                    "",
                    BODY,
                )
            ),
        )

    def divergence_limits(self) -> CFunctionText:
        body = self._runtime("limits", "count, steps, x_trajs, q0s, P, limits")
        return self._public("limits", body, self.limits_args())

    def limits_args(self) -> list[str]:
        real = self.real
        return [
            "size_t count",
            "size_t steps",
            f"const {real} *x_trajs",
            f"const {real} *q0s",
            "P",
            f"{real} *limits",
        ]

    def run(self) -> CFunctionText:
        real, n, dim = self.real, self.n, self.dim
        body = [
            f"{self.lane} lanes[{self.plan.macro}_FP_LANES];",
            f"{self.status} worst = {self.plan.code('CONVERGED')};",
            "size_t first;",
            "for (first = 0; first < count; first += width) {",
            "    const size_t group = count - first < width ? count - first : width;",
            "    size_t g;",
            "    size_t k;",
            "    for (g = 0; g < group; ++g) {",
            f"        if (!{self.prefix}_open(&lanes[g], steps, x_trajs + (first + g) * steps *"
            f" {dim},",
            f"            q0s + (first + g) * {n}{self.PA})) {{",
            f"            worst = {self.plan.code('BAD_INPUT')};",
            "        }",
            "    }",
            "    for (k = 0; k < steps; ++k) {",
            "        int busy = 1;",
            "        for (g = 0; g < group; ++g) {",
            "            if (lanes[g].valid) {",
            "                const size_t b = first + g;",
            f"                const {real} *x = x_trajs + (b * steps + k) * {dim};",
            f"                {self.prefix}_start_step(&lanes[g].st, k, x,",
            f"                    q_trajs + b * steps * {n}{self.PA}, cfg);",
            "                lanes[g].active = 1;",
            "            }",
            "        }",
            "        while (busy) {",
            "            busy = 0;",
            "            for (g = 0; g < group; ++g) {",
            f"                {self.lane} *ln = &lanes[g];",
            "                if (ln->valid && ln->active) {",
            f"                    const {real} *x = x_trajs + ((first + g) * steps + k) * {dim};",
            f"                    {self.prefix}_advance(ln, x{self.PA}, cfg);",
            "                    busy |= ln->active;",
            "                }",
            "            }",
            "        }",
            "        for (g = 0; g < group; ++g) {",
            "            if (lanes[g].valid) {",
            "                const size_t b = first + g;",
            f"                {self.report} *rep = reports != NULL ? reports + b * steps : NULL;",
            f"                {real} *e = err != NULL ? err + b * steps : NULL;",
            f"                {self.prefix}_finish(&lanes[g].st, k, q_trajs + b * steps * {n}, e,"
            " rep,",
            "                    lanes[g].status);",
            "                if (lanes[g].status > worst) {",
            "                    worst = lanes[g].status;",
            "                }",
            "            }",
            "        }",
            "    }",
            "}",
            "return worst;",
        ]
        return CFunctionText(
            (
                "/* Track count trajectories, `width` (<NAME>_FP_LANES) lanes at a time in lock",
                " * step (inputs already checked except per-trajectory finiteness). */",
            ),
            tuple(
                signature(
                    self.plan.args(
                        "size_t width",
                        "size_t count",
                        "size_t steps",
                        f"const {real} *x_trajs",
                        f"const {real} *q0s",
                        f"{real} *q_trajs",
                        f"{real} *err",
                        "P",
                        f"const {self.config} *cfg",
                        f"{self.report} *reports",
                    ),
                    f"static {self.status} {self.prefix}_run",
                )
            ),
            tuple(body),
        )

    def _defaults(self) -> list[str]:
        return ["if (cfg == NULL) {", f"    cfg = &{self.prefix}_config;", "}"]

    @property
    def table(self) -> str:
        """This solver's table for the arm's runtime (``<arm>_fp_solver``)."""
        return f"{self.prefix}_solver"

    def limit(self) -> CFunctionText:
        """A trajectory's divergence limit (0: bad input), and after it the solver's table."""
        inputs_ok = (
            f"{self.arm}_fp_inputs_ok"
            if self.plan.method is not Method.GAUSS_NEWTON
            else f"{self.prefix}_inputs_ok"
        )
        table = (
            "",
            f"static const {self.arm}_fp_solver {self.table} = {{",
            f"    {self.dim},",
            f"    &{self.prefix}_config,",
            f"    {int(self.plan.method is Method.GAUSS_NEWTON)},",
            f"    {inputs_ok},",
            f"    {self.prefix}_follow,",
            f"    {self.prefix}_limit,",
            "};",
        )
        return CFunctionText(
            ("/* The divergence limit of trajectory x[steps] from q0 (0: bad input). */",),
            tuple(
                signature(
                    self.plan.args(
                        "size_t steps",
                        f"const {self.real} *x",
                        f"const {self.real} *q0",
                        "P",
                        f"{self.real} *limit",
                    ),
                    f"static int {self.prefix}_limit",
                )
            ),
            (
                f"{self.lane} lane;",
                f"if (!{self.prefix}_open(&lane, steps, x, q0{self.PA})) {{",
                "    return 0;",
                "}",
                "*limit = lane.limit;",
                "return 1;",
            ),
            (),
            table,
        )

    def _runtime(self, part: str, args: str) -> list[str]:
        """``return <arm>_fp_<part>(&table, args);``: the arm's runtime on this solver."""
        return self._call(f"{self.arm}_fp_{part}", f"&{self.table}, {args}")

    def solve(self) -> CFunctionText:
        body = self._runtime("solve", "x_target, q, P, cfg, rep")
        return self._public(
            "solve",
            body,
            [
                f"const {self.real} x_target[{self.dim}]",
                f"{self.real} q[{self.n}]",
                "P",
                f"const {self.config} *cfg",
                f"{self.report} *rep",
            ],
        )

    def solve_restarts(self) -> CFunctionText:
        body = self._runtime("solve_restarts", "x_target, q, restarts, P, cfg, rep, used")
        return self._public(
            "solve_restarts",
            body,
            [
                f"const {self.real} x_target[{self.dim}]",
                f"{self.real} q[{self.n}]",
                "int restarts",
                "P",
                f"const {self.config} *cfg",
                f"{self.report} *rep",
                "int *used",
            ],
        )

    def _public(self, part: str, body: list[str], args: list[str]) -> CFunctionText:
        return CFunctionText(
            (),
            tuple(signature(self.plan.args(*args), f"{self.status} {self.prefix}_{part}")),
            tuple(body),
        )

    def batch_args(self, reports: bool) -> list[str]:
        real = self.real
        args = [
            "size_t count",
            "size_t steps",
            f"const {real} *x_trajs",
            f"const {real} *q0s",
            f"{real} *q_trajs",
            f"{real} *err",
            "P",
            f"const {self.config} *cfg",
        ]
        return args + ([f"{self.report} *reports"] if reports else [])

    def track_args(self, reports: bool) -> list[str]:
        real = self.real
        args = [
            "size_t steps",
            f"const {real} *x_traj",
            f"const {real} q0[{self.n}]",
            f"{real} *q_traj",
            f"{real} *err",
            "P",
            f"const {self.config} *cfg",
        ]
        return args + ([f"{self.report} *reports"] if reports else [])

    def _checked_run(self, count: str, names: str) -> list[str]:
        return [
            *self._defaults(),
            f"if ({count} == 0 || steps == 0) {{",
            f"    return {self.plan.code('CONVERGED')};",
            "}",
            f"if ({names} == NULL || !{self.inputs_ok('cfg')}) {{",
            f"    return {self.plan.code('BAD_INPUT')};",
            "}",
        ]

    def _call(self, function: str, args: str) -> list[str]:
        """``return function(args);`` wrapped at WIDTH (``args``: comma-separated, P dropped)."""
        words = [w for w in re.sub(r", P(?=,|$)", self.PA, args).split(" ") if w]
        return wrap_words(words, f"return {function}(", "    ", " ", ");", BODY)

    def track_batch_report(self, batch: bool) -> CFunctionText:
        """``batch``: the batch file's (packs or interleaved lanes), else one trajectory at a
        time (each on a state the compiler keeps in registers)."""
        n, dim = self.n, self.dim
        if not batch:
            body = self._runtime(
                "track_batch", "count, steps, x_trajs, q0s, q_trajs, err, P, cfg, reports"
            )
            return self._public("track_batch_report", body, self.batch_args(True))
        body = self._checked_run("count", "x_trajs == NULL || q0s == NULL || q_trajs")
        if self.guard is None:
            body += self._scalar_batch(n, dim)
        else:
            body += [
                f"#if {self.guard}",
                *self._call(
                    f"{self.prefix}_pack_run",
                    "count, steps, x_trajs, q0s, q_trajs, err, P, cfg, reports",
                ),
                "#else",
                *self._scalar_batch(n, dim),
                "#endif",
            ]
        return self._public("track_batch_report", body, self.batch_args(True))

    def _one_at_a_time(self, n: int, dim: int, indent: str) -> list[str]:
        """track_batch as a loop of track: each trajectory's state in registers."""
        lines = [
            f"{self.status} worst = {self.plan.code('CONVERGED')};",
            "size_t b;",
            "for (b = 0; b < count; ++b) {",
            *wrap_words(
                [
                    "steps,",
                    f"x_trajs + b * steps * {dim},",
                    f"q0s + b * {n},",
                    f"q_trajs + b * steps * {n},",
                    "err != NULL ? err + b * steps : NULL,",
                    *(["p,"] if (self.plan.params is not None) else []),
                    "cfg,",
                    "reports != NULL ? reports + b * steps : NULL);",
                ],
                f"{indent}    const {self.status} status = {self.prefix}_follow(",
                f"{indent}        ",
                " ",
                "",
                BODY,
            ),
            "    if (status > worst) {",
            "        worst = status;",
            "    }",
            "}",
            "return worst;",
        ]
        return [line if line.startswith(indent) else indent + line for line in lines]

    def _scalar_batch(self, n: int, dim: int) -> list[str]:
        """track_batch on scalars: one trajectory at a time with 1 lane, else interleaved."""
        body = [
            f"if ({self.plan.macro}_FP_LANES == 1) {{",
            "    /* one at a time: each trajectory's state in registers */",
            *self._one_at_a_time(n, dim, "    "),
            "}",
        ]
        body += self._call(
            f"{self.prefix}_run",
            f"{self.plan.macro}_FP_LANES, count, steps, x_trajs, q0s, q_trajs, err, P, cfg,"
            " reports",
        )
        return body

    def track_batch(self) -> CFunctionText:
        body = self._call(
            f"{self.prefix}_track_batch_report",
            "count, steps, x_trajs, q0s, q_trajs, err, P, cfg, NULL",
        )
        return self._public("track_batch", body, self.batch_args(False))

    def track_report(self) -> CFunctionText:
        body = self._runtime("track", "steps, x_traj, q0, q_traj, err, P, cfg, reports")
        return self._public("track_report", body, self.track_args(True))

    def track(self) -> CFunctionText:
        body = self._call(
            f"{self.prefix}_track_report", "steps, x_traj, q0, q_traj, err, P, cfg, NULL"
        )
        return self._public("track", body, self.track_args(False))
