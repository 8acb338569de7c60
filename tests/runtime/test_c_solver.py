"""The generated C fixed-point trackers (load_solver) against the Python solver, which is the
reference implementation of the same loop (fpik_codegen.solver's module docstring)."""

from __future__ import annotations

import ctypes
import dataclasses
import math
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from support.paper_arm_reference import scan_joints
from support.paths import EXAMPLES_DIR, GENERATED

import fpik_codegen
from fpik_codegen.codegen.cli import main
from fpik_codegen.runtime.cbuild import find_compiler

try:
    find_compiler()
except RuntimeError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(f"no C compiler: {exc}", allow_module_level=True)

PAPER = GENERATED / "paper_arm"
RATE = 1000.0
FloatArray = NDArray[np.float64]


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


def scan(t0: float, t1: float) -> FloatArray:
    """The paper's scan through singularities (docs/theory.md) at 1 kHz, samples t0 <= t < t1."""
    _, q = scan_joints(RATE, t1)
    return q[round(t0 * RATE) : round(t1 * RATE)]


def targets(kin: fpik_codegen.Kinematics, q: FloatArray, points: tuple[str, ...]) -> FloatArray:
    return np.concatenate([kin.position(q, p) for p in points], axis=-1)


@pytest.mark.parametrize(
    ("solver", "points"), [("tool", ("tool",)), ("extended", ("tool", "elbow"))]
)
def test_c_tracker_reproduces_python_iterates_on_the_scan(
    kin: fpik_codegen.Kinematics, solver: str, points: tuple[str, ...]
) -> None:
    """1.1 s of the scan around the q3 = 0 crossing at t = 2 s, 10 iterations per step."""
    q_nominal = scan(1.5, 2.6)
    x = targets(kin, q_nominal, points)
    c = fpik_codegen.load_solver(PAPER, solver).track(x, q_nominal[0], iterations=10)
    py = fpik_codegen.FixedPointSolver(kin, points=points).track(x, q_nominal[0], iterations=10)
    assert np.max(np.abs(c.q - py.q)) < 1e-9
    np.testing.assert_allclose(c.error, py.error, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(c.iterations, py.iterations)
    np.testing.assert_array_equal(c.status, py.status)
    assert c.divergence_limit == pytest.approx(py.divergence_limit, rel=1e-12)


def test_c_solve_matches_python_solve(kin: fpik_codegen.Kinematics) -> None:
    rng = np.random.default_rng(5)
    tracker = fpik_codegen.load_solver(PAPER, "tool")
    python = fpik_codegen.FixedPointSolver(kin, points=("tool",))
    converged = 0
    for _ in range(10):
        # goals away from the stretched elbow (q3 = 0), the singularity
        q_goal = rng.uniform(-1.0, 1.0, 3)
        q_goal[2] = rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 1.0)
        q0 = q_goal + rng.normal(0, 0.05, 3)
        x = kin.position(q_goal)
        c = tracker.solve(x, q0, tol=1e-10, max_iter=2000)
        p = python.solve(x, q0, tol=1e-10, max_iter=2000)
        assert c.status is p.status
        assert c.iterations == p.iterations
        assert np.max(np.abs(c.q - p.q)) < 1e-9
        # the error it reports is the distance of its answer by the NumPy forward map, and its
        # status says whether that is within tol (eq. 1 converges linearly: some starts need
        # more than 2000 iterations; with these seeds 6 of the 10 converge)
        reached = float(np.linalg.norm(kin.position(c.q) - x))
        assert abs(c.error - reached) <= 1e-14
        assert c.converged == (reached <= 1e-10)
        converged += c.converged
    assert converged >= 5


def test_d_has_no_effect_on_the_c_iterates(kin: fpik_codegen.Kinematics) -> None:
    q_nominal = scan(0.0, 0.3)
    x = targets(kin, q_nominal, ("tool",))
    tracker = fpik_codegen.load_solver(PAPER, "tool")
    a = tracker.track(x, q_nominal[0], D=0.3)
    b = tracker.track(x, q_nominal[0], D=-2.0)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)


def test_a_changes_the_gain_like_python(kin: fpik_codegen.Kinematics) -> None:
    q_nominal = scan(0.0, 0.3)
    x = targets(kin, q_nominal, ("tool",))
    c = fpik_codegen.load_solver(PAPER, "tool").track(x, q_nominal[0], A=-1.5)
    py = fpik_codegen.FixedPointSolver(kin, points=("tool",), A=-1.5).track(x, q_nominal[0])
    assert np.max(np.abs(c.q - py.q)) < 1e-9


@pytest.fixture(scope="module")
def variants_arm(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper arm with a plain solver and a weighted extended solver."""
    folder = tmp_path_factory.mktemp("variants")
    text = (EXAMPLES_DIR / "paper_arm.yaml").read_text().split("solvers:")[0]
    text += (
        "solvers:\n"
        "  plain: {points: [tool], variant: plain, limits: ignore}\n"
        "  weighted: {points: [tool, elbow], variant: transposed, weights: [1.0, 0.5], A: -1,"
        " limits: ignore}\n"
    )
    (folder / "arm.yaml").write_text(text)
    assert main([str(folder / "arm.yaml"), "-o", str(folder / "out"), "-q"]) == 0
    return folder / "out"


def test_plain_variant_diverges_on_the_scan_and_reports_it(
    kin: fpik_codegen.Kinematics, variants_arm: Path
) -> None:
    """docs/theory.md: eq. 1 without J^T diverges on this arm for A = -1; the C tracker must say so
    (status DIVERGED), keep finite joints, and agree with the Python solver on where."""
    q_nominal = scan(0.0, 2.0)
    x = targets(kin, q_nominal, ("tool",))
    c = fpik_codegen.load_solver(variants_arm, "plain").track(x, q_nominal[0])
    plain = fpik_codegen.FixedPointSolver(kin, points=("tool",), variant="plain")
    with pytest.warns(fpik_codegen.GainWarning, match="plain variant may not converge"):
        py = plain.track(x, q_nominal[0])
    assert c.diverged and py.diverged
    assert c.first_divergence == py.first_divergence
    assert not c.converged[c.first_divergence]
    assert np.all(np.isfinite(c.q)) and np.all(np.isfinite(c.error))
    assert np.max(np.abs(c.q - py.q)) < 1e-9


def test_weights_are_compiled_in(kin: fpik_codegen.Kinematics, variants_arm: Path) -> None:
    q_nominal = scan(1.8, 2.2)
    x = targets(kin, q_nominal, ("tool", "elbow"))
    c = fpik_codegen.load_solver(variants_arm, "weighted").track(x, q_nominal[0])
    py = fpik_codegen.FixedPointSolver(kin, points=("tool", "elbow"), weights=(1.0, 0.5)).track(
        x, q_nominal[0]
    )
    unweighted = fpik_codegen.load_solver(PAPER, "extended").track(x, q_nominal[0])
    assert np.max(np.abs(c.q - py.q)) < 1e-9
    assert np.max(np.abs(c.q - unweighted.q)) > 1e-6


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda s: s.solve([np.nan, 0, 0], [0, 0, 0]), "x_target must be finite"),
        (lambda s: s.solve([1, 0, 0], [0, np.inf, 0]), "q0 must be finite"),
        (lambda s: s.solve([1, 0], [0, 0, 0]), r"x_target must have shape \(3,\)"),
        (lambda s: s.track(np.zeros((4, 6)), [0, 0, 0]), r"x_traj must have shape \(N, 3\)"),
        (lambda s: s.track(np.zeros((0, 3)), [0, 0, 0]), "at least one sample"),
        (lambda s: s.track(np.zeros((2, 3)), [0, 0]), r"q0 must have shape \(3,\)"),
        (lambda s: s.track(np.zeros((2, 3)), [0, 0, 0], A=math.nan), "A must be finite"),
        (lambda s: s.track(np.zeros((2, 3)), [0, 0, 0], tol=-1.0), "tol must be >= 0"),
        (lambda s: s.track(np.zeros((2, 3)), [0, 0, 0], iterations=-1), "iterations must be"),
        (lambda s: s.solve([1, 0, 0], [0, 0, 0], params={"L9": 1.0}), "unknown parameter 'L9'"),
    ],
)
def test_bad_input_raises_value_error(
    call: Callable[[fpik_codegen.CTracker], object], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        call(fpik_codegen.load_solver(PAPER, "tool"))


def test_unknown_solver_and_missing_sources(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown solver 'fast'.*solvers: tool, extended"):
        fpik_codegen.load_solver(PAPER, "fast")
    shutil.copytree(PAPER, tmp_path / "out")
    (tmp_path / "out" / "paper_arm_solver.c").unlink()
    with pytest.raises(ValueError, match="paper_arm_solver.c: missing"):
        fpik_codegen.load_solver(tmp_path / "out", "tool")


def test_c_level_bad_input_leaves_q_unchanged_and_says_bad_input() -> None:
    """Called directly (no Python checks): NaN target -> status 3 (BAD_INPUT), q untouched."""
    tracker = fpik_codegen.load_solver(PAPER, "tool")
    q = np.array([0.1, 0.2, 0.3])
    x = np.array([np.nan, 0.0, 1.0])
    report = tracker._report()
    cfg = tracker._cfg(-1.0, 0.3, 0.0, 10, "none", "ignore")
    code = tracker._solve(
        x.ctypes.data, q.ctypes.data, None, ctypes.byref(cfg), ctypes.byref(report)
    )
    assert code == 3 and report.status == 3
    np.testing.assert_array_equal(q, [0.1, 0.2, 0.3])
    bad_cfg = tracker._config(-1.0, 0.3, 0.0, -5)
    x = np.array([1.0, 0.0, 1.0])
    code = tracker._solve(x.ctypes.data, q.ctypes.data, None, ctypes.byref(bad_cfg), None)
    assert code == 3
    np.testing.assert_array_equal(q, [0.1, 0.2, 0.3])


def test_zero_error_start_takes_no_step(kin: fpik_codegen.Kinematics) -> None:
    q = np.array([0.2, 0.1, 0.0])  # q3 = 0: singular, stretched arm
    result = fpik_codegen.load_solver(PAPER, "tool").solve(kin.position(q), q, tol=0.0)
    assert result.converged and result.iterations == 0
    np.testing.assert_array_equal(result.q, q)


def test_seven_joint_arm_without_parameters_matches_python() -> None:
    """Panda: 7 joints, modified DH, no parameter struct (no p argument), tool + elbow task."""
    panda = fpik_codegen.load(GENERATED / "panda")
    t = np.linspace(0.0, 0.5, 200)[:, None]
    q_nominal = np.array([0.1, -0.3, 0.2, -1.8, 0.1, 1.6, 0.3]) + 0.3 * np.sin(2 * np.pi * t)
    x = targets(panda, q_nominal, ("tool", "elbow"))
    c = fpik_codegen.load_solver(GENERATED / "panda", "extended").track(x, q_nominal[0])
    py = fpik_codegen.FixedPointSolver.from_solver(panda, "extended").track(x, q_nominal[0])
    assert np.max(np.abs(c.q - py.q)) < 1e-9
    np.testing.assert_array_equal(c.status, py.status)
    with pytest.raises(ValueError, match="has no parameters"):
        fpik_codegen.load_solver(GENERATED / "panda", "tool").solve(
            x[0, :3], q_nominal[0], params={"a": 1}
        )


def test_literal_f_build_reproduces_python_too(kin: fpik_codegen.Kinematics) -> None:
    """Compiled with PAPER_ARM_FP_LITERAL_F the C evaluates F(A n + xi*) - xi* as written, like
    the Python solver; the default uses the exact identity (A/2) d. Both reproduce Python."""
    literal = fpik_codegen.load_solver(PAPER, "tool", build_options={"LITERAL_F": True})
    q_nominal = scan(1.5, 2.6)
    x = targets(kin, q_nominal, ("tool",))
    py = fpik_codegen.FixedPointSolver(kin, points=("tool",)).track(x, q_nominal[0])
    a = literal.track(x, q_nominal[0])
    b = fpik_codegen.load_solver(PAPER, "tool").track(x, q_nominal[0])
    assert np.max(np.abs(a.q - py.q)) < 1e-9
    assert np.max(np.abs(b.q - py.q)) < 1e-9
    # D only changes the literal form's rounding
    assert np.max(np.abs(literal.track(x, q_nominal[0], D=5.0).q - a.q)) < 1e-9


def test_c_divergence_limits_follow_the_rule_and_mark_bad_trajectories(
    kin: fpik_codegen.Kinematics,
) -> None:
    """<arm>_<solver>_limits against the rule written out here: 100 max(e0, largest jump, 1e-9)
    with e0 the error at q0 from the NumPy kinematics; a trajectory with a NaN target gets 0 and
    the call says BAD_INPUT (3)."""
    tracker = fpik_codegen.load_solver(PAPER, "tool")
    q = scan(1.0, 1.2)
    x = np.stack([kin.position(q), kin.position(q[::-1])])
    q0 = np.stack([q[0] + 0.05, q[-1]])
    limits = np.empty(2)
    code = tracker._limits(2, x.shape[1], x.ctypes.data, q0.ctypes.data, None, limits.ctypes.data)
    assert code == 0
    for b in range(2):
        e0 = np.linalg.norm(kin.position(q0[b]) - x[b, 0])
        jump = np.max(np.linalg.norm(np.diff(x[b], axis=0), axis=1))
        assert limits[b] == pytest.approx(100.0 * max(e0, jump, 1e-9), rel=1e-14)
    x[1, 7, 2] = np.nan
    code = tracker._limits(2, x.shape[1], x.ctypes.data, q0.ctypes.data, None, limits.ctypes.data)
    assert code == 3 and limits[1] == 0.0 and limits[0] > 0.0


def test_kept_config_never_admits_a_refused_equal_value() -> None:
    """The checked config struct is kept per combination of keywords; values equal to an
    accepted one but refused (True for 1, NaN) are still refused after it."""
    tracker = fpik_codegen.load_solver(PAPER, "tool")
    x = np.array([[1.0, 0.0, 1.0]])
    tracker.track(x, [0.1, 0.2, 0.3], iterations=1, A=-1.0)
    with pytest.raises(ValueError, match="iterations must be an integer"):
        tracker.track(x, [0.1, 0.2, 0.3], iterations=True, A=-1.0)
    for _ in range(2):
        with pytest.raises(ValueError, match="A must be finite"):
            tracker.track(x, [0.1, 0.2, 0.3], iterations=1, A=float("nan"))
    with pytest.raises(ValueError, match="predictor"):
        tracker.track(x, [0.1, 0.2, 0.3], predictor=["linear"])  # type: ignore[arg-type]
    # the kept struct is the accepted call's: the same call gives the same result again
    first = tracker.track(x, [0.1, 0.2, 0.3], iterations=3)
    again = tracker.track(x, [0.1, 0.2, 0.3], iterations=3)
    np.testing.assert_array_equal(first.q, again.q)


def test_kept_structs_follow_the_trackers_settings(kin: fpik_codegen.Kinematics) -> None:
    """Replacing ``tracker.config`` or changing ``tracker.parameters`` takes effect on the next
    call, as before the checked structs were kept."""
    tracker = fpik_codegen.load_solver(PAPER, "tool")
    q = scan(1.0, 1.05)
    x = kin.position(q)
    first = tracker.track(x, q[0])
    tracker.config = dataclasses.replace(tracker.config, iterations=1)
    # (step 0 starts on its target: no iteration)
    assert np.all(tracker.track(x, q[0]).iterations[1:] == 1)
    assert np.all(first.iterations[1:] == 10)
    tracker.parameters["L3"] = 0.6
    moved = tracker.track(x, q[0])
    assert not np.array_equal(moved.q, tracker.track(x, q[0], params={"L3": 0.5}).q)
