"""The per-step path of ``track``: one problem at a time, on 1-D arrays and Python floats.

The Gauss-Newton step of one problem comes in two forms besides the batched NumPy step: on lists
of floats (:mod:`fpik_codegen.solver.newton_floats`, small Jacobians) and on 1-D arrays
(:func:`~fpik_codegen.solver.newton.gauss_newton_step_one`). Both are checked against the
damped least-squares oracle of ``numpy.linalg.lstsq`` (CGLS with n steps reaches it) and against
the batched step. A track step that starts where the previous one ended reuses that
evaluation: a whole track equals a chain of one-step tracks bit for bit and makes one kinematics
evaluation per iteration. ``Kinematics.unchecked`` returns the generated functions themselves.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from support.paths import GENERATED
from support.tools import require

import fpik_codegen
from fpik_codegen.solver import newton_floats
from fpik_codegen.solver.newton import (
    GaussNewtonSettings,
    avoidance_step,
    avoidance_step_one,
    avoidance_zones,
    cgls,
    cgls_one,
    gauss_newton_step,
    gauss_newton_step_one,
)

SIZES = [(3, 3), (6, 3), (9, 5), (9, 6), (9, 7)]


def oracle_step(residual: Any, jac: Any, start: Any, damping: float, max_step: float) -> Any:
    """dq = start + argmin ||J d + e + J start||^2 + lam2 ||d||^2 by lstsq, capped."""
    n = jac.shape[1]
    lam2 = damping**2 + residual @ residual
    stacked = np.vstack([jac, math.sqrt(lam2) * np.eye(n)])
    rhs = np.concatenate([-(residual + jac @ start), np.zeros(n)])
    dq = start + np.linalg.lstsq(stacked, rhs, rcond=None)[0]
    norm = np.linalg.norm(dq)
    return dq * (max_step / norm) if norm > max_step else dq


@pytest.mark.parametrize(("m", "n"), SIZES)
def test_cgls_of_one_problem_reaches_the_damped_least_squares_solution(m: int, n: int) -> None:
    rng = np.random.default_rng(m * 10 + n)
    jac, rhs = rng.normal(size=(m, n)), rng.normal(size=m)
    stacked = np.vstack([jac, math.sqrt(1e-2) * np.eye(n)])
    oracle = np.linalg.lstsq(stacked, np.concatenate([rhs, np.zeros(n)]), rcond=None)[0]
    rows = jac.tolist()
    floats = newton_floats.cgls(rows, list(zip(*rows, strict=True)), rhs.tolist(), 1e-2, n)
    one = cgls_one(jac, rhs, 1e-2, n)
    batch = cgls(jac[None], rhs[None], np.array([1e-2]), n)[0]
    assert np.allclose(floats, oracle, atol=1e-10)
    assert np.allclose(one, oracle, atol=1e-10)
    # the three differ by rounding only (sums grouped differently), amplified by CG's recurrences
    assert np.allclose(floats, batch, rtol=1e-11, atol=1e-13)
    assert np.allclose(one, batch, rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize(("m", "n"), SIZES)
@pytest.mark.parametrize("case", ["plain", "momentum", "capped", "null space"])
def test_gauss_newton_step_of_one_problem_equals_the_batch_and_the_oracle(
    m: int, n: int, case: str
) -> None:
    rng = np.random.default_rng(7 * m + n)
    jac = rng.normal(size=(m, n))
    residual = (1.0 if case == "capped" else 1e-3) * rng.normal(size=m)
    q = rng.uniform(-2.0, 2.0, n)
    q[0] = 2.7  # near the upper limit: the avoidance pushes
    lower, upper = np.full(n, -2.9), np.full(n, 2.9)
    zones = avoidance_zones(lower, upper, n)
    momentum = 1e-3 * rng.normal(size=n) if case in ("momentum", "null space") else None
    null_space = case == "null space"
    settings = GaussNewtonSettings(0.01, 0.05 if case == "capped" else 0.5, n, 0.01, null_space)
    batch, s_batch = gauss_newton_step(
        residual[None],
        jac[None],
        q[None],
        None if momentum is None else momentum[None],
        settings,
        lower,
        upper,
        zones,
    )
    one, s_one = gauss_newton_step_one(residual, jac, q, momentum, settings, lower, upper, zones)
    listed, s_listed = newton_floats.gauss_newton_step(
        residual.tolist(),
        jac.tolist(),
        q.tolist(),
        None if momentum is None else momentum.tolist(),
        settings,
        (lower.tolist(), upper.tolist(), zones.tolist()),
    )
    start = np.zeros(n) if momentum is None else momentum.copy()
    if null_space:
        assert s_one is not None and s_listed is not None
        assert s_one[0] < 0.0  # away from the upper limit
        np.testing.assert_array_equal(s_one, s_batch[0])
        np.testing.assert_array_equal(s_listed, s_batch[0])
        start = start + s_one
    else:
        assert s_one is None and s_listed is None and not s_batch.any()
    oracle = oracle_step(residual, jac, start, 0.01, settings.max_step)
    for dq in (one, np.array(listed)):
        assert np.allclose(dq, batch[0], rtol=1e-11, atol=1e-13)
        assert np.allclose(dq, oracle, atol=1e-10)
        assert np.linalg.norm(dq) <= settings.max_step * (1 + 1e-15)


def test_avoidance_of_one_configuration_equals_the_batch_by_hand() -> None:
    lower = np.array([-1.0, -np.inf, -2.0, -np.inf])
    upper = np.array([1.0, 0.5, np.inf, np.inf])
    zones = avoidance_zones(lower, upper, 4)
    q = np.array([0.95, 0.3, -1.9, 7.0])
    s = avoidance_step_one(q.tolist(), lower.tolist(), upper.tolist(), zones.tolist(), 0.01)
    np.testing.assert_array_equal(s, avoidance_step(q[None], lower, upper, zones, 0.01)[0])
    # by hand: joint 0 zone 0.4 (0.2 of its 2 rad span), 0.05 from its upper limit
    assert s[0] == pytest.approx(-(0.01 * 0.4) * (1 - 0.05 / 0.4) ** 2, rel=1e-12)
    assert s[1] == pytest.approx(-(0.01 * 0.5) * (1 - 0.2 / 0.5) ** 2, rel=1e-12)
    assert s[2] == pytest.approx((0.01 * 0.5) * (1 - 0.1 / 0.5) ** 2, rel=1e-12)
    assert s[3] == 0.0  # no limit: no zone


class Counting:
    """A KinematicsLike that counts the evaluations of the generated kinematics behind it (its
    methods name the point ``name``: the solver passes it by position)."""

    def __init__(self, kin: Any) -> None:
        self.kin = kin
        self.n_joints = kin.n_joints
        self.points = kin.points
        self.joint_limits = kin.joint_limits
        self.calls = 0

    def position(self, q: Any, name: str) -> Any:
        self.calls += 1
        return self.kin.position(q, name)

    def jacobian(self, q: Any, name: str) -> Any:
        self.calls += 1
        return self.kin.jacobian(q, name)

    def position_jacobian(self, q: Any, name: str) -> Any:
        self.calls += 1
        return self.kin.position_jacobian(q, name)


@pytest.mark.parametrize(("arm", "solver"), [("paper_arm", "tool"), ("ur5", "ik")])
def test_track_reuses_the_last_evaluation_and_equals_a_chain_of_one_step_tracks(
    arm: str, solver: str
) -> None:
    kin = fpik_codegen.load(GENERATED / arm)
    entry = fpik_codegen.FixedPointSolver.from_solver(kin, solver)
    counting = Counting(kin)
    fixed = entry.method.value == "fixed_point"
    python = fpik_codegen.FixedPointSolver(
        counting,
        entry.points,
        A=-1.0 if fixed else None,
        method=entry.method,
        divergence_ratio=math.inf,  # the same limit for the whole track and each one-step track
        predictor="none",
        iterations=3,
    )
    t = np.arange(60) / 1000.0
    q_nominal = 0.2 + 0.3 * np.sin(2 * np.pi * 0.5 * t[:, None] + np.arange(kin.n_joints))
    x = python.task_position(q_nominal)
    python.track(x[:1], q_nominal[0])  # shapes verified: the rest counts evaluations only
    counting.calls = 0
    whole = python.track(x, q_nominal[0])
    points = len(entry.points)
    # one task_position for e_ref (and a Jacobian for eq. 1's gain check), one evaluation at
    # q0, then one per iteration
    once = 2 if fixed else 1
    assert counting.calls == points * (once + 1 + int(whole.iterations.sum()))
    q = q_nominal[0]
    for k in range(len(x)):
        one = python.track(x[k : k + 1], q)
        np.testing.assert_array_equal(one.q[0], whole.q[k])
        assert one.error[0] == whole.error[k]
        q = one.q[0]


def test_unchecked_returns_the_generated_functions() -> None:
    kin = fpik_codegen.load(GENERATED / "ur5")
    function = kin.unchecked("position_jacobian_tool")
    assert function is getattr(kin.implementation, "module").position_jacobian_tool  # noqa: B009
    q = np.array([0.1, -1.2, 1.3, -0.4, 0.5, 0.6])
    pos, jac = function(q)
    expected = kin.position_jacobian(q, "tool")
    np.testing.assert_array_equal(pos, expected[0])
    np.testing.assert_array_equal(jac, expected[1])
    with pytest.raises(ValueError, match="no generated function 'position_jacobian_nowhere'"):
        kin.unchecked("position_jacobian_nowhere")


@pytest.mark.compiler
def test_unchecked_on_the_c_backend_equals_the_checked_call() -> None:
    require("cc")
    kin = fpik_codegen.load(GENERATED / "paper_arm", backend="c")
    q = np.array([0.3, -0.2, 0.9])
    pos, jac = kin.unchecked("position_jacobian_tool")(q)
    expected = kin.position_jacobian(q, "tool")
    np.testing.assert_array_equal(pos, expected[0])
    np.testing.assert_array_equal(jac, expected[1])
