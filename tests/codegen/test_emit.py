"""``fpik-gen --emit``: the backends written are chosen, the manifest records them, and ``load``,
``load_solver`` and ``--check`` follow it. Regenerating into a folder with fewer backends removes
the files of the others (the folder holds exactly what its manifest lists)."""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from support.paths import EXAMPLES_DIR, GENERATED

import fpik_codegen
from fpik_codegen.catalogue import (
    BACKEND_NAMES,
    EMITTER_NAMES,
    MANIFEST_FILE,
    backends_of,
    emitters_of,
)
from fpik_codegen.codegen.cli import _backends, main
from fpik_codegen.codegen.pipeline import EMITTERS
from fpik_codegen.errors import GeneratedOutputError
from fpik_codegen.manifest import parse_manifest, read_manifest

ARM = str(EXAMPLES_DIR / "paper_arm.yaml")
Q = np.array([0.1, 0.2, 0.3])


@pytest.fixture(scope="module")
def narrowed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str], str]:
    """The checked-in paper arm folder (every backend), regenerated with ``--emit numpy``:
    the folder, the files it held before, and what fpik-gen printed."""
    out = tmp_path_factory.mktemp("emit") / "paper_arm"
    shutil.copytree(GENERATED / "paper_arm", out)
    before = sorted(p.name for p in out.iterdir())
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main([ARM, "-o", str(out), "--emit", "numpy"]) == 0
    return out, before, printed.getvalue()


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("", "argument --emit: expected a comma-separated list of numpy, c, casadi, got ''"),
        ("numpy,", "argument --emit: an empty name in 'numpy,' (a stray comma?)"),
        ("cpp", "argument --emit: unknown backend 'cpp' (choose from numpy, c, casadi)"),
        ("c_solver", "argument --emit: unknown backend 'c_solver'"),
        ("c,numpy,c", "argument --emit: 'c' is given twice in 'c,numpy,c'"),
    ],
)
def test_a_bad_emit_list_is_exit_status_2_and_writes_nothing(
    value: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([ARM, "-o", str(tmp_path / "out"), "--emit", value])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert f"fpik-gen: error: {message}" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_the_list_is_read_in_any_order_and_spacing() -> None:
    assert _backends("c,numpy") == ("numpy", "c")
    assert _backends(" casadi , numpy ") == ("numpy", "casadi")
    assert _backends("numpy,c,casadi") == BACKEND_NAMES
    assert emitters_of(("c",)) == ("c", "c_solver")
    assert emitters_of(BACKEND_NAMES) == EMITTER_NAMES
    assert backends_of(("numpy", "c")) == ("numpy",)  # the C solvers are part of "c"


def test_the_pipeline_runs_the_catalogued_emitters_in_order() -> None:
    assert tuple(name for name, _ in EMITTERS) == EMITTER_NAMES


def test_the_regenerated_folder_holds_exactly_what_its_manifest_lists(
    narrowed: tuple[Path, list[str], str],
) -> None:
    out, before, printed = narrowed
    assert len(before) == 10  # the full paper arm folder: 9 files (the batch source too), manifest
    manifest = read_manifest(out)
    listed = sorted([*(f.name for f in manifest.files), MANIFEST_FILE])
    assert (
        sorted(p.name for p in out.iterdir())
        == listed
        == [MANIFEST_FILE, "paper_arm_kinematics.py"]
    )
    removed = sorted(set(before) - set(listed))
    assert [line.split()[1] for line in printed.splitlines() if "removed" in line] == removed
    assert all(f"  removed {name} (not emitted)" in printed for name in removed)


def test_the_manifest_records_the_selection(narrowed: tuple[Path, list[str], str]) -> None:
    out, _, _ = narrowed
    data = json.loads((out / MANIFEST_FILE).read_text())
    assert data["emitters"] == ["numpy"]
    assert read_manifest(out).backends == ("numpy",)
    assert read_manifest(GENERATED / "paper_arm").backends == BACKEND_NAMES


def test_load_and_load_solver_name_the_backend_that_was_not_emitted(
    narrowed: tuple[Path, list[str], str],
) -> None:
    out, _, _ = narrowed
    kin = fpik_codegen.load(out)
    reference = fpik_codegen.load(GENERATED / "paper_arm")
    np.testing.assert_allclose(kin.position(Q), reference.position(Q), rtol=0, atol=1e-15)
    for backend in ("c", "casadi"):
        with pytest.raises(ValueError) as info:
            fpik_codegen.load(out, backend=backend)
        assert not isinstance(info.value, GeneratedOutputError)  # the folder is not damaged
        assert str(info.value) == (
            f"{out}: no {backend} backend here: arm 'paper_arm' was generated with --emit "
            f"numpy; regenerate it with fpik-gen ARM.yaml --emit numpy,{backend}"
        )
    with pytest.raises(ValueError, match=r"no C solvers here: .* --emit numpy,c$"):
        fpik_codegen.load_solver(out, "tool")
    # the Python solver needs the kinematics and the manifest's solvers only
    target = reference.position(Q)
    result = fpik_codegen.FixedPointSolver.from_solver(kin, "tool").solve(target, Q + 0.05)
    full = fpik_codegen.FixedPointSolver.from_solver(reference, "tool").solve(target, Q + 0.05)
    assert np.array_equal(result.q, full.q) and result.error < 1e-4


def test_check_follows_the_selection(
    narrowed: tuple[Path, list[str], str], capsys: pytest.CaptureFixture[str]
) -> None:
    out, _, _ = narrowed
    capsys.readouterr()
    assert main(["--check", ARM, "-o", str(out), "--emit", "numpy"]) == 0
    assert capsys.readouterr().out == f"{out}: up to date (2 files)\n"
    assert main(["--check", ARM, "-o", str(out)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert f"{out}: stale: paper_arm.casadi (missing)" in lines
    assert f"{out}: stale: paper_arm_solver.c (missing)" in lines
    assert lines[-1] == (
        f"{out}: note: the folder was generated with --emit numpy, checked against "
        "--emit numpy,c,casadi"
    )
    # and the other way round: the full folder against a narrower selection
    assert main(["--check", ARM, "-o", str(GENERATED / "paper_arm"), "--emit", "numpy,c"]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert f"{GENERATED / 'paper_arm'}: stale: paper_arm.casadi (not generated any more)" in lines


def _manifest_data() -> dict[str, object]:
    data = json.loads((GENERATED / "paper_arm" / MANIFEST_FILE).read_text())
    assert isinstance(data, dict)
    return data


def test_a_manifest_without_emitters_means_every_backend() -> None:
    data = _manifest_data()
    del data["emitters"]
    manifest = parse_manifest(data, "old/manifest.json")
    assert manifest.emitters == EMITTER_NAMES and manifest.backends == BACKEND_NAMES


@pytest.mark.parametrize(
    ("emitters", "message"),
    [
        (["numpy", "cpp"], "emitters[1]: unknown emitter 'cpp'"),
        (["numpy", "numpy"], "emitters: an emitter is listed twice"),
        ("numpy", "emitters: expected list, got str"),
    ],
)
def test_a_manifest_with_bad_emitters_is_refused(emitters: object, message: str) -> None:
    data = _manifest_data()
    data["emitters"] = emitters
    with pytest.raises(GeneratedOutputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_manifest(data, "bad/manifest.json")
