"""Opt-in snapping of a URDF chain's constant angles to multiples of pi/2.

URDF exporters write right angles as decimals (``rpy="1.5708 0 -1.5708"``). The reader keeps
every number exactly as written (:mod:`.urdf`), so ``cos(1.5708)`` is ``-3.7e-6``, not 0, and the
generated code carries every such small term. :func:`snap_chain` replaces each angle of the
chain's constant transforms that lies within ``tolerance`` [rad] of a multiple of pi/2 by that
multiple (its sin and cos become exactly 0 or +-1) and reports what it changed: the largest angle
change and the largest deviation of the chain's frames it introduces, measured on sampled joint
configurations inside the limits (``fpik-gen ROBOT.urdf --snap-angles TOL``).

The angles are the arguments of the sin/cos in the exact transforms (each ``<origin rpy>``
value), found in the chain's matrices, so the reader itself needs no option.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import sympy

from fpik_codegen.spec.arm import Joint, JointType
from fpik_codegen.spec.transforms import Matrix
from fpik_codegen.spec.urdf import UrdfChain

#: Sampled configurations for the deviation (plus q = 0), from a fixed seed.
SAMPLES = 512
_HALF_PI = sympy.pi / 2


@dataclass(frozen=True)
class SnapReport:
    """What :func:`snap_chain` changed."""

    tolerance: float  #: [rad]
    angles: int  #: distinct angles snapped
    largest_change: float  #: the largest |angle - k pi/2| snapped [rad]
    position_deviation: float  #: the largest frame-origin displacement over the samples [m]
    orientation_deviation: float  #: the largest frame rotation angle between the two [rad]

    def summary(self) -> str:
        if not self.angles:
            return f"snap: no angle within {self.tolerance:g} rad of a multiple of pi/2"
        return (
            f"snap: {self.angles} angle(s) within {self.tolerance:g} rad of a multiple of pi/2 "
            f"snapped (largest change {self.largest_change:.3g} rad); largest deviation of a "
            f"frame over {SAMPLES} configurations: {self.position_deviation:.3g} m, "
            f"{self.orientation_deviation:.3g} rad"
        )


def _matrices(chain: UrdfChain) -> list[Matrix]:
    out = [chain.tip_transform]
    for joint in chain.joints:
        out += [joint.before, joint.after]
    out += [transform for _, transform in chain.links.values()]
    return out


def snapped_angles(chain: UrdfChain, tolerance: float) -> dict[sympy.Expr, sympy.Expr]:
    """Each constant angle within ``tolerance`` of a multiple of pi/2 (and not already one)
    -> that multiple."""
    if not (math.isfinite(tolerance) and 0 <= tolerance < math.pi / 4):
        raise ValueError(f"the snapping tolerance must be in [0, pi/4) rad, got {tolerance!r}")
    found: dict[sympy.Expr, sympy.Expr] = {}
    for matrix in _matrices(chain):
        for call in matrix.atoms(sympy.sin, sympy.cos):
            angle = call.args[0]
            if not angle.is_Rational or angle in found:
                continue
            multiple = sympy.Integer(round(float(angle / _HALF_PI))) * _HALF_PI
            if abs(float(angle - multiple)) <= tolerance:
                found[angle] = multiple
    return found


def snap_chain(chain: UrdfChain, tolerance: float) -> tuple[UrdfChain, SnapReport]:
    """``chain`` with its angles within ``tolerance`` [rad] of a multiple of pi/2 snapped to it,
    and the report of what that changed."""
    angles = snapped_angles(chain, tolerance)
    replace: dict[sympy.Expr, sympy.Expr] = {}
    for angle, multiple in angles.items():
        replace[sympy.sin(angle)] = sympy.sin(multiple)
        replace[sympy.cos(angle)] = sympy.cos(multiple)

    def snap(matrix: Matrix) -> Matrix:
        return sympy.ImmutableMatrix(matrix.xreplace(replace)) if replace else matrix

    snapped = dataclasses.replace(
        chain,
        joints=tuple(
            dataclasses.replace(j, before=snap(j.before), after=snap(j.after)) for j in chain.joints
        ),
        tip_transform=snap(chain.tip_transform),
        links={link: (frame, snap(t)) for link, (frame, t) in chain.links.items()},
    )
    position, orientation = deviation(chain, snapped)
    largest = max((abs(float(a - m)) for a, m in angles.items()), default=0.0)
    return snapped, SnapReport(tolerance, len(angles), largest, position, orientation)


# -- the deviation, numerically ---------------------------------------------------------------


def _numeric(matrix: Matrix) -> npt.NDArray[np.float64]:
    return np.array(matrix.evalf(30).tolist(), dtype=np.float64)


def _motion(joint: Joint, value: float) -> npt.NDArray[np.float64]:
    axis = np.array([float(u) for u in joint.axis])
    out = np.eye(4)
    if joint.type is JointType.PRISMATIC:
        out[:3, 3] = axis * value
        return out
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    out[:3, :3] = np.eye(3) + math.sin(value) * k + (1 - math.cos(value)) * (k @ k)
    return out


def _frames(
    pieces: list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]],
    joints: tuple[Joint, ...],
    tip: npt.NDArray[np.float64],
    q: npt.NDArray[np.float64],
) -> list[npt.NDArray[np.float64]]:
    """Frames 1..n and the tip link in the base link's frame."""
    frames = []
    current = np.eye(4)
    for (before, after), joint, value in zip(pieces, joints, q, strict=True):
        current = current @ before @ _motion(joint, float(value)) @ after
        frames.append(current)
    frames.append(current @ tip)
    return frames


def _configurations(joints: tuple[Joint, ...]) -> npt.NDArray[np.float64]:
    rng = np.random.default_rng(0)
    lower = np.array([j.limits[0] if j.limits else -math.pi for j in joints])
    upper = np.array([j.limits[1] if j.limits else math.pi for j in joints])
    samples = rng.uniform(lower, upper, size=(SAMPLES, len(joints)))
    return np.vstack([np.zeros(len(joints)), samples])


def deviation(original: UrdfChain, snapped: UrdfChain) -> tuple[float, float]:
    """The largest displacement [m] and rotation [rad] between a frame (1..n, the tip link) of
    the two chains over the sampled configurations."""
    a = [(_numeric(j.before), _numeric(j.after)) for j in original.joints]
    b = [(_numeric(j.before), _numeric(j.after)) for j in snapped.joints]
    tip_a, tip_b = _numeric(original.tip_transform), _numeric(snapped.tip_transform)
    position = orientation = 0.0
    for q in _configurations(original.joints):
        for fa, fb in zip(
            _frames(a, original.joints, tip_a, q),
            _frames(b, snapped.joints, tip_b, q),
            strict=True,
        ):
            position = max(position, float(np.linalg.norm(fa[:3, 3] - fb[:3, 3])))
            orientation = max(orientation, _angle(fa[:3, :3].T @ fb[:3, :3]))
    return position, orientation


def _angle(rotation: npt.NDArray[np.float64]) -> float:
    """The rotation angle of ``rotation`` [rad], accurate for small angles too."""
    r = rotation
    sine = 0.5 * math.hypot(r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1])
    cosine = 0.5 * (float(np.trace(r)) - 1.0)
    return math.atan2(sine, cosine)
