"""The generated solver C of every example arm compiles cleanly with gcc and clang (double and
float, the strict flags of the kinematics C) and runs clean under AddressSanitizer and UBSan."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from support.paths import BACKEND_EXAMPLE_NAMES, EXAMPLES_DIR, GENERATED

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
def test_solver_compiles_with_strict_warnings(generated, compiler: str, precision: str) -> None:
    if shutil.which(compiler) is None:
        pytest.skip(f"{compiler} not installed (apt-get install {compiler})")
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


@pytest.mark.parametrize("compiler", COMPILERS)
def test_embedded_example_runs_clean_under_sanitizers(tmp_path: Path, compiler: str) -> None:
    if shutil.which(compiler) is None or shutil.which("make") is None:
        pytest.skip(f"{compiler} or make not installed")
    flags = "-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g"
    result = subprocess.run(
        [
            "make",
            "-s",
            "-C",
            str(EXAMPLES_DIR / "embedded"),
            f"BUILD={tmp_path}",
            f"FPIK_GEN={sys.executable} -m fpik_codegen",
            f"HOST_CC={compiler} {flags}",
            "host",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "ERROR: AddressSanitizer" not in result.stderr
    assert "runtime error" not in result.stderr
    assert result.stdout.rstrip().endswith("status 1")
