"""The Gauss-Newton method: its step against independent oracles, C against Python, lanes against
track, the null-space objective, cold solves with restarts, and its settings and errors.

Oracles: the damped least-squares step of ``numpy.linalg.lstsq`` on the stacked system (the CGLS
with n steps must reach it), the pseudoinverse's null-space projector (numpy SVD), the van der
Corput sequence by hand, and the generated kinematics' own pose for the errors.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.paths import GENERATED
from support.tools import require

import fpik_codegen
from fpik_codegen.errors import SpecError
from fpik_codegen.solver.newton import (
    GaussNewtonSettings,
    avoidance_zones,
    cgls,
    gauss_newton_step,
    has_null_space,
)
from fpik_codegen.solver.seeds import restart_seeds
from fpik_codegen.spec.loader import load_arm

FloatArray = np.ndarray[Any, np.dtype[np.float64]]
DT = 1e-3
SETTLE = 200  #: steps before the errors count (0.2 s at 1 kHz)


def crossing(home: list[float], joint: int, centre: float, seconds: float = 3.0) -> FloatArray:
    """1 kHz sums of sines around ``home``; ``joint`` swings through ``centre`` (a singularity)."""
    t = np.arange(0.0, seconds, DT) + 0.1234
    rng = np.random.default_rng(1)
    n = len(home)
    q = np.array(home) + 0.25 * np.sin(
        2 * np.pi * rng.uniform(0.1, 0.3, n) * t[:, None] + rng.uniform(0, 6, n)
    )
    q[:, joint] = centre + 0.3 * np.sin(2 * np.pi * 0.2 * t)
    return q


UR5_HOME = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
PANDA_HOME = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785]


@pytest.fixture(scope="module")
def ur5() -> Any:
    return fpik_codegen.load(GENERATED / "ur5")


# -- the step against oracles -------------------------------------------------------------------
def test_cgls_with_n_steps_is_the_damped_least_squares_solution() -> None:
    rng = np.random.default_rng(0)
    jac = rng.normal(size=(5, 9, 6))
    rhs = rng.normal(size=(5, 9))
    lam2 = np.full(5, 1e-2)
    x = cgls(jac, rhs, lam2, 6)
    for b in range(5):
        stacked = np.vstack([jac[b], math.sqrt(lam2[b]) * np.eye(6)])
        oracle = np.linalg.lstsq(stacked, np.concatenate([rhs[b], np.zeros(6)]), rcond=None)[0]
        assert np.allclose(x[b], oracle, atol=1e-10)


def test_undamped_cgls_from_zero_is_the_range_projection() -> None:
    """For a rank-deficient J, CGLS on J u = J w from 0 gives P w, P = pinv(J) J (numpy SVD)."""
    rng = np.random.default_rng(1)
    jac = rng.normal(size=(1, 6, 4)) @ rng.normal(size=(1, 4, 7))  # rank 4, 7 joints
    w = rng.normal(size=(1, 7))
    u = cgls(jac, np.einsum("bmn,bn->bm", jac, w), np.zeros(1), 14)
    projector = np.linalg.pinv(jac[0]) @ jac[0]
    assert np.allclose(u[0], projector @ w[0], atol=1e-9)


def test_step_with_a_null_space_falls_back_to_the_prediction_plus_the_avoidance() -> None:
    """With a null space the step's null-space part is that of dq_0 = v + s (v: the prediction,
    s: the avoidance, pushing joint 0 away from its upper limit by the zone formula), and its
    task part the damped Gauss-Newton step of lstsq."""
    rng = np.random.default_rng(2)
    jac = rng.normal(size=(6, 7))
    residual = 1e-4 * rng.normal(size=6)
    q = np.array([2.7, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # joint 0 near its upper limit 2.8973
    lower, upper = np.full(7, -2.8973), np.full(7, 2.8973)
    zones = avoidance_zones(lower, upper, 7)
    momentum = 1e-3 * rng.normal(size=7)
    settings = GaussNewtonSettings(0.01, 0.5, 7, 0.01, True)
    dq, s = gauss_newton_step(residual, jac, q, momentum, settings, lower, upper, zones)
    zone = zones[0]
    push = -(0.01 * zone) * (1.0 - (upper[0] - q[0]) / zone) ** 2  # away from the upper limit
    assert push < 0.0 and np.allclose(s, np.eye(7)[0] * push, atol=1e-15)
    start = momentum + s
    lam2 = 0.01**2 + residual @ residual
    stacked = np.vstack([jac, math.sqrt(lam2) * np.eye(7)])
    delta = np.linalg.lstsq(stacked, np.concatenate([-(residual + jac @ start), np.zeros(7)]))[0]
    assert np.allclose(dq, start + delta, atol=1e-12)
    null = np.eye(7) - np.linalg.pinv(jac) @ jac
    assert np.allclose(null @ dq, null @ start, atol=1e-5)  # lambda pulls only weakly in range


def test_step_is_bounded_and_finite_at_a_singularity_and_far_from_the_target() -> None:
    jac = np.zeros((1, 9, 6))
    jac[0, :6, :6] = np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 0.0])  # one direction exactly singular
    residual = np.full((1, 9), 5.0)  # metres away
    settings = GaussNewtonSettings(0.01, 0.5, 6, 0.0, False)
    dq, _ = gauss_newton_step(
        residual, jac, np.zeros((1, 6)), None, settings, None, None, np.zeros(6)
    )
    assert np.all(np.isfinite(dq)) and np.linalg.norm(dq) <= 0.5 + 1e-15
    assert dq[0, 5] == 0.0  # the singular direction is not moved


def test_halton_seeds_by_hand() -> None:
    seeds = restart_seeds(np.zeros(2), np.ones(2), 2, 1, 4)
    assert np.allclose(seeds[:, 0], [1 / 2, 1 / 4, 3 / 4, 1 / 8])
    assert np.allclose(seeds[:, 1], [1 / 3, 2 / 3, 1 / 9, 4 / 9])
    unlimited = restart_seeds(np.array([-np.inf]), np.array([np.inf]), 1, 1, 1)
    assert np.allclose(unlimited, [[0.0]])  # [-pi, pi], midpoint first


def test_null_space_found_from_the_task(ur5: Any, panda: Any) -> None:
    assert ur5.manifest.solver("ik").gauss_newton.null_space is False  # 6 joints, pose rank 6
    assert panda.manifest.solver("ik").gauss_newton.null_space is True  # 7 joints
    # the Python solver decides the same from the generated kinematics
    for kin, expected in ((ur5, False), (panda, True)):
        points = kin.manifest.solver("ik").points
        solver = fpik_codegen.FixedPointSolver(kin, points, method="gauss_newton")
        assert solver.null_space is expected
    jac = np.random.default_rng(3).normal(size=(4, 3, 5))
    assert has_null_space(jac)


# -- C against Python, lanes against track ----------------------------------------------------
@pytest.mark.compiler
@pytest.mark.parametrize(("arm", "home", "joint", "centre"), [("ur5", UR5_HOME, 4, 0.0)])
def test_c_tracks_like_python_through_a_singular_crossing(
    arm: str, home: list[float], joint: int, centre: float
) -> None:
    require("cc")
    kin = fpik_codegen.load(GENERATED / arm)
    c = fpik_codegen.load_solver(GENERATED / arm, "ik")
    python = fpik_codegen.FixedPointSolver.from_solver(kin, "ik")
    q_nominal = crossing(home, joint, centre, seconds=1.0)
    poses = kin.pose(q_nominal)
    a = c.track_pose(poses, q_nominal[0])
    b = python.track_pose(poses, q_nominal[0])
    assert np.max(np.abs(a.q - b.q)) < 1e-9
    assert np.array_equal(a.iterations, b.iterations)


@pytest.mark.compiler
def test_panda_c_equals_python_with_the_null_space_objective(panda: Any) -> None:
    require("cc")
    c = fpik_codegen.load_solver(GENERATED / "panda", "ik")
    python = fpik_codegen.FixedPointSolver.from_solver(panda, "ik")
    q_nominal = crossing(PANDA_HOME, 3, -0.468, seconds=0.5)
    poses = panda.pose(q_nominal)
    a = c.track_pose(poses, q_nominal[0])
    b = python.track_pose(poses, q_nominal[0])
    assert np.max(np.abs(a.q - b.q)) < 1e-9


@pytest.mark.compiler
def test_track_batch_lanes_equal_track_bit_for_bit(ur5: Any) -> None:
    require("cc")
    c = fpik_codegen.load_solver(GENERATED / "ur5", "ik")
    q_nominal = crossing(UR5_HOME, 4, 0.0, seconds=0.3)
    x = c.target(ur5.pose(q_nominal))
    xs = np.stack([x, x[::-1], x + 1e-3, x - 1e-3, x[:, ::1] * 1.0])
    q0s = np.stack([q_nominal[0], q_nominal[-1], q_nominal[0], q_nominal[0], q_nominal[5]])
    batch = c.track_batch(xs, q0s)
    for b in range(len(xs)):
        one = c.track(xs[b], q0s[b])
        assert np.array_equal(batch.q[b], one.q)
        assert np.array_equal(batch.error[b], one.error)
        assert np.array_equal(batch.status[b], one.status)


@pytest.mark.compiler
def test_solve_restarts_are_deterministic_and_agree_with_python(ur5: Any) -> None:
    require("cc")
    c = fpik_codegen.load_solver(GENERATED / "ur5", "ik")
    python = fpik_codegen.FixedPointSolver.from_solver(ur5, "ik")
    rng = np.random.default_rng(7)
    limits = np.asarray(ur5.joint_limits)
    for _ in range(4):
        pose = ur5.pose(rng.uniform(-np.pi, np.pi, 6))
        start = rng.uniform(limits[:, 0], limits[:, 1])
        a, again, b = (
            c.solve_pose(pose, start),
            c.solve_pose(pose, start),
            python.solve_pose(pose, start),
        )
        assert np.array_equal(a.q, again.q) and a.restarts == again.restarts
        assert (a.converged, a.restarts, a.iterations) == (b.converged, b.restarts, b.iterations)
        assert np.max(np.abs(a.q - b.q)) < 1e-9
        assert a.converged and a.position_error < 1e-8 and a.orientation_error < 1e-7


# -- what the method is for ------------------------------------------------------------------------
@pytest.mark.compiler
def test_singular_crossing_accuracy_and_smoothness(ur5: Any) -> None:
    """UR5 wrist (q5 through 0) and elbow (q3 through 0) crossings with the file's defaults:
    after 0.2 s the pose stays within 0.01 mm / 0.005 deg and the joint acceleration under
    100 rad/s^2; eq. 1 with its defaults does not reach that accuracy (the reason for the
    method)."""
    require("cc")
    c = fpik_codegen.load_solver(GENERATED / "ur5", "ik")
    eq1 = fpik_codegen.load_solver(GENERATED / "ur5", "pose")
    for joint in (4, 2):
        q_nominal = crossing(UR5_HOME, joint, 0.0)
        poses = ur5.pose(q_nominal)
        r = c.track_pose(poses, q_nominal[0])
        acceleration = np.abs(np.diff(r.q, 2, axis=0))[SETTLE:] / DT**2
        assert np.max(r.position_error[SETTLE:]) < 1e-5
        assert np.degrees(np.max(r.orientation_error[SETTLE:])) < 5e-3
        assert np.max(acceleration) < 100.0
        old = eq1.track_pose(poses, q_nominal[0])
        assert np.max(old.position_error[SETTLE:]) > 10 * np.max(r.position_error[SETTLE:])


@pytest.mark.compiler
def test_null_space_objective_keeps_a_redundant_arm_off_its_limits(panda: Any) -> None:
    """A Panda trajectory whose nominal stays 0.15 rad inside the limits but near them: the
    default limit avoidance keeps every joint off its limits and the pose accurate."""
    require("cc")
    limits = np.asarray(panda.joint_limits)
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 4.0, DT)
    amplitude = 0.4
    lo, hi = limits[:, 0] + 0.15 + amplitude, limits[:, 1] - 0.15 - amplitude
    centre = np.where(rng.uniform(size=7) < 0.5, lo, hi)
    q_nominal = centre + amplitude * np.sin(
        2 * np.pi * rng.uniform(0.05, 0.2, 7) * t[:, None] + rng.uniform(0, 6, 7)
    )
    assert np.all(q_nominal >= limits[:, 0] + 0.15 - 1e-12)
    c = fpik_codegen.load_solver(GENERATED / "panda", "ik")
    r = c.track_pose(panda.pose(q_nominal), q_nominal[0])
    margin = np.minimum(r.q - limits[:, 0], limits[:, 1] - r.q)
    assert np.min(margin) > 1e-6
    assert np.max(r.position_error[SETTLE:]) < 1e-5


@pytest.mark.compiler
def test_cold_start_success_rate(ur5: Any) -> None:
    require("cc")
    c = fpik_codegen.load_solver(GENERATED / "ur5", "ik")
    rng = np.random.default_rng(11)
    limits = np.asarray(ur5.joint_limits)
    solved = 0
    for _ in range(40):
        pose = ur5.pose(rng.uniform(-np.pi, np.pi, 6))
        r = c.solve_pose(pose, rng.uniform(limits[:, 0], limits[:, 1]))
        inside = np.all((r.q >= limits[:, 0]) & (r.q <= limits[:, 1]))
        solved += bool(r.position_error < 1e-5 and np.degrees(r.orientation_error) < 5e-3)
        solved -= not inside
    assert solved >= 38


@pytest.mark.compiler
def test_unreachable_target_is_reported_honestly(ur5: Any) -> None:
    require("cc")
    c = fpik_codegen.load_solver(GENERATED / "ur5", "ik")
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]  # 3 m away: out of reach
    r = c.solve_pose(far, np.array(UR5_HOME), restarts=3)
    assert not r.converged and r.restarts == 3
    assert np.all(np.isfinite(r.q)) and math.isfinite(r.error) and r.error > 1.0
    python = fpik_codegen.FixedPointSolver.from_solver(
        fpik_codegen.load(GENERATED / "ur5"), "ik"
    ).solve_pose(far, np.array(UR5_HOME), restarts=3)
    assert not python.converged and python.restarts == 3


@pytest.mark.compiler
def test_target_exactly_at_a_singularity_is_solved_with_bounded_steps(ur5: Any) -> None:
    """A target at the wrist singularity (q5 = 0) and an elbow-stretched one (q3 = 0): the solve
    stays finite and close, and says honestly whether it reached tol (at a singular solution
    Gauss-Newton converges only linearly: the stretched elbow stops at a few um, MAX_ITER); a
    track onto it moves by at most max_step per step."""
    require("cc")
    c = fpik_codegen.load_solver(GENERATED / "ur5", "ik")
    for joint in (4, 2):
        singular = np.array(UR5_HOME)
        singular[joint] = 0.0
        start = singular + 0.05
        r = c.solve_pose(ur5.pose(singular), start)
        assert np.all(np.isfinite(r.q)) and r.position_error < 1e-4
        assert r.converged == (r.error <= 1e-9)
        assert r.converged or r.status is fpik_codegen.Status.MAX_ITER
        track = c.track_pose(ur5.pose(np.linspace(start, singular, 50)), start)
        assert np.all(np.isfinite(track.q))
        steps = np.linalg.norm(np.diff(track.q, axis=0), axis=1)
        assert np.max(steps) <= c.config.max_step + 1e-12


@pytest.mark.compiler
def test_start_outside_the_limits_is_clamped_into_them(panda: Any) -> None:
    require("cc")
    c = fpik_codegen.load_solver(GENERATED / "panda", "ik")
    limits = np.asarray(panda.joint_limits)
    start = np.array(PANDA_HOME)
    start[3] = 0.5  # above q4's upper limit -0.0698
    pose = panda.pose(np.array(PANDA_HOME))
    r = c.solve_pose(pose, start)
    assert r.converged
    assert np.all((r.q >= limits[:, 0]) & (r.q <= limits[:, 1]))


# -- settings and errors ---------------------------------------------------------------------------
@pytest.mark.compiler
def test_settings_of_the_other_method_are_errors(ur5: Any) -> None:
    with pytest.raises(ValueError, match="A is a setting of method 'fixed_point'"):
        fpik_codegen.FixedPointSolver(ur5, ("tool",), A=-1.0, method="gauss_newton")
    with pytest.raises(ValueError, match="max_step is a setting of method 'gauss_newton'"):
        fpik_codegen.FixedPointSolver(ur5, ("tool",), max_step=0.1)
    with pytest.raises(ValueError, match="unknown method"):
        fpik_codegen.FixedPointSolver(ur5, ("tool",), method="newton")
    require("cc")
    gn = fpik_codegen.load_solver(GENERATED / "ur5", "ik")
    eq1 = fpik_codegen.load_solver(GENERATED / "ur5", "pose")
    x = gn.target(ur5.pose(np.array(UR5_HOME)))[None]
    with pytest.raises(ValueError, match="A is a setting of method 'fixed_point'"):
        gn.track(x, np.array(UR5_HOME), A=-0.5)
    with pytest.raises(ValueError, match="damping is a setting of method 'gauss_newton'"):
        eq1.track(x, np.array(UR5_HOME), damping=0.1)
    with pytest.raises(ValueError, match="max_step > 0"):
        gn.track(x, np.array(UR5_HOME), max_step=0.0)


ARM = """
name: two
convention: standard
joints:
  - {{type: revolute, d: 0, a: 0.5, alpha: 0, limits: [-3, 3]}}
  - {{type: revolute, d: 0, a: 0.4, alpha: 0, limits: [-3, 3]}}
points:
  tool: {{frame: tool}}
solvers:
  s: {solver}
"""


def arm_file(tmp_path: Path, solver: str) -> Path:
    path = tmp_path / "two.yaml"
    path.write_text(ARM.format(solver=solver))
    return path


@pytest.mark.parametrize(
    ("solver", "method", "iterations", "predictor"),
    [
        ("{points: [tool]}", "gauss_newton", 1, "linear"),
        ("{points: [tool], predictor: linear}", "fixed_point", 10, "linear"),
        ("{points: [tool], iterations: 3}", "fixed_point", 3, "none"),
        ("{points: [tool], method: gauss_newton, iterations: 2}", "gauss_newton", 2, "linear"),
        ("{points: [tool], variant: transposed}", "fixed_point", 10, "none"),
    ],
)
def test_arm_file_method_and_its_defaults(
    tmp_path: Path, solver: str, method: str, iterations: int, predictor: str
) -> None:
    spec = load_arm(arm_file(tmp_path, solver))
    s = spec.solvers[0]
    assert (s.method.value, s.iterations, s.predictor.value) == (method, iterations, predictor)


@pytest.mark.parametrize(
    ("solver", "message"),
    [
        ("{points: [tool], method: gauss_newton, A: -1}", "A is a setting of method fixed_point"),
        ("{points: [tool], variant: transposed, damping: 0.1}", "damping is a setting of method"),
        ("{points: [tool], max_step: 0}", "max_step must be > 0"),
        ("{points: [tool], damping: -1}", "damping must be >= 0"),
        ("{points: [tool], cg_steps: 0}", "cg_steps: expected an integer in 1..1000"),
        ("{points: [tool], method: newton}", "method"),
    ],
)
def test_arm_file_method_errors(tmp_path: Path, solver: str, message: str) -> None:
    with pytest.raises(SpecError, match=message):
        load_arm(arm_file(tmp_path, solver))


def test_header_states_the_method_and_its_cost() -> None:
    header = (GENERATED / "panda" / "panda_solver.h").read_text()
    block = header[header.index("Solver 'ik'") :]
    block = block[: block.index("#define PANDA_IK_DIM")]
    block = " ".join(line.strip().lstrip("*/ ") for line in block.splitlines())
    assert "Gauss-Newton method (the task has a null space)" in block
    assert "the limit avoidance, 7 CGLS steps" in block
    assert "PANDA_IK_CONFIG_DEFAULT" in header
