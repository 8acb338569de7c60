"""The last check before anything is printed: every number the generated code will contain is a
finite value of the target precision.

The loader already refuses a field that is not a finite real number at the parameters' defaults.
What it cannot see is what exact folding makes of several fields together (two joints with
``d: 1.0e+308`` give a constant 2e308 = inf in the tool's position) and what ``--precision float``
makes of a value (a default of ``1e39`` becomes ``1e+39f``, which is inf). A bare ``inf`` in the
generated code is a NameError in NumPy and a compile error in C, and an infinite constant makes
every output inf, so :func:`check_constants` refuses the arm with a SpecError (exit 2) naming the
field, or the generated function and the constant, instead.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable

import sympy

from fpik_codegen.codegen.functions import CseFunction
from fpik_codegen.codegen.gain_bound import solver_bounds
from fpik_codegen.errors import SpecError
from fpik_codegen.spec.arm import ArmSpec

#: Largest finite value per precision of the generated C (NumPy is always double).
LARGEST = {"double": sys.float_info.max, "float": 3.4028234663852886e38}


def _fits(value: float, precision: str) -> bool:
    return math.isfinite(value) and abs(value) <= LARGEST[precision]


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


def _constants(f: CseFunction) -> Iterable[sympy.Expr]:
    for _, expr in f.temporaries:
        yield from expr.atoms(sympy.Number)
    for out in f.outputs:
        for expr in out.entries:
            yield from sympy.sympify(expr).atoms(sympy.Number)


def check_constants(spec: ArmSpec, functions: Iterable[CseFunction], precision: str) -> None:
    """Raise SpecError unless every printed number is finite in ``precision`` (and in double)."""
    precisions = ("double",) if precision == "double" else ("double", precision)
    for path, value in _spec_values(spec):
        for wanted in precisions:
            if not _fits(value, wanted):
                raise SpecError(
                    path,
                    f"{value:g} does not fit a {wanted} (|x| <= {LARGEST[wanted]:.4g})"
                    + (
                        ", the precision of the generated C (--precision)"
                        if wanted != "double"
                        else ""
                    ),
                )
    bounds = solver_bounds(spec)
    for s in spec.solvers:
        bound = bounds.get(s.name)
        if bound is None:
            continue
        gain = s.resolved_a(bound.value)
        for wanted in precisions:
            if not (_fits(bound.value, wanted) and _fits(gain, wanted) and gain != 0.0):
                raise SpecError(
                    f"solvers.{s.name}",
                    f"the gain bound S = sigma_max(J)^2 over the joint box is {bound.value:g} "
                    f"and the certified A = -2/S is {gain:g}: not a usable {wanted} (the arm's "
                    "lengths are too large); scale them down",
                )
    for f in functions:
        for number in _constants(f):
            value = float(number) if number.is_finite else math.inf
            for wanted in precisions:
                if not _fits(value, wanted):
                    shown = f"{value:g}" if math.isfinite(value) else "beyond the double range"
                    raise SpecError(
                        "",
                        f"the generated function {f.name} needs the constant {shown} (exact "
                        f"sums and products of the arm's lengths and angles), which does not fit "
                        f"a {wanted} (|x| <= {LARGEST[wanted]:.4g}); scale the lengths down",
                    )
