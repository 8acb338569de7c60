"""What the writers of one solver's scalar C share, built once: the frozen :class:`SolverParts`
(the :class:`~.c_plan.TrackerPlan`, the solver's spec, the printer, the arm, and the optional
pieces: the task's CSE'd kinematics, the turn of sin/cos, the Gauss-Newton step), and
:class:`PartsWriter`, the base of the task, iteration, step and cost writers, which read only it."""

from __future__ import annotations

from dataclasses import dataclass

from fpik_codegen.codegen.backends.c_tracker.c_newton import NewtonWriter
from fpik_codegen.codegen.backends.c_tracker.c_plan import TrackerPlan
from fpik_codegen.codegen.backends.c_tracker.c_turn import REFRESH, TurnWriter
from fpik_codegen.codegen.emitters.c_kinematics import CNames
from fpik_codegen.codegen.emitters.common import ArmContext
from fpik_codegen.codegen.functions import CseFunction
from fpik_codegen.codegen.printers import CPrinter
from fpik_codegen.codegen.target import Target
from fpik_codegen.codegen.wrap import BODY, wrap_words
from fpik_codegen.settings import DIVERGENCE_RATIO
from fpik_codegen.solver.checks import reference_bound
from fpik_codegen.spec.arm import SolverSpec


@dataclass(frozen=True)
class SolverParts:
    """One solver's inputs to its writers, decided once by :class:`~.c_solver.SolverWriter`."""

    plan: TrackerPlan
    solver: SolverSpec
    printer: CPrinter
    context: ArmContext
    #: several points (transposed): one CSE'd function for the whole task, else None
    task: CseFunction | None
    #: the task's kinematics with turned sin/cos (None: call the kinematics as they are)
    turning: TurnWriter | None
    #: the Gauss-Newton step (method: gauss_newton), else None (eq. 1)
    newton: NewtonWriter | None


class PartsWriter:
    """A writer of some of one solver's C functions: it reads the solver's frozen parts only
    (the names below are the plan's, spelt as the C they go into)."""

    def __init__(self, parts: SolverParts) -> None:
        self.parts = parts
        self.plan = parts.plan

    @property
    def solver(self) -> SolverSpec:
        return self.parts.solver

    @property
    def printer(self) -> CPrinter:
        return self.parts.printer

    @property
    def context(self) -> ArmContext:
        return self.parts.context

    @property
    def task(self) -> CseFunction | None:
        return self.parts.task

    @property
    def turning(self) -> TurnWriter | None:
        return self.parts.turning

    @property
    def newton(self) -> NewtonWriter | None:
        return self.parts.newton

    @property
    def names(self) -> CNames:
        return CNames(self.plan.arm)

    @property
    def arm(self) -> str:
        return self.plan.arm

    @property
    def prefix(self) -> str:
        return self.plan.prefix

    @property
    def macro(self) -> str:
        """The solver's macro prefix (``PAPER_ARM_TOOL``)."""
        return self.plan.prefix.upper()

    @property
    def real(self) -> str:
        return self.plan.real

    @property
    def n(self) -> int:
        return self.plan.n

    @property
    def dim(self) -> int:
        return self.plan.dim

    @property
    def plain(self) -> bool:
        return self.plan.plain

    @property
    def has_params(self) -> bool:
        return self.plan.params is not None

    @property
    def PA(self) -> str:
        return self.plan.pa

    @property
    def limits(self) -> tuple[tuple[int, float, float], ...]:
        return self.plan.limits

    @property
    def bound(self) -> float | None:
        return self.plan.bound

    @property
    def target_kind(self) -> Target:
        return self.plan.target

    @property
    def state(self) -> str:
        return self.plan.state

    @property
    def lane(self) -> str:
        return self.plan.lane

    @property
    def status(self) -> str:
        return self.plan.status

    @property
    def config(self) -> str:
        return self.plan.config

    @property
    def report(self) -> str:
        return self.plan.report

    @property
    def inline(self) -> str:
        return self.plan.inline

    def lit(self, value: float) -> str:
        return self.plan.literal(value)

    def code(self, label: str) -> str:
        return self.plan.code(label)

    def args(self, *items: str) -> list[str]:
        return self.plan.args(*items)

    def weight(self, point: int) -> str | None:
        return self.plan.weight(point)

    def reference_bound(self) -> str:
        """The largest divergence reference, as a literal (:func:`~fpik_codegen.solver.checks.
        reference_bound`: beyond it a squared error could overflow; the Python solver and
        load_solver refuse the same inputs)."""
        largest = self.printer.spelling.largest
        return self.lit(reference_bound(self.dim, DIVERGENCE_RATIO, largest))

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
