"""``load_solver(OUT, name)``: a generated C fixed-point tracker, called from Python.

The arm's ``<name>_kinematics.c`` and ``<name>_solver.c`` are compiled together into one cached
shared library (:mod:`.cbuild`). :meth:`CTracker.track` runs a whole trajectory in one C call and
returns the same :class:`~fpik_codegen.solver.TrackResult` as the Python solver;
:meth:`CTracker.solve` returns a :class:`~fpik_codegen.solver.SolveResult`.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpik_codegen.catalogue import c_header_file as header_file
from fpik_codegen.catalogue import c_source_file as source_file
from fpik_codegen.catalogue import solver_header_file as solver_header
from fpik_codegen.catalogue import solver_source_file as solver_source
from fpik_codegen.manifest import Manifest, SolverEntry, read_manifest, read_verified
from fpik_codegen.runtime.cbuild import build_shared_library
from fpik_codegen.settings import (
    DEFAULT_ITERATIONS,
    DIVERGENCE_FLOOR,
    DIVERGENCE_RATIO,
    PAPER_A,
    PAPER_D,
)
from fpik_codegen.solver.checks import count, finite_array, finite_number
from fpik_codegen.solver.results import (
    C_STATUS_CODES,
    CONVERGED_CODE,
    STATUS_CODES,
    SolveResult,
    Status,
    TrackResult,
)

#: The C status codes beyond the Python solver's (STATUS_CODES): only C can be handed NaN.
_BAD_INPUT = dict(C_STATUS_CODES)["BAD_INPUT"]


class CTracker:
    """A compiled solver of an arm file's ``solvers:`` section.

    Attributes: ``arm``, ``name``, ``points`` (stacked in this order), ``variant``, ``weights``,
    ``n_joints``, ``dim`` (3 x number of points), ``precision``, ``library`` (path).
    """

    def __init__(self, library: Path, manifest: Manifest, solver: SolverEntry) -> None:
        self.library = library
        self.arm: str = manifest.name
        self.name: str = solver.name
        self.points: tuple[str, ...] = solver.points
        self.variant: str = solver.variant
        self.weights: tuple[float, ...] = solver.weights or (1.0,) * len(self.points)
        self.n_joints = manifest.n_joints
        self.dim = 3 * len(self.points)
        self.precision: str = manifest.precision
        self.parameters: dict[str, float] = dict(manifest.parameters)
        real: Any = ctypes.c_float if self.precision == "float" else ctypes.c_double
        self._dtype = np.float32 if self.precision == "float" else np.float64
        lib = ctypes.CDLL(str(library))

        class Config(ctypes.Structure):
            _fields_ = [("A", real), ("D", real), ("tol", real), ("max_iter", ctypes.c_int)]

        class Report(ctypes.Structure):
            _fields_ = [("iterations", ctypes.c_int), ("error", real), ("status", ctypes.c_int)]

        self._config, self._report = Config, Report
        self._report_dtype = np.dtype(
            [("iterations", np.int32), ("error", self._dtype), ("status", np.int32)], align=True
        )
        if self._report_dtype.itemsize != ctypes.sizeof(Report):
            raise RuntimeError("report struct layout differs between numpy and ctypes")
        self._params: Any = None
        params_arg: list[Any] = []
        if self.parameters:
            self._params = type(
                "Params", (ctypes.Structure,), {"_fields_": [(p, real) for p in self.parameters]}
            )
            params_arg = [ctypes.POINTER(self._params)]
        prefix = f"{self.arm}_{self.name}"
        self._solve = getattr(lib, f"{prefix}_solve")
        self._solve.argtypes = [
            ctypes.c_void_p,
            ctypes.c_void_p,
            *params_arg,
            ctypes.POINTER(Config),
            ctypes.POINTER(Report),
        ]
        self._solve.restype = ctypes.c_int
        self._track = getattr(lib, f"{prefix}_track_report")
        self._track.argtypes = [
            ctypes.c_size_t,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_void_p,
            *params_arg,
            ctypes.POINTER(Config),
            ctypes.c_void_p,
        ]
        self._track.restype = ctypes.c_int
        self._positions = []
        for point in self.points:
            position = getattr(lib, f"{self.arm}_position_{point}")
            position.argtypes = [ctypes.c_void_p, *params_arg, ctypes.c_void_p]
            position.restype = None
            self._positions.append(position)

    def __repr__(self) -> str:
        return (
            f"<CTracker {self.arm}/{self.name}: {self.variant}, points {self.points}, "
            f"{self.precision}>"
        )

    def _params_struct(self, params: Mapping[str, float] | None) -> list[Any]:
        if self._params is None:
            if params:
                raise ValueError(f"arm {self.arm!r} has no parameters, got {sorted(params)}")
            return []
        values = dict(self.parameters)
        for key, value in (params or {}).items():
            if key not in values:
                raise ValueError(
                    f"unknown parameter {key!r} for arm {self.arm!r} (known: {', '.join(values)})"
                )
            values[key] = finite_number(value, f"parameter {key!r}")
        return [ctypes.byref(self._params(*(values[p] for p in self.parameters)))]

    def _cfg(self, A: float, D: float, tol: float, max_iter: int) -> Any:  # noqa: N803
        tol = finite_number(tol, "tol")
        if tol < 0.0:
            raise ValueError(f"tol must be >= 0 (metres), got {tol!r}")
        if max_iter > 2**31 - 1:
            raise ValueError(f"the iteration budget must fit a C int, got {max_iter}")
        return self._config(finite_number(A, "A"), finite_number(D, "D"), tol, max_iter)

    def solve(
        self,
        x_target: ArrayLike,
        q0: ArrayLike,
        tol: float = 1e-9,
        max_iter: int = 1000,
        A: float = PAPER_A,  # noqa: N803
        D: float = PAPER_D,  # noqa: N803
        params: Mapping[str, float] | None = None,
    ) -> SolveResult:
        """Solve f(q) = x_target (dim,) [m] from q0 (n,) [rad] in one C call."""
        x = finite_array(
            x_target, "x_target", (self.dim,), f"stacked positions of {self.points}, m"
        )
        q = finite_array(q0, "q0", (self.n_joints,), "start joints").astype(self._dtype)
        cfg = self._cfg(A, D, tol, count(max_iter, "max_iter", 0))
        xs = np.ascontiguousarray(x, dtype=self._dtype)
        q = np.ascontiguousarray(q)
        report = self._report()
        code = self._solve(
            xs.ctypes.data,
            q.ctypes.data,
            *self._params_struct(params),
            ctypes.byref(cfg),
            ctypes.byref(report),
        )
        status = self._status(code)
        return SolveResult(
            q.astype(np.float64),
            status is Status.CONVERGED,
            int(report.iterations),
            float(report.error),
            status,
        )

    def track(
        self,
        x_traj: ArrayLike,
        q0: ArrayLike,
        iterations: int = DEFAULT_ITERATIONS,
        tol: float = 0.0,
        A: float = PAPER_A,  # noqa: N803
        D: float = PAPER_D,  # noqa: N803
        params: Mapping[str, float] | None = None,
    ) -> TrackResult:
        """Track x_traj (N, dim) [m] from q0 (n,) [rad]: the whole trajectory in one C call."""
        x = finite_array(
            x_traj,
            "x_traj",
            (None, self.dim),
            f"N samples of stacked positions of {self.points}, m",
        )
        if len(x) == 0:
            raise ValueError(
                f"x_traj must have at least one sample (shape (N, {self.dim}) with N >= 1)"
            )
        q_start = finite_array(q0, "q0", (self.n_joints,), "start joints")
        cfg = self._cfg(A, D, tol, count(iterations, "iterations", 0))
        steps = len(x)
        xs = np.ascontiguousarray(x, dtype=self._dtype)
        q_start = np.ascontiguousarray(q_start, dtype=self._dtype)
        q_out = np.empty((steps, self.n_joints), dtype=self._dtype)
        err = np.empty(steps, dtype=self._dtype)
        reports = np.zeros(steps, dtype=self._report_dtype)  # the C struct's layout
        code = self._track(
            steps,
            xs.ctypes.data,
            q_start.ctypes.data,
            q_out.ctypes.data,
            err.ctypes.data,
            *self._params_struct(params),
            ctypes.byref(cfg),
            reports.ctypes.data,
        )
        if code == _BAD_INPUT:
            raise ValueError("the C tracker rejected its input (non-finite kinematics at q0?)")
        codes = reports["status"]
        if np.any(codes == _BAD_INPUT) or np.any((codes < 0) | (codes > _BAD_INPUT)):
            raise ValueError("the C solver rejected its input as non-finite")
        status = tuple(STATUS_CODES[c] for c in codes.tolist())
        its: NDArray[np.int64] = reports["iterations"].astype(np.int64)
        return TrackResult(
            q_out.astype(np.float64),
            err.astype(np.float64),
            its,
            codes == CONVERGED_CODE,
            status,
            self._divergence_limit(xs, q_start, self._params_struct(params)),
        )

    def _divergence_limit(self, x: Any, q0: Any, params: list[Any]) -> float:
        """The limit the C tracker used: ratio * max(e_ref, floor), e_ref = max(error at q0,
        largest jump between consecutive targets) [m] (same rule, recomputed here)."""
        f0 = np.empty(self.dim, dtype=self._dtype)
        for index, position in enumerate(self._positions):
            part = np.empty(3, dtype=self._dtype)
            position(q0.ctypes.data, *params, part.ctypes.data)
            f0[3 * index : 3 * index + 3] = part
        wide = x.astype(np.float64)
        e0 = float(np.sqrt(np.sum((f0.astype(np.float64) - wide[0]) ** 2)))
        jumps = np.sqrt(np.sum(np.diff(wide, axis=0) ** 2, axis=-1))
        e_ref = max(e0, float(np.max(jumps, initial=0.0)))
        return DIVERGENCE_RATIO * max(e_ref, DIVERGENCE_FLOOR)

    @staticmethod
    def _status(code: int) -> Status:
        if code == _BAD_INPUT:
            raise ValueError("the C solver rejected its input as non-finite")
        return STATUS_CODES[code]


def load_solver(out: str | Path, name: str) -> CTracker:
    """Compile (cached) and bind the C solver ``name`` of the arm generated in folder ``out``."""
    folder = Path(out)
    manifest = read_manifest(folder)
    solver = manifest.solver(name)
    sources, units = solver_sources(folder, manifest)
    library = build_shared_library(f"{manifest.name}_solver", sources, units)
    return CTracker(library, manifest, solver)


def solver_sources(folder: Path, manifest: Manifest) -> tuple[dict[str, bytes], list[str]]:
    """The kinematics and solver C of the arm in ``folder`` (name -> bytes, each checked against
    the manifest's sha256) and the units to compile."""
    arm = manifest.name
    sources: dict[str, bytes] = {}
    for file_name in (header_file(arm), source_file(arm), solver_header(arm), solver_source(arm)):
        sources[file_name] = read_verified(folder, manifest, file_name)
    return sources, [source_file(arm), solver_source(arm)]
