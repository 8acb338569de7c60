"""The fixed-point IK solver of Faitli & Tar (eq. 1) and its baselines: the iteration loop.

:class:`FixedPointSolver` drives any object with ``position(q, point)`` -> (..., 3) [m] and
``jacobian(q, point)`` -> (..., 3, n) [m/rad] (:class:`KinematicsLike`); the step rules live in
:mod:`.steps`, the deformations F in :mod:`.deform`.

Per-iteration arithmetic (a generated C solver must reproduce it; all norms are Euclidean)::

    f   = [position(q, p) for p in points]          stacked, m = 3 * len(points) rows [m]
    r   = f - x                                       residual (m,) [m]
    err = ||r||                                       the reported error [m], unweighted
    e_w = w_p * r_p for each point's 3 rows           weights scale residual rows ...
    J_w = w_p * J_p                                   ... and Jacobian rows, (m, n)
    d   = e_w (plain)  or  J_w^T e_w (transposed)
    n   = ||d||;  dq = [F(A n + xi*) - xi*] / n * d  if n > 0 else 0
    q   = q + dq                                      (pseudoinverse / DLS: dq from .steps)

The loop of one solve (one target x, start q, budget ``max_iter``, tolerance ``tol`` >= 0)::

    limit = divergence_ratio * max(e_ref, DIVERGENCE_FLOOR)     fixed for the whole call
    r, err = residual at q;  k = 0
    repeat:
        if err <= tol:        status CONVERGED, stop
        if k == max_iter:     status MAX_ITER, stop
        q' = q + dq(q);  r', err' = residual at q'
        if q' or f(q') has a non-finite entry (err' is then NaN or inf), or err' > limit:
                              status DIVERGED, stop (q, err stay those of the last accepted iterate)
        q, r, err = q', r', err';  k = k + 1          (k counts accepted iterations)

``e_ref`` is the error at the start q for :meth:`FixedPointSolver.solve`; for
:meth:`FixedPointSolver.track` it is one number for the whole trajectory, the largest of the error
at q0 and the target jumps ``||x[k] - x[k-1]||`` (the scale of a tracker's error). So "diverged"
means: the iterate became non-finite, or the error grew past ``divergence_ratio`` (default 100)
times that scale. The returned joints are always finite.

Stability: for small errors the fixed-point step is ``-gain * d`` with the effective gain
``gain = -A F'(xi*)``. Locally the transposed variant converges iff ``0 < gain < 2 / sigma_max^2``
(sigma_max of J_w at the solution), i.e. ``|A| < 4 / sigma_max^2`` for the paper's F; the plain
variant iff ``|1 - gain lambda| < 1`` for every eigenvalue lambda of J_w. :meth:`check_gain`
computes this and ``solve``/``track`` warn (:class:`GainWarning`) when it fails at the start q.
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import replace
from enum import Enum
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from fpik_codegen.manifest_solver import GaussNewtonEntry
from fpik_codegen.settings import (
    DEFAULT_ITERATIONS,
    DIVERGENCE_FLOOR,
    DIVERGENCE_RATIO,
    FP_SOLVE_ITERATIONS,
    GN_DAMPING,
    GN_ITERATIONS,
    GN_LIMIT_AVOIDANCE,
    GN_MAX_STEP,
    GN_RESTARTS,
    GN_SOLVE_ITERATIONS,
    PAPER_A,
    PAPER_D,
    RESTART_CHUNK,
    Limits,
    Method,
    Predictor,
    SolverVariant,
    Task,
    check_method_settings,
    limits_of,
    method_of,
    predictor_of,
)
from fpik_codegen.solver.checks import check_reference, count, finite_array, finite_number
from fpik_codegen.solver.deform import Deformation, DeformKind, deformation, linear
from fpik_codegen.solver.diagnostics import GainCheck, GainWarning, gain_checks, gain_message
from fpik_codegen.solver.newton import (
    GaussNewtonSettings,
    avoidance_zones,
    gauss_newton_step,
    gauss_newton_step_one,
    has_null_space,
    next_momentum,
    rank_samples,
)
from fpik_codegen.solver.newton_floats import gauss_newton_step as gauss_newton_floats
from fpik_codegen.solver.pose import pose_errors, pose_target, poses
from fpik_codegen.solver.results import (
    CONVERGED_CODE,
    DIVERGED_CODE,
    MAX_ITER_CODE,
    BatchSolveResult,
    BoolArray,
    FloatArray,
    IntArray,
    PoseSolveResult,
    PoseTrackResult,
    SolveResult,
    Status,
    TrackResult,
)
from fpik_codegen.solver.seeds import restart_seeds
from fpik_codegen.solver.steps import step

__all__ = [
    "DIVERGENCE_FLOOR",
    "DIVERGENCE_RATIO",
    "PAPER_DEFORM",
    "BatchSolveResult",
    "FixedPointSolver",
    "GainCheck",
    "GainWarning",
    "KinematicsLike",
    "Predictor",
    "SolveResult",
    "SolverVariant",
    "Status",
    "TrackResult",
]

#: Positions (m,) and the weighted Jacobian (m, n) (None for the plain variant) at one q.
Evaluation = tuple[FloatArray, FloatArray | None]

#: The Gauss-Newton step of a track iteration runs on lists of floats
#: (:mod:`.newton_floats`) for a task Jacobian of at most this many entries, on 1-D NumPy
#: arrays (:func:`~.newton.gauss_newton_step_one`) above: NumPy's cost per call is fixed, that
#: of the floats grows with the entries (they break even near 30 entries, measured in
#: benchmarks/bench_python_solver.py).
FLOAT_STEP_ENTRIES = 24

#: Default DLS damping lambda [m].
DEFAULT_DAMPING = 0.05
#: The paper's F (Table 1: D = 0.3), the default deformation.
PAPER_DEFORM = linear(D=PAPER_D)


@runtime_checkable
class KinematicsLike(Protocol):
    """What the solver needs: world positions and their Jacobians of named points.

    ``q`` has shape (B, n) [rad or m]; ``position`` returns (B, 3) [m], ``jacobian`` (B, 3, n)
    [m/rad]. Optional attributes used when present: ``n_joints`` (int), ``points`` (names).
    """

    def position(self, q: Any, point: str) -> Any: ...

    def jacobian(self, q: Any, point: str) -> Any: ...


def _variant(value: SolverVariant | str | Enum) -> SolverVariant:
    if isinstance(value, SolverVariant):
        return value
    name = value.value if isinstance(value, Enum) else value  # e.g. spec.Variant.TRANSPOSED
    for member in SolverVariant:
        if name == member.value:
            return member
    names = ", ".join(repr(m.value) for m in SolverVariant)
    raise ValueError(f"unknown variant {value!r}, expected one of {names}")


class FixedPointSolver:
    """Inverse kinematics by eq. 1 of Faitli & Tar (or a baseline), or by the Gauss-Newton
    method (:mod:`.newton`), over stacked task points.

    Args:
        kin: a loaded kinematics object or any :class:`KinematicsLike`.
        points: task point names, stacked in this order; ("tool", "elbow") is the paper's extended
            x variant. Targets have m = 3 * len(points) entries [m].
        variant: "transposed" (J^T at the current iterate), "plain" (eq. 1 as printed, needs
            m == n), or the baselines "pseudoinverse" (Newton) and "dls" (damped least squares,
            ``damping`` lambda [m]); the baselines ignore ``A`` and ``deform``.
        deform: a :class:`~fpik_codegen.deform.Deformation` or any callable F with an attractive
            fixed point (found by iteration; ValueError if not attractive).
        A: the paper's signed constant (Table 1: -1.0); non-zero.
        weights: None (all 1) or one positive weight per point, scaling that point's rows.
        damping: DLS damping lambda [m], > 0 (default 0.05), or the Gauss-Newton lambda_0.
        divergence_ratio: the divergence limit in units of the reference error (module
            docstring); ``math.inf`` flags only non-finite iterates.
        limits: "clamp" projects every iterate (and a predicted start) onto the joint limits of
            ``kin.joint_limits`` (n x 2, +-inf where none); "ignore" (default) does not.
        predictor: default warm start of :meth:`track` ("none" or "linear").
        iterations: default iterations per step of :meth:`track` (10 for eq. 1, 1 for
            Gauss-Newton); not the budget of :meth:`solve`, which has its own
            (:attr:`solve_iterations`).
        pose_length: L [m] of a pose task (points: origin, L along x, L along y), for
            :meth:`track_pose` / :meth:`solve_pose`; :meth:`from_solver` sets it.
        method: "fixed_point" (default: eq. 1; ``variant``, ``A`` and ``deform`` are its
            settings) or "gauss_newton" (``damping`` lambda_0 [m/rad], default 0.01,
            ``max_step`` [rad], ``cg_steps``, ``limit_avoidance`` and ``null_space`` are its
            settings; its default predictor is "linear" and its default iterations per track
            step 1). A setting of the other method is a ValueError.
        max_step, cg_steps, limit_avoidance, null_space: the Gauss-Newton settings (module
            :mod:`.newton`); ``null_space`` None: decided from the task Jacobian at seeded
            configurations.
    """

    def __init__(
        self,
        kin: KinematicsLike,
        points: Sequence[str] = ("tool",),
        variant: SolverVariant | str | Enum | None = None,
        deform: Deformation | Callable[..., object] | None = None,
        A: float | None = None,  # noqa: N803
        weights: Sequence[float] | None = None,
        *,
        method: Method | str = Method.FIXED_POINT,
        damping: float | None = None,
        divergence_ratio: float = DIVERGENCE_RATIO,
        limits: Limits | str = Limits.IGNORE,
        predictor: Predictor | str | None = None,
        iterations: int | None = None,
        pose_length: float | None = None,
        max_step: float | None = None,
        cg_steps: int | None = None,
        limit_avoidance: float | None = None,
        null_space: bool | None = None,
    ) -> None:
        for name in ("position", "jacobian"):
            if not callable(getattr(kin, name, None)):
                raise ValueError(
                    f"kin must have a {name}(q, point) method, got {type(kin).__name__}"
                )
        self.kin = kin
        self.method = method_of(method)
        gauss_newton = self.method is Method.GAUSS_NEWTON
        check_method_settings(
            self.method,
            {"variant": variant, "deform": deform, "A": A},
            {
                "max_step": max_step,
                "cg_steps": cg_steps,
                "limit_avoidance": limit_avoidance,
                "null_space": null_space,
            },
        )
        self.points: tuple[str, ...] = _point_names(kin, points)
        self.variant = SolverVariant.TRANSPOSED if variant is None else _variant(variant)
        self.deform = deformation(PAPER_DEFORM if deform is None else deform)
        self.A = finite_number(PAPER_A if A is None else A, "A")
        if self.A == 0.0:
            raise ValueError("A must be non-zero (A = 0 makes every fixed-point step zero)")
        self.m = 3 * len(self.points)
        self.weights = _weights(weights, len(self.points))
        self._row_weights = np.repeat(np.array(self.weights), 3)
        self._weighted = any(w != 1.0 for w in self.weights)
        default_damping = GN_DAMPING if gauss_newton else DEFAULT_DAMPING
        self.damping = finite_number(default_damping if damping is None else damping, "damping")
        if gauss_newton and self.damping < 0.0:
            raise ValueError(f"damping must be >= 0 (lambda_0, m/rad), got {damping!r}")
        if not gauss_newton and self.damping <= 0.0:
            raise ValueError(f"damping must be > 0 (DLS lambda, m), got {damping!r}")
        self.max_step = finite_number(GN_MAX_STEP if max_step is None else max_step, "max_step")
        if not self.max_step > 0.0:
            raise ValueError(f"max_step must be > 0 (rad), got {max_step!r}")
        self.cg_steps = None if cg_steps is None else count(cg_steps, "cg_steps", 1)
        avoidance = GN_LIMIT_AVOIDANCE if limit_avoidance is None else limit_avoidance
        self.limit_avoidance = finite_number(avoidance, "limit_avoidance")
        if self.limit_avoidance < 0.0:
            raise ValueError(f"limit_avoidance must be >= 0, got {limit_avoidance!r}")
        if null_space is not None and not isinstance(null_space, bool):
            raise ValueError(f"null_space must be True, False or None, got {null_space!r}")
        self._null_space = null_space
        self.divergence_ratio = _ratio(divergence_ratio)
        n = getattr(kin, "n_joints", None)
        self.n: int | None = int(n) if n is not None else None
        if self.n is not None:
            self._check_plain(self.n)
        self.limits = limits_of(limits)
        if predictor is None and gauss_newton:
            predictor = Predictor.LINEAR
        self.predictor = predictor_of(predictor)
        self.iterations = None if iterations is None else count(iterations, "iterations", 0)
        self.pose_length = None if pose_length is None else finite_number(pose_length, "length")
        self.lower, self.upper = _limit_arrays(kin, self.n, self.limits)
        self._box = _limit_arrays(kin, self.n, Limits.IGNORE)  # the avoidance's limits
        combined = getattr(kin, "position_jacobian", None)
        self._position_jacobian = combined if callable(combined) else None
        self._verified = False  # output shapes of kin checked (on the first evaluation)
        self._one: Callable[[FloatArray], Evaluation] | None = None  # _evaluate_one's calls
        self._gn: GaussNewtonSettings | None = None  # resolved on first use (needs n)
        self._zones = np.zeros(0)  # the limit avoidance's zones, with _gn
        self._box_lists: tuple[list[float], list[float], list[float]] | None = None

    @classmethod
    def from_solver(cls, kin: Any, name: str) -> FixedPointSolver:
        """The Python solver of solver ``name`` of the arm file that ``kin`` was generated from:
        the same method, task, weights and settings (fixed point: variant, A -- the file's or
        the certified -2/S --, D; Gauss-Newton: damping, max_step, cg_steps, limit avoidance and
        whether the task leaves a null space), iterations, predictor, limits and, for a pose
        task, its length."""
        manifest = getattr(kin, "manifest", None)
        if manifest is None:
            raise ValueError("from_solver needs a kinematics object from fpik_codegen.load()")
        entry = manifest.solver(name)
        pose_length = entry.length if entry.task is Task.POSE else None
        common: dict[str, Any] = {
            "limits": entry.limits,
            "predictor": entry.predictor,
            "iterations": entry.iterations,
            "pose_length": pose_length,
        }
        settings = entry.method_settings
        if isinstance(settings, GaussNewtonEntry):
            return cls(
                kin,
                entry.points,
                weights=entry.weights,
                method=Method.GAUSS_NEWTON,
                damping=settings.damping,
                max_step=settings.max_step,
                cg_steps=settings.cg_steps,
                limit_avoidance=settings.limit_avoidance,
                null_space=settings.null_space,
                **common,
            )
        return cls(
            kin,
            entry.points,
            entry.variant,
            linear(D=settings.D),
            settings.A,
            entry.weights,
            **common,
        )

    def __repr__(self) -> str:
        if self.method is Method.GAUSS_NEWTON:
            return (
                f"FixedPointSolver(points={self.points}, method='gauss_newton', "
                f"damping={self.damping}, max_step={self.max_step}, weights={self.weights}, "
                f"limits={self.limits.value!r}, predictor={self.predictor.value!r})"
            )
        return (
            f"FixedPointSolver(points={self.points}, variant={self.variant.value!r}, "
            f"deform={self.deform.describe()}, A={self.A}, weights={self.weights}, "
            f"limits={self.limits.value!r}, predictor={self.predictor.value!r})"
        )

    @property
    def effective_gain(self) -> float:
        """``-A F'(xi*)``: the small-error step is ``-gain * d`` (fixed-point variants)."""
        return -self.A * self.deform.slope

    def _check_plain(self, n: int) -> None:
        if self.variant is SolverVariant.PLAIN and self.m != n:
            raise ValueError(
                f"variant 'plain' needs a square task: 3 * len(points) = {self.m} must equal the "
                f"number of joints n = {n}; use variant='transposed' for non-square tasks"
            )

    def _joints(self, q0: ArrayLike, name: str, batch: int | None = None) -> FloatArray:
        raw = np.asarray(q0)
        n = self.n if self.n is not None else (raw.shape[-1] if raw.ndim else 0)
        self._check_plain(n)
        if batch is not None and raw.ndim == 2:
            return finite_array(q0, name, (batch, n), f"{batch} starts of {n} joints")
        return finite_array(q0, name, (n,), f"{n} joint values, rad")

    # -- kinematics of the stacked task ------------------------------------------------------------
    def task_position(self, q: ArrayLike) -> FloatArray:
        """Stacked positions of the task points, (..., n) -> (..., m) [m]; unweighted."""
        q = np.asarray(q, dtype=np.float64)
        parts = [np.asarray(self.kin.position(q, p), dtype=np.float64) for p in self.points]
        for point, part in zip(self.points, parts, strict=True):
            if part.shape != q.shape[:-1] + (3,):
                raise ValueError(
                    f"kin.position(q, {point!r}) returned shape {part.shape}, "
                    f"expected {q.shape[:-1] + (3,)}"
                )
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=-1)

    def task_jacobian(self, q: ArrayLike) -> FloatArray:
        """Stacked Jacobians of the task points, (..., n) -> (..., m, n) [m/rad]; unweighted."""
        q = np.asarray(q, dtype=np.float64)
        parts = [np.asarray(self.kin.jacobian(q, p), dtype=np.float64) for p in self.points]
        for point, part in zip(self.points, parts, strict=True):
            if part.shape != q.shape[:-1] + (3, q.shape[-1]):
                raise ValueError(
                    f"kin.jacobian(q, {point!r}) returned shape {part.shape}, "
                    f"expected {q.shape[:-1] + (3, q.shape[-1])}"
                )
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=-2)

    def _weighted_jacobian(self, q: FloatArray) -> FloatArray:
        jac = self.task_jacobian(q)
        return jac * self._row_weights[:, None] if self._weighted else jac

    def _evaluate(self, q: FloatArray, checked: bool) -> tuple[FloatArray, FloatArray | None]:
        """Task positions (B, m) and, for the Jacobian variants, the weighted task Jacobian
        (B, m, n) at q (B, n): one ``position_jacobian`` call per point where the kinematics
        has it. ``checked``: shapes were verified already (by the first call of a solve)."""
        needs = self.variant.needs_jacobian
        if not needs:
            return self.task_position(q), None
        if self._position_jacobian is None or not checked:
            return self.task_position(q), self._weighted_jacobian(q)
        if len(self.points) == 1:
            pos, jac = self._position_jacobian(q, self.points[0])
        else:
            pairs = [self._position_jacobian(q, p) for p in self.points]
            pos = np.concatenate([a for a, _ in pairs], axis=-1)
            jac = np.concatenate([b for _, b in pairs], axis=-2)
        return pos, (jac * self._row_weights[:, None] if self._weighted else jac)

    def _evaluate_one(self, q: FloatArray) -> Evaluation:
        """:meth:`_evaluate` at one configuration q (n,): positions (m,) and the weighted
        Jacobian (m, n), by 1-D kinematics calls once shapes were verified (without the loaded
        object's argument checks where it offers :meth:`~fpik_codegen.Kinematics.unchecked`:
        q is a float64 (n,) array the solver made)."""
        if not self._verified or self._position_jacobian is None:
            pos, jac = self._evaluate(q[None], checked=self._verified)
            self._verified = True
            return pos[0], None if jac is None else jac[0]
        if self._one is None:
            self._one = self._one_evaluator()
        return self._one(q)

    def _one_evaluator(self) -> Callable[[FloatArray], Evaluation]:
        """The function of :meth:`_evaluate_one` once shapes were verified: one call per task
        point (``position_jacobian_<point>``, or ``position_<point>`` for the plain variant)."""
        unchecked = getattr(self.kin, "unchecked", None)
        points = self.points
        if not self.variant.needs_jacobian:
            if callable(unchecked):
                positions = [unchecked(f"position_{p}") for p in points]
            else:
                positions = [_at_point(self.kin.position, p) for p in points]
            if len(positions) == 1:
                return lambda q: (positions[0](q), None)
            return lambda q: (np.concatenate([f(q) for f in positions]), None)
        assert self._position_jacobian is not None
        if callable(unchecked):
            both = [unchecked(f"position_jacobian_{p}") for p in points]
        else:
            both = [_at_point(self._position_jacobian, p) for p in points]
        weights = self._row_weights[:, None] if self._weighted else None
        if len(both) == 1 and weights is None:
            single: Callable[[FloatArray], Evaluation] = both[0]
            return single

        def evaluate(q: FloatArray) -> Evaluation:
            if len(both) == 1:
                pos, jac = both[0](q)
            else:
                pairs = [f(q) for f in both]
                pos = np.concatenate([a for a, _ in pairs])
                jac = np.concatenate([b for _, b in pairs])
            return pos, (jac if weights is None else jac * weights)

        return evaluate

    def _project(self, q: FloatArray) -> FloatArray:
        return np.clip(q, self.lower, self.upper) if self.limits is Limits.CLAMP else q

    def _limited(self, q: FloatArray) -> BoolArray:
        if self.lower is None or self.upper is None:
            return np.zeros(q.shape[:-1], dtype=bool)
        return np.asarray(np.any((q <= self.lower) | (q >= self.upper), axis=-1))

    # -- the loop ----------------------------------------------------------------------------------
    def _iterate(
        self, x: FloatArray, q: FloatArray, tol: float, max_iter: int, e_ref: FloatArray | None
    ) -> tuple[FloatArray, FloatArray, IntArray, IntArray]:
        """The loop of the module docstring on a batch: x (B, m), q (B, n), e_ref (B,) [m] or
        None for the error at the start q.

        Returns q (B, n), err (B,), accepted iterations (B,) and status codes (B,). A NaN or
        infinite position makes err' NaN or inf, which is caught as non-finite. The Jacobian of
        an accepted iterate is evaluated with its position and carried to the next step.
        """
        size = len(q)
        pos, jac = self._evaluate(q, checked=self._verified)
        self._verified = True
        r = pos - x
        err = np.sqrt((r * r).sum(-1))
        if not np.all(np.isfinite(err)):
            raise ValueError("kin.position returned non-finite values at the start q")
        limit = self._limit(err if e_ref is None else e_ref)
        status = np.full(size, MAX_ITER_CODE, dtype=np.int64)
        iterations = np.zeros(size, dtype=np.int64)
        active = err > tol
        status[~active] = CONVERGED_CODE
        rows = np.flatnonzero(active)
        for _ in range(max_iter):
            if rows.size == 0:
                break
            whole = rows.size == size
            if whole:
                qa, ra, xa, la, ja = q, r, x, limit, jac
            else:
                qa, ra, xa, la = q[rows], r[rows], x[rows], limit[rows]
                ja = jac[rows] if jac is not None else None
            r_w = ra * self._row_weights if self._weighted else ra
            q_new = self._project(qa + self._step(r_w, ja, qa, None)[0])
            finite: BoolArray = np.all(np.isfinite(q_new), axis=-1)
            all_finite = bool(finite.all())
            q_eval = q_new if all_finite else np.where(finite[:, None], q_new, qa)
            pos_new, jac_new = self._evaluate(q_eval, checked=True)
            r_new = pos_new - xa
            err_new: FloatArray = np.sqrt((r_new * r_new).sum(-1))
            good: BoolArray = np.isfinite(err_new) & (err_new <= la)
            if not all_finite:
                good &= finite
            done: BoolArray = err_new <= tol
            if whole and bool(good.all()):
                q, r, err, jac = q_new, r_new, err_new, jac_new
                iterations += 1
                if not done.any():
                    continue
                status[done] = CONVERGED_CODE
                rows = np.flatnonzero(~done)
                continue
            keep = rows[good]
            q[keep], r[keep], err[keep] = q_new[good], r_new[good], err_new[good]
            if jac is not None and jac_new is not None:
                jac[keep] = jac_new[good]
            iterations[keep] += 1
            status[rows[~good]] = DIVERGED_CODE
            status[rows[good & done]] = CONVERGED_CODE
            rows = rows[good & ~done]
        return q, err, iterations, status

    def _step(
        self,
        r_w: FloatArray,
        jac: FloatArray | None,
        q: FloatArray,
        momentum: FloatArray | None,
    ) -> tuple[FloatArray, FloatArray | None]:
        """The joint increment (..., n) of one iteration of this solver's method, and the
        Gauss-Newton limit avoidance step it contains (None for the other methods)."""
        if self.method is Method.GAUSS_NEWTON:
            assert jac is not None
            lower, upper = self._box
            settings = self._gauss_newton(q.shape[-1])
            return gauss_newton_step(r_w, jac, q, momentum, settings, lower, upper, self._zones)
        return step(self.variant, r_w, jac, self.A, self.deform, self.damping), None

    def _gauss_newton(self, n: int) -> GaussNewtonSettings:
        """The Gauss-Newton settings for n joints (cg_steps: default n; the null space: found
        from the task Jacobian at seeded configurations unless given)."""
        if self._gn is None:
            null_space = self._null_space
            if null_space is None:
                samples = rank_samples(self._box[0], self._box[1], n)
                null_space = has_null_space(self._weighted_jacobian(samples))
            self._gn = GaussNewtonSettings(
                self.damping,
                self.max_step,
                n if self.cg_steps is None else self.cg_steps,
                self.limit_avoidance,
                null_space,
            )
            self._zones = avoidance_zones(self._box[0], self._box[1], n)
        return self._gn

    @property
    def null_space(self) -> bool:
        """Gauss-Newton: whether the task leaves a null space (more joints than task rank), where
        the limit avoidance acts and the predicted motion decays (MOMENTUM_DECAY)."""
        if self.method is not Method.GAUSS_NEWTON:
            raise ValueError("null_space is a setting of method 'gauss_newton'")
        if self.n is None:
            raise ValueError("null_space needs kin.n_joints")
        return self._gauss_newton(self.n).null_space

    def _iterate_one(
        self,
        x: FloatArray,
        q: FloatArray,
        tol: float,
        max_iter: int,
        limit: float,
        momentum: FloatArray | None = None,
        evaluation: Evaluation | None = None,
    ) -> tuple[FloatArray, float, int, int, FloatArray, Evaluation | None]:
        """:meth:`_iterate` for one row, x (m,) and q (n,), with the divergence limit [m] given:
        the same arithmetic on 1-D arrays and Python floats (the Gauss-Newton step on lists of
        floats, :mod:`.newton_floats`), without the batch bookkeeping (the per-step path of
        :meth:`track`). ``momentum`` (n,): the Gauss-Newton first iteration's predicted motion.
        ``evaluation``: the positions and weighted Jacobian at q when the caller has them (the
        previous track step ended at q). Returns q, err, accepted iterations, status code, the
        sum of the Gauss-Newton avoidance steps taken (zeros for the other methods) and the
        evaluation at the returned q (None after a rejected evaluation)."""
        if evaluation is None:
            evaluation = self._evaluate_one(q)
        pos, jac = evaluation
        r = pos - x
        err = math.sqrt(float(r @ r))
        if not math.isfinite(err):
            raise ValueError("kin.position returned non-finite values at the start q")
        fixed = self.variant.is_fixed_point and self.method is Method.FIXED_POINT
        newton = self.method is Method.GAUSS_NEWTON
        # the clamp's bounds, None when the limits are ignored or the kinematics has none
        lower, upper = (self.lower, self.upper) if self.limits is Limits.CLAMP else (None, None)
        A, deform, weights = self.A, self.deform, self._row_weights  # noqa: N806
        floats = deform.kind is DeformKind.LINEAR  # F(xi) = xi/2 + D: exact on Python floats
        settings = self._gauss_newton(len(q)) if newton else None
        floats_step = newton and self.m * len(q) <= FLOAT_STEP_ENTRIES
        box = self._float_box() if floats_step else None
        k = 0
        avoided = np.zeros_like(q)
        while True:
            if err <= tol:
                return q, err, k, CONVERGED_CODE, avoided, evaluation
            if k >= max_iter:
                return q, err, k, MAX_ITER_CODE, avoided, evaluation
            r_w = r * weights if self._weighted else r
            if fixed:
                d = r_w if jac is None else r_w @ jac
                norm = math.sqrt(float(d @ d))
                # F on a Python float where it is the linear F, else on a NumPy scalar
                length = deform.step_lengths(A, norm if floats else np.float64(norm))
                scale = float(length) / norm if norm > 0 else 0.0
                q_new = q + scale * d
            elif settings is not None:
                assert jac is not None
                v = None if momentum is None or k > 0 else momentum
                if floats_step:  # a small Jacobian: lists of floats beat NumPy's calls
                    listed, avoid_listed = gauss_newton_floats(
                        r_w.tolist(), jac.tolist(), q.tolist(), _listed(v), settings, box
                    )
                    step, avoid = np.array(listed), _array(avoid_listed)
                else:
                    step, avoid = gauss_newton_step_one(
                        r_w, jac, q, v, settings, self._box[0], self._box[1], self._zones
                    )
                q_new = q + step
                if avoid is not None:
                    avoided = avoided + avoid
            else:
                batch = None if jac is None else jac[None]
                q_new = q + self._step(r_w[None], batch, q[None], None)[0][0]
            if lower is not None and upper is not None:
                q_new = np.minimum(np.maximum(q_new, lower), upper)
            # a finite sum of squares means finite entries; an infinite one may be an overflow
            if not math.isfinite(float(q_new @ q_new)) and not np.isfinite(q_new).all():
                return q, err, k, DIVERGED_CODE, avoided, evaluation
            candidate = self._evaluate_one(q_new)
            r_new = candidate[0] - x
            err_new = math.sqrt(float(r_new @ r_new))
            if not err_new <= limit:  # also NaN
                # no evaluation handed on: a kinematics object may reuse its output arrays
                return q, err, k, DIVERGED_CODE, avoided, None
            q, r, err, evaluation = q_new, r_new, err_new, candidate
            jac = candidate[1]
            k += 1

    def _float_box(self) -> tuple[list[float], list[float], list[float]] | None:
        """The joint limits and avoidance zones as lists (the Gauss-Newton step on floats), or
        None when the kinematics has no limits; made once."""
        lower, upper = self._box
        if lower is None or upper is None:
            return None
        if self._box_lists is None:
            self._box_lists = lower.tolist(), upper.tolist(), self._zones.tolist()
        return self._box_lists

    def _limit(self, e_ref: FloatArray) -> FloatArray:
        check_reference(e_ref, self.m, self.divergence_ratio)  # the C trackers: BAD_INPUT
        return self.divergence_ratio * np.maximum(e_ref, DIVERGENCE_FLOOR)

    def _cold(self) -> FixedPointSolver:
        """This solver for a cold solve: the Gauss-Newton limit avoidance is a tracking aid
        (from far starts it lowers the rate of success), so a solve runs without it."""
        if self.method is not Method.GAUSS_NEWTON or self.limit_avoidance == 0.0:
            return self
        other = copy.copy(self)
        other.limit_avoidance = 0.0
        if self._gn is not None:
            other._gn = replace(self._gn, limit_avoidance=0.0)
        return other

    def _settings(
        self, limits: Limits | str | None, predictor: Predictor | str | None = None
    ) -> tuple[FixedPointSolver, Predictor]:
        """This solver, or a copy with other limits; and the predictor to use."""
        mode = self.predictor if predictor is None else predictor_of(predictor)
        if limits is None or limits_of(limits) is self.limits:
            return self, mode
        other = copy.copy(self)
        other.limits = limits_of(limits)
        other.lower, other.upper = _limit_arrays(self.kin, self.n, other.limits)
        return other, mode

    @property
    def _track_iterations(self) -> int:
        """Iterations per track step when the solver sets none."""
        return GN_ITERATIONS if self.method is Method.GAUSS_NEWTON else DEFAULT_ITERATIONS

    @property
    def solve_iterations(self) -> int:
        """The iteration budget of one attempt of :meth:`solve` when ``max_iter`` is not given:
        its own, independent of the per-step ``iterations`` of :meth:`track` (50 for the
        Gauss-Newton method, 1000 for the fixed-point method)."""
        return GN_SOLVE_ITERATIONS if self.method is Method.GAUSS_NEWTON else FP_SOLVE_ITERATIONS

    @property
    def default_restarts(self) -> int:
        """Restarts of :meth:`solve` when ``restarts`` is not given (16 for the Gauss-Newton
        method, 0 for the fixed-point method, whose solves are slow)."""
        return GN_RESTARTS if self.method is Method.GAUSS_NEWTON else 0

    def solve(
        self,
        x_target: ArrayLike,
        q0: ArrayLike,
        tol: float = 1e-9,
        max_iter: int | None = None,
        predictor: Predictor | str | None = None,
        limits: Limits | str | None = None,
        restarts: int | None = None,
    ) -> SolveResult:
        """Solve f(q) = x_target from q0, restarting from seeds if that fails.

        The attempt from q0 runs up to ``max_iter`` iterations. If it does not reach ``tol``,
        up to ``restarts`` attempts follow from deterministic seeds spread over the joint box
        (:func:`~fpik_codegen.solver.seeds.restart_seeds`, solved RESTART_CHUNK = 4 at a time),
        taken in order: the first that converges is the result, as in the generated C's
        ``<name>_<solver>_solve_restarts``. The result says whether it converged, the
        iterations of every attempt up to it, the restarts tried and the error reached (the
        smallest over the attempts when none converged).

        Args:
            x_target: (m,) stacked target positions of ``points`` [m]; for many targets at once
                use :meth:`solve_batch`.
            q0: (n,) start joints [rad].
            tol: stop once ||f(q) - x|| <= tol [m], >= 0.
            max_iter: iteration budget of each attempt, >= 0 (default :attr:`solve_iterations`;
                the per-step ``iterations`` of :meth:`track` are not a solve's budget).
            predictor: accepted for symmetry with :meth:`track` (one target: no effect).
            limits: "clamp" or "ignore" (default: the solver's).
            restarts: attempts from seeds after q0's, >= 0 (default :attr:`default_restarts`).
        """
        if np.ndim(x_target) == 2:
            raise ValueError(
                f"x_target must have shape ({self.m},); for a batch of targets (B, {self.m}) "
                "use solve_batch()"
            )
        x = finite_array(
            x_target, "x_target", (self.m,), f"3 coordinates per point of {self.points}, m"
        )
        solver, _ = self._settings(limits, predictor)
        tries = count(self.default_restarts if restarts is None else restarts, "restarts", 0)
        q_start = self._joints(q0, "q0")
        first = solver.solve_batch(x[None], q_start, tol, max_iter)[0]
        if first.converged or tries == 0:
            return first
        lower, upper = self._box
        used, total, best = 0, first.iterations, first
        while used < tries:
            chunk = min(RESTART_CHUNK, tries - used)
            seeds = restart_seeds(lower, upper, len(q_start), used + 1, chunk)
            batch = solver.solve_batch(np.repeat(x[None], chunk, axis=0), seeds, tol, max_iter)
            for index in range(chunk):  # in order, as the C solve_restarts tries them
                attempt = batch[index]
                total += attempt.iterations
                used += 1
                if attempt.converged or attempt.error < best.error:
                    best = attempt
                if attempt.converged:
                    return replace(best, iterations=total, restarts=used)
        return replace(best, iterations=total, restarts=used)

    def solve_batch(
        self,
        x_targets: ArrayLike,
        q0: ArrayLike,
        tol: float = 1e-9,
        max_iter: int | None = None,
        limits: Limits | str | None = None,
    ) -> BatchSolveResult:
        """Solve B independent targets x_targets (B, m) [m] at once from q0 (n,) or (B, n) [rad].

        Each row runs the loop of the module docstring on its own (its own e_ref, stop and
        status); the arithmetic is vectorised over rows, never a Python loop over B. No
        restarts: ``max_iter`` (default :attr:`solve_iterations`) is each row's budget.
        """
        solver, _ = self._settings(limits)
        x = finite_array(
            x_targets, "x_targets", (None, self.m), f"B targets of {self.m} coordinates, m"
        )
        q = self._joints(q0, "q0", batch=len(x))
        q = np.broadcast_to(q, (len(x), q.shape[-1])).astype(np.float64)
        tol = finite_number(tol, "tol")
        if tol < 0.0:
            raise ValueError(f"tol must be >= 0 (metres), got {tol!r}")
        budget = count(self.solve_iterations if max_iter is None else max_iter, "max_iter", 0)
        self._warn_gain(q)
        q, err, iterations, codes = solver._cold()._iterate(x, q, tol, budget, None)
        return BatchSolveResult(
            q, codes == CONVERGED_CODE, iterations, err, codes, solver._limited(q)
        )

    def track(
        self,
        x_traj: ArrayLike,
        q0: ArrayLike,
        iterations: int | None = None,
        tol: float = 0.0,
        predictor: Predictor | str | None = None,
        limits: Limits | str | None = None,
    ) -> TrackResult:
        """Track a trajectory x_traj (N, m) [m] from q0 (n,) [rad].

        Step k starts from step k-1's result (step 0 from q0; with ``predictor="linear"`` from
        ``2 q[k-1] - q[k-2]`` for k >= 2, projected onto the limits when clamping) and runs up
        to ``iterations`` iterations, stopping early once the error is <= tol [m]. The
        divergence reference is e_ref = max(error at q0, max_k ||x[k] - x[k-1]||) for the whole
        trajectory. Omitted keywords come from the solver's settings.
        """
        solver, mode = self._settings(limits, predictor)
        x = finite_array(x_traj, "x_traj", (None, self.m), f"N samples of {self.m} coordinates, m")
        if len(x) == 0:
            raise ValueError("x_traj must have at least one sample (shape (N, m) with N >= 1)")
        q_prev = self._joints(q0, "q0")[None]
        default = self.iterations if self.iterations is not None else self._track_iterations
        budget = count(default if iterations is None else iterations, "iterations", 0)
        tol = finite_number(tol, "tol")
        if tol < 0.0:
            raise ValueError(f"tol must be >= 0 (metres), got {tol!r}")
        self._warn_gain(q_prev)
        r0 = self.task_position(q_prev[0]) - x[0]
        jumps = np.sqrt(np.sum(np.diff(x, axis=0) ** 2, axis=-1))
        e_ref = max(float(np.sqrt(np.sum(r0 * r0))), float(np.max(jumps, initial=0.0)))
        limit = float(self._limit(np.array([e_ref]))[0])
        n_steps, n = len(x), q_prev.shape[-1]
        q_out = np.empty((n_steps, n))
        err_out = np.empty(n_steps)
        it_out = np.empty(n_steps, dtype=np.int64)
        codes = np.empty(n_steps, dtype=np.int64)
        newton = self.method is Method.GAUSS_NEWTON
        null_space = newton and solver._gauss_newton(n).null_space
        predicted, avoided = np.zeros(n), np.zeros(n)
        start = q_prev[0]
        evaluation: Evaluation | None = None  # at start, when the last step ended there
        for k in range(n_steps):
            momentum = None
            if mode is Predictor.LINEAR and k >= 2:
                if newton:  # the predicted motion is the first iteration's damping target
                    motion = q_out[k - 1] - q_out[k - 2]
                    predicted = next_momentum(motion, avoided, predicted, null_space)
                    momentum = predicted
                else:
                    start = solver._project(2.0 * q_out[k - 1] - q_out[k - 2])
                    evaluation = None
            else:
                predicted = np.zeros(n)
            q_k, err_out[k], it_out[k], codes[k], avoided, evaluation = solver._iterate_one(
                x[k], start, tol, budget, limit, momentum, evaluation
            )
            q_out[k] = q_k
            start = q_k
        return TrackResult(
            q_out, err_out, it_out, codes == CONVERGED_CODE, codes, limit, solver._limited(q_out)
        )

    # -- pose tasks --------------------------------------------------------------------------------
    def _pose(self) -> float:
        if self.pose_length is None:
            raise ValueError(
                "pose methods need a pose task: FixedPointSolver.from_solver(kin, name) of a "
                "pose solver, or pose_length= with points (origin, x point, y point)"
            )
        return self.pose_length

    def target(self, T: ArrayLike) -> FloatArray:  # noqa: N803
        """Pose(s) T (..., 4, 4) of the task frame -> stacked targets (..., m) [m]."""
        return pose_target(T, self._pose())

    def track_pose(self, T_traj: ArrayLike, q0: ArrayLike, **options: Any) -> PoseTrackResult:  # noqa: N803
        """:meth:`track` of ``target(T_traj)`` (N, 4, 4), plus per step the frame origin's
        position error [m] and the orientation error [rad]."""
        length = self._pose()
        t = poses(T_traj, "T_traj")
        if t.ndim != 3:
            raise ValueError(f"T_traj must have shape (N, 4, 4), got {t.shape}")
        result = self.track(pose_target(t, length), q0, **options)
        position, orientation = pose_errors(self.task_position(result.q), t, length)
        return PoseTrackResult(
            **vars(result), position_error=position, orientation_error=orientation
        )

    def solve_pose(self, T: ArrayLike, q0: ArrayLike, **options: Any) -> PoseSolveResult:  # noqa: N803
        """:meth:`solve` of ``target(T)`` (4, 4), plus the position error [m] and the orientation
        error [rad] of the result."""
        length = self._pose()
        t = poses(T, "T")
        if t.shape != (4, 4):
            raise ValueError(f"T must have shape (4, 4), got {t.shape}")
        result = self.solve(pose_target(t, length), q0, **options)
        position, orientation = pose_errors(self.task_position(result.q), t, length)
        return PoseSolveResult(
            **vars(result), position_error=float(position), orientation_error=float(orientation)
        )

    # -- diagnostics -------------------------------------------------------------------------------
    def check_gain(self, q: ArrayLike, warn: bool = False) -> GainCheck:
        """Local stability of the fixed-point iteration at joints q (n,) [rad] (class GainCheck)."""
        if self.method is not Method.FIXED_POINT:
            raise ValueError("check_gain applies to method 'fixed_point' (eq. 1): it checks A")
        if not self.variant.is_fixed_point:
            raise ValueError(
                f"check_gain applies to the fixed-point variants (plain, transposed), "
                f"not {self.variant.value!r}"
            )
        q = self._joints(q, "q")
        check = self._gain_checks(q[None])[0]
        if warn and not check.ok:
            warnings.warn(gain_message(check, self.variant), GainWarning, stacklevel=2)
        return check

    def _gain_checks(self, q: FloatArray) -> list[GainCheck]:
        jacobian_w = self._weighted_jacobian(q)
        return gain_checks(jacobian_w, self.effective_gain, self.deform.slope, self.variant)

    def _warn_gain(self, q: FloatArray) -> None:
        if not self.variant.is_fixed_point or self.method is not Method.FIXED_POINT:
            return
        failing = [c for c in self._gain_checks(q) if not c.ok]
        if failing:
            warnings.warn(gain_message(failing[0], self.variant), GainWarning, stacklevel=3)


def _at_point(method: Callable[[FloatArray, str], Any], point: str) -> Callable[[FloatArray], Any]:
    """``method(q, point)`` as a function of q (the point passed by position, as the protocol
    names no keyword)."""
    return lambda q: method(q, point)


def _listed(vector: FloatArray | None) -> list[float] | None:
    return None if vector is None else vector.tolist()


def _array(values: list[float] | None) -> FloatArray | None:
    return None if values is None else np.array(values)


def _point_names(kin: Any, points: Sequence[str]) -> tuple[str, ...]:
    if isinstance(points, str) or not isinstance(points, Sequence) or not points:
        raise ValueError(f"points must be a non-empty sequence of point names, got {points!r}")
    names = tuple(points)
    if len(set(names)) != len(names):
        raise ValueError(f"points must not repeat a name, got {names}")
    known = getattr(kin, "points", None)
    for point in names:
        if not isinstance(point, str):
            raise ValueError(f"point names must be strings, got {point!r}")
        if known is not None and point not in known:
            raise ValueError(f"unknown point {point!r} (the kinematics has: {', '.join(known)})")
    return names


def _weights(weights: Sequence[float] | None, size: int) -> tuple[float, ...]:
    if weights is None:
        return (1.0,) * size
    if isinstance(weights, str) or not isinstance(weights, Sequence):
        raise ValueError(f"weights must be None or a sequence of numbers, got {weights!r}")
    if len(weights) != size:
        raise ValueError(f"weights must have one entry per point ({size}), got {len(weights)}")
    values = tuple(finite_number(w, "weights entry") for w in weights)
    if any(w <= 0.0 for w in values):
        raise ValueError(f"weights must be > 0, got {values}")
    return values


def _ratio(value: float) -> float:
    ratio = math.inf if value == math.inf else finite_number(value, "divergence_ratio")
    if not ratio > 1.0:
        raise ValueError(
            f"divergence_ratio must be > 1 (or math.inf: detect only non-finite iterates), "
            f"got {value!r}"
        )
    return ratio


def _limit_arrays(
    kin: Any, n: int | None, limits: Limits
) -> tuple[FloatArray | None, FloatArray | None]:
    """Lower and upper joint limits (n,) from ``kin.joint_limits`` (None: the kinematics has
    none); clamping without them is an error."""
    table = getattr(kin, "joint_limits", None)
    if table is None:
        if limits is Limits.CLAMP:
            raise ValueError("limits='clamp' needs kin.joint_limits (n x 2, +-inf where none)")
        return None, None
    array = np.asarray(table, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 2 or (n is not None and array.shape[0] != n):
        raise ValueError(f"kin.joint_limits must have shape (n, 2), got {array.shape}")
    return array[:, 0].copy(), array[:, 1].copy()
