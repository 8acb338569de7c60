"""Writing and checking an output folder. The only module besides the loader that touches disk.

Writes are atomic: at every instant ``OUT`` is the old complete folder or the new one, or, after a
crash at the one unavoidable moment, missing with the old folder kept beside it, which the next
write or ``--check`` puts back first (:func:`recover`). The steps of :func:`write_output`:

1. :func:`recover`: an interrupted earlier run left ``.<OUT>.new-<pid>-<token>`` (a staging
   folder) or ``.<OUT>.old-<pid>-<token>`` (the retired old folder). If ``OUT`` is missing, the
   retired folder becomes ``OUT`` again; then every such folder of a process that no longer runs
   is deleted. Folders of running processes (a concurrent fpik-gen) are left alone.
2. Every file is written and fsynced into a new staging folder, which is fsynced too.
3. The staging folder and ``OUT`` are swapped in one atomic ``renameat2(RENAME_EXCHANGE)`` where
   the system has it (Linux); elsewhere ``OUT`` is renamed to the retired name and the staging
   folder to ``OUT``, two renames between which ``OUT`` is missing (step 1 of the next run
   restores it). The parent folder is fsynced.
4. The old folder is deleted.

A failure in 2 or 3 (disk full, permissions) deletes the staging folder and leaves ``OUT`` as it
was. A folder that exists but was not written by fpik-gen (no fpik-codegen manifest.json) is never
replaced, and only folders named as above are ever restored or deleted.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import re
import secrets
import shutil
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from fpik_codegen.catalogue import MANIFEST_FILE as MANIFEST
from fpik_codegen.codegen.render import RenderedFile
from fpik_codegen.durable import fsync_folder, write_synced
from fpik_codegen.errors import GeneratedOutputError
from fpik_codegen.manifest import MAX_MANIFEST_BYTES, read_file


@dataclass(frozen=True)
class Staleness:
    """Differences between an output folder and what would be generated."""

    changed: tuple[str, ...]
    missing: tuple[str, ...]
    unexpected: tuple[str, ...]

    @property
    def up_to_date(self) -> bool:
        return not (self.changed or self.missing or self.unexpected)

    def lines(self) -> list[str]:
        return (
            [f"stale: {name} (differs)" for name in self.changed]
            + [f"stale: {name} (missing)" for name in self.missing]
            + [f"stale: {name} (not generated any more)" for name in self.unexpected]
        )


def _existing(path: Path, size: int) -> bytes | None:
    """The bytes of an existing output file, or None if it is not a regular file of the folder
    (a symbolic link, a FIFO) or longer than ``size`` (then it differs anyway)."""
    try:
        return read_file(path, size)
    except OSError:
        return None


def _owned(out: Path) -> bool:
    manifest = out / MANIFEST
    if not manifest.is_file():
        return False
    try:
        data = json.loads(read_file(manifest, MAX_MANIFEST_BYTES).decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        return False
    return isinstance(data, dict) and data.get("generator") == "fpik-codegen"


def _check_target(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise GeneratedOutputError(f"{out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not _owned(out):
        raise GeneratedOutputError(
            f"{out}: folder exists, is not empty and was not written by fpik-gen "
            "(no fpik-codegen manifest.json); choose another -o folder"
        )


# -- the sibling folders of an interrupted write ---------------------------------------------------


def _sibling(out: Path, kind: str) -> Path:
    """A fresh name ``.<OUT>.<kind>-<pid>-<token>`` next to ``out`` (not created)."""
    return out.parent / f".{out.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}"


def _leftovers(out: Path) -> list[tuple[str, int, Path]]:
    """(kind, pid, path) of the staging and retired folders of ``out`` in its parent, sorted."""
    pattern = re.compile(rf"\.{re.escape(out.name)}\.(new|old)-([0-9]+)-[0-9a-f]+")
    found = []
    try:
        entries = list(out.parent.iterdir())
    except OSError:
        return []
    for entry in entries:
        match = pattern.fullmatch(entry.name)
        if match and entry.is_dir() and not entry.is_symlink():
            found.append((match.group(1), int(match.group(2)), entry))
    return sorted(found, key=lambda item: item[2].name)


def _running(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # someone else's process: assume it is a writer at work
    return True


def recover(out: str | Path) -> None:
    """Finish what an interrupted write of ``out`` left behind (module docstring, step 1)."""
    out = Path(out)
    stale = [(kind, path) for kind, pid, path in _leftovers(out) if not _running(pid)]
    if not out.exists():
        for kind, path in stale:
            if kind == "old" and _owned(path):
                os.rename(path, out)  # the old folder was retired and the new one never landed
                stale.remove((kind, path))
                break
    for _, path in stale:
        shutil.rmtree(path, ignore_errors=True)


# -- the swap --------------------------------------------------------------------------------------

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _renameat2() -> Callable[..., int] | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        function = libc.renameat2
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p]
    function.argtypes += [ctypes.c_uint]
    function.restype = ctypes.c_int
    return function


def exchange(a: Path, b: Path) -> bool:
    """Swap the folders ``a`` and ``b`` in one atomic step; False if the system cannot."""
    function = _renameat2()
    if function is None:
        return False
    rc = function(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False  # an old kernel or a file system without the flag
    raise OSError(code, os.strerror(code), str(a), None, str(b))


def write_folder(files: Sequence[RenderedFile], folder: Path) -> None:
    """Create ``folder`` holding ``files``, each written and fsynced, then the folder fsynced
    (the staging step of :func:`write_output`; tests replace it to inject faults)."""
    folder.mkdir(mode=0o755)
    for f in files:
        write_synced(folder / f.name, f.content, exclusive=True)
    os.chmod(folder, 0o755)
    fsync_folder(folder)


def write_output(files: Sequence[RenderedFile], out: Path) -> None:
    """Replace ``out`` by a folder holding exactly ``files``, atomically (module docstring)."""
    out = Path(out)
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    recover(out)
    _check_target(out)
    staging = _sibling(out, "new")
    try:
        write_folder(files, staging)
        if not out.exists():
            os.rename(staging, out)
        elif exchange(staging, out):
            pass  # staging now holds the old folder, deleted below
        else:
            retired = _sibling(out, "old")
            os.rename(out, retired)
            try:
                os.rename(staging, out)
            except OSError:
                os.rename(retired, out)
                raise
            shutil.rmtree(retired, ignore_errors=True)
        fsync_folder(parent)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


def check_output(files: Sequence[RenderedFile], out: Path) -> Staleness:
    """Compare ``out`` with ``files``; writes nothing but finishes an interrupted write first."""
    out = Path(out)
    recover(out)
    changed, missing = [], []
    for f in files:
        path = out / f.name
        if not path.is_file():
            missing.append(f.name)
        elif _existing(path, len(f.content)) != f.content:
            changed.append(f.name)
    expected = {f.name for f in files}
    unexpected = []
    if out.is_dir():
        unexpected = sorted(p.name for p in out.iterdir() if p.is_file() and p.name not in expected)
    return Staleness(tuple(changed), tuple(missing), tuple(unexpected))
