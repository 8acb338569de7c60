"""One iteration of eq. 1, against formulas written out by hand (paper_arm_reference)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from support.paper_arm_reference import TOOL_SIGMA_MAX_SQ, PaperArm, finite_difference_jacobian

from fpik_codegen.solver.deform import linear, saturating
from fpik_codegen.solver.loop import FixedPointSolver

ARM = PaperArm()
RNG = np.random.default_rng(20240601)
FloatArray = NDArray[np.float64]


def one_step(solver: FixedPointSolver, x: FloatArray, q0: FloatArray) -> FloatArray:
    """q after exactly one iteration of the solver (no stopping, no divergence cut-off)."""
    result = solver.solve(x, q0, tol=0.0, max_iter=1)
    assert result.iterations == 1 or result.error == 0.0  # no step at all when exactly on target
    return result.q


def stacked(q: FloatArray, points: tuple[str, ...]) -> tuple[FloatArray, FloatArray]:
    f = np.concatenate([ARM.position(q, p) for p in points])
    jac = np.concatenate([ARM.jacobian(q, p) for p in points])
    return f, jac


def test_reference_jacobian_is_the_derivative_of_the_reference_positions() -> None:
    for q in RNG.uniform(-3, 3, size=(5, 3)):
        for point in ARM.points:
            fd = finite_difference_jacobian(ARM, q, point)
            assert np.allclose(ARM.jacobian(q, point), fd, atol=1e-8)


@pytest.mark.filterwarnings("ignore::fpik_codegen.solver.diagnostics.GainWarning")
@pytest.mark.parametrize("A", [-1.0, -0.3, -1.9, 0.7])
@pytest.mark.parametrize("points", [("tool",), ("tool", "elbow")])
def test_transposed_step_with_linear_F_is_q_plus_half_A_JT_e(
    A: float,  # noqa: N803
    points: tuple[str, ...],
) -> None:
    solver = FixedPointSolver(
        ARM, points, "transposed", linear(D=0.3), A=A, divergence_ratio=math.inf
    )
    for _ in range(20):
        q0 = RNG.uniform(-3, 3, 3)
        x = stacked(RNG.uniform(-3, 3, 3), points)[0]
        f, jac = stacked(q0, points)
        expected = q0 + (A / 2) * jac.T @ (f - x)
        assert np.max(np.abs(one_step(solver, x, q0) - expected)) < 1e-12


@pytest.mark.filterwarnings("ignore::fpik_codegen.solver.diagnostics.GainWarning")
@pytest.mark.parametrize("A", [-1.0, 0.4])
def test_plain_step_with_linear_F_is_q_plus_half_A_e(A: float) -> None:  # noqa: N803
    solver = FixedPointSolver(
        ARM, ("tool",), "plain", linear(D=0.3), A=A, divergence_ratio=math.inf
    )
    for _ in range(20):
        q0 = RNG.uniform(-3, 3, 3)
        x = ARM.position(RNG.uniform(-3, 3, 3))
        expected = q0 + (A / 2) * (ARM.position(q0) - x)
        assert np.max(np.abs(one_step(solver, x, q0) - expected)) < 1e-12


def test_weights_scale_each_points_rows_of_residual_and_jacobian() -> None:
    w_tool, w_elbow = 1.0, 0.5
    solver = FixedPointSolver(ARM, ("tool", "elbow"), weights=(w_tool, w_elbow), A=-1.0)
    q0 = np.array([0.2, 0.5, -0.7])
    x = stacked(np.array([0.25, 0.45, -0.6]), ("tool", "elbow"))[0]
    f, jac = stacked(q0, ("tool", "elbow"))
    w = np.repeat([w_tool, w_elbow], 3)
    expected = q0 - 0.5 * (w[:, None] * jac).T @ (w * (f - x))
    assert np.max(np.abs(one_step(solver, x, q0) - expected)) < 1e-12


def test_step_at_the_target_is_exactly_zero() -> None:
    q0 = np.array([0.3, 0.2, 0.0])  # singular (q3 = 0) as well
    solver = FixedPointSolver(ARM, ("tool",), "transposed")
    result = solver.solve(ARM.position(q0), q0, tol=0.0, max_iter=5)
    assert result.converged and result.iterations == 0 and result.error == 0.0
    assert np.array_equal(result.q, q0)


def test_zero_JT_e_at_a_singularity_gives_zero_step_not_nan() -> None:
    # Stretched arm (q3 = 0) with the target further out along the arm: e is parallel to the arm,
    # J^T e = 0 exactly in the radial direction is not reachable, the step must be 0 (no 0/0).
    q0 = np.array([0.0, 0.0, 0.0])
    x = ARM.position(q0) + np.array([0.1, 0.0, 0.0])
    solver = FixedPointSolver(ARM, ("tool",), "transposed")
    result = solver.solve(x, q0, tol=1e-9, max_iter=3)
    assert np.all(np.isfinite(result.q))
    assert np.allclose(result.q, q0, atol=1e-15)
    assert not result.converged
    assert result.error == pytest.approx(0.1, abs=1e-12)


def test_D_has_no_effect_on_the_iterates() -> None:  # noqa: N802
    from support.paper_arm_reference import scan_joints

    _, q_nominal = scan_joints(rate=1000.0, duration=0.3)
    runs = []
    for D in (0.0, 0.3, 3.0):  # noqa: N806
        solver = FixedPointSolver(ARM, ("tool",), "transposed", linear(D=D), A=-1.0)
        runs.append(solver.track(solver.task_position(q_nominal), q_nominal[0], iterations=10).q)
    # D only changes rounding: F(A n + 2D) - 2D loses ~ulp(2D) per step, ~1e-15 rad.
    assert np.max(np.abs(runs[1] - runs[0])) < 1e-12
    assert np.max(np.abs(runs[2] - runs[0])) < 1e-12


def test_saturating_F_matches_linear_for_small_errors_and_bounds_large_steps() -> None:
    q0 = np.array([0.2, 0.4, 0.6])
    near = ARM.position(q0 + 1e-5)
    lin = FixedPointSolver(ARM, deform=linear(0.3))
    sat = FixedPointSolver(ARM, deform=saturating(max_step=0.05))
    assert np.allclose(one_step(sat, near, q0) - q0, one_step(lin, near, q0) - q0, rtol=1e-6)
    far = ARM.position(np.array([2.0, -1.0, 2.5]))
    big = FixedPointSolver(ARM, A=-1.0, deform=saturating(max_step=0.05), divergence_ratio=math.inf)
    assert np.linalg.norm(one_step(big, far, q0) - q0) <= 0.05 + 1e-15


joint = st.floats(-math.pi, math.pi, allow_nan=False)
singular_or_any = st.one_of(joint, st.sampled_from([0.0, math.pi, -math.pi]))


@pytest.mark.filterwarnings("ignore::fpik_codegen.solver.diagnostics.GainWarning")
@settings(max_examples=80, deadline=None)
@given(
    q=st.tuples(joint, joint, singular_or_any),
    target=st.tuples(joint, joint, joint),
    A=st.floats(-2.0, 2.0).filter(lambda a: abs(a) > 1e-3),
    extended=st.booleans(),
    w_elbow=st.floats(0.1, 3.0),
)
def test_each_transposed_step_obeys_the_sigma_max_bound(
    q: tuple[float, float, float],
    target: tuple[float, float, float],
    A: float,  # noqa: N803
    extended: bool,
    w_elbow: float,
) -> None:
    """||dq|| <= (|A|/2) sigma_max ||e|| for the weighted task, at singularities too."""
    points = ("tool", "elbow") if extended else ("tool",)
    weights = (1.0, w_elbow) if extended else None
    solver = FixedPointSolver(ARM, points, A=A, weights=weights, divergence_ratio=math.inf)
    q0 = np.array(q)
    x = stacked(np.array(target), points)[0]
    f, jac = stacked(q0, points)
    w = np.repeat(solver.weights, 3)
    e_w = w * (f - x)
    sigma_max = np.linalg.svd(w[:, None] * jac, compute_uv=False)[0]
    dq = one_step(solver, x, q0) - q0
    bound = abs(A) / 2 * sigma_max * np.linalg.norm(e_w)
    assert np.linalg.norm(dq) <= bound * (1 + 1e-12) + 1e-15


def test_sigma_max_of_the_tool_jacobian_peaks_at_q3_zero() -> None:
    # The constant used for the gain limit in docs/theory.md: (L2 + L3)^2 + L3^2 = 1.94 m^2.
    s = np.linalg.svd(ARM.jacobian(np.array([0.4, 0.1, 0.0])), compute_uv=False)
    assert s[0] ** 2 == pytest.approx(TOOL_SIGMA_MAX_SQ, rel=1e-12)
