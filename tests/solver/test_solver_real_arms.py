"""Solvers for real arms: pose tasks, joint limits, the linear predictor, the certified gain, the
solver settings of the arm file, track_batch, and the generated solver C's hygiene.

Oracles: a hand-written loop of eq. 1 with clamping and the predictor (written here from the
issue's text, on the generated NumPy kinematics), the Python solver against the C tracker (two
implementations), independent random samples of the generated Jacobians for the bound S, and the
generated ``pose`` for pose targets.
"""

from __future__ import annotations

import ctypes
import math
import re
import subprocess
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from support.paths import EXAMPLES_DIR, GENERATED
from support.tools import require

import fpik_codegen
from fpik_codegen.codegen.cli import main
from fpik_codegen.manifest import read_manifest
from fpik_codegen.settings import GainSource
from fpik_codegen.solver.results import Status

REAL_ARMS = ("ur5", "panda", "puma560", "stanford_arm", "iiwa7")
FloatArray = NDArray[np.float64]


#: Working configurations away from singularities (UR5 and Puma: elbow bent, wrist not aligned).
HOME = {
    "ur5": [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    "panda": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785],
    "puma560": [0.0, 0.785, -3.14, 0.0, 0.785, 0.0],
    "stanford_arm": [0.3, 0.8, 0.6, 0.2, 0.9, 0.1],
    "iiwa7": [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0],
}


def around(home: Sequence[float], seconds: float, seed: int, amp: float = 0.3) -> FloatArray:
    """Sums of sines of amplitude ``amp`` [rad] around ``home``, 0.1-0.3 Hz, at 1 kHz."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * 1000)) / 1000.0
    freqs = rng.uniform(0.1, 0.3, (2, len(home)))
    phase = rng.uniform(0.0, 2 * np.pi, (2, len(home)))
    wave = 0.6 * np.sin(2 * np.pi * freqs[0] * t[:, None] + phase[0])
    wave += 0.4 * np.sin(2 * np.pi * freqs[1] * t[:, None] + phase[1])
    return np.asarray(np.array(home) + amp * wave)


def box(kin: fpik_codegen.Kinematics) -> FloatArray:
    """The joint box S is taken over: limits, unlimited revolute joints over [-pi, pi]."""
    limits = np.array(kin.joint_limits, dtype=float)
    limits[~np.isfinite(limits[:, 0]), 0] = -math.pi
    limits[~np.isfinite(limits[:, 1]), 1] = math.pi
    return limits


def smooth(
    kin: fpik_codegen.Kinematics, seconds: float = 1.0, rate: float = 1000.0, seed: int = 0
) -> FloatArray:
    """Sums of sines inside the joint limits: (N, n) [rad or m]."""
    rng = np.random.default_rng(seed)
    limits = box(kin)
    mid = limits.mean(axis=1)
    amp = np.minimum(0.25 * (limits[:, 1] - limits[:, 0]) / 2.0, 0.4)
    t = np.arange(int(seconds * rate)) / rate
    freqs = rng.uniform(0.1, 0.4, (2, kin.n_joints))
    phase = rng.uniform(0.0, 2 * np.pi, (2, kin.n_joints))
    wave = 0.6 * np.sin(2 * np.pi * freqs[0] * t[:, None] + phase[0])
    wave += 0.4 * np.sin(2 * np.pi * freqs[1] * t[:, None] + phase[1])
    return np.asarray(mid + amp * wave)


def stacked(kin: fpik_codegen.Kinematics, q: FloatArray, points: Sequence[str]) -> FloatArray:
    return np.concatenate([kin.position(q, p) for p in points], axis=-1)


def reference_track(
    kin: fpik_codegen.Kinematics,
    points: Sequence[str],
    weights: Sequence[float],
    A: float,  # noqa: N803
    x: FloatArray,
    q0: FloatArray,
    iterations: int,
    predictor: bool,
    clamp: bool,
) -> FloatArray:
    """The issue's semantics written out: q <- clip(q + (A/2) J_w^T e_w), predictor 2 q[k-1] -
    q[k-2] then clipped, no early stop (tol 0), no divergence on these smooth runs."""
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    rows = np.repeat(np.asarray(weights, dtype=float), 3)
    out: list[FloatArray] = []
    q = np.array(q0, dtype=float)
    for k in range(len(x)):
        if predictor and k >= 2:
            q = 2.0 * out[-1] - out[-2]
            if clamp:
                q = np.clip(q, lower, upper)
        for _ in range(iterations):
            e = (stacked(kin, q, points) - x[k]) * rows
            jac = np.concatenate([kin.jacobian(q, p) for p in points], axis=0) * rows[:, None]
            q = q + 0.5 * A * (jac.T @ e)
            if clamp:
                q = np.clip(q, lower, upper)
        out.append(q)
    return np.array(out)


def beyond_limits(panda: fpik_codegen.Kinematics, steps: int = 300) -> FloatArray:
    """Panda nominal joints that push q4 past its upper limit (-0.0698) and q6 below its lower."""
    t = np.arange(steps) / 1000.0
    q = np.array([0.1, -0.3, 0.2, -0.4, 0.1, 0.3, 0.3]) + np.zeros((steps, 7))
    q[:, 3] += 0.6 * np.sin(2 * np.pi * 2.0 * t)
    q[:, 5] -= 0.6 * np.sin(2 * np.pi * 1.5 * t)
    return q


# -- limits, predictor, parity --
@pytest.mark.compiler
@pytest.mark.parametrize("predictor", [False, True])
def test_clamp_is_the_projection_of_the_hand_written_loop(
    panda: fpik_codegen.Kinematics, predictor: bool
) -> None:
    q_nominal = beyond_limits(panda)
    x = stacked(panda, q_nominal, ("tool",))
    q0 = np.clip(q_nominal[0], panda.joint_limits[:, 0], panda.joint_limits[:, 1])
    mode = "linear" if predictor else "none"
    ref = reference_track(panda, ("tool",), (1.0,), -1.0, x, q0, 5, predictor, True)
    tracker = fpik_codegen.load_solver(GENERATED / "panda", "tool")
    c = tracker.track(x, q0, iterations=5, A=-1.0, predictor=mode, limits="clamp")
    py = fpik_codegen.FixedPointSolver(panda, ("tool",), A=-1.0, limits="clamp").track(
        x, q0, iterations=5, predictor=mode
    )
    assert np.max(np.abs(c.q - ref)) < 1e-9
    assert np.max(np.abs(py.q - ref)) < 1e-9
    lower, upper = panda.joint_limits[:, 0], panda.joint_limits[:, 1]
    at_limit = np.any((ref <= lower) | (ref >= upper), axis=1)
    assert at_limit.any() and not at_limit.all()
    np.testing.assert_array_equal(c.limited, at_limit)
    np.testing.assert_array_equal(py.limited, at_limit)


@pytest.mark.compiler
def test_limits_are_never_left_with_clamp_and_are_without(panda: fpik_codegen.Kinematics) -> None:
    q_nominal = beyond_limits(panda)
    q0 = np.clip(q_nominal[0], panda.joint_limits[:, 0], panda.joint_limits[:, 1])
    lower, upper = panda.joint_limits[:, 0], panda.joint_limits[:, 1]
    for solver in ("pose", "tool", "extended"):
        tracker = fpik_codegen.load_solver(GENERATED / "panda", solver)
        x = stacked(panda, q_nominal, tracker.points)
        clamped = tracker.track(x, q0, limits="clamp", predictor="linear")
        assert np.all(clamped.q >= lower) and np.all(clamped.q <= upper), solver
        assert clamped.limited.any()
        free = tracker.track(x, q0, limits="ignore", predictor="linear")
        assert np.any((free.q < lower) | (free.q > upper)), solver


@pytest.mark.compiler
def test_predictor_c_and_python_agree_on_a_pose_task(panda: fpik_codegen.Kinematics) -> None:
    q_nominal = smooth(panda, seconds=0.4)
    tracker = fpik_codegen.load_solver(GENERATED / "panda", "pose")
    python = fpik_codegen.FixedPointSolver.from_solver(panda, "pose")
    assert python.predictor.value == tracker.config.predictor == "linear"
    poses = panda.pose(q_nominal)
    for iterations in (1, 3, 10):
        c = tracker.track_pose(poses, q_nominal[0], iterations=iterations)
        py = python.track_pose(poses, q_nominal[0], iterations=iterations)
        assert np.max(np.abs(c.q - py.q)) < 1e-9
        np.testing.assert_array_equal(c.iterations, py.iterations)
        np.testing.assert_array_equal(c.status, py.status)
        np.testing.assert_allclose(c.orientation_error, py.orientation_error, atol=1e-12)
    ref = reference_track(
        panda, tracker.points, (1.0,) * 3, tracker.config.A, tracker.target(poses)[:60],
        q_nominal[0], 3, True, True,
    )  # fmt: skip
    c3 = tracker.track(tracker.target(poses)[:60], q_nominal[0], iterations=3)
    assert np.max(np.abs(c3.q - ref)) < 1e-9


@pytest.mark.compiler
def test_predictor_cuts_the_lag_error() -> None:
    kin = fpik_codegen.load(GENERATED / "ur5")
    q_nominal = smooth(kin, seconds=1.0)
    tracker = fpik_codegen.load_solver(GENERATED / "ur5", "pose")
    x = tracker.target(kin.pose(q_nominal))
    late = slice(200, None)
    with_predictor = tracker.track(x, q_nominal[0], predictor="linear").error[late].max()
    without = tracker.track(x, q_nominal[0], predictor="none").error[late].max()
    assert with_predictor < without / 5


# -- the certified gain --
def weighted_jacobian(
    kin: fpik_codegen.Kinematics, q: FloatArray, points: Sequence[str], weights: Sequence[float]
) -> FloatArray:
    return np.concatenate(
        [w * kin.jacobian(q, p) for p, w in zip(points, weights, strict=True)], -2
    )


@pytest.mark.parametrize("arm", ["paper_arm", *REAL_ARMS])
def test_the_bound_is_never_exceeded_and_is_tight(arm: str) -> None:
    kin = fpik_codegen.load(GENERATED / arm)
    manifest = read_manifest(GENERATED / arm)
    rng = np.random.default_rng(12345)
    limits = box(kin)
    q = limits[:, 0] + (limits[:, 1] - limits[:, 0]) * rng.random((40000, kin.n_joints))
    for entry in manifest.solvers:
        if entry.fixed_point is None:  # Gauss-Newton: no gain to certify
            assert entry.sigma2_bound is None and entry.a_max is None
            continue
        bound = entry.sigma2_bound
        assert bound is not None and entry.a_max == pytest.approx(4.0 / bound, rel=1e-15)
        weights = entry.weights or (1.0,) * len(entry.points)
        sigma2 = np.linalg.svd(weighted_jacobian(kin, q, entry.points, weights), compute_uv=False)
        sampled = float(np.max(sigma2[:, 0] ** 2))
        assert sampled <= bound, (arm, entry.name)
        assert bound <= 1.5 * sampled, (arm, entry.name, bound, sampled)
        if entry.fixed_point.A_source is GainSource.CERTIFIED:
            assert pytest.approx(-2.0 / bound, rel=1e-15) == entry.fixed_point.A


def test_paper_arm_bounds_against_the_closed_form() -> None:
    """docs/theory.md: sigma_max^2 = (L2 + L3)^2 + L3^2 = 1.94 for the tool (|A| < 2.06); with the
    elbow |A| < 1.59. S is within the documented 1.1 margin of these."""
    manifest = read_manifest(GENERATED / "paper_arm")
    tool, extended = manifest.solver("tool"), manifest.solver("extended")
    assert tool.sigma2_bound is not None and extended.sigma2_bound is not None
    assert 1.94 <= tool.sigma2_bound <= 1.1 * 1.94 + 1e-3
    assert 4 / 1.59 - 0.01 <= extended.sigma2_bound <= 1.1 * 4 / 1.59 + 0.01
    fixed = tool.fixed_point
    assert fixed is not None and fixed.A == -1.0 and fixed.D == 0.3
    assert fixed.A_source is GainSource.FILE


@pytest.mark.compiler
@pytest.mark.parametrize("arm", REAL_ARMS)
def test_the_default_gain_tracks_without_divergence(arm: str) -> None:
    """Every solver with the file's defaults, on sines over the middle of the joint ranges (which
    cross wrist singularities): no divergence, errors bounded."""
    kin = fpik_codegen.load(GENERATED / arm)
    q_nominal = smooth(kin, seconds=1.0, seed=3)
    for entry in read_manifest(GENERATED / arm).solvers:
        tracker = fpik_codegen.load_solver(GENERATED / arm, entry.name)
        if entry.fixed_point is not None:
            assert tracker.config.A == entry.fixed_point.A
            assert tracker.sigma2_bound == entry.sigma2_bound
        result = tracker.track(stacked(kin, q_nominal, tracker.points), q_nominal[0])
        assert not result.diverged, (arm, entry.name)
        assert not np.any(result.status == Status.DIVERGED)
        assert result.error[200:].max() < 0.01, (arm, entry.name, result.error[200:].max())


@pytest.mark.compiler
@pytest.mark.parametrize("arm", REAL_ARMS)
def test_the_issue_targets_hold_around_a_working_configuration(arm: str) -> None:
    """Defaults from the file (certified A, linear predictor, 10 iterations, clamp), 1 kHz sines
    inside the limits: after 0.2 s, pose tasks <= 0.15 mm and 0.06 deg, position tasks
    <= 0.005 mm, joints within their limits."""
    kin = fpik_codegen.load(GENERATED / arm)
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    pose = fpik_codegen.load_solver(GENERATED / arm, "pose")
    tool = fpik_codegen.load_solver(GENERATED / arm, "tool")
    for seed in (1, 2):
        q_nominal = around(HOME[arm], 3.0, seed)
        assert np.all((q_nominal > lower) & (q_nominal < upper))
        posed = pose.track_pose(kin.pose(q_nominal), q_nominal[0])
        assert posed.position_error[200:].max() <= 0.15e-3
        assert np.degrees(posed.orientation_error[200:].max()) <= 0.06
        tracked = tool.track(kin.position(q_nominal), q_nominal[0])
        assert tracked.error[200:].max() <= 0.005e-3
        for result in (posed, tracked):
            assert np.all((result.q >= lower) & (result.q <= upper))


@pytest.mark.compiler
def test_gain_near_the_limit_breaks_the_predictor_and_the_default_does_not() -> None:
    """The issue: with A near -4/S the linear predictor blows up at 1 or 3 iterations per step;
    with -2/S it does not. The paper's scan reaches sigma_max^2 (q3 crosses 0)."""
    kin = fpik_codegen.load(GENERATED / "paper_arm")
    tracker = fpik_codegen.load_solver(GENERATED / "paper_arm", "tool")
    assert tracker.sigma2_bound is not None and tracker.a_max is not None
    t = np.arange(4000) / 1000.0
    q = np.stack(
        [0.9 * np.sin(2 * np.pi * 0.1 * t), 0.3 + 0.4 * np.sin(2 * np.pi * 0.15 * t),
         0.8 * np.sin(2 * np.pi * 0.25 * t)], axis=1,
    )  # fmt: skip
    x = kin.position(q, "tool")
    certified = -2.0 / tracker.sigma2_bound
    for iterations in (1, 3):
        fine = tracker.track(x, q[0], iterations=iterations, A=certified, predictor="linear")
        assert not fine.diverged and fine.error[200:].max() < 0.01
        stiff = tracker.track(
            x, q[0], iterations=iterations, A=-0.97 * tracker.a_max, predictor="linear"
        )
        assert stiff.diverged


# -- pose targets --
@pytest.mark.compiler
@pytest.mark.parametrize("arm", REAL_ARMS)
def test_pose_targets_equal_the_three_points(arm: str) -> None:
    kin = fpik_codegen.load(GENERATED / arm)
    tracker = fpik_codegen.load_solver(GENERATED / arm, "pose")
    assert tracker.task == "pose" and tracker.length == 0.3 and tracker.dim == 9
    q = smooth(kin, seconds=0.05)
    x = tracker.target(kin.pose(q))
    np.testing.assert_allclose(x, stacked(kin, q, tracker.points), rtol=0, atol=1e-12)
    # the generated C target function gives the same numbers
    lib = ctypes.CDLL(str(tracker.library))
    target = getattr(lib, f"{arm}_pose_target")
    target.argtypes, target.restype = [ctypes.c_void_p, ctypes.c_void_p], None
    for T, expected in zip(kin.pose(q[:5]), x[:5], strict=True):
        T = np.ascontiguousarray(T)
        out = np.empty(9)
        target(T.ctypes.data, out.ctypes.data)
        np.testing.assert_array_equal(out, expected)


@pytest.mark.compiler
def test_pose_errors_against_the_generated_pose() -> None:
    kin = fpik_codegen.load(GENERATED / "ur5")
    tracker = fpik_codegen.load_solver(GENERATED / "ur5", "pose")
    q_nominal = around(HOME["ur5"], 0.3, seed=5)
    T = kin.pose(q_nominal)
    result = tracker.track_pose(T, q_nominal[0], iterations=2, predictor="none")
    reached = kin.pose(result.q)
    position = np.linalg.norm(reached[:, :3, 3] - T[:, :3, 3], axis=1)
    cosine = (np.einsum("kji,kji->k", T[:, :3, :3], reached[:, :3, :3]) - 1.0) / 2.0
    angle = np.arccos(np.clip(cosine, -1.0, 1.0))
    np.testing.assert_allclose(result.position_error, position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.orientation_error, angle, rtol=1e-6, atol=1e-7)
    assert angle.max() > 1e-5  # two iterations with no predictor leave a visible lag
    one = tracker.solve_pose(T[100], q_nominal[90], tol=1e-12, max_iter=5000)
    assert one.converged and one.position_error < 1e-9 and one.orientation_error < 1e-8


@pytest.mark.compiler
def test_pose_methods_need_a_pose_solver() -> None:
    tracker = fpik_codegen.load_solver(GENERATED / "ur5", "tool")
    with pytest.raises(ValueError, match="not a pose"):
        tracker.target(np.eye(4))


# -- track_batch --
@pytest.mark.compiler
@pytest.mark.parametrize("threads", [1, 2])
def test_track_batch_equals_track(threads: int) -> None:
    kin = fpik_codegen.load(GENERATED / "panda")
    tracker = fpik_codegen.load_solver(GENERATED / "panda", "pose")
    trajectories = [smooth(kin, seconds=0.15, seed=s) for s in range(9)]
    x = np.stack([tracker.target(kin.pose(q)) for q in trajectories])
    q0 = np.stack([q[0] for q in trajectories])
    q0[4] += 0.05  # a start off the trajectory
    for options in ({}, {"iterations": 3, "predictor": "none"}, {"tol": 1e-6}):
        batch = tracker.track_batch(x, q0, threads=threads, **options)
        for b in range(len(x)):
            single = tracker.track(x[b], q0[b], **options)
            one = batch.trajectory(b)
            np.testing.assert_array_equal(one.q, single.q)
            np.testing.assert_array_equal(one.error, single.error)
            np.testing.assert_array_equal(one.iterations, single.iterations)
            np.testing.assert_array_equal(one.status, single.status)
            np.testing.assert_array_equal(one.limited, single.limited)
            assert one.divergence_limit == pytest.approx(single.divergence_limit, rel=1e-15)


@pytest.mark.compiler
def test_track_batch_in_c_skips_a_bad_trajectory_and_keeps_the_others() -> None:
    kin = fpik_codegen.load(GENERATED / "ur5")
    tracker = fpik_codegen.load_solver(GENERATED / "ur5", "tool")
    trajectories = [smooth(kin, seconds=0.05, seed=s) for s in range(5)]
    x = np.ascontiguousarray(np.stack([stacked(kin, q, ("tool",)) for q in trajectories]))
    q0 = np.ascontiguousarray(np.stack([q[0] for q in trajectories]))
    x[2, 7, 1] = np.nan
    q_out = np.full((5, len(x[0]), 6), -7.0)
    cfg = tracker._cfg(None, None, 0.0, None, None, None)
    code = tracker._track_batch(
        5, len(x[0]), x.ctypes.data, q0.ctypes.data, q_out.ctypes.data, None,
        *tracker._params_struct(None), ctypes.byref(cfg), None,
    )  # fmt: skip
    assert code == 3  # BAD_INPUT, the most severe
    assert np.all(q_out[2] == -7.0)
    for b in (0, 1, 3, 4):
        np.testing.assert_array_equal(q_out[b], tracker.track(x[b], q0[b]).q)


# -- the Python solver keeps its iterates --
def test_python_solver_iterates_equal_the_literal_eq_1() -> None:
    """The faster loop (position_jacobian, 1-D path) against eq. 1 written out with the literal F:
    q += [F(A n + xi*) - xi*] d / n, d = J^T (f - x), F(xi) = xi/2 + D."""
    kin = fpik_codegen.load(GENERATED / "paper_arm")
    A, D = -1.0, 0.3  # noqa: N806
    t = np.arange(300) / 1000.0 + 1.8
    q_nominal = np.stack(
        [0.9 * np.sin(2 * np.pi * 0.1 * t), 0.3 + 0.4 * np.sin(2 * np.pi * 0.15 * t),
         0.8 * np.sin(2 * np.pi * 0.25 * t)], axis=1,
    )  # fmt: skip
    x = kin.position(q_nominal, "tool")
    result = fpik_codegen.FixedPointSolver(kin, ("tool",), A=A).track(x, q_nominal[0])
    q = q_nominal[0].copy()
    xi = 2 * D
    for k in range(len(x)):
        for _ in range(10):
            d = kin.jacobian(q, "tool").T @ (kin.position(q, "tool") - x[k])
            norm = float(np.sqrt(d @ d))
            if norm > 0:
                q = q + (((A * norm + xi) / 2 + D) - xi) / norm * d
        assert np.max(np.abs(result.q[k] - q)) < 1e-12, k


# -- arm-file settings --
BAD_SETTINGS = [
    ("A: 0", "solvers.s.A", "negative"),
    ("A: 0.5", "solvers.s.A", "negative"),
    ("predictor: quadratic", "solvers.s.predictor", "linear"),
    ("limits: soft", "solvers.s.limits", "clamp"),
    ("iterations: 0", "solvers.s.iterations", "integer"),
    ("length: 0.1", "solvers.s.length", "pose task"),
]


@pytest.mark.parametrize(("setting", "where", "says"), BAD_SETTINGS)
def test_bad_solver_settings_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], setting: str, where: str, says: str
) -> None:
    text = (EXAMPLES_DIR / "ur5.yaml").read_text().split("solvers:")[0]
    (tmp_path / "arm.yaml").write_text(text + f"solvers:\n  s: {{points: [tool], {setting}}}\n")
    assert main([str(tmp_path / "arm.yaml"), "-o", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert where in err and says in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("solver", "where", "says"),
    [
        ("{pose: tool, length: 0}", "solvers.s.length", "> 0"),
        ("{pose: tool, length: -0.2}", "solvers.s.length", "> 0"),
        ("{pose: 9}", "solvers.s.pose", "does not exist"),
        ("{pose: hand}", "solvers.s.pose", "expected a frame"),
        ("{pose: tool, points: [tool]}", "solvers.s", "exactly one task"),
        ("{}", "solvers.s", "exactly one task"),
    ],
)
def test_bad_pose_tasks_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], solver: str, where: str, says: str
) -> None:
    text = (EXAMPLES_DIR / "ur5.yaml").read_text().split("solvers:")[0]
    (tmp_path / "arm.yaml").write_text(text + f"solvers:\n  s: {solver}\n")
    assert main([str(tmp_path / "arm.yaml"), "-o", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert where in err and says in err


def test_unlimited_prismatic_joint_needs_a_or_limits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (EXAMPLES_DIR / "stanford_arm.yaml").read_text().split("solvers:")[0]
    text = text.replace("limits: [0.3048, 1.27]", "offset: 0")
    eq1 = "solvers:\n  s: {points: [tool], method: fixed_point}\n"
    (tmp_path / "arm.yaml").write_text(text + eq1)
    assert main([str(tmp_path / "arm.yaml"), "-o", str(tmp_path / "out"), "-q"]) == 2
    assert "joint 'd3' is prismatic without limits" in capsys.readouterr().err
    (tmp_path / "arm.yaml").write_text(text + "solvers:\n  s: {points: [tool], A: -0.5}\n")
    assert main([str(tmp_path / "arm.yaml"), "-o", str(tmp_path / "out"), "-q"]) == 0
    # the Gauss-Newton method (the default of a solver naming only its task) certifies no gain
    (tmp_path / "arm.yaml").write_text(text + "solvers:\n  s: {points: [tool]}\n")
    assert main([str(tmp_path / "arm.yaml"), "-o", str(tmp_path / "out"), "-q"]) == 0


@pytest.mark.compiler
@pytest.mark.slow
def test_settings_reach_the_header_the_manifest_and_the_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (EXAMPLES_DIR / "ur5.yaml").read_text().split("solvers:")[0]
    text += (
        "solvers:\n"
        "  po: {pose: 3, length: 0.2, A: -0.25, D: 0.1, iterations: 4, predictor: linear,"
        " limits: ignore}\n"
        "  o: {pose: 2, method: fixed_point}\n"
    )
    (tmp_path / "arm.yaml").write_text(text)
    assert main([str(tmp_path / "arm.yaml"), "-o", str(tmp_path / "out")]) == 0
    summary = capsys.readouterr().out
    assert "solver po: A = -0.25 (file), S = " in summary
    tracker = fpik_codegen.load_solver(tmp_path / "out", "po")
    assert tracker.config == fpik_codegen.runtime.c_tracker.TrackerConfig(
        -0.25, 0.1, 4, "linear", "ignore"
    )
    # the arm's point "wrist" sits at the origin of frame 3: the task reuses it
    assert tracker.points == ("wrist", "po_x", "po_y") and tracker.frame == 3
    other = fpik_codegen.load_solver(tmp_path / "out", "o")
    assert other.points == ("o_origin", "o_x", "o_y") and other.length == 0.3
    assert other.config.predictor == "none" and other.config.limits == "clamp"
    assert other.sigma2_bound is not None and -2.0 / other.sigma2_bound == other.config.A
    header = (tmp_path / "out" / "ur5_solver.h").read_text()
    assert "#define UR5_PO_CONFIG_DEFAULT {-0.25, 0.1, 0.0, 4, 1, 0, 0.01, 0.5, 0.0}" in header
    assert f"#define UR5_PO_SIGMA2_BOUND {tracker.sigma2_bound!r}" in header
    kin = fpik_codegen.load(tmp_path / "out")
    x = stacked(kin, smooth(kin, seconds=0.01), tracker.points)
    ex, ey = x[:, 3:6] - x[:, 0:3], x[:, 6:9] - x[:, 0:3]
    np.testing.assert_allclose(np.linalg.norm(ex, axis=1), 0.2, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(ey, axis=1), 0.2, atol=1e-12)
    np.testing.assert_allclose(np.sum(ex * ey, axis=1), 0.0, atol=1e-12)


# -- the generated solver C --
SOLVER_SOURCES = sorted(GENERATED.glob("*/*_solver.c"))
#: track_batch's packs and lanes (host target), each including its folder's solver source
BATCH_SOURCES = sorted(GENERATED.glob("*/*_solver_batch.c"))
#: ``(r[0] = ...)``: an assignment inside parentheses (comparisons ==, <=, >=, != excluded)
ASSIGNMENT_IN_PARENTHESES = re.compile(r"\([^()]*[^=!<>]=[^=][^()]*\)")


def test_solver_c_fits_100_columns_and_has_no_assignment_in_expressions() -> None:
    assert SOLVER_SOURCES
    assert len(BATCH_SOURCES) == len(SOLVER_SOURCES)
    for path in [*SOLVER_SOURCES, *BATCH_SOURCES, *(p.with_suffix(".h") for p in SOLVER_SOURCES)]:
        for number, line in enumerate(path.read_text().splitlines(), 1):
            assert len(line) <= 100, f"{path.name}:{number}"
            code = line.lstrip()
            if not code.startswith(("for (", "/*", "*")):
                assert not ASSIGNMENT_IN_PARENTHESES.search(line), f"{path.name}:{number}: {line}"


@pytest.mark.compiler
@pytest.mark.slow
@pytest.mark.parametrize("source", SOLVER_SOURCES, ids=lambda p: p.parent.name)
def test_cppcheck_finds_nothing_in_the_solver_c(source: Path) -> None:
    require("cppcheck")
    kinematics = source.with_name(source.name.replace("_solver.c", "_kinematics.c"))
    batch = source.with_name(source.name.replace("_solver.c", "_solver_batch.c"))
    # the solver source alone (the embedded drop-in), then through the batch source
    for units in ((source, kinematics), (batch,)):
        result = subprocess.run(
            ["cppcheck", "--enable=warning,style,performance,portability", "--error-exitcode=1",
             "--inline-suppr", "--quiet", "--std=c99", f"-I{source.parent}", *map(str, units)],
            capture_output=True, text=True, check=False, timeout=300,
        )  # fmt: skip
        assert result.returncode == 0, result.stderr + result.stdout


@pytest.mark.compiler
@pytest.mark.parametrize("source", SOLVER_SOURCES, ids=lambda p: p.parent.name)
def test_solver_header_compiles_as_cpp(source: Path, tmp_path: Path) -> None:
    require("g++")
    (tmp_path / "use.cpp").write_text(
        f'#include "{source.with_suffix(".h").name}"\nint main() {{}}\n'
    )
    result = subprocess.run(
        ["g++", "-std=c++11", "-Wall", "-Wextra", "-Werror", "-fsyntax-only",
         f"-I{source.parent}", str(tmp_path / "use.cpp")],
        capture_output=True, text=True, check=False, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr


@pytest.mark.compiler
@pytest.mark.slow
def test_a_pose_frame_may_be_a_urdf_link(tmp_path: Path) -> None:
    """FRAME as a URDF link name resolves to the same frame as its index, reusing a point at
    that frame's origin."""
    urdf = EXAMPLES_DIR / "urdf" / "kuka_iiwa.urdf"
    (tmp_path / "arm.yaml").write_text(
        "name: iiwa_link\n"
        f"urdf: {{file: {urdf}, base: lbr_iiwa_link_0, tip: lbr_iiwa_link_7}}\n"
        "points:\n  elbow: {frame: lbr_iiwa_link_4}\n"
        "solvers:\n"
        "  by_link: {pose: lbr_iiwa_link_4, length: 0.2}\n"
        "  by_index: {pose: 4, length: 0.2}\n"
    )
    assert main([str(tmp_path / "arm.yaml"), "-o", str(tmp_path / "out"), "-q"]) == 0
    kin = fpik_codegen.load(tmp_path / "out")
    by_link = fpik_codegen.load_solver(tmp_path / "out", "by_link")
    assert by_link.points == ("elbow", "by_link_x", "by_link_y")
    assert by_link.frame == "lbr_iiwa_link_4"
    q = smooth(kin, seconds=0.02)
    np.testing.assert_array_equal(
        stacked(kin, q, by_link.points), stacked(kin, q, ("elbow", "by_index_x", "by_index_y"))
    )
