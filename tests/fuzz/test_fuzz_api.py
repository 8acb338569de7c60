"""The fuzzer on the Python API: hostile arguments to ``load``/``Kinematics`` (every backend), the
``FixedPointSolver`` and the C trackers of ``load_solver``. Every call returns finite results (or
the documented NaN for a NaN joint) or raises ValueError naming the argument: never a TypeError,
AttributeError, OverflowError, a crash or a hang. Derandomized, bounded examples per target."""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Iterator
from fractions import Fraction
from functools import partial
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support import fuzz
from support.c_harness import have

import fpik_codegen
from fpik_codegen.codegen.cli import main

ARM = """\
name: api
convention: standard
parameters: {L1: 1.5, L2: 0.8, L3: 0.5}
joints:
  - {name: q1, d: L1, alpha: -pi/2, limits: [-3, 3]}
  - {name: q2, a: L2, limits: [-3, 3]}
  - {name: q3, a: L3, limits: [-3, 3]}
points:
  elbow: {frame: 2}
solvers:
  tool: {points: [tool], A: -1.0}
  both: {points: [tool, elbow], A: -1.0}
"""
N = 3
SCALARS: list[object] = [
    None,
    True,
    np.bool_(False),
    "x",
    "1.5",
    b"1",
    [1.0],
    (),
    {},
    1j,
    complex(1.0, 0.0),
    np.complex128(1 + 1j),
    10**400,
    -(10**400),
    math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e308,
    1e155,
    5e-324,
    0,
    -0.0,
    0.3,
    np.float32(0.5),
    np.int64(2),
    np.array(0.7),
    np.array([0.7]),
    np.array(1 + 2j),
    Fraction(1, 3),
    object(),
]
GOOD_Q = [0.1, -0.2, 0.3]
QS: list[object] = [
    GOOD_Q,
    np.array(GOOD_Q),
    np.array(GOOD_Q, dtype=np.float32),
    np.array(GOOD_Q) + 1j,
    np.array(GOOD_Q, dtype=complex),
    ["a", "b", "c"],
    [True, False, True],
    [None, 0.0, 0.0],
    [[0.1, 0.2], [0.3]],
    [10**400, 0, 0],
    [math.nan, 0.0, 0.0],
    [math.inf, 0.0, 0.0],
    [1e300, 0.0, 0.0],
    [0.0, 0.0],
    [0.0] * 4,
    0.5,
    [],
    np.zeros((0, N)),
    np.zeros((2, 5, N)),
    np.zeros((1, 1, 1, N)),
    "0 0 0",
    {"q": 1},
    np.array([1, 2, 3], dtype=object),
    np.array([1, "x", 3], dtype=object),
    np.array([Fraction(1, 2)] * N, dtype=object),
]


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


def params_strategy() -> st.SearchStrategy[object]:
    value = st.sampled_from(SCALARS)
    key = st.sampled_from(["L1", "L2", "L3", "L4", "", "l1", "L1\n"]) | st.sampled_from(
        [1, None, ("L1",)]
    )
    mapping = st.dictionaries(key, value, max_size=3)
    return st.one_of(st.none(), mapping, st.sampled_from([[1.0], "L1", 1.0, {"L1"}, (("L1", 1),)]))


def _finite_or_nan_inputs(result: Any, q: object) -> bool:
    arrays = result if isinstance(result, tuple) else (result,)
    try:
        raw = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raw = np.zeros(1)
    if not np.all(np.isfinite(raw)) or np.max(np.abs(raw), initial=0.0) > 1e15:
        return True  # non-finite or huge joints: NaN/inf out is the documented answer
    return all(np.all(np.isfinite(np.asarray(a))) for a in arrays)


def call(function: Callable[[], Any]) -> tuple[str, Any]:
    """("ok", result) or ("value error", message); anything else fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # GainWarning and NumPy's floating-point warnings
        try:
            with fuzz.time_limit(30):
                return "ok", function()
        except ValueError as exc:  # GeneratedOutputError and SpecError are ValueErrors too
            message = str(exc)
            assert message and "\n" not in message.strip(), message
            return "value error", message


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    root = tmp_path_factory.mktemp("api")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("FPIK_CACHE_DIR", str(root / "cache"))
        (root / "api.yaml").write_text(ARM)
        assert main([str(root / "api.yaml"), "-o", str(root / "out"), "-q"]) == 0
        yield root / "out"


BACKENDS = ["numpy", "casadi"] + (["c"] if have("gcc") or have("cc") else [])
#: examples per target (FPIK_FUZZ_SCALE multiplies them: tests/fuzz/run_long.py)
SCALE = int(os.environ.get("FPIK_FUZZ_SCALE", "1"))
SETTINGS = settings(
    max_examples=60 * SCALE,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=list(HealthCheck),
)


@pytest.mark.parametrize("backend", BACKENDS)
def test_kinematics_takes_only_real_joints_and_known_real_parameters(
    folder: Path, backend: str
) -> None:
    kin = fpik_codegen.load(folder, backend=backend)
    methods = ["position", "jacobian", "position_jacobian", "pose", "geometric_jacobian"]

    @SETTINGS
    @given(
        q=st.sampled_from(QS),
        params=params_strategy(),
        method=st.sampled_from(methods),
        point=st.sampled_from(["tool", "elbow", "nope", None, 3]),
    )
    def run(q: object, params: object, method: str, point: object) -> None:
        function = getattr(kin, method)
        args: dict[str, Any] = {"params": params}
        if method not in ("pose", "geometric_jacobian"):
            args["point"] = point
        kind, result = call(lambda: function(q, **args))
        if kind == "ok":
            assert _finite_or_nan_inputs(result, q), (q, params, method, result)
            first = result[0] if isinstance(result, tuple) else result
            assert not np.iscomplexobj(np.asarray(first))

    run()
    for bad in (None, [1.0], 1j, 10**400, "x", True, np.array([1.0])):
        kind, message = call(partial(kin.position, GOOD_Q, params=cast(Any, {"L1": bad})))
        assert kind == "value error" and "'L1'" in message, (bad, message)
    kind, message = call(lambda: kin.position(GOOD_Q, params=[1.0]))  # type: ignore[arg-type]
    assert kind == "value error" and "params" in message
    kind, message = call(lambda: kin.position(np.array(GOOD_Q) + 1j))
    assert kind == "value error" and "complex" in message


DEFORMS: list[object] = [
    fpik_codegen.linear(0.3),
    None,
    "linear",
    lambda xi: None,
    lambda xi: np.zeros(3),
    lambda xi: "a",
    lambda xi: xi * 0.5 + 0.3,
    lambda xi: xi * 2.0,
    lambda xi: (xi * 0.5 + 0.3).astype(complex),
    lambda xi: np.full_like(xi, math.nan),
    np.sin,
]


def test_the_fixed_point_solver_refuses_what_it_cannot_use(folder: Path) -> None:
    kin = fpik_codegen.load(folder)
    x_good = kin.position(GOOD_Q)

    @settings(SETTINGS, max_examples=150 * SCALE)
    @given(
        points=st.sampled_from([("tool",)] * 4 + [("tool", "elbow")] * 2 + [(), "tool", [1]]),
        variant=st.sampled_from(["transposed"] * 3 + ["plain", "pseudoinverse", "dls", "nope"]),
        deform=st.sampled_from([DEFORMS[0]] * 4 + DEFORMS),
        a=st.sampled_from([-1.0] * 4 + [0.0, 1j, math.nan, "x", -1e308, None, np.float32(-0.5)]),
        weights=st.sampled_from([None] * 4 + [(1.0,), (1.0, 2.0), (-1.0,), (math.inf,), (1j,)]),
        target=st.sampled_from(["good"] * 3 + ["huge", "nan", "short", "text", "complex"]),
        q0=st.sampled_from([GOOD_Q] * 4 + QS[:14]),
        max_iter=st.sampled_from([0, 1, 20, -1, 2.5, True, None, 10**30]),
        tol=st.sampled_from([1e-9, 0.0, -1.0, math.nan, "x", math.inf]),
    )
    def run(
        points: Any,
        variant: Any,
        deform: Any,
        a: Any,
        weights: Any,
        target: Any,
        q0: Any,
        max_iter: Any,
        tol: Any,
    ) -> None:
        kind, solver = call(
            lambda: fpik_codegen.FixedPointSolver(
                kin, points=points, variant=variant, deform=deform, A=a, weights=weights
            )
        )
        if kind != "ok":
            return
        if max_iter == 10**30 and tol == 0.0:
            return  # a legal request for 1e30 iterations (the README's worst-case time)
        m = solver.m
        x: object = {
            "good": np.tile(x_good, m // 3),
            "huge": [1e155] * m,
            "nan": [math.nan] + [0.0] * (m - 1),
            "short": [0.0] * (m - 1),
            "text": "x",
            "complex": [1j] + [0.0] * (m - 1),
        }[target]
        kind, result = call(lambda: solver.solve(x, q0, tol=tol, max_iter=max_iter))
        if kind == "ok":
            assert np.all(np.isfinite(result.q)) and math.isfinite(result.error), result

    run()


def test_c_trackers_refuse_what_they_cannot_use(folder: Path) -> None:
    if not (have("gcc") or have("cc")):
        pytest.skip("no C compiler")
    trackers = {name: fpik_codegen.load_solver(folder, name) for name in ("tool", "both")}
    kin = fpik_codegen.load(folder)
    good = {
        "tool": kin.position(GOOD_Q),
        "both": np.concatenate([kin.position(GOOD_Q), kin.position(GOOD_Q, "elbow")]),
    }

    @SETTINGS
    @given(
        name=st.sampled_from(["tool", "both"]),
        scale=st.sampled_from([1.0, 1e150, 1e155, 1e300, -1e308]),
        q0=st.sampled_from(QS[:14]),
        params=params_strategy(),
        a=st.sampled_from([None, -1.0, 1e300, math.nan, "x", 1j]),
        iterations=st.sampled_from([None, 0, 5, -1, 2**31, 1.5, True]),
        steps=st.sampled_from([1, 3, 0]),
        mode=st.sampled_from(["solve", "track"]),
    )
    def run(
        name: str,
        scale: float,
        q0: Any,
        params: Any,
        a: Any,
        iterations: Any,
        steps: int,
        mode: str,
    ) -> None:
        tracker = trackers[name]
        x = good[name] * scale if scale != 1.0 else good[name]
        if mode == "solve":
            max_iter = 50 if iterations is None else iterations
            kind, result = call(lambda: tracker.solve(x, q0, A=a, params=params, max_iter=max_iter))
            if kind == "ok":
                assert np.all(np.isfinite(result.q)) and math.isfinite(result.error), result
        else:
            traj = np.repeat(np.asarray(x)[None], steps, axis=0)
            kind, result = call(
                lambda: tracker.track(traj, q0, A=a, params=params, iterations=iterations)
            )
            if kind == "ok":
                assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.error)), result
        if scale >= 1e155 and kind == "ok":
            pytest.fail(f"targets of {scale:g} accepted: {result}")

    run()
    for bad in ([1.0], "L1", 1.0):
        kind, message = call(
            partial(trackers["tool"].solve, good["tool"], GOOD_Q, params=cast(Any, bad))
        )
        assert kind == "value error" and "params" in message, message
    for value in (None, 1j, 10**400, "x", [1.0]):
        kind, message = call(
            partial(trackers["tool"].solve, good["tool"], GOOD_Q, params=cast(Any, {"L2": value}))
        )
        assert kind == "value error" and "'L2'" in message, message


def test_python_and_c_agree_on_huge_targets(folder: Path) -> None:
    """Targets of 1e155 m: the C tracker and the Python solver both refuse (ValueError); at
    1e150 m both run and report finite errors."""
    if not (have("gcc") or have("cc")):
        pytest.skip("no C compiler")
    kin = fpik_codegen.load(folder)
    tracker = fpik_codegen.load_solver(folder, "tool")
    solver = fpik_codegen.FixedPointSolver.from_solver(kin, "tool")
    for scale, refused in ((1e155, True), (1e300, True), (1e150, False)):
        x = np.array([scale, 0.0, 0.0])
        for run in (
            lambda x=x: tracker.solve(x, GOOD_Q),
            lambda x=x: solver.solve(x, GOOD_Q),
        ):
            kind, result = call(run)
            assert (kind == "value error") == refused, (scale, result)
            if kind == "ok":
                assert math.isfinite(result.error) and np.all(np.isfinite(result.q))
