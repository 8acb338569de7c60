"""The wheel ships the templates, so a non-editable `pip install .` can generate code."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from support.paths import ROOT

TEMPLATE_DIR = ROOT / "templates"
#: each template's path in the wheel: the top-level templates/ installed as fpik_codegen/templates
TEMPLATES = sorted(
    "fpik_codegen/templates/" + p.relative_to(TEMPLATE_DIR).as_posix()
    for p in TEMPLATE_DIR.rglob("*.jinja")
)


pytestmark = [pytest.mark.slow]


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


def test_wheel_ships_the_type_marker_the_schema_the_licence_and_the_metadata(wheel: Path) -> None:
    archive = zipfile.ZipFile(wheel)
    names = set(archive.namelist())
    assert "fpik_codegen/py.typed" in names
    assert "fpik_codegen/spec/arm.schema.json" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    metadata = archive.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    import fpik_codegen  # noqa: PLC0415

    assert f"Version: {fpik_codegen.__version__}\n" in metadata
    assert "License-Expression: MIT" in metadata
    assert "Classifier: Typing :: Typed" in metadata
    assert "Author: fpik-codegen maintainers" in metadata
    assert "Project-URL: Documentation, " in metadata
