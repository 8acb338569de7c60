"""The vector kernels of a pack (:mod:`.c_pack`): the task's kinematics on vectors, the turn of
sin/cos lane by lane, the residual, the step direction and the clamp onto the joint limits."""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_pack_layout import PackLayout
from fpik_codegen.codegen.backends.c_tracker.c_plan import direction_lines
from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.wrap import BODY, comment_lines, signature, wrap_expression, wrap_words


class PackKernels(PackLayout):
    """The pack's vector task, turn, residual, direction and clamp."""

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
                    [
                        f"const {vec} q0[{n}]",
                        f"const {vec} q[{n}]",
                        f"const {vec} sc0[{size}]",
                        f"{vec} sc[{size}]",
                        f"{mask} go",
                        f"{mask} refresh",
                    ],
                    f"{self.macro}_FP_INLINE void {self.prefix}_vturn",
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
                    [f"const {vec} pos[{dim}]", f"const {vec} x[{dim}]", f"{vec} r[{dim}]"],
                    f"{self.macro}_FP_INLINE {vec} {self.prefix}_vresidual",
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
                    [f"const {self.pack} *pk", f"{self.vec} d[{self.d_size}]"],
                    f"{self.macro}_FP_INLINE void {self.prefix}_vdirection",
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
