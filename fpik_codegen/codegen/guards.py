"""The last checks before anything is printed: every number the generated code contains, and
every number it computes, is a finite value of the target precision.

The loader already refuses a field that is not a finite real number at the parameters' defaults.
What it cannot see is what several fields do together and what ``--precision float`` makes of a
value: two joints with ``d: 1.0e+308`` give a folded constant 2e308 = inf (a bare ``inf`` in the
generated code is a NameError in NumPy and a compile error in C), two with ``a: 1.0e+308`` an
infinite position at q = 0, and a default of ``1e39`` becomes the float literal ``1e+39f``, which
is inf. So, in two steps of the pipeline:

- :func:`check_spec` and :func:`check_gain_bounds` (before the model is derived, so such files
  are refused at once): every number printed as written (parameter defaults, joint limits,
  solver settings, the solvers' gain bounds S and A = -2/S) fits the precision, and so does
  the arm's *reach*, the sum of the lengths of all its translations at the defaults (base,
  links, constant joint offsets of prismatic joints, tool, point offsets). Every position,
  pose entry and Jacobian entry of the arm is at most the reach in magnitude (rotations have
  entries <= 1; a prismatic joint's own value is run-time input), so none of them can
  overflow;
- :func:`check_constants` (after exact folding): every constant of the CSE'd functions fits;
- :func:`check_tasks` (part of :func:`check_spec`): no solver's task is fixed in the base
  (a pose of frame 0, points on frame 0: a zero Jacobian, nothing to solve).

A pose task's length L must also be resolvable in the precision: its axis points sit L from the
frame's origin, and the orientation part of the error is their difference, so L must be at least
``sqrt(eps) * max(1 m, reach)`` (:func:`shortest_pose_length`, 1.5e-8 m per metre of reach in
double, 3.5e-4 m in float); a shorter L (``1e-320``) would vanish in the sums and leave the
orientation unchecked.

Either raises a SpecError (exit 2) naming the field, or the function and the constant.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Mapping

import sympy

from fpik_codegen.codegen.functions import CseFunction
from fpik_codegen.codegen.gain_bound import GainBound
from fpik_codegen.errors import SpecError
from fpik_codegen.settings import Precision
from fpik_codegen.spec.arm import ArmSpec, JointType
from fpik_codegen.spec.transforms import Matrix

#: Largest finite value per precision of the generated C (NumPy is always double).
LARGEST = {Precision.DOUBLE: sys.float_info.max, Precision.FLOAT: 3.4028234663852886e38}
#: Machine epsilon per precision.
EPSILON = {Precision.DOUBLE: sys.float_info.epsilon, Precision.FLOAT: 2.0**-23}


def shortest_pose_length(precision: Precision, arm_reach: float) -> float:
    """The shortest pose length L [m] whose axis points stay apart from the origin by more than
    rounding, in ``precision``, for an arm of reach ``arm_reach``."""
    return math.sqrt(EPSILON[precision]) * max(1.0, arm_reach)


def _fits(value: float, precision: Precision) -> bool:
    return math.isfinite(value) and abs(value) <= LARGEST[precision]


def _precisions(precision: Precision) -> tuple[Precision, ...]:
    if precision is Precision.DOUBLE:
        return (Precision.DOUBLE,)
    return (Precision.DOUBLE, precision)


def _spec_values(spec: ArmSpec) -> Iterable[tuple[str, float]]:
    """(field path, value) of every number of the spec that is printed as it is."""
    for p in spec.parameters:
        yield f"parameters.{p.name}", p.default
    for i, joint in enumerate(spec.joints):
        for k, value in enumerate(joint.limits or ()):
            yield f"joints[{i}].limits[{k}]", value
    for s in spec.solvers:
        path = f"solvers.{s.name}"
        for i, weight in enumerate(s.weights or ()):
            yield f"{path}.weights[{i}]", weight
        for key in ("length", "A", "D"):
            setting = getattr(s, key, None)
            if isinstance(setting, (int, float)):
                yield f"{path}.{key}", float(setting)


def reach(spec: ArmSpec) -> float:
    """The sum of the lengths of every constant translation of the arm at the parameters'
    defaults [m] (inf if it overflows): a bound of every position the arm can reach."""
    defaults = {sympy.Symbol(p.name): sympy.Rational(repr(p.default)) for p in spec.parameters}

    def length(vector: Iterable[sympy.Expr]) -> float:
        total = 0.0
        for value in vector:
            try:
                total += abs(float(sympy.N(sympy.sympify(value).xreplace(defaults), 20)))
            except (TypeError, OverflowError):
                return math.inf
        return total

    def shift(t: Matrix) -> float:
        return length(t[i, 3] for i in range(3))

    total = shift(spec.base) + shift(spec.tool)
    for joint in spec.joints:
        total += shift(joint.before) + shift(joint.after)
        if joint.type is JointType.PRISMATIC:
            total += length([joint.offset])
    for point in spec.points:
        total += length(point.offset)
    return total


def check_spec(spec: ArmSpec, precision: Precision) -> None:
    """Refuse the arm unless its printed numbers and its reach fit ``precision`` (and double)."""
    check_tasks(spec)
    for path, value in _spec_values(spec):
        for wanted in _precisions(precision):
            if not _fits(value, wanted):
                extra = ", the precision of the generated C (--precision)"
                raise SpecError(
                    path,
                    f"{value:g} does not fit a {wanted.value} (|x| <= {LARGEST[wanted]:.4g})"
                    + (extra if wanted is not Precision.DOUBLE else ""),
                )
    total = reach(spec)
    for wanted in _precisions(precision):
        if not _fits(total, wanted):
            shown = f"{total:g} m" if math.isfinite(total) else "beyond the double range"
            raise SpecError(
                "joints",
                f"the arm's reach (the sum of its lengths and offsets at the defaults) is "
                f"{shown}: positions could overflow a {wanted.value} "
                f"(|x| <= {LARGEST[wanted]:.4g}); scale the lengths down",
            )
    for s in spec.solvers:
        if s.length is None:
            continue
        shortest = shortest_pose_length(precision, total)  # float's bound is the larger
        if not s.length >= shortest:
            raise SpecError(
                f"solvers.{s.name}.length",
                f"{s.length:g} m is too short for {precision.value} precision: the axis points "
                f"must be at least sqrt(eps) * max(1 m, reach) = {shortest:.3g} m from the "
                f"origin (reach {total:.3g} m), else the orientation is lost to rounding",
            )


def check_gain_bounds(
    spec: ArmSpec, bounds: Mapping[str, GainBound | None], precision: Precision
) -> None:
    """Refuse the arm unless every solver's gain bound S (``bounds``, by solver name) and the
    certified A = -2/S fit ``precision`` (after :func:`check_spec`)."""
    for s in spec.solvers:
        bound = bounds.get(s.name)
        if bound is None:
            continue
        gain = s.resolved_a(bound.value)
        for wanted in _precisions(precision):
            if not (_fits(bound.value, wanted) and _fits(gain, wanted) and gain != 0.0):
                raise SpecError(
                    f"solvers.{s.name}",
                    f"the gain bound S = sigma_max(J)^2 over the joint box is {bound.value:g} "
                    f"and the certified A = -2/S is {gain:g}: not a usable {wanted.value} (the "
                    "arm's lengths are too large); scale them down",
                )


def _constants(f: CseFunction) -> Iterable[sympy.Expr]:
    for _, expr in f.temporaries:
        yield from expr.atoms(sympy.Number)
    for out in f.outputs:
        for expr in out.entries:
            yield from sympy.sympify(expr).atoms(sympy.Number)


def check_constants(functions: Iterable[CseFunction], precision: Precision) -> None:
    """Refuse the arm unless every constant of the functions fits ``precision`` (and double)."""
    for f in functions:
        for number in _constants(f):
            value = float(number) if number.is_finite else math.inf
            for wanted in _precisions(precision):
                if not _fits(value, wanted):
                    shown = f"{value:g}" if math.isfinite(value) else "beyond the double range"
                    raise SpecError(
                        "",
                        f"the generated function {f.name} needs the constant {shown} (exact "
                        f"sums and products of the arm's lengths and angles), which does not fit "
                        f"a {wanted.value} (|x| <= {LARGEST[wanted]:.4g}); scale the lengths down",
                    )


def check_tasks(spec: ArmSpec) -> None:
    """Refuse a solver whose every task point is fixed in frame 0, the base (``pose: 0``): its
    Jacobian is zero everywhere, there is nothing to solve."""
    frames = {p.name: p.frame for p in spec.points}
    for s in spec.solvers:
        if all(frames.get(point) == 0 for point in s.points):
            raise SpecError(
                f"solvers.{s.name}",
                f"the task ({', '.join(s.points)}) is fixed in frame 0, the base: no joint moves "
                "it, there is nothing to solve; choose a frame or points the joints move",
            )
