"""What every writer of one C tracker needs, decided once per solver: the frozen
:class:`TrackerPlan` that the scalar writer (:mod:`.c_solver`), the vector packs
(:mod:`.c_pack`) and the header read instead of each other's attributes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from fpik_codegen.codegen.target import Target
from fpik_codegen.codegen.wrap import BODY, wrap_words
from fpik_codegen.settings import Method

LANES = 4  #: trajectories track_batch interleaves on scalars (``<NAME>_FP_LANES``)


@dataclass(frozen=True)
class TrackerPlan:
    """One solver's C tracker: its names, dimensions, weights, limits, bound and method."""

    arm: str  #: the arm's name, the prefix of its C names
    macro: str  #: the arm's macro prefix (``PAPER_ARM``)
    prefix: str  #: ``<arm>_<solver>``
    real: str  #: the arm's real type
    params: str | None  #: the parameter struct's type, None when the arm has no parameters
    default_params: str  #: the parameters' default instance
    n: int  #: joints
    dim: int  #: task rows (3 per point)
    points: tuple[str, ...]
    weights: tuple[float, ...]  #: one per point
    limits: tuple[tuple[int, float, float], ...]  #: the limited joints: index, lower, upper
    plain: bool  #: the plain variant (d = e_w), else transposed (d = J_w^T e_w)
    bound: float | None  #: S, the certified gain bound, where there is one
    method: Method
    target: Target
    literal: Callable[[float], str]  #: a real literal of the arm's precision

    @property
    def status(self) -> str:
        return f"{self.arm}_fp_status"

    @property
    def config(self) -> str:
        return f"{self.arm}_fp_config"

    @property
    def report(self) -> str:
        return f"{self.arm}_fp_report"

    @property
    def lane(self) -> str:
        return f"{self.prefix}_lane"

    @property
    def state(self) -> str:
        return f"{self.prefix}_state"

    @property
    def inline(self) -> str:
        """The storage of the iteration's helpers (``<NAME>_FP_INLINE``): inlined (forced on the
        host) so that one trajectory's state stays in registers."""
        return f"{self.macro}_FP_INLINE"

    @property
    def pa(self) -> str:
        """The parameter pointer as a trailing argument (empty when the arm has none)."""
        return ", p" if self.params else ""

    def code(self, label: str) -> str:
        """A status code's macro (``CONVERGED`` -> ``<NAME>_FP_CONVERGED``)."""
        return f"{self.macro}_FP_{label}"

    def args(self, *items: str) -> list[str]:
        """Arguments with the parameter pointer inserted where ``P`` stands (dropped if none)."""
        pointer = f"const {self.params} *p" if self.params else ""
        return [a for a in (pointer if item == "P" else item for item in items) if a]

    def weight(self, point: int) -> str | None:
        """Point ``point``'s weight as a literal, None for 1."""
        w = self.weights[point]
        return None if w == 1.0 else self.literal(w)


def copy_lines(target: str, source: str, count: int) -> list[str]:
    """``target[i] = source[i];`` for every i, unrolled (so the arrays can live in registers)."""
    return [f"{target}[{i}] = {source}[{i}];" for i in range(count)]


def direction_lines(plan: TrackerPlan, real: str, state: str) -> list[str]:
    """d = e_w (plain) or J_w^T e_w, unrolled, from ``state``'s r and jac (values of type
    ``real``: the scalar type, or a vector of lanes)."""
    n = plan.n
    body: list[str] = []
    if plan.plain:
        for i in range(plan.dim):
            w = plan.weight(i // 3)
            body.append(f"d[{i}] = {state}->r[{i}]{f' * {w}' if w else ''};")
        return body
    for i in range(plan.dim):
        w = plan.weight(i // 3)
        body.append(f"const {real} e{i} = {state}->r[{i}]{f' * {w}' if w else ''};")
    for p, point in enumerate(plan.points):
        w = plan.weight(p)
        body.append(f"/* point '{point}' */")
        for j in range(n):
            terms = [
                f"{state}->jac[{(3 * p + i) * n + j}]{f' * {w}' if w else ''} * e{3 * p + i}"
                for i in range(3)
            ]
            body += wrap_words(
                terms, f"d[{j}] {'=' if p == 0 else '+='} ", "    + ", " + ", ";", BODY
            )
    return body
