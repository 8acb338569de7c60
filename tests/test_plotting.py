"""fpik_codegen.plotting: what each plot draws, checked on data whose answer is known by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.lines import Line2D
from numpy.typing import NDArray
from support.paths import GENERATED

import fpik_codegen
from fpik_codegen import plotting

FloatArray = NDArray[np.float64]

T = np.linspace(0.0, 1.0, 11)


def ydata(line: Line2D) -> FloatArray:
    return np.asarray(line.get_ydata(), dtype=np.float64)


def xdata(line: Line2D) -> FloatArray:
    return np.asarray(line.get_xdata(), dtype=np.float64)


def test_tracking_error_draws_each_run_in_millimetres_with_a_floor(tmp_path: Path) -> None:
    errors = {"a": np.full(11, 2e-3), "b": np.where(T < 0.5, 0.0, 1e-6)}
    figure = plotting.tracking_error(T, errors)
    (ax,) = figure.axes
    a, b = ax.get_lines()
    assert a.get_label() == "a" and b.get_label() == "b"
    np.testing.assert_array_equal(ydata(a), np.full(11, 2.0))
    np.testing.assert_array_equal(ydata(b), np.where(T < 0.5, 1e-9, 1e-3))
    assert ax.get_yscale() == "log"
    figure.savefig(tmp_path / "error.png")
    assert (tmp_path / "error.png").stat().st_size > 1000


def test_joint_limits_draws_the_limits_and_marks_the_samples_at_them() -> None:
    q = np.column_stack([np.linspace(-1.0, 1.0, 11), np.zeros(11)])
    limits = np.array([[-0.8, 0.8], [-np.inf, np.inf]])
    figure = plotting.joint_limits(T, q, limits, names=["shoulder", "elbow"])
    first, second = figure.axes
    lines = first.get_lines()
    assert [list(ydata(line)) for line in lines[1:3]] == [[-0.8, -0.8], [0.8, 0.8]]
    marked = lines[3]
    np.testing.assert_array_equal(xdata(marked), T[[0, 1, 9, 10]])
    assert len(second.get_lines()) == 1  # no limits, nothing at them
    assert first.get_ylabel() == "shoulder"


def test_singular_values_are_those_of_each_jacobian_largest_first() -> None:
    a, b = 1.0 + T, 0.5 - T  # b crosses 0: a singularity at t = 0.5
    jacobians = np.zeros((11, 3, 2))
    jacobians[:, 0, 0], jacobians[:, 1, 1] = a, b
    (ax,) = plotting.singular_values(T, jacobians, log=False).axes
    first, second = ax.get_lines()
    np.testing.assert_allclose(ydata(first), np.maximum(np.abs(a), np.abs(b)), atol=1e-15)
    np.testing.assert_allclose(ydata(second), np.minimum(np.abs(a), np.abs(b)), atol=1e-15)


def test_singular_values_along_a_trajectory_of_the_paper_arm() -> None:
    kin = fpik_codegen.load(GENERATED / "paper_arm")
    q = np.column_stack([0.1 * T, 0.3 + 0.0 * T, 0.8 - 1.6 * T])  # q3 crosses 0 at t = 0.5
    (ax,) = plotting.singular_values_along(kin, T, q).axes
    smallest = ydata(ax.get_lines()[-1])
    assert np.argmin(smallest) == 5 and smallest[5] < 1e-12  # det J = L2 L3 s3 (...) = 0


def test_bad_shapes_are_refused_naming_the_problem() -> None:
    with pytest.raises(ValueError, match=r"t must have shape \(3,\)"):
        plotting.tracking_error(T, np.zeros(3))
    with pytest.raises(ValueError, match=r"limits must have shape \(2, 2\)"):
        plotting.joint_limits(T, np.zeros((11, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"jacobians must have shape \(N, m, n\)"):
        plotting.singular_values(T, np.zeros((11, 3)))
