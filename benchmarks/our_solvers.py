"""An example arm with a given ``solvers:`` section, generated and compiled once (cached).

:func:`solver_for` reads ``examples/<arm>.yaml``, replaces its ``solvers:`` mapping by
``{name: entry}``, generates the folder with the project's own generator (the same
``generate`` + ``write_output`` as ``fpik-gen``) into the build cache
(``<fpik cache>/arms/<hash>/<arm>``, keyed by the sha256 of the arm text and of the package's
sources, so an edited generator regenerates) and loads the C solver with ``load_solver``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

import fpik_codegen
from fpik_codegen.codegen.output import write_output
from fpik_codegen.codegen.pipeline import generate
from fpik_codegen.runtime.cbuild import cache_dir
from fpik_codegen.spec.loader import parse_arm_text

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def _package_hash() -> str:
    package = Path(fpik_codegen.__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*")):
        if path.is_file() and path.suffix in (".py", ".jinja"):
            digest.update(str(path.relative_to(package)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def arm_text(arm: str, solvers: Mapping[str, Mapping[str, Any]]) -> str:
    """The text of ``examples/<arm>.yaml`` with ``solvers:`` replaced by ``solvers``."""
    data = yaml.safe_load((EXAMPLES / f"{arm}.yaml").read_text(encoding="utf-8"))
    data["solvers"] = {name: dict(entry) for name, entry in solvers.items()}
    return yaml.safe_dump(data, sort_keys=False)


def generated_folder(arm: str, solvers: Mapping[str, Mapping[str, Any]]) -> Path:
    """The generated folder of the arm with ``solvers`` (generated on the first call)."""
    text = arm_text(arm, solvers)
    key = hashlib.sha256(json.dumps([arm, text, _package_hash()]).encode("utf-8")).hexdigest()[:24]
    folder = cache_dir() / "arms" / key / arm
    if not (folder / "manifest.json").is_file():
        spec = parse_arm_text(text, EXAMPLES)  # a urdf: file is relative to examples/
        write_output(generate(spec), folder)
    return folder


def solver_for(arm: str, entry: Mapping[str, Any], name: str = "pose") -> Any:
    """The C solver ``name`` of the arm whose only solver is ``{name: entry}``."""
    return fpik_codegen.load_solver(generated_folder(arm, {name: entry}), name)
