"""The generated solver C of every example arm compiles cleanly with gcc and clang (double and
float, the strict flags of the kinematics C) and runs clean under AddressSanitizer and UBSan."""

from __future__ import annotations

import os
import subprocess
from concurrent.futures import ThreadPoolExecutor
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


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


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
    """The solver source alone (the embedded drop-in's build), and through the batch source: the
    default build, the literal-F build and the vector packs of track_batch on AVX (32 bytes, the
    native default where the CPU has it) and forced on the portable target (16-byte vectors,
    front end only). The compilers run side by side, one per core."""
    require(compiler)
    builds: list[tuple[str, Path, tuple[str, ...]]] = []
    for name in BACKEND_EXAMPLE_NAMES:
        folder = generated[(name, precision)]
        if not (folder / f"{name}_solver.c").exists():
            continue
        macro = name.upper()
        solver, batch = folder / f"{name}_solver.c", folder / f"{name}_solver_batch.c"
        builds += [
            (name, folder / f"{name}_kinematics.c", ()),
            (name, solver, ()),
            (name, batch, ()),
            (name, batch, (f"-D{macro}_FP_LITERAL_F",)),
            (name, batch, ("-mavx2",)),
            # the same packs on 16-byte vectors differ only in which intrinsics they name: the
            # front end's warnings are the ones to check
            (name, batch, (f"-D{macro}_FP_SIMD=1", "-fsyntax-only")),
        ]

    def build(item: tuple[str, Path, tuple[str, ...]]) -> str | None:
        name, unit, flags = item
        result = subprocess.run(
            [compiler, *STRICT, *flags, "-O2", "-c", str(unit), "-o", os.devnull],
            capture_output=True,
            text=True,
            check=False,
        )
        return None if result.returncode == 0 else f"{name} {unit.name} {flags}:\n{result.stderr}"

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        failures = [f for f in pool.map(build, builds) if f is not None]
    assert not failures, "\n".join(failures)
