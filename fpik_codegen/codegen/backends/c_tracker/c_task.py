"""One solver's task in C: its state and lane structs, the task's kinematics (CSE'd over all
its points where it has several), the residual and the step direction d."""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_parts import PartsWriter
from fpik_codegen.codegen.backends.c_tracker.c_plan import direction_lines
from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.emitters.c_kinematics import operation_count
from fpik_codegen.codegen.emitters.common import ArmContext
from fpik_codegen.codegen.functions import CseFunction, Output, cse_outputs, select
from fpik_codegen.codegen.wrap import BODY, signature, wrap_expression, wrap_words
from fpik_codegen.spec.arm import SolverSpec


def task_function(context: ArmContext, solver: SolverSpec) -> CseFunction:
    """The stacked positions (dim,) and Jacobian (dim, n) of a solver's points as one function,
    CSE'd over all its entries (the generated per-point functions each recompute sin/cos)."""
    n = context.n
    positions, jacobians = dict(context.model.positions), dict(context.model.jacobians)
    pos = tuple(positions[p][i] for p in solver.points for i in range(3))
    jac = tuple(jacobians[p][i, j] for p in solver.points for i in range(3) for j in range(n))
    dim = 3 * len(solver.points)
    temporaries, outputs = cse_outputs(
        (
            Output("pos", (dim,), pos, "stacked positions [m]"),
            Output("jac", (dim, n), jac, "stacked position Jacobians"),
        )
    )
    return select(
        f"{solver.name}_task", "The task's kinematics.", temporaries, outputs, context.model, None
    )


class TaskWriter(PartsWriter):
    """The state, the task's kinematics, residual and direction of one solver."""

    def state_struct(self) -> list[str]:
        real, n, dim = self.real, self.n, self.dim
        lines = [
            "/* One trajectory's accepted iterate, its kinematics and its residual. */",
            "typedef struct {",
            f"    {real} q[{n}];",
        ]
        if self.turning is not None:
            lines.append(
                f"    {real} sc[{self.turning.plan.size}]; /* sin, cos of the task's angles */"
            )
        lines.append(f"    {real} pos[{dim}];")
        if not self.plain:
            lines.append(f"    {real} jac[{dim * n}];")
        if self.newton is not None:
            lines.append(f"    {real} v[{n}]; /* the predicted motion: first iteration's target */")
            if self.newton.plan.null_space:
                lines += [
                    f"    {real} m[{n}]; /* the last prediction (it decays, null space) */",
                    f"    {real} avoided[{n}]; /* the avoidance steps of this step */",
                ]
        lines += [
            f"    {real} r[{dim}]; /* f(q) - x [m] */",
            f"    {real} err; /* ||r|| */",
            "    int k; /* iterations of this target */",
            "    int stale; /* 1: pos, jac and r are not q's (recomputed by start_step) */",
        ]
        if self.turning is not None:
            lines.append("    int turns; /* turns of sc since its last evaluation */")
        lines.append(f"}} {self.state};")
        return lines

    def lane_struct(self) -> list[str]:
        return [
            *self.state_struct(),
            "",
            "/* A trajectory of track_batch: its state, divergence limit and stop. */",
            "typedef struct {",
            f"    {self.state} st;",
            f"    {self.real} limit;",
            "    int active;",
            "    int valid;",
            f"    {self.status} status;",
            f"}} {self.lane};",
        ]

    def task_text(self) -> CFunctionText:
        """The task's positions and Jacobian in one function, printed from the CSE'd model."""
        assert self.task is not None
        f, real, names = self.task, self.real, self.names
        spec = self.context.spec
        body = [f"const {real} {spec.joints[i].identifier} = q[{i}];" for i in f.joints_used]
        unused = [] if f.joints_used else ["(void)q;"]
        if spec.parameters:
            if f.parameters_used:
                body.append(
                    f"const {names.params} *const params = (p != NULL) ? p : &{names.default};"
                )
                body += [f"const {real} {name} = params->{name};" for name in f.parameters_used]
            else:
                unused.append("(void)p;")
        for symbol, expr in f.temporaries:
            body += wrap_expression(f"const {real} {symbol.name} =", self.printer.doprint(expr))
        body += unused
        for out in f.outputs:
            for index, expr in enumerate(out.entries):
                body += wrap_expression(f"{out.name}[{index}] =", self.printer.doprint(expr))
        args = [
            f"const {real} q[{self.n}]",
            *([f"const {names.params} *p"] if spec.parameters else []),
        ]
        args += [f"{real} pos[{self.dim}]", f"{real} jac[{self.dim * self.n}]"]
        return CFunctionText(
            (
                f"/* Positions and Jacobians of the points {', '.join(self.solver.points)},",
                f" * stacked (pos[{self.dim}], jac[{self.dim} x {self.n}] row-major), CSE'd"
                " together:",
                f" * {operation_count(f)}. */",
            ),
            tuple(signature(args, f"{self.inline} void {self.prefix}_task")),
            tuple(body),
        )

    def kinematics(self) -> CFunctionText:
        kind = "position" if self.plain else "position_jacobian"
        body = []
        jac = [] if self.plain else ["st->jac"]
        if self.turning is not None:
            body += signature(
                ["st->q", "st->sc" + self.PA, "st->pos", *jac], f"{self.prefix}_task", ";"
            )
        elif self.task is not None:
            body += signature(["st->q" + self.PA, "st->pos", *jac], f"{self.prefix}_task", ";")
        direct = self.task is None and self.turning is None
        for i, point in enumerate(self.solver.points if direct else ()):
            call = f"{self.arm}_{kind}_{point}"
            outs = [f"st->pos + {3 * i}"]
            if not self.plain:
                outs.append(f"st->jac + {3 * i * self.n}")
            body += signature(["st->q" + self.PA, *outs], call, ";")
        return CFunctionText(
            (
                f"/* Kinematics of the solver's points at st->q: stacked positions"
                f"{'' if self.plain else ' and Jacobians'}. */",
            ),
            tuple(
                signature(
                    self.args(f"{self.state} *st", "P"),
                    f"{self.inline} void {self.prefix}_kinematics",
                )
            ),
            tuple(body),
        )

    def residual(self) -> CFunctionText:
        body = [f"st->r[{i}] = st->pos[{i}] - x[{i}];" for i in range(self.dim)]
        squares = [f"st->r[{i}] * st->r[{i}]" for i in range(self.dim)]
        sqrt = self.printer.function("sqrt")
        body += wrap_words(squares, f"return {sqrt}(", "    + ", " + ", ");", BODY)
        return CFunctionText(
            ("/* st->r = f(q) - x (unweighted, [m]); returns ||st->r||. */",),
            tuple(
                signature(
                    [f"{self.state} *st", f"const {self.real} x[{self.dim}]"],
                    f"{self.inline} {self.real} {self.prefix}_residual",
                )
            ),
            tuple(body),
        )

    def direction(self) -> CFunctionText:
        real, n = self.real, self.n
        body = direction_lines(self.plan, real, "st")
        what = "e_w" if self.plain else "J_w^T e_w"
        return CFunctionText(
            (f"/* The step direction d = {what} at the accepted iterate, unrolled. */",),
            tuple(
                signature(
                    [f"const {self.state} *st", f"{real} d[{n if not self.plain else self.dim}]"],
                    f"{self.inline} void {self.prefix}_direction",
                )
            ),
            tuple(body),
        )
