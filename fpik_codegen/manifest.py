"""``manifest.json``: the typed record of a generated folder, written and read only here.

The generator (:mod:`fpik_codegen.codegen.pipeline`) builds a :class:`Manifest` and serialises it
with :meth:`Manifest.to_json`; the run-time loaders read it back with :func:`read_manifest`, which
validates every field's type and shape and refuses anything else with a
:class:`~fpik_codegen.errors.GeneratedOutputError`. :func:`read_verified` reads a file of the folder
and checks it against the sha256 the manifest records, and the manifest itself against the
sha256 of its content that every generated text file records in its header, so a stale folder
(a file from another run) or one damaged or edited by accident is refused instead of evaluated.
The solver entries are typed once, when read (:mod:`.manifest_solver`); ``emitters`` records
what ``fpik-gen --emit`` chose, and :meth:`Manifest.require` refuses a backend left out.

What the check is not: a signature. Anyone who can write the folder can also write matching
hashes into ``manifest.json`` and the headers, and the folder then loads whatever it holds (a
generated folder is code: the NumPy module is executed, the C is compiled and called). Load only
folders you trust, as you would import only Python packages you trust.

Every file is read by :func:`read_file`: opened without following a symbolic link and without
blocking, then checked to be a regular file (not a FIFO, a device or a socket) of at most
:data:`MAX_FILE_BYTES`, and read with that bound. The names of the files come from the catalogue
and the arm name, which must have the shape of an arm name (:data:`~.catalogue.WORDS_PATTERN`),
so every file opened is inside the folder. Importing this module loads only the standard library.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .catalogue import (
    BACKEND_EMITTERS,
    EMITTER_NAMES,
    MANIFEST_FILE,
    WORDS_PATTERN,
    backends_of,
)
from .errors import GeneratedOutputError
from .manifest_solver import FixedPointEntry, GaussNewtonEntry, SolverEntry, parse_solver
from .settings import Precision

__all__ = [
    "FileEntry",
    "FixedPointEntry",
    "GaussNewtonEntry",
    "JointEntry",
    "Manifest",
    "PointEntry",
    "SolverEntry",
    "parse_manifest",
    "read_file",
    "read_manifest",
    "read_verified",
]

FORMAT = 3
#: The header line of every generated text file that ties it to its manifest's content.
CONTENT_LINE = "manifest sha256 {}."
#: Files whose header carries :data:`CONTENT_LINE` (the serialized CasADi functions do not).
TEXT_SUFFIXES = (".py", ".c", ".h")
GENERATOR = "fpik-codegen"
JOINT_TYPES = ("revolute", "prismatic")
#: Largest generated file read [bytes] (the largest real arm's is below 1 MB).
MAX_FILE_BYTES = 256 * 1024 * 1024
#: Largest manifest read [bytes].
MAX_MANIFEST_BYTES = 16 * 1024 * 1024
_ARM_NAME = re.compile(WORDS_PATTERN)
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_FILE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


class _NotRegular(OSError):
    """A path of the folder that is not a regular file (a FIFO, a device, a symbolic link)."""


def read_file(path: Path, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them: never follows a
    symbolic link (``O_NOFOLLOW``), never waits for a FIFO's writer (``O_NONBLOCK``), refuses
    anything but a regular file, and never reads more than ``limit + 1`` bytes.
    ``FileNotFoundError``, ``_NotRegular`` (an ``OSError``) or another ``OSError`` on failure."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    flags |= getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    if os.path.islink(path):  # O_NOFOLLOW's ELOOP, where the platform lacks it
        raise _NotRegular(f"{path}: a symbolic link, not a generated file")
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if exc.errno in (getattr(os, "ELOOP", -1), getattr(os, "EMLINK", -1)):
            raise _NotRegular(f"{path}: a symbolic link, not a generated file") from None
        raise
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise _NotRegular(f"{path}: not a regular file (a FIFO, device or socket)")
        if info.st_size > limit:
            raise _NotRegular(f"{path}: larger than {limit >> 20} MiB, not a generated file")
        chunks: list[bytes] = []
        size = 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > limit:
        raise _NotRegular(f"{path}: larger than {limit >> 20} MiB, not a generated file")
    return b"".join(chunks)


@dataclass(frozen=True)
class JointEntry:
    name: str  #: as written in the arm file or URDF
    identifier: str  #: the name used in generated code
    type: str  #: "revolute" | "prismatic"
    limits: tuple[float, float]  #: (-inf, inf) where unlimited


@dataclass(frozen=True)
class PointEntry:
    name: str
    frame: int | str
    offset: tuple[str, str, str]


@dataclass(frozen=True)
class FileEntry:
    name: str
    sha256: str


@dataclass(frozen=True)
class Manifest:
    name: str
    generator_version: str
    spec_sha256: str
    source: str  #: "dh standard", "dh modified" or "urdf"
    joints: tuple[JointEntry, ...]
    points: tuple[PointEntry, ...]
    parameters: dict[str, float]
    solvers: tuple[SolverEntry, ...]
    precision: Precision
    #: the emitters run (:data:`~.catalogue.EMITTER_NAMES`, in that order; ``fpik-gen --emit``)
    emitters: tuple[str, ...]
    functions: tuple[str, ...]
    files: tuple[FileEntry, ...] = ()
    #: the content's sha256 as read (:func:`read_manifest`): what the headers must record
    recorded_sha256: str | None = field(default=None, compare=False, repr=False)

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def solver(self, name: str) -> SolverEntry:
        for entry in self.solvers:
            if entry.name == name:
                return entry
        known = ", ".join(s.name for s in self.solvers) or "none"
        raise ValueError(f"unknown solver {name!r} for arm {self.name!r} (solvers: {known})")

    @property
    def backends(self) -> tuple[str, ...]:
        """The ``fpik-gen --emit`` backends whose every emitter ran, in output order."""
        return backends_of(self.emitters)

    def require(self, emitter: str, folder: str | Path, what: str | None = None) -> None:
        """ValueError unless the emitter ``emitter`` (:data:`~.catalogue.EMITTER_NAMES`) ran for
        ``folder``: it names what is missing (``what``, default: the backend) and the
        ``fpik-gen --emit`` that writes it."""
        if emitter in self.emitters:
            return
        backend = next((b for b, own in BACKEND_EMITTERS.items() if emitter in own), emitter)
        chosen = self.backends
        wanted = [b for b in BACKEND_EMITTERS if b in chosen or b == backend]
        held = f"--emit {','.join(chosen)}" if chosen else "no backend"
        raise ValueError(
            f"{Path(folder)}: no {what or f'{backend} backend'} here: arm {self.name!r} was "
            f"generated with {held}; regenerate it with fpik-gen ARM.yaml --emit "
            f"{','.join(wanted)}"
        )

    def file_hash(self, name: str) -> str | None:
        for entry in self.files:
            if entry.name == name:
                return entry.sha256
        return None

    def as_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "generator": GENERATOR,
            "generator_version": self.generator_version,
            "name": self.name,
            "spec_sha256": self.spec_sha256,
            "source": self.source,
            "n_joints": self.n_joints,
            "joints": [
                {
                    "name": j.name,
                    "identifier": j.identifier,
                    "type": j.type,
                    "limits": [_json_limit(v) for v in j.limits],
                }
                for j in self.joints
            ],
            "points": [
                {"name": p.name, "frame": p.frame, "offset": list(p.offset)} for p in self.points
            ],
            "parameters": dict(self.parameters),
            "solvers": [s.as_dict() for s in self.solvers],
            "precision": self.precision.value,
            "emitters": list(self.emitters),
            "functions": list(self.functions),
            "files": [{"name": f.name, "sha256": f.sha256} for f in self.files],
        }

    def to_json(self) -> bytes:
        return (json.dumps(self.as_dict(), indent=2) + "\n").encode("utf-8")

    def content_sha256(self) -> str:
        """The sha256 of everything the manifest states except its list of files, in its own
        order (so a reordering of the parameters counts). Every generated text file records it
        in its header (:data:`CONTENT_LINE`), and :func:`read_verified` compares: an edit of
        ``n_joints``, the precision, the parameters or their order, the functions or a solver's
        settings makes the manifest disagree with the files it lists. A manifest read from a
        folder gives the hash of what it holds as written (:attr:`recorded_sha256`)."""
        if self.recorded_sha256 is not None:
            return self.recorded_sha256
        return _content_sha256(self.as_dict())


def _content_sha256(data: dict[str, Any]) -> str:
    """The sha256 of a manifest's JSON record without its list of files."""
    record = {key: value for key, value in data.items() if key != "files"}
    text = json.dumps(record, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def _json_limit(value: float) -> float | str:
    return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")


# -- reading ---------------------------------------------------------------------------------------


class _Reader:
    """Typed access to the decoded JSON, every failure a GeneratedOutputError naming the field."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, where: str, problem: str) -> GeneratedOutputError:
        return GeneratedOutputError(
            f"{self.path}: {where}: {problem}; the folder is damaged or was edited, "
            "regenerate it with fpik-gen"
        )

    def get(self, data: Any, key: str, kind: type | tuple[type, ...], where: str = "") -> Any:
        where = f"{where}.{key}" if where else key
        if not isinstance(data, dict) or key not in data:
            raise self.fail(where, "missing")
        value = data[key]
        if isinstance(value, bool) and bool not in (kind if isinstance(kind, tuple) else (kind,)):
            raise self.fail(where, f"expected {_kind_name(kind)}, got a boolean")
        if not isinstance(value, kind):
            raise self.fail(where, f"expected {_kind_name(kind)}, got {type(value).__name__}")
        return value

    def name(
        self, data: Any, key: str, where: str = "", shape: re.Pattern[str] | None = None
    ) -> str:
        value: str = self.get(data, key, str, where)
        valid = bool(value) and value.isprintable() and len(value) <= 256
        if not valid or (shape is not None and shape.fullmatch(value) is None):
            raise self.fail(f"{where}.{key}" if where else key, "not a valid name")
        return value

    def number(self, value: Any, where: str) -> float:
        if isinstance(value, str) and value in ("inf", "-inf"):
            return float(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(where, "expected a number")
        return float(value)


def _kind_name(kind: type | tuple[type, ...]) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join(k.__name__ for k in kinds)


def read_manifest(out: str | Path) -> Manifest:
    """Read and validate ``OUT/manifest.json``."""
    folder = Path(out)
    path = folder / MANIFEST_FILE
    try:
        raw = read_file(path, MAX_MANIFEST_BYTES)
    except FileNotFoundError:
        raise GeneratedOutputError(
            f"{folder}: no {MANIFEST_FILE}; expected a folder written by fpik-gen ARM.yaml -o {out}"
        ) from None
    except _NotRegular as exc:
        raise GeneratedOutputError(f"{exc}; regenerate the folder with fpik-gen") from None
    except OSError as exc:
        raise GeneratedOutputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise GeneratedOutputError(f"{path}: not a readable JSON manifest ({exc})") from None
    if not isinstance(data, dict) or data.get("generator") != GENERATOR:
        raise GeneratedOutputError(f"{path}: not an fpik-codegen manifest")
    if data.get("format") != FORMAT:
        raise GeneratedOutputError(
            f"{path}: manifest format {data.get('format')!r}, this fpik-codegen reads "
            f"{FORMAT}; regenerate with fpik-gen"
        )
    return parse_manifest(data, path)


def parse_manifest(data: dict[str, Any], path: str | Path) -> Manifest:
    """The manifest of the decoded JSON ``data`` (read from ``path``), every field validated."""
    manifest = _parse(_Reader(Path(path)), data)
    try:
        recorded = _content_sha256(data)
    except ValueError as exc:  # a NaN anywhere: not what fpik-gen writes
        raise GeneratedOutputError(f"{path}: not a valid manifest ({exc})") from None
    return dataclasses.replace(manifest, recorded_sha256=recorded)


def _parse(r: _Reader, data: dict[str, Any]) -> Manifest:
    joints = []
    for i, j in enumerate(r.get(data, "joints", list)):
        where = f"joints[{i}]"
        kind = r.get(j, "type", str, where)
        if kind not in JOINT_TYPES:
            raise r.fail(f"{where}.type", f"unknown joint type {kind!r}")
        limits = r.get(j, "limits", list, where)
        if len(limits) != 2:
            raise r.fail(f"{where}.limits", "expected [lower, upper]")
        lower, upper = (r.number(v, f"{where}.limits") for v in limits)
        joints.append(
            JointEntry(
                r.name(j, "name", where),
                r.name(j, "identifier", where, _IDENTIFIER),
                kind,
                (lower, upper),
            )
        )
    n = r.get(data, "n_joints", int)
    if n != len(joints) or n < 1:
        raise r.fail("n_joints", f"{n} does not match the {len(joints)} joints listed")
    points = []
    for i, p in enumerate(r.get(data, "points", list)):
        where = f"points[{i}]"
        offset = r.get(p, "offset", list, where)
        if len(offset) != 3 or not all(isinstance(v, str) for v in offset):
            raise r.fail(f"{where}.offset", "expected three strings")
        points.append(
            PointEntry(
                r.name(p, "name", where, _ARM_NAME),
                r.get(p, "frame", (int, str), where),
                tuple(offset),
            )
        )
    parameters = {}
    for key, value in r.get(data, "parameters", dict).items():
        if _IDENTIFIER.fullmatch(key) is None:
            raise r.fail(f"parameters.{key[:60]!r}", "not a valid name")
        number = r.number(value, f"parameters.{key}")
        if not math.isfinite(number):
            raise r.fail(f"parameters.{key}", "not finite")
        parameters[str(key)] = number
    solvers = []
    for i, s in enumerate(r.get(data, "solvers", list)):
        where = f"solvers[{i}]"
        names = tuple(r.get(s, "points", list, where))
        if not all(isinstance(v, str) for v in names):
            raise r.fail(f"{where}.points", "expected names")
        weights = s.get("weights") if isinstance(s, dict) else None
        if weights is not None:
            if not isinstance(weights, list) or len(weights) != len(names):
                raise r.fail(f"{where}.weights", "expected one number per point")
            weights = tuple(r.number(w, f"{where}.weights") for w in weights)
        name = r.name(s, "name", where, _ARM_NAME)
        solvers.append(parse_solver(r.fail, s, where, name, names, weights))
    precision = r.get(data, "precision", str)
    if precision not in [p.value for p in Precision]:
        raise r.fail("precision", f"unknown precision {precision!r}")
    files = []
    for i, f in enumerate(r.get(data, "files", list)):
        digest = r.get(f, "sha256", str, f"files[{i}]")
        files.append(FileEntry(r.name(f, "name", f"files[{i}]", _FILE_NAME), digest))
    return Manifest(
        name=r.name(data, "name", "", _ARM_NAME),
        generator_version=r.get(data, "generator_version", str),
        spec_sha256=r.get(data, "spec_sha256", str),
        source=r.get(data, "source", str),
        joints=tuple(joints),
        points=tuple(points),
        parameters=parameters,
        solvers=tuple(solvers),
        precision=Precision(precision),
        emitters=_emitters(r, data),
        functions=tuple(r.get(data, "functions", list)),
        files=tuple(files),
    )


def _emitters(r: _Reader, data: dict[str, Any]) -> tuple[str, ...]:
    """The emitters run; all of them where the manifest does not say (the field is older)."""
    if "emitters" not in data:
        return EMITTER_NAMES
    names = r.get(data, "emitters", list)
    for i, name in enumerate(names):
        if name not in EMITTER_NAMES:
            raise r.fail(f"emitters[{i}]", f"unknown emitter {name!r}")
    if len(set(names)) != len(names):
        raise r.fail("emitters", "an emitter is listed twice")
    return tuple(e for e in EMITTER_NAMES if e in names)


def read_verified(folder: str | Path, manifest: Manifest, name: str) -> bytes:
    """The bytes of ``folder/name``, checked against the sha256 the manifest records."""
    path = Path(folder) / name
    if _FILE_NAME.fullmatch(name) is None:  # a plain name: the file is inside the folder
        raise GeneratedOutputError(f"{path}: not a file name of a generated folder")
    expected = manifest.file_hash(name)
    if expected is None:
        raise GeneratedOutputError(f"{path}: not listed in the manifest; regenerate with fpik-gen")
    try:
        content = read_file(path)
    except FileNotFoundError:
        raise GeneratedOutputError(f"{path}: missing; regenerate with fpik-gen") from None
    except _NotRegular as exc:
        raise GeneratedOutputError(f"{exc}; regenerate the folder with fpik-gen") from None
    except OSError as exc:
        raise GeneratedOutputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if hashlib.sha256(content).hexdigest() != expected:
        raise GeneratedOutputError(
            f"{path}: contents differ from the sha256 in {MANIFEST_FILE} (edited or damaged); "
            "regenerate with fpik-gen"
        )
    if name.endswith(TEXT_SUFFIXES):
        line = CONTENT_LINE.format(manifest.content_sha256()).encode("ascii")
        if line not in content[:2048]:
            raise GeneratedOutputError(
                f"{Path(folder) / MANIFEST_FILE}: does not match the files it lists ({name} was "
                "generated with a manifest of other content: edited or damaged, or written by an "
                "older fpik-gen); regenerate with fpik-gen"
            )
    return content
