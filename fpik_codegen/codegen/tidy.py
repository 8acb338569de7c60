"""Passes over CSE'd straight-line code (temporaries, then results) that sympy's ``cse`` leaves
undone. Each pass is exact (it only regroups products and sums or moves signs) and deterministic
(choices are made in expression order or by sympy's sort key, never by hash order).

* :func:`share_pairs`: a pair of factors or terms used in two or more places gets a temporary.
* :func:`tidy_signs`: no stored negations (``x22 = -x21``), and each temporary stored with the sign
  that makes minus signs cheapest.
* :func:`angles_first`: joint angles, their sums and their sin/cos first.
"""

from __future__ import annotations

import functools
import heapq
import itertools
from collections import Counter
from collections.abc import Iterable, Iterator

import sympy

from fpik_codegen.codegen.opcount import TRIG, expression_cost, is_negative_term

Temporaries = list[tuple[sympy.Symbol, sympy.Expr]]
PairKey = tuple[type, sympy.Expr, sympy.Expr]


def share_pairs(
    temporaries: Temporaries, results: list[sympy.Expr], fresh: Iterator[sympy.Symbol]
) -> tuple[Temporaries, list[sympy.Expr]]:
    """Give a pair of factors of a product, or of terms of a sum, that occurs in two or more
    places a temporary of its own (the most frequent pair first, ties in sympy's sort order),
    defined just before its first use; repeat while a pair repeats. Each extraction saves an
    operation per extra occurrence.

    sympy's ``cse`` keeps ``x0*x1`` in both ``x0*x1 - k`` and a bare output ``x0*x1``, does not
    see ``x4*x9`` inside ``x4*x6*x9``, and misses a sum that occurs negated (``a + b`` and
    ``-a - b``, which sympy distributes); pairs of sums are matched up to sign here.

    The pairs that repeat wait in a heap by (count, sort order); an entry whose count is out of
    date is skipped when it comes up (its key was pushed again with the new count), so each
    extraction costs the pairs of the expressions it rewrites, not a scan of every pair.
    """
    order: list[int] = list(range(len(temporaries)))  # ids of the temporaries, in order
    exprs: dict[int, sympy.Expr] = {i: e for i, (_, e) in enumerate(temporaries)}
    names: dict[int, sympy.Symbol] = {i: s for i, (s, _) in enumerate(temporaries)}
    for j, expr in enumerate(results):
        exprs[len(temporaries) + j] = expr
    result_ids = range(len(temporaries), len(temporaries) + len(results))
    cache = _PairCache()
    pairs = {i: cache.pairs(e) for i, e in exprs.items()}
    total: Counter[PairKey] = Counter()
    where: dict[PairKey, set[int]] = {}
    for i, counted in pairs.items():
        total.update(counted)
        for key in counted:
            where.setdefault(key, set()).add(i)
    orders: dict[PairKey, tuple[bool, tuple[object, ...]]] = {}
    heap: list[tuple[int, tuple[bool, tuple[object, ...]], int, PairKey]] = []
    pushed = itertools.count()

    def push(keys: Iterable[PairKey]) -> None:
        for key in keys:
            count = total[key]
            if count >= 2:
                if key not in orders:
                    orders[key] = _key_order(key)
                heapq.heappush(heap, (-count, orders[key], next(pushed), key))

    push(list(total))
    next_id = len(exprs)
    while heap:
        count, _, _, key = heapq.heappop(heap)
        if total[key] != -count:
            continue  # out of date: the key is in the heap with its current count too
        symbol = next(fresh)
        users = where.pop(key)
        changed: dict[PairKey, None] = {}  # in the order met (deterministic), not hash order
        replacement = _Replacement(key, symbol)
        for i in sorted(users):
            exprs[i] = replacement.apply(exprs[i])
            delta: Counter[PairKey] = Counter()
            for old, new in replacement.changes:
                cache.change(old, new, delta)
            counted = pairs[i]
            for k, d in delta.items():
                if d == 0:
                    continue
                changed[k] = None
                total[k] += d
                now = counted.get(k, 0) + d
                if now > 0:
                    counted[k] = now
                    where.setdefault(k, set()).add(i)
                else:
                    del counted[k]
                    if k in where:
                        where[k].discard(i)
            if counted.get(key, 0) > 0:
                where.setdefault(key, set()).add(i)
        func, a, b = key
        definition = func(a, b)
        exprs[next_id], names[next_id] = definition, symbol
        pairs[next_id] = cache.pairs(definition)
        total.update(pairs[next_id])
        changed.update(dict.fromkeys(pairs[next_id]))
        for k in pairs[next_id]:
            where.setdefault(k, set()).add(next_id)
        for k in changed:
            if total[k] <= 0:
                del total[k]
        push(changed)
        temporary_users = [position for position, i in enumerate(order) if i in users]
        order.insert(temporary_users[0] if temporary_users else len(order), next_id)
        next_id += 1
    return [(names[i], exprs[i]) for i in order], [exprs[i] for i in result_ids]


def _key_order(key: PairKey) -> tuple[bool, tuple[object, ...]]:
    return key[0] is sympy.Add, sympy.default_sort_key(sympy.Tuple(key[1], key[2]))


def _operands(node: sympy.Expr) -> list[sympy.Expr]:
    """The non-numeric factors of a product or terms of a sum, in a fixed order."""
    return sorted((a for a in node.args if not a.is_Number), key=sympy.default_sort_key)


class _PairCache:
    """The pairs of products and sums, counted from their operands: each node's sorted operands
    (one object per distinct operand, so that equal keys compare by identity, not node by node),
    its own pairs, and the change of pairs when a rewrite turns a node into another (the pairs
    of the operands it lost and gained, not all pairs again: a long sum keeps most of them)."""

    def __init__(self) -> None:
        self._own: dict[sympy.Expr, tuple[PairKey, ...]] = {}
        self._operands: dict[sympy.Expr, list[sympy.Expr]] = {}
        self._canonical: dict[sympy.Expr, sympy.Expr] = {}
        self._flips: dict[sympy.Expr, bool] = {}
        self._negated: dict[sympy.Expr, sympy.Expr] = {}

    def pairs(self, expr: sympy.Expr) -> Counter[PairKey]:
        """The pairs of every product and sum in ``expr``, counted per occurrence."""
        counted: Counter[PairKey] = Counter()
        for node in sympy.preorder_traversal(expr):
            if node.is_Mul or node.is_Add:
                counted.update(self.own(node))
        return counted

    def operands(self, node: sympy.Expr) -> list[sympy.Expr]:
        value = self._operands.get(node)
        if value is None:
            value = [self._canonical.setdefault(a, a) for a in _operands(node)]
            self._operands[node] = value
        return value

    def own(self, node: sympy.Expr) -> tuple[PairKey, ...]:
        value = self._own.get(node)
        if value is None:
            ops = self.operands(node)
            pairs = itertools.combinations(range(len(ops)), 2)
            value = self._own[node] = tuple(self.key(node.func, ops, i, j) for i, j in pairs)
        return value

    def key(self, func: type, ops: list[sympy.Expr], i: int, j: int) -> PairKey:
        """The key of operands ``i < j`` of a product or sum; a pair of terms is keyed with its
        first term's sign removed (both negated then)."""
        a, b = ops[i], ops[j]
        if func is sympy.Mul:
            return (sympy.Mul, a, b)
        flips = self._flips.get(a)
        if flips is None:
            flips = self._flips[a] = a.could_extract_minus_sign()
        if flips:
            return (sympy.Add, self.negated(a), self.negated(b))
        return (sympy.Add, a, b)

    def negated(self, a: sympy.Expr) -> sympy.Expr:
        value = self._negated.get(a)
        if value is None:
            negative = -a
            value = self._negated[a] = self._canonical.setdefault(negative, negative)
        return value

    def change(self, old: sympy.Expr, new: sympy.Expr, delta: Counter[PairKey]) -> None:
        """Add to ``delta`` how the pairs change where the node ``old`` became ``new``."""
        kept = (old.is_Mul or old.is_Add) and (new.is_Mul or new.is_Add) and old.func is new.func
        if not kept:
            if old.is_Mul or old.is_Add:
                delta.subtract(self.own(old))
            if new.is_Mul or new.is_Add:
                delta.update(self.own(new))
            return
        before, after = self.operands(old), self.operands(new)
        for ops, other, sign in ((before, after, -1), (after, before, 1)):
            present = set(other)
            moved = [i for i, a in enumerate(ops) if a not in present]
            gone = set(moved)
            for i in moved:  # every pair with a moved operand, once
                for j in range(len(ops)):
                    if j != i and not (j in gone and j < i):
                        first, second = (i, j) if i < j else (j, i)
                        delta[self.key(old.func, ops, first, second)] += sign


class _Replacement:
    """Replace the pair ``key`` by ``symbol`` wherever a product (a sum) holds both operands (a
    sum: or both negated, then by ``-symbol``); :attr:`changes` lists each rebuilt node (old,
    new) of the last :meth:`apply`, per occurrence. Untouched subtrees stay the same objects."""

    def __init__(self, key: PairKey, symbol: sympy.Symbol) -> None:
        func, a, b = key
        self.func = func
        self.variants = [(a, b, symbol)]
        if func is sympy.Add:
            self.variants.append((-a, -b, -symbol))
        self.changes: list[tuple[sympy.Expr, sympy.Expr]] = []

    def apply(self, expr: sympy.Expr) -> sympy.Expr:
        self.changes = []
        return self._replace(expr)

    def _replace(self, expr: sympy.Expr) -> sympy.Expr:
        if expr.is_Atom:
            return expr
        args = [self._replace(arg) for arg in expr.args]
        same = all(new is old for new, old in zip(args, expr.args, strict=True))
        if expr.func is self.func:
            for x, y, replacement in self.variants:
                if x in args and y in args:
                    args.remove(x)
                    args.remove(y)
                    args.append(replacement)
                    same = False
                    break
        if same:
            return expr
        new = expr.func(*args)
        self.changes.append((expr, new))
        return new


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
    exprs = [state.expr(i) for i in range(len(state.exprs))]
    kept = [(s, exprs[i]) for i, s in enumerate(state.symbols) if s is not None]
    return kept, exprs[len(temporaries) :]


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
        #: inlined aliases not yet substituted into a reader: index -> symbol -> value
        self.pending: dict[int, dict[sympy.Symbol, sympy.Expr]] = {}
        for index, expr in enumerate(self.exprs):
            for symbol in self.free(expr):
                self.users.setdefault(symbol, set()).add(index)

    def expr(self, index: int) -> sympy.Expr:
        """Expression ``index`` as it stands, the aliases inlined so far substituted."""
        later = self.pending.pop(index, None)
        if later is not None:
            self.exprs[index] = self.exprs[index].xreplace(later)
        return self.exprs[index]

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
        symbol, expr = self.symbols[index], self.expr(index)
        assert symbol is not None
        uses = sorted(self.users.get(symbol, ()))
        if expr.is_Symbol or _is_negated_symbol(expr):  # an alias or a stored negation: inline
            for u in uses:  # applied when the reader is next read (several at once, mostly)
                later = self.pending.setdefault(u, {})
                for earlier, value in later.items():
                    if symbol in value.free_symbols:
                        later[earlier] = value.xreplace({symbol: expr})
                later[symbol] = expr
            (inner,) = expr.free_symbols
            self.users.setdefault(inner, set()).update(uses)
            self.users[inner].discard(index)
            self.symbols[index] = None
            return True
        if not flips or len(uses) > MOST_READERS:
            return False
        readers = [self.expr(u) for u in uses]
        if not (_extracts_minus(expr) or any(_negated_in(symbol, e) for e in readers)):
            return False  # nothing to gain: no minus sign on either side
        followers = [  # temporaries computed from this one: their signs can follow it
            u for u in uses if u < len(self.symbols) and self.symbols[u] is not None
        ]
        named = {self.symbols[u] for u in followers}
        followers = [u for u in followers if not (self.free(self.expr(u)) & named)]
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
        saved = -_negated_cost(self.expr(first))
        for i in rest:
            expr = self.expr(i)
            change = _negation_change(self.profile(expr), names, negate=True)
            if change is None:
                change = self.cost(-self.rewrite(expr, names)) - self.cost(expr)
            saved -= change
        touched = {u for s in names for u in self.users.get(s, ())} - set(group)
        for u in touched:
            expr = self.expr(u)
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
        change = {first: -self.expr(first)}
        for i in rest:
            change[i] = -self.rewrite(self.expr(i), names)
        touched = {u for s in names for u in self.users.get(s, ())} - set(group)
        for u in sorted(touched):
            change[u] = self.rewrite(self.expr(u), names)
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
#: is +-1 (outside a sum, its sign then costs a unary minus; so does that of a power or a call),
#: the symbols it is an odd product of, and the symbols sitting deeper in it (in a power, a
#: function, a sum).
Term = tuple[bool, bool, frozenset[sympy.Symbol], frozenset[sympy.Symbol]]
#: Whether the expression is a sum, its terms, all their deeper symbols, whether all terms are
#: negative.
Profile = tuple[bool, list[Term], frozenset[sympy.Symbol], bool]


def sign_profile(expr: sympy.Expr) -> Profile:
    """``expr`` as what its count of negations depends on: whether it is a sum, and its terms
    (a product or a symbol is a sum of one term, but not absorbed into one)."""

    def profile(is_sum: bool, terms: list[Term]) -> Profile:
        deep = frozenset().union(*(t[3] for t in terms))
        return is_sum, terms, deep, all(t[0] for t in terms)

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
        return profile(True, [term(t) for t in expr.args])
    if expr.is_Mul or expr.is_Symbol:
        return profile(False, [term(expr)])
    # anything else (a power, a call, a literal): a negation of it costs a unary minus, but a
    # literal carries its sign
    unit = not expr.is_Number
    return profile(False, [(False, unit, frozenset(), frozenset(expr.free_symbols))])


def _negation_change(
    profile: Profile, names: frozenset[sympy.Symbol], negate: bool = False
) -> int | None:
    """How many more negations :mod:`.opcount` counts in an expression (given by its
    :func:`sign_profile`) once the symbols ``names`` are replaced by their negatives (and, with
    ``negate``, the whole expression negated as well), found without rebuilding it (rebuilding
    is what makes weighing a sign slow). Then only signs change: a product's (so whether it
    costs a unary minus outside a sum), and whether all of a sum's terms are negative. None
    where a name sits deeper (a power's base, a function's argument, a sum inside a product):
    the caller rebuilds instead."""
    is_sum, terms, deep, all_negative = profile
    if deep & names:
        return None
    if is_sum:
        turned = all(
            negative ^ (len(odd & names) % 2 == 1) ^ negate for negative, _, odd, _ in terms
        )
        return int(turned) - int(all_negative)
    negative, unit, odd, _ = terms[0]
    turned = negative ^ (len(odd & names) % 2 == 1) ^ negate
    return int(turned and unit) - int(negative and unit)


def _negated_cost(expr: sympy.Expr) -> int:
    """How many more operations :func:`.opcount.expression_cost` counts for ``-expr`` than for
    ``expr``, without building ``-expr`` (sympy distributes the sign over a sum's terms, which is
    slow for long sums): a sum gains a negation if all its terms turn negative and loses one if
    all were negative; a product with coefficient -1 loses its unary minus, one without a
    coefficient gains one, any other coefficient just changes sign; a literal carries its sign;
    anything else (a symbol, a power, a call) gains a unary minus."""
    if expr.is_Number:
        return 0
    if expr.is_Add:
        negative = [is_negative_term(t) for t in expr.args]
        return int(not any(negative)) - int(all(negative))
    if expr.is_Mul:
        coeff, _ = expr.as_coeff_Mul()
        return -1 if coeff == -1 else 1 if coeff == 1 else 0
    return 1


@functools.lru_cache(maxsize=1 << 14)
def _extracts_minus(expr: sympy.Expr) -> bool:
    """``expr.could_extract_minus_sign()``, remembered: for a sum with as many negative terms as
    positive ones sympy builds ``-expr`` to decide, and the same sums are weighed in every sweep
    and every :func:`tidy_signs` of a function group."""
    return bool(expr.could_extract_minus_sign())


def _is_negated_symbol(expr: sympy.Expr) -> bool:
    return bool(
        expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1 and expr.args[1].is_Symbol
    )


def _negated_in(symbol: sympy.Symbol, expr: sympy.Expr) -> bool:
    """Whether ``symbol`` is a factor of a product with a negative coefficient in ``expr``."""
    return symbol in _negated_factors(expr)


@functools.lru_cache(maxsize=1 << 14)
def _negated_factors(expr: sympy.Expr) -> frozenset[sympy.Symbol]:
    """The symbols that are factors of a product with a negative coefficient in ``expr`` (one
    walk per expression, not one per symbol asked about)."""
    return frozenset(
        a
        for node in sympy.preorder_traversal(expr)
        if node.is_Mul and node.args[0].is_Number and node.args[0] < 0
        for a in node.args
        if a.is_Symbol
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
