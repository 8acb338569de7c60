"""The manifest's solver entries are typed when the manifest is read (enums and frozen settings of
their method), lose nothing on the way (a read manifest serialises to the same bytes), refuse
a bad value naming the field, and a manifest written before the Gauss-Newton method (no
``method`` key) still loads as fixed-point solvers."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.paths import EXAMPLE_NAMES, GENERATED

import fpik_codegen
from fpik_codegen.catalogue import MANIFEST_FILE
from fpik_codegen.errors import GeneratedOutputError
from fpik_codegen.manifest import (
    CONTENT_LINE,
    TEXT_SUFFIXES,
    FixedPointEntry,
    GaussNewtonEntry,
    parse_manifest,
    read_manifest,
)
from fpik_codegen.settings import (
    GainSource,
    Limits,
    Method,
    Precision,
    Predictor,
    SolverVariant,
    Task,
)


@pytest.mark.parametrize("arm", EXAMPLE_NAMES)
def test_a_read_manifest_is_typed_and_serialises_to_the_same_bytes(arm: str) -> None:
    folder = GENERATED / arm
    manifest = read_manifest(folder)
    assert isinstance(manifest.precision, Precision)
    for entry in manifest.solvers:
        assert isinstance(entry.variant, SolverVariant) and isinstance(entry.task, Task)
        assert isinstance(entry.predictor, Predictor) and isinstance(entry.limits, Limits)
        settings = entry.method_settings
        if entry.method is Method.GAUSS_NEWTON:
            assert isinstance(settings, GaussNewtonEntry) and entry.fixed_point is None
        else:
            assert isinstance(settings, FixedPointEntry) and entry.gauss_newton is None
            assert isinstance(settings.A_source, GainSource)
    written = dataclasses.replace(manifest, recorded_sha256=None)
    assert written.to_json() == (folder / MANIFEST_FILE).read_bytes()
    assert written.content_sha256() == manifest.content_sha256()


def test_the_paper_arm_entries() -> None:
    manifest = read_manifest(GENERATED / "paper_arm")
    tool, newton = manifest.solver("tool"), manifest.solver("newton")
    assert tool.method_settings == FixedPointEntry(
        A=-1.0, A_source=GainSource.FILE, D=0.3, sigma2_bound=2.134, a_max=4.0 / 2.134
    )
    assert (tool.variant, tool.task, tool.predictor, tool.limits, tool.iterations) == (
        SolverVariant.TRANSPOSED,
        Task.POINTS,
        Predictor.NONE,
        Limits.IGNORE,
        10,
    )
    assert newton.method is Method.GAUSS_NEWTON and newton.sigma2_bound is None
    assert newton.gauss_newton == GaussNewtonEntry(
        damping=0.01, max_step=0.5, cg_steps=3, limit_avoidance=0.01, null_space=False
    )


def _data() -> dict[str, Any]:
    data = json.loads((GENERATED / "paper_arm" / MANIFEST_FILE).read_text())
    assert isinstance(data, dict)
    return data


@pytest.mark.parametrize(
    ("solver", "key", "value", "message"),
    [
        (0, "predictor", "cubic", "solvers[0].predictor: unknown value 'cubic'"),
        (0, "limits", 1, "solvers[0].limits: unexpected value 1"),
        (0, "A", "x", "solvers[0].A: unexpected value 'x'"),
        (0, "A", True, "solvers[0].A: unexpected value True"),
        (0, "A_source", "guess", "solvers[0].A_source: unknown value 'guess'"),
        (0, "variant", "dls", "solvers[0].variant: unknown value 'dls'"),
        (0, "task", None, "solvers[0].task: unexpected value None"),
        (0, "method", "newton", "solvers[0].method: unknown value 'newton'"),
        (0, "iterations", 0, "solvers[0].iterations: expected >= 1"),
        (0, "damping", 0.01, "solvers[0].damping: unknown key"),
        (2, "A", -1.0, "solvers[2].A: unknown key"),
        (2, "cg_steps", 0, "expected damping >= 0, max_step > 0, cg_steps >= 1"),
        (2, "null_space", 0, "solvers[2].null_space: unexpected value 0"),
    ],
)
def test_a_bad_solver_entry_is_refused_naming_the_field(
    solver: int, key: str, value: object, message: str
) -> None:
    data = _data()
    data["solvers"][solver][key] = value
    with pytest.raises(GeneratedOutputError) as info:
        parse_manifest(data, "bad/manifest.json")
    assert message in str(info.value) and "regenerate it with fpik-gen" in str(info.value)


@pytest.mark.parametrize("key", ["A", "iterations", "task", "a_max"])
def test_a_missing_setting_is_refused(key: str) -> None:
    data = _data()
    del data["solvers"][0][key]
    with pytest.raises(GeneratedOutputError, match=rf"solvers\[0\]\.{key}: missing"):
        parse_manifest(data, "bad/manifest.json")


def _older_folder(tmp_path: Path) -> Path:
    """The paper arm folder as an fpik-gen without the Gauss-Newton method wrote it: no
    ``method`` keys and no Gauss-Newton solver (the headers record that manifest's hash)."""
    out = tmp_path / "paper_arm"
    shutil.copytree(GENERATED / "paper_arm", out)
    data = _data()
    old_hash = read_manifest(out).content_sha256()
    data["solvers"] = [s for s in data["solvers"] if s["method"] == "fixed_point"]
    for entry in data["solvers"]:
        del entry["method"]
    new_hash = parse_manifest(data, out / MANIFEST_FILE).content_sha256()
    for listed in data["files"]:
        path = out / listed["name"]
        if path.name.endswith(TEXT_SUFFIXES):
            text = path.read_bytes()
            old_line = CONTENT_LINE.format(old_hash).encode()
            assert old_line in text
            path.write_bytes(text.replace(old_line, CONTENT_LINE.format(new_hash).encode()))
        listed["sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    (out / MANIFEST_FILE).write_text(json.dumps(data, indent=2) + "\n")
    return out


def test_a_manifest_without_method_keys_loads_as_fixed_point_solvers(tmp_path: Path) -> None:
    out = _older_folder(tmp_path)
    manifest = read_manifest(out)
    assert [s.method for s in manifest.solvers] == [Method.FIXED_POINT, Method.FIXED_POINT]
    kin = fpik_codegen.load(out)
    q = np.array([0.1, 0.2, 0.3])
    reference = fpik_codegen.load(GENERATED / "paper_arm")
    target = reference.position(q)
    old = fpik_codegen.FixedPointSolver.from_solver(kin, "tool").solve(target, q + 0.05)
    new = fpik_codegen.FixedPointSolver.from_solver(reference, "tool").solve(target, q + 0.05)
    assert np.array_equal(old.q, new.q)
    # and the check still holds: an edit of the older manifest is refused
    data = json.loads((out / MANIFEST_FILE).read_text())
    data["solvers"][0]["A"] = -2.0
    (out / MANIFEST_FILE).write_text(json.dumps(data, indent=2))
    with pytest.raises(GeneratedOutputError, match="does not match the files it lists"):
        fpik_codegen.load(out)
