"""An independent numeric DH product, written for the tests only.

It shares no code with the generator: plain numpy 4x4 products of the textbook link transforms,
URDF rpy for base and tool, and numbers given directly (not parsed from the arm file).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
#: point name -> (frame: a joint frame's index or "tool", offset in that frame)
Points = dict[str, tuple[int | str, tuple[float, ...]]]


def rx(a: float) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]], dtype=np.float64)


def ry(a: float) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]], dtype=np.float64)


def rz(a: float) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]], dtype=np.float64)


def tr(x: float, y: float, z: float) -> FloatArray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def xyz_rpy(xyz: Sequence[float], rpy: Sequence[float]) -> FloatArray:
    return tr(*xyz) @ rz(rpy[2]) @ ry(rpy[1]) @ rx(rpy[0])


@dataclass
class RefJoint:
    kind: str  # "revolute" | "prismatic"
    theta: float = 0.0
    d: float = 0.0
    a: float = 0.0
    alpha: float = 0.0
    offset: float = 0.0


@dataclass
class RefArm:
    convention: str  # "standard" | "modified"
    joints: list[RefJoint]
    base: FloatArray = field(default_factory=lambda: np.eye(4))
    tool: FloatArray = field(default_factory=lambda: np.eye(4))

    def frames(self, q: FloatArray) -> list[FloatArray]:
        """World transforms of frames 0..n."""
        out = [self.base]
        for j, qi in zip(self.joints, q, strict=True):
            theta = qi + j.offset if j.kind == "revolute" else j.theta
            d = j.d if j.kind == "revolute" else qi + j.offset
            if self.convention == "standard":
                link = rz(theta) @ tr(0, 0, d) @ tr(j.a, 0, 0) @ rx(j.alpha)
            else:
                link = rx(j.alpha) @ tr(j.a, 0, 0) @ rz(theta) @ tr(0, 0, d)
            out.append(out[-1] @ link)
        return out

    def tool_pose(self, q: FloatArray) -> FloatArray:
        return self.frames(q)[-1] @ self.tool

    def point(
        self, q: FloatArray, frame: int | str, offset: Sequence[float] = (0.0, 0.0, 0.0)
    ) -> FloatArray:
        t = self.tool_pose(q) if frame == "tool" else self.frames(q)[int(frame)]
        return (t @ np.array([*offset, 1.0], dtype=np.float64))[:3]


def central_difference(
    f: Callable[[FloatArray], FloatArray], q: ArrayLike, h: float = 1e-6
) -> FloatArray:
    """d f / d q by central differences; f maps (n,) to (m,)."""
    q = np.asarray(q, dtype=np.float64)
    columns = []
    for i in range(q.size):
        step = np.zeros_like(q)
        step[i] = h
        columns.append((f(q + step) - f(q - step)) / (2 * h))
    return np.stack(columns, axis=-1)


def angular_velocity_jacobian(
    pose: Callable[[FloatArray], FloatArray], q: ArrayLike, h: float = 1e-6
) -> FloatArray:
    """3 x n: column i is the world angular velocity for unit rate of joint i, from dR/dq R^T."""
    q = np.asarray(q, dtype=np.float64)
    r = pose(q)[:3, :3]
    columns = []
    for i in range(q.size):
        step = np.zeros_like(q)
        step[i] = h
        dr = (pose(q + step)[:3, :3] - pose(q - step)[:3, :3]) / (2 * h)
        w = dr @ r.T
        columns.append([w[2, 1], w[0, 2], w[1, 0]])
    return np.transpose(np.array(columns, dtype=np.float64))
