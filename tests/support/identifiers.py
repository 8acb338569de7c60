"""The identifiers the generated code declares or uses itself, read from generated output.

A joint or parameter name becomes a local variable and a struct field of the generated NumPy and
C code; it must not equal any identifier that code has of its own (a parameter ``sc`` redeclared
the solver's turned sin/cos ``sc``). Rather than a hand-kept list, the table
``fpik_codegen/spec/generated_identifiers.py`` that :mod:`fpik_codegen.spec.names` refuses is
derived here from real output: every checked-in folder under ``generated/`` and the probe arms
below, which switch on what the examples do not (float precision, the plain variant, weights, the
linear predictor, a pose task), generated afresh.

An identifier counts unless it is the arm's own (``<arm>_...``, ``<ARM>_...``), a name of the
arm's joints or parameters, a member after ``.`` or ``->`` (a field cannot clash with a local),
a function named after a point (``position_<point>``: the loader's own rule) or in a comment or
string. A prefix numbered with three or more distinct suffixes in one file (``e0``, ``e1``, ...,
the CSE temporaries ``x<k>``) is a family: every ``<prefix><k>`` is reserved.

    python tests/support/identifiers.py          # print the table
    python tests/support/identifiers.py --write  # rewrite the table
"""

from __future__ import annotations

import io
import json
import re
import sys
import tempfile
import tokenize
from collections.abc import Iterable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent
TABLE = ROOT / "fpik_codegen" / "spec" / "generated_identifiers.py"
GENERATED = ROOT / "generated"

#: Arms that switch on the generated code's other branches.
PROBES = {
    "probe_double": """\
name: probe_double
convention: standard
parameters: {L1: 0.4}
joints:
  - {name: j1, d: L1, alpha: -pi/2, limits: [-2, 2]}
  - {name: j2, a: 0.5}
  - {name: j3, type: prismatic, theta: 0.2, limits: [-0.3, 0.3]}
points:
  mid: {frame: 2, offset: [0, 0.1, 0]}
solvers:
  pair: {points: [tool, mid], weights: [1, 0.5], predictor: linear, limits: clamp}
  hand: {pose: tool, length: 0.2}
""",
    "probe_float": """\
name: probe_float
convention: modified
joints:
  - {name: j1, a: 0.3}
  - {name: j2, a: 0.5, alpha: pi/2}
  - {name: j3, a: 0.4}
solvers:
  square: {points: [tool], variant: plain, limits: ignore}
""",
}
PROBE_FLAGS = {"probe_double": [], "probe_float": ["--precision", "float"]}

_C_TOKEN = re.compile(
    r"//[^\n]*|/\*.*?\*/|\"(?:\\.|[^\"\\])*\"|'(?:\\.|[^'\\])*'|->|[A-Za-z_][A-Za-z0-9_]*|\S",
    re.S,
)
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NUMBERED = re.compile(r"([A-Za-z_]+?)([0-9]+)")
_POINT_FUNCTION = re.compile(r"(?:position|jacobian|position_jacobian)_[A-Za-z0-9_]+")


def _c_words(text: str) -> list[str]:
    tokens = _C_TOKEN.findall(text)
    return [
        t
        for before, t in zip(["", *tokens], tokens, strict=False)
        if _WORD.fullmatch(t) and before not in (".", "->")
    ]


def _python_words(text: str) -> list[str]:
    tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    words = []
    for before, token in zip([None, *tokens], tokens, strict=False):
        if token.type != tokenize.NAME:
            continue
        if before is not None and before.type == tokenize.OP and before.string == ".":
            continue
        words.append(token.string)
    return words


def folder_identifiers(folder: Path) -> tuple[set[str], set[str]]:
    """(identifiers, numbered prefixes) of one generated folder's NumPy and C (not CasADi's)."""
    manifest = json.loads((folder / "manifest.json").read_text())
    arm = manifest["name"]
    own = {j["identifier"] for j in manifest["joints"]} | set(manifest["parameters"])
    names: set[str] = set()
    numbered: set[str] = set()
    for path in sorted(folder.iterdir()):
        if "casadi" in path.name:
            continue
        if path.suffix in (".c", ".h"):
            words = _c_words(path.read_text())
        elif path.suffix == ".py":
            words = _python_words(path.read_text())
        else:
            continue
        suffixes: dict[str, set[str]] = {}
        for word in words:
            if word in own or word.startswith((f"{arm}_", f"{arm.upper()}_")):
                continue
            if _POINT_FUNCTION.fullmatch(word):
                continue
            names.add(word)
            match = _NUMBERED.fullmatch(word)
            if match:
                suffixes.setdefault(match.group(1), set()).add(match.group(2))
        numbered |= {prefix for prefix, seen in suffixes.items() if len(seen) >= 3}
    family = re.compile("(?:" + "|".join(map(re.escape, sorted(numbered))) + ")[0-9]+")
    names = {n for n in names if not (numbered and family.fullmatch(n))}
    return names, numbered


def probe_folders(work: Path) -> list[Path]:
    """Generate the probe arms into ``work`` (in-process)."""
    from fpik_codegen.codegen.cli import main

    folders = []
    for name, text in PROBES.items():
        source = work / f"{name}.yaml"
        source.write_text(text)
        out = work / name
        code = main([str(source), "-o", str(out), "-q", *PROBE_FLAGS[name]])
        if code != 0:
            raise RuntimeError(f"probe {name} did not generate (exit {code})")
        folders.append(out)
    return folders


def derive(folders: Iterable[Path]) -> tuple[frozenset[str], frozenset[str]]:
    names: set[str] = set()
    numbered: set[str] = set()
    for folder in folders:
        found, families = folder_identifiers(folder)
        names |= found
        numbered |= families
    family = re.compile("(?:" + "|".join(map(re.escape, sorted(numbered))) + ")[0-9]+")
    return frozenset(n for n in names if not family.fullmatch(n)), frozenset(numbered)


def derive_all() -> tuple[frozenset[str], frozenset[str]]:
    """The table from ``generated/`` and freshly generated probes."""
    with tempfile.TemporaryDirectory(prefix="fpik-identifiers-") as tmp:
        folders = sorted(p for p in GENERATED.iterdir() if (p / "manifest.json").is_file())
        return derive([*folders, *probe_folders(Path(tmp))])


def render(names: frozenset[str], numbered: frozenset[str]) -> str:
    lines = [
        '"""Identifiers of the generated NumPy and C code (do not edit: derived from generated',
        "output by tests/support/identifiers.py; regenerate with",
        "``python tests/support/identifiers.py --write``).",
        "",
        ":data:`IDENTIFIERS`: every identifier the generated code declares or uses outside the",
        "arm's own prefix; :data:`NUMBERED`: prefixes of the numbered families (``<prefix><k>``).",
        '"""',
        "",
        "IDENTIFIERS = frozenset(",
        "    {",
    ]
    lines += [f'        "{name}",' for name in sorted(names)]
    lines += ["    }", ")", "NUMBERED = ("]
    lines += [f'    "{prefix}",' for prefix in sorted(numbered)]
    lines += [")", ""]
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    sys.path.insert(0, str(ROOT))
    text = render(*derive_all())
    if "--write" in argv:
        TABLE.write_text(text)
        print(f"wrote {TABLE}")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
