"""Test helpers for the generated C: the compiler flags of the issue, a test-harness program that
calls every generated function, and running it.

The harness reads ``count`` and ``count * n`` joint values from stdin, calls each function on each
configuration (with ``p = NULL`` and with ``&<name>_params_default``, which must agree bit for
bit), calls the batched variant on all configurations at once (which must equal the single calls
bit for bit), and prints ``<function> <k> <values...>`` lines with round-trip precision. It is
itself compiled with the strict flags, so it also checks that the header is usable warning-free.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: exactly the flags of the issue
STRICT = (
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
    "-Wshadow",
    "-Wconversion",
    "-Wdouble-promotion",
    "-Wstrict-prototypes",
    "-Wmissing-prototypes",
    "-Wcast-qual",
)
SANITIZE = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g", "-O1")
MAX_CONFIGS = 64
FloatArray = NDArray[np.float64]


def have(tool: str) -> bool:
    return shutil.which(tool) is not None


def output_sizes(manifest: Mapping[str, Any]) -> dict[str, list[tuple[str, int]]]:
    """Function -> [(output name, size)], in argument order."""
    n = int(manifest["n_joints"])
    sizes: dict[str, list[tuple[str, int]]] = {}
    for point in (p["name"] for p in manifest["points"]):
        sizes[f"position_{point}"] = [("pos", 3)]
        sizes[f"jacobian_{point}"] = [("jac", 3 * n)]
        sizes[f"position_jacobian_{point}"] = [("pos", 3), ("jac", 3 * n)]
    sizes["pose"] = [("T", 16)]
    sizes["geometric_jacobian"] = [("J", 6 * n)]
    return {f: sizes[f] for f in manifest["functions"]}


def harness_source(manifest: Mapping[str, Any]) -> str:
    arm = manifest["name"]
    n = int(manifest["n_joints"])
    real = f"{arm}_real"
    has_params = bool(manifest["parameters"])
    digits = 9 if manifest["precision"] == "float" else 17
    lines = [
        "#include <stdio.h>",
        "#include <string.h>",
        f'#include "{arm}_kinematics.h"',
        "",
        f"#define MAXC {MAX_CONFIGS}",
        f"static {real} q[MAXC * {n}];",
        "",
        f"static void emit(const char *name, size_t k, const {real} *v, size_t size)",
        "{",
        "    size_t i;",
        '    printf("%s %lu", name, (unsigned long)k);',
        f'    for (i = 0; i < size; ++i) printf(" %.{digits}g", (double)v[i]);',
        '    printf("\\n");',
        "}",
        "",
        "int main(void)",
        "{",
        "    size_t count, k, i;",
        "    unsigned long given;",
        "    int status = 0;",
        '    if (scanf("%lu", &given) != 1 || given > MAXC) return 2;',
        "    count = (size_t)given;",
        f"    for (i = 0; i < count * {n}; ++i) {{",
        "        double value;",
        '        if (scanf("%lf", &value) != 1) return 2;',
        f"        q[i] = ({real})value;",
        "    }",
    ]
    call_p = ", NULL" if has_params else ""
    call_default = f", &{arm}_params_default" if has_params else ""
    for function, outs in output_sizes(manifest).items():
        lines.append("    {")
        for name, size in outs:
            lines.append(f"        static {real} {name}[MAXC * {size}], {name}_d[{size}];")
        lines.append("        for (k = 0; k < count; ++k) {")
        single = ", ".join(f"{name} + k * {size}" for name, size in outs)
        default = ", ".join(f"{name}_d" for name, _ in outs)
        lines.append(f"            {arm}_{function}(q + k * {n}{call_p}, {single});")
        lines.append(f"            {arm}_{function}(q + k * {n}{call_default}, {default});")
        for name, size in outs:
            lines.append(
                f"            if (memcmp({name}_d, {name} + k * {size}, sizeof {name}_d) != 0) {{"
            )
            lines.append(f'                printf("NULL-MISMATCH {function}\\n"); status = 1;')
            lines.append("            }")
            lines.append(f'            emit("{function}.{name}", k, {name} + k * {size}, {size});')
        lines.append("        }")
        batch_outs = []
        for name, size in outs:
            lines.append(f"        {{ static {real} {name}_b[MAXC * {size}];")
            batch_outs.append((name, size))
        batch_args = ", ".join(f"{name}_b" for name, _ in outs)
        lines.append(f"        {arm}_{function}_batch(count, q{call_p}, {batch_args});")
        for name, size in batch_outs:
            lines.append(
                f"        if (count && memcmp({name}_b, {name}, count * {size} * sizeof *{name})"
                " != 0) {"
            )
            lines.append(f'            printf("BATCH-MISMATCH {function}\\n"); status = 1;')
            lines.append("        }")
        lines.append("        " + "}" * len(batch_outs))
        lines.append("    }")
    lines += ["    return status;", "}", ""]
    return "\n".join(lines)


def compile_c(
    compiler: str, args: Sequence[str], cwd: Path, timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [compiler, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, check=False
    )


def run_harness(command: Sequence[str], configs: FloatArray, cwd: Path) -> dict[str, FloatArray]:
    """Run a compiled harness on ``configs`` (count, n); output name -> (count, size) array."""
    text = f"{len(configs)}\n" + "\n".join(" ".join(repr(float(v)) for v in q) for q in configs)
    result = subprocess.run(
        list(command), input=text, cwd=cwd, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, f"harness failed ({result.returncode}):\n{result.stdout[-2000:]}"
    assert result.stderr == "", result.stderr
    rows: dict[str, list[list[float]]] = {}
    for line in result.stdout.splitlines():
        name, _, *values = line.split()
        rows.setdefault(name, []).append([float(v) for v in values])
    return {name: np.array(values) for name, values in rows.items()}
