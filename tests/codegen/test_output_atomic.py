"""The atomic write of an output folder: a process killed (SIGKILL) at any step, or an I/O error,
leaves OUT as the old or the new complete folder, or missing with the old one kept beside it; the
next write or --check restores it, and no ``.<OUT>.new-*`` / ``.<OUT>.old-*`` folder is left."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest

from fpik_codegen import durable
from fpik_codegen.codegen import output
from fpik_codegen.codegen.output import check_output, recover, write_output
from fpik_codegen.codegen.render import RenderedFile

pytestmark = [pytest.mark.slow]


def version(tag: str) -> list[RenderedFile]:
    """A complete folder: a few files and an fpik-codegen manifest (written last)."""
    manifest = json.dumps({"generator": "fpik-codegen", "tag": tag}).encode()
    files = [RenderedFile(f"f{i}.txt", f"{tag} {i}\n".encode() * 100) for i in range(5)]
    return [*files, RenderedFile("manifest.json", manifest)]


OLD, NEW = version("old"), version("new")


def contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def as_dict(files: list[RenderedFile]) -> dict[str, bytes]:
    return {f.name: f.content for f in files}


def leftovers(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}."))


# What the killed child runs: the old folder is in place; it writes the new one and kills itself
# (SIGKILL: no cleanup, no finally) at the patched step.
CHILD = textwrap.dedent(
    """
    import json, os, signal, sys
    from pathlib import Path
    from fpik_codegen.codegen import output
    from fpik_codegen.codegen.render import RenderedFile

    out, step = Path(sys.argv[1]), sys.argv[2]
    files = [RenderedFile(n, c.encode("latin-1")) for n, c in json.loads(sys.argv[3])]

    def die():
        os.kill(os.getpid(), signal.SIGKILL)

    real_rename, real_exchange, real_write = os.rename, output.exchange, output.write_folder
    renames = []

    def rename(a, b):
        renames.append((a, b))
        if step == "between renames" and len(renames) == 2:
            die()
        real_rename(a, b)
        if step == "after renames" and len(renames) == 2:
            die()

    def exchange(a, b):
        if step == "before exchange":
            die()
        if step.endswith("renames"):
            return False  # the two-rename path of systems without renameat2
        done = real_exchange(a, b)
        if step == "after exchange":
            die()
        return done

    def write_folder(files, folder):
        if step == "while staging":
            real_write(files[:2], folder)
            die()
        real_write(files, folder)

    output.os.rename = rename
    output.exchange = exchange
    output.write_folder = write_folder
    output.write_output(files, out)
    """
)

STEPS = [
    ("while staging", "old"),
    ("before exchange", "old"),
    ("after exchange", "new"),
    ("between renames", None),  # OUT missing: the one window, restored by the next run
    ("after renames", "new"),
]


@pytest.mark.parametrize(("step", "expected"), STEPS, ids=[s for s, _ in STEPS])
@pytest.mark.parametrize("then", ["write", "check", "recover"])
def test_sigkill_at_every_step_leaves_old_or_new_and_the_next_run_cleans_up(
    tmp_path: Path, step: str, expected: str | None, then: str
) -> None:
    if step == "after exchange" and not output.exchange(tmp_path, tmp_path):
        pytest.skip("no renameat2(RENAME_EXCHANGE) here")
    out = tmp_path / "out"
    write_output(OLD, out)
    payload = json.dumps([(f.name, f.content.decode("latin-1")) for f in NEW])
    child = subprocess.run(
        [sys.executable, "-c", CHILD, str(out), step, payload], capture_output=True, check=False
    )
    assert child.returncode == -signal.SIGKILL, child.stderr.decode()
    if expected is None:
        assert not out.exists()
        retired = [p for p in out.parent.iterdir() if p.name.startswith(".out.old-")]
        assert len(retired) == 1 and contents(retired[0]) == as_dict(OLD)
    else:
        assert contents(out) == as_dict(OLD if expected == "old" else NEW)
    assert leftovers(out), "the killed run left its staging or retired folder"

    if then == "write":
        write_output(NEW, out)
        assert contents(out) == as_dict(NEW)
    elif then == "check":
        staleness = check_output(NEW, out)
        assert staleness.up_to_date == (expected == "new")
        assert contents(out) == as_dict(NEW if expected == "new" else OLD)
    else:
        recover(out)
        assert contents(out) == as_dict(NEW if expected == "new" else OLD)
    assert leftovers(out) == []


def test_the_two_rename_path_without_renameat2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(output, "exchange", lambda a, b: False)
    out = tmp_path / "out"
    write_output(OLD, out)
    write_output(NEW, out)
    assert contents(out) == as_dict(NEW) and leftovers(out) == []


def test_disk_full_while_writing_leaves_out_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    write_output(OLD, out)
    real_open = open
    calls = []

    def full(path: Any, mode: str = "r", *args: Any, **kwargs: Any) -> Any:  # as open()
        calls.append(path)
        if "x" in mode and len(calls) == 3:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real_open(path, mode, *args, **kwargs)

    monkeypatch.setattr(durable, "open", full, raising=False)  # where files are written
    with pytest.raises(OSError, match="No space left"):
        write_output(NEW, out)
    assert contents(out) == as_dict(OLD) and leftovers(out) == []


@pytest.mark.parametrize("path", ["exchange", "renames"])
def test_a_failing_rename_leaves_out_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, path: str
) -> None:
    out = tmp_path / "out"
    write_output(OLD, out)
    real_rename = os.rename

    def failing(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> None:
        if Path(str(a)).name.startswith(".out.new-"):
            raise OSError(errno.EIO, "Input/output error", str(a))
        real_rename(a, b)

    def failing_exchange(a: Path, b: Path) -> bool:
        raise OSError(errno.EIO, "Input/output error", str(a))

    monkeypatch.setattr(os, "rename", failing)
    if path == "exchange":
        monkeypatch.setattr(output, "exchange", failing_exchange)
    else:
        monkeypatch.setattr(output, "exchange", lambda a, b: False)
    with pytest.raises(OSError, match="Input/output error"):
        write_output(NEW, out)
    assert contents(out) == as_dict(OLD) and leftovers(out) == []


def test_a_running_writers_folders_are_left_alone(tmp_path: Path) -> None:
    out = tmp_path / "out"
    write_output(OLD, out)
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        busy = tmp_path / f".out.new-{sleeper.pid}-0123abcd"
        busy.mkdir()
        dead = tmp_path / ".out.new-999999999-0123abcd"  # no such process
        dead.mkdir()
        write_output(NEW, out)
        assert busy.is_dir() and not dead.exists()
    finally:
        sleeper.kill()
        sleeper.wait()
    recover(out)
    assert leftovers(out) == []


def test_only_an_fpik_folder_is_restored(tmp_path: Path) -> None:
    """A stranger's folder that happens to match the naming is not made OUT."""
    out = tmp_path / "out"
    stranger = tmp_path / ".out.old-999999999-0123abcd"
    stranger.mkdir()
    (stranger / "notes.txt").write_text("mine")
    recover(out)
    assert not out.exists()
