"""A generated folder is checked before anything in it is evaluated: every listed file against its
sha256 in the manifest, and the manifest's own content against the sha256 every generated header
records. An edited manifest (joints, precision, parameter order or defaults, functions, solver
settings) or an edited source is refused with a GeneratedOutputError (a ValueError) on every
backend and by load_solver, never a segfault or silently wrong numbers. A truncated cached
shared library is rebuilt, not loaded."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.c_harness import have

import fpik_codegen
from fpik_codegen.codegen.cli import main
from fpik_codegen.errors import GeneratedOutputError
from fpik_codegen.runtime import cbuild

ARM = """\
name: tamper
convention: standard
parameters: {L1: 1.5, L2: 0.8, L3: 0.5}
joints:
  - {name: q1, d: L1, alpha: -pi/2}
  - {name: q2, a: L2}
  - {name: q3, a: L3}
points:
  elbow: {frame: 2}
solvers:
  tool: {points: [tool], method: fixed_point}
"""
Q = [0.1, 0.2, 0.3]
needs_cc = pytest.mark.skipif(not (have("cc") or have("gcc")), reason="no C compiler")


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    path = tmp_path_factory.mktemp("fpik-cache")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("FPIK_CACHE_DIR", str(path))
        yield path


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("arm")
    (folder / "arm.yaml").write_text(ARM)
    assert main([str(folder / "arm.yaml"), "-o", str(folder / "out"), "-q"]) == 0
    return folder / "out"


@pytest.fixture
def copy(pristine: Path, tmp_path: Path) -> Path:
    out = tmp_path / "out"
    out.mkdir()
    for f in pristine.iterdir():
        (out / f.name).write_bytes(f.read_bytes())
    return out


def edit_manifest(folder: Path, change: Callable[[dict[str, Any]], None]) -> None:
    path = folder / "manifest.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data, indent=2))


def fewer_joints(m: dict[str, Any]) -> None:
    m["joints"] = m["joints"][:2]
    m["n_joints"] = 2


def swap_parameters(m: dict[str, Any]) -> None:
    m["parameters"] = dict(reversed(list(m["parameters"].items())))


EDITS: dict[str, Callable[[dict[str, Any]], None]] = {
    "fewer joints": fewer_joints,
    "precision float": lambda m: m.update(precision="float"),
    "parameters reordered": swap_parameters,
    "a parameter default": lambda m: m["parameters"].update(L2=9.0),
    "a function dropped": lambda m: m["functions"].pop(),
    "a point renamed": lambda m: m["points"][1].update(name="elbo"),
    "a solver's gain": lambda m: m["solvers"][0].update(A=-123.0),
    "a solver's points": lambda m: m["solvers"][0]["points"].append("elbow"),
    "joint limits": lambda m: m["joints"][0].update(limits=[-1.0, 1.0]),
}
LOADERS: dict[str, Callable[[Path], object]] = {
    "numpy": lambda f: fpik_codegen.load(f).position(Q),
    "c": lambda f: fpik_codegen.load(f, backend="c").position(Q),
    "casadi": lambda f: fpik_codegen.load(f, backend="casadi").position(Q),
    "load_solver": lambda f: fpik_codegen.load_solver(f, "tool").solve([1.0, 0.0, 1.0], Q),
}


def test_the_pristine_folder_loads_everywhere(pristine: Path, cache: Path) -> None:
    if not have("gcc") and not have("cc"):
        pytest.skip("no C compiler")
    reference = fpik_codegen.load(pristine).position(Q)
    for name, loader in LOADERS.items():
        if name != "load_solver":
            assert np.allclose(np.asarray(loader(pristine)), reference)
        else:
            loader(pristine)


@needs_cc
@pytest.mark.parametrize("loader", list(LOADERS), ids=list(LOADERS))
@pytest.mark.parametrize("edit", list(EDITS), ids=list(EDITS))
def test_an_edited_manifest_is_refused(copy: Path, cache: Path, edit: str, loader: str) -> None:
    edit_manifest(copy, EDITS[edit])
    with pytest.raises(GeneratedOutputError) as exc:
        LOADERS[loader](copy)
    message = str(exc.value)
    assert "regenerate with fpik-gen" in message and "\n" not in message


@needs_cc
@pytest.mark.parametrize(
    ("file", "loaders"),
    [
        ("tamper_kinematics.py", ["numpy"]),
        ("tamper_kinematics.c", ["c", "load_solver"]),
        ("tamper_kinematics.h", ["c", "load_solver"]),
        ("tamper_solver.c", ["load_solver"]),
        ("tamper_solver_batch.c", ["load_solver"]),
        ("tamper.casadi", ["casadi"]),
        ("tamper_casadi.h", ["casadi"]),
    ],
)
def test_an_edited_file_is_refused(copy: Path, cache: Path, file: str, loaders: list[str]) -> None:
    path = copy / file
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01  # one bit
    path.write_bytes(bytes(data))
    for loader in loaders:
        with pytest.raises(GeneratedOutputError, match="differ from the sha256"):
            LOADERS[loader](copy)


@needs_cc
def test_a_manifest_edited_with_its_header_still_disagrees_with_the_file_hashes(
    copy: Path, cache: Path
) -> None:
    """Editing the manifest and the header line of one file to match is caught by that file's
    sha256 in the (edited) manifest."""
    edit_manifest(copy, lambda m: m.update(precision="float"))
    path = copy / "tamper_kinematics.c"
    text = path.read_text()
    start = text.index("manifest sha256 ") + len("manifest sha256 ")
    path.write_text(text[:start] + "0" * 64 + text[start + 64 :])
    with pytest.raises(GeneratedOutputError):
        LOADERS["c"](copy)


@needs_cc
def test_a_truncated_cached_library_is_rebuilt_not_loaded(pristine: Path, tmp_path: Path) -> None:
    """In fresh processes: the first builds the cache; the library is cut in half (and, in a second
    round, its record removed); the next process must rebuild and compute the right numbers
    instead of dying of SIGBUS."""
    env = {**os.environ, "FPIK_CACHE_DIR": str(tmp_path / "cache")}
    script = (
        "import sys, fpik_codegen\n"
        f"k = fpik_codegen.load({str(pristine)!r}, backend='c')\n"
        f"print(repr(float(k.position({Q!r})[0])))\n"
    )

    def run() -> str:
        result = subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=False
        )
        assert result.returncode == 0, result.stderr
        return result.stdout

    expected = run()
    (library,) = (tmp_path / "cache").rglob("libtamper_kinematics*.so")
    size = library.stat().st_size
    for damage in ("truncate", "no record"):
        if damage == "truncate":
            with open(library, "r+b") as handle:
                handle.truncate(size // 2)
        else:
            library.with_name(library.name + ".sha256").unlink()
        assert not cbuild.verified_library(library)
        assert run() == expected
        assert library.stat().st_size == size and cbuild.verified_library(library)


# -- files that are not what they claim ----------------------------------------------------------

#: a file each loader opens (the one damaged for it)
OPENED = {
    "numpy": "tamper_kinematics.py",
    "c": "tamper_kinematics.c",
    "casadi": "tamper.casadi",
    "load_solver": "tamper_solver.h",
}


def _fifo(path: Path) -> None:
    path.unlink()
    os.mkfifo(path)


def _dev_zero(path: Path) -> None:
    path.unlink()
    path.symlink_to("/dev/zero")


def _outside(path: Path) -> None:
    """The same bytes, but from a file outside the folder (a symbolic link to it)."""
    outside = path.parent.parent / f"outside-{path.name}"
    outside.write_bytes(path.read_bytes())
    path.unlink()
    path.symlink_to(outside)


def _directory(path: Path) -> None:
    path.unlink()
    path.mkdir()


def _huge(path: Path) -> None:
    with open(path, "r+b") as handle:  # sparse: nothing written
        handle.truncate(1 << 30)


NOT_REGULAR: dict[str, tuple[Callable[[Path], None], str]] = {
    "a FIFO": (_fifo, "not a regular file"),
    "a symbolic link to /dev/zero": (_dev_zero, "a symbolic link"),
    "a symbolic link out of the folder": (_outside, "a symbolic link"),
    "a directory": (_directory, "not a regular file"),
    "1 GiB": (_huge, "larger than 256 MiB"),
}


@needs_cc
@pytest.mark.parametrize("loader", list(OPENED), ids=list(OPENED))
@pytest.mark.parametrize("kind", list(NOT_REGULAR), ids=list(NOT_REGULAR))
def test_a_file_that_is_not_a_regular_file_of_the_folder_is_refused(
    copy: Path, cache: Path, loader: str, kind: str
) -> None:
    """Opened without following a link and without waiting for a FIFO's writer, checked to be
    a regular file and read with a size bound: refused at once instead of hanging or reading
    /dev/zero without end, and never read from outside the folder."""
    damage, message = NOT_REGULAR[kind]
    damage(copy / OPENED[loader])
    with pytest.raises(GeneratedOutputError, match=message):
        LOADERS[loader](copy)


@pytest.mark.parametrize("kind", ["a FIFO", "a symbolic link out of the folder"])
def test_a_manifest_that_is_not_a_regular_file_is_refused(copy: Path, kind: str) -> None:
    NOT_REGULAR[kind][0](copy / "manifest.json")
    with pytest.raises(GeneratedOutputError, match=NOT_REGULAR[kind][1]):
        fpik_codegen.load(copy)


def test_a_manifest_naming_files_outside_its_folder_is_refused(copy: Path) -> None:
    """A manifest whose name is ``../elsewhere/tamper`` would name files of another folder; a
    file entry with a path likewise: both are refused as not names of the manifest's shape."""
    elsewhere = copy.parent / "elsewhere"
    elsewhere.mkdir()
    for f in copy.iterdir():
        (elsewhere / f.name).write_bytes(f.read_bytes())
    for f in list(copy.iterdir()):
        if f.name != "manifest.json":
            f.unlink()
    edit_manifest(copy, lambda m: m.update(name="../elsewhere/tamper"))
    with pytest.raises(GeneratedOutputError, match="name: not a valid name"):
        fpik_codegen.load(copy)
    edit_manifest(copy, lambda m: m.update(name="tamper"))
    edit_manifest(
        copy, lambda m: m["files"][0].update(name="../elsewhere/" + m["files"][0]["name"])
    )
    with pytest.raises(GeneratedOutputError, match=r"files\[0\]\.name: not a valid name"):
        fpik_codegen.load(copy)


@needs_cc
def test_a_full_cache_disk_is_the_documented_compile_error(
    copy: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No space left while the library is written into the cache: CompileError (a RuntimeError,
    the documented build failure) naming the cache and FPIK_CACHE_DIR, not a raw OSError."""
    monkeypatch.setenv("FPIK_CACHE_DIR", str(tmp_path / "full-cache"))

    def full(path: Path, content: bytes) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(cbuild, "write_synced", full)
    with pytest.raises(cbuild.CompileError, match="No space left on device.*FPIK_CACHE_DIR"):
        fpik_codegen.load(copy, backend="c")


def test_the_check_is_not_a_signature(copy: Path) -> None:
    """What the documentation says the check does not do: a consistent edit (new bytes and their
    sha256 written into the manifest) loads. The check catches stale and accidentally edited
    output; a generated folder is code, to be loaded only from someone you trust."""
    path = copy / "tamper_kinematics.py"
    path.write_bytes(path.read_bytes() + b"\nEDITED = True\n")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()

    def rehash(manifest: dict[str, Any]) -> None:
        for entry in manifest["files"]:
            if entry["name"] == path.name:
                entry["sha256"] = digest

    edit_manifest(copy, rehash)
    kinematics = fpik_codegen.load(copy)
    assert kinematics.implementation.module.EDITED is True  # type: ignore[attr-defined]
