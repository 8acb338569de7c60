"""Writing and checking an output folder. The only module besides the loader that touches disk.

Writes are atomic: files go to a temporary sibling folder which then replaces ``OUT`` by renames,
so a failure never leaves a half-written output. A folder that exists but was not written by
fpik-gen (no manifest.json) is never replaced.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from fpik_codegen.catalogue import MANIFEST_FILE as MANIFEST
from fpik_codegen.codegen.render import RenderedFile
from fpik_codegen.errors import GeneratedOutputError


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


def _owned(out: Path) -> bool:
    manifest = out / MANIFEST
    if not manifest.is_file():
        return False
    try:
        data = json.loads(manifest.read_text(encoding="utf-8"))
    except (OSError, ValueError):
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


def write_output(files: Sequence[RenderedFile], out: Path) -> None:
    """Replace ``out`` by a folder holding exactly ``files``, atomically."""
    _check_target(out)
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=parent))
    try:
        for f in files:
            target = staging / f.name
            with open(target, "wb") as handle:
                handle.write(f.content)
                handle.flush()
                os.fsync(handle.fileno())
        os.chmod(staging, 0o755)
        if out.exists():
            retired = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=parent))
            os.rename(out, retired / out.name)
            try:
                os.rename(staging, out)
            except OSError:
                os.rename(retired / out.name, out)
                raise
            shutil.rmtree(retired, ignore_errors=True)
        else:
            os.rename(staging, out)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


def check_output(files: Sequence[RenderedFile], out: Path) -> Staleness:
    """Compare ``out`` with ``files`` without writing anything."""
    changed, missing = [], []
    for f in files:
        path = out / f.name
        if not path.is_file():
            missing.append(f.name)
        elif path.read_bytes() != f.content:
            changed.append(f.name)
    expected = {f.name for f in files}
    unexpected = []
    if out.is_dir():
        unexpected = sorted(p.name for p in out.iterdir() if p.is_file() and p.name not in expected)
    return Staleness(tuple(changed), tuple(missing), tuple(unexpected))
