"""Turned sin/cos for the C trackers: the task's kinematics from sin and cos values that the
tracker carries from one iterate to the next.

Within a tracking step the joints move by small amounts per iteration, so instead of calling
``sin``/``cos`` at every iterate (the longest stretch of an iteration's critical path), the
tracker turns the previous iterate's values by each angle's change ``d``::

    sin(a + d) = sin a + (sin a (cos d - 1) + cos a sin d)
    cos(a + d) = cos a + (cos a (cos d - 1) - sin a sin d)

with ``sin d`` and ``cos d - 1`` from their Taylor polynomials: to ``d**5`` and ``d**4`` for
``|d| < 2**-9`` (below 1e-19 there; a tracker's iterations are mostly this small, and the short
polynomials shorten the iteration's critical path), else to ``d**9`` and ``d**8`` (below 3e-19 for
``|d| < 1/16``). The correction in parentheses is of the order of d, so its rounding is d times
smaller than the last addition's, and a turned value is within about half an ulp of the exact
one. Larger changes, the start of every solve and every ``REFRESH``-th update of a trajectory's
sin/cos (counted across its track steps) evaluate ``sin``/``cos`` exactly, so at most
``REFRESH - 1`` turns accumulate. The linear predictor's jump to a new step's start is turned
like an iteration's change. ``<NAME>_FP_TURN_MAX`` (default 1/16) sets the largest change that
is turned; 0 evaluates ``sin``/``cos`` at every iterate, rounding for rounding like the
kinematics functions.

A hoisted temporary may also be a negated sine or cosine (CSE keeps ``-sin(q)`` as its own
temporary when several products share the sign): it reads its slot negated, ``-sc[k]``, so one
such temporary does not make the whole task evaluate its sin/cos at every iterate.

An angle is a joint value or one of the function's hoisted sums (``q2 + q3`` for parallel joints:
:func:`~fpik_codegen.codegen.tidy.angles_first`), linear in the joints with constant
coefficients, so its change is the same combination of the joints' changes. A function with a
``tan`` or an angle that is not such a combination gets no plan (the tracker then calls the
kinematics as it is).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import sympy

from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.functions import CseFunction
from fpik_codegen.codegen.printers import CPrinter
from fpik_codegen.codegen.wrap import comment_lines, signature, wrap_expression

#: The largest change of an angle that is turned rather than evaluated (a power of two).
TURN_MAX = 0.0625
#: Changes below this are turned with the short polynomials (a power of two).
TURN_SMALL = 2.0**-9
#: sin/cos are evaluated at every this-many-th update of a trajectory's values (counted across
#: its track steps), so at most this many minus one turns accumulate.
REFRESH = 64
#: Taylor coefficients of sin d / d and cos d in powers of d**2 (to d**9 and d**8).
SIN_TAYLOR = (1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0)
COS_TAYLOR = (1.0, -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0)
#: The short polynomials, for |d| < TURN_SMALL (to d**5 and d**4).
SMALL_SIN_TAYLOR = SIN_TAYLOR[:3]
SMALL_COS_TAYLOR = COS_TAYLOR[:3]


def turn_operations(
    sin_taylor: tuple[float, ...], cos_taylor: tuple[float, ...]
) -> tuple[int, int]:
    """(mul, add) of one turn with these polynomials: d**2, ``d + d**2 d (...)``,
    ``d**2 (...)`` and the rotation (4 mul, 4 add); without the change itself."""
    return 1 + len(sin_taylor) + (len(cos_taylor) - 1) + 4, (len(sin_taylor) - 1) + (
        len(cos_taylor) - 2
    ) + 4


@dataclass(frozen=True)
class TurnAngle:
    """One angle: how the function names it, and its coefficient per joint it reads."""

    argument: sympy.Symbol  #: a joint symbol or a hoisted sum's temporary
    coefficients: tuple[tuple[int, float], ...]  #: (joint index, d angle / d q_j), ascending


@dataclass(frozen=True)
class TurnPlan:
    """The angles of ``function`` and where each of its sin/cos temporaries reads its value:
    ``sc[2 i]`` is sin of angle i, ``sc[2 i + 1]`` its cosine."""

    function: CseFunction
    angles: tuple[TurnAngle, ...]
    slots: tuple[tuple[sympy.Symbol, int], ...]  #: sin/cos temporary -> index into sc
    sums: tuple[tuple[sympy.Symbol, sympy.Expr], ...]  #: the hoisted sums, in order
    negated: frozenset[sympy.Symbol] = frozenset()  #: slots holding -sin or -cos: read -sc[k]

    @property
    def size(self) -> int:
        """Length of the sc array."""
        return 2 * len(self.angles)


def turn_plan(function: CseFunction, joints: tuple[sympy.Symbol, ...]) -> TurnPlan | None:
    """The plan of ``function`` (whose joint symbols are ``joints``), or None without angles, with
    a ``tan``, or with an angle that is not a constant-coefficient combination of joints."""
    hoisted = function.temporaries[: function.hoisted]
    sums = tuple((s, e) for s, e in hoisted if e.is_Add)
    calls = [(s, _unsigned_call(e)) for s, e in hoisted if not e.is_Add]
    negated = frozenset(s for s, e in hoisted if not e.is_Add and _unsigned_call(e) != e)
    if not calls or any(e.func not in (sympy.sin, sympy.cos) for _, e in calls):
        return None
    expanded: dict[sympy.Symbol, sympy.Expr] = {q: q for q in joints}
    for symbol, expr in sums:
        expanded[symbol] = sympy.expand(expr.xreplace(expanded))
    arguments: list[sympy.Symbol] = []
    for _, call in calls:
        argument = call.args[0]
        if argument not in expanded:
            return None
        if argument not in arguments:
            arguments.append(argument)
    angles = []
    for argument in arguments:
        coefficients = _coefficients(expanded[argument], joints)
        if coefficients is None:
            return None
        angles.append(TurnAngle(argument, coefficients))
    slots = tuple(
        (symbol, 2 * arguments.index(call.args[0]) + (0 if call.func is sympy.sin else 1))
        for symbol, call in calls
    )
    return TurnPlan(function, tuple(angles), slots, sums, negated)


def _unsigned_call(expr: sympy.Expr) -> sympy.Expr:
    """``sin(a)`` for ``-sin(a)`` (likewise cos); any other expression as it is."""
    if expr.is_Mul and len(expr.args) == 2 and expr.args[0] == sympy.S.NegativeOne:
        inner = expr.args[1]
        if inner.func in (sympy.sin, sympy.cos):
            return inner
    return expr


def _coefficients(
    expr: sympy.Expr, joints: tuple[sympy.Symbol, ...]
) -> tuple[tuple[int, float], ...] | None:
    """d expr / d q_j for the joints ``expr`` reads, if ``expr`` is linear with constant
    coefficients; else None."""
    result = []
    for index, joint in enumerate(joints):
        if joint not in expr.free_symbols:
            continue
        derivative = sympy.diff(expr, joint)
        if not derivative.is_number:
            return None
        result.append((index, float(derivative)))
    if not result or not (expr.free_symbols <= set(joints)):
        return None
    constant = sympy.sympify(expr.xreplace({joint: sympy.S.Zero for joint in joints}))
    if not constant.is_number:
        return None
    return tuple(result)


def vector_symbols(
    temporaries: list[tuple[sympy.Symbol, sympy.Expr]], vectors: set[sympy.Symbol]
) -> set[sympy.Symbol]:
    """``vectors`` and every temporary that reads one (in order): the per-lane values of a
    function printed on vectors."""
    out = set(vectors)
    for symbol, expr in temporaries:
        if expr.free_symbols & out:
            out.add(symbol)
    return out


def _array_reads(text: str, names: dict[str, str]) -> str:
    """``text`` with every identifier in ``names`` replaced (whole words only)."""
    if not names:
        return text
    pattern = re.compile(r"\b(" + "|".join(re.escape(name) for name in names) + r")\b")
    return pattern.sub(lambda match: names[match.group(1)], text)


class TurnWriter:
    """The C of one tracker's turned kinematics: ``<prefix>_trig`` (exact sin/cos at q),
    ``<prefix>_turn`` (from the previous iterate's) and ``<prefix>_task`` (kinematics from sc)."""

    def __init__(
        self,
        plan: TurnPlan,
        printer: CPrinter,
        prefix: str,
        arm: str,
        macro: str,
        real: str,
        joint_names: tuple[str, ...],
    ) -> None:
        self.plan = plan
        self.printer = printer
        self.prefix = prefix
        self.arm = arm
        self.macro = macro
        self.real = real
        self.joint_names = joint_names
        self.n = len(joint_names)

    def sums(self, array: str, real: str | None = None) -> list[str]:
        """The hoisted sums the angles need, at ``array`` (the joints read from it), as the
        kinematics prints them, so an evaluated angle is the kinematics' angle bit for bit
        (declared as ``real``, the scalar type unless given)."""
        reads = {name: f"{array}[{j}]" for j, name in enumerate(self.joint_names)}
        needed = {angle.argument for angle in self.plan.angles}
        for symbol, expr in reversed(self.plan.sums):
            if symbol in needed:
                needed |= expr.free_symbols
        lines = []
        for symbol, expr in self.plan.sums:
            if symbol not in needed:
                continue
            rhs = _array_reads(self.printer.doprint(expr), reads)
            lines += wrap_expression(f"const {real or self.real} {symbol.name} =", rhs)
        return lines

    def argument(self, angle: TurnAngle, array: str) -> str:
        name = angle.argument.name
        return f"{array}[{self.joint_names.index(name)}]" if name in self.joint_names else name

    def trig(self) -> CFunctionText:
        size, fn = self.plan.size, self.printer.functions
        body = self.sums("q")
        for i, angle in enumerate(self.plan.angles):
            argument = self.argument(angle, "q")
            body += [
                f"sc[{2 * i}] = {fn['sin']}({argument});",
                f"sc[{2 * i + 1}] = {fn['cos']}({argument});",
            ]
        return CFunctionText(
            ("/* sin and cos of the task's angles at q (angle i: sc[2 i], sc[2 i + 1]). */",),
            tuple(
                signature(
                    [f"const {self.real} q[{self.n}]", f"{self.real} sc[{size}]"],
                    f"{self.macro}_FP_INLINE void {self.prefix}_trig",
                )
            ),
            tuple(body),
        )

    def change(self, angle: TurnAngle) -> str:
        terms = []
        for j, coefficient in angle.coefficients:
            change = f"q[{j}] - q0[{j}]" if len(angle.coefficients) == 1 else f"(q[{j}] - q0[{j}])"
            if coefficient == 1.0:
                terms.append(("+", change))
            elif coefficient == -1.0:
                terms.append(("-", change))
            else:
                sign = "-" if coefficient < 0 else "+"
                terms.append((sign, f"{self.printer.literal(abs(coefficient))} * {change}"))
        text = ("-" if terms[0][0] == "-" else "") + terms[0][1]
        return text + "".join(f" {sign} {term}" for sign, term in terms[1:])

    def turn(self) -> CFunctionText:
        size = self.plan.size
        body = self.sums("q")
        for i, angle in enumerate(self.plan.angles):
            body += wrap_expression(
                f"{self.arm}_fp_turn(sc0 + {2 * i}, {self.change(angle)},",
                f"{self.argument(angle, 'q')}, sc + {2 * i})",
            )
        return CFunctionText(
            (
                "/* sc at q from sc0 at q0: each angle's sin and cos turned by its change (see",
                f" * {self.arm}_fp_turn). */",
            ),
            tuple(
                signature(
                    [
                        f"const {self.real} q0[{self.n}]",
                        f"const {self.real} q[{self.n}]",
                        f"const {self.real} sc0[{size}]",
                        f"{self.real} sc[{size}]",
                    ],
                    f"{self.macro}_FP_INLINE void {self.prefix}_turn",
                )
            ),
            tuple(body),
        )

    def task(
        self,
        params: str | None,
        default: str,
        dim: int,
        jacobian: bool,
        vector: tuple[str, str, str] | None = None,
    ) -> CFunctionText:
        """The task's kinematics with its sin/cos read from ``sc``: the function's other
        temporaries and outputs exactly as the kinematics prints them. With ``vector`` =
        (vector type, splat function, function name): the same on vectors, one lane per
        trajectory (a value that reads no joint stays scalar, an output of such values is
        splat)."""
        f = self.plan.function
        real = self.real if vector is None else vector[0]
        slots = dict(self.plan.slots)
        rest = [(s, e) for s, e in f.temporaries if s not in slots]
        used: set[sympy.Symbol] = set()
        for out in f.outputs:
            for expr in out.entries:
                used |= expr.free_symbols
        for symbol, expr in reversed(rest):
            if symbol in used:
                used |= expr.free_symbols
        body = [
            f"const {real} {name} = q[{j}];"
            for j, name in enumerate(self.joint_names)
            if sympy.Symbol(name) in used
        ]
        unused = [] if body else ["(void)q;"]
        body += [
            f"const {real} {s.name} = {'-' if s in self.plan.negated else ''}sc[{slots[s]}];"
            for s, _ in f.temporaries
            if s in slots
        ]
        if params is not None:
            if f.parameters_used:
                body.append(f"const {params} *const params = (p != NULL) ? p : &{default};")
                scalar = self.real
                body += [f"const {scalar} {name} = params->{name};" for name in f.parameters_used]
            else:
                unused.append("(void)p;")
        lanes = {sympy.Symbol(name) for name in self.joint_names} | set(slots)
        lanes = vector_symbols(rest, lanes)
        for symbol, expr in rest:
            if symbol in used:
                kind = real if symbol in lanes else self.real
                body += wrap_expression(f"const {kind} {symbol.name} =", self.printer.doprint(expr))
        body += unused
        for out in f.outputs:
            for index, expr in enumerate(out.entries):
                text = self.printer.doprint(expr)
                if vector is not None and not (expr.free_symbols & lanes):
                    text = f"{vector[1]}({text})"
                body += wrap_expression(f"{out.name}[{index}] =", text)
        args = [f"const {real} q[{self.n}]", f"const {real} sc[{self.plan.size}]"]
        if params is not None:
            args.append(f"const {params} *p")
        args.append(f"{real} pos[{dim}]")
        if jacobian:
            args.append(f"{real} jac[{dim * self.n}]")
        what = f" and Jacobians (jac[{dim} x {self.n}] row-major)" if jacobian else ""
        return CFunctionText(
            tuple(
                comment_lines(
                    (
                        f"The task's stacked positions{what} with the sin and cos of its angles"
                        f" read from sc ({f.summary[0].lower()}{f.summary[1:].rstrip('.')}).",
                    )
                )
            ),
            tuple(
                signature(
                    args,
                    f"{self.macro}_FP_INLINE void "
                    + (f"{self.prefix}_task" if vector is None else vector[2]),
                )
            ),
            tuple(body),
        )


#: sc at a + d from sc0 at a, sd = sin d and cm1 = cos d - 1: the scalar and the vector turn
#: round alike because they are these same lines.
_ROTATION = (
    "sc[0] = sc0[0] + (sc0[0] * cm1 + sc0[1] * sd);",
    "sc[1] = sc0[1] + (sc0[1] * cm1 - sc0[0] * sd);",
)


def _horner(printer: CPrinter, coefficients: tuple[float, ...]) -> str:
    """``c0 + d2 * (c1 + d2 * (...))`` in the printer's literals."""
    lit = printer.literal
    text = lit(coefficients[-1])
    for c in reversed(coefficients[:-1]):
        inner = text if text == lit(coefficients[-1]) else f"({text})"
        text = f"{lit(c)} + d2 * {inner}"
    return text


def _sin_d(printer: CPrinter, sin_taylor: tuple[float, ...]) -> str:
    """sin d from its Taylor polynomial, given d and d2 = d * d."""
    return f"d + d2 * d * ({_horner(printer, sin_taylor[1:])})"


def _cos_d_minus_1(printer: CPrinter, cos_taylor: tuple[float, ...]) -> str:
    """cos d - 1 from its Taylor polynomial, given d2 = d * d."""
    return f"d2 * ({_horner(printer, cos_taylor[1:])})"


def vector_turn_helper(arm: str, macro: str, real: str, printer: CPrinter) -> CFunctionText:
    """``<arm>_fp_vturn``: ``<arm>_fp_turn`` lane by lane on vectors (both polynomials computed,
    each lane's tier selected); returns the lanes whose change is too large to turn."""
    vec, mask = f"{arm}_fp_vec", f"{arm}_fp_mask"
    small = printer.literal(TURN_SMALL)
    blend = f"{arm}_fp_blend"
    return CFunctionText(
        tuple(
            comment_lines(
                (
                    f"{arm}_fp_turn on every lane of d, with the same operations (|d| < c as d < c"
                    " and -d < c); returns the lanes whose |d| is TURN_MAX or more, whose sc is"
                    " to be evaluated.",
                )
            )
        ),
        tuple(
            signature(
                [f"const {vec} sc0[2]", f"{vec} d", f"{vec} sc[2]"],
                f"{macro}_FP_INLINE {mask} {arm}_fp_vturn",
            )
        ),
        (
            *wrap_expression(
                f"const {mask} turned =", f"(d < {macro}_FP_TURN_MAX) & (-d < {macro}_FP_TURN_MAX)"
            ),
            *wrap_expression(f"const {mask} small =", f"turned & (d < {small}) & (-d < {small})"),
            f"const {vec} d2 = d * d;",
            *wrap_expression(
                f"const {vec} sd = {blend}(small,",
                f"{_sin_d(printer, SMALL_SIN_TAYLOR)}, {_sin_d(printer, SIN_TAYLOR)})",
            ),
            *wrap_expression(
                f"const {vec} cm1 = {blend}(small,",
                f"{_cos_d_minus_1(printer, SMALL_COS_TAYLOR)},"
                f" {_cos_d_minus_1(printer, COS_TAYLOR)})",
            ),
            *_ROTATION,
            "return ~turned;",
        ),
    )


@dataclass(frozen=True)
class TurnHelper:
    """What ``templates/c/turn.c.jinja`` fills in for ``<arm>_fp_turn``: the arm's names, the
    precision's spellings and the lines wrapped to fit (the skeleton is static C)."""

    macro: str
    real: str
    comment: tuple[str, ...]
    signature: tuple[str, ...]
    fabs: str
    sin: str
    cos: str
    small: str  #: TURN_SMALL, the small polynomials' limit, as a literal
    small_tier: tuple[str, ...]  #: sin d and cos d - 1 for |d| < TURN_SMALL
    tier: tuple[str, ...]  #: ... for TURN_SMALL <= |d| < TURN_MAX
    rotation: tuple[str, ...]  #: sc from sc0, sd and cm1 (the vector turn's lines too)


def turn_helper(arm: str, macro: str, real: str, printer: CPrinter) -> TurnHelper:
    """``<arm>_fp_turn``: one angle's sin and cos at a + d from those at a."""

    def tier(sin_taylor: tuple[float, ...], cos_taylor: tuple[float, ...]) -> tuple[str, ...]:
        return (
            "    const " + real + " d2 = d * d;",
            *wrap_expression("    sd =", _sin_d(printer, sin_taylor)),
            *wrap_expression("    cm1 =", _cos_d_minus_1(printer, cos_taylor)),
        )

    comment = comment_lines(
        (
            "sin and cos at angle = a + d from sc0 = (sin a, cos a): turned by d if |d| <"
            f" {macro}_FP_TURN_MAX, with sin d and cos d - 1 from their Taylor"
            " polynomials (to d^5 and d^4 for |d| < 2^-9, error below 1e-19; else to d^9"
            " and d^8, error below 3e-19 for |d| < 1/16), else evaluated.",
        )
    )
    head = signature(
        [f"const {real} sc0[2]", f"{real} d", f"{real} angle", f"{real} sc[2]"],
        f"{macro}_FP_INLINE void {arm}_fp_turn",
    )
    return TurnHelper(
        macro=macro,
        real=real,
        comment=tuple(comment),
        signature=tuple(head),
        fabs=printer.function("fabs"),
        sin=printer.functions["sin"],
        cos=printer.functions["cos"],
        small=printer.literal(TURN_SMALL),
        small_tier=tier(SMALL_SIN_TAYLOR, SMALL_COS_TAYLOR),
        tier=tier(SIN_TAYLOR, COS_TAYLOR),
        rotation=_ROTATION,
    )
