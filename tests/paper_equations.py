"""The paper's equations 2 and 3, typed in by hand (Faitli & Tar, section 2.1).

Eq. 2 as printed has z = -s22 L2 - s2 L2 + L1, which is not consistent with eq. 3; the consistent
z row is z = L1 - L2 s2 - L3 s23 (see shared/PAPER-NOTES.md). Both are here so a test can show it.
"""

from __future__ import annotations

import numpy as np

L1, L2, L3 = 1.5, 0.8, 0.5  # Table 1 [m]


def eq2_corrected(q: np.ndarray, l1: float = L1, l2: float = L2, l3: float = L3) -> np.ndarray:
    q1, q2, q3 = q
    c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
    c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
    return np.array(
        [l3 * c1 * c23 + c1 * c2 * l2, l3 * s1 * c23 + s1 * c2 * l2, l1 - l2 * s2 - l3 * s23]
    )


def eq2_printed_z(q: np.ndarray, l1: float = L1, l2: float = L2) -> float:
    """The z row exactly as printed: -s22 L2 - s2 L2 + L1, reading s22 as sin(q2 + q2)."""
    _, q2, _ = q
    return -np.sin(q2 + q2) * l2 - np.sin(q2) * l2 + l1


def eq3(q: np.ndarray, l2: float = L2, l3: float = L3) -> np.ndarray:
    q1, q2, q3 = q
    c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
    c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
    return np.array(
        [
            [-l3 * c23 * s1 - l2 * c2 * s1, -l3 * c1 * s23 - l2 * c1 * s2, -l3 * c1 * s23],
            [l3 * c1 * c23 + c1 * c2 * l2, -l3 * s1 * s23 - s1 * s2 * l2, -l3 * s1 * s23],
            [0.0, -l3 * c23 - l2 * c2, -l3 * c23],
        ]
    )


def elbow(q: np.ndarray, l1: float = L1, l2: float = L2) -> np.ndarray:
    """End point of the second link (origin of DH frame 2)."""
    q1, q2, _ = q
    return np.array(
        [l2 * np.cos(q1) * np.cos(q2), l2 * np.sin(q1) * np.cos(q2), l1 - l2 * np.sin(q2)]
    )
