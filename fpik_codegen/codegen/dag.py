"""Kinematic expressions as the DAGs they are: one object per distinct subexpression, and a cut
at the shared subexpressions whose trees grow too large.

The derivation nests: each entry of a chain's world rotation is a sum of products of the entries
of the rotation one joint below, and the positions and Jacobian columns are built from those.
As a DAG this is small and grows polynomially with the chain's length; as a tree, which is how
sympy walks an expression (equality, sort keys, ``cse``), it grows exponentially: with every
twist pi/2 the tool pose of 16 joints is a DAG of 395 distinct nodes and a tree of 127,000, that
of 32 joints a DAG of 827 and a tree of 2.8 * 10^8. Two things keep the work polynomial:

* :class:`Interner` makes equal subexpressions the same object, so that comparing two of them,
  or looking one up in a dict, stops at the identity check instead of walking both trees node by
  node (sympy rebuilds equal subexpressions as distinct objects, e.g. when its cache of 1,000
  entries has evicted the first);
* :func:`cut_shared` gives each shared subexpression whose tree exceeds :data:`CUT_SIZE` nodes a
  placeholder symbol and a definition of its own, so that no expression handed to sympy is a
  tree of more than about :data:`CUT_SIZE` nodes per node of the DAG. A shared subexpression is
  one that common-subexpression elimination would make a temporary anyway.

Both are exact (values and structure are kept) and deterministic (they follow argument order,
never hash order). Below the bound nothing is cut and the expressions are unchanged.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator, Sequence

import sympy
from sympy.core.basic import Basic
from sympy.core.operations import AssocOp

#: A shared subexpression whose tree (its nodes counted with repetition, the cut ones below it as
#: one node each) has more nodes than this is cut. Above the largest such tree of the example
#: arms' derivations (about 14,600 nodes, the forward pose translation of the iiwa7) and below
#: the sizes where sympy's tree walks dominate generation.
CUT_SIZE = 16_384


class Interner:
    """Maps an expression to the one representative of its structure: nodes are keyed by their
    class and the representatives of their arguments, so equal subtrees compare by identity.
    One interner per arm: its groups of functions share subexpressions."""

    def __init__(self) -> None:
        self._table: dict[object, sympy.Expr] = {}
        #: id -> (the expression, to keep its id alive; its representative)
        self._seen: dict[int, tuple[sympy.Expr, sympy.Expr]] = {}

    def __call__(self, expr: sympy.Expr) -> sympy.Expr:
        seen = self._seen.get(id(expr))
        if seen is not None:
            return seen[1]
        if expr.is_Atom:
            key: object = expr
            args: tuple[sympy.Expr, ...] = ()
        else:
            args = tuple(self(a) for a in expr.args)
            key = (expr.func, args)
        representative = self._table.get(key)
        if representative is None:
            representative = expr if expr.is_Atom else _rebuilt(expr, args)
            self._table[key] = representative
        self._seen[id(expr)] = (expr, representative)
        return representative


def _rebuilt(expr: sympy.Expr, args: tuple[sympy.Expr, ...]) -> sympy.Expr:
    """``expr`` over the equal arguments ``args``, in the same structure, built without sympy's
    constructors: they neither evaluate again nor consult sympy's cache, which would hand back
    an equal object over the old arguments."""
    if all(new is old for new, old in zip(args, expr.args, strict=True)):
        return expr
    if isinstance(expr, AssocOp):  # Add, Mul
        return expr.func._from_args(args, expr.is_commutative)
    if isinstance(expr, sympy.Pow):
        power = Basic.__new__(sympy.Pow, *args)
        power.is_commutative = expr.is_commutative
        return power
    if isinstance(expr, sympy.Function):  # sin, cos, atan2, ...: no state beyond the arguments
        return Basic.__new__(expr.func, *args)
    return expr.func(*args)


def cut_shared(
    exprs: Sequence[sympy.Expr], fresh: Iterator[sympy.Symbol], bound: int = CUT_SIZE
) -> tuple[list[tuple[sympy.Symbol, sympy.Expr]], list[sympy.Expr]]:
    """Cut the interned ``exprs`` at each shared non-atomic subexpression (one with two or more
    parents in the DAG, an entry of ``exprs`` counting as a parent) whose tree, cut below, has
    more than ``bound`` nodes. Returns the definitions of the placeholders (``fresh`` symbols),
    each reading only earlier ones, and ``exprs`` reading the placeholders; substituting the
    definitions back gives ``exprs``. Linear in the DAG's size."""
    parents: Counter[int] = Counter()
    nodes: list[sympy.Expr] = []  # post-order: arguments before the nodes that read them
    visited: set[int] = set()
    for root in exprs:
        parents[id(root)] += 1
        stack: list[tuple[sympy.Expr, bool]] = [(root, False)]
        while stack:
            node, expanded = stack.pop()
            if expanded:
                nodes.append(node)
                continue
            if id(node) in visited:
                continue
            visited.add(id(node))
            stack.append((node, True))
            for arg in reversed(node.args):
                parents[id(arg)] += 1
                stack.append((arg, False))
    size: dict[int, int] = {}
    cut: set[int] = set()
    for node in nodes:
        size[id(node)] = 1 + sum(1 if id(a) in cut else size[id(a)] for a in node.args)
        if not node.is_Atom and parents[id(node)] >= 2 and size[id(node)] > bound:
            cut.add(id(node))
    if not cut:
        return [], list(exprs)
    rebuilt: dict[int, sympy.Expr] = {}
    definitions: list[tuple[sympy.Symbol, sympy.Expr]] = []
    for node in nodes:
        args = [rebuilt[id(a)] for a in node.args]
        if all(new is old for new, old in zip(args, node.args, strict=True)):
            expr = node
        else:
            expr = node.func(*args)
        if id(node) in cut:
            symbol = next(fresh)
            definitions.append((symbol, expr))
            expr = symbol
        rebuilt[id(node)] = expr
    return definitions, [rebuilt[id(root)] for root in exprs]
