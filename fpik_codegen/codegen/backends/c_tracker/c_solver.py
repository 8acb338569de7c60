"""C fixed-point solvers: ``<name>_solver.h`` and ``<name>_solver.c``, one tracker per solver of the
arm file's ``solvers:`` section.

The C follows the loop documented in :mod:`fpik_codegen.solver.loop` step for step (eq. 1 through
the paper's linear F with runtime A and D, the transposed or plain variant, the file's weights,
the projection onto the joint limits and the linear predictor), so that in double precision it
reproduces the Python solver's iterates (to rounding: the sin/cos of the task's angles are
turned from iterate to iterate, :mod:`.c_turn`, by the tracker's own copy of the task's
kinematics; an arm whose task has no such plan calls the generated
``<name>_position_jacobian_<point>``, ``<name>_position_<point>`` for the plain variant), and
accumulates ``J_w^T e_w`` row by row: nothing larger than the task's Jacobian is formed. The small
helpers on an iteration's path (turning, the task's kinematics, residual and direction) are
``static inline``: gcc -O2 otherwise keeps them as calls (inlined: 3-5% faster steps, about 25%
more code).

One trajectory's state (``<prefix>_state``: joints, sin/cos, kinematics, residual, counters) is
updated in place by ``<prefix>_iterate``; ``track`` and ``solve`` run it on a local the compiler
keeps in registers (``<prefix>_follow``). ``track_batch`` (in the host target's batch source
``<name>_solver_batch.c``; one trajectory at a time without it) runs packs of trajectories on
vectors where the compiler and CPU offer them (:mod:`.c_pack`, ``<NAME>_FP_SIMD``), else
``<NAME>_FP_LANES`` scalar lanes in lock step (their iterations are independent, so the CPU
overlaps them); every path gives each trajectory the same iterates, bit for bit.

This module writes each solver's hot path from its :class:`~.c_plan.TrackerPlan`;
:mod:`.c_solver_api` its public functions and batch lanes, :mod:`.c_solver_header` its header
blocks, :mod:`.c_pack` its vector packs. What every solver shares (checks, reports, limits,
seeds, and solve, solve_restarts, track, track_batch, limits over a solver's table) is static C
in ``templates/c/runtime.c.jinja``, written once per arm; the other templates loop over lines.
"""

from __future__ import annotations

from dataclasses import replace

from fpik_codegen.catalogue import c_header_file as header_file
from fpik_codegen.catalogue import solver_batch_file as solver_batch
from fpik_codegen.catalogue import solver_header_file as solver_header
from fpik_codegen.catalogue import solver_source_file as solver_source
from fpik_codegen.codegen.backends.c_tracker.c_newton import (
    NewtonPlan,
    NewtonWriter,
    wrapped_checks,
)
from fpik_codegen.codegen.backends.c_tracker.c_pack import PackWriter, simd_defines, simd_helpers
from fpik_codegen.codegen.backends.c_tracker.c_plan import (
    LANES,
    TrackerPlan,
    copy_lines,
    direction_lines,
)
from fpik_codegen.codegen.backends.c_tracker.c_solver_api import ApiWriter
from fpik_codegen.codegen.backends.c_tracker.c_solver_header import HeaderWriter
from fpik_codegen.codegen.backends.c_tracker.c_solver_helpers import runtime_context
from fpik_codegen.codegen.backends.c_tracker.c_text import (
    BODY,
    CFunctionText,
    comment_lines,
    signature,
    wrap_expression,
    wrap_words,
)
from fpik_codegen.codegen.backends.c_tracker.c_turn import (
    COS_TAYLOR,
    REFRESH,
    SIN_TAYLOR,
    SMALL_COS_TAYLOR,
    SMALL_SIN_TAYLOR,
    TURN_MAX,
    TurnWriter,
    turn_helper,
    turn_operations,
    turn_plan,
    vector_turn_helper,
)
from fpik_codegen.codegen.emitters.c_kinematics import CNames, operation_count
from fpik_codegen.codegen.emitters.common import ArmContext, header_lines, joint_units
from fpik_codegen.codegen.functions import CseFunction, Output, cse_outputs, select
from fpik_codegen.codegen.gain_bound import task_null_space
from fpik_codegen.codegen.printers import CPrinter
from fpik_codegen.codegen.render import RenderedFile, render
from fpik_codegen.codegen.target import Target
from fpik_codegen.settings import (
    DEFAULT_ITERATIONS,
    DIVERGENCE_FLOOR,
    DIVERGENCE_RATIO,
    GN_DAMPING,
    GN_MAX_STEP,
    PAPER_A,
    PAPER_D,
    Limits,
    Method,
    Predictor,
    SolverVariant,
    Task,
)
from fpik_codegen.solver.checks import DOUBLE_MAX, FLOAT_MAX, reference_bound
from fpik_codegen.solver.newton import MOMENTUM_DECAY
from fpik_codegen.solver.results import C_STATUS_CODES as STATUS_CODES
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


class SolverWriter:
    """Builds the C of one solver (header blocks and source functions)."""

    def __init__(
        self,
        context: ArmContext,
        printer: CPrinter,
        solver: SolverSpec,
        bound: float | None,
        null_space: bool = False,
        target: Target = Target.HOST,
    ) -> None:
        spec = context.spec
        #: host: with the batch file's packs and lanes; embedded: the scalar tracker only
        self.target_kind = target
        self.context = context
        self.printer = printer
        self.solver = solver
        self.bound = bound
        self.names = CNames(spec.name)
        self.arm = spec.name
        self.n = context.n
        self.dim = 3 * len(solver.points)
        self.prefix = f"{spec.name}_{solver.name}"
        self.macro = self.prefix.upper()
        self.real = self.names.real
        self.plain = solver.variant is SolverVariant.PLAIN
        self.has_params = bool(spec.parameters)
        self.P = f"const {self.names.params} *p" if self.has_params else ""
        self.PA = ", p" if self.has_params else ""
        self.weights = solver.weights or tuple(1.0 for _ in solver.points)
        self.limits = [(j, joint.limits) for j, joint in enumerate(spec.joints) if joint.limits]
        self.status = f"{self.arm}_fp_status"
        self.config = f"{self.arm}_fp_config"
        self.report = f"{self.arm}_fp_report"
        self.lane = f"{self.prefix}_lane"
        self.plan = TrackerPlan(
            arm=self.arm,
            macro=self.names.macro,
            prefix=self.prefix,
            real=self.real,
            params=self.names.params if self.has_params else None,
            default_params=self.names.default,
            n=self.n,
            dim=self.dim,
            points=tuple(solver.points),
            weights=tuple(self.weights),
            limits=tuple((j, float(lo), float(hi)) for j, (lo, hi) in self.limits),
            plain=self.plain,
            bound=bound,
            method=solver.method,
            target=target,
            literal=printer.literal,
        )
        #: several points (transposed): one CSE'd function for the whole task, so the points
        #: share their sin/cos and products instead of one generated call per point
        self.task = (
            task_function(context, solver) if len(solver.points) > 1 and not self.plain else None
        )
        #: the task's kinematics with turned sin/cos (None: call the kinematics as they are)
        self.turning = self._turn_writer()
        #: the Gauss-Newton step (method: gauss_newton), else None (eq. 1)
        self.newton = (
            NewtonWriter(self._newton_plan(null_space))
            if solver.method is Method.GAUSS_NEWTON
            else None
        )
        #: track_batch on vectors (turned eq. 1 solvers; Gauss-Newton lanes are scalar)
        vectors = self.newton is None and target is Target.HOST
        self.pack = (
            PackWriter(self.plan, self.turning, printer)
            if vectors and self.turning is not None
            else None
        )
        #: the public functions over the arm's runtime, and the batch source's functions
        self.api = ApiWriter(
            self.plan, self.inputs_ok, None if self.pack is None else self.pack.guard
        )

    def _newton_plan(self, null_space: bool) -> NewtonPlan:
        rows = tuple(w for w in self.weights for _ in range(3))
        limits = tuple((j, float(lo), float(hi)) for j, (lo, hi) in self.limits)
        return NewtonPlan(
            prefix=self.prefix,
            inline=self.inline,
            real=self.real,
            state=self.state,
            config=self.config,
            n=self.n,
            dim=self.dim,
            cg_steps=self.solver.resolved_cg_steps(self.n),
            null_space=null_space,
            row_weights=rows,
            limits=limits,
            literal=self.lit,
            sqrt=self.printer.function("sqrt"),
        )

    def inputs_ok(self, cfg: str) -> str:
        """The C call that checks the inputs of a public function (``cfg``: the config
        pointer's expression): the arm's checks, and a Gauss-Newton solver's own settings."""
        if self.newton is None:
            return f"{self.arm}_fp_inputs_ok({cfg}{self.PA})"
        return f"{self.prefix}_inputs_ok({cfg}{self.PA})"

    def gn_ok(self) -> CFunctionText:
        assert self.newton is not None
        checks = [f"{self.arm}_fp_inputs_ok(cfg{self.PA})", *self.newton.checks()]
        return CFunctionText(
            (
                "/* The arm's input checks and this solver's Gauss-Newton settings (finite,",
                " * damping >= 0, max_step > 0, avoid >= 0). */",
            ),
            tuple(
                signature(
                    f"static int {self.prefix}_inputs_ok",
                    self.args(f"const {self.config} *cfg", "P"),
                )
            ),
            tuple(wrapped_checks(checks)),
        )

    def _turn_writer(self) -> TurnWriter | None:
        task = self.task
        if task is None and len(self.solver.points) == 1:
            kind = "position" if self.plain else "position_jacobian"
            wanted = f"{kind}_{self.solver.points[0]}"
            task = next(f for f in self.context.functions if f.name == wanted)
        plan = None if task is None else turn_plan(task, self.context.model.q)
        if plan is None:
            return None
        joints = tuple(j.identifier for j in self.context.spec.joints)
        return TurnWriter(
            plan, self.printer, self.prefix, self.arm, self.names.macro, self.real, joints
        )

    # -- helpers ------------------------------------------------------------------------------
    def lit(self, value: float) -> str:
        return self.printer.literal(value)

    def reference_bound(self) -> str:
        """The largest divergence reference, as a literal (:func:`~fpik_codegen.solver.checks.
        reference_bound`: beyond it a squared error could overflow; the Python solver and
        load_solver refuse the same inputs)."""
        largest = FLOAT_MAX if self.printer.precision == "float" else DOUBLE_MAX
        return self.lit(reference_bound(self.dim, DIVERGENCE_RATIO, largest))

    def code(self, label: str) -> str:
        return f"{self.names.macro}_FP_{label}"

    def args(self, *items: str) -> list[str]:
        """Arguments with the parameter pointer inserted where ``P`` stands (dropped if none)."""
        return [a for a in (self.P if item == "P" else item for item in items) if a]

    def weight(self, index: int) -> str | None:
        w = self.weights[index]
        return None if w == 1.0 else self.lit(w)

    def config_default(self) -> str:
        s = self.solver
        newton = self.newton is not None
        a_value = 0.0 if newton else s.resolved_a(self.bound)
        d_value = 0.0 if newton else s.D
        predictor = 1 if s.predictor is Predictor.LINEAR else 0
        clamp = 1 if s.limits is Limits.CLAMP else 0
        fields = [self.lit(a_value), self.lit(d_value), self.lit(0.0), str(s.iterations)]
        fields += [str(predictor), str(clamp)]
        if newton:
            fields += [self.lit(s.damping), self.lit(s.max_step), self.lit(s.limit_avoidance)]
        else:
            fields += [self.lit(GN_DAMPING), self.lit(GN_MAX_STEP), self.lit(0.0)]
        return "{" + ", ".join(fields) + "}"

    def cost(self) -> str:
        costs = {f.name: operation_count(f) for f in self.context.functions}
        kind = "position" if self.plain else "position_jacobian"
        calls = " + ".join(f"{kind}_{p} ({costs[f'{kind}_{p}']})" for p in self.solver.points)
        if self.task is not None:
            calls = f"{self.prefix}_task, all points at once ({operation_count(self.task)})"
        if self.turning is not None:
            plan = self.turning.plan
            ops = replace(operation_count(plan.function), trig=0)
            angles = len(plan.angles)
            small_mul, small_add = turn_operations(SMALL_SIN_TAYLOR, SMALL_COS_TAYLOR)
            mul, add = turn_operations(SIN_TAYLOR, COS_TAYLOR)
            calls = (
                f"{self.prefix}_task ({ops}, sin/cos read from sc) after turning its {angles}"
                f" angle{'s' if angles > 1 else ''} ({small_mul} mul, {small_add} add and the"
                f" change each for a change below 2^-9, else {mul} mul, {add} add; every"
                f" {REFRESH}th update and a change of TURN_MAX or more: sin + cos)"
            )
        n, dim = self.n, self.dim
        if self.newton is not None:
            # the step, q0 + dq (n add), the residual (dim sub, dim squares, dim - 1 add, sqrt)
            mul, add, div, sqrt = self.newton.operations()
            total = (
                f"about {mul + dim} mul, {add + n + 2 * dim - 1} add, {div} div, {sqrt + 1} sqrt"
            )
            return f"{calls}; then {total} ({self.newton.cost()})"
        weighted = sum(1 for i in range(len(self.solver.points)) if self.weight(i))
        mul, add = dim + n, (dim - 1) + dim + n
        if self.plain:
            mul += weighted * 3
        else:
            mul += weighted * (3 + 3 * n) + dim * n
            add += dim * (n - 1) + (dim // 3 - 1) * n
        return f"{calls}; then {mul} mul, {add} add, 1 sqrt"

    def step_cost(self) -> str:
        """What a track step costs besides its iterations: its start (the residual at the last
        result, the predictor) and the written result."""
        n, dim = self.n, self.dim
        residual = f"{dim} mul, {2 * dim - 1} add, 1 sqrt"
        if self.newton is not None:
            null = self.newton.plan.null_space
            predictor = f"{n} mul, {3 * n} add" if null else f"{n} add"
            moved = "its damping target"
        else:
            predictor = f"{n} mul, {n} add"
            moved = "the start" + (", then the turn of the angles" if self.turning else "")
        s = self.solver
        return (
            f"the residual at its start ({residual}; with the linear predictor also {predictor}"
            f" for {moved}), then up to cfg->max_iter iterations ({s.iterations} by default),"
            " each costing the operations above; a rejected candidate costs one evaluation"
            " of the task's kinematics at the next start"
        )

    # -- header --------------------------------------------------------------------------------
    @property
    def inline(self) -> str:
        """The storage of the iteration's helpers: inlined (forced where the compiler allows) so
        that one trajectory's state stays in registers."""
        return f"{self.names.macro}_FP_INLINE"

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

    @property
    def state(self) -> str:
        return f"{self.prefix}_state"

    def functions(self) -> list[CFunctionText]:
        """The functions of ``<name>_solver.c``: the scalar tracker, and ``track_batch`` one
        trajectory at a time (replaced by the batch file's packs and lanes where it is built)."""
        if self.turning is not None:
            params = self.names.params if self.has_params else None
            turning = self.turning
            out = [turning.trig(), turning.turn()]
            out.append(turning.task(params, self.names.default, self.dim, not self.plain))
        else:
            out = [] if self.task is None else [self.task_text()]
        out += [self.kinematics(), self.residual()]
        if self.newton is None:
            out.append(self.direction())
        else:
            out += [*self.newton.functions(), self.gn_ok()]
        out += [self.iterate(), self.begin(), self.open(), self.start_step(), self.finish()]
        out += [self.follow(), self.api.limit()]
        if self.solver.task is Task.POSE:
            out.append(self.target())
        out += [self.api.solve(), self.api.solve_restarts()]
        one_at_a_time = self.api.track_batch_report(batch=False)
        if self.target_kind is Target.HOST:
            one_at_a_time = replace(
                one_at_a_time, before=(f"#ifndef {self.names.macro}_FP_BATCH",), after=("#endif",)
            )
        out += [one_at_a_time, self.api.track_batch()]
        out += [self.api.track_report(), self.api.track(), self.api.divergence_limits()]
        return out

    def batch_functions(self) -> list[CFunctionText]:
        """The functions of ``<name>_solver_batch.c``: interleaved scalar lanes, the vector
        packs where the solver has them, and the ``track_batch_report`` that runs them."""
        lanes = [self.api.advance(), self.api.run()]
        if self.pack is None:
            return [*lanes, self.api.track_batch_report(batch=True)]
        # the scalar lanes are compiled where the pack path is not
        first, last = lanes
        lanes = [
            replace(first, before=(f"#if !{self.pack.guard}",)),
            replace(last, after=("#endif",)),
        ]
        return [*lanes, *self.pack.functions(), self.api.track_batch_report(batch=True)]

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
            tuple(signature(f"{self.inline} void {self.prefix}_task", args)),
            tuple(body),
        )

    def kinematics(self) -> CFunctionText:
        kind = "position" if self.plain else "position_jacobian"
        body = []
        jac = [] if self.plain else ["st->jac"]
        if self.turning is not None:
            body += signature(
                f"{self.prefix}_task", ["st->q", "st->sc" + self.PA, "st->pos", *jac], ";"
            )
        elif self.task is not None:
            body += signature(f"{self.prefix}_task", ["st->q" + self.PA, "st->pos", *jac], ";")
        direct = self.task is None and self.turning is None
        for i, point in enumerate(self.solver.points if direct else ()):
            call = f"{self.arm}_{kind}_{point}"
            outs = [f"st->pos + {3 * i}"]
            if not self.plain:
                outs.append(f"st->jac + {3 * i * self.n}")
            body += signature(call, ["st->q" + self.PA, *outs], ";")
        return CFunctionText(
            (
                f"/* Kinematics of the solver's points at st->q: stacked positions"
                f"{'' if self.plain else ' and Jacobians'}. */",
            ),
            tuple(
                signature(
                    f"{self.inline} void {self.prefix}_kinematics",
                    self.args(f"{self.state} *st", "P"),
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
                    f"{self.inline} {self.real} {self.prefix}_residual",
                    [f"{self.state} *st", f"const {self.real} x[{self.dim}]"],
                )
            ),
            tuple(body),
        )

    def direction_lines(self, real: str, state: str) -> list[str]:
        return direction_lines(self.plan, real, state)

    def direction(self) -> CFunctionText:
        real, n = self.real, self.n
        body = self.direction_lines(real, "st")
        what = "e_w" if self.plain else "J_w^T e_w"
        return CFunctionText(
            (f"/* The step direction d = {what} at the accepted iterate, unrolled. */",),
            tuple(
                signature(
                    f"{self.inline} void {self.prefix}_direction",
                    [f"const {self.state} *st", f"{real} d[{n if not self.plain else self.dim}]"],
                )
            ),
            tuple(body),
        )

    @staticmethod
    def _copy(target: str, source: str, count: int) -> list[str]:
        return copy_lines(target, source, count)

    def _finite(self, array: str, count: int, then: list[str]) -> list[str]:
        """``if (!(every entry of array is finite)) { then }``, unrolled."""
        tests = [f"isfinite({array}[{i}])" for i in range(count)]
        return [
            *wrap_words(tests, "if (!(", "    && ", " && ", ")) {", BODY),
            *("    " + line for line in then),
            "}",
        ]

    def _trig_update(self, indent: str = "") -> list[str]:
        """st->sc at st->q from sc0 at q0: exact at every REFRESH-th update, else turned."""
        if self.turning is None:
            return []
        lines = [
            f"if (st->turns == {REFRESH - 1}) {{",
            f"    {self.prefix}_trig(st->q, st->sc);",
            "} else {",
            f"    {self.prefix}_turn(q0, st->q, sc0, st->sc);",
            "}",
        ]
        return [indent + line for line in lines]

    @staticmethod
    def _count_turn() -> str:
        """One more update of st->sc: back to 0 after the REFRESH-th (which _trig_update
        evaluated)."""
        return f"st->turns = st->turns == {REFRESH - 1} ? 0 : st->turns + 1;"

    def _step_lines(self, real: str, n: int, m: str, d_size: int, sqrt: str) -> list[str]:
        """The iteration's step from the accepted iterate (q0: its copy) to the candidate st->q:
        eq. 1 through F, or the Gauss-Newton step (the predicted motion used once)."""
        if self.newton is not None:
            return [
                f"{self.prefix}_gn_step(st, cfg, d);",
                *self._copy("q0", "st->q", n),
                *(f"st->q[{j}] = q0[{j}] + d[{j}];" for j in range(n)),
                *(f"st->v[{j}] = {self.lit(0.0)};" for j in range(n)),
            ]
        return [
            f"{self.prefix}_direction(st, d);",
            *self._copy("q0", "st->q", n),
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
                [*self._copy("st->q", "q0", n), f"*stop = {self.code('DIVERGED')};", "return 0;"],
            ),
            *self._copy("sc0", "st->sc", size),
            *self._trig_update(),
            f"{self.prefix}_kinematics(st{self.PA});",
            f"err = {self.prefix}_residual(st, x);",
            "if (!(err <= limit)) {",
            "    /* drop the candidate: the accepted joints and sin/cos; their kinematics are",
            "     * recomputed, bit for bit, before they are used again (start_step) */",
            *("    " + line for line in self._copy("st->q", "q0", n)),
            *("    " + line for line in self._copy("st->sc", "sc0", size)),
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
                    f"{self.inline} int {self.prefix}_iterate",
                    self.args(
                        f"{self.state} *st",
                        f"const {real} x[{self.dim}]",
                        f"{real} limit",
                        "P",
                        f"const {self.config} *cfg",
                        f"{self.status} *stop",
                    ),
                )
            ),
            tuple(body),
        )

    def begin(self) -> CFunctionText:
        n = self.n
        body = [*self._copy("st->q", "q0", n), "st->k = 0;", "st->stale = 0;"]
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
                    f"static int {self.prefix}_begin",
                    self.args(
                        f"{self.state} *st",
                        f"const {self.real} q0[{n}]",
                        f"const {self.real} x[{self.dim}]",
                        "P",
                    ),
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
                    f"static int {self.prefix}_open",
                    self.args(
                        f"{self.lane} *ln",
                        "size_t steps",
                        f"const {real} *x",
                        f"const {real} q0[{n}]",
                        "P",
                    ),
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
                *("    " + line for line in self._copy("q0", "st->q", n)),
                *("    " + line for line in self._copy("sc0", "st->sc", size)),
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
                    f"{self.inline} void {self.prefix}_start_step",
                    self.args(
                        f"{self.state} *st",
                        "size_t k",
                        f"const {real} x[{self.dim}]",
                        f"const {real} *q_traj",
                        "P",
                        f"const {self.config} *cfg",
                    ),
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
                    f"{self.inline} void {self.prefix}_start_step",
                    self.args(
                        f"{self.state} *st",
                        "size_t k",
                        f"const {real} x[{self.dim}]",
                        f"const {real} *q_traj",
                        "P",
                        f"const {self.config} *cfg",
                    ),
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
                    f"{self.inline} void {self.prefix}_finish",
                    [
                        f"const {self.state} *st",
                        "size_t k",
                        f"{self.real} *q_traj",
                        f"{self.real} *err",
                        f"{self.report} *reports",
                        f"{self.status} status",
                    ],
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
                    f"static {self.status} {self.prefix}_follow",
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
                    f"void {self.prefix}_target",
                    [f"const {self.real} T[16]", f"{self.real} x[{self.macro}_DIM]"],
                )
            ),
            tuple(body),
        )

    def header(self) -> HeaderWriter:
        """The header's writer, given this solver's plan and what it computed."""
        return HeaderWriter(
            plan=self.plan,
            solver=self.solver,
            units=joint_units(self.context),
            iteration_cost=self.cost(),
            step_cost=self.step_cost(),
            config_default=self.config_default(),
            null_space=None if self.newton is None else self.newton.plan.null_space,
            vectors=self.pack is not None,
            batch_args=(self.api.batch_args(False), self.api.batch_args(True)),
            limits_args=self.api.limits_args(),
        )


def render_c_solvers(
    context: ArmContext, precision: str, target: Target = Target.HOST
) -> tuple[RenderedFile, ...]:
    """The solver header and source (and, for the host, the batch source), or nothing if the
    arm file defines no solvers."""
    spec = context.spec
    if not spec.solvers:
        return ()
    names = CNames(spec.name)
    printer = CPrinter(precision=precision)
    bounds = context.bounds  # computed once by the pipeline
    writers = []
    for s in spec.solvers:
        bound = bounds[s.name]
        null_space = s.method is Method.GAUSS_NEWTON and task_null_space(spec, s)
        writers.append(
            SolverWriter(context, printer, s, bound.value if bound else None, null_space, target)
        )
    lit = printer.literal
    arm = spec.name
    limits = tuple(
        (j, float(joint.limits[0]), float(joint.limits[1]))
        for j, joint in enumerate(spec.joints)
        if joint.limits
    )
    sqrt = printer.function("sqrt")
    parameters = tuple(p.name for p in spec.parameters)
    common = {
        "header": comment_lines(header_lines(context)),
        "arm": arm,
        "names": names,
        "precision": precision,
        "status_codes": STATUS_CODES,
        "kinematics_header": header_file(arm),
        "config_default": "{"
        + ", ".join(
            [lit(PAPER_A), lit(PAPER_D), lit(0.0), str(DEFAULT_ITERATIONS), "0", "0"]
            + [lit(GN_DAMPING), lit(GN_MAX_STEP), lit(0.0)]
        )
        + "}",
        "newton": any(w.newton is not None for w in writers),
        "ratio": f"{DIVERGENCE_RATIO:g}",
        "floor": f"{DIVERGENCE_FLOOR:g}",
    }
    header_solvers = [w.header().blocks() for w in writers]
    runtime = runtime_context(names, lit, sqrt, parameters, limits, context.n)
    helpers: list[CFunctionText] = []
    defines = [
        "/* No fused multiply-adds unless asked for: clang would contract a * b + c where the CPU",
        " * has FMA (gcc does not under -std=c99), and the vector and scalar paths (track_batch,",
        " * track) are to round alike. */",
        "#if defined(__clang__)",
        "#pragma STDC FP_CONTRACT OFF",
        "#endif",
        *_inline_defines(names.macro, target),
    ]
    batch_defines = [
        "/* Trajectories track_batch runs interleaved in one thread. */",
        f"#ifndef {names.macro}_FP_LANES",
        f"#define {names.macro}_FP_LANES {LANES}",
        "#endif",
    ]
    batch_helpers: list[CFunctionText] = []
    if any(w.turning is not None for w in writers):
        helpers.append(turn_helper(arm, names.macro, names.real, printer))
        defines += [
            "/* The largest change of an angle per iteration that is turned (see",
            f" * {arm}_fp_turn); 0 evaluates sin and cos at every iterate. */",
            f"#ifndef {names.macro}_FP_TURN_MAX",
            f"#define {names.macro}_FP_TURN_MAX {lit(TURN_MAX)}",
            "#endif",
        ]
        if any(w.pack is not None for w in writers):
            batch_defines += simd_defines(arm, names.macro, names.real, precision)
            vturn = vector_turn_helper(arm, names.macro, names.real, printer)
            batch_helpers += simd_helpers(arm, names.macro, names.real, precision, vturn)
    solvers = [
        {
            "name": w.solver.name,
            "variant": w.solver.variant.value,
            "dim": w.dim,
            "lane": w.lane_struct(),
            "config": (
                f"static const {arm}_fp_config {w.prefix}_config = {w.macro}_CONFIG_DEFAULT;"
            ),
            "functions": w.functions(),
        }
        for w in writers
    ]
    files = [
        render(
            "c/solver.h.jinja",
            solver_header(arm),
            guard=f"{names.macro}_SOLVER_H",
            solvers=header_solvers,
            **common,
        ),
        render(
            "c/solver.c.jinja",
            solver_source(arm),
            include=solver_header(arm),
            batch=solver_batch(arm) if target is Target.HOST else None,
            helpers=helpers,
            defines=defines,
            solvers=solvers,
            **runtime,
            **common,
        ),
    ]
    if target is Target.HOST:
        batches = [{"name": w.solver.name, "functions": w.batch_functions()} for w in writers]
        files.append(
            render(
                "c/solver_batch.c.jinja",
                solver_batch(arm),
                include=solver_source(arm),
                api=solver_header(arm),
                helpers=batch_helpers,
                defines=batch_defines,
                solvers=batches,
                **common,
            )
        )
    return tuple(files)


def _inline_defines(macro: str, target: Target) -> list[str]:
    """``<NAME>_FP_INLINE``, the storage of the iteration's helpers: forced inline on the host
    (one trajectory's state stays in registers), left to the compiler on a microcontroller."""
    if target is Target.EMBEDDED:
        return [
            "/* The iteration's helpers: the compiler weighs speed against code size (define",
            " * this as 'static inline __attribute__((always_inline))' for speed). */",
            f"#ifndef {macro}_FP_INLINE",
            f"#define {macro}_FP_INLINE static inline",
            "#endif",
        ]
    return [
        "/* The iteration's helpers are inlined, forced where the compiler allows it, so that",
        " * one trajectory's state can stay in registers (track, solve); define it as",
        " * 'static inline' to let the compiler weigh speed against code size. */",
        f"#ifndef {macro}_FP_INLINE",
        "#if defined(__GNUC__)",
        f"#define {macro}_FP_INLINE static inline __attribute__((always_inline))",
        "#else",
        f"#define {macro}_FP_INLINE static inline",
        "#endif",
        "#endif",
    ]
