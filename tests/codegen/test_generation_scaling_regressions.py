"""Generation time of long chains (issue class 8): the shortcuts that made it scale give exactly
what the plain computations they replace give.

* sign tidying weighs a negated temporary without building ``-expr`` (:func:`_negated_cost`) and
  a negated follower from its sign profile (``_negation_change(..., negate=True)``);
* sharing pairs keeps its counts incrementally (a heap of counts, the pairs a rewritten node lost
  and gained): its result equals the plain algorithm's (re-count every rewritten expression,
  scan every pair), kept here as the reference;
* the model derives the tool point once when it is the tool origin of the geometric Jacobian;
* a 16-joint chain without parallel joints stays exact;
* interning makes equal subexpressions one object, and the cut at large shared subexpressions
  bounds the trees sympy walks and keeps the values; a 32-joint chain with every twist pi/2
  (nested rotations sharing subexpressions everywhere) matches the independent DH product.

Generation times are measured by benchmarks/bench_generate.py and bench_hostile.py, not here.
"""

from __future__ import annotations

import functools
import itertools
import random
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import sympy
from support.dh_reference import RefArm, RefJoint, angular_velocity_jacobian, central_difference
from support.paths import EXAMPLES_DIR

import fpik_codegen
from fpik_codegen.codegen import dag
from fpik_codegen.codegen.cli import main
from fpik_codegen.codegen.dag import Interner, cut_shared
from fpik_codegen.codegen.functions import CseFunction, arm_functions
from fpik_codegen.codegen.model import build_model
from fpik_codegen.codegen.opcount import expression_cost
from fpik_codegen.codegen.tidy import (
    _negated_cost,
    _negation_change,
    share_pairs,
    sign_profile,
    tidy_signs,
)
from fpik_codegen.spec.loader import MAX_JOINTS, load_arm

SYMBOLS = sympy.symbols("a b c d e f g h")


pytestmark = [pytest.mark.slow]


def _random_term(rng: random.Random) -> sympy.Expr:
    factors = rng.sample(SYMBOLS, rng.randint(1, 3))
    coefficient = rng.choice([1, -1, 2, -3, sympy.Float(0.25), sympy.Float(-1.5)])
    term = coefficient * sympy.Mul(*factors)
    if rng.random() < 0.2:
        term *= sympy.cos(rng.choice(SYMBOLS))
    if rng.random() < 0.1:
        term *= rng.choice(SYMBOLS) + rng.choice(SYMBOLS)
    return term


def _random_expr(rng: random.Random) -> sympy.Expr:
    kind = rng.random()
    if kind < 0.6:
        return sympy.Add(*(_random_term(rng) for _ in range(rng.randint(2, 7))))
    if kind < 0.9:
        return _random_term(rng)
    return rng.choice([rng.choice(SYMBOLS), sympy.sin(rng.choice(SYMBOLS)), sympy.Float(-0.5)])


@pytest.mark.parametrize("seed", range(5))
def test_negated_cost_is_the_cost_of_the_negation(seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(300):
        expr = _random_expr(rng)
        assert _negated_cost(expr) == expression_cost(-expr) - expression_cost(expr), expr


@pytest.mark.parametrize("seed", range(5))
def test_negation_change_of_a_negated_follower_is_its_rebuilt_cost(seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(300):
        expr = _random_expr(rng)
        names = frozenset(rng.sample(SYMBOLS, rng.randint(1, 3)))
        rebuilt = expr.xreplace({s: -s for s in names})
        for negate, target in ((False, rebuilt), (True, -rebuilt)):
            change = _negation_change(sign_profile(expr), names, negate=negate)
            if change is not None:
                assert change == expression_cost(target) - expression_cost(expr), (expr, names)


# -- the plain pair sharing, as it was before the incremental counts --


def _reference_share_pairs(
    temporaries: list[tuple[sympy.Symbol, sympy.Expr]],
    results: list[sympy.Expr],
    fresh: Iterator[sympy.Symbol],
) -> tuple[list[tuple[sympy.Symbol, sympy.Expr]], list[sympy.Expr]]:
    order = list(range(len(temporaries)))
    exprs = {i: e for i, (_, e) in enumerate(temporaries)}
    names = {i: s for i, (s, _) in enumerate(temporaries)}
    for j, expr in enumerate(results):
        exprs[len(temporaries) + j] = expr
    result_ids = range(len(temporaries), len(temporaries) + len(results))
    pairs = {i: _reference_pairs(e) for i, e in exprs.items()}
    total: Counter[tuple[type, sympy.Expr, sympy.Expr]] = Counter()
    where: dict[tuple[type, sympy.Expr, sympy.Expr], set[int]] = {}
    for i, counted in pairs.items():
        total.update(counted)
        for key in counted:
            where.setdefault(key, set()).add(i)
    next_id = len(exprs)
    while total:
        best = max(total.values())
        if best < 2:
            break
        key = min(
            (k for k, c in total.items() if c == best),
            key=lambda k: (k[0] is sympy.Add, sympy.default_sort_key(sympy.Tuple(k[1], k[2]))),
        )
        symbol = next(fresh)
        users = where.pop(key)
        for i in users:
            old = pairs[i]
            exprs[i] = _reference_replace(exprs[i], key, symbol)
            new = _reference_pairs(exprs[i])
            total.subtract(old)
            total.update(new)
            for k in old:
                if k not in new and k in where:
                    where[k].discard(i)
            for k in new:
                where.setdefault(k, set()).add(i)
            pairs[i] = new
        total = +total
        func, a, b = key
        definition = func(a, b)
        exprs[next_id], names[next_id], pairs[next_id] = (
            definition,
            symbol,
            _reference_pairs(definition),
        )
        total.update(pairs[next_id])
        for k in pairs[next_id]:
            where.setdefault(k, set()).add(next_id)
        temporary_users = [position for position, i in enumerate(order) if i in users]
        order.insert(temporary_users[0] if temporary_users else len(order), next_id)
        next_id += 1
    return [(names[i], exprs[i]) for i in order], [exprs[i] for i in result_ids]


def _reference_pairs(expr: sympy.Expr) -> Counter[tuple[type, sympy.Expr, sympy.Expr]]:
    counted: Counter[tuple[type, sympy.Expr, sympy.Expr]] = Counter()
    for node in sympy.preorder_traversal(expr):
        if node.is_Mul or node.is_Add:
            ops = sorted((a for a in node.args if not a.is_Number), key=sympy.default_sort_key)
            for a, b in itertools.combinations(ops, 2):
                if node.is_Add and a.could_extract_minus_sign():
                    a, b = -a, -b
                counted[(node.func, a, b)] += 1
    return counted


def _reference_replace(
    expr: sympy.Expr, key: tuple[type, sympy.Expr, sympy.Expr], symbol: sympy.Symbol
) -> sympy.Expr:
    if expr.is_Atom:
        return expr
    func, a, b = key
    args = [_reference_replace(arg, key, symbol) for arg in expr.args]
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


@pytest.mark.parametrize("seed", range(12))
def test_share_pairs_equals_the_plain_algorithm(seed: int) -> None:
    rng = random.Random(seed)
    entries = [_random_expr(rng) for _ in range(rng.randint(4, 14))]
    found, reduced = sympy.cse(entries, symbols=sympy.numbered_symbols("x"), order="none")
    got = share_pairs(list(found), list(reduced), sympy.numbered_symbols("y"))
    expected = _reference_share_pairs(list(found), list(reduced), sympy.numbered_symbols("y"))
    assert got == expected
    # and what it returns still computes the entries
    values = dict(got[0])
    for entry, result in zip(entries, got[1], strict=True):
        for symbol, value in reversed(list(values.items())):
            result = result.xreplace({symbol: value})
        for symbol, value in reversed(found):
            result = result.xreplace({symbol: value})
        assert sympy.expand(result - entry) == 0


@pytest.mark.parametrize("seed", range(6))
def test_tidy_signs_keeps_the_values(seed: int) -> None:
    """Aliases inlined lazily (several at once into a reader) and flips weighed without
    rebuilding: every result still equals the entry it computes."""
    rng = random.Random(seed)
    entries = [_random_expr(rng) for _ in range(rng.randint(4, 14))]
    found, reduced = sympy.cse(entries, symbols=sympy.numbered_symbols("x"), order="none")
    temporaries, results = tidy_signs(list(found), list(reduced))
    for entry, result in zip(entries, results, strict=True):
        for symbol, value in reversed(temporaries):
            result = result.xreplace({symbol: value})
        assert sympy.expand(result - entry) == 0


def test_tool_point_is_derived_once(tmp_path: Path) -> None:
    """A long chain's tool point (the tool origin) and the pose's translation are one derivation:
    the same expression objects, not equal trees built twice (sympy compares those node by
    node, which dominated generating chains without parallel joints)."""
    rows = [f"  - {{name: r{i}, type: revolute, d: 0.1, a: 0.2, alpha: {i}/7}}" for i in range(12)]
    text = "name: generic12\nconvention: standard\njoints:\n" + "\n".join(rows)
    text += "\npoints:\n  tool: {frame: tool}\n  middle: {frame: 6}\n"
    path = tmp_path / "generic12.yaml"
    path.write_text(text)
    model = build_model(load_arm(path))
    (_, position), _ = model.positions
    (_, jacobian), _ = model.jacobians
    assert all(position[k] is model.tool_pose[k, 3] for k in range(3))
    assert all(
        jacobian[r, c] is model.geometric_jacobian[r, c] for r in range(3) for c in range(12)
    )


def test_a_generic_sixteen_joint_chain_is_exact(tmp_path: Path) -> None:
    """Issue class 8's chain: no parallel joints (alpha_i = i/7 rad, d 0.1, a 0.2), a tool and a
    mid-chain point, the shape whose generation time exploded with its length (16 joints: 40 s
    before the scaling fixes, 8-12 s after; the times are measured by
    benchmarks/bench_generate.py, not here). The scaled-up CSE post-passes must keep it exact:
    positions against the independent DH product, to 1e-12 m, at random configurations."""
    n = 16
    rows = [f"  - {{name: r{i}, type: revolute, d: 0.1, a: 0.2, alpha: {i}/7}}" for i in range(n)]
    text = "name: generic16\nconvention: standard\njoints:\n" + "\n".join(rows)
    text += "\npoints:\n  tool: {frame: tool}\n  middle: {frame: 8}\n"
    path = tmp_path / "generic16.yaml"
    path.write_text(text)
    assert main([str(path), "-o", str(tmp_path / "out"), "-q"]) == 0
    kin = fpik_codegen.load(tmp_path / "out")
    reference = RefArm(
        "standard", [RefJoint("revolute", d=0.1, a=0.2, alpha=i / 7) for i in range(n)]
    )
    rng = np.random.default_rng(16)
    for q in rng.uniform(-np.pi, np.pi, (3, n)):
        assert np.max(np.abs(kin.position(q, "tool") - reference.point(q, "tool"))) < 1e-12
        assert np.max(np.abs(kin.position(q, "middle") - reference.point(q, 8))) < 1e-12


def _tree_size(expr: sympy.Expr, memo: dict[int, int] | None = None) -> int:
    """Nodes of ``expr`` as a tree (each repetition counted), found on the DAG."""
    memo = {} if memo is None else memo
    known = memo.get(id(expr))
    if known is None:
        known = memo[id(expr)] = 1 + sum(_tree_size(a, memo) for a in expr.args)
    return known


def _nested_rotations(depth: int) -> list[sympy.Expr]:
    """The entries of a product of ``depth`` rotations ``Rz(q_k) Rx(pi/2)``, as the derivation
    builds them: each column from the columns one joint below (a DAG of ~6 nodes per joint, a
    tree growing like the Fibonacci numbers)."""
    q = sympy.symbols(f"q0:{depth}")
    rows = [[sympy.Integer(int(i == j)) for j in range(3)] for i in range(3)]
    for angle in q:
        c, s = sympy.cos(angle), sympy.sin(angle)
        rows = [[c * r0 + s * r1, r2, s * r0 - c * r1] for r0, r1, r2 in rows]
    return [e for row in rows for e in row]


def test_interner_makes_equal_subtrees_one_object() -> None:
    """Equal trees built as distinct objects (as sympy does once its cache has evicted the
    first) become one object, equal to both."""
    a, b, c = sympy.symbols("a b c")
    first = sympy.Mul._from_args((c, sympy.Add._from_args((a, b))))
    second = sympy.Mul._from_args((c, sympy.Add._from_args((a, b))))
    assert first == second and first.args[1] is not second.args[1]
    interner = Interner()
    one, other = interner(first), interner(second)
    assert one is other and one == first
    assert interner(sympy.sin(sympy.Add._from_args((a, b)))).args[0] is one.args[1]


@pytest.mark.parametrize("bound", [4, 50, 1000])
def test_cut_shared_bounds_the_trees_and_keeps_the_values(bound: int) -> None:
    """Every expression left after the cut is a small tree, each definition reads only earlier
    ones, and substituting the definitions back gives the entries exactly."""
    entries = _nested_rotations(14)
    interner = Interner()
    interned = [interner(e) for e in entries]
    fresh = (sympy.Symbol(f"p{i}") for i in itertools.count())
    definitions, cut = cut_shared(interned, fresh, bound)
    assert definitions
    defined: set[sympy.Symbol] = set()
    for symbol, expr in definitions:
        assert expr.free_symbols & {s for s, _ in definitions} <= defined
        defined.add(symbol)
    # a cut tree: at most the bound per node it keeps, plus the node's own arguments
    memo: dict[int, int] = {}
    for expr in [e for _, e in definitions] + cut:
        assert _tree_size(expr, memo) <= 3 * bound + 10
    values = dict(definitions)
    for entry, expr in zip(entries, cut, strict=True):
        for symbol, value in reversed(list(values.items())):
            expr = expr.xreplace({symbol: value})
        assert expr == entry


def test_cut_shared_is_linear_on_an_exponential_tree() -> None:
    """64 nested rotations: a tree of ~10^13 nodes, a DAG of a few hundred; cut at once (a pass
    that walked the tree would not finish), into pieces whose trees are bounded."""
    entries = _nested_rotations(64)
    assert _tree_size(entries[0]) > 10**12
    interner = Interner()
    fresh = (sympy.Symbol(f"p{i}") for i in itertools.count())
    definitions, cut = cut_shared([interner(e) for e in entries], fresh, 100)
    memo: dict[int, int] = {}
    assert max(_tree_size(e, memo) for e in [e for _, e in definitions] + cut) < 400


def test_cut_shared_leaves_small_trees_alone() -> None:
    entries = _nested_rotations(6)
    interner = Interner()
    interned = [interner(e) for e in entries]
    definitions, cut = cut_shared(interned, iter(()), 10_000)
    assert definitions == [] and all(a is b for a, b in zip(cut, interned, strict=True))


def _evaluate(function: CseFunction, values: dict[sympy.Symbol, float]) -> list[float]:
    """The function's outputs, its temporaries computed in order (in doubles)."""
    known: dict[sympy.Symbol, sympy.Expr] = {s: sympy.Float(v) for s, v in values.items()}
    for symbol, expr in function.temporaries:
        known[symbol] = sympy.Float(float(expr.xreplace(known)))
    return [float(e.xreplace(known)) for out in function.outputs for e in out.entries]


@pytest.mark.parametrize("name", ["panda", "stanford_arm"])
def test_functions_of_an_arm_cut_everywhere_compute_the_derived_kinematics(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With a cut bound of 8 nodes (every shared subexpression of more becomes a temporary
    before CSE) the generated functions of a modified-DH arm and of one with a prismatic joint
    still compute the derivation's expressions, evaluated directly at random configurations."""
    monkeypatch.setattr(dag, "CUT_SIZE", 8)
    model = build_model(load_arm(EXAMPLES_DIR / f"{name}.yaml"))
    functions = {f.name: f for f in arm_functions(model)}
    expected: dict[str, list[sympy.Expr]] = {"pose": list(model.tool_pose)}
    expected["geometric_jacobian"] = list(model.geometric_jacobian)
    for (point, position), (_, jacobian) in zip(model.positions, model.jacobians, strict=True):
        expected[f"position_{point}"] = list(position)
        expected[f"position_jacobian_{point}"] = list(position) + list(jacobian)
    rng = np.random.default_rng(7)
    defaults = {sympy.Symbol(p.name): float(p.default) for p in model.spec.parameters}
    for q in rng.uniform(-1.5, 1.5, (1, len(model.q))):
        values = {**dict(zip(model.q, q, strict=True)), **defaults}
        exact = {s: sympy.Float(v, 30) for s, v in values.items()}
        for function_name, entries in expected.items():
            got = _evaluate(functions[function_name], values)
            want = [float(e.xreplace(exact).evalf(30)) for e in entries]
            assert np.allclose(got, want, rtol=0, atol=1e-12), function_name


def test_a_thirty_two_joint_chain_with_every_twist_pi_2_generates_exactly(
    tmp_path: Path,
) -> None:
    """The longest chain (MAX_JOINTS) with every twist pi/2, whose nested rotations share
    subexpressions everywhere (their trees grow exponentially: 2.8 * 10^8 nodes for the tool pose),
    generates (in about 8 s of CPU time, measured by benchmarks/bench_hostile.py), and its
    kinematics match the independent DH product: positions and the pose to 1e-12, the position
    Jacobians and the geometric Jacobian's angular rows to finite differences."""
    n = MAX_JOINTS
    rows = [f"  - {{name: r{i}, type: revolute, d: 0.1, a: 0.2, alpha: pi/2}}" for i in range(n)]
    text = "name: twist32\nconvention: standard\njoints:\n" + "\n".join(rows)
    text += "\npoints:\n  tool: {frame: tool}\n  middle: {frame: 16}\n"
    path = tmp_path / "twist32.yaml"
    path.write_text(text)
    assert main([str(path), "-o", str(tmp_path / "out"), "-q"]) == 0
    kin = fpik_codegen.load(tmp_path / "out")
    reference = RefArm(
        "standard", [RefJoint("revolute", d=0.1, a=0.2, alpha=np.pi / 2) for _ in range(n)]
    )
    rng = np.random.default_rng(32)
    for q in rng.uniform(-np.pi, np.pi, (2, n)):
        assert np.max(np.abs(kin.pose(q) - reference.tool_pose(q))) < 1e-12
        for point, frame in (("tool", "tool"), ("middle", 16)):
            position, jacobian = kin.position_jacobian(q, point)
            assert np.max(np.abs(position - reference.point(q, frame))) < 1e-12
            numeric = central_difference(functools.partial(reference.point, frame=frame), q)
            assert np.max(np.abs(jacobian - numeric)) < 1e-7
        geometric = kin.geometric_jacobian(q)
        assert np.max(np.abs(geometric[:3] - kin.jacobian(q, "tool"))) < 1e-12
        angular = angular_velocity_jacobian(reference.tool_pose, q)
        assert np.max(np.abs(geometric[3:] - angular)) < 1e-7
