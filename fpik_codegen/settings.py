"""The solver vocabulary and the paper's defaults: one place for each, shared by the arm-file
reader, the emitters, the Python solver and the C tracker wrapper. Standard library only."""

from __future__ import annotations

from enum import Enum

#: Table 1 of the paper: the gain A of eq. 1 ...
PAPER_A = -1.0
#: ... and D of the paper's F(xi) = xi/2 + D (no effect on the iterates; PAPER-NOTES.md).
PAPER_D = 0.3
#: Iterations per target of ``track`` (and the ``max_iter`` of a generated solver's ``solve``).
DEFAULT_ITERATIONS = 10
#: Divergence limit, in units of the reference error e_ref (see fpik_codegen.solver.loop).
DIVERGENCE_RATIO = 100.0
#: Lower bound on e_ref [m], so that a start at the target does not make every rounding error
#: count as divergence.
DIVERGENCE_FLOOR = 1e-9


class SolverVariant(Enum):
    """The step rule. ``PLAIN`` and ``TRANSPOSED`` are eq. 1; the others are baselines."""

    PLAIN = "plain"
    TRANSPOSED = "transposed"
    PSEUDOINVERSE = "pseudoinverse"
    DLS = "dls"

    @property
    def is_fixed_point(self) -> bool:
        """True for the eq. 1 variants, which use A and F (the only ones an arm file may name)."""
        return self in (SolverVariant.PLAIN, SolverVariant.TRANSPOSED)

    @property
    def needs_jacobian(self) -> bool:
        return self is not SolverVariant.PLAIN


class Predictor(Enum):
    """Warm start of track step k: NONE from q[k-1]; LINEAR from 2 q[k-1] - q[k-2] (k >= 2)."""

    NONE = "none"
    LINEAR = "linear"
