"""The validated description of an arm: small frozen dataclasses, produced by :mod:`.loader`.

Lengths are in metres and angles in radians. Every numeric field is an exact sympy expression
over the arm's parameter symbols (see :mod:`.expr`); parameter defaults and joint limits are floats.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from enum import Enum
from typing import cast

import sympy

from fpik_codegen.manifest_solver import FixedPointEntry, GaussNewtonEntry, SolverEntry
from fpik_codegen.settings import (
    CERTIFIED_GAIN_FACTOR,
    DEFAULT_ITERATIONS,
    GN_DAMPING,
    GN_LIMIT_AVOIDANCE,
    GN_MAX_STEP,
    PAPER_A,
    PAPER_D,
    STABILITY_FACTOR,
    GainSource,
    Limits,
    Method,
    Predictor,
    SolverVariant,
    Task,
)
from fpik_codegen.spec.transforms import Matrix, Vector3, is_identity


class Convention(Enum):
    """DH convention of a joint table (the DH reader's input; the chain model has none)."""

    STANDARD = "standard"  #: distal DH: A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)
    MODIFIED = "modified"  #: proximal DH (Craig): A_i = Rx(alpha) Tx(a) Rz(theta) Tz(d)


class JointType(Enum):
    REVOLUTE = "revolute"  #: rotation by q + offset about the axis
    PRISMATIC = "prismatic"  #: translation by q + offset along the axis


TOOL_FRAME = "tool"


@dataclass(frozen=True)
class Parameter:
    name: str
    default: float


@dataclass(frozen=True)
class Joint:
    """One movable joint of the chain: frame i-1 -> frame i is ``before * M(q) * after``.

    ``M`` is the rotation by ``q + offset`` about the unit ``axis`` (revolute) or the translation
    by ``q + offset`` along it (prismatic). ``before`` and ``after`` are exact constant transforms,
    at least one of them the identity, so the axis is fixed in frame i-1 (``after`` carries the
    link: standard DH) or in frame i (``before`` carries the link: modified DH, URDF).

    ``name`` is the joint's name as written (URDF names may hold any character); ``identifier``
    is the name of its variable in generated code.
    """

    name: str
    identifier: str
    type: JointType
    axis: Vector3
    before: Matrix
    after: Matrix
    offset: sympy.Expr
    limits: tuple[float, float] | None

    @property
    def axis_frame_is_parent(self) -> bool:
        """True if the axis is fixed in frame i-1 (``before`` is the identity)."""
        return is_identity(self.before)


@dataclass(frozen=True)
class Point:
    """A task point: origin of ``frame`` (0..n or ``"tool"``) plus ``offset`` in that frame [m]."""

    name: str
    frame: int | str
    offset: tuple[sympy.Expr, sympy.Expr, sympy.Expr]


@dataclass(frozen=True)
class SolverSpec:
    """A fixed-point solver to compile, as the arm file's ``solvers:`` section states it.

    ``points``: the task points, stacked in order (for a ``pose`` task: the frame's origin and the
    points at ``length`` along its x and y axes, which the reader adds to the arm's points).
    ``A`` is None when the file leaves it to the certified default ``-2 / S``
    (:mod:`fpik_codegen.codegen.gain_bound`); ``limits`` is already resolved (clamp by default
    when the arm has a finite limit).
    """

    name: str
    points: tuple[str, ...]
    variant: SolverVariant
    weights: tuple[float, ...] | None
    task: Task = Task.POINTS
    frame: int | str | None = None  #: pose tasks: the frame as written (tool, 0..n, a link)
    length: float | None = None  #: pose tasks: L [m]
    A: float | None = None  # noqa: N815 - the paper's name
    D: float = PAPER_D  # noqa: N815
    iterations: int = DEFAULT_ITERATIONS
    predictor: Predictor = Predictor.NONE
    limits: Limits = Limits.IGNORE
    method: Method = Method.FIXED_POINT
    damping: float = GN_DAMPING  #: Gauss-Newton: lambda_0 [m/rad]
    max_step: float = GN_MAX_STEP  #: Gauss-Newton: the largest ||dq|| of an iteration [rad]
    cg_steps: int | None = None  #: Gauss-Newton: CGLS steps (None: the number of joints)
    limit_avoidance: float = GN_LIMIT_AVOIDANCE  #: Gauss-Newton: beta of the avoidance

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form of what the file says (spec hash)."""
        newton: dict[str, object] = {}
        if self.method is Method.GAUSS_NEWTON:
            newton = {
                "damping": self.damping,
                "max_step": self.max_step,
                "cg_steps": self.cg_steps,
                "limit_avoidance": self.limit_avoidance,
            }
        return {
            "method": self.method.value,
            **newton,
            "name": self.name,
            "points": list(self.points),
            "variant": self.variant.value,
            "weights": list(self.weights) if self.weights else None,
            "task": self.task.value,
            "frame": self.frame,
            "length": self.length,
            "A": self.A,
            "D": self.D,
            "iterations": self.iterations,
            "predictor": self.predictor.value,
            "limits": self.limits.value,
        }

    def resolved_a(self, sigma2_bound: float | None) -> float:
        """The gain the solver uses: the file's A, else ``-2 / S``, else (no bound: plain
        variant) the paper's A."""
        if self.A is not None:
            return self.A
        if sigma2_bound is not None:
            return CERTIFIED_GAIN_FACTOR / sigma2_bound
        return PAPER_A

    def resolved_cg_steps(self, n_joints: int) -> int:
        """Gauss-Newton: the CGLS steps of an iteration (the file's, else the number of joints)."""
        return n_joints if self.cg_steps is None else self.cg_steps

    def manifest_entry(
        self, sigma2_bound: float | None, n_joints: int = 0, null_space: bool = False
    ) -> SolverEntry:
        """The manifest's record: the task and every resolved default (the gain's source:
        the ``file``, the ``certified`` -2/S or the ``paper``; a Gauss-Newton solver records its
        settings and whether its task leaves a null space instead of A and D)."""
        settings: FixedPointEntry | GaussNewtonEntry
        if self.method is Method.GAUSS_NEWTON:
            settings = GaussNewtonEntry(
                self.damping,
                self.max_step,
                self.resolved_cg_steps(n_joints),
                self.limit_avoidance,
                null_space,
            )
        else:
            source = (
                GainSource.FILE
                if self.A is not None
                else (GainSource.CERTIFIED if sigma2_bound else GainSource.PAPER)
            )
            settings = FixedPointEntry(
                self.resolved_a(sigma2_bound),
                source,
                self.D,
                sigma2_bound,
                STABILITY_FACTOR / sigma2_bound if sigma2_bound else None,
            )
        return SolverEntry(
            name=self.name,
            points=self.points,
            variant=self.variant,
            weights=self.weights,
            task=self.task,
            frame=self.frame,
            length=self.length,
            iterations=self.iterations,
            predictor=self.predictor,
            limits=self.limits,
            method_settings=settings,
        )


@dataclass(frozen=True)
class ArmSpec:
    """An arm as a chain: world -> ``base`` -> joints -> ``tool`` (all transforms exact, 4 x 4).

    ``source`` says which reader produced it ("dh standard", "dh modified", "urdf");
    ``frame_names`` names frames 0..n (URDF link names, or "0".."n" for a DH table).
    """

    name: str
    source: str
    parameters: tuple[Parameter, ...]
    base: Matrix
    joints: tuple[Joint, ...]
    tool: Matrix
    points: tuple[Point, ...]
    solvers: tuple[SolverSpec, ...]
    frame_names: tuple[str, ...] = ()

    @property
    def description(self) -> str:
        """How the chain was described: "standard DH", "modified DH" or "URDF"."""
        if self.source.startswith("dh "):
            return f"{self.source[3:]} DH"
        return self.source.upper()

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
            return cast(str, sympy.srepr(e))  # sympy ships no type information

        def transform(t: Matrix) -> list[str]:
            return [text(v) for v in t[:3, :]]

        return {
            "name": self.name,
            "source": self.source,
            "parameters": [[p.name, p.default] for p in self.parameters],
            "base": transform(self.base),
            "joints": [
                {
                    "name": j.name,
                    "identifier": j.identifier,
                    "type": j.type.value,
                    "axis": [text(v) for v in j.axis],
                    "before": transform(j.before),
                    "after": transform(j.after),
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
