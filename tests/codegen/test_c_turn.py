"""Turned sin/cos in the C trackers (codegen/backends/c_tracker/c_turn.py): the default build
carries each angle's sin and cos from one iterate to the next; compiled with
``<NAME>_FP_TURN_MAX=0`` it evaluates them at every iterate. The two must give the same iterates to
1e-12 on the paper's scan and on real arms' pose and position tasks (the task error to 1e-14 where a
null space lets joints drift by rounding), with clamping, the predictor and large first steps (which
fall back to evaluating); the Taylor polynomials must meet the bound the C states."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, cast

import mpmath
import numpy as np
import pytest
import sympy
from numpy.typing import NDArray
from support.paths import GENERATED

import fpik_codegen
from fpik_codegen.codegen.backends.c_tracker.c_turn import (
    COS_TAYLOR,
    SIN_TAYLOR,
    SMALL_COS_TAYLOR,
    SMALL_SIN_TAYLOR,
    TURN_MAX,
    TURN_SMALL,
    turn_operations,
    turn_plan,
)
from fpik_codegen.codegen.functions import CseFunction, Output
from fpik_codegen.manifest import read_manifest
from fpik_codegen.runtime.c_tracker import CTracker

FloatArray = NDArray[np.float64]

HOME = {
    "ur5": [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    "iiwa7": [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0],
    "puma560": [0.0, 0.785, -3.14, 0.0, 0.785, 0.0],
    "panda": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785],
}


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


def exact_tracker(arm: str, solver: str) -> CTracker:
    """The solver compiled with <NAME>_FP_TURN_MAX=0: sin/cos evaluated at every iterate."""
    return fpik_codegen.load_solver(GENERATED / arm, solver, build_options={"TURN_MAX": 0})


def wave(home: list[float], seconds: float, seed: int, amp: float = 0.3) -> FloatArray:
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * 1000)) / 1000.0
    freqs = rng.uniform(0.1, 0.3, len(home))
    phase = rng.uniform(0.0, 2 * np.pi, len(home))
    return np.asarray(np.array(home) + amp * np.sin(2 * np.pi * freqs * t[:, None] + phase))


def _worst_error(
    sin_taylor: tuple[float, ...], cos_taylor: tuple[float, ...], bound: float
) -> mpmath.mpf:
    """The largest error of sin d and cos d from the polynomials, in exact arithmetic with the
    double coefficients, over |d| <= bound."""
    mpmath.mp.dps = 40
    worst = mpmath.mpf(0)
    for d in mpmath.linspace(-bound, bound, 257):
        d2 = d * d
        sd = d * sum(mpmath.mpf(c) * d2**k for k, c in enumerate(sin_taylor))
        cd = sum(mpmath.mpf(c) * d2**k for k, c in enumerate(cos_taylor))
        worst = max(worst, abs(sd - mpmath.sin(d)), abs(cd - mpmath.cos(d)))
    return worst


def test_taylor_polynomials_meet_the_stated_bounds() -> None:
    """The long polynomials within 3e-19 for |d| < 1/16, the short ones within 1e-19 for
    |d| < 2^-9 (the bounds the generated comments state); the short ones would not do for the
    long ones' range."""
    assert _worst_error(SIN_TAYLOR, COS_TAYLOR, TURN_MAX) < 3e-19
    assert _worst_error(SMALL_SIN_TAYLOR, SMALL_COS_TAYLOR, TURN_SMALL) < 1e-19
    assert _worst_error(SMALL_SIN_TAYLOR, SMALL_COS_TAYLOR, 4 * TURN_SMALL) > 1e-17
    # the coefficients are the Taylor series' (rounded to doubles)
    for k, c in enumerate(SIN_TAYLOR):
        assert c == pytest.approx((-1) ** k / math.factorial(2 * k + 1), rel=1e-15)
    for k, c in enumerate(COS_TAYLOR):
        assert c == pytest.approx((-1) ** k / math.factorial(2 * k), rel=1e-15)


def test_turn_operation_counts_match_the_emitted_helper() -> None:
    """The header's cost text counts what paper_arm_fp_turn does: per tier, the * and + / - of
    its polynomials and rotation (d**2 included)."""
    text = (GENERATED / "paper_arm" / "paper_arm_solver.c").read_text()
    body = text[text.index("PAPER_ARM_FP_INLINE void paper_arm_fp_turn(") :]
    body = body[: body.index("\n}\n")]
    small = body[body.index("if (size <") : body.index("} else if")]
    large = body[body.index("} else if") : body.index("} else {")]
    rotation = body[body.index("sc[0] = sc0[0]") :]
    for tier, (sin_taylor, cos_taylor) in (
        (small, (SMALL_SIN_TAYLOR, SMALL_COS_TAYLOR)),
        (large, (SIN_TAYLOR, COS_TAYLOR)),
    ):
        code = " ".join((tier[tier.index("d2 = d * d") :] + rotation).split())
        mul, add = turn_operations(sin_taylor, cos_taylor)
        assert code.count(" * ") == mul
        assert code.count(" + ") + code.count(" - ") == add


def _function(temporaries: list[tuple[sympy.Symbol, sympy.Expr]], hoisted: int) -> CseFunction:
    out = Output("pos", (1,), (temporaries[-1][0],), "")
    return CseFunction("f", "", (out,), tuple(temporaries), (0, 1), (), None, hoisted)


def test_plan_reads_angles_as_combinations_of_joints() -> None:
    q1, q2, x0, x1, x2, x3 = sympy.symbols("q1 q2 x0 x1 x2 x3")
    f = _function(
        [(x0, q1 + q2 - sympy.Float(0.5)), (x1, sympy.cos(x0)), (x2, sympy.sin(q1)), (x3, x1 * x2)],
        hoisted=3,
    )
    plan = turn_plan(f, (q1, q2))
    assert plan is not None
    assert [a.argument for a in plan.angles] == [x0, q1]
    assert plan.angles[0].coefficients == ((0, 1.0), (1, 1.0))
    assert dict(plan.slots) == {x1: 1, x2: 2}
    assert plan.size == 4
    # a tan, a product of joints, or no sin/cos at all: no plan
    tan = _function([(x1, sympy.tan(q1)), (x3, x1)], hoisted=1)
    product = _function([(x0, q1 * q2 + q1), (x1, sympy.cos(x0)), (x3, x1)], hoisted=2)
    none = _function([(x3, q1 + q2)], hoisted=0)
    assert turn_plan(tan, (q1, q2)) is None
    assert turn_plan(product, (q1, q2)) is None
    assert turn_plan(none, (q1, q2)) is None


@pytest.fixture(scope="module")
def paper() -> fpik_codegen.Kinematics:
    return fpik_codegen.load(GENERATED / "paper_arm")


@pytest.mark.parametrize("solver", ["tool", "extended"])
def test_turned_tracker_equals_evaluated_on_the_paper_scan(
    paper: fpik_codegen.Kinematics, solver: str
) -> None:
    """2 s through the q3 = 0 crossing (where the tool variant switches elbows), 10 iterations
    per step, and a solve from far away (first steps beyond TURN_MAX: evaluated)."""
    points = ("tool",) if solver == "tool" else ("tool", "elbow")
    t = np.arange(1000, 3000) / 1000.0
    q = np.stack(
        [
            0.9 * np.sin(2 * np.pi * 0.1 * t),
            0.3 + 0.4 * np.sin(2 * np.pi * 0.15 * t),
            0.8 * np.sin(2 * np.pi * 0.25 * t),
        ],
        axis=1,
    )
    x = np.concatenate([paper.position(q, p) for p in points], axis=-1)
    turned = fpik_codegen.load_solver(GENERATED / "paper_arm", solver)
    exact = exact_tracker("paper_arm", solver)
    a, b = turned.track(x, q[0]), exact.track(x, q[0])
    assert np.max(np.abs(a.q - b.q)) < 1e-12
    assert np.max(np.abs(a.error - b.error)) < 1e-12
    np.testing.assert_array_equal(a.status, b.status)
    far = turned.solve(x[0], q[0] + 0.6, tol=1e-12, max_iter=400)
    far_exact = exact.solve(x[0], q[0] + 0.6, tol=1e-12, max_iter=400)
    assert far.iterations == far_exact.iterations
    assert np.max(np.abs(far.q - far_exact.q)) < 1e-12


@pytest.mark.parametrize("arm", sorted(HOME))
def test_turned_tracker_equals_evaluated_on_real_arms(arm: str) -> None:
    """Pose and tool tasks, as configured, with the linear predictor and clamping, and with 40
    iterations per step; 1 s at 1 kHz."""
    kin = fpik_codegen.load(GENERATED / arm)
    q_nominal = wave(HOME[arm], 1.0, seed=len(arm))
    for solver in ("pose", "tool"):
        turned = fpik_codegen.load_solver(GENERATED / arm, solver)
        exact = exact_tracker(arm, solver)
        if solver == "pose":
            x = turned.target(kin.pose(q_nominal))
        else:
            x = kin.position(q_nominal, "tool")
        # a task of fewer rows than joints leaves a null space in which rounding differences
        # neither grow nor decay: the joints drift there by ~1e-12 (so does a build with
        # -mfma -ffp-contract=fast and evaluated sin/cos: 1e-12 to 8e-12), the task does not
        redundant = x.shape[1] < kin.n_joints
        for options in ({}, {"limits": "clamp", "predictor": "linear"}, {"iterations": 40}):
            a = turned.track(x, q_nominal[0], **options)
            b = exact.track(x, q_nominal[0], **options)
            assert np.max(np.abs(a.error - b.error)) < 1e-14, (solver, options)
            bound = 1e-10 if redundant else 1e-12
            assert np.max(np.abs(a.q - b.q)) < bound, (solver, options)


def test_every_example_tracker_is_turned() -> None:
    """Every solver of the example arms carries sin/cos (none has a tan or a nonlinear angle),
    and its source states TURN_MAX's default."""
    for folder in sorted(Path(GENERATED).iterdir()):
        source = folder / f"{folder.name}_solver.c"
        if not source.exists():
            continue
        text = source.read_text()
        manifest = read_manifest(folder)
        assert f"#define {folder.name.upper()}_FP_TURN_MAX 0.0625" in text
        for solver in manifest.solvers:
            assert f"_FP_INLINE void {folder.name}_{solver.name}_turn(" in text


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"TURN": 0}, "unknown build option 'TURN' (options: LITERAL_F, TURN_MAX, LANES, SIMD)"),
        ({"SIMD": 1}, "build_options['SIMD'] must be True or False"),
        ({"TURN_MAX": -1.0}, "build_options['TURN_MAX'] must be >= 0, got -1"),
        ({"TURN_MAX": float("nan")}, "build_options['TURN_MAX'] must be finite"),
        ({"TURN_MAX": "0; int x"}, "build_options['TURN_MAX'] must be a real number"),
        ({"LANES": 0}, "build_options['LANES'] must be an integer >= 1"),
        ({"LANES": 65}, "build_options['LANES'] must be at most 64, got 65"),
        ({"LANES": 2.0}, "build_options['LANES'] must be an integer >= 1"),
        ({"LITERAL_F": 1}, "build_options['LITERAL_F'] must be True or False"),
        ([("LANES", 2)], "build_options must be a mapping, got list"),
    ],
)
def test_bad_build_options_are_refused_before_compiling(options: object, message: str) -> None:
    with pytest.raises(ValueError) as error:
        fpik_codegen.load_solver(GENERATED / "paper_arm", "tool", build_options=cast(Any, options))
    assert message in str(error.value)


def test_build_options_reach_the_compiler() -> None:
    """Each option as the -D flag the generated source reads; LANES changes nothing but speed."""
    from fpik_codegen.runtime.c_tracker import build_flags

    assert build_flags(
        "paper_arm", {"LITERAL_F": True, "TURN_MAX": 0, "LANES": 8, "SIMD": False}
    ) == (
        "-DPAPER_ARM_FP_LANES=8",
        "-DPAPER_ARM_FP_LITERAL_F",
        "-DPAPER_ARM_FP_SIMD=0",
        "-DPAPER_ARM_FP_TURN_MAX=0.0",
    )
    assert build_flags("paper_arm", {"LITERAL_F": False}) == ()
    assert build_flags("paper_arm", {"SIMD": True}) == ("-DPAPER_ARM_FP_SIMD=1",)
    x = np.array([[1.2, 0.3, 1.1]] * 50)
    q0 = np.array([0.1, 0.2, 0.3])
    default = fpik_codegen.load_solver(GENERATED / "paper_arm", "tool")
    batch = np.stack([x] * 5), np.stack([q0 + 0.01 * b for b in range(5)])
    expected = default.track_batch(*batch)
    for b in range(5):
        np.testing.assert_array_equal(expected.q[b], default.track(x, batch[1][b]).q)
    # on scalars, one lane runs each trajectory on its own (state in registers), eight
    # interleave (the vector packs: test_c_pack.py)
    for lanes in (1, 8):
        build = fpik_codegen.load_solver(
            GENERATED / "paper_arm", "tool", build_options={"LANES": lanes, "SIMD": False}
        )
        result = build.track_batch(*batch)
        np.testing.assert_array_equal(result.q, expected.q)
        np.testing.assert_array_equal(result.iterations, expected.iterations)
        np.testing.assert_array_equal(result.divergence_limit, expected.divergence_limit)


def test_inlining_left_to_the_compiler_gives_the_same_iterates() -> None:
    """-D<NAME>_FP_INLINE='static inline' (the compiler weighs speed against code size: the
    choice for a small flash) builds, and tracks bit for bit as the default build, one trajectory
    and a batch."""
    from fpik_codegen.manifest import read_manifest
    from fpik_codegen.runtime.c_tracker import CTracker, solver_sources
    from fpik_codegen.runtime.cbuild import SHARED_FLAGS, build_shared_library

    folder = GENERATED / "paper_arm"
    manifest = read_manifest(folder)
    sources, units = solver_sources(folder, manifest)
    flags = (*SHARED_FLAGS, "-DPAPER_ARM_FP_INLINE=static inline")
    library = build_shared_library("paper_arm_solver", sources, units, flags)
    plain = CTracker(library, manifest, manifest.solver("tool"))
    default = fpik_codegen.load_solver(folder, "tool")
    q = wave([0.0, 0.3, 0.4], 0.5, seed=5)
    x = fpik_codegen.load(folder).position(q)
    np.testing.assert_array_equal(plain.track(x, q[0]).q, default.track(x, q[0]).q)
    batch = np.stack([x, x[::-1]]), np.stack([q[0], q[-1]])
    np.testing.assert_array_equal(plain.track_batch(*batch).q, default.track_batch(*batch).q)


def test_a_negated_sine_temporary_reads_its_slot_negated() -> None:
    """CSE may hoist ``-sin(q)`` as a temporary of its own (the SO-101 URDF's tool Jacobian
    does): the plan keeps turning, and the task reads that temporary as ``-sc[k]``."""
    from fpik_codegen.codegen.backends.c_tracker.c_turn import TurnWriter  # noqa: PLC0415
    from fpik_codegen.codegen.printers import CPrinter  # noqa: PLC0415

    q1, q2, x0, x1, x2, x3 = sympy.symbols("q1 q2 x0 x1 x2 x3")
    temporaries = (
        (x0, -sympy.sin(q1)),
        (x1, sympy.cos(q1)),
        (x2, -sympy.cos(q2)),
        (x3, x0 * x1 + x2),
    )
    out = Output("pos", (1,), (x3,), "")
    f = CseFunction("f", "The test.", (out,), temporaries, (0, 1), (), None, 3)
    plan = turn_plan(f, (q1, q2))
    assert plan is not None
    assert [a.argument for a in plan.angles] == [q1, q2]
    assert dict(plan.slots) == {x0: 0, x1: 1, x2: 3}
    assert plan.negated == frozenset({x0, x2})
    writer = TurnWriter(plan, CPrinter("double"), "arm_s", "arm", "ARM", "double", ("q1", "q2"))
    body = writer.task(None, "", 1, jacobian=False).body
    assert "const double x0 = -sc[0];" in body
    assert "const double x1 = sc[1];" in body
    assert "const double x2 = -sc[3];" in body
    # a product that is not a sign keeps the plan off, as before
    g = _function([(x0, 2 * sympy.sin(q1)), (x1, x0 * q2)], hoisted=1)
    assert turn_plan(g, (q1, q2)) is None
