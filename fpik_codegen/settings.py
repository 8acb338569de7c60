"""The solver vocabulary and the paper's defaults: one place for each, shared by the arm-file
reader, the emitters, the Python solver and the C tracker wrapper. Standard library only."""

from __future__ import annotations

from collections.abc import Mapping
from enum import Enum
from typing import TypeVar

#: Table 1 of the paper: the gain A of eq. 1 ...
PAPER_A = -1.0
#: ... and D of the paper's F(xi) = xi/2 + D (no effect on the iterates; docs/theory.md).
PAPER_D = 0.3
#: Iterations per target of ``track`` (and the ``max_iter`` of a generated solver's ``solve``).
DEFAULT_ITERATIONS = 10
#: Divergence limit, in units of the reference error e_ref (see fpik_codegen.solver.loop).
DIVERGENCE_RATIO = 100.0
#: Lower bound on e_ref [m], so that a start at the target does not make every rounding error
#: count as divergence.
DIVERGENCE_FLOOR = 1e-9
#: Default ``length`` [m] of a ``pose`` task: its points sit at L along the frame's x and y axes.
DEFAULT_POSE_LENGTH = 0.3
#: The certified default gain is ``A = CERTIFIED_GAIN_FACTOR / S`` (S bounds sigma_max(J_w)^2 over
#: the joint-limit box): -2/S critically damps the stiffest direction; the local bound is -4/S.
CERTIFIED_GAIN_FACTOR = -2.0
#: ``A_MAX = STABILITY_FACTOR / S``: every 0 < -A < 4/S is locally stable in the whole box.
STABILITY_FACTOR = 4.0

# -- the Gauss-Newton method (fpik_codegen.solver.newton) ----------------------------------------
#: Damping floor lambda_0 [m/rad] of a Gauss-Newton step: the step minimises
#: ||J_w dq + e_w||^2 + lambda^2 ||dq - dq_0||^2 with lambda^2 = lambda_0^2 + ||e_w||^2.
GN_DAMPING = 0.01
#: ... and mu of the error term: lambda^2 = lambda_0^2 + mu ||e_w||^2 [1/rad^2].
GN_ERROR_DAMPING = 1.0
#: Largest joint step of one Gauss-Newton iteration, ||dq|| [rad].
GN_MAX_STEP = 0.5
#: Weight of the joint-limit avoidance in the null space [rad per iteration at a limit, per rad
#: of zone]; the default of solvers whose task leaves a null space (more joints than task rank).
GN_LIMIT_AVOIDANCE = 0.01
#: The avoidance acts within this fraction of a joint's range of either limit ...
GN_ZONE_FRACTION = 0.2
#: ... clipped to [GN_ZONE_MIN, GN_ZONE_MAX] rad (m for prismatic joints).
GN_ZONE_MIN = 0.05
GN_ZONE_MAX = 0.5
#: Iterations per track step of a Gauss-Newton solver.
GN_ITERATIONS = 1
#: Iteration budget of one attempt of a cold ``solve`` (Gauss-Newton), and restarts after it.
GN_SOLVE_ITERATIONS = 50
GN_RESTARTS = 16
#: Restart seeds tried at once (one batch) by a cold solve.
RESTART_CHUNK = 4
#: Iteration budget of a cold ``solve`` of the fixed-point method when the solver sets none.
FP_SOLVE_ITERATIONS = 1000


class Precision(Enum):
    """Scalar type of the generated C (``fpik-gen --precision``) and of a C build's results."""

    DOUBLE = "double"
    FLOAT = "float"


_Member = TypeVar("_Member", bound=Enum)


def _member_of(kind: type[_Member], value: object, what: str, expected: str = "one of") -> _Member:
    """``value`` (a member of ``kind`` or its value) as that member; a ValueError naming
    ``what`` and the choices if it is neither."""
    if isinstance(value, kind):
        return value
    for member in kind:
        if value == member.value:
            return member
    names = ", ".join(repr(m.value) for m in kind)
    raise ValueError(f"unknown {what} {value!r}, expected {expected} {names}")


def precision_of(value: object) -> Precision:
    """``value`` (a Precision or its name) as a Precision; ValueError if unknown."""
    return _member_of(Precision, value, "precision")


class Method(Enum):
    """How an iteration computes its joint step.

    ``FIXED_POINT`` is eq. 1 of the paper (settings ``variant``, ``A``, ``D``). ``GAUSS_NEWTON``
    takes one damped Gauss-Newton step per iteration, solved without forming or inverting a
    matrix by conjugate-gradient steps that use products with J and J^T only (settings
    ``damping``, ``max_step``, ``cg_steps``, ``limit_avoidance``).
    """

    FIXED_POINT = "fixed_point"
    GAUSS_NEWTON = "gauss_newton"


def method_of(value: object) -> Method:
    """``value`` (a Method or its name) as a Method; ValueError if unknown."""
    return _member_of(Method, value, "method")


class SolverVariant(Enum):
    """The step rule. ``PLAIN`` and ``TRANSPOSED`` are eq. 1; the others are baselines."""

    PLAIN = "plain"
    TRANSPOSED = "transposed"
    PSEUDOINVERSE = "pseudoinverse"
    DLS = "dls"

    @property
    def is_fixed_point(self) -> bool:
        """True for the eq. 1 variants, which use A and F (the only ones an arm file may name)."""
        return self in (SolverVariant.PLAIN, SolverVariant.TRANSPOSED)

    @property
    def needs_jacobian(self) -> bool:
        return self is not SolverVariant.PLAIN


class Predictor(Enum):
    """Warm start of track step k: NONE from q[k-1]; LINEAR from 2 q[k-1] - q[k-2] (k >= 2)."""

    NONE = "none"
    LINEAR = "linear"


class Limits(Enum):
    """Joint limits in the iteration: CLAMP projects every iterate (and a predicted start) onto
    the limit box, ``q <- clip(q + dq, lower, upper)``; IGNORE iterates without limits."""

    CLAMP = "clamp"
    IGNORE = "ignore"


class Task(Enum):
    """What a generated solver tracks: stacked ``points``, or a frame's ``pose`` (its origin and
    the points at ``length`` along its x and y axes, 9 rows)."""

    POINTS = "points"
    POSE = "pose"


class GainSource(Enum):
    """Where a fixed-point solver's gain A comes from: the arm ``FILE``, the ``CERTIFIED``
    default -2/S, or (no bound: the plain variant) the ``PAPER``'s A."""

    FILE = "file"
    CERTIFIED = "certified"
    PAPER = "paper"


def predictor_of(value: object) -> Predictor:
    """``value`` (a Predictor, its name, or None for NONE) as a Predictor; ValueError if unknown."""
    if value is None:
        return Predictor.NONE
    return _member_of(Predictor, value, "predictor", "None or one of")


def limits_of(value: object) -> Limits:
    """``value`` (a Limits member or its name) as Limits; ValueError if unknown."""
    return _member_of(Limits, value, "limits mode")


def check_method_settings(
    method: Method, fixed_point: Mapping[str, object], gauss_newton: Mapping[str, object]
) -> None:
    """Settings of one method given to a solver of the other: ValueError naming them."""
    other, wrong = (
        (Method.GAUSS_NEWTON, gauss_newton)
        if method is Method.FIXED_POINT
        else (Method.FIXED_POINT, fixed_point)
    )
    given = [name for name, value in wrong.items() if value is not None]
    if given:
        raise ValueError(
            f"{', '.join(given)} {'is a setting' if len(given) == 1 else 'are settings'} of "
            f"method {other.value!r}, not of {method.value!r}"
        )
