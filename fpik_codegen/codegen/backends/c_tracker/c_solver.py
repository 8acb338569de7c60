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

This module decides each solver's :class:`~.c_plan.TrackerPlan` and :class:`~.c_parts.SolverParts`
once and composes the writers of its hot path (:mod:`.c_task`, :mod:`.c_iteration`,
:mod:`.c_step`, :mod:`.c_cost`); :mod:`.c_solver_api` writes its public functions and batch
lanes, :mod:`.c_solver_header` its header blocks, :mod:`.c_pack` its vector packs. What every
solver shares (checks, reports, limits, seeds, and solve, solve_restarts, track, track_batch,
limits over a solver's table) is static C in ``templates/c/runtime.c.jinja``, as are the arm's
turn (``c/turn.c.jinja``) and SIMD helpers (``c/simd.c.jinja``), each written once per arm; the
other templates loop over lines.
"""

from __future__ import annotations

from dataclasses import replace

from fpik_codegen.catalogue import c_header_file as header_file
from fpik_codegen.catalogue import solver_batch_file as solver_batch
from fpik_codegen.catalogue import solver_header_file as solver_header
from fpik_codegen.catalogue import solver_source_file as solver_source
from fpik_codegen.codegen.backends.c_tracker.c_cost import CostWriter
from fpik_codegen.codegen.backends.c_tracker.c_iteration import IterationWriter
from fpik_codegen.codegen.backends.c_tracker.c_newton import (
    NewtonPlan,
    NewtonWriter,
    wrapped_checks,
)
from fpik_codegen.codegen.backends.c_tracker.c_pack import PackWriter
from fpik_codegen.codegen.backends.c_tracker.c_parts import SolverParts
from fpik_codegen.codegen.backends.c_tracker.c_plan import (
    LANES,
    TrackerPlan,
)
from fpik_codegen.codegen.backends.c_tracker.c_simd import SimdNames, simd_names
from fpik_codegen.codegen.backends.c_tracker.c_solver_api import ApiWriter
from fpik_codegen.codegen.backends.c_tracker.c_solver_header import HeaderWriter
from fpik_codegen.codegen.backends.c_tracker.c_solver_helpers import runtime_context
from fpik_codegen.codegen.backends.c_tracker.c_step import StepWriter
from fpik_codegen.codegen.backends.c_tracker.c_task import TaskWriter, task_function
from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.backends.c_tracker.c_turn import (
    TURN_MAX,
    TurnHelper,
    TurnWriter,
    turn_helper,
    turn_plan,
    vector_turn_helper,
)
from fpik_codegen.codegen.emitters.c_kinematics import CNames
from fpik_codegen.codegen.emitters.common import ArmContext, header_lines, joint_units
from fpik_codegen.codegen.gain_bound import task_null_space
from fpik_codegen.codegen.printers import CPrinter
from fpik_codegen.codegen.render import RenderedFile, render
from fpik_codegen.codegen.target import Target
from fpik_codegen.codegen.wrap import comment_lines, signature
from fpik_codegen.settings import (
    DEFAULT_ITERATIONS,
    DIVERGENCE_FLOOR,
    DIVERGENCE_RATIO,
    GN_DAMPING,
    GN_MAX_STEP,
    PAPER_A,
    PAPER_D,
    Method,
    SolverVariant,
    Task,
)
from fpik_codegen.solver.results import C_STATUS_CODES as STATUS_CODES
from fpik_codegen.spec.arm import SolverSpec


class SolverWriter:
    """Builds the C of one solver (header blocks and source functions): decides its plan and
    parts once and hands them to the task, iteration, step, cost, API, pack and header writers."""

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
        parts = SolverParts(
            self.plan, solver, printer, context, self.task, self.turning, self.newton
        )
        #: the writers of the scalar tracker, over the frozen parts
        self.tasks = TaskWriter(parts)
        self.iteration = IterationWriter(parts)
        self.steps = StepWriter(parts)
        self.costs = CostWriter(parts)

    def _newton_plan(self, null_space: bool) -> NewtonPlan:
        printer_literal = self.printer.literal
        rows = tuple(w for w in self.weights for _ in range(3))
        limits = tuple((j, float(lo), float(hi)) for j, (lo, hi) in self.limits)
        return NewtonPlan(
            prefix=self.prefix,
            inline=self.plan.inline,
            real=self.real,
            state=self.plan.state,
            config=self.config,
            n=self.n,
            dim=self.dim,
            cg_steps=self.solver.resolved_cg_steps(self.n),
            null_space=null_space,
            row_weights=rows,
            limits=limits,
            literal=printer_literal,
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
                    self.plan.args(f"const {self.config} *cfg", "P"),
                    f"static int {self.prefix}_inputs_ok",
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

    def functions(self) -> list[CFunctionText]:
        """The functions of ``<name>_solver.c``: the scalar tracker, and ``track_batch`` one
        trajectory at a time (replaced by the batch file's packs and lanes where it is built)."""
        if self.turning is not None:
            params = self.names.params if self.has_params else None
            turning = self.turning
            out = [turning.trig(), turning.turn()]
            out.append(turning.task(params, self.names.default, self.dim, not self.plain))
        else:
            out = [] if self.task is None else [self.tasks.task_text()]
        out += [self.tasks.kinematics(), self.tasks.residual()]
        if self.newton is None:
            out.append(self.tasks.direction())
        else:
            out += [*self.newton.functions(), self.gn_ok()]
        steps = self.steps
        out += [self.iteration.iterate(), steps.begin(), steps.open(), steps.start_step()]
        out.append(steps.finish())
        out += [steps.follow(), self.api.limit()]
        if self.solver.task is Task.POSE:
            out.append(steps.target())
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

    def header(self) -> HeaderWriter:
        """The header's writer, given this solver's plan and what it computed."""
        return HeaderWriter(
            plan=self.plan,
            solver=self.solver,
            units=joint_units(self.context),
            iteration_cost=self.costs.cost(),
            step_cost=self.costs.step_cost(),
            config_default=self.costs.config_default(),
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
        "precision": printer.spelling.real,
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
    turn: TurnHelper | None = None  #: the arm's scalar turn, where a solver turns sin/cos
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
    simd: SimdNames | None = None  #: the SIMD helpers and types, where a solver has packs
    if any(w.turning is not None for w in writers):
        turn = turn_helper(arm, names.macro, names.real, printer)
        defines += [
            "/* The largest change of an angle per iteration that is turned (see",
            f" * {arm}_fp_turn); 0 evaluates sin and cos at every iterate. */",
            f"#ifndef {names.macro}_FP_TURN_MAX",
            f"#define {names.macro}_FP_TURN_MAX {lit(TURN_MAX)}",
            "#endif",
        ]
        if any(w.pack is not None for w in writers):
            vturn = vector_turn_helper(arm, names.macro, names.real, printer)
            simd = simd_names(arm, names.macro, names.real, printer, vturn)
    solvers = [
        {
            "name": w.solver.name,
            "variant": w.solver.variant.value,
            "dim": w.dim,
            "lane": w.tasks.lane_struct(),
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
            turn=turn,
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
                simd=simd,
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
