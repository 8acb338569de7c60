"""The wheel ships the templates, so a non-editable `pip install .` can generate code."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from support.paths import ROOT

TEMPLATE_DIR = ROOT / "fpik_codegen" / "codegen" / "templates"
TEMPLATES = sorted(p.relative_to(ROOT).as_posix() for p in TEMPLATE_DIR.rglob("*.jinja"))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    result = subprocess.run(
        [sys.executable, "-m", "build", "--wheel", "--outdir", str(out), str(ROOT)],
        capture_output=True,
        text=True,
        check=False,
    )
    if result.returncode != 0:
        pytest.fail(f"wheel build failed:\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}")
    (path,) = out.glob("*.whl")
    return path


def test_wheel_contains_every_template(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    assert TEMPLATES, "no templates found in the source tree"
    for template in TEMPLATES:
        assert template in names


def test_wheel_contains_every_module_and_the_command(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    sources = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "fpik_codegen").rglob("*.py"))
    for source in sources:
        assert source in names
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    assert (
        "fpik-gen = fpik_codegen.codegen.cli:main"
        in zipfile.ZipFile(wheel).read(entry_points).decode()
    )
