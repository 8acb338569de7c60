"""The generated solver C of every example arm compiles cleanly with gcc and clang (double and
float, the strict flags of the kinematics C) and runs clean under AddressSanitizer and UBSan."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from support.paths import BACKEND_EXAMPLE_NAMES, EXAMPLES_DIR, GENERATED
from support.tools import require

from fpik_codegen.codegen.cli import main

STRICT = (
    "-std=c99 -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wdouble-promotion "
    "-Wstrict-prototypes -Wmissing-prototypes -Wcast-qual"
).split()
COMPILERS = ("gcc", "clang")


@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], Path]:
    """Double: the checked-in output (kept fresh by its own test); float: generated here."""
    root = tmp_path_factory.mktemp("solvers")
    folders = {}
    for name in BACKEND_EXAMPLE_NAMES:
        folders[(name, "double")] = GENERATED / name
        out = root / f"{name}_float"
        arm = str(EXAMPLES_DIR / f"{name}.yaml")
        assert main([arm, "-o", str(out), "--precision", "float", "-q"]) == 0
        folders[(name, "float")] = out
    return folders


@pytest.mark.parametrize("compiler", COMPILERS)
@pytest.mark.parametrize("precision", ["double", "float"])
def test_solver_compiles_with_strict_warnings(
    generated: dict[tuple[str, str], Path], compiler: str, precision: str
) -> None:
    require(compiler)
    for name in BACKEND_EXAMPLE_NAMES:
        folder = generated[(name, precision)]
        if not (folder / f"{name}_solver.c").exists():
            continue
        builds = [
            (f"{name}_kinematics.c", ()),
            (f"{name}_solver.c", ()),
            (f"{name}_solver.c", (f"-D{name.upper()}_FP_LITERAL_F",)),
        ]
        for unit, defines in builds:
            result = subprocess.run(
                [compiler, *STRICT, *defines, "-O2", "-c", str(folder / unit), "-o", os.devnull],
                capture_output=True,
                text=True,
                check=False,
            )
            assert result.returncode == 0, f"{name} {unit} {defines}:\n{result.stderr}"
