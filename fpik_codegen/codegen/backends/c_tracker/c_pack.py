"""``track_batch`` on vectors: packs of trajectories, one per element of every vector.

A tracker's iterations are throughput-bound once a few trajectories are interleaved, so more
trajectories per core come only from fewer instructions: ``<prefix>_pack_run`` runs
``<NAME>_FP_PACKS`` packs of ``<NAME>_FP_PACK`` trajectories (4 doubles or 8 floats in AVX's 32
bytes; 2 or 4 in 16 bytes) in lock step through one copy of the iteration written on GCC/clang
vector types (``<arm>_fp_vec``). Lane ``l`` of a pack is element ``l`` of every vector of its
state.

Every lane gets the operations :mod:`.c_solver`'s ``<prefix>_iterate`` gives one trajectory, in
the same order, so each result is bit for bit ``track``'s (IEEE arithmetic is lane-wise, and
nothing may be contracted into fused multiply-adds: gcc does not under ``-std=c99``, the source
turns it off for clang, and :data:`fpik_codegen.runtime.cbuild.NATIVE_FLAGS` says what else
gcc needs):

- branches become selections: a lane's clamp, polynomial tier, acceptance and stop are masks
  (``<arm>_fp_blend``), and a lane that has stopped computes along with the others and keeps
  its state;
- what is per lane stays scalar, and runs only where a lane needs it: ``sin``/``cos`` of an angle
  changed by ``TURN_MAX`` or more, the exact refresh of a lane's ``sc`` at its ``REFRESH``-th
  update (``<prefix>_trig`` on that lane), the stops and their iteration counts, the reports; the
  convergence and iteration-limit tests are masks too (every live lane has done the pack's
  ``it`` iterations of the step), and the residual's square root is the vector one (correctly
  rounded, as ``sqrt``);
- a rejected or stopped lane's kinematics are overwritten by the candidate's; the pack is then
  marked stale and the next step's start recomputes every lane's kinematics from its accepted
  joints and sin/cos, bit for bit what they were (as the scalar tracker does for a dropped
  candidate).

The pack path is compiled where ``<NAME>_FP_SIMD`` is 1: by default with gcc or clang on an AVX
target, unless ``<NAME>_FP_LITERAL_F`` is defined (16-byte vectors, SSE2, were slower than the
scalar lanes: forced with ``-D<NAME>_FP_SIMD=1`` they work, and are tested); elsewhere
``track_batch`` runs the scalar lanes. Only turned solvers (:mod:`.c_turn`) have a pack: the
vector kinematics are printed from the same CSE'd function as the scalar ones.
"""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_plan import TrackerPlan, copy_lines, direction_lines
from fpik_codegen.codegen.backends.c_tracker.c_text import (
    BODY,
    WIDTH,
    CFunctionText,
    comment_lines,
    signature,
    wrap_expression,
    wrap_words,
)
from fpik_codegen.codegen.backends.c_tracker.c_turn import REFRESH, TurnWriter
from fpik_codegen.codegen.printers import CPrinter

#: Packs track_batch interleaves per thread (``<NAME>_FP_PACKS``).
PACKS = 2


def simd_defines(arm: str, macro: str, real: str, precision: str) -> list[str]:
    """The arm's ``<NAME>_FP_SIMD`` switch, vector width, vector and mask types (a mask lane is
    the signed integer of a real's width, as comparisons of vectors give)."""
    m = macro
    lane_int = "__INT32_TYPE__" if precision == "float" else "__INT64_TYPE__"
    return [
        "/* track_batch on vectors (GCC/clang vector extensions): <NAME>_FP_PACK trajectories per",
        " * vector, each bit for bit as track; 0 runs the scalar lanes. */",
        f"#ifndef {m}_FP_SIMD",
        "#if defined(__GNUC__) && defined(__AVX__)",
        f"#define {m}_FP_SIMD 1",
        "#else",
        f"#define {m}_FP_SIMD 0",
        "#endif",
        "#endif",
        f"#ifdef {m}_FP_LITERAL_F",
        f"#undef {m}_FP_SIMD",
        f"#define {m}_FP_SIMD 0",
        "#endif",
        f"#if {m}_FP_SIMD",
        "#if defined(__AVX__)",
        f"#define {m}_FP_VEC_BYTES 32",
        "#else",
        f"#define {m}_FP_VEC_BYTES 16",
        "#endif",
        f"#define {m}_FP_PACK ((int)({m}_FP_VEC_BYTES / sizeof({real})))",
        "/* Packs track_batch runs interleaved in one thread. */",
        f"#ifndef {m}_FP_PACKS",
        f"#define {m}_FP_PACKS {PACKS}",
        "#endif",
        "#if defined(__SSE2__)",
        "#include <immintrin.h>",
        "#endif",
        *_typedef(real, f"{arm}_fp_vec", f"__attribute__((vector_size({m}_FP_VEC_BYTES)))"),
        *_typedef(lane_int, f"{arm}_fp_mask", f"__attribute__((vector_size({m}_FP_VEC_BYTES)))"),
        "#endif",
    ]


def _typedef(base: str, name: str, attribute: str) -> list[str]:
    """``typedef base name attribute;`` on one line, or two where it is wider than WIDTH."""
    one = f"typedef {base} {name} {attribute};"
    return [one] if len(one) <= WIDTH else [f"typedef {base} {name}", f"    {attribute};"]


def simd_helpers(
    arm: str, macro: str, real: str, precision: str, vturn: CFunctionText
) -> list[CFunctionText]:
    """``<arm>_fp_splat``, ``_blend``, ``_any``, ``_sqrt`` and the vector turn, inside
    ``#if <NAME>_FP_SIMD`` (x86 intrinsics where they are one instruction, else lane by lane)."""
    vec, mask, inline = f"{arm}_fp_vec", f"{arm}_fp_mask", f"{macro}_FP_INLINE"
    suffix, x86 = ("ps", "") if precision == "float" else ("pd", "d")
    sqrt = CPrinter(precision).function("sqrt")
    splat = CFunctionText(
        ("/* c in every lane (c - 0 is c, -0 included). */",),
        (f"{inline} {vec} {arm}_fp_splat({real} c)",),
        (f"return c - ({vec}){{0}};",),
        before=(f"#if {macro}_FP_SIMD",),
    )
    blend = CFunctionText(
        ("/* Lane by lane: a where m is set, else b. */",),
        tuple(signature(f"{inline} {vec} {arm}_fp_blend", [f"{mask} m", f"{vec} a", f"{vec} b"])),
        (f"return ({vec})((m & ({mask})a) | (~m & ({mask})b));",),
    )
    any_lane = CFunctionText(
        ("/* 1 if a lane of m is set. */",),
        (f"{inline} int {arm}_fp_any({mask} m)",),
        (
            f"#if {macro}_FP_VEC_BYTES == 32",
            f"return _mm256_movemask_{suffix}((__m256{x86})m) != 0;",
            "#elif defined(__SSE2__)",
            f"return _mm_movemask_{suffix}((__m128{x86})m) != 0;",
            "#else",
            "int l;",
            f"for (l = 0; l < {macro}_FP_PACK; ++l) {{",
            "    if (m[l]) {",
            "        return 1;",
            "    }",
            "}",
            "return 0;",
            "#endif",
        ),
    )
    root = CFunctionText(
        ("/* The square root of every lane (correctly rounded, as the scalar sqrt). */",),
        (f"{inline} {vec} {arm}_fp_sqrt({vec} v)",),
        (
            f"#if {macro}_FP_VEC_BYTES == 32",
            f"return ({vec})_mm256_sqrt_{suffix}((__m256{x86})v);",
            "#elif defined(__SSE2__)",
            f"return ({vec})_mm_sqrt_{suffix}((__m128{x86})v);",
            "#else",
            f"{vec} out = v;",
            "int l;",
            f"for (l = 0; l < {macro}_FP_PACK; ++l) {{",
            f"    out[l] = {sqrt}(v[l]);",
            "}",
            "return out;",
            "#endif",
        ),
    )
    last = CFunctionText(
        vturn.comment, vturn.signature, vturn.body, vturn.before, (*vturn.after, "#endif")
    )
    return [splat, blend, any_lane, root, last]


class PackWriter:
    """The vector functions of one turned solver and its ``<prefix>_pack`` state."""

    def __init__(self, plan: TrackerPlan, turning: TurnWriter, printer: CPrinter) -> None:
        self.p = plan
        self.turning = turning
        self.functions_of = printer.functions
        self.arm, self.prefix, self.real = plan.arm, plan.prefix, plan.real
        self.macro = plan.macro
        self.vec = f"{plan.arm}_fp_vec"
        self.mask = f"{plan.arm}_fp_mask"
        self.width = f"{self.macro}_FP_PACK"
        self.pack = f"{plan.prefix}_pack"
        self.n, self.dim, self.size = plan.n, plan.dim, turning.plan.size
        self.d_size = plan.dim if plan.plain else plan.n

    @property
    def guard(self) -> str:
        return f"{self.macro}_FP_SIMD"

    def _lanes(self, body: list[str]) -> list[str]:
        return [f"for (l = 0; l < {self.width}; ++l) {{", *("    " + b for b in body), "}"]

    def _select(self, target: str, count: int, mask: str, source: str) -> list[str]:
        """``target[i] = mask ? target[i] : source[i]`` lane by lane, for every i."""
        return [
            f"{target}[{i}] = {self.arm}_fp_blend({mask}, {target}[{i}], {source}[{i}]);"
            for i in range(count)
        ]

    def struct(self) -> list[str]:
        vec, mask, w = self.vec, self.mask, self.width
        lines = [
            f"/* {w} trajectories of track_batch, trajectory l in element l of every vector (a",
            " * mask's lanes: -1 set, 0 clear). */",
            "typedef struct {",
            f"    {vec} q[{self.n}];",
            f"    {vec} sc[{self.size}];",
            f"    {vec} pos[{self.dim}];",
        ]
        if not self.p.plain:
            lines.append(f"    {vec} jac[{self.dim * self.n}];")
        lines += [
            f"    {vec} r[{self.dim}];",
            f"    {vec} err;",
            f"    {vec} limit;",
            f"    {vec} turns; /* turns of sc since its last evaluation (a whole number) */",
            f"    {mask} live; /* iterating this step */",
            f"    {mask} valid; /* a trajectory, opened */",
            f"    int k[{w}]; /* iterations of this target, at its stop */",
            f"    {self.p.status} status[{w}]; /* its stop */",
            "    int it; /* iterations of this step so far: every live lane's k */",
            "    int stale; /* 1: some lane's pos, jac and r are not its q's */",
            f"}} {self.pack};",
        ]
        return lines

    def functions(self) -> list[CFunctionText]:
        out = [
            self.task(),
            self.turn(),
            self.residual(),
            self.direction(),
        ]
        if self.p.limits:
            out.append(self.clamp())
        out += [self.stop(), self.iterate(), self.load(), self.start(), self.run()]
        first, last = out[0], out[-1]
        out[0] = CFunctionText(
            first.comment,
            first.signature,
            first.body,
            (f"#if {self.guard}", *self.struct(), ""),
        )
        out[-1] = CFunctionText(last.comment, last.signature, last.body, (), ("#endif",))
        return out

    def task(self) -> CFunctionText:
        return self.turning.task(
            self.p.params,
            self.p.default_params,
            self.dim,
            not self.p.plain,
            vector=(self.vec, f"{self.arm}_fp_splat", f"{self.prefix}_vtask"),
        )

    def turn(self) -> CFunctionText:
        vec, mask, real, n, size = self.vec, self.mask, self.real, self.n, self.size
        turning = self.turning
        plan = turning.plan
        body = turning.sums("q", vec)
        for i, angle in enumerate(plan.angles):
            body += wrap_words(
                [
                    f"{self.arm}_fp_vturn(sc0 + {2 * i},",
                    f"{turning.change(angle)},",
                    f"sc + {2 * i});",
                ],
                f"const {mask} e{i} = ",
                "    ",
                " ",
                "",
                BODY,
            )
        body += wrap_words(
            ["refresh", *(f"e{i}" for i in range(len(plan.angles)))],
            f"const {mask} exact = go & (",
            "    | ",
            " | ",
            ");",
            BODY,
        )
        fn = self.functions_of
        exact: list[str] = []
        for i, angle in enumerate(plan.angles):
            argument = f"{turning.argument(angle, 'q')}[l]"
            exact += [
                f"    if (e{i}[l]) {{",
                f"        sc[{2 * i}][l] = {fn['sin']}({argument});",
                f"        sc[{2 * i + 1}][l] = {fn['cos']}({argument});",
                "    }",
            ]
        lane = [
            "if (!exact[l]) {",
            "    continue;",
            "}",
            "if (refresh[l]) {",
            f"    {real} ql[{n}];",
            f"    {real} scl[{size}];",
            *(f"    ql[{j}] = q[{j}][l];" for j in range(n)),
            f"    {self.prefix}_trig(ql, scl);",
            *(f"    sc[{i}][l] = scl[{i}];" for i in range(size)),
            "} else {",
            *exact,
            "}",
        ]
        body += [
            f"if ({self.arm}_fp_any(exact)) {{",
            "    int l;",
            *("    " + line for line in self._lanes(lane)),
            "}",
        ]
        return CFunctionText(
            tuple(
                comment_lines(
                    (
                        f"sc at q from sc0 at q0, lane by lane as {self.prefix}_turn and"
                        f" {self.prefix}_trig: the lanes of go turned, or evaluated where an angle"
                        " changed by TURN_MAX or more, or wholly where refresh is set.",
                    )
                )
            ),
            tuple(
                signature(
                    f"{self.macro}_FP_INLINE void {self.prefix}_vturn",
                    [
                        f"const {vec} q0[{n}]",
                        f"const {vec} q[{n}]",
                        f"const {vec} sc0[{size}]",
                        f"{vec} sc[{size}]",
                        f"{mask} go",
                        f"{mask} refresh",
                    ],
                )
            ),
            tuple(body),
        )

    def residual(self) -> CFunctionText:
        vec, dim = self.vec, self.dim
        body = [f"r[{i}] = pos[{i}] - x[{i}];" for i in range(dim)]
        body += wrap_words(
            [f"r[{i}] * r[{i}]" for i in range(dim)],
            f"const {vec} sum = ",
            "    + ",
            " + ",
            ";",
            BODY,
        )
        body.append(f"return {self.arm}_fp_sqrt(sum);")
        return CFunctionText(
            ("/* r = pos - x and ||r|| per lane (as the scalar residual). */",),
            tuple(
                signature(
                    f"{self.macro}_FP_INLINE {vec} {self.prefix}_vresidual",
                    [f"const {vec} pos[{dim}]", f"const {vec} x[{dim}]", f"{vec} r[{dim}]"],
                )
            ),
            tuple(body),
        )

    def direction(self) -> CFunctionText:
        body = direction_lines(self.p, self.vec, "pk")
        return CFunctionText(
            ("/* The step direction of every lane (as the scalar direction). */",),
            tuple(
                signature(
                    f"{self.macro}_FP_INLINE void {self.prefix}_vdirection",
                    [f"const {self.pack} *pk", f"{self.vec} d[{self.d_size}]"],
                )
            ),
            tuple(body),
        )

    def clamp(self) -> CFunctionText:
        lit, blend, splat = self.p.literal, f"{self.arm}_fp_blend", f"{self.arm}_fp_splat"
        body = []
        for j, lower, upper in self.p.limits:
            lo, hi = lit(lower), lit(upper)
            body += wrap_expression(
                f"q[{j}] =",
                f"{blend}(q[{j}] < {lo}, {splat}({lo}), {blend}(q[{j}] > {hi}, {splat}({hi}),"
                f" q[{j}]))",
            )
        return CFunctionText(
            ("/* The scalar clamp, lane by lane (below lo: lo, else above hi: hi). */",),
            (f"{self.macro}_FP_INLINE void {self.prefix}_vclamp({self.vec} q[{self.n}])",),
            tuple(body),
        )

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
                    f"{self.macro}_FP_INLINE void {self.prefix}_pack_stop",
                    [f"{self.pack} *pk", f"{self.mask} m", f"{self.p.status} status"],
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
                    f"{self.macro}_FP_INLINE int {self.prefix}_pack_iterate",
                    w.args(
                        f"{self.pack} *pk",
                        f"const {vec} x[{self.dim}]",
                        "P",
                        f"const {w.config} *cfg",
                    ),
                )
            ),
            tuple(body),
        )

    def _task_call(self) -> list[str]:
        jac = [] if self.p.plain else ["pk->jac"]
        return signature(
            f"{self.prefix}_vtask", ["pk->q", "pk->sc" + self.p.pa, "pk->pos", *jac], ";"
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
                    f"static void {self.prefix}_pack_load",
                    [f"{self.pack} *pk", "int l", f"const {w.lane} *ln"],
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
                    f"{self.macro}_FP_INLINE void {self.prefix}_pack_start",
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
                    f"static {w.status} {self.prefix}_pack_run",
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
                )
            ),
            tuple(body),
        )
