"""Which external tools actually work here: each probe runs the tool on a one-line program.

``shutil.which`` is not enough: a clang without its sanitizer runtime, a cross compiler without
its C library or a qemu that cannot run the binary are all "installed". Tests call
:func:`require` and skip with the probe's own error when a tool does not work; ``.ci/run``
installs everything, so CI runs them all.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from functools import cache
from pathlib import Path

import pytest

HELLO = "#include <math.h>\nint main(void) { volatile double x = 0.5; return sin(x) > 1.0; }\n"
SANITIZE_PROBE = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g", "-O1")
CORTEX_M4 = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")


def _run(command: list[str], cwd: Path) -> str | None:
    """None if ``command`` exits 0, else a one-line reason."""
    if "/" not in command[0] and shutil.which(command[0]) is None:
        return f"{command[0]} not installed"
    try:
        result = subprocess.run(
            command, cwd=cwd, capture_output=True, text=True, check=False, timeout=120
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{command[0]}: {exc}"
    if result.returncode != 0:
        lines = (result.stderr or result.stdout).strip().splitlines()
        return (
            f"{' '.join(command[:2])}: {lines[-1] if lines else 'exit ' + str(result.returncode)}"
        )
    return None


def _probe(steps: list[list[str]]) -> str | None:
    with tempfile.TemporaryDirectory(prefix="fpik-probe-") as folder:
        cwd = Path(folder)
        (cwd / "probe.c").write_text(HELLO)
        for step in steps:
            reason = _run(step, cwd)
            if reason is not None:
                return reason
    return None


@cache
def problem(tool: str) -> str | None:
    """Why ``tool`` cannot be used here (None if it works). Tools: a host C compiler name
    (``gcc``, ``clang``, ``cc``), ``<cc>+sanitizers``, ``g++``, ``make``, ``cppcheck``,
    ``arm-none-eabi-gcc``, ``qemu-arm`` (with arm-linux-gnueabihf-gcc)."""
    if tool.endswith("+sanitizers"):
        cc = tool.removesuffix("+sanitizers")
        return _probe([[cc, *SANITIZE_PROBE, "probe.c", "-o", "probe", "-lm"], ["./probe"]])
    if tool == "arm-none-eabi-gcc":
        return _probe([[tool, *CORTEX_M4, "-O2", "-c", "probe.c", "-o", "probe.o"]])
    if tool == "qemu-arm":
        cc = "arm-linux-gnueabihf-gcc"
        return _probe([[cc, "-static", "-O2", "probe.c", "-o", "probe", "-lm"], [tool, "./probe"]])
    if tool in ("make", "cppcheck") or tool.startswith("arm-none-eabi-"):
        return _probe([[tool, "--version"]])
    if tool == "g++":
        return _probe([[tool, "-x", "c++", "-fsyntax-only", "probe.c"]])
    return _probe([[tool, "-std=c99", "-O2", "probe.c", "-o", "probe", "-lm"], ["./probe"]])


def works(tool: str) -> bool:
    return problem(tool) is None


def require(*tools: str) -> None:
    """Skip the calling test, with the reason, unless every tool works. With
    ``FPIK_REQUIRE_TOOLS=1`` (set by .ci/run, which installs them all) fail instead: in CI a
    broken tool must not turn a test into a silent skip."""
    for tool in tools:
        reason = problem(tool)
        if reason is not None:
            message = f"{tool} does not work here ({reason}); .ci/run installs it"
            if os.environ.get("FPIK_REQUIRE_TOOLS") == "1":
                pytest.fail(message)
            pytest.skip(message)
