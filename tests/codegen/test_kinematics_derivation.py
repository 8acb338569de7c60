"""The symbolic model's derivation (blocks of parallel joints with summed angles, base and tool
rotations folded, Jacobian columns tip to base or base to tip) against independent oracles, and
the operation counts it reaches.

Oracles: a plain numeric product of the chain's transforms written here with numpy (Rodrigues
for any axis; it shares nothing with the generator but the spec's constants), central finite
differences, and, for exactness beyond double precision, the chain's product and its sympy
derivative evaluated at 50 significant digits.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support.dh_reference import FloatArray, angular_velocity_jacobian, central_difference
from support.paths import EXAMPLE_NAMES, EXAMPLES_DIR

from fpik_codegen.codegen.model import SymbolicModel, build_model
from fpik_codegen.codegen.opcount import TRIG, operation_count
from fpik_codegen.codegen.pipeline import arm_context
from fpik_codegen.spec.arm import TOOL_FRAME, ArmSpec, Joint, JointType, Parameter, Point
from fpik_codegen.spec.loader import load_arm
from fpik_codegen.spec.transforms import IDENTITY, axis_rotation, translation, xyz_rpy

# -- the numeric oracle --


def _numeric(t: sympy.Matrix, values: dict[sympy.Symbol, float]) -> FloatArray:
    return np.array(sympy.Matrix(t).subs(values).evalf(), dtype=float)


def _rodrigues(axis: FloatArray, angle: float) -> FloatArray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    r = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
    out = np.eye(4)
    out[:3, :3] = r
    return out


class ChainOracle:
    """World transforms of the chain ``base, before_i M_i(q_i) after_i, tool`` in numpy."""

    def __init__(self, spec: ArmSpec) -> None:
        self.values = {sympy.Symbol(p.name): p.default for p in spec.parameters}
        self.base = _numeric(spec.base, self.values)
        self.tool = _numeric(spec.tool, self.values)
        self.joints = [
            (
                j.type,
                np.array([float(a) for a in j.axis]),
                float(sympy.sympify(j.offset).subs(self.values)),
                _numeric(j.before, self.values),
                _numeric(j.after, self.values),
            )
            for j in spec.joints
        ]
        self.points = {
            p.name: (
                p.frame,
                np.array([float(sympy.sympify(v).subs(self.values)) for v in p.offset]),
            )
            for p in spec.points
        }

    def frames(self, q: FloatArray) -> list[FloatArray]:
        out = [self.base]
        for (kind, axis, offset, before, after), qi in zip(self.joints, q, strict=True):
            if kind is JointType.REVOLUTE:
                motion = _rodrigues(axis, qi + offset)
            else:
                motion = np.eye(4)
                motion[:3, 3] = axis * (qi + offset)
            out.append(out[-1] @ before @ motion @ after)
        return out

    def pose(self, q: FloatArray) -> FloatArray:
        return self.frames(q)[-1] @ self.tool

    def point(self, q: FloatArray, name: str) -> FloatArray:
        frame, offset = self.points[name]
        t = self.pose(q) if frame == TOOL_FRAME else self.frames(q)[int(frame)]
        point: FloatArray = (t @ np.array([*offset, 1.0]))[:3]
        return point


def _compiled(
    model: SymbolicModel, expr: sympy.Matrix, flat: bool = False
) -> Callable[[FloatArray], FloatArray]:
    values = {sympy.Symbol(p.name): p.default for p in model.spec.parameters}
    matrix = sympy.Matrix(expr).subs(values)
    f = sympy.lambdify([model.q], matrix, "numpy")
    shape = (len(matrix),) if flat else matrix.shape
    return lambda q: np.array(f(q), dtype=float).reshape(shape)


def check_against_oracle(spec: ArmSpec, rng: np.random.Generator) -> SymbolicModel:
    """Every expression of the model against :class:`ChainOracle` at a few random q."""
    model = build_model(spec)
    oracle = ChainOracle(spec)
    positions = {name: _compiled(model, p, flat=True) for name, p in model.positions}
    jacobians = {name: _compiled(model, j) for name, j in model.jacobians}
    poses = [_compiled(model, model.tool_pose), _compiled(model, model.tool_pose_forward)]
    geometric = _compiled(model, model.geometric_jacobian)
    for q in rng.uniform(-np.pi, np.pi, size=(3, spec.n_joints)):
        for pose in poses:
            np.testing.assert_allclose(pose(q), oracle.pose(q), rtol=0, atol=1e-12)
        for name in positions:
            np.testing.assert_allclose(positions[name](q), oracle.point(q, name), atol=1e-12)
            numeric = central_difference(partial(oracle.point, name=name), q)
            np.testing.assert_allclose(jacobians[name](q), numeric, rtol=0, atol=1e-7)
        j = geometric(q)
        linear = central_difference(lambda x: oracle.pose(x)[:3, 3], q)
        np.testing.assert_allclose(j[:3], linear, rtol=0, atol=1e-7)
        np.testing.assert_allclose(j[3:], angular_velocity_jacobian(oracle.pose, q), atol=1e-7)
    return model


# -- random chains with runs of parallel joints --

AXES = [
    (0, 0, 1),
    (0, 0, -1),
    (0, 1, 0),
    (-1, 0, 0),
    (sympy.Rational(3, 5), sympy.Rational(4, 5), 0),
]
ANGLES = [0, sympy.pi / 2, -sympy.pi / 2, sympy.pi, sympy.Rational(3, 10)]
lengths = st.integers(-9, 9).map(lambda v: sympy.Rational(v, 10))


@st.composite
def chains(draw: st.DrawFn) -> ArmSpec:
    """Chains whose consecutive joints are often parallel or antiparallel: the link between them
    turns about the joint's own axis (any angle) or by pi about a perpendicular one; axes are
    also off the coordinate axes, links sit before (URDF) or after (DH) the motion, a parameter
    appears in the lengths, and base and tool rotate about the first and last axis or anyhow."""
    n = draw(st.integers(1, 6))
    length = sympy.Symbol("L")
    axis = draw(st.sampled_from(AXES))
    joints = []
    for i in range(n):
        kind = draw(st.sampled_from([JointType.REVOLUTE] * 4 + [JointType.PRISMATIC]))
        shift = translation(draw(lengths), draw(lengths) * length, draw(lengths))
        relation = draw(st.sampled_from(["same", "flip", "other"]))
        if relation == "same":
            turn = axis_rotation(axis, draw(st.sampled_from(ANGLES)))
        elif relation == "flip":  # by pi about an axis perpendicular to this one: antiparallel
            perpendicular = (axis[1], -axis[0], 0) if axis[2] == 0 else (1, 0, 0)
            norm = sympy.sqrt(sum(c * c for c in perpendicular))
            turn = axis_rotation(tuple(c / norm for c in perpendicular), sympy.pi)
        else:
            axis = draw(st.sampled_from(AXES))
            turn = xyz_rpy((0, 0, 0), tuple(draw(st.sampled_from(ANGLES)) for _ in range(3)))
        link = shift * turn
        before_link = draw(st.booleans())
        joints.append(
            Joint(
                name=f"j{i}",
                identifier=f"j{i}_",
                type=kind,
                axis=axis,
                before=sympy.ImmutableMatrix(link) if before_link else IDENTITY,
                after=IDENTITY if before_link else sympy.ImmutableMatrix(link),
                offset=draw(lengths),
                limits=None,
            )
        )
    first, last = joints[0].axis, joints[-1].axis
    base = draw(
        st.sampled_from(
            [IDENTITY, translation(0, 0, length) * axis_rotation(first, sympy.pi / 3)]
            + [xyz_rpy((0.1, 0, 0.2), (0.3, -0.2, 0.1))]
        )
    )
    tool = draw(
        st.sampled_from(
            [IDENTITY, axis_rotation(last, -sympy.pi / 4), xyz_rpy((0, 0, 0.1), (0.2, 0, 0))]
        )
    )
    frame = draw(st.integers(0, n))
    offset = (draw(lengths), draw(lengths), draw(lengths))
    return ArmSpec(
        name="chain",
        source="test",
        parameters=(Parameter("L", 0.7),),
        base=sympy.ImmutableMatrix(base),
        joints=tuple(joints),
        tool=sympy.ImmutableMatrix(tool),
        points=(Point("tool", TOOL_FRAME, (0, 0, 0)), Point("probe", frame, offset)),
        solvers=(),
    )


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spec=chains(), seed=st.integers(0, 2**32 - 1))
def test_random_chains_with_parallel_runs_match_the_numeric_product(
    spec: ArmSpec, seed: int
) -> None:
    check_against_oracle(spec, np.random.default_rng(seed))


@pytest.mark.slow
def test_the_random_chains_do_exercise_runs() -> None:
    """The strategy above reaches what it is meant to test: runs, parallel and antiparallel."""
    found: list[tuple[int, ...]] = []

    @settings(max_examples=60, deadline=None, database=None)
    @given(spec=chains())
    def collect(spec: ArmSpec) -> None:
        found.extend(tuple(m.sign for m in block.members) for block in build_model(spec).blocks)

    collect()
    runs = sum(1 for signs in found if len(signs) > 1)
    antiparallel = sum(1 for signs in found if -1 in signs)
    assert runs >= 5 and antiparallel >= 1, (runs, antiparallel)


# -- the example arms --


def _example(name: str) -> ArmSpec:
    return load_arm(EXAMPLES_DIR / f"{name}.yaml")


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_example_models_match_the_numeric_product(name: str) -> None:
    """Both pose derivations and every point of every example, through the same oracle."""
    check_against_oracle(_example(name), np.random.default_rng(len(name)))


@pytest.mark.parametrize(
    ("name", "blocks"),
    [
        ("paper_arm", [[0], [1, 2]]),
        ("ur5", [[0], [1, 2, 3], [4], [5]]),
        ("puma560", [[0], [1, 2], [3], [4], [5]]),
        ("panda", [[0], [1], [2], [3], [4], [5], [6]]),
        ("stanford_arm", [[0], [1], [2], [3], [4], [5]]),
    ],
)
def test_runs_of_parallel_joints(name: str, blocks: list[list[int]]) -> None:
    model = build_model(_example(name))
    assert [[m.joint for m in b.members] for b in model.blocks] == blocks


def _model_at_50_digits(
    spec: ArmSpec,
) -> tuple[SymbolicModel, sympy.Matrix, list[tuple[sympy.Matrix, sympy.Matrix]]]:
    """The model, and the plain chain product (pose; each point's position and its sympy
    derivative) it must equal exactly."""
    model = build_model(spec)
    q = model.q
    frames = [sympy.Matrix(spec.base)]
    for joint, qi in zip(spec.joints, q, strict=True):
        angle = qi + joint.offset
        motion = (
            axis_rotation(joint.axis, angle)
            if joint.type is JointType.REVOLUTE
            else translation(*(u * angle for u in joint.axis))
        )
        frames.append(frames[-1] * joint.before * motion * joint.after)
    pose = frames[-1] * spec.tool
    points = []
    for point in spec.points:
        t = pose if point.frame == TOOL_FRAME else frames[int(point.frame)]
        p = (t * sympy.Matrix([*point.offset, 1]))[:3, 0]
        points.append((p, p.jacobian(sympy.Matrix(q))))
    return model, pose, points


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_arm", "ur5", "puma560", "stanford_arm"])
def test_angle_sums_are_exact_to_50_digits(name: str) -> None:
    """The block derivation is the chain product exactly, not to double precision: at 50
    significant digits the difference is below 1e-40 (the Jacobians against sympy's
    differentiation of the product)."""
    spec = _example(name)
    model, pose, points = _model_at_50_digits(spec)
    values = {sympy.Symbol(p.name): sympy.Rational(str(p.default)) for p in spec.parameters}
    rng = np.random.default_rng(3)
    for _ in range(2):
        at = dict(values)
        for symbol, value in zip(model.q, rng.integers(-3000, 3000, len(model.q)), strict=True):
            at[symbol] = sympy.Rational(int(value), 1000)

        def error(a: sympy.Matrix, b: sympy.Matrix, at: dict[sympy.Symbol, Any] = at) -> float:
            return float(max(abs(x) for x in (sympy.Matrix(a) - b).subs(at).evalf(50)))

        assert error(model.tool_pose, pose) < 1e-40
        assert error(model.tool_pose_forward, pose) < 1e-40
        for (_, p), (_, jac), (p_ref, jac_ref) in zip(
            model.positions, model.jacobians, points, strict=True
        ):
            assert error(p, p_ref) < 1e-40
            assert error(jac, jac_ref) < 1e-40


# -- operation counts --

#: The operation counts (mul, add, neg, trig) each example's functions had before the block
#: derivation (generator 0.2.0 as of commit 6139533, measured on the example files as they stand;
#: neg as that generator counted them). No function may need more multiplications, additions,
#: sin/cos calls or operations in all.
BEFORE: dict[str, dict[str, tuple[int, int, int, int]]] = {
    "iiwa7": {
        "position_tool": (86, 63, 5, 12),
        "jacobian_tool": (240, 180, 16, 12),
        "position_jacobian_tool": (250, 191, 16, 12),
        "position_elbow": (10, 8, 0, 4),
        "jacobian_elbow": (17, 11, 2, 4),
        "position_jacobian_elbow": (22, 15, 2, 4),
        "position_wrist": (49, 39, 3, 8),
        "jacobian_wrist": (102, 76, 7, 8),
        "position_jacobian_wrist": (111, 84, 7, 8),
        "position_pose_x": (116, 92, 5, 14),
        "jacobian_pose_x": (384, 289, 11, 14),
        "position_jacobian_pose_x": (398, 303, 11, 14),
        "position_pose_y": (118, 92, 3, 14),
        "jacobian_pose_y": (391, 289, 10, 14),
        "position_jacobian_pose_y": (405, 303, 10, 14),
        "pose": (432, 306, 6, 14),
        "geometric_jacobian": (497, 363, 6, 12),
    },
    "panda": {
        "position_tool": (22, 15, 1, 12),
        "jacobian_tool": (76, 37, 12, 12),
        "position_jacobian_tool": (79, 41, 12, 12),
        "position_elbow": (10, 5, 0, 6),
        "jacobian_elbow": (18, 6, 3, 6),
        "position_jacobian_elbow": (19, 8, 3, 6),
        "position_wrist": (14, 9, 1, 8),
        "jacobian_wrist": (34, 16, 5, 8),
        "position_jacobian_wrist": (35, 18, 5, 8),
        "position_pose_x": (26, 20, 2, 14),
        "jacobian_pose_x": (108, 56, 15, 14),
        "position_jacobian_pose_x": (111, 60, 15, 14),
        "position_pose_y": (26, 20, 2, 14),
        "jacobian_pose_y": (107, 57, 14, 14),
        "position_jacobian_pose_y": (110, 61, 14, 14),
        "pose": (108, 67, 0, 14),
        "geometric_jacobian": (122, 64, 5, 12),
    },
    "panda_urdf": {
        "position_tool": (54, 45, 1, 12),
        "jacobian_tool": (198, 132, 7, 12),
        "position_jacobian_tool": (208, 143, 7, 12),
        "position_elbow": (15, 9, 0, 6),
        "jacobian_elbow": (32, 18, 4, 6),
        "position_jacobian_elbow": (35, 23, 4, 6),
        "position_hand": (54, 45, 1, 12),
        "jacobian_hand": (198, 132, 7, 12),
        "position_jacobian_hand": (208, 143, 7, 12),
        "position_pose_x": (74, 64, 4, 14),
        "jacobian_pose_x": (284, 204, 11, 14),
        "position_jacobian_pose_x": (296, 218, 11, 14),
        "position_pose_y": (76, 65, 3, 14),
        "jacobian_pose_y": (276, 202, 8, 14),
        "position_jacobian_pose_y": (288, 216, 8, 14),
        "pose": (332, 251, 7, 14),
        "geometric_jacobian": (400, 302, 10, 12),
    },
    "paper_arm": {
        "position_tool": (10, 5, 0, 6),
        "jacobian_tool": (14, 5, 4, 6),
        "position_jacobian_tool": (14, 6, 4, 6),
        "position_elbow": (4, 1, 0, 4),
        "jacobian_elbow": (6, 0, 4, 4),
        "position_jacobian_elbow": (6, 1, 4, 4),
        "pose": (26, 13, 4, 6),
        "geometric_jacobian": (29, 10, 6, 6),
    },
    "pr2_right_arm": {
        "position_tool": (23, 15, 2, 12),
        "jacobian_tool": (81, 34, 6, 12),
        "position_jacobian_tool": (83, 41, 6, 12),
        "position_elbow": (4, 5, 0, 4),
        "jacobian_elbow": (6, 1, 4, 4),
        "position_jacobian_elbow": (6, 5, 4, 4),
        "position_forearm": (13, 10, 1, 8),
        "jacobian_forearm": (31, 13, 4, 8),
        "position_jacobian_forearm": (33, 19, 4, 8),
        "pose": (85, 46, 1, 14),
        "geometric_jacobian": (107, 55, 11, 12),
    },
    "puma560": {
        "position_tool": (14, 9, 1, 6),
        "jacobian_tool": (20, 10, 2, 6),
        "position_jacobian_tool": (20, 11, 3, 6),
        "position_elbow": (4, 1, 0, 4),
        "jacobian_elbow": (6, 0, 3, 4),
        "position_jacobian_elbow": (6, 1, 3, 4),
        "position_pose_x": (26, 15, 2, 12),
        "jacobian_pose_x": (76, 34, 6, 12),
        "position_jacobian_pose_x": (76, 35, 7, 12),
        "position_pose_y": (25, 15, 2, 12),
        "jacobian_pose_y": (72, 34, 3, 12),
        "position_jacobian_pose_y": (72, 35, 4, 12),
        "pose": (66, 34, 5, 12),
        "geometric_jacobian": (56, 29, 8, 10),
    },
    "stanford_arm": {
        "position_tool": (13, 8, 1, 8),
        "jacobian_tool": (39, 12, 8, 8),
        "position_jacobian_tool": (39, 14, 8, 8),
        "position_wrist": (7, 4, 1, 4),
        "jacobian_wrist": (10, 2, 5, 4),
        "position_jacobian_wrist": (10, 4, 5, 4),
        "position_pose_x": (18, 12, 1, 10),
        "jacobian_pose_x": (56, 24, 9, 10),
        "position_jacobian_pose_x": (57, 27, 9, 10),
        "position_pose_y": (18, 12, 1, 10),
        "jacobian_pose_y": (56, 23, 10, 10),
        "position_jacobian_pose_y": (57, 26, 10, 10),
        "pose": (50, 26, 3, 10),
        "geometric_jacobian": (58, 27, 9, 8),
    },
    "ur5": {
        "position_tool": (22, 14, 2, 10),
        "jacobian_tool": (50, 25, 4, 10),
        "position_jacobian_tool": (50, 26, 5, 10),
        "position_wrist": (10, 5, 0, 6),
        "jacobian_wrist": (16, 5, 3, 6),
        "position_jacobian_wrist": (16, 6, 3, 6),
        "position_pose_x": (27, 17, 2, 12),
        "jacobian_pose_x": (75, 36, 5, 12),
        "position_jacobian_pose_x": (75, 37, 6, 12),
        "position_pose_y": (26, 17, 3, 12),
        "jacobian_pose_y": (73, 36, 6, 12),
        "position_jacobian_pose_y": (73, 37, 7, 12),
        "pose": (69, 37, 7, 12),
        "geometric_jacobian": (70, 34, 13, 10),
    },
}


def _counts(name: str) -> dict[str, Any]:
    return {f.name: operation_count(f) for f in arm_context(_example(name)).functions}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(set(BEFORE) & set(EXAMPLE_NAMES)))
def test_no_function_costs_more_than_before(name: str) -> None:
    now = _counts(name)
    for function, (mul, add, neg, trig) in BEFORE[name].items():
        if function not in now:
            continue  # a point the example no longer has
        ops = now[function]
        assert ops.mul <= mul and ops.add <= add and ops.trig <= trig, (function, str(ops))
        assert ops.mul + ops.add + ops.neg <= mul + add + neg, (function, str(ops))


@pytest.mark.parametrize(("name", "most"), [("paper_arm", 10), ("ur5", 36), ("puma560", 16)])
def test_position_jacobian_tool_reaches_the_hand_derivation(name: str, most: int) -> None:
    """Issue 10's targets, with no more sin/cos calls than before (the angle sums replace, not
    add, calls: the paper arm evaluates q1, q2 and q2 + q3)."""
    ops = _counts(name)["position_jacobian_tool"]
    assert ops.mul <= most, str(ops)
    assert ops.trig == BEFORE[name]["position_jacobian_tool"][3], str(ops)


def test_paper_arm_evaluates_the_summed_angle() -> None:
    context = arm_context(_example("paper_arm"))
    f = next(f for f in context.functions if f.name == "position_jacobian_tool")
    values = dict(f.temporaries)
    q1, q2, q3 = context.model.q

    def resolve(e: sympy.Expr) -> sympy.Expr:
        return e.xreplace({s: resolve(v) for s, v in values.items() if s in e.free_symbols})

    arguments = {resolve(e.args[0]) for _, e in f.temporaries if e.func.__name__ in TRIG}
    assert arguments == {q1, q2, q2 + q3}


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_temporaries_are_numbered_in_order_and_none_only_renames_or_negates(name: str) -> None:
    for f in arm_context(_example(name)).functions:
        assert [s.name for s, _ in f.temporaries] == [f"x{i}" for i in range(len(f.temporaries))]
        for symbol, expr in f.temporaries:
            negated = expr.is_Mul and expr.args[0] == -1 and len(expr.args) == 2
            assert not (expr.is_Symbol or negated and expr.args[1].is_Symbol), (f.name, symbol)


@pytest.mark.slow
def test_a_long_chain_takes_the_base_to_tip_columns(tmp_path: Path) -> None:
    """A 24-joint chain (runs of parallel joints, tilted links): its tool Jacobian takes the
    base-to-tip columns, two sin/cos pairs per joint. (Its generation time is measured by
    benchmarks/bench_generate.py, not asserted here.)"""
    rows = [
        f"  - {{name: r{i}, type: revolute, d: 0.1, a: 0.2, alpha: {('0', 'pi/2', '0.3')[i % 3]}}}"
        for i in range(24)
    ]
    arm = tmp_path / "chain24.yaml"
    arm.write_text(
        "name: chain24\nconvention: standard\njoints:\n" + "\n".join(rows) + "\n"
        "points:\n  tool: {frame: tool}\n"
    )
    context = arm_context(load_arm(arm))
    counts = {f.name: operation_count(f) for f in context.functions}
    assert counts["position_jacobian_tool"].trig == 48
