"""Pose tasks: a frame's pose as three stacked points, and the pose errors of a result.

A ``pose: FRAME, length: L`` solver tracks the frame's origin o and the points o + L x and
o + L y (x, y: the frame's axes in the world), 9 rows. :func:`pose_target` turns a target pose
(row-major 4 x 4, translation in m) into that stacked target, with the arithmetic of the generated
C ``<name>_<solver>_target``; :func:`pose_errors` reads the frame's pose back from the three
points (z = x cross y) and compares it with the target.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpik_codegen.solver.checks import finite_array

FloatArray = NDArray[np.float64]


def poses(value: ArrayLike, name: str) -> FloatArray:
    """A finite float64 array of 4 x 4 transforms (..., 4, 4), else ValueError naming it."""
    array = np.asarray(value)
    if array.ndim < 2 or array.shape[-2:] != (4, 4):
        raise ValueError(
            f"{name} must have shape (..., 4, 4) (homogeneous transforms), got {array.shape}"
        )
    return finite_array(array.reshape(-1, 4, 4), name, (None, 4, 4), "4 x 4 transforms").reshape(
        array.shape
    )


def pose_target(T: ArrayLike, length: float) -> FloatArray:  # noqa: N803
    """(..., 4, 4) poses -> (..., 9): origin, origin + L x-axis, origin + L y-axis [m]."""
    t = poses(T, "T")
    origin = t[..., :3, 3]
    return np.concatenate(
        [origin, origin + length * t[..., :3, 0], origin + length * t[..., :3, 1]], axis=-1
    )


def frame_rotation(x: FloatArray, length: float) -> FloatArray:
    """The frame's rotation (..., 3, 3) from stacked pose-task positions (..., 9)."""
    origin = x[..., 0:3]
    axis_x = (x[..., 3:6] - origin) / length
    axis_y = (x[..., 6:9] - origin) / length
    axis_z = np.cross(axis_x, axis_y)
    return np.stack([axis_x, axis_y, axis_z], axis=-1)


def rotation_angle(r_target: FloatArray, r: FloatArray) -> FloatArray:
    """Angle [rad] of R_target^T R, (..., 3, 3) each; accurate for small angles."""
    m = np.swapaxes(r_target, -1, -2) @ r
    vee = np.stack(
        [m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]],
        axis=-1,
    )
    trace = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    return np.asarray(np.arctan2(np.linalg.norm(vee, axis=-1), trace - 1.0))


def pose_errors(
    x: FloatArray,
    T: FloatArray,
    length: float,  # noqa: N803
) -> tuple[FloatArray, FloatArray]:
    """Position error of the frame origin [m] and orientation error [rad] of stacked pose-task
    positions x (..., 9) against target poses T (..., 4, 4)."""
    position = np.linalg.norm(x[..., 0:3] - T[..., :3, 3], axis=-1)
    orientation = rotation_angle(T[..., :3, :3], frame_rotation(x, length))
    return np.asarray(position), orientation
