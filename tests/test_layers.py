"""The package's layers: run time never imports the generator.

``fpik_codegen.runtime`` and ``fpik_codegen.solver`` (and the neutral top-level modules) may import
numpy, ctypes and each other; never ``fpik_codegen.codegen`` or ``fpik_codegen.spec``, and never
sympy, casadi (outside the CasADi backend), jinja2 or yaml. Checked twice: statically over every
import statement, and by running a fresh interpreter that loads generated code and the C tracker.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest
from support.paths import GENERATED, ROOT
from support.tools import require

PACKAGE = ROOT / "fpik_codegen"
RUNTIME_SIDE = [
    "runtime",
    "solver",
    "catalogue.py",
    "manifest.py",
    "manifest_solver.py",
    "settings.py",
    "errors.py",
    "durable.py",
    "plotting.py",
]
GENERATOR = ("fpik_codegen.codegen", "fpik_codegen.spec", "sympy", "jinja2", "yaml")
HEAVY = ("sympy", "casadi", "jinja2", "yaml")


def _imports(path: Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.append(node.module)
    return names


def _runtime_files() -> list[Path]:
    files: list[Path] = []
    for part in RUNTIME_SIDE:
        path = PACKAGE / part
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path]
    return files


@pytest.mark.parametrize("path", _runtime_files(), ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_runtime_module_does_not_import_the_generator(path: Path) -> None:
    bad = [
        name
        for name in _imports(path)
        if any(name == g or name.startswith(g + ".") for g in GENERATOR)
        or (name == "casadi" and path.name != "casadi_backend.py")
    ]
    assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


def test_generator_side_exists_and_is_not_empty() -> None:
    """The static check above must see real files on both sides (a guard against a glob typo)."""
    assert len(_runtime_files()) >= 10
    assert any("sympy" in _imports(p) for p in (PACKAGE / "codegen").rglob("*.py"))


@pytest.mark.compiler
@pytest.mark.slow
def test_loading_generated_code_imports_no_generator(tmp_path: Path) -> None:
    require("gcc")
    script = f"""
import json, sys
import fpik_codegen
top = sorted(m for m in sys.modules if m.split(".")[0] in {HEAVY!r})
kin = fpik_codegen.load({str(GENERATED / "ur5")!r})
kin.position_jacobian([0.1] * 6)
c = fpik_codegen.load({str(GENERATED / "ur5")!r}, backend="c")
c.pose([0.1] * 6)
tracker = fpik_codegen.load_solver({str(GENERATED / "paper_arm")!r}, "tool")
tracker.track([[1.0, 0.2, 1.1]] * 3, [0.0, 0.3, 0.2])
solver = fpik_codegen.FixedPointSolver(kin)
after = sorted(m for m in sys.modules if m.split(".")[0] in {HEAVY!r} or m.startswith(
    ("fpik_codegen.codegen", "fpik_codegen.spec")))
print(json.dumps([top, after]))
"""
    env = {"FPIK_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=False, env=env
    )
    assert result.returncode == 0, result.stderr
    top, after = json.loads(result.stdout.strip().splitlines()[-1])
    assert top == [], f"import fpik_codegen loads {top}"
    assert after == [], f"loading and running generated code loads {after}"


def test_public_names_stay_importable_from_the_top_level() -> None:
    import fpik_codegen

    for name in ("load", "load_solver", "load_arm", "FixedPointSolver", "linear", "saturating"):
        assert callable(getattr(fpik_codegen, name))
    for name in ("SolveResult", "TrackResult", "BatchSolveResult", "Status", "SpecError"):
        assert isinstance(getattr(fpik_codegen, name), type)
    assert sorted(fpik_codegen.__all__) == sorted(dir(fpik_codegen))
    with pytest.raises(AttributeError):
        _ = fpik_codegen.no_such_name
    assert json.dumps(fpik_codegen.__version__)
