"""Writes that survive a crash: a file's content and a folder's entries flushed to the disk
before anything relies on them (the atomic output folder, the cache of compiled libraries).
Standard library only; shared by generation and run time."""

from __future__ import annotations

import os
from pathlib import Path


def write_synced(path: Path, content: bytes, exclusive: bool = False) -> None:
    """Write ``content`` to ``path`` and fsync it (``exclusive``: the file must not exist)."""
    with open(path, "xb" if exclusive else "wb") as handle:
        handle.write(content)
        handle.flush()
        os.fsync(handle.fileno())


def fsync_folder(folder: Path) -> None:
    """fsync ``folder`` itself, so that the entries made in it persist (a no-op where the file
    system cannot open or sync folders)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # not every file system syncs folders
    finally:
        os.close(fd)
