"""The validated description of an arm: small frozen dataclasses, produced by :mod:`.loader`.

Lengths are in metres and angles in radians. Every numeric field is an exact sympy expression
over the arm's parameter symbols (see :mod:`.expr`); parameter defaults and joint limits are floats.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from enum import Enum

import sympy


class Convention(Enum):
    """DH convention of the joint table."""

    STANDARD = "standard"  #: distal DH: A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)
    MODIFIED = "modified"  #: proximal DH (Craig): A_i = Rx(alpha) Tx(a) Rz(theta) Tz(d)


class JointType(Enum):
    REVOLUTE = "revolute"  #: theta = q + offset
    PRISMATIC = "prismatic"  #: d = q + offset


class Variant(Enum):
    """Fixed-point solver variant (see the paper, eq. 1 and the x~ = J^T x suggestion)."""

    TRANSPOSED = "transposed"
    PLAIN = "plain"


TOOL_FRAME = "tool"


@dataclass(frozen=True)
class Parameter:
    name: str
    default: float


@dataclass(frozen=True)
class Transform:
    """A rigid transform: translate by ``xyz`` [m], rotate by Rz(yaw) Ry(pitch) Rx(roll) (URDF)."""

    xyz: tuple[sympy.Expr, sympy.Expr, sympy.Expr]
    rpy: tuple[sympy.Expr, sympy.Expr, sympy.Expr]

    @staticmethod
    def identity() -> Transform:
        zero = sympy.Integer(0)
        return Transform((zero, zero, zero), (zero, zero, zero))

    @property
    def is_identity(self) -> bool:
        return all(v == 0 for v in self.xyz + self.rpy)


@dataclass(frozen=True)
class Joint:
    """One row of the DH table.

    For a revolute joint ``theta = q + offset`` and ``d`` is a constant (``theta`` field is 0);
    for a prismatic joint ``d = q + offset`` and ``theta`` is a constant (``d`` field is 0).
    """

    name: str
    type: JointType
    theta: sympy.Expr
    d: sympy.Expr
    a: sympy.Expr
    alpha: sympy.Expr
    offset: sympy.Expr
    limits: tuple[float, float] | None


@dataclass(frozen=True)
class Point:
    """A task point: origin of ``frame`` (0..n or ``"tool"``) plus ``offset`` in that frame [m]."""

    name: str
    frame: int | str
    offset: tuple[sympy.Expr, sympy.Expr, sympy.Expr]


@dataclass(frozen=True)
class SolverSpec:
    """A fixed-point solver to compile: task points (stacked in order), variant, point weights."""

    name: str
    points: tuple[str, ...]
    variant: Variant
    weights: tuple[float, ...] | None

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (spec hash and manifest)."""
        return {
            "name": self.name,
            "points": list(self.points),
            "variant": self.variant.value,
            "weights": list(self.weights) if self.weights else None,
        }


@dataclass(frozen=True)
class ArmSpec:
    name: str
    convention: Convention
    parameters: tuple[Parameter, ...]
    base: Transform
    joints: tuple[Joint, ...]
    tool: Transform
    points: tuple[Point, ...]
    solvers: tuple[SolverSpec, ...]

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def point(self, name: str) -> Point:
        for point in self.points:
            if point.name == name:
                return point
        raise KeyError(name)

    def canonical(self) -> dict[str, object]:
        """A JSON-ready, order-stable description of everything that affects generated output."""

        def text(e: sympy.Expr) -> str:
            return sympy.srepr(e)

        def transform(t: Transform) -> dict[str, object]:
            return {"xyz": [text(v) for v in t.xyz], "rpy": [text(v) for v in t.rpy]}

        return {
            "name": self.name,
            "convention": self.convention.value,
            "parameters": [[p.name, p.default] for p in self.parameters],
            "base": transform(self.base),
            "joints": [
                {
                    "name": j.name,
                    "type": j.type.value,
                    "theta": text(j.theta),
                    "d": text(j.d),
                    "a": text(j.a),
                    "alpha": text(j.alpha),
                    "offset": text(j.offset),
                    "limits": list(j.limits) if j.limits else None,
                }
                for j in self.joints
            ],
            "tool": transform(self.tool),
            "points": [
                {"name": p.name, "frame": p.frame, "offset": [text(v) for v in p.offset]}
                for p in self.points
            ],
            "solvers": [s.as_dict() for s in self.solvers],
        }

    def sha256(self) -> str:
        blob = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()
