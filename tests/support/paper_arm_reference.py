"""Hand-written kinematics of the paper's 3-DOF arm: an independent oracle for the solver tests.

Faitli & Tar, eqs. 2-3 with the z-row misprint of eq. 2 corrected (see docs/theory.md):

    tool  = (c1 (L2 c2 + L3 c23), s1 (L2 c2 + L3 c23), L1 - L2 s2 - L3 s23)
    elbow = (L2 c1 c2, L2 s1 c2, L1 - L2 s2)      (end point of the second link)

with Table 1's link lengths L1 = 1.5, L2 = 0.8, L3 = 0.5 m. Joints q [rad] have shape (3,) or
(..., 3); positions are (..., 3) [m], Jacobians (..., 3, 3) [m/rad]. Also the paper's "scan"
trajectory through the singularities (docs/theory.md).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

L1, L2, L3 = 1.5, 0.8, 0.5
#: sigma_max^2 of the tool Jacobian, reached at q3 = 0: (L2 + L3)^2 + L3^2 [m^2].
TOOL_SIGMA_MAX_SQ = (L2 + L3) ** 2 + L3**2


class PaperArm:
    """Eqs. 2-3 written out by hand; same call signatures as a loaded ``Kinematics`` object."""

    n_joints = 3
    points = ("tool", "elbow")
    joint_names = ("q1", "q2", "q3")

    def __init__(self, L1: float = L1, L2: float = L2, L3: float = L3) -> None:  # noqa: N803
        self.L1, self.L2, self.L3 = L1, L2, L3

    def _q(self, q: ArrayLike) -> FloatArray:
        array = np.asarray(q, dtype=np.float64)
        if array.ndim == 0 or array.shape[-1] != 3:
            raise ValueError(f"q must have shape (3,) or (..., 3), got {array.shape}")
        return array

    def _check(self, point: str) -> None:
        if point not in self.points:
            raise ValueError(f"unknown point {point!r} (points: tool, elbow)")

    def position(
        self, q: ArrayLike, point: str = "tool", params: Mapping[str, float] | None = None
    ) -> FloatArray:
        """World position of ``point`` [m], shape (..., 3)."""
        self._check(point)
        q = self._q(q)
        q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
        c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
        if point == "elbow":
            return np.stack([self.L2 * c1 * c2, self.L2 * s1 * c2, self.L1 - self.L2 * s2], -1)
        c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
        r = self.L2 * c2 + self.L3 * c23
        return np.stack([c1 * r, s1 * r, self.L1 - self.L2 * s2 - self.L3 * s23], axis=-1)

    def jacobian(
        self, q: ArrayLike, point: str = "tool", params: Mapping[str, float] | None = None
    ) -> FloatArray:
        """d position / d q of ``point`` [m/rad], shape (..., 3, 3); eq. 3 for the tool."""
        self._check(point)
        q = self._q(q)
        q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
        c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
        L2, L3 = self.L2, self.L3  # noqa: N806
        jac = np.zeros(q.shape[:-1] + (3, 3))
        if point == "elbow":
            jac[..., 0, 0] = -L2 * c2 * s1
            jac[..., 0, 1] = -L2 * c1 * s2
            jac[..., 1, 0] = L2 * c1 * c2
            jac[..., 1, 1] = -L2 * s1 * s2
            jac[..., 2, 1] = -L2 * c2
            return jac
        c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
        # eq. 3, entry by entry
        jac[..., 0, 0] = -L3 * c23 * s1 - L2 * c2 * s1
        jac[..., 0, 1] = -L3 * c1 * s23 - L2 * c1 * s2
        jac[..., 0, 2] = -L3 * c1 * s23
        jac[..., 1, 0] = L3 * c1 * c23 + c1 * c2 * L2
        jac[..., 1, 1] = -L3 * s1 * s23 - s1 * s2 * L2
        jac[..., 1, 2] = -L3 * s1 * s23
        jac[..., 2, 1] = -L3 * c23 - L2 * c2
        jac[..., 2, 2] = -L3 * c23
        return jac


def eq2_printed_z(q: ArrayLike, L1: float = L1, L2: float = L2) -> FloatArray:  # noqa: N803
    """The z row of eq. 2 exactly as printed, ``-s22 L2 - s2 L2 + L1`` (s22 read as sin(q2 + q2)):
    the misprint, kept to show that it is inconsistent with eq. 3."""
    q2 = np.asarray(q, dtype=np.float64)[..., 1]
    return -np.sin(q2 + q2) * L2 - np.sin(q2) * L2 + L1


def scan_joints(rate: float = 1000.0, duration: float = 10.0) -> tuple[FloatArray, FloatArray]:
    """The nominal "scan" of docs/theory.md: times t (N,) [s] and joints q (N, 3) [rad].

    q1 = 0.9 sin(2 pi 0.1 t), q2 = 0.3 + 0.4 sin(2 pi 0.15 t), q3 = 0.8 sin(2 pi 0.25 t), sampled at
    ``rate`` Hz from t = 0 to ``duration`` s inclusive. q3 crosses 0 at t = 0, 2, 4, ... s.
    """
    t = np.arange(round(rate * duration) + 1) / rate
    q = np.stack(
        [
            0.9 * np.sin(2 * np.pi * 0.1 * t),
            0.3 + 0.4 * np.sin(2 * np.pi * 0.15 * t),
            0.8 * np.sin(2 * np.pi * 0.25 * t),
        ],
        axis=-1,
    )
    return t, q


def finite_difference_jacobian(
    arm: PaperArm, q: FloatArray, point: str, h: float = 1e-6
) -> FloatArray:
    """Central-difference Jacobian (3, 3) of ``arm.position`` at one q, for checking eq. 3."""
    columns = []
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = h
        columns.append((arm.position(q + dq, point) - arm.position(q - dq, point)) / (2 * h))
    return np.stack(columns, axis=-1)
