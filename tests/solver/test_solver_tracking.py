"""Tracking the paper's scan (docs/theory.md) at 1 kHz with A = -1, F(xi) = xi/2 + 0.3 (Table 1).

The scan is cut to 3 s: it starts at the singularity q3 = 0 and crosses it again at t = 2 s, where
the tool-only variant switches to the mirror elbow (the paper's Figs. 4-5). Bounds were measured
with this code and the hand-written eqs. 2-3 (values in each test), with some margin; the solver
is a lag tracker whose error scales with dt / (iterations |A|), so the bounds are specific to this
scan, rate and iteration count.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from support.paper_arm_reference import L2, L3, PaperArm, scan_joints

import fpik_codegen
from fpik_codegen.solver.loop import FixedPointSolver, GainWarning, Status, TrackResult

ARM = PaperArm()
T, Q_NOMINAL = scan_joints(rate=1000.0, duration=3.0)
PAPER_ARM_DIR = Path(__file__).resolve().parents[2] / "generated" / "paper_arm"
FloatArray = NDArray[np.float64]


def mirror_elbow(q: FloatArray) -> FloatArray:
    """The other solution with the same q1 and tool position: q3 -> -q3, q2 -> q2 + 2 phi."""
    phi = np.arctan2(L3 * np.sin(q[..., 2]), L2 + L3 * np.cos(q[..., 2]))
    return np.stack([q[..., 0], q[..., 1] + 2 * phi, -q[..., 2]], axis=-1)


def window(a: float, b: float) -> NDArray[np.bool_]:
    t = T
    return (t >= a) & (t <= b)


def track(points: tuple[str, ...], iterations: int = 10, **options: Any) -> TrackResult:
    solver = FixedPointSolver(ARM, points, "transposed", A=-1.0)
    x = solver.task_position(Q_NOMINAL)
    return solver.track(x, Q_NOMINAL[0], iterations=iterations, **options)


@pytest.fixture(scope="module")
def tool_only() -> TrackResult:
    return track(("tool",))


@pytest.fixture(scope="module")
def extended() -> TrackResult:
    return track(("tool", "elbow"))


def test_mirror_elbow_reaches_the_same_tool_position() -> None:
    assert np.allclose(ARM.position(mirror_elbow(Q_NOMINAL)), ARM.position(Q_NOMINAL), atol=1e-12)


@pytest.mark.slow
def test_tool_only_tracks_the_scan_within_10_mm(tool_only: TrackResult) -> None:
    # Measured: max 8.77 mm (just after the q3 = 0 crossing at t = 2 s), RMS 2.9 mm.
    assert tool_only.max_error < 10e-3
    assert tool_only.rms_error < 4e-3
    assert not tool_only.diverged
    assert tool_only.iterations[0] == 0  # the scan starts exactly at the target
    assert np.all(tool_only.iterations[1:] == 10)


def test_tool_only_switches_to_the_mirror_elbow_after_the_q3_zero_crossing(
    tool_only: TrackResult,
) -> None:
    q = tool_only.q
    before, after = window(0.5, 1.5), window(2.5, 3.0)
    # Measured: within 0.0055 rad of nominal before t = 2 s ...
    assert np.max(np.abs(q[before] - Q_NOMINAL[before])) < 0.02
    # ... and within 0.0084 rad of the mirror elbow after it, at least 1.12 rad from nominal.
    assert np.max(np.abs(q[after] - mirror_elbow(Q_NOMINAL[after]))) < 0.02
    assert np.min(np.max(np.abs(q[after] - Q_NOMINAL[after]), axis=1)) > 1.0
    # q3 stays on the positive side: it touches 0 and comes back instead of crossing.
    assert np.min(q[window(1.0, 3.0), 2]) > 0.05
    assert np.min(Q_NOMINAL[window(2.5, 3.0), 2]) < -0.5


@pytest.mark.slow
def test_extended_variant_tracks_within_1_mm_and_keeps_the_nominal_configuration(
    extended: TrackResult,
) -> None:
    # Measured: max 0.778 mm on the stacked (tool + elbow) error, 0.39 mm on the tool alone;
    # joints within 0.0030 rad of nominal through both q3 = 0 crossings (t = 0 and 2 s).
    assert extended.max_error < 1e-3
    tool_error = np.linalg.norm(ARM.position(extended.q) - ARM.position(Q_NOMINAL), axis=1)
    assert np.max(tool_error) < 0.5e-3
    assert np.max(np.abs(extended.q - Q_NOMINAL)) < 0.01
    assert not extended.diverged


def test_track_error_is_the_unweighted_distance_to_the_target(extended: TrackResult) -> None:
    points = ("tool", "elbow")
    f = np.concatenate([ARM.position(extended.q, p) for p in points], axis=1)
    x = np.concatenate([ARM.position(Q_NOMINAL, p) for p in points], axis=1)
    assert np.allclose(extended.error, np.linalg.norm(f - x, axis=1), rtol=1e-12, atol=1e-18)


@pytest.mark.slow
def test_linear_predictor_cuts_the_lag_error_several_times() -> None:
    # One iteration per step, extended variant. Measured: max 9.00 -> 1.34 mm (6.7x),
    # RMS 6.1 -> 0.12 mm.
    plain = track(("tool", "elbow"), iterations=1)
    predicted = track(("tool", "elbow"), iterations=1, predictor="linear")
    assert predicted.max_error < plain.max_error / 4
    assert predicted.rms_error < plain.rms_error / 10


@pytest.mark.slow
def test_tol_stops_each_step_early_and_marks_it_converged() -> None:
    solver = FixedPointSolver(ARM, ("tool", "elbow"), "transposed", A=-1.0)
    x = solver.task_position(Q_NOMINAL[:1000])
    result = solver.track(x, Q_NOMINAL[0], iterations=30, tol=2e-4)
    # Measured: at most 27 iterations per step (16 on average) to reach 0.2 mm.
    assert result.all_converged
    assert np.all(result.error <= 2e-4)
    assert np.all(result.iterations < 30)
    assert np.all(result.status == Status.CONVERGED)


def test_plain_variant_diverges_on_this_arm_and_says_so_with_finite_joints() -> None:
    solver = FixedPointSolver(ARM, ("tool",), "plain", A=-1.0)
    x = solver.task_position(Q_NOMINAL[:1000])
    with pytest.warns(GainWarning, match="plain variant may not converge"):
        result = solver.track(x, Q_NOMINAL[0], iterations=10, tol=1e-3)
    assert result.diverged
    assert result.first_divergence is not None and result.first_divergence < 20
    assert not np.any(result.converged[result.first_divergence :])
    assert np.all(np.isfinite(result.q))
    assert result.max_error > 0.1  # metres: it has lost the target


def test_plain_variant_wanders_without_bound_when_the_divergence_limit_is_off() -> None:
    solver = FixedPointSolver(ARM, ("tool",), "plain", A=-1.0, divergence_ratio=np.inf)
    x = solver.task_position(Q_NOMINAL[:500])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainWarning)
        result = solver.track(x, Q_NOMINAL[0], iterations=10)
    assert not result.diverged  # only non-finite iterates count now
    assert np.all(np.isfinite(result.q))
    assert np.max(np.abs(result.q[-1])) > 100.0  # rad: measured ~1900 rad after 0.5 s
    assert result.error[-1] > 0.1


@pytest.mark.parametrize("variant", ["pseudoinverse", "dls"])
def test_baselines_track_the_scan_under_the_same_api(variant: str) -> None:
    solver = FixedPointSolver(ARM, ("tool",), variant)
    x = solver.task_position(Q_NOMINAL[:1000])
    result = solver.track(x, Q_NOMINAL[0], iterations=1)
    # Measured on the first second: Newton 5e-5 m, DLS (lambda = 0.05 m) 4.8e-4 m.
    assert result.max_error < 1e-3
    assert not result.diverged


def test_numpy_backend_and_hand_written_equations_give_the_same_iterates() -> None:
    if not PAPER_ARM_DIR.is_dir():
        pytest.skip(f"{PAPER_ARM_DIR} not generated yet")
    kin = fpik_codegen.load(PAPER_ARM_DIR)
    for points in (("tool",), ("tool", "elbow")):
        generated = FixedPointSolver(kin, points, "transposed", A=-1.0)
        reference = FixedPointSolver(ARM, points, "transposed", A=-1.0)
        x = reference.task_position(Q_NOMINAL[:200])
        a = generated.track(x, Q_NOMINAL[0], iterations=10)
        b = reference.track(x, Q_NOMINAL[0], iterations=10)
        # The two agree to ~4e-16 m per evaluation; 2000 contracting iterations keep that small.
        assert np.max(np.abs(a.q - b.q)) < 1e-12
        assert np.max(np.abs(a.error - b.error)) < 1e-12
