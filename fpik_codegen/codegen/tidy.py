"""Passes over CSE'd straight-line code (temporaries, then results) that sympy's ``cse`` leaves
undone. Each pass is exact (it only regroups products and sums or moves signs) and deterministic
(choices are made in expression order or by sympy's sort key, never by hash order).

* :func:`share_pairs`: a pair of factors or terms used in two or more places gets a temporary.
* :func:`tidy_signs`: no stored negations (``x22 = -x21``), and each temporary stored with the sign
  that makes minus signs cheapest.
* :func:`angles_first`: joint angles, their sums and their sin/cos first.
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Iterator

import sympy

from fpik_codegen.codegen.opcount import TRIG, expression_cost

Temporaries = list[tuple[sympy.Symbol, sympy.Expr]]
PairKey = tuple[type, sympy.Expr, sympy.Expr]


def share_pairs(
    temporaries: Temporaries, results: list[sympy.Expr], fresh: Iterator[sympy.Symbol]
) -> tuple[Temporaries, list[sympy.Expr]]:
    """Give a pair of factors of a product, or of terms of a sum, that occurs in two or more
    places a temporary of its own (the most frequent pair first), defined just before its first
    use; repeat while a pair repeats. Each extraction saves an operation per extra occurrence.

    sympy's ``cse`` keeps ``x0*x1`` in both ``x0*x1 - k`` and a bare output ``x0*x1``, does not
    see ``x4*x9`` inside ``x4*x6*x9``, and misses a sum that occurs negated (``a + b`` and
    ``-a - b``, which sympy distributes); pairs of sums are matched up to sign here.
    """
    order: list[int] = list(range(len(temporaries)))  # ids of the temporaries, in order
    exprs: dict[int, sympy.Expr] = {i: e for i, (_, e) in enumerate(temporaries)}
    names: dict[int, sympy.Symbol] = {i: s for i, (s, _) in enumerate(temporaries)}
    for j, expr in enumerate(results):
        exprs[len(temporaries) + j] = expr
    result_ids = range(len(temporaries), len(temporaries) + len(results))
    pairs = {i: _pairs(e) for i, e in exprs.items()}
    total: Counter[PairKey] = Counter()
    where: dict[PairKey, set[int]] = {}
    for i, counted in pairs.items():
        total.update(counted)
        for key in counted:
            where.setdefault(key, set()).add(i)
    next_id = len(exprs)
    while total:
        best = max(total.values())
        if best < 2:
            break
        key = min((k for k, c in total.items() if c == best), key=_key_order)
        symbol = next(fresh)
        users = where.pop(key)
        for i in users:
            old = pairs[i]
            exprs[i] = _replace(exprs[i], key, symbol)
            new = _pairs(exprs[i])
            total.subtract(old)
            total.update(new)
            for k in old:
                if k not in new and k in where:
                    where[k].discard(i)
            for k in new:
                where.setdefault(k, set()).add(i)
            pairs[i] = new
        total = +total  # drop zero counts
        func, a, b = key
        definition = func(a, b)
        exprs[next_id], names[next_id], pairs[next_id] = definition, symbol, _pairs(definition)
        total.update(pairs[next_id])
        for k in pairs[next_id]:
            where.setdefault(k, set()).add(next_id)
        temporary_users = [position for position, i in enumerate(order) if i in users]
        order.insert(temporary_users[0] if temporary_users else len(order), next_id)
        next_id += 1
    return [(names[i], exprs[i]) for i in order], [exprs[i] for i in result_ids]


def _key_order(key: PairKey) -> tuple[bool, tuple[object, ...]]:
    return key[0] is sympy.Add, sympy.default_sort_key(sympy.Tuple(key[1], key[2]))


def _operands(node: sympy.Expr) -> list[sympy.Expr]:
    """The non-numeric factors of a product or terms of a sum, in a fixed order."""
    return sorted((a for a in node.args if not a.is_Number), key=sympy.default_sort_key)


def _pairs(expr: sympy.Expr) -> Counter[PairKey]:
    counted: Counter[PairKey] = Counter()
    for node in sympy.preorder_traversal(expr):
        if node.is_Mul:
            for a, b in itertools.combinations(_operands(node), 2):
                counted[(sympy.Mul, a, b)] += 1
        elif node.is_Add:
            for a, b in itertools.combinations(_operands(node), 2):
                if a.could_extract_minus_sign():
                    a, b = -a, -b
                counted[(sympy.Add, a, b)] += 1
    return counted


def _replace(expr: sympy.Expr, key: PairKey, symbol: sympy.Symbol) -> sympy.Expr:
    """``expr`` with the pair ``key`` replaced by ``symbol`` wherever a product (a sum) holds both
    operands (a sum: or both negated, then by ``-symbol``)."""
    if expr.is_Atom:
        return expr
    func, a, b = key
    args = [_replace(arg, key, symbol) for arg in expr.args]
    if expr.func is func:
        for x, y, sign in ((a, b, 1), (-a, -b, -1)):
            if x in args and y in args:
                args.remove(x)
                args.remove(y)
                args.append(sign * symbol)
                break
            if func is sympy.Mul:
                break
    return expr.func(*args)


#: Sweeps of :func:`tidy_signs` at most (a second one finds what the first one's flips enabled).
PASSES = 2
#: A temporary read by more expressions than this keeps its sign: weighing a flip rewrites every
#: reader, and such temporaries (the sin/cos of an angle) rarely gain from one.
MOST_READERS = 12


def tidy_signs(
    temporaries: Temporaries, results: list[sympy.Expr], flips: bool = True
) -> tuple[Temporaries, list[sympy.Expr]]:
    """Choose the sign of each temporary so that minus signs cost least.

    sympy merges a minus sign into whatever it multiplies, so CSE hands back temporaries such as
    ``x15 = -x14`` (a negation stored, then multiplied: ``x0*x15``) or ``x12 = -d3 - x11`` used as
    ``x9*x12``. In temporary order, a temporary that only renames or negates a symbol is inlined
    (``-x0*x14``, which a sum absorbs as a subtraction; the C compiler shares repeated ``-x14``),
    and any other one is stored negated (``-e``, its uses then read ``-x``), alone or together
    with temporaries computed from it, when that lowers the operation count of them and their
    uses, as :mod:`.opcount` counts them (``flips``; without it only the inlining).
    """
    state = _Signs(temporaries, results)
    for _ in range(PASSES):
        changed = False
        for index in range(len(temporaries)):
            if state.symbols[index] is not None and state.tidy(index, flips):
                changed = True
        if not changed:
            break
    kept = [(s, state.exprs[i]) for i, s in enumerate(state.symbols) if s is not None]
    return kept, state.exprs[len(temporaries) :]


class _Signs:
    """The working state of :func:`tidy_signs`: expressions (temporaries, then results), which
    expressions read each symbol, and caches of costs, free symbols and rewritten readers."""

    def __init__(self, temporaries: Temporaries, results: list[sympy.Expr]) -> None:
        self.exprs: list[sympy.Expr] = [expr for _, expr in temporaries] + list(results)
        self.symbols: list[sympy.Symbol | None] = [symbol for symbol, _ in temporaries]
        self.users: dict[sympy.Symbol, set[int]] = {}
        self._costs: dict[sympy.Expr, int] = {}
        self._free: dict[sympy.Expr, frozenset[sympy.Symbol]] = {}
        self._profiles: dict[sympy.Expr, Profile] = {}
        self._flipped: dict[tuple[sympy.Expr, frozenset[sympy.Symbol]], sympy.Expr] = {}
        for index, expr in enumerate(self.exprs):
            for symbol in self.free(expr):
                self.users.setdefault(symbol, set()).add(index)

    def cost(self, expr: sympy.Expr) -> int:
        value = self._costs.get(expr)
        if value is None:
            value = self._costs[expr] = expression_cost(expr)
        return value

    def profile(self, expr: sympy.Expr) -> Profile:
        value = self._profiles.get(expr)
        if value is None:
            value = self._profiles[expr] = sign_profile(expr)
        return value

    def free(self, expr: sympy.Expr) -> frozenset[sympy.Symbol]:
        value = self._free.get(expr)
        if value is None:
            value = self._free[expr] = frozenset(expr.free_symbols)
        return value

    def tidy(self, index: int, flips: bool) -> bool:
        """One move on temporary ``index``; True if it changed anything."""
        symbol, expr = self.symbols[index], self.exprs[index]
        assert symbol is not None
        uses = sorted(self.users.get(symbol, ()))
        if expr.is_Symbol or _is_negated_symbol(expr):  # an alias or a stored negation: inline
            for u in uses:
                self.exprs[u] = self.exprs[u].xreplace({symbol: expr})
            (inner,) = expr.free_symbols
            self.users.setdefault(inner, set()).update(uses)
            self.users[inner].discard(index)
            self.symbols[index] = None
            return True
        if not flips or len(uses) > MOST_READERS:
            return False
        readers = [self.exprs[u] for u in uses]
        if not (expr.could_extract_minus_sign() or any(_negated_in(symbol, e) for e in readers)):
            return False  # nothing to gain: no minus sign on either side
        followers = [  # temporaries computed from this one: their signs can follow it
            u for u in uses if u < len(self.symbols) and self.symbols[u] is not None
        ]
        named = {self.symbols[u] for u in followers}
        followers = [u for u in followers if not (self.free(self.exprs[u]) & named)]
        groups = [[index]] + [[index, u] for u in followers]
        if len(followers) > 1:
            groups.append([index, *followers])
        best: tuple[int, list[int]] | None = None
        for group in groups:
            gain = self.gain(group)
            if gain > 0 and (best is None or gain > best[0]):
                best = (gain, group)
        if best is None:
            return False
        for i, e in self.flip(best[1]).items():
            self.exprs[i] = e
        return True

    def gain(self, group: list[int]) -> int:
        """Operations saved if the temporaries ``group`` are stored negated (see :meth:`flip`);
        the readers' change is counted without rebuilding them where :func:`_negation_change`
        can (only minus signs change there)."""
        first, *rest = group
        names = frozenset(s for i in group if (s := self.symbols[i]) is not None)
        saved = self.cost(self.exprs[first]) - self.cost(-self.exprs[first])
        for i in rest:
            expr = self.exprs[i]
            saved += self.cost(expr) - self.cost(-self.rewrite(expr, names))
        touched = {u for s in names for u in self.users.get(s, ())} - set(group)
        for u in touched:
            expr = self.exprs[u]
            change = _negation_change(self.profile(expr), names)
            if change is None:
                change = self.cost(self.rewrite(expr, names)) - self.cost(expr)
            saved -= change
        return saved

    def flip(self, group: list[int]) -> dict[int, sympy.Expr]:
        """The expressions that change if the temporaries ``group`` (the first, then temporaries
        that read only it of the group) are stored negated: index -> new expression."""
        first, *rest = group
        names = frozenset(s for i in group if (s := self.symbols[i]) is not None)
        change = {first: -self.exprs[first]}
        for i in rest:
            change[i] = -self.rewrite(self.exprs[i], names)
        touched = {u for s in names for u in self.users.get(s, ())} - set(group)
        for u in sorted(touched):
            change[u] = self.rewrite(self.exprs[u], names)
        return change

    def rewrite(self, expr: sympy.Expr, names: frozenset[sympy.Symbol]) -> sympy.Expr:
        """``expr`` with the symbols ``names`` negated (cached: most readers are weighed again,
        unchanged, in the next sweep)."""
        key = (expr, names & self.free(expr))
        value = self._flipped.get(key)
        if value is None:
            value = self._flipped[key] = expr.xreplace({s: -s for s in key[1]})
        return value


#: A term's signs, for :func:`_negation_change`: whether it is negative, whether its coefficient
#: is +-1, the symbols it is an odd product of, and the symbols sitting deeper in it (in a power,
#: a function, a sum).
Term = tuple[bool, bool, frozenset[sympy.Symbol], frozenset[sympy.Symbol]]
Profile = tuple[bool, list[Term]]


def sign_profile(expr: sympy.Expr) -> Profile:
    """``expr`` as what its count of negations depends on: whether it is a sum, and its terms
    (a product or a symbol is a sum of one term, but not absorbed into one)."""

    def term(node: sympy.Expr) -> Term:
        coeff, rest = node.as_coeff_Mul()
        odd: set[sympy.Symbol] = set()
        deep: set[sympy.Symbol] = set()
        for factor in sympy.Mul.make_args(rest):
            if factor.is_Symbol:
                odd ^= {factor}
            elif not factor.is_Number:
                deep |= factor.free_symbols
        return bool(coeff.is_negative), coeff in (1, -1), frozenset(odd), frozenset(deep)

    if expr.is_Add:
        return True, [term(t) for t in expr.args]
    if expr.is_Mul or expr.is_Symbol:
        return False, [term(expr)]
    return False, [(False, False, frozenset(), frozenset(expr.free_symbols))]


def _negation_change(profile: Profile, names: frozenset[sympy.Symbol]) -> int | None:
    """How many more negations :mod:`.opcount` counts in an expression (given by its
    :func:`sign_profile`) once the symbols ``names`` are replaced by their negatives, found
    without rebuilding it (rebuilding is what makes weighing a sign slow). Then only signs
    change: a product's (so whether it costs a unary minus outside a sum), and whether all of a
    sum's terms are negative. None where a name sits deeper (a power's base, a function's
    argument, a sum inside a product): the caller rebuilds instead."""
    is_sum, terms = profile
    turned = []
    for negative, _, odd, deep in terms:
        if deep & names:
            return None
        turned.append(negative != (len(odd & names) % 2 == 1))
    if is_sum:
        return int(all(turned)) - int(all(term[0] for term in terms))
    negative, unit, _, _ = terms[0]
    return int(turned[0] and unit) - int(negative and unit)


def _is_negated_symbol(expr: sympy.Expr) -> bool:
    return bool(
        expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1 and expr.args[1].is_Symbol
    )


def _negated_in(symbol: sympy.Symbol, expr: sympy.Expr) -> bool:
    """Whether ``symbol`` is a factor of a product with a negative coefficient in ``expr``."""
    return any(
        node.is_Mul and symbol in node.args and node.args[0].is_Number and node.args[0] < 0
        for node in sympy.preorder_traversal(expr)
    )


def angles_first(
    temporaries: Temporaries,
    results: list[sympy.Expr],
    joints: frozenset[sympy.Symbol],
    fresh: Iterator[sympy.Symbol],
) -> tuple[Temporaries, list[sympy.Expr], int]:
    """Move the angles (sums of joint values and constants, such as ``q2 + q3``) and their
    sin/cos/tan to the front, each call of them in a temporary of its own (``L3*cos(x0)`` becomes
    ``L3*x5``) and the sine and cosine of one angle adjacent (compilers fuse them into one
    ``sincos``); the rest keeps its order. Nothing else is live across the math calls then, so
    nothing is spilled. Returns the temporaries, the results and how many temporaries lead."""
    angles = set(joints)
    front = []
    for symbol, expr in temporaries:
        if expr.is_Add and expr.free_symbols <= angles:
            angles.add(symbol)
            front.append((symbol, expr))

    def is_call(expr: sympy.Expr) -> bool:
        return expr.func.__name__ in TRIG and len(expr.args) == 1 and expr.free_symbols <= angles

    calls = {expr: symbol for symbol, expr in temporaries if is_call(expr)}
    for expr in [e for _, e in temporaries] + results:
        for node in sympy.preorder_traversal(expr):
            if is_call(node) and node not in calls:
                calls[node] = next(fresh)
    own = set(calls.values())

    def lift(expr: sympy.Expr) -> sympy.Expr:
        return expr.xreplace(calls) if expr.free_symbols & angles else expr

    trig = [(symbol, call) for call, symbol in calls.items()]
    first: dict[sympy.Expr, int] = {}
    for index, (_, expr) in enumerate(trig):
        first.setdefault(expr.args[0], index)
    trig.sort(key=lambda item: (first[item[1].args[0]], item[1].func.__name__))
    moved = {symbol for symbol, _ in front} | own
    rest = [(s, lift(e)) for s, e in temporaries if s not in moved]
    return front + trig + rest, [lift(e) for e in results], len(front) + len(trig)
