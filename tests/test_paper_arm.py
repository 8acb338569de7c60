"""The generated paper arm against the paper's equations 2-3, typed in by hand."""

from __future__ import annotations

import numpy as np
import pytest
from support.paper_arm_reference import PaperArm, eq2_printed_z

import fpik_codegen

RNG = np.random.default_rng(20261214)
CONFIGS = RNG.uniform(-np.pi, np.pi, size=(200, 3))
HAND = PaperArm()  # eqs. 2 (z row corrected) and 3, typed in by hand


def test_forward_map_equals_eq2_with_corrected_z_row(kin: fpik_codegen.Kinematics) -> None:
    expected = HAND.position(CONFIGS)
    np.testing.assert_allclose(kin.position(CONFIGS), expected, rtol=0, atol=1e-14)


def test_jacobian_equals_eq3_entry_by_entry(kin: fpik_codegen.Kinematics) -> None:
    expected = HAND.jacobian(CONFIGS)
    np.testing.assert_allclose(kin.jacobian(CONFIGS), expected, rtol=0, atol=1e-14)


def test_elbow_is_the_end_point_of_the_second_link(kin: fpik_codegen.Kinematics) -> None:
    expected = HAND.position(CONFIGS, "elbow")
    np.testing.assert_allclose(kin.position(CONFIGS, "elbow"), expected, rtol=0, atol=1e-14)


def test_printed_z_row_of_eq2_is_inconsistent_with_eq3() -> None:
    """Misprint: d/dq of the printed z = -s22 L2 - s2 L2 + L1 is not eq. 3's third row, while the
    corrected z row's derivative is."""
    q = np.array([0.3, 0.4, 0.5])
    h = 1e-6
    printed = [(eq2_printed_z(q + h * e) - eq2_printed_z(q - h * e)) / (2 * h) for e in np.eye(3)]
    corrected = [
        (HAND.position(q + h * e)[2] - HAND.position(q - h * e)[2]) / (2 * h) for e in np.eye(3)
    ]
    row = HAND.jacobian(q)[2]
    np.testing.assert_allclose(corrected, row, atol=1e-8)
    assert np.max(np.abs(np.array(printed) - row)) > 0.1
    # The printed row does not even depend on q3, while eq. 3 says dz/dq3 = -L3 c23 != 0.
    assert printed[2] == 0.0 and abs(row[2]) > 0.1


def test_parameters_are_runtime_inputs(kin: fpik_codegen.Kinematics) -> None:
    params = {"L1": 1.0, "L2": 0.6, "L3": 0.4}
    other = PaperArm(1.0, 0.6, 0.4)
    expected = other.position(CONFIGS[:20])
    np.testing.assert_allclose(kin.position(CONFIGS[:20], params=params), expected, atol=1e-14)
    jac = other.jacobian(CONFIGS[:20])
    np.testing.assert_allclose(kin.jacobian(CONFIGS[:20], params=params), jac, atol=1e-14)


def test_determinant_vanishes_at_the_stretched_arm(kin: fpik_codegen.Kinematics) -> None:
    """det J = L2 L3 s3 (L2 c2 + L3 c23) (docs/theory.md): zero at q3 = 0."""
    for q in CONFIGS[:50]:
        q1, q2, q3 = q
        det = 0.8 * 0.5 * np.sin(q3) * (0.8 * np.cos(q2) + 0.5 * np.cos(q2 + q3))
        assert np.linalg.det(kin.jacobian(q)) == pytest.approx(det, abs=1e-12)
