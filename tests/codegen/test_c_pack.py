"""track_batch on vectors (codegen/backends/c_tracker/c_pack.py): every trajectory of a pack
must get exactly what ``track`` gives it, bit for bit, in joints, errors, iterations, stops and
limit flags.

The oracle is the scalar tracker (``track``, one trajectory with its state in registers), a
different copy of the iteration in the same source. The batches are built to reach every
per-lane branch of the pack: a tail pack that is not full, lanes that converge at different
iterations (a loose tol), lanes that diverge while others go on (a gain far beyond the bound),
large first steps and a target jump (angles changed by TURN_MAX or more: evaluated lane by lane),
more than REFRESH updates (the exact refresh of one lane's sin/cos), clamping and the predictor.
Builds: this machine's (vectors where the CPU has AVX), the scalar lanes (SIMD off), 16-byte
vectors forced on a portable build (SSE2 on x86-64), other pack counts, and float precision.
"""

from __future__ import annotations

import subprocess
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from support.paths import EXAMPLES_DIR, GENERATED
from support.tools import require

import fpik_codegen
from fpik_codegen.codegen.cli import main
from fpik_codegen.manifest import read_manifest
from fpik_codegen.runtime.c_tracker import CTracker, solver_sources
from fpik_codegen.runtime.cbuild import (
    NATIVE_FLAGS,
    SHARED_FLAGS,
    build_key,
    build_shared_library,
    find_compiler,
    native_target,
)
from fpik_codegen.solver.results import Status

FloatArray = NDArray[np.float64]
ARMS = ("paper_arm", "ur5", "panda", "puma560", "iiwa7", "stanford_arm", "pr2_right_arm")
COUNT = 11  # not a multiple of any pack: the last pack has empty lanes


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


@cache
def native_has_avx() -> bool:
    """True if this machine's build (load_solver's -march=native) defines __AVX__."""
    command = find_compiler()
    probe = [*command, *NATIVE_FLAGS, "-dM", "-E", "-x", "c", "-"]
    result = subprocess.run(probe, input="", capture_output=True, text=True, check=False)
    return result.returncode == 0 and "#define __AVX__ 1" in result.stdout


def joint_paths(kin: fpik_codegen.Kinematics, steps: int, count: int) -> FloatArray:
    """count smooth joint trajectories (count, steps, n) inside the limits."""
    limits = np.array(kin.joint_limits, dtype=float)
    limits[~np.isfinite(limits[:, 0]), 0] = -np.pi
    limits[~np.isfinite(limits[:, 1]), 1] = np.pi
    mid = limits.mean(axis=1)
    amp = np.minimum(0.2 * (limits[:, 1] - limits[:, 0]) / 2.0, 0.3)
    t = np.arange(steps) / 1000.0
    paths = []
    for seed in range(count):
        rng = np.random.default_rng(seed)
        freqs = rng.uniform(0.5, 2.0, kin.n_joints)
        phase = rng.uniform(0.0, 2 * np.pi, kin.n_joints)
        paths.append(mid + amp * np.sin(2 * np.pi * freqs * t[:, None] + phase))
    return np.stack(paths)


def batch(
    arm: str, tracker: CTracker, steps: int = 150, root: Path = GENERATED
) -> tuple[FloatArray, FloatArray]:
    """Targets (COUNT, steps, dim) and starts (COUNT, n) of the solver's task, with a start off
    its trajectory (large first changes) and a target jump half way (large changes again)."""
    kin = fpik_codegen.load(root / arm)
    q = joint_paths(kin, steps, COUNT)
    if tracker.task == "pose":
        x = np.asarray(tracker.target(kin.pose(q)))
    else:
        x = np.concatenate([kin.position(q, p) for p in tracker.points], axis=-1)
    q0 = q[:, 0].copy()
    q0[3] += 0.3
    x[5, steps // 2 :] += 0.05
    return np.ascontiguousarray(x), q0


def assert_batch_is_track(
    batch_tracker: CTracker,
    single: CTracker,
    x: FloatArray,
    q0: FloatArray,
    options: Mapping[str, Any],
) -> set[int]:
    """Every field of every trajectory equal; returns the stops seen."""
    result = batch_tracker.track_batch(x, q0, threads=1, **options)
    stops: set[int] = set()
    for b in range(len(x)):
        one = single.track(x[b], q0[b], **options)
        got = result.trajectory(b)
        where = (b, dict(options))
        np.testing.assert_array_equal(got.q, one.q, err_msg=str(where))
        np.testing.assert_array_equal(got.error, one.error, err_msg=str(where))
        np.testing.assert_array_equal(got.iterations, one.iterations, err_msg=str(where))
        np.testing.assert_array_equal(got.status, one.status, err_msg=str(where))
        np.testing.assert_array_equal(got.limited, one.limited, err_msg=str(where))
        stops |= {int(s) for s in one.status}
    return stops


def option_sets(tracker: CTracker) -> list[dict[str, Any]]:
    """The tracker's defaults; a loose tol (lanes converge at different iterations), with and
    without the predictor (without, a step starts from the kinematics the last one left: a lane
    stopped early must have had them recomputed); three iterations without the predictor; a gain
    8x the default (lanes diverge, others go on); with clamping where the arm has limits."""
    sets: list[dict[str, Any]] = [
        {},
        {"tol": 2e-4, "iterations": 30},
        {"iterations": 3, "predictor": "none"},
        {"tol": 2e-4, "iterations": 30, "predictor": "none"},
    ]
    if tracker.method.value == "gauss_newton":
        # its own settings: heavy damping, short capped steps, a strong limit avoidance
        sets += [{"damping": 0.3}, {"max_step": 1e-3}, {"limit_avoidance": 0.5}]
    else:
        sets.append({"A": 8.0 * tracker.config.A})
    if tracker.config.limits != "clamp":
        sets.append({"limits": "clamp", "predictor": "linear"})
    return sets


def check_every_lane(arm: str, root: Path = GENERATED) -> None:
    """Every solver of the arm generated under ``root``, this machine's build, every option set
    (tests/support/pack_mutants.py runs it on mutated sources)."""
    manifest = read_manifest(root / arm)
    stops: set[int] = set()
    for info in manifest.solvers:
        tracker = fpik_codegen.load_solver(root / arm, info.name)
        x, q0 = batch(arm, tracker, root=root)
        for options in option_sets(tracker):
            stops |= assert_batch_is_track(tracker, tracker, x, q0, options)
    # the batches reach the stops the pack decides lane by lane
    assert {int(Status.MAX_ITER), int(Status.DIVERGED)} <= stops


@pytest.mark.parametrize("arm", ARMS)
def test_every_lane_gets_what_track_gives_it(arm: str) -> None:
    """This machine's build, every solver of the arm: the vector pack where the CPU has AVX (else
    the scalar lanes, which the next tests also cover)."""
    require("cc")
    check_every_lane(arm)


def test_the_pack_path_is_the_one_tested_here() -> None:
    """On a CPU with AVX the native build runs track_batch on vectors: its source defines the
    pack and the build enables it (so the test above is not testing the scalar lanes only)."""
    if not native_has_avx():
        pytest.skip("this CPU has no AVX: track_batch runs the scalar lanes here")
    source = (GENERATED / "ur5" / "ur5_solver_batch.c").read_text()
    assert "static ur5_fp_status ur5_pose_pack_run(" in source
    assert "#if defined(__GNUC__) && defined(__AVX__)" in source
    target = native_target(tuple(find_compiler()))
    assert target is not None and "avx" in target


def portable_tracker(arm: str, solver: str, defines: tuple[str, ...]) -> CTracker:
    """The solver built without -march=native, with extra -D flags."""
    folder = GENERATED / arm
    manifest = read_manifest(folder)
    sources, units = solver_sources(folder, manifest)
    library = build_shared_library(f"{arm}_solver", sources, units, (*SHARED_FLAGS, *defines))
    return CTracker(library, manifest, manifest.solver(solver))


@pytest.mark.parametrize(("arm", "solver"), [("paper_arm", "tool"), ("ur5", "pose")])
def test_other_builds_give_the_same_lanes(arm: str, solver: str) -> None:
    """The scalar lanes (SIMD off), 16-byte vectors forced on the portable build (SSE2 on x86-64:
    2 doubles a pack, the intrinsics' other branch) and 3 packs interleaved instead of 2: each
    equal to the default build's track."""
    require("cc")
    macro = arm.upper()
    default = fpik_codegen.load_solver(GENERATED / arm, solver)
    x, q0 = batch(arm, default, steps=90)
    builds = [
        fpik_codegen.load_solver(GENERATED / arm, solver, build_options={"SIMD": False}),
        portable_tracker(arm, solver, (f"-D{macro}_FP_SIMD=1",)),
        portable_tracker(arm, solver, (f"-D{macro}_FP_SIMD=1", f"-D{macro}_FP_PACKS=3")),
        fpik_codegen.load_solver(GENERATED / arm, solver),
    ]
    for build in builds:
        for options in ({}, {"A": 8.0 * default.config.A}, {"tol": 2e-4, "iterations": 30}):
            assert_batch_is_track(build, default, x, q0, options)


def test_float_packs_equal_float_track(tmp_path: Path) -> None:
    """Float precision: 8 lanes a pack with AVX (4 on the portable build, forced)."""
    require("cc")
    out = tmp_path / "paper_arm_float"
    assert main([str(EXAMPLES_DIR / "paper_arm.yaml"), "-o", str(out), "--precision", "float",
                 "-q"]) == 0  # fmt: skip
    for name in ("tool", "extended"):
        native = fpik_codegen.load_solver(out, name)
        manifest = read_manifest(out)
        sources, units = solver_sources(out, manifest)
        flags = (*SHARED_FLAGS, "-DPAPER_ARM_FP_SIMD=1")
        library = build_shared_library("paper_arm_solver", sources, units, flags)
        portable = CTracker(library, manifest, manifest.solver(name))
        kin = fpik_codegen.load(out)
        q = joint_paths(kin, 120, COUNT)
        x = np.concatenate([kin.position(q, p) for p in native.points], axis=-1)
        q0 = q[:, 0].copy()
        q0[3] += 0.3
        for build in (native, portable):
            for options in ({}, {"tol": 1e-3, "iterations": 30}, {"A": 8.0 * native.config.A}):
                assert_batch_is_track(build, native, x, q0, options)


def test_native_builds_are_keyed_on_the_cpu(monkeypatch: pytest.MonkeyPatch) -> None:
    """What -march=native selects is part of the cache key (a cache shared by two machines
    must not hand one the other's library), read without the driver's temporary file names."""
    require("cc")
    command = tuple(find_compiler())
    target = native_target(command)
    assert target is not None and target == native_target.__wrapped__(command)
    assert "/tmp" not in target and "-march=native" not in target.split()
    flags = (*SHARED_FLAGS, *NATIVE_FLAGS)
    sources = {"k.c": b"int f(void) { return 1; }\n"}
    key = build_key(list(command), flags, sources)
    assert key == build_key(list(command), flags, sources)
    import fpik_codegen.runtime.cbuild as cbuild

    monkeypatch.setattr(cbuild, "native_target", lambda _command: "-march=other -mno-avx")
    assert cbuild.build_key(list(command), flags, sources) != key
    assert cbuild.build_key(list(command), SHARED_FLAGS, sources) == build_key(
        list(command), SHARED_FLAGS, sources
    )


def test_plain_and_weighted_packs(tmp_path: Path) -> None:
    """The plain variant (d = e_w: no Jacobian in the pack; it diverges on this arm) and a
    weighted extended solver, which no example has: every lane as track."""
    require("cc")
    text = (EXAMPLES_DIR / "paper_arm.yaml").read_text().split("solvers:")[0]
    text += (
        "solvers:\n"
        "  plain: {points: [tool], variant: plain, limits: ignore}\n"
        "  weighted: {points: [tool, elbow], variant: transposed, weights: [1.0, 0.5], A: -1,"
        " limits: ignore}\n"
    )
    (tmp_path / "arm.yaml").write_text(text)
    assert main([str(tmp_path / "arm.yaml"), "-o", str(tmp_path / "paper_arm"), "-q"]) == 0
    source = (tmp_path / "paper_arm" / "paper_arm_solver_batch.c").read_text()
    assert "paper_arm_plain_pack_run(" in source and "paper_arm_weighted_pack_run(" in source
    stops: set[int] = set()
    for name in ("plain", "weighted"):
        tracker = fpik_codegen.load_solver(tmp_path / "paper_arm", name)
        x, q0 = batch("paper_arm", tracker, steps=120, root=tmp_path)
        for options in ({}, {"A": 0.2 * tracker.config.A}, {"tol": 2e-4, "iterations": 30}):
            stops |= assert_batch_is_track(tracker, tracker, x, q0, options)
    assert int(Status.DIVERGED) in stops
