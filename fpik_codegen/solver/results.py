"""Result types and status codes of the fixed-point solver (shared with the generated C solvers).

Every array is NumPy float64 (joints [rad], errors [m]), int64 (iteration counts, status codes)
or bool. Per-step statuses are int64 arrays of :class:`Status` codes, so ``r.status ==
Status.DIVERGED`` is a mask.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


class Status(IntEnum):
    """Outcome of a solve or track step; the value is the code the C solvers return."""

    CONVERGED = 0  # error <= tol
    MAX_ITER = 1  # iteration budget used up, error > tol, nothing diverged
    DIVERGED = 2  # non-finite iterate or error past the divergence limit


#: Integer status codes (in arrays, and returned by the generated C solvers): code -> Status.
STATUS_CODES = (Status.CONVERGED, Status.MAX_ITER, Status.DIVERGED)
CONVERGED_CODE, MAX_ITER_CODE, DIVERGED_CODE = (int(s) for s in STATUS_CODES)
#: Status codes of the generated C solvers: the Python solver's codes, then BAD_INPUT (only C can be
#: handed NaN); the order is the severity used by track.
C_STATUS_CODES: tuple[tuple[str, int], ...] = (
    *((status.name, code) for code, status in enumerate(STATUS_CODES)),
    ("BAD_INPUT", len(STATUS_CODES)),
)


@dataclass(frozen=True)
class SolveResult:
    """One solve. ``q`` (n,) [rad]; ``error`` = ||f(q) - x|| [m]; ``converged`` = error <= tol
    (the solve succeeded); ``iterations``: accepted iterations over every attempt;
    ``limited``: a joint is at or beyond one of its limits at the result; ``restarts``: the
    restarts from seeds tried after the attempt from q0 failed (0: q0's attempt decided)."""

    q: FloatArray
    converged: bool
    iterations: int
    error: float
    status: Status
    limited: bool = False
    restarts: int = 0


@dataclass(frozen=True)
class PoseSolveResult(SolveResult):
    """A pose solve: also the frame origin's ``position_error`` [m] and the ``orientation_error``
    [rad] (the angle of R_target^T R)."""

    position_error: float = 0.0
    orientation_error: float = 0.0


@dataclass(frozen=True)
class BatchSolveResult:
    """B independent solves: ``q`` (B, n); ``converged``, ``iterations``, ``error`` (B,)."""

    q: FloatArray
    converged: BoolArray
    iterations: IntArray
    error: FloatArray
    status: IntArray  #: Status codes (B,)
    limited: BoolArray | None = None

    def __len__(self) -> int:
        return len(self.status)

    def __getitem__(self, index: int) -> SolveResult:
        return SolveResult(
            self.q[index].copy(),
            bool(self.converged[index]),
            int(self.iterations[index]),
            float(self.error[index]),
            Status(int(self.status[index])),
            bool(self.limited[index]) if self.limited is not None else False,
        )

    @property
    def all_converged(self) -> bool:
        return bool(np.all(self.converged))


@dataclass(frozen=True)
class TrackResult:
    """A tracked trajectory of N steps: ``q`` (N, n) [rad], ``error`` (N,) [m] after each step,
    ``iterations`` (N,), ``converged`` (N,) (error <= tol), ``status`` (N,) Status codes, the
    divergence limit [m] that was used, and ``limited`` (N,): a joint at or beyond a limit at the
    end of the step. Summary properties: max/RMS error, iteration count, divergence.

    From ``track_batch`` every array has a leading axis B (one row per trajectory) and
    ``divergence_limit`` is then an array (B,); index it (``r[b]``) for one trajectory."""

    q: FloatArray
    error: FloatArray
    iterations: IntArray
    converged: BoolArray
    status: IntArray
    divergence_limit: float
    limited: BoolArray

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
        return bool(np.any(self.status == Status.DIVERGED))

    @property
    def first_divergence(self) -> int | None:
        """Index of the first DIVERGED step, or None (single trajectories)."""
        hits = np.flatnonzero(self.status == Status.DIVERGED)
        return int(hits[0]) if hits.size else None

    def __len__(self) -> int:
        return len(self.error)

    def trajectory(self, index: int) -> TrackResult:
        """Trajectory ``index`` of a batch result (leading axis B), as a single TrackResult."""
        if self.error.ndim != 2:
            raise ValueError("trajectory() applies to a track_batch result (leading axis B)")
        limits = np.asarray(self.divergence_limit)
        return TrackResult(
            self.q[index],
            self.error[index],
            self.iterations[index],
            self.converged[index],
            self.status[index],
            float(limits[index]),
            self.limited[index],
        )


@dataclass(frozen=True)
class PoseTrackResult(TrackResult):
    """A tracked pose trajectory: also per step the frame origin's ``position_error`` (N,) [m]
    and the ``orientation_error`` (N,) [rad] (the angle of R_target^T R)."""

    position_error: FloatArray = field(default_factory=lambda: np.zeros(0))
    orientation_error: FloatArray = field(default_factory=lambda: np.zeros(0))
