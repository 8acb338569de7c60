"""The generated kinematics C of every example arm as an embedded user gets it: strict warnings
with gcc and clang, double and float, clean under AddressSanitizer and UndefinedBehaviorSanitizer,
cross-compiled for a Cortex-M4 without heap, stdio or double arithmetic, and usable from C++.
(``test_embedded.py`` covers the examples/embedded program: the solver built by its Makefile.)

Numbers: the harness's double results equal NumPy's to 1e-12 (absolute; every output is O(1) m or
rad); float results equal NumPy's (evaluated at the float-rounded q) to a relative 1e-5 in the
infinity norm, per output array and configuration: ||c - ref||_inf <= 1e-5 ||ref||_inf.
Each (arm, precision) folder is built once per module; tools that are missing skip with the reason.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from support.c_harness import SANITIZE, STRICT, compile_c, harness_source, run_harness
from support.generated_outputs import edge_output, float_output, reference, sample_configs
from support.paths import BACKEND_EXAMPLE_NAMES, EXAMPLE_NAMES, GENERATED
from support.tools import require

PRECISIONS = ("double", "float")
COMPILERS = ("gcc", "clang")
CORTEX_M4 = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")
#: what a freestanding-friendly build may leave undefined: libm and nothing else
LIBM = {"sin", "cos", "tan", "atan2", "sqrt", "pow"}
FORBIDDEN = re.compile(r"malloc|calloc|realloc|free|printf|puts|fopen|fwrite|exit|abort|errno")


ARMS = [*BACKEND_EXAMPLE_NAMES, "edge_arm"]
FloatArray = NDArray[np.float64]


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


@pytest.fixture(
    scope="module",
    params=[(a, p) for a in ARMS for p in PRECISIONS],
    ids=[f"{a}-{p}" for a in ARMS for p in PRECISIONS],
)
def folder(request: pytest.FixtureRequest) -> Path:
    name: str
    precision: str
    name, precision = request.param
    if name == "edge_arm":
        return edge_output(precision)
    if precision == "double":
        return GENERATED / name
    return float_output(name)


def _manifest(folder: Path) -> dict[str, Any]:
    manifest: dict[str, Any] = json.loads((folder / "manifest.json").read_text())
    return manifest


@pytest.mark.parametrize("compiler", COMPILERS)
def test_compiles_with_strict_warnings(folder: Path, compiler: str, tmp_path: Path) -> None:
    require(compiler)
    manifest = _manifest(folder)
    (tmp_path / "harness.c").write_text(harness_source(manifest))
    for source in (folder / f"{manifest['name']}_kinematics.c", tmp_path / "harness.c"):
        result = compile_c(
            compiler, [*STRICT, "-O2", f"-I{folder}", "-c", str(source), "-o", "x.o"], tmp_path
        )
        assert result.returncode == 0 and result.stderr == "", result.stderr


@pytest.mark.parametrize("compiler", COMPILERS)
def test_sanitized_run_matches_numpy(folder: Path, compiler: str, tmp_path: Path) -> None:
    """Built with -fsanitize=address,undefined; also checks p == NULL means the defaults and that
    the batched variants equal the single calls bit for bit (inside the harness)."""
    require(f"{compiler}+sanitizers")
    manifest = _manifest(folder)
    name = manifest["name"]
    (tmp_path / "harness.c").write_text(harness_source(manifest))
    result = compile_c(
        compiler,
        [*STRICT, *SANITIZE, f"-I{folder}", "harness.c", str(folder / f"{name}_kinematics.c")]
        + ["-o", "harness", "-lm"],
        tmp_path,
    )
    assert result.returncode == 0, result.stderr
    configs = sample_configs(manifest, 24, seed=3)
    values = run_harness([str(tmp_path / "harness")], configs, tmp_path)
    check_against_numpy(manifest, configs, values, folder)


def check_against_numpy(
    manifest: dict[str, Any],
    configs: FloatArray,
    values: dict[str, FloatArray],
    folder: Path | None = None,
) -> None:
    """``values`` from a harness run against NumPy (of ``folder`` for an arm not checked in)."""
    float_build = manifest["precision"] == "float"
    q = configs.astype(np.float32).astype(np.float64) if float_build else configs
    numpy_folder = folder if manifest["name"] not in EXAMPLE_NAMES else None
    expected = reference(manifest, q, numpy_folder)
    assert set(values) == set(expected)
    for key, ref in expected.items():
        got = values[key]
        assert got.shape == ref.shape, key
        if float_build:
            scale = np.max(np.abs(ref), axis=1)
            error = np.max(np.abs(got - ref), axis=1)
            assert np.all(error <= 1e-5 * scale), (key, np.max(error / scale))
        else:
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12, err_msg=key)


def test_cross_compiles_for_cortex_m4_without_heap_stdio_or_state(
    folder: Path, tmp_path: Path
) -> None:
    require("arm-none-eabi-gcc", "arm-none-eabi-nm")
    manifest = _manifest(folder)
    name = manifest["name"]
    result = compile_c(
        "arm-none-eabi-gcc",
        [*STRICT, *CORTEX_M4, "-O2", "-c", str(folder / f"{name}_kinematics.c"), "-o", "m4.o"],
        tmp_path,
    )
    assert result.returncode == 0 and result.stderr == "", result.stderr
    nm = subprocess.run(
        ["arm-none-eabi-nm", "m4.o"], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    symbols = [line.split() for line in nm.stdout.splitlines()]
    undefined = {s[-1] for s in symbols if s[0] == "U"}
    suffix = "f" if manifest["precision"] == "float" else ""
    helpers = {s for s in undefined if s.startswith("__aeabi_")}  # soft-float double on an M4
    assert undefined - helpers <= {f + suffix for f in LIBM}, undefined
    assert not any(FORBIDDEN.search(s) for s in undefined)
    # no mutable static state: nothing in .data or .bss (the default parameters are in .rodata)
    assert not [s for s in symbols if len(s) == 3 and s[1] in "bBdD"], symbols
    defined = {s[-1] for s in symbols if len(s) == 3}
    assert all(s.startswith(f"{name}_") for s in defined), defined
    if manifest["precision"] == "float":
        # the M4's FPU is single precision: any double arithmetic would call __aeabi_d* helpers
        assert not [s for s in undefined if s.startswith("__aeabi")], undefined


def test_header_links_from_cplusplus(folder: Path, tmp_path: Path) -> None:
    """The extern "C" guards: a C++ program calls the C-compiled functions."""
    require("g++")
    require("gcc")
    manifest = _manifest(folder)
    name = manifest["name"]
    p = f"&{name}_params_default, " if manifest["parameters"] else ""
    (tmp_path / "user.cpp").write_text(
        f'#include "{name}_kinematics.h"\n'
        "int main() {\n"
        f"    {name}_real q[{name.upper()}_N_JOINTS] = {{}};\n"
        f"    {name}_real T[16];\n"
        f"    {name}_pose(q, {p}T);\n"
        "    return T[15] == 1 ? 0 : 1;\n"
        "}\n"
    )
    source = str(folder / f"{name}_kinematics.c")
    built = compile_c("gcc", [*STRICT, f"-I{folder}", "-c", source, "-o", "k.o"], tmp_path)
    assert built.returncode == 0, built.stderr
    linked = compile_c(
        "g++",
        ["-std=c++11", "-Wall", "-Wextra", "-Werror", f"-I{folder}", "user.cpp", "k.o"]
        + ["-o", "user", "-lm"],
        tmp_path,
    )
    assert linked.returncode == 0, linked.stderr
    assert subprocess.run([str(tmp_path / "user")], check=False).returncode == 0


def test_float_runs_on_32_bit_arm_under_qemu(tmp_path: Path) -> None:
    """The paper arm's float C, built for ARMv7 with VFP (armhf) and run under qemu-arm."""
    require("qemu-arm")
    folder = float_output("paper_arm")
    manifest = _manifest(folder)
    (tmp_path / "harness.c").write_text(harness_source(manifest))
    result = compile_c(
        "arm-linux-gnueabihf-gcc",
        [*STRICT, "-O2", "-static", f"-I{folder}", "harness.c"]
        + [str(folder / "paper_arm_kinematics.c"), "-o", "harness", "-lm"],
        tmp_path,
    )
    assert result.returncode == 0, result.stderr
    configs = sample_configs(manifest, 24, seed=5)
    values = run_harness(["qemu-arm", str(tmp_path / "harness")], configs, tmp_path)
    check_against_numpy(manifest, configs, values)
