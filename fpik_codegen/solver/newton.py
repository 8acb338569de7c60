"""The Gauss-Newton method: one damped Gauss-Newton step per iteration, matrix-free.

Eq. 1 with ``x~ = J^T x`` shrinks the error along a direction of singular value sigma by about
``(|A| / 2) sigma^2`` per iteration, so near a singularity the weak directions are never
corrected. This method instead solves, at every iteration, the damped linearised problem

    minimise  ||J_w dq + e_w||^2 + lambda^2 ||dq - dq_0||^2,   lambda^2 = lambda_0^2 + ||e_w||^2

by ``cg_steps`` steps of the conjugate-gradient method on its normal equations (CGLS), which
needs only products with J_w and J_w^T: no matrix is formed, factorised or inverted, the work
per iteration is fixed (no early exit), and the memory is a few vectors. ``dq_0`` is what the
step falls back to in directions the task does not see (the damping pulls towards it):

- tracking, first iteration of a step with the linear predictor: the last step's joint motion
  ``v = q[k-1] - q[k-2]``, so the arm keeps its momentum through a singular crossing instead of
  stopping in the weak direction;
- a task with a null space (more joints than task rank, e.g. a 7-joint arm's pose): kept as it
  is, that motion would carry the self-motion forward undamped and drift the arm into a limit.
  So the prediction ``m`` forgets: ``m_k = v - S - (1 - rho) m_{k-1}`` (rho = 0.98, S: the
  avoidance steps of the last step), which is ``rho m_{k-1} + delta`` (the task's own
  corrections, below) when nothing was clamped: the self-motion the task does not drive decays
  with a time constant of 50 steps, while a singular crossing (where the weak direction is
  unobservable for a few steps) keeps its momentum. A joint-limit avoidance step ``s`` is added:
  ``dq_0 = m + s``; later iterations of a step and solves use ``dq_0 = s``;
- otherwise 0.

Then ``dq = dq_0 + delta`` with ``delta`` from CGLS on ``J_w delta = -(e_w + J_w dq_0)`` with
damping ``lambda^2``, and ``dq`` is scaled down to ``||dq|| <= max_step``. Near the solution
``lambda`` is ``lambda_0`` (0.01 m/rad): directions with sigma >> lambda_0 are solved exactly,
directions with sigma << lambda_0 (at a singularity) follow ``dq_0`` and move by at most
``||e|| / (2 lambda)``: no "yank". Far from it (a cold start) the ``||e||^2`` term makes the
step a short, safe one, as in Levenberg-Marquardt with Sugihara's damping.

The avoidance step of joint j with limits [lo, hi]: within the zone ``m_j = clip(0.2 (hi - lo),
0.05, 0.5)`` of a limit it pushes away, ``s_j = beta m_j (max(0, 1 - (q_j - lo)/m_j)^2 -
max(0, 1 - (hi - q_j)/m_j)^2)`` [rad], elsewhere 0 (a one-sided limit uses m_j = 0.5).

Every function works on one problem (1-D vectors) or a batch (a leading axis B); those named
``..._one`` take one problem only and keep its scalars as Python floats, with fewer NumPy calls
(the per-step path of ``track``; :mod:`.newton_floats` has the step on lists of floats). The
generated C computes the same, in the same order of operations
(:mod:`fpik_codegen.codegen.backends.c_tracker.c_newton`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fpik_codegen.settings import (
    GN_DAMPING,
    GN_ERROR_DAMPING,
    GN_LIMIT_AVOIDANCE,
    GN_MAX_STEP,
    GN_ZONE_FRACTION,
    GN_ZONE_MAX,
    GN_ZONE_MIN,
)
from fpik_codegen.solver.seeds import joint_box

FloatArray = NDArray[np.float64]

#: Configurations sampled (seeded) to decide whether a task leaves a null space.
RANK_SAMPLES = 16
#: A singular value below this fraction of the largest counts as zero in that rank test.
RANK_TOLERANCE = 1e-8
RANK_SEED = 20261218
#: rho: the share of the predicted motion a task with a null space keeps from step to step.
MOMENTUM_DECAY = 0.98


@dataclass(frozen=True)
class GaussNewtonSettings:
    """The settings of a Gauss-Newton step (see the module docstring).

    ``damping``: lambda_0 [m/rad], >= 0. ``max_step``: the largest ||dq|| [rad], > 0.
    ``cg_steps``: CGLS steps of an iteration's solve.
    ``limit_avoidance``: beta, >= 0 (0: off). ``null_space``: the task leaves a null space, so
    the predicted motion decays (MOMENTUM_DECAY) and the avoidance acts.
    """

    damping: float = GN_DAMPING
    max_step: float = GN_MAX_STEP
    cg_steps: int = 1
    limit_avoidance: float = GN_LIMIT_AVOIDANCE
    null_space: bool = False


def matvec(jacobian: FloatArray, vector: FloatArray) -> FloatArray:
    """``J p``: (..., m, n), (..., n) -> (..., m)."""
    if vector.ndim == 1:
        one: FloatArray = jacobian @ vector
        return one
    out: FloatArray = np.matmul(jacobian, vector[..., None])[..., 0]
    return out


def rmatvec(jacobian: FloatArray, vector: FloatArray) -> FloatArray:
    """``J^T r``: (..., m, n), (..., m) -> (..., n)."""
    if vector.ndim == 1:
        one: FloatArray = vector @ jacobian
        return one
    out: FloatArray = np.matmul(vector[..., None, :], jacobian)[..., 0, :]
    return out


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    if a.ndim == 1:
        return np.asarray(a @ b)
    out: FloatArray = np.einsum("bi,bi->b", a, b)
    return out


def _ratio(top: FloatArray, bottom: FloatArray) -> FloatArray:
    """top / bottom where bottom > 0, else 0 (no division by zero)."""
    if np.ndim(top) == 0:
        return np.asarray(float(top) / float(bottom) if bottom > 0.0 else 0.0)
    out: FloatArray = np.divide(top, bottom, out=np.zeros(np.shape(top)), where=bottom > 0.0)
    return out


def cgls(jacobian: FloatArray, rhs: FloatArray, lam2: FloatArray, steps: int) -> FloatArray:
    """``steps`` CGLS steps from 0 on ``min ||J x - b||^2 + lam2 ||x||^2``: (..., m, n),
    (..., m), (...) -> x (..., n), for one problem (1-D b) or a batch. Branch-free: a step whose
    curvature or residual is zero adds nothing."""
    x = np.zeros(rhs.shape[:-1] + jacobian.shape[-1:])
    lam = np.asarray(lam2)[..., None]
    r = rhs.copy()
    s = rmatvec(jacobian, r)
    p = s.copy()
    gamma = _dot(s, s)
    for _ in range(steps):
        t = matvec(jacobian, p)
        curvature = _dot(t, t) + np.asarray(lam2) * _dot(p, p)
        alpha = _ratio(gamma, curvature)[..., None]
        x += alpha * p
        r -= alpha * t
        s = rmatvec(jacobian, r) - lam * x
        gamma_next = _dot(s, s)
        beta = _ratio(gamma_next, gamma)[..., None]
        p = s + beta * p
        gamma = gamma_next
    return x


def cgls_one(jacobian: FloatArray, rhs: FloatArray, lam2: float, steps: int) -> FloatArray:
    """:func:`cgls` of one problem, (m, n), (m,), a float -> x (n,): the same steps on 1-D
    arrays with the scalars as Python floats (thirteen NumPy calls per step)."""
    transposed = jacobian.T
    r = rhs
    s = transposed @ r
    x = np.zeros(jacobian.shape[-1])
    p = s
    gamma = float(s @ s)
    for _ in range(steps):
        t = jacobian @ p
        curvature = float(t @ t) + lam2 * float(p @ p)
        alpha = gamma / curvature if curvature > 0.0 else 0.0
        x = x + alpha * p
        r = r - alpha * t
        s = transposed @ r - lam2 * x
        gamma_next = float(s @ s)
        beta = gamma_next / gamma if gamma > 0.0 else 0.0
        p = s + beta * p
        gamma = gamma_next
    return x


def avoidance_zones(lower: FloatArray | None, upper: FloatArray | None, n: int) -> FloatArray:
    """The zone m_j [rad or m] of each joint's avoidance (module docstring); 0 where a joint has
    no limit at all."""
    zones = np.zeros(n)
    if lower is None or upper is None:
        return zones
    for j in range(n):
        lo, hi = float(lower[j]), float(upper[j])
        if np.isfinite(lo) and np.isfinite(hi):
            zones[j] = min(max(GN_ZONE_FRACTION * (hi - lo), GN_ZONE_MIN), GN_ZONE_MAX)
        elif np.isfinite(lo) or np.isfinite(hi):
            zones[j] = GN_ZONE_MAX
    return zones


def avoidance_step(
    q: FloatArray, lower: FloatArray, upper: FloatArray, zones: FloatArray, weight: float
) -> FloatArray:
    """The joint-limit avoidance step s (B, n) [rad] at q (B, n) (module docstring)."""
    s = np.zeros_like(q)
    for j in np.flatnonzero(zones > 0.0):
        m = zones[j]
        push = np.zeros(q.shape[:-1])
        if np.isfinite(lower[j]):
            near_lower = np.maximum(0.0, 1.0 - (q[..., j] - lower[j]) / m)
            push = push + near_lower * near_lower
        if np.isfinite(upper[j]):
            near_upper = np.maximum(0.0, 1.0 - (upper[j] - q[..., j]) / m)
            push = push - near_upper * near_upper
        s[..., j] = (weight * m) * push
    return s


def avoidance_step_one(
    q: Sequence[float],
    lower: Sequence[float],
    upper: Sequence[float],
    zones: Sequence[float],
    weight: float,
) -> list[float]:
    """:func:`avoidance_step` of one configuration, on Python floats (sequences of n)."""
    s = [0.0] * len(q)
    for j, m in enumerate(zones):
        if not m > 0.0:
            continue
        push = 0.0
        if math.isfinite(lower[j]):
            near_lower = max(0.0, 1.0 - (q[j] - lower[j]) / m)
            push = push + near_lower * near_lower
        if math.isfinite(upper[j]):
            near_upper = max(0.0, 1.0 - (upper[j] - q[j]) / m)
            push = push - near_upper * near_upper
        s[j] = (weight * m) * push
    return s


def gauss_newton_step(
    residual_w: FloatArray,
    jacobian_w: FloatArray,
    q: FloatArray,
    momentum: FloatArray | None,
    settings: GaussNewtonSettings,
    lower: FloatArray | None,
    upper: FloatArray | None,
    zones: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """The joint increment dq (..., n) [rad] of one Gauss-Newton iteration and the avoidance
    step s it contains (module docstring).

    ``momentum``: the first iteration's predicted motion (:func:`next_momentum`), or None (no
    predictor, later iterations of a step, or a solve).
    """
    lam2 = settings.damping * settings.damping + GN_ERROR_DAMPING * _dot(residual_w, residual_w)
    avoid = settings.null_space and settings.limit_avoidance > 0.0
    if avoid and lower is not None and upper is not None:
        s = avoidance_step(q, lower, upper, zones, settings.limit_avoidance)
    else:
        s = np.zeros_like(q)
    start = s if momentum is None else momentum + s
    rhs = -(residual_w + matvec(jacobian_w, start))
    dq = start + cgls(jacobian_w, rhs, lam2, settings.cg_steps)
    norm = np.sqrt(_dot(dq, dq))
    scale = np.where(norm > settings.max_step, settings.max_step / np.maximum(norm, 1e-300), 1.0)
    out: FloatArray = dq * scale[..., None]
    return out, s


def gauss_newton_step_one(
    residual_w: FloatArray,
    jacobian_w: FloatArray,
    q: FloatArray,
    momentum: FloatArray | None,
    settings: GaussNewtonSettings,
    lower: FloatArray | None,
    upper: FloatArray | None,
    zones: FloatArray,
) -> tuple[FloatArray, FloatArray | None]:
    """:func:`gauss_newton_step` of one problem (1-D residual (m,), Jacobian (m, n), q (n,)),
    on 1-D arrays with :func:`cgls_one`; the avoidance step is None where it does not act."""
    lam2 = settings.damping * settings.damping + GN_ERROR_DAMPING * float(residual_w @ residual_w)
    s = None
    avoid = settings.null_space and settings.limit_avoidance > 0.0
    if avoid and lower is not None and upper is not None:
        listed = avoidance_step_one(
            q.tolist(), lower.tolist(), upper.tolist(), zones.tolist(), settings.limit_avoidance
        )
        s = np.array(listed)
    start = s if momentum is None else (momentum if s is None else momentum + s)
    if start is None:
        dq = cgls_one(jacobian_w, -residual_w, lam2, settings.cg_steps)
    else:
        rhs = -(residual_w + jacobian_w @ start)
        dq = start + cgls_one(jacobian_w, rhs, lam2, settings.cg_steps)
    norm = math.sqrt(float(dq @ dq))
    if norm > settings.max_step:
        dq = dq * (settings.max_step / max(norm, 1e-300))
    return dq, s


def next_momentum(
    motion: FloatArray, avoided: FloatArray, previous: FloatArray, null_space: bool
) -> FloatArray:
    """The predicted motion of the next track step's first iteration from the last step's joint
    motion q[k-1] - q[k-2]: that motion itself, or, for a task with a null space, the motion
    without the avoidance steps it took (``avoided``) and with the previous prediction
    (``previous``) decayed by MOMENTUM_DECAY, ``motion - avoided - (1 - rho) previous``
    (module docstring)."""
    if not null_space:
        return motion
    out: FloatArray = motion - avoided - (1.0 - MOMENTUM_DECAY) * previous
    return out


def has_null_space(jacobian: FloatArray) -> bool:
    """Whether a task whose Jacobians at sampled configurations are ``jacobian`` (S, m, n) leaves
    a null space: its largest numerical rank over the samples is below n."""
    n = jacobian.shape[-1]
    finite = np.all(np.isfinite(jacobian), axis=(-2, -1))
    if not np.any(finite):
        return False
    values = np.linalg.svd(jacobian[finite], compute_uv=False)
    ranks = np.sum(values > RANK_TOLERANCE * np.maximum(values[:, :1], 1e-300), axis=-1)
    return bool(np.max(ranks) < n)


def rank_samples(lower: FloatArray | None, upper: FloatArray | None, n: int) -> FloatArray:
    """RANK_SAMPLES seeded configurations (RANK_SAMPLES, n) in the joint box (unlimited joints:
    [-pi, pi])."""
    lo, hi = joint_box(lower, upper, n)
    rng = np.random.default_rng(RANK_SEED)
    samples: FloatArray = lo + (hi - lo) * rng.random((RANK_SAMPLES, n))
    return samples
