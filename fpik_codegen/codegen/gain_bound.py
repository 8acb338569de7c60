"""The gain bound S of a transposed solver: sigma_max(J_w(q))^2 over the joint-limit box.

Locally, eq. 1 with ``x~ = J^T x`` converges wherever ``0 < -A < 4 / sigma_max(J_w)^2``
(docs/theory.md), so an S with ``sigma_max(J_w(q))^2 <= S`` on the whole box makes every
``0 < -A < 4 / S`` stable everywhere in it; the default ``A = -2 / S`` critically damps the
stiffest direction.

What S is, exactly (it is an estimate with a margin, not an interval certificate):

1. ``J_w`` is the weighted stacked position Jacobian of the solver's points, evaluated here by an
   independent numeric chain (NumPy, from the spec's transforms with the parameter defaults), not
   by generated code.
2. The box is the joints' limits; an unlimited revolute joint ranges over [-pi, pi] (the full
   circle). A revolute first joint is dropped: rotating it rotates every row block of J_w by
   the same rotation, which leaves the singular values unchanged.
3. ``SAMPLES`` configurations (a seeded uniform sample, the same on every run) are evaluated; from
   the ``STARTS`` best, projected gradient ascent (central differences) climbs to local maxima.
   The largest value found, ``sampled_max``, is attained in the box, so ``sampled_max <= true
   maximum``.
4. ``S = MARGIN * sampled_max``, rounded up to 4 significant digits: S is at most ~1.1x the true
   maximum (the 1.5x tightness the issue asks for holds by construction), and it is above the
   true maximum unless the ascent missed the global maximum by more than 10%.
   The default A = -2/S keeps the iteration stable unless the true maximum exceeds 2 S.

A rigorous bound was measured against this: a Lipschitz bound on the Jacobian over boxes
(||dJ/dq_k|| <= the distance of the points from axis k) needs boxes about 0.02 rad wide near the
maximum for 1.5x tightness, about 1e8 boxes for a 7-joint arm, not seconds; the Frobenius norm
(a rigorous bound without subdivision) is 1.87x the true maximum on the paper arm. The tests check
S against many more independent samples of the generated kinematics.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy
from numpy.typing import NDArray

from fpik_codegen.settings import Method, SolverVariant
from fpik_codegen.solver.newton import has_null_space, rank_samples
from fpik_codegen.spec.arm import TOOL_FRAME, ArmSpec, JointType, SolverSpec
from fpik_codegen.spec.transforms import Matrix

FloatArray = NDArray[np.float64]

SAMPLES = 20000
STARTS = 16
ASCENT_STEPS = 150
MARGIN = 1.1
SEED = 20240601


@dataclass(frozen=True)
class GainBound:
    """S (``value``) with how it was found: the largest value attained (``sampled_max``), the
    number of configurations evaluated and the time it took [s]."""

    value: float
    sampled_max: float
    evaluations: int
    seconds: float


class NumericChain:
    """The arm's chain in NumPy with the parameter defaults: frames and point Jacobians."""

    def __init__(self, spec: ArmSpec) -> None:
        defaults = {sympy.Symbol(p.name): p.default for p in spec.parameters}
        self.spec = spec
        self.n = spec.n_joints
        self.base = _numeric(spec.base, defaults)
        self.tool = _numeric(spec.tool, defaults)
        self.before = [_numeric(j.before, defaults) for j in spec.joints]
        self.after = [_numeric(j.after, defaults) for j in spec.joints]
        self.axis = [np.array([float(v.subs(defaults)) for v in j.axis]) for j in spec.joints]
        self.offset = [float(sympy.sympify(j.offset).subs(defaults)) for j in spec.joints]
        self.revolute = [j.type is JointType.REVOLUTE for j in spec.joints]
        self.axis_after = [not _identity(j.before) for j in spec.joints]
        self.points = {
            p.name: (
                self.n if p.frame == TOOL_FRAME else int(p.frame),
                p.frame == TOOL_FRAME,
                np.array([float(sympy.sympify(v).subs(defaults)) for v in p.offset]),
            )
            for p in spec.points
        }

    def _motion(self, i: int, q: FloatArray) -> FloatArray:
        amount = q + self.offset[i]
        u = self.axis[i]
        out = np.zeros((len(q), 4, 4))
        out[:, 3, 3] = 1.0
        if self.revolute[i]:
            c, s = np.cos(amount), np.sin(amount)
            cross = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
            outer = np.outer(u, u)
            out[:, :3, :3] = (
                c[:, None, None] * np.eye(3)
                + s[:, None, None] * cross
                + (1.0 - c)[:, None, None] * outer
            )
        else:
            out[:, :3, :3] = np.eye(3)
            out[:, :3, 3] = amount[:, None] * u
        return out

    def task_jacobian(
        self, q: FloatArray, points: Sequence[str], weights: Sequence[float]
    ) -> FloatArray:
        """The weighted stacked position Jacobian (B, 3 * len(points), n) at q (B, n)."""
        count = len(q)
        frames = [np.broadcast_to(self.base, (count, 4, 4))]
        axes = []
        for i in range(self.n):
            parent = frames[-1] @ self.before[i]
            moved = parent @ self._motion(i, q[:, i])
            frame = moved if self.axis_after[i] else parent
            axes.append((frame[:, :3, :3] @ self.axis[i], frame[:, :3, 3]))
            frames.append(moved @ self.after[i])
        blocks = []
        for name, weight in zip(points, weights, strict=True):
            index, on_tool, offset = self.points[name]
            frame = frames[index] @ self.tool if on_tool else frames[index]
            p = frame[:, :3, :3] @ offset + frame[:, :3, 3]
            jac = np.zeros((count, 3, self.n))
            for i in range(index):
                z, o = axes[i]
                jac[:, :, i] = np.cross(z, p - o) if self.revolute[i] else z
            blocks.append(weight * jac)
        return np.concatenate(blocks, axis=1)


def _numeric(matrix: Matrix, defaults: dict[sympy.Symbol, float]) -> FloatArray:
    return np.array(
        [[float(sympy.sympify(v).subs(defaults)) for v in row] for row in matrix.tolist()]
    )


def _identity(matrix: Matrix) -> bool:
    return bool(matrix == sympy.eye(4))


def sigma2_max(jacobian: FloatArray) -> FloatArray:
    """sigma_max(J)^2 of each (m, n) matrix of a batch; inf where J is not finite or the square
    overflows (lengths near the double range: the generator then refuses the arm)."""
    values = np.full(len(jacobian), np.inf)
    finite = np.all(np.isfinite(jacobian), axis=(-2, -1))
    if np.any(finite):
        with np.errstate(over="ignore", invalid="ignore"):
            values[finite] = np.linalg.svd(jacobian[finite], compute_uv=False)[:, 0] ** 2
    return values


def joint_box(spec: ArmSpec) -> FloatArray:
    """(n, 2) lower/upper bounds of the box S is taken over (unlimited revolute: [-pi, pi])."""
    box = np.empty((spec.n_joints, 2))
    for i, joint in enumerate(spec.joints):
        if joint.limits is not None:
            box[i] = joint.limits
        elif joint.type is JointType.REVOLUTE:
            box[i] = (-math.pi, math.pi)
        else:
            box[i] = (math.nan, math.nan)
    return box


def gain_bound(spec: ArmSpec, solver: SolverSpec) -> GainBound | None:
    """S for a transposed solver, None for the plain variant, a Gauss-Newton solver or an
    unbounded box. Computed on every call (about a second for a 7-joint arm): the pipeline
    computes it once per generation and carries it in the arm's context."""
    with np.errstate(all="ignore"):  # huge lengths overflow to inf: S = inf, refused later
        return _compute(spec, solver)


def solver_bounds(spec: ArmSpec) -> dict[str, GainBound | None]:
    """:func:`gain_bound` of every solver of the arm, by name (computed, not cached)."""
    return {s.name: gain_bound(spec, s) for s in spec.solvers}


def task_null_space(spec: ArmSpec, solver: SolverSpec) -> bool:
    """Whether a solver's weighted task Jacobian, evaluated by the independent numeric chain at
    seeded configurations of the joint box, has rank below n everywhere sampled (the task leaves
    a null space: a Gauss-Newton solver then projects its predictor and avoids the limits there).
    The Python solver decides the same from the generated kinematics at the same samples."""
    box = joint_box(spec)  # rank_samples puts [-pi, pi] where it is not finite
    samples = rank_samples(box[:, 0], box[:, 1], spec.n_joints)
    weights = solver.weights or (1.0,) * len(solver.points)
    with np.errstate(all="ignore"):
        jacobian = NumericChain(spec).task_jacobian(samples, solver.points, weights)
    return has_null_space(jacobian)


def _compute(spec: ArmSpec, solver: SolverSpec) -> GainBound | None:
    if solver.variant is not SolverVariant.TRANSPOSED or solver.method is Method.GAUSS_NEWTON:
        return None
    box = joint_box(spec)
    if not np.all(np.isfinite(box)):
        return None
    started = time.perf_counter()
    chain = NumericChain(spec)
    weights = solver.weights or (1.0,) * len(solver.points)
    lower, upper = box[:, 0].copy(), box[:, 1].copy()
    if chain.revolute[0]:  # sigma(J_w) does not depend on a revolute first joint
        lower[0] = upper[0] = 0.5 * (box[0, 0] + box[0, 1])

    def value(q: FloatArray) -> FloatArray:
        return sigma2_max(chain.task_jacobian(q, solver.points, weights))

    rng = np.random.default_rng(SEED)
    samples = lower + (upper - lower) * rng.random((SAMPLES, chain.n))
    values = value(samples)
    evaluations = SAMPLES
    order = np.argsort(values)[::-1][:STARTS]
    q, best = samples[order], values[order]
    free = np.flatnonzero(upper > lower)
    step = np.full(len(q), 0.05)
    h = 1e-6
    for _ in range(ASCENT_STEPS):
        probes = np.repeat(q[:, None, :], 2 * len(free), axis=1)
        for k, j in enumerate(free):
            probes[:, 2 * k, j] += h
            probes[:, 2 * k + 1, j] -= h
        diffs = value(probes.reshape(-1, chain.n)).reshape(len(q), len(free), 2)
        grad = np.zeros_like(q)
        grad[:, free] = (diffs[:, :, 0] - diffs[:, :, 1]) / (2.0 * h)
        size = np.linalg.norm(grad, axis=1)
        direction = grad / np.where(size > 0.0, size, 1.0)[:, None]
        trial = np.clip(q + step[:, None] * direction, lower, upper)
        trial_values = value(trial)
        evaluations += len(q) * (2 * len(free) + 1)
        better = trial_values > best
        q[better], best[better] = trial[better], trial_values[better]
        step = np.where(better, step * 1.5, step * 0.5)
        if np.all(step < 1e-9):
            break
    sampled_max = float(max(np.max(best), np.max(values)))
    if not sampled_max > 0.0:
        return None
    if not math.isfinite(MARGIN * sampled_max):  # lengths near the double range: guards refuse
        return GainBound(math.inf, sampled_max, evaluations, time.perf_counter() - started)
    bound = _round_up(MARGIN * sampled_max)
    return GainBound(bound, sampled_max, evaluations, time.perf_counter() - started)


def _round_up(value: float, digits: int = 4) -> float:
    """``value`` rounded up to ``digits`` significant digits (stable text in generated files)."""
    if value <= 0.0:
        return value
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(value)))
    return math.ceil(value * scale * (1.0 - 1e-15)) / scale
