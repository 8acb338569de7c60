"""Compiling generated C into a shared library, cached by content hash.

The cache lives in ``$FPIK_CACHE_DIR``, else ``$XDG_CACHE_HOME/fpik-codegen``, else
``~/.cache/fpik-codegen``. A library's folder is named by the sha256 of the compiler, its version,
the flags and every source file (name and bytes), so a changed source or compiler gives a new
build and an unchanged one is reused without running the compiler. Builds go to a temporary folder
first and are renamed into place, so concurrent builds never see a half-written library.

The compiler is ``$CC`` if set, else the first of ``cc``, ``gcc``, ``clang`` on ``PATH``.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path

from fpik_codegen.durable import fsync_folder, write_synced

COMPILERS = ("cc", "gcc", "clang")
#: Flags of every shared-library build (before the sources); -lm comes after them.
SHARED_FLAGS = ("-std=c99", "-O2", "-fPIC", "-shared")
#: Added to a build for the machine it runs on (``native=True``): its instruction set (AVX where
#: the CPU has it: the trackers' track_batch runs on vectors there) and no fused multiply-adds,
#: so every result stays the portable build's, rounding for rounding. Not contracting is not
#: enough: gcc 12's SLP vectorizer still pairs ``a * b + c * d`` and ``a * d - c * b`` of scalar
#: code into one fused ``vfmsubadd`` when the CPU has FMA (seen in the trackers' turn), so SLP is
#: off too (the trackers' vectors are written out,
#: :mod:`fpik_codegen.codegen.backends.c_tracker.c_pack`).
NATIVE_FLAGS = ("-march=native", "-ffp-contract=off", "-fno-tree-slp-vectorize")


class CompilerNotFoundError(RuntimeError):
    """No C compiler: set CC or install one (e.g. ``apt-get install gcc``)."""


class CompileError(RuntimeError):
    """The compiler rejected a generated source; the message holds its output."""


def find_compiler() -> list[str]:
    """The compiler command: ``$CC`` (split like a shell would) or the first found on PATH."""
    env = os.environ.get("CC", "").strip()
    if env:
        command = shlex.split(env)
        if shutil.which(command[0]) is None:
            raise CompilerNotFoundError(f"CC={env!r}: {command[0]!r} not found on PATH")
        return command
    for name in COMPILERS:
        path = shutil.which(name)
        if path is not None:
            return [path]
    raise CompilerNotFoundError(
        "no C compiler found (tried $CC, " + ", ".join(COMPILERS) + " on PATH); install one, "
        "e.g. 'apt-get install gcc', or set CC, to use backend='c'"
    )


@cache
def compiler_version(command: tuple[str, ...]) -> str:
    """First line of ``<cc> --version`` (part of the cache key)."""
    try:
        result = subprocess.run(
            [*command, "--version"], capture_output=True, text=True, check=False, timeout=60
        )
    except OSError as exc:
        raise CompilerNotFoundError(f"cannot run {command[0]!r}: {exc}") from None
    lines = (result.stdout or result.stderr).splitlines()
    return lines[0] if lines else ""


@cache
def native_target(command: tuple[str, ...]) -> str | None:
    """What ``-march=native`` selects on this machine (the target options the compiler driver
    passes on: gcc's ``-m...``, clang's target CPU and features), or None if the compiler does not
    take NATIVE_FLAGS. Part of a native build's cache key, so a cache shared between machines
    never hands one a library built for another's CPU."""
    probe = [*command, *NATIVE_FLAGS, "-###", "-x", "c", "-c", os.devnull]
    try:
        result = subprocess.run(probe, capture_output=True, text=True, check=False, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    if result.returncode != 0:
        return None
    options: list[str] = []
    for line in result.stderr.splitlines():
        try:
            words = shlex.split(line)
        except ValueError:
            continue
        for before, word in zip(["", *words], words, strict=False):
            if word.startswith("-m") or before in ("-target-cpu", "-target-feature"):
                options.append(word)
    return " ".join(options)


def cache_dir() -> Path:
    """Where compiled libraries are kept (created on demand)."""
    env = os.environ.get("FPIK_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "fpik-codegen"


def library_suffix() -> str:
    if sys.platform == "darwin":
        return ".dylib"
    if sys.platform == "win32":
        return ".dll"
    return ".so"


def build_key(command: Sequence[str], flags: Sequence[str], sources: Mapping[str, bytes]) -> str:
    digest = hashlib.sha256()
    target = native_target(tuple(command)) if "-march=native" in flags else ""
    for part in (*command, compiler_version(tuple(command)), *flags, target or ""):
        digest.update(part.encode("utf-8") + b"\0")
    for name in sorted(sources):
        digest.update(name.encode("utf-8") + b"\0")
        digest.update(hashlib.sha256(sources[name]).digest())
    return digest.hexdigest()


def _stamp(library: Path) -> Path:
    """Beside each cached library: ``<size> <sha256>`` of its bytes, written once it is in place."""
    return library.with_name(library.name + ".sha256")


def _digest(path: Path) -> str | None:
    try:
        content = path.read_bytes()
    except OSError:
        return None
    return f"{len(content)} {hashlib.sha256(content).hexdigest()}"


def verified_library(library: Path) -> bool:
    """True if ``library`` is in the cache whole: its size and sha256 are those recorded beside it
    when it was built (a truncated or damaged file would crash the process that loads it)."""
    try:
        recorded = _stamp(library).read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return False
    return recorded == _digest(library)


def build_shared_library(
    name: str,
    sources: Mapping[str, bytes],
    compile_units: Sequence[str],
    flags: Sequence[str] = SHARED_FLAGS,
    native: bool = False,
) -> Path:
    """Compile ``compile_units`` (names in ``sources``, which also holds the headers they include)
    into ``lib<name>`` and return its path, reusing a cached build of identical inputs.
    ``native``: for this machine's CPU too (NATIVE_FLAGS after ``flags``, where the compiler
    takes them).

    The cache is written atomically and checked before use: the library is compiled in a
    temporary folder, fsynced and renamed into place, then its size and sha256 are recorded
    beside it (also atomically). A cached library whose bytes do not match that record (cut
    short by a full disk or a crash, damaged, or built by an older fpik-codegen without a record)
    is rebuilt instead of loaded."""
    command = find_compiler()
    if native and native_target(tuple(command)) is not None:
        flags = (*flags, *NATIVE_FLAGS)
    key = build_key(command, flags, sources)
    folder = cache_dir() / key[:32]
    library = folder / f"lib{name}{library_suffix()}"
    if library.is_file() and verified_library(library):
        return library
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CompileError(
            f"cannot create the build cache {folder} ({exc.strerror}); set FPIK_CACHE_DIR to a "
            "writable folder"
        ) from None
    try:
        _build(command, flags, sources, compile_units, folder, library)
    except OSError as exc:  # a full disk or a read-only cache: the documented compile error
        raise CompileError(
            f"cannot write the build cache {folder} ({exc.strerror or exc}); free space there or "
            "set FPIK_CACHE_DIR to a writable folder with space"
        ) from None
    return library


def _build(
    command: Sequence[str],
    flags: Sequence[str],
    sources: Mapping[str, bytes],
    compile_units: Sequence[str],
    folder: Path,
    library: Path,
) -> None:
    """Compile into a temporary folder of ``folder`` and move the library and its record into
    place (OSError if the cache cannot be written)."""
    with tempfile.TemporaryDirectory(prefix="build-", dir=folder) as tmp:
        work = Path(tmp)
        for file_name, content in sources.items():
            (work / file_name).write_bytes(content)
        target = work / library.name
        argv = [*command, *flags, "-o", str(target), *(str(work / u) for u in compile_units)]
        argv.append("-lm")
        try:
            result = subprocess.run(argv, capture_output=True, text=True, check=False, timeout=600)
        except OSError as exc:
            raise CompilerNotFoundError(f"cannot run {command[0]!r}: {exc}") from None
        if result.returncode != 0:
            raise CompileError(
                f"compiling {', '.join(compile_units)} failed (exit {result.returncode}):\n"
                f"{shlex.join(argv)}\n{result.stderr.strip()}"
            )
        built = target.read_bytes()
        write_synced(target, built)
        stamp = work / _stamp(library).name
        write_synced(stamp, f"{len(built)} {hashlib.sha256(built).hexdigest()}\n".encode())
        os.replace(target, library)
        os.replace(stamp, _stamp(library))
        fsync_folder(folder)
