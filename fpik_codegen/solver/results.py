"""Result types and status codes of the fixed-point solver (shared with the generated C solvers).

Every array is NumPy float64 (joints [rad], errors [m]) or int64 (iteration counts).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


class Status(Enum):
    CONVERGED = "converged"  # error <= tol
    MAX_ITER = "max_iter"  # iteration budget used up, error > tol, nothing diverged
    DIVERGED = "diverged"  # non-finite iterate or error past the divergence limit


#: Integer status codes (in arrays, and returned by the generated C solvers): code -> Status.
STATUS_CODES = (Status.CONVERGED, Status.MAX_ITER, Status.DIVERGED)
CONVERGED_CODE, MAX_ITER_CODE, DIVERGED_CODE = 0, 1, 2
#: Status codes of the generated C solvers: the Python solver's codes, then BAD_INPUT (only C can be
#: handed NaN); the order is the severity used by track.
C_STATUS_CODES: tuple[tuple[str, int], ...] = (
    *((status.name, code) for code, status in enumerate(STATUS_CODES)),
    ("BAD_INPUT", len(STATUS_CODES)),
)


@dataclass(frozen=True)
class SolveResult:
    """One solve. ``q`` (n,) [rad]; ``error`` = ||f(q) - x|| [m]; ``converged`` = error <= tol."""

    q: FloatArray
    converged: bool
    iterations: int
    error: float
    status: Status


@dataclass(frozen=True)
class BatchSolveResult:
    """B independent solves: ``q`` (B, n); ``converged``, ``iterations``, ``error`` (B,)."""

    q: FloatArray
    converged: BoolArray
    iterations: IntArray
    error: FloatArray
    status: tuple[Status, ...]

    def __len__(self) -> int:
        return len(self.status)

    def __getitem__(self, index: int) -> SolveResult:
        return SolveResult(
            self.q[index].copy(),
            bool(self.converged[index]),
            int(self.iterations[index]),
            float(self.error[index]),
            self.status[index],
        )

    @property
    def all_converged(self) -> bool:
        return bool(np.all(self.converged))


@dataclass(frozen=True)
class TrackResult:
    """A tracked trajectory of N steps: ``q`` (N, n) [rad], ``error`` (N,) [m] after each step,
    ``iterations`` (N,), ``converged`` (N,) (error <= tol), ``status`` (N,), and the divergence
    limit [m] that was used. Summary properties: max/RMS error, iteration count, divergence."""

    q: FloatArray
    error: FloatArray
    iterations: IntArray
    converged: BoolArray
    status: tuple[Status, ...]
    divergence_limit: float

    @property
    def max_error(self) -> float:
        return float(np.max(self.error))

    @property
    def rms_error(self) -> float:
        return float(np.sqrt(np.mean(self.error**2)))

    @property
    def total_iterations(self) -> int:
        return int(np.sum(self.iterations))

    @property
    def all_converged(self) -> bool:
        return bool(np.all(self.converged))

    @property
    def diverged(self) -> bool:
        return Status.DIVERGED in self.status

    @property
    def first_divergence(self) -> int | None:
        """Index of the first DIVERGED step, or None."""
        return self.status.index(Status.DIVERGED) if self.diverged else None
