"""Solver API: bad input, one-shot and batched solves, divergence reports, gain diagnostics."""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import pytest
from support.paper_arm_reference import TOOL_SIGMA_MAX_SQ, PaperArm

from fpik_codegen.solver.deform import linear
from fpik_codegen.solver.loop import FixedPointSolver, GainWarning, Status

ARM = PaperArm()
Q0 = np.array([0.2, 0.5, 0.6])
X_TOOL = ARM.position(np.array([0.25, 0.45, 0.65]))
X_EXT = np.concatenate([ARM.position(np.array([0.25, 0.45, 0.65]), p) for p in ARM.points])


# -- bad input: each raises ValueError naming the problem ------------------------------------------
@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"points": ("wrist",)}, "unknown point 'wrist'"),
        ({"points": ()}, "points must be a non-empty sequence"),
        ({"points": "tool"}, "points must be a non-empty sequence"),
        ({"points": ("tool", "tool")}, "must not repeat"),
        ({"points": ("tool", "elbow"), "variant": "plain"}, "3 \\* len\\(points\\) = 6 must equal"),
        ({"variant": "newton"}, "unknown variant 'newton'"),
        ({"A": 0.0}, "A must be non-zero"),
        ({"A": math.nan}, "A must be finite"),
        ({"A": "big"}, "A must be a real number"),
        ({"weights": (1.0, 2.0)}, "one entry per point"),
        ({"weights": (-1.0,)}, "weights must be > 0"),
        ({"weights": (math.inf,)}, "weights entry must be finite"),
        ({"deform": lambda xi: 2 * xi + 1}, "no attractive fixed point"),
        ({"deform": lambda xi: -xi}, "not attractive"),
        ({"deform": lambda xi: xi + 1.0}, "did not settle"),
        ({"deform": 3.0}, "deform must be a Deformation or a callable"),
        ({"damping": 0.0}, "damping must be > 0"),
        ({"divergence_ratio": 0.5}, "divergence_ratio must be > 1"),
    ],
)
def test_bad_solver_options_raise_value_error(options: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        FixedPointSolver(ARM, **options)


def test_kinematics_without_a_jacobian_is_rejected() -> None:
    class PositionOnly:
        def position(self, q: Any, point: str) -> Any:
            return ARM.position(q, point)

    with pytest.raises(ValueError, match="kin must have a jacobian"):
        FixedPointSolver(PositionOnly())  # type: ignore[arg-type]  # deliberately no jacobian


@pytest.mark.parametrize(
    ("x", "q0", "options", "message"),
    [
        (np.array([1.0, math.nan, 1.0]), Q0, {}, "x_target must be finite"),
        (X_TOOL, np.array([0.0, math.inf, 0.0]), {}, "q0 must be finite"),
        (X_TOOL[:2], Q0, {}, "x_target must have shape \\(3,\\)"),
        (X_EXT, Q0, {}, "x_target must have shape \\(3,\\)"),
        (X_TOOL, Q0[:2], {}, "q0 must have shape \\(3,\\)"),
        (X_TOOL, np.zeros((1, 3)), {}, "q0 must have shape \\(3,\\)"),
        (np.stack([X_TOOL, X_TOOL]), Q0, {}, "use solve_batch"),
        ("abc", Q0, {}, "x_target must be an array of numbers"),
        (X_TOOL, Q0, {"tol": -1.0}, "tol must be >= 0"),
        (X_TOOL, Q0, {"tol": math.nan}, "tol must be finite"),
        (X_TOOL, Q0, {"max_iter": -1}, "max_iter must be an integer >= 0"),
        (X_TOOL, Q0, {"max_iter": 2.5}, "max_iter must be an integer >= 0"),
    ],
)
def test_bad_solve_input_raises_value_error(
    x: Any, q0: Any, options: dict[str, Any], message: str
) -> None:
    solver = FixedPointSolver(ARM)
    with pytest.raises(ValueError, match=message):
        solver.solve(x, q0, **options)


@pytest.mark.parametrize(
    ("x", "q0", "options", "message"),
    [
        (X_TOOL, Q0, {}, "x_traj must have shape \\(N, 3\\)"),
        (np.zeros((0, 3)), Q0, {}, "at least one sample"),
        (np.array([X_TOOL, [0.0, math.inf, 0.0]]), Q0, {}, "x_traj must be finite"),
        (np.array([X_TOOL]), [0.0, 0.0], {}, "q0 must have shape \\(3,\\)"),
        (np.array([X_TOOL]), Q0, {"iterations": -2}, "iterations must be an integer >= 0"),
        (np.array([X_TOOL]), Q0, {"predictor": "quadratic"}, "unknown predictor 'quadratic'"),
        (np.array([X_TOOL]), Q0, {"tol": -0.1}, "tol must be >= 0"),
    ],
)
def test_bad_track_input_raises_value_error(
    x: Any, q0: Any, options: dict[str, Any], message: str
) -> None:
    solver = FixedPointSolver(ARM)
    with pytest.raises(ValueError, match=message):
        solver.track(x, q0, **options)


def test_bad_batch_input_raises_value_error() -> None:
    solver = FixedPointSolver(ARM)
    with pytest.raises(ValueError, match="x_targets must have shape \\(N, 3\\)"):
        solver.solve_batch(X_TOOL, Q0)
    with pytest.raises(ValueError, match="q0 must have shape \\(2, 3\\)"):
        solver.solve_batch(np.stack([X_TOOL, X_TOOL]), np.zeros((3, 3)))


# -- solving ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", ["transposed", "pseudoinverse", "dls"])
def test_solve_converges_to_tol_and_reports_an_honest_error(variant: str) -> None:
    solver = FixedPointSolver(ARM, ("tool", "elbow"), variant)
    result = solver.solve(X_EXT, Q0, tol=1e-9, max_iter=1000)
    assert result.converged and result.status is Status.CONVERGED
    f = np.concatenate([ARM.position(result.q, p) for p in ARM.points])
    assert result.error == pytest.approx(float(np.linalg.norm(f - X_EXT)), abs=1e-18)
    assert result.error <= 1e-9
    assert 0 < result.iterations < 1000


def test_newton_needs_fewer_iterations_than_the_fixed_point_step() -> None:
    fixed = FixedPointSolver(ARM, ("tool", "elbow"), "transposed").solve(X_EXT, Q0)
    newton = FixedPointSolver(ARM, ("tool", "elbow"), "pseudoinverse").solve(X_EXT, Q0)
    assert newton.iterations < fixed.iterations


def test_max_iter_exhausted_is_reported_as_not_converged() -> None:
    result = FixedPointSolver(ARM).solve(X_TOOL, Q0, tol=1e-12, max_iter=3)
    assert not result.converged and result.status is Status.MAX_ITER
    assert result.iterations == 3 and result.error > 1e-12


def test_plain_solve_diverges_and_returns_the_last_accepted_finite_joints() -> None:
    solver = FixedPointSolver(ARM, ("tool",), "plain", A=-1.0)
    target_q = np.array([0.3, 0.5, 0.4])
    start = target_q + 0.002
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainWarning)
        result = solver.solve(ARM.position(target_q), start, tol=1e-9, max_iter=1000)
    assert result.status is Status.DIVERGED and not result.converged
    assert np.all(np.isfinite(result.q))
    e0 = np.linalg.norm(ARM.position(start) - ARM.position(target_q))
    assert e0 < result.error <= 100 * e0  # the documented limit: divergence_ratio * e_ref


class NaNOutside:
    """A toy 3-joint arm, position = arcsin(q) [m]: NaN when |q_i| > 1 (tests the finite check)."""

    n_joints = 3
    points = ("tool",)

    def position(self, q: Any, point: str) -> Any:
        q = np.asarray(q)
        with np.errstate(invalid="ignore"):
            return np.where(np.abs(q) <= 1.0, np.arcsin(np.clip(q, -1, 1)), np.nan)

    def jacobian(self, q: Any, point: str) -> Any:
        q = np.asarray(q)
        d = 1.0 / np.sqrt(np.maximum(1.0 - q**2, 1e-12))
        return d[..., None] * np.eye(3)


def test_non_finite_iterate_is_diverged_and_the_last_finite_iterate_is_kept() -> None:
    solver = FixedPointSolver(NaNOutside(), A=-10.0, divergence_ratio=math.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainWarning)
        result = solver.solve(np.array([1.4, 0.0, 0.0]), np.zeros(3), tol=1e-9, max_iter=100)
    assert result.status is Status.DIVERGED and not result.converged
    assert np.all(np.isfinite(result.q)) and np.all(np.abs(result.q) <= 1.0)
    assert math.isfinite(result.error)


# -- batched solve ---------------------------------------------------------------------------------
def test_batch_solve_matches_one_solve_per_target() -> None:
    rng = np.random.default_rng(7)
    q_true = Q0 + rng.uniform(-0.3, 0.3, size=(16, 3))
    solver = FixedPointSolver(ARM, ("tool", "elbow"), "transposed")
    x = solver.task_position(q_true)
    batch = solver.solve_batch(x, Q0, tol=1e-9, max_iter=2000)
    assert len(batch) == 16 and batch.q.shape == (16, 3)
    for b in range(16):
        single = solver.solve(x[b], Q0, tol=1e-9, max_iter=2000)
        assert batch[b].iterations == single.iterations
        assert batch[b].status is single.status
        assert np.max(np.abs(batch[b].q - single.q)) < 1e-13
    assert batch.all_converged
    assert len(set(batch.iterations.tolist())) > 1  # each row stops on its own


def test_batch_solve_evaluates_the_kinematics_once_per_iteration_for_all_rows() -> None:
    class Counting(PaperArm):
        calls = 0

        def position(self, q: Any, point: str = "tool", params: Any = None) -> Any:
            Counting.calls += 1
            return super().position(q, point)

    solver = FixedPointSolver(Counting(), ("tool",), "transposed")
    x = solver.task_position(Q0 + np.linspace(-0.1, 0.1, 200)[:, None])
    Counting.calls = 0
    solver.solve_batch(x, Q0, tol=0.0, max_iter=5)
    assert Counting.calls == 1 + 5  # the start residual, then one per iteration


def test_batch_rows_with_their_own_starts() -> None:
    solver = FixedPointSolver(ARM, ("tool", "elbow"), "dls")
    starts = np.stack([Q0, Q0 + 0.05, Q0 - 0.05])
    result = solver.solve_batch(np.stack([X_EXT] * 3), starts)
    assert result.all_converged
    assert np.allclose(result.q, result.q[0], atol=1e-8)


# -- diagnostics -----------------------------------------------------------------------------------
def test_effective_gain_is_minus_A_times_the_slope_of_F() -> None:  # noqa: N802
    assert FixedPointSolver(ARM, A=-1.0).effective_gain == 0.5
    assert FixedPointSolver(ARM, A=-1.0, deform=lambda xi: 0.25 * xi + 1).effective_gain == (
        pytest.approx(0.25)
    )


def test_gain_limit_of_the_tool_task_is_4_over_sigma_max_squared_in_A() -> None:  # noqa: N802
    stretched = np.array([0.0, 0.1, 0.0])
    check = FixedPointSolver(ARM, A=-1.0).check_gain(stretched)
    assert check.a_limit == pytest.approx(4 / TOOL_SIGMA_MAX_SQ, rel=1e-12)  # 2.06 (docs/theory.md)
    assert check.gain_limit == pytest.approx(2 / TOOL_SIGMA_MAX_SQ, rel=1e-12)
    assert check.ok and check.contraction == pytest.approx(1.0)  # singular: one mode stalls
    extended = FixedPointSolver(ARM, ("tool", "elbow"), A=-1.0).check_gain(stretched)
    assert extended.a_limit == pytest.approx(1.59, abs=0.01)  # docs/theory.md: |A| < 1.59


def test_gain_above_the_limit_warns_and_the_iteration_really_fails_to_converge() -> None:
    q_star = np.array([0.3, 0.4, 0.9])
    x = ARM.position(q_star)
    a_limit = FixedPointSolver(ARM).check_gain(q_star).a_limit
    below = FixedPointSolver(ARM, A=-0.9 * a_limit)
    above = FixedPointSolver(ARM, A=-1.1 * a_limit)
    with warnings.catch_warnings():
        warnings.simplefilter("error", GainWarning)
        assert below.solve(x, q_star + 1e-3, tol=1e-9, max_iter=5000).converged
    with pytest.warns(GainWarning, match="may not converge"):
        assert not above.solve(x, q_star + 1e-3, tol=1e-9, max_iter=5000).converged
    assert not above.check_gain(q_star).ok


def test_positive_A_with_the_transposed_variant_is_flagged() -> None:  # noqa: N802
    check = FixedPointSolver(ARM, A=1.0).check_gain(Q0)
    assert not check.ok and check.gain < 0


def test_plain_variant_gain_check_uses_the_eigenvalues_of_J() -> None:  # noqa: N802
    solver = FixedPointSolver(ARM, ("tool",), "plain", A=-1.0)
    q = np.array([0.0, 0.3, 0.0])  # the scan's start
    check = solver.check_gain(q)
    lam = np.linalg.eigvals(ARM.jacobian(q))
    assert check.contraction == pytest.approx(float(np.max(np.abs(1 - 0.5 * lam))), rel=1e-12)
    assert not check.ok  # eigenvalues with negative real part: no positive gain converges
    with pytest.warns(GainWarning):
        solver.check_gain(q, warn=True)


def test_check_gain_is_only_for_the_fixed_point_variants() -> None:
    with pytest.raises(ValueError, match="fixed-point variants"):
        FixedPointSolver(ARM, variant="dls").check_gain(Q0)


def test_deformation_and_repr_are_visible() -> None:
    text = repr(FixedPointSolver(ARM, deform=linear(D=0.2)))
    assert "linear(D=0.2)" in text and "transposed" in text


def test_infinite_position_is_diverged_even_without_a_divergence_limit() -> None:
    class InfBeyondOne(NaNOutside):
        def position(self, q: Any, point: str) -> Any:
            q = np.asarray(q)
            return np.where(np.abs(q) <= 1.0, q, np.inf)

        def jacobian(self, q: Any, point: str) -> Any:
            return np.broadcast_to(np.eye(3), np.shape(q)[:-1] + (3, 3)).copy()

    solver = FixedPointSolver(InfBeyondOne(), A=-10.0, divergence_ratio=math.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainWarning)
        result = solver.solve(np.array([0.9, 0.0, 0.0]), np.zeros(3), tol=1e-9, max_iter=100)
    assert result.status is Status.DIVERGED
    assert np.array_equal(result.q, np.zeros(3)) and result.error == pytest.approx(0.9)


def test_variant_accepts_the_variant_enum() -> None:
    from fpik_codegen.settings import SolverVariant

    assert FixedPointSolver(ARM, variant=SolverVariant.TRANSPOSED).variant.value == "transposed"
