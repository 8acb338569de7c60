"""Deformation functions F: fixed points, slopes, presets and the attractiveness check."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fpik_codegen.solver.deform import (
    DeformKind,
    deformation,
    find_fixed_point,
    linear,
    saturating,
)

D_VALUES = st.floats(-100.0, 100.0, allow_nan=False)


@given(D=D_VALUES)
def test_linear_F_has_the_fixed_point_2D_with_slope_one_half(D: float) -> None:  # noqa: N802, N803
    F = linear(D)  # noqa: N806
    assert F.xi_star == 2 * D
    assert F(np.array([F.xi_star]))[0] == F.xi_star
    assert F.slope == 0.5 and F.kind is DeformKind.LINEAR


@given(D=D_VALUES, n=st.floats(0.0, 10.0), A=st.floats(-3.0, 3.0))
def test_linear_F_step_length_is_A_n_over_2(D: float, n: float, A: float) -> None:  # noqa: N803
    # F(A n + 2D) - 2D = A n / 2 up to the rounding of adding and removing 2D.
    length = linear(D).step_lengths(A, np.array([n]))[0]
    assert length == pytest.approx(A * n / 2, abs=4 * np.spacing(2 * abs(D) + abs(A * n)))


@given(n=st.floats(0.0, 1e6), A=st.floats(-3.0, 3.0), s=st.floats(1e-3, 1.0))
def test_saturating_step_is_never_longer_than_max_step(n: float, A: float, s: float) -> None:  # noqa: N803
    # |F(xi) - xi*| < s exactly; adding and removing xi* = D = 0.3 rounds by up to ulp(0.3 + s).
    length = saturating(max_step=s, D=0.3).step_lengths(A, np.array([n]))[0]
    assert abs(length) <= s + 2 * np.spacing(0.3 + s)


def test_saturating_F_has_fixed_point_D_and_slope_one_half() -> None:
    F = saturating(max_step=0.1, D=0.3)  # noqa: N806
    assert F(np.array([0.3]))[0] == 0.3 and F.xi_star == 0.3
    h = 1e-6
    assert (F(np.array([0.3 + h]))[0] - F(np.array([0.3 - h]))[0]) / (2 * h) == pytest.approx(0.5)


def test_fixed_point_of_cos_is_found_by_iteration_with_its_slope() -> None:
    F = deformation(np.cos)  # noqa: N806
    assert F.xi_star == pytest.approx(0.7390851332151607, abs=1e-12)  # the Dottie number
    assert F.slope == pytest.approx(-math.sin(F.xi_star), abs=1e-8)
    assert F.kind is DeformKind.CUSTOM


def test_scalar_only_callables_are_wrapped_elementwise() -> None:
    F = deformation(math.cos)  # noqa: N806
    assert F.xi_star == pytest.approx(0.7390851332151607, abs=1e-12)
    assert F(np.array([0.0, math.pi])).tolist() == pytest.approx([1.0, -1.0])


def test_a_deformation_passes_through_unchanged() -> None:
    F = linear(0.3)  # noqa: N806
    assert deformation(F) is F


@pytest.mark.parametrize(
    ("F", "message"),
    [
        (lambda xi: 3.0 * xi - 1.0, "no attractive fixed point"),  # repelling fixed point 0.5
        (lambda xi: -xi, "not attractive"),  # fixed point 0 found at once, |F'| = 1
        (lambda xi: xi**2, "every step would be zero"),  # superattractive 0: F'(0) = 0
        (lambda xi: xi + 1.0, "did not settle"),  # no fixed point
        ("cos", "must be a Deformation or a callable"),
    ],
)
def test_unusable_F_raises_value_error(F: object, message: str) -> None:  # noqa: N803
    with pytest.raises(ValueError, match=message):
        deformation(F)  # type: ignore[arg-type]  # deliberately also a non-callable ("cos")


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: linear(math.nan), "D must be finite"),
        (lambda: saturating(max_step=0.0), "max_step must be > 0"),
        (lambda: saturating(max_step=-1.0), "max_step must be > 0"),
        (lambda: find_fixed_point(np.cos, xi0=math.inf), "xi0 must be finite"),
    ],
)
def test_bad_preset_parameters_raise_value_error(make: Callable[[], object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()
