"""``load_solver(OUT, name)``: a generated C fixed-point tracker, called from Python.

The arm's ``<name>_kinematics.c`` and ``<name>_solver.c`` (through ``<name>_solver_batch.c``, which
includes it, where the folder has one) are compiled together into one cached
shared library (:mod:`.cbuild`). :meth:`CTracker.track` runs a whole trajectory in one C call and
returns the same :class:`~fpik_codegen.solver.TrackResult` as the Python solver;
:meth:`CTracker.track_batch` runs many (interleaved in C, split across cores here);
:meth:`CTracker.solve` returns a :class:`~fpik_codegen.solver.SolveResult`. Pose solvers add
:meth:`CTracker.target`, :meth:`CTracker.track_pose` and :meth:`CTracker.solve_pose`.

Every keyword left out (A, D, iterations, predictor, limits) comes from :attr:`CTracker.config`,
the solver's settings in the arm file (A: the file's or the certified -2/S).
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpik_codegen.catalogue import SOLVER_BUILD_OPTIONS
from fpik_codegen.catalogue import c_header_file as header_file
from fpik_codegen.catalogue import c_source_file as source_file
from fpik_codegen.catalogue import solver_batch_file as solver_batch
from fpik_codegen.catalogue import solver_header_file as solver_header
from fpik_codegen.catalogue import solver_source_file as solver_source
from fpik_codegen.errors import quote
from fpik_codegen.manifest import Manifest, SolverEntry, read_manifest, read_verified
from fpik_codegen.runtime.cbuild import SHARED_FLAGS, build_shared_library
from fpik_codegen.runtime.threads import thread_pool, worker_count
from fpik_codegen.settings import (
    DIVERGENCE_RATIO,
    FP_SOLVE_ITERATIONS,
    GN_DAMPING,
    GN_MAX_STEP,
    GN_RESTARTS,
    GN_SOLVE_ITERATIONS,
    Limits,
    Method,
    Predictor,
    check_method_settings,
    limits_of,
    predictor_of,
)
from fpik_codegen.solver.checks import (
    DOUBLE_MAX,
    FLOAT_MAX,
    count,
    finite_array,
    finite_number,
    parameter_values,
    reference_bound,
)
from fpik_codegen.solver.pose import pose_errors, pose_target, poses
from fpik_codegen.solver.results import (
    C_STATUS_CODES,
    CONVERGED_CODE,
    PoseSolveResult,
    PoseTrackResult,
    SolveResult,
    Status,
    TrackResult,
)

#: The C status codes beyond the Python solver's (STATUS_CODES): only C can be handed NaN.
_BAD_INPUT = dict(C_STATUS_CODES)["BAD_INPUT"]
#: Trajectories per thread below which track_batch stays on one thread.
BATCH_PER_THREAD = 4
#: Checked config structs a tracker keeps (one per combination of keywords seen).
_KEPT_CONFIGS = 16


@dataclass(frozen=True)
class TrackerConfig:
    """A solver's settings: gain A (< 0) and D (method "fixed_point"), iterations per track
    step, predictor ("none" | "linear"), limits ("clamp" | "ignore"), and the Gauss-Newton
    method's damping [m/rad], max_step [rad] and limit_avoidance."""

    A: float  # noqa: N815 - the paper's name
    D: float  # noqa: N815
    iterations: int
    predictor: str
    limits: str
    method: str = Method.FIXED_POINT.value
    damping: float = GN_DAMPING
    max_step: float = GN_MAX_STEP
    limit_avoidance: float = 0.0


@dataclass(frozen=True)
class _Outputs:
    """What the C writes for B trajectories of N steps, and the arrays of the result."""

    q: NDArray[Any]  #: (B, N, n), in the tracker's precision
    err: NDArray[Any]  #: (B, N)
    reports: NDArray[Any]  #: (B, N), the C report struct
    iterations: NDArray[np.int64]  #: (B, N), from the reports
    status: NDArray[np.int64]  #: (B, N), from the reports
    limited: NDArray[np.bool_]  #: (B, N), from the reports
    limits: NDArray[Any]  #: (B,), the divergence limits, from the C


def _bind(lib: Any, name: str, args: list[Any], restype: Any = ctypes.c_int) -> Any:
    function = getattr(lib, name)
    function.argtypes = args
    function.restype = restype
    return function


class CTracker:
    """A compiled solver of an arm file's ``solvers:`` section.

    Attributes: ``arm``, ``name``, ``points`` (stacked in this order), ``variant``, ``weights``,
    ``n_joints``, ``dim`` (3 x number of points), ``precision``, ``library`` (path), ``config``
    (:class:`TrackerConfig`), ``sigma2_bound`` (S, or None for the plain variant), ``a_max``
    (4/S), ``task`` ("points" | "pose"), ``frame`` and ``length`` (pose tasks),
    ``joint_limits`` (n, 2).
    """

    def __init__(self, library: Path, manifest: Manifest, solver: SolverEntry) -> None:
        self.library = library
        self.arm: str = manifest.name
        self.name: str = solver.name
        self.points: tuple[str, ...] = solver.points
        self.variant: str = solver.variant.value
        self.weights: tuple[float, ...] = solver.weights or (1.0,) * len(self.points)
        self.n_joints = manifest.n_joints
        self.dim = 3 * len(self.points)
        self.precision: str = manifest.precision.value
        self.parameters: dict[str, float] = dict(manifest.parameters)
        newton, fixed = solver.gauss_newton, solver.fixed_point
        self.method = solver.method
        self.config = TrackerConfig(
            fixed.A if fixed else 0.0,
            fixed.D if fixed else 0.0,
            solver.iterations,
            solver.predictor.value,
            solver.limits.value,
            solver.method.value,
            newton.damping if newton else GN_DAMPING,
            newton.max_step if newton else GN_MAX_STEP,
            newton.limit_avoidance if newton else 0.0,
        )
        self.null_space = newton.null_space if newton else False
        self.sigma2_bound = solver.sigma2_bound
        self.a_max = solver.a_max
        self.task, self.frame, self.length = solver.task.value, solver.frame, solver.length
        self.joint_limits = np.array([j.limits for j in manifest.joints], dtype=np.float64)
        self._dtype = np.float32 if self.precision == "float" else np.float64
        self._configs: dict[tuple[object, ...], Any] = {}
        self._default_params: tuple[tuple[tuple[str, float], ...], list[Any]] | None = None
        self._bind_library(ctypes.CDLL(str(library)))

    def _bind_library(self, lib: Any) -> None:
        real: Any = ctypes.c_float if self.precision == "float" else ctypes.c_double
        fields = [(k, real) for k in ("A", "D", "tol")]
        fields += [(k, ctypes.c_int) for k in ("max_iter", "predictor", "clamp")]
        fields += [(k, real) for k in ("damping", "max_step", "avoid")]
        self._config = type("Config", (ctypes.Structure,), {"_fields_": fields})
        report = [("iterations", ctypes.c_int), ("error", real), ("status", ctypes.c_int)]
        report.append(("limited", ctypes.c_int))
        self._report = type("Report", (ctypes.Structure,), {"_fields_": report})
        self._report_dtype = np.dtype(
            [("iterations", np.int32), ("error", self._dtype), ("status", np.int32)]
            + [("limited", np.int32)],
            align=True,
        )
        if self._report_dtype.itemsize != ctypes.sizeof(self._report):
            raise RuntimeError("report struct layout differs between numpy and ctypes")
        self._params: Any = None
        params_arg: list[Any] = []
        if self.parameters:
            layout = {"_fields_": [(p, real) for p in self.parameters]}
            self._params = type("Params", (ctypes.Structure,), layout)
            params_arg = [ctypes.POINTER(self._params)]
        prefix = f"{self.arm}_{self.name}"
        ptr, size = ctypes.c_void_p, ctypes.c_size_t
        cfg: Any = ctypes.POINTER(self._config)
        self._solve = _bind(lib, f"{prefix}_solve", [ptr, ptr, *params_arg, cfg, ptr])
        self._solve_restarts = _bind(
            lib,
            f"{prefix}_solve_restarts",
            [ptr, ptr, ctypes.c_int, *params_arg, cfg, ptr, ptr],
        )
        self._track = _bind(
            lib, f"{prefix}_track_report", [size, ptr, ptr, ptr, ptr, *params_arg, cfg, ptr]
        )
        self._track_batch = _bind(
            lib,
            f"{prefix}_track_batch_report",
            [size, size, ptr, ptr, ptr, ptr, *params_arg, cfg, ptr],
        )
        self._limits = _bind(lib, f"{prefix}_limits", [size, size, ptr, ptr, *params_arg, ptr])
        self._positions = [
            _bind(lib, f"{self.arm}_position_{point}_batch", [size, ptr, *params_arg, ptr], None)
            for point in self.points
        ]

    def __repr__(self) -> str:
        if self.method is Method.GAUSS_NEWTON:
            return (
                f"<CTracker {self.arm}/{self.name}: gauss_newton, points {self.points}, "
                f"{self.precision}, damping={self.config.damping:g}>"
            )
        return (
            f"<CTracker {self.arm}/{self.name}: {self.variant}, points {self.points}, "
            f"{self.precision}, A={self.config.A:g}>"
        )

    # -- arguments -------------------------------------------------------------------------------
    @property
    def _bad_input(self) -> str:
        """What BAD_INPUT means, for the ValueError that reports it."""
        largest = FLOAT_MAX if self.precision == "float" else DOUBLE_MAX
        bound = reference_bound(self.dim, DIVERGENCE_RATIO, largest)
        return (
            f"the kinematics at q0 are not finite in {self.precision}, or the error at q0 or a "
            f"jump between targets exceeds {bound:.3g} m (where squared errors could overflow)"
        )

    def _params_struct(self, params: Mapping[str, float] | None) -> list[Any]:
        defaults = tuple(self.parameters.items())  # the struct is kept for these values only
        if params is None and self._default_params is not None:
            kept_for, kept = self._default_params
            if kept_for == defaults:
                return kept
        largest = FLOAT_MAX if self.precision == "float" else None
        values = parameter_values(params, self.parameters, f"arm {self.arm!r}", largest)
        struct = (
            []
            if self._params is None
            else [ctypes.byref(self._params(*(values[p] for p in self.parameters)))]
        )
        if params is None:
            self._default_params = (defaults, struct)  # the C only reads it
        return struct

    def _cfg(
        self,
        A: float | None,  # noqa: N803
        D: float | None,  # noqa: N803
        tol: float,
        max_iter: int | None,
        predictor: Predictor | str | None,
        limits: Limits | str | None,
        newton: Mapping[str, object] | None = None,
    ) -> Any:
        # a call's keywords are mostly the same as the last call's: their checked C struct is
        # kept, keyed with the config the omitted ones come from and with the types too, so a
        # value that is refused, such as True for 1, is never taken for one that was accepted
        # (NaN never equals itself, so is never a hit)
        extra = dict(newton or {})
        self._check_method(A, D, extra)
        values = (A, D, tol, max_iter, predictor, limits, *sorted(extra.items()))
        key = (self.config, *((type(v), v) for v in values))
        try:
            known = self._configs.get(key)
        except TypeError:  # an unhashable keyword: checked (and refused) below
            known, key = None, ()
        if known is not None:
            return known
        c = self.config
        tol = finite_number(tol, "tol")
        if tol < 0.0:
            raise ValueError(f"tol must be >= 0 (metres), got {tol!r}")
        budget = count(c.iterations if max_iter is None else max_iter, "iterations", 0)
        if budget > 2**31 - 1:
            raise ValueError(f"the iteration budget must fit a C int, got {budget}")
        mode = predictor_of(c.predictor if predictor is None else predictor)
        clamp = limits_of(c.limits if limits is None else limits)
        damping = finite_number(_given(extra, "damping", c.damping), "damping")
        max_step = finite_number(_given(extra, "max_step", c.max_step), "max_step")
        avoid = finite_number(
            _given(extra, "limit_avoidance", c.limit_avoidance), "limit_avoidance"
        )
        if damping < 0.0 or not max_step > 0.0 or avoid < 0.0:
            raise ValueError(
                f"expected damping >= 0 (m/rad), max_step > 0 (rad) and limit_avoidance >= 0, "
                f"got {damping!r}, {max_step!r}, {avoid!r}"
            )
        struct = self._config(
            finite_number(c.A if A is None else A, "A"),
            finite_number(c.D if D is None else D, "D"),
            tol,
            budget,
            1 if mode is Predictor.LINEAR else 0,
            1 if clamp is Limits.CLAMP else 0,
            damping,
            max_step,
            avoid,
        )
        if key:
            if len(self._configs) >= _KEPT_CONFIGS:
                self._configs.clear()
            self._configs[key] = struct  # the C only reads it
        return struct

    def _check_method(
        self,
        A: float | None,  # noqa: N803
        D: float | None,  # noqa: N803
        newton: Mapping[str, object],
    ) -> None:
        """Settings of the other method: ValueError naming them."""
        check_method_settings(self.method, {"A": A, "D": D}, newton)

    def _targets(self, x: ArrayLike, name: str, batch: bool) -> NDArray[Any]:
        shape: tuple[int | None, ...] = (None, None, self.dim) if batch else (None, self.dim)
        what = "B trajectories of N samples" if batch else "N samples"
        meaning = f"{what} of stacked positions of {self.points}, m"
        array = finite_array(x, name, shape, meaning, copy=False)
        if array.shape[-2] == 0:
            raise ValueError(f"{name} must have at least one sample (N >= 1)")
        return np.ascontiguousarray(array, dtype=self._dtype)

    # -- solving ---------------------------------------------------------------------------------
    @property
    def solve_iterations(self) -> int:
        """The iteration budget of one attempt of :meth:`solve` when ``max_iter`` is not given
        (its own, not the per-step ``config.iterations``): 50 (Gauss-Newton), 1000 (eq. 1)."""
        return GN_SOLVE_ITERATIONS if self.method is Method.GAUSS_NEWTON else FP_SOLVE_ITERATIONS

    @property
    def default_restarts(self) -> int:
        """Restarts of :meth:`solve` when ``restarts`` is not given: 16 (Gauss-Newton), 0."""
        return GN_RESTARTS if self.method is Method.GAUSS_NEWTON else 0

    def solve(
        self,
        x_target: ArrayLike,
        q0: ArrayLike,
        tol: float = 1e-9,
        max_iter: int | None = None,
        A: float | None = None,  # noqa: N803
        D: float | None = None,  # noqa: N803
        params: Mapping[str, float] | None = None,
        predictor: Predictor | str | None = None,
        limits: Limits | str | None = None,
        restarts: int | None = None,
        damping: float | None = None,
        max_step: float | None = None,
        limit_avoidance: float | None = None,
    ) -> SolveResult:
        """Solve f(q) = x_target (dim,) [m] from q0 (n,) [rad]: one C call from q0 and, if that
        does not reach ``tol``, up to ``restarts`` attempts from the deterministic seeds of
        :func:`~fpik_codegen.solver.seeds.restart_seeds` in order until one converges, all in
        one call of the generated ``<name>_<solver>_solve_restarts`` (the Python solver's
        :meth:`~fpik_codegen.FixedPointSolver.solve` tries the same seeds in the same order).
        ``max_iter``: each attempt's budget (default :attr:`solve_iterations`); ``predictor``
        is accepted for symmetry (one target)."""
        x = finite_array(
            x_target, "x_target", (self.dim,), f"stacked positions of {self.points}, m"
        )
        q_start = finite_array(q0, "q0", (self.n_joints,), "start joints")
        budget = self.solve_iterations if max_iter is None else max_iter
        newton = {"damping": damping, "max_step": max_step, "limit_avoidance": limit_avoidance}
        cfg = self._cfg(A, D, tol, budget, predictor, limits, newton)
        tries = count(self.default_restarts if restarts is None else restarts, "restarts", 0)
        if tries > 2**31 - 1:
            raise ValueError(f"restarts must fit a C int, got {tries}")
        xs = np.ascontiguousarray(x, dtype=self._dtype)
        q = np.ascontiguousarray(q_start.astype(self._dtype))
        report = self._report()
        used = ctypes.c_int(0)
        code = self._solve_restarts(
            xs.ctypes.data,
            q.ctypes.data,
            tries,
            *self._params_struct(params),
            ctypes.byref(cfg),
            ctypes.byref(report),
            ctypes.byref(used),
        )
        status = self._status(code)
        return SolveResult(
            q.astype(np.float64),
            status is Status.CONVERGED,
            int(report.iterations),
            float(report.error),
            status,
            bool(report.limited),
            int(used.value),
        )

    def track(
        self,
        x_traj: ArrayLike,
        q0: ArrayLike,
        iterations: int | None = None,
        tol: float = 0.0,
        A: float | None = None,  # noqa: N803
        D: float | None = None,  # noqa: N803
        params: Mapping[str, float] | None = None,
        predictor: Predictor | str | None = None,
        limits: Limits | str | None = None,
        damping: float | None = None,
        max_step: float | None = None,
        limit_avoidance: float | None = None,
    ) -> TrackResult:
        """Track x_traj (N, dim) [m] from q0 (n,) [rad]: the whole trajectory in one C call."""
        xs = self._targets(x_traj, "x_traj", batch=False)
        q_start = finite_array(q0, "q0", (self.n_joints,), "start joints", copy=False)
        q_start = np.ascontiguousarray(q_start, dtype=self._dtype)
        newton = {"damping": damping, "max_step": max_step, "limit_avoidance": limit_avoidance}
        cfg = self._cfg(A, D, tol, iterations, predictor, limits, newton)
        steps = len(xs)
        out = self._outputs(1, steps)
        struct = self._params_struct(params)
        code = self._track(
            steps,
            xs.ctypes.data,
            q_start.ctypes.data,
            out.q.ctypes.data,
            out.err.ctypes.data,
            *struct,
            ctypes.byref(cfg),
            out.reports.ctypes.data,
        )
        if code == _BAD_INPUT:
            raise ValueError(f"the C tracker rejected its input: {self._bad_input}")
        if not self._unpack(out, 0, 1, xs[None], q_start[None], struct):
            raise ValueError(f"the C solver rejected its input: {self._bad_input}")
        return self._result(out, 0)

    def track_batch(
        self,
        x_trajs: ArrayLike,
        q0s: ArrayLike,
        iterations: int | None = None,
        tol: float = 0.0,
        A: float | None = None,  # noqa: N803
        D: float | None = None,  # noqa: N803
        params: Mapping[str, float] | None = None,
        predictor: Predictor | str | None = None,
        limits: Limits | str | None = None,
        threads: int | None = None,
        damping: float | None = None,
        max_step: float | None = None,
        limit_avoidance: float | None = None,
    ) -> TrackResult:
        """Track B trajectories x_trajs (B, N, dim) from q0s (B, n): each gets exactly what
        :meth:`track` gives it; the result's arrays have a leading axis B. The C interleaves
        trajectories; here they are split into one contiguous chunk per thread (``threads``:
        default the kinematics backend's count, FPIK_THREADS or the cores)."""
        xs = self._targets(x_trajs, "x_trajs", batch=True)
        count_b, steps = xs.shape[0], xs.shape[1]
        q_start = finite_array(
            q0s, "q0s", (count_b, self.n_joints), "B start joint vectors", copy=False
        )
        q_start = np.ascontiguousarray(q_start, dtype=self._dtype)
        newton = {"damping": damping, "max_step": max_step, "limit_avoidance": limit_avoidance}
        cfg = self._cfg(A, D, tol, iterations, predictor, limits, newton)
        out = self._outputs(count_b, steps)
        struct = self._params_struct(params)
        workers = worker_count() if threads is None else count(threads, "threads", 1)
        parts = max(1, min(workers, count_b // BATCH_PER_THREAD))
        bounds = [count_b * i // parts for i in range(parts + 1)]

        def run(lo: int, hi: int) -> bool:
            """One chunk in C, then its result arrays (numpy and ctypes release the GIL)."""
            code = self._track_batch(
                hi - lo,
                steps,
                xs[lo:hi].ctypes.data,
                q_start[lo:hi].ctypes.data,
                out.q[lo:hi].ctypes.data,
                out.err[lo:hi].ctypes.data,
                *struct,
                ctypes.byref(cfg),
                out.reports[lo:hi].ctypes.data,
            )
            return code != _BAD_INPUT and self._unpack(out, lo, hi, xs, q_start, struct)

        chunks = list(zip(bounds[:-1], bounds[1:], strict=True))
        if len(chunks) == 1:
            accepted = [run(*chunks[0])]
        else:  # the chunks run on the cores at once
            accepted = list(thread_pool().map(lambda c: run(*c), chunks))
        if not all(accepted):
            raise ValueError(f"the C tracker rejected a trajectory: {self._bad_input}")
        return self._result(out, None)

    def _outputs(self, count_b: int, steps: int) -> _Outputs:
        return _Outputs(
            np.empty((count_b, steps, self.n_joints), dtype=self._dtype),
            np.empty((count_b, steps), dtype=self._dtype),
            np.zeros((count_b, steps), dtype=self._report_dtype),  # the C struct's layout
            np.empty((count_b, steps), dtype=np.int64),
            np.empty((count_b, steps), dtype=np.int64),
            np.empty((count_b, steps), dtype=bool),
            np.empty(count_b, dtype=self._dtype),
        )

    def _unpack(
        self,
        out: _Outputs,
        lo: int,
        hi: int,
        xs: NDArray[Any],
        q0s: NDArray[Any],
        struct: list[Any],
    ) -> bool:
        """Trajectories lo:hi of ``out`` from their C reports, and their divergence limits from
        the C (the limits each used); False if a report holds no status the C can end with."""
        code = self._limits(
            hi - lo,
            xs.shape[1],
            xs[lo:hi].ctypes.data,
            q0s[lo:hi].ctypes.data,
            *struct,
            out.limits[lo:hi].ctypes.data,
        )
        reports = out.reports[lo:hi]
        status = out.status[lo:hi]
        status[...] = reports["status"]
        out.iterations[lo:hi] = reports["iterations"]
        np.not_equal(reports["limited"], 0, out=out.limited[lo:hi])
        return code != _BAD_INPUT and not np.any((status < 0) | (status >= _BAD_INPUT))

    def _result(self, out: _Outputs, index: int | None) -> TrackResult:
        """The TrackResult of trajectory ``index``, or of all of them (None: leading axis B)."""
        pick = slice(None) if index is None else index
        limits = out.limits.astype(np.float64, copy=False)
        # a batch's limit is an array (B,): TrackResult's docstring says so
        limit: Any = limits if index is None else float(limits[index])
        return TrackResult(
            out.q[pick].astype(np.float64, copy=False),
            out.err[pick].astype(np.float64, copy=False),
            out.iterations[pick],
            out.status[pick] == CONVERGED_CODE,
            out.status[pick],
            limit,
            out.limited[pick],
        )

    def _stacked_positions(self, q: Any, params: list[Any]) -> NDArray[np.float64]:
        """f(q) of the task, (..., n) -> (..., dim), through the generated batched C."""
        flat = np.ascontiguousarray(q.reshape(-1, self.n_joints), dtype=self._dtype)
        out = np.empty((len(flat), self.dim), dtype=self._dtype)
        for index, position in enumerate(self._positions):
            part = np.empty((len(flat), 3), dtype=self._dtype)
            position(len(flat), flat.ctypes.data, *params, part.ctypes.data)
            out[:, 3 * index : 3 * index + 3] = part
        wide: NDArray[np.float64] = out.astype(np.float64, copy=False)
        return wide.reshape(tuple(q.shape[:-1]) + (self.dim,))

    def _status(self, code: int) -> Status:
        if code == _BAD_INPUT:
            raise ValueError(f"the C solver rejected its input: {self._bad_input}")
        return Status(code)

    # -- pose tasks ------------------------------------------------------------------------------
    def _pose_length(self) -> float:
        if self.task != "pose" or self.length is None:
            raise ValueError(
                f"solver {self.name!r} tracks points {self.points}, not a pose; pose methods "
                "need a solver with pose: FRAME in the arm file"
            )
        return self.length

    def target(self, T: ArrayLike) -> NDArray[np.float64]:  # noqa: N803
        """Pose(s) T (..., 4, 4) of the task frame -> stacked targets (..., dim) [m]."""
        return pose_target(T, self._pose_length())

    def track_pose(
        self,
        T_traj: ArrayLike,  # noqa: N803
        q0: ArrayLike,
        params: Mapping[str, float] | None = None,
        **options: Any,
    ) -> PoseTrackResult:
        """Track poses T_traj (N, 4, 4) from q0 (n,): :meth:`track` on ``target(T_traj)``, plus
        per step the frame origin's position error [m] and the orientation error [rad]."""
        length = self._pose_length()
        t = poses(T_traj, "T_traj")
        if t.ndim != 3:
            raise ValueError(f"T_traj must have shape (N, 4, 4), got {t.shape}")
        result = self.track(pose_target(t, length), q0, params=params, **options)
        reached = self._stacked_positions(result.q, self._params_struct(params))
        position, orientation = pose_errors(reached, t, length)
        return PoseTrackResult(
            **vars(result), position_error=position, orientation_error=orientation
        )

    def solve_pose(
        self,
        T: ArrayLike,  # noqa: N803
        q0: ArrayLike,
        params: Mapping[str, float] | None = None,
        **options: Any,
    ) -> PoseSolveResult:
        """Solve for the pose T (4, 4) from q0 (n,): :meth:`solve` on ``target(T)``, plus the
        position error [m] and orientation error [rad] of the result."""
        length = self._pose_length()
        t = poses(T, "T")
        if t.shape != (4, 4):
            raise ValueError(f"T must have shape (4, 4), got {t.shape}")
        result = self.solve(pose_target(t, length), q0, params=params, **options)
        reached = self._stacked_positions(result.q, self._params_struct(params))
        position, orientation = pose_errors(reached, t, length)
        return PoseSolveResult(
            **vars(result),
            position_error=float(position),
            orientation_error=float(orientation),
        )


def load_solver(
    out: str | Path, name: str, build_options: Mapping[str, object] | None = None
) -> CTracker:
    """Compile (cached) and bind the C solver ``name`` of the arm generated in folder ``out``,
    for this machine's CPU (:data:`~fpik_codegen.runtime.cbuild.NATIVE_FLAGS` where the compiler
    takes them: AVX where the CPU has it, no fused multiply-adds, so results are the portable
    build's).

    ``build_options`` sets the solver source's compile-time options (``-D<ARM>_FP_<OPTION>``):
    ``LITERAL_F`` (bool: F as written), ``TURN_MAX`` (a real >= 0: the largest angle change
    turned, 0 evaluates sin/cos at every iterate), ``LANES`` (1-64: trajectories track_batch
    interleaves per thread on scalars), ``SIMD`` (bool: track_batch on vectors, the default
    where the CPU has AVX; False runs the scalar lanes)."""
    folder = Path(out)
    manifest = read_manifest(folder)
    manifest.require("c_solver", folder, "C solvers")
    manifest.require("c", folder, "C kinematics")
    solver = manifest.solver(name)
    flags = build_flags(manifest.name, build_options)
    sources, units = solver_sources(folder, manifest)
    library = build_shared_library(
        f"{manifest.name}_solver", sources, units, (*SHARED_FLAGS, *flags), native=True
    )
    return CTracker(library, manifest, solver)


def build_flags(arm: str, options: Mapping[str, object] | None) -> tuple[str, ...]:
    """The ``-D`` flags of ``options`` (see :func:`load_solver`); ValueError names a bad one."""
    if options is None:
        return ()
    if not isinstance(options, Mapping):
        raise ValueError(f"build_options must be a mapping, got {type(options).__name__}")
    macro = f"{arm.upper()}_FP_"
    flags = []
    for key, value in options.items():
        if key not in SOLVER_BUILD_OPTIONS:
            known = ", ".join(SOLVER_BUILD_OPTIONS)
            raise ValueError(f"unknown build option {quote(key)} (options: {known})")
        where = f"build_options[{key!r}]"
        if key in ("LITERAL_F", "SIMD"):
            if not isinstance(value, bool):
                raise ValueError(f"{where} must be True or False, got {quote(value)}")
            if key == "SIMD":
                flags.append(f"-D{macro}SIMD={int(value)}")
            elif value:
                flags.append(f"-D{macro}LITERAL_F")
        elif key == "TURN_MAX":
            turn_max = finite_number(value, where)
            if turn_max < 0.0:
                raise ValueError(f"{where} must be >= 0, got {turn_max:g}")
            flags.append(f"-D{macro}TURN_MAX={turn_max!r}")
        else:
            lanes = count(value, where, 1)
            if lanes > MAX_LANES:
                raise ValueError(f"{where} must be at most {MAX_LANES}, got {lanes}")
            flags.append(f"-D{macro}LANES={lanes}")
    return tuple(sorted(flags))


#: The most lanes a build may interleave (each lane is a few hundred bytes of stack).
MAX_LANES = 64


def solver_sources(folder: Path, manifest: Manifest) -> tuple[dict[str, bytes], list[str]]:
    """The kinematics and solver C of the arm in ``folder`` (name -> bytes, each checked against
    the manifest's sha256) and the units to compile: the kinematics and the batch source (which
    includes the solver source) where the manifest lists one (``--target host``), else the
    solver source itself (``--target embedded``)."""
    arm = manifest.name
    names = [header_file(arm), source_file(arm), solver_header(arm), solver_source(arm)]
    listed = {entry.name for entry in manifest.files}
    batch = solver_batch(arm)
    if batch in listed:
        names.append(batch)
    sources: dict[str, bytes] = {}
    for file_name in names:
        sources[file_name] = read_verified(folder, manifest, file_name)
    return sources, [source_file(arm), batch if batch in listed else solver_source(arm)]


def _given(values: Mapping[str, object], key: str, default: float) -> object:
    """``values[key]`` unless it is absent or None."""
    value = values.get(key)
    return default if value is None else value
