"""``manifest.json``: the typed record of a generated folder, written and read only here.

The generator (:mod:`fpik_codegen.codegen.pipeline`) builds a :class:`Manifest` and serialises it
with :meth:`Manifest.to_json`; the run-time loaders read it back with :func:`read_manifest`, which
validates every field's type and shape and refuses anything else with a
:class:`~fpik_codegen.errors.GeneratedOutputError`. :func:`read_verified` reads a file of the folder
and checks it against the sha256 the manifest records, and the manifest itself against the
sha256 of its content that every generated text file records in its header, so a stale folder
(a file from another run) or one damaged or edited by accident is refused instead of evaluated.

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

import hashlib
import json
import math
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .catalogue import MANIFEST_FILE, WORDS_PATTERN
from .errors import GeneratedOutputError
from .settings import (
    DEFAULT_ITERATIONS,
    GN_DAMPING,
    GN_LIMIT_AVOIDANCE,
    GN_MAX_STEP,
    PAPER_A,
    PAPER_D,
)

FORMAT = 3
#: The header line of every generated text file that ties it to its manifest's content.
CONTENT_LINE = "manifest sha256 {}."
#: Files whose header carries :data:`CONTENT_LINE` (the serialized CasADi functions do not).
TEXT_SUFFIXES = (".py", ".c", ".h")
GENERATOR = "fpik-codegen"
PRECISIONS = ("double", "float")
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
class SolverEntry:
    """A generated solver: its task and its default settings (all JSON-plain values)."""

    name: str
    points: tuple[str, ...]
    variant: str
    weights: tuple[float, ...] | None
    settings: dict[str, Any] = field(default_factory=dict)

    # -- typed accessors of the settings (resolved at generation time) -----------------------------
    @property
    def task(self) -> str:
        """ "points" or "pose"."""
        return str(self.settings.get("task", "points"))

    @property
    def frame(self) -> int | str | None:
        """Pose tasks: the frame as written in the arm file."""
        value = self.settings.get("frame")
        return value if isinstance(value, (int, str)) else None

    @property
    def length(self) -> float | None:
        """Pose tasks: L [m], the distance of the axis points from the frame's origin."""
        value = self.settings.get("length")
        return float(value) if value is not None else None

    @property
    def A(self) -> float:  # noqa: N802 - the paper's name
        return float(self.settings.get("A", PAPER_A))

    @property
    def D(self) -> float:  # noqa: N802
        return float(self.settings.get("D", PAPER_D))

    @property
    def iterations(self) -> int:
        return int(self.settings.get("iterations", DEFAULT_ITERATIONS))

    @property
    def predictor(self) -> str:
        return str(self.settings.get("predictor", "none"))

    @property
    def limits(self) -> str:
        return str(self.settings.get("limits", "ignore"))

    @property
    def method(self) -> str:
        """ "fixed_point" (eq. 1) or "gauss_newton"."""
        return str(self.settings.get("method", "fixed_point"))

    @property
    def damping(self) -> float:
        """Gauss-Newton: lambda_0 [m/rad]."""
        return float(self.settings.get("damping", GN_DAMPING))

    @property
    def max_step(self) -> float:
        """Gauss-Newton: the largest ||dq|| of one iteration [rad]."""
        return float(self.settings.get("max_step", GN_MAX_STEP))

    @property
    def cg_steps(self) -> int:
        """Gauss-Newton: CGLS steps of an iteration's solve (the projection takes twice as many)."""
        return int(self.settings.get("cg_steps", 1))

    @property
    def limit_avoidance(self) -> float:
        """Gauss-Newton: the weight of the joint-limit avoidance in the null space."""
        return float(self.settings.get("limit_avoidance", GN_LIMIT_AVOIDANCE))

    @property
    def null_space(self) -> bool:
        """Gauss-Newton: the task leaves a null space (more joints than task rank)."""
        return bool(self.settings.get("null_space", False))

    @property
    def sigma2_bound(self) -> float | None:
        """S, the bound of sigma_max(J_w)^2 over the joint box (None: plain variant)."""
        value = self.settings.get("sigma2_bound")
        return float(value) if value is not None else None

    @property
    def a_max(self) -> float | None:
        """4 / S: every 0 < -A < a_max is locally stable in the whole box."""
        value = self.settings.get("a_max")
        return float(value) if value is not None else None

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "points": list(self.points),
            "variant": self.variant,
            "weights": list(self.weights) if self.weights is not None else None,
            **self.settings,
        }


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
    precision: str
    emitters: tuple[str, ...]
    functions: tuple[str, ...]
    files: tuple[FileEntry, ...] = ()

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def solver(self, name: str) -> SolverEntry:
        for entry in self.solvers:
            if entry.name == name:
                return entry
        known = ", ".join(s.name for s in self.solvers) or "none"
        raise ValueError(f"unknown solver {name!r} for arm {self.name!r} (solvers: {known})")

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
            "precision": self.precision,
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
        settings makes the manifest disagree with the files it lists."""
        record = self.as_dict()
        del record["files"]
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
    return _parse(_Reader(path), data)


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
        settings = {k: v for k, v in s.items() if k not in ("name", "points", "variant", "weights")}
        _check_settings(r, settings, where)
        solvers.append(
            SolverEntry(
                r.name(s, "name", where, _ARM_NAME),
                names,
                r.get(s, "variant", str, where),
                weights,
                settings,
            )
        )
    precision = r.get(data, "precision", str)
    if precision not in PRECISIONS:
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
        precision=precision,
        emitters=tuple(r.get(data, "emitters", list)),
        functions=tuple(r.get(data, "functions", list)),
        files=tuple(files),
    )


#: Solver settings of the manifest: key -> accepted JSON types (None allowed where listed):
#: those of every solver, then those of each method.
_COMMON: dict[str, tuple[type, ...]] = {
    "method": (str,),
    "task": (str,),
    "frame": (int, str, type(None)),
    "length": (int, float, type(None)),
    "iterations": (int,),
    "predictor": (str,),
    "limits": (str,),
}
_FIXED_POINT: dict[str, tuple[type, ...]] = {
    "A": (int, float),
    "A_source": (str,),
    "D": (int, float),
    "sigma2_bound": (int, float, type(None)),
    "a_max": (int, float, type(None)),
}
_GAUSS_NEWTON: dict[str, tuple[type, ...]] = {
    "damping": (int, float),
    "max_step": (int, float),
    "cg_steps": (int,),
    "limit_avoidance": (int, float),
    "null_space": (bool,),
}
_CHOICES = {
    "method": ("fixed_point", "gauss_newton"),
    "task": ("points", "pose"),
    "predictor": ("none", "linear"),
    "limits": ("clamp", "ignore"),
    "A_source": ("file", "certified", "paper"),
}


def _check_settings(r: _Reader, settings: dict[str, Any], where: str) -> None:
    method = settings.get("method")
    own = _GAUSS_NEWTON if method == "gauss_newton" else _FIXED_POINT
    expected = {**_COMMON, **own}
    for key, kinds in expected.items():
        if key == "method" and key not in settings:
            continue  # folders written before the Gauss-Newton method: eq. 1
        if key not in settings:
            raise r.fail(f"{where}.{key}", "missing")
        value = settings[key]
        if isinstance(value, bool) is not (kinds == (bool,)) or not isinstance(value, kinds):
            raise r.fail(f"{where}.{key}", f"unexpected value {value!r}")
        if key in _CHOICES and value not in _CHOICES[key]:
            raise r.fail(f"{where}.{key}", f"unknown value {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise r.fail(f"{where}.{key}", "not finite")
    if settings["iterations"] < 1:
        raise r.fail(f"{where}.iterations", "expected >= 1")
    if method == "gauss_newton" and not (
        settings["damping"] >= 0 and settings["max_step"] > 0 and settings["cg_steps"] >= 1
    ):
        raise r.fail(f"{where}.damping", "expected damping >= 0, max_step > 0, cg_steps >= 1")
    unknown = sorted(set(settings) - set(expected))
    if unknown:
        raise r.fail(f"{where}.{unknown[0]}", "unknown key")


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
