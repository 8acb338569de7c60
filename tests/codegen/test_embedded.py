"""examples/embedded: the float solver built for a Cortex-M4 and, for 32-bit ARM Linux, run under
qemu-arm and compared with the double tracker on the host."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from support.paper_arm_reference import scan_joints
from support.paths import EXAMPLES_DIR, GENERATED
from support.tools import require

import fpik_codegen

EMBEDDED = EXAMPLES_DIR / "embedded"
FloatArray = NDArray[np.float64]
STEPS = 2000  # main.c's default: 2 s of the scan at 1 kHz, through the q3 = 0 crossing at 2 s


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


def make(build: Path, *targets: str) -> subprocess.CompletedProcess[str]:
    command = [
        "make",
        "-s",
        "-C",
        str(EMBEDDED),
        f"BUILD={build}",
        f"FPIK_GEN={sys.executable} -m fpik_codegen",
        *targets,
    ]
    result = subprocess.run(
        command, capture_output=True, text=True, check=False, env=dict(os.environ)
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result


def test_cortex_m4_build_links_and_uses_no_heap_or_stdio(tmp_path: Path) -> None:
    require("make", "arm-none-eabi-gcc", "arm-none-eabi-nm", "arm-none-eabi-size")
    out = make(tmp_path, "m4", "size").stdout
    assert "paper_arm_solver.o" in out and "paper_arm_kinematics.o" in out
    for obj in ("paper_arm_solver.o", "paper_arm_kinematics.o"):
        symbols = subprocess.run(
            ["arm-none-eabi-nm", str(tmp_path / "m4" / obj)],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        undefined = {line.split()[-1] for line in symbols.splitlines() if " U " in line}
        assert not undefined & {"malloc", "free", "calloc", "realloc", "printf", "puts"}, undefined
        # single precision only: the float build must not pull in double math
        assert not undefined & {"sin", "cos", "sqrt", "__aeabi_dadd", "__aeabi_dmul"}, undefined
    assert (tmp_path / "m4" / "tracker.elf").is_file()


def parse(output: str, solver: str) -> tuple[FloatArray, FloatArray]:
    rows = [line.split() for line in output.splitlines() if line.startswith(solver + " ")]
    q = np.array([[float(v) for v in row[2:5]] for row in rows])
    err = np.array([float(row[5]) for row in rows])
    return q, err


def test_float_solver_on_32bit_arm_under_qemu_matches_double_host(tmp_path: Path) -> None:
    """Float on ARM vs double on the host, same trajectory and 10 iterations per step. Measured:
    max |dq| 1.1e-6 rad (tool), 5e-7 rad (extended); error differs by < 2.2e-7 m. Float has
    eps = 6e-8, and each step contracts, so rounding does not accumulate over the 2000 steps: the
    bounds below leave 20x margin on the joints and 10x on the error."""
    require("make", "qemu-arm")
    make(tmp_path, "armhf")
    run = subprocess.run(
        ["qemu-arm", str(tmp_path / "armhf" / "tracker")],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert "status 1" in run.stdout  # MAX_ITER: tol 0 with a fixed budget, nothing diverged
    kin = fpik_codegen.load(GENERATED / "paper_arm")
    _, q_nominal = scan_joints(1000.0, (STEPS - 1) / 1000.0)
    solvers = (("tool", ("tool",)), ("extended", ("tool", "elbow")), ("newton", ("tool", "elbow")))
    for solver, points in solvers:
        q_float, err_float = parse(run.stdout, solver)
        assert q_float.shape == (STEPS, 3)
        x = np.concatenate([kin.position(q_nominal, p) for p in points], axis=-1)
        double = fpik_codegen.load_solver(GENERATED / "paper_arm", solver).track(x, q_nominal[0])
        assert np.max(np.abs(q_float - double.q)) < 2e-5
        assert np.max(np.abs(err_float - double.error)) < 2e-6


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_host_build_runs_clean_under_sanitizers(tmp_path: Path, compiler: str) -> None:
    """The example's host program (both trackers over the scan) under ASan and UBSan."""
    require("make", f"{compiler}+sanitizers")
    flags = "-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g"
    result = subprocess.run(
        [
            "make",
            "-s",
            "-C",
            str(EMBEDDED),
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
