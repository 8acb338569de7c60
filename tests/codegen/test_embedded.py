"""examples/embedded: the float solver built for a Cortex-M4 and, for 32-bit ARM Linux, run under
qemu-arm and compared with the double tracker on the host."""

from __future__ import annotations

import dataclasses
import functools
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from support.paper_arm_reference import scan_joints
from support.paths import EXAMPLES_DIR, GENERATED, ROOT
from support.tools import require

import fpik_codegen
from fpik_codegen.codegen.output import write_output
from fpik_codegen.codegen.pipeline import Options, generate
from fpik_codegen.codegen.target import Target
from fpik_codegen.settings import Precision
from fpik_codegen.spec.loader import load_arm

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


# -- the embedded target's flash and stack, against the figures the embedded guide states --
GUIDE = ROOT / "docs" / "guide" / "embedded.md"
#: The Cortex-M4F flags of the stated figures (the guide's table names them).
M4_FLAGS = (
    "-mcpu=cortex-m4",
    "-mthumb",
    "-mfpu=fpv4-sp-d16",
    "-mfloat-abi=hard",
    "-Os",
    "-std=c99",
    "-c",
    "-fstack-usage",
    "-fcallgraph-info=su",
)
#: A row of the guide's size table: build, object, text [bytes], deepest stack of a call [bytes].
SIZE_ROW = re.compile(
    r"^\| `(?P<build>[\w+]+)` \| `(?P<object>\w+\.o)` \| (?P<text>\d+) \| (?P<stack>\d+) \|"
)
#: The arm files of the stated builds: the paper arm (its three solvers, and eq. 1's two alone)
#: and the UR5 with its pose tracker alone.
BUILDS = {
    "paper_arm": ("paper_arm", None),
    "paper_arm+eq1": ("paper_arm", ("tool", "extended")),
    "ur5+pose": ("ur5", ("pose",)),
}


def stated_sizes() -> dict[tuple[str, str], tuple[int, int]]:
    """(build, object) -> (text, stack) from the embedded guide's table."""
    rows = {}
    for line in GUIDE.read_text().splitlines():
        match = SIZE_ROW.match(line)
        if match:
            key = (match["build"], match["object"])
            rows[key] = (int(match["text"]), int(match["stack"]))
    return rows


def embedded_folder(root: Path, arm: str, solvers: tuple[str, ...] | None) -> Path:
    """The kinematics and solver C of an example arm (only ``solvers`` of it, if given),
    generated for --target embedded in float."""
    spec = load_arm(EXAMPLES_DIR / f"{arm}.yaml")
    if solvers is not None:
        kept = tuple(s for s in spec.solvers if s.name in solvers)
        spec = dataclasses.replace(spec, solvers=kept)
    options = Options(precision=Precision.FLOAT, target=Target.EMBEDDED)
    out = root / f"{arm}-{'-'.join(solvers or ('all',))}"
    write_output(generate(spec, options, emitters=("c", "c_solver")), out)
    return out


def deepest_stack(graph: str, source: str) -> dict[str, int]:
    """Each function's deepest stack (its frame and its deepest chain of callees in the same
    file; libm's sinf, cosf, sqrtf are the library's) from gcc's -fcallgraph-info=su graph. An
    indirect call (the runtime calling a solver through its table) may reach any function a
    solver table of ``source`` names: its depth is the deepest of those."""
    frames: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    node = r'node: \{ title: "(?:[^"]*:)?(\w+)" label: "[^"]*\\n(\d+) bytes'
    edge = r'edge: \{ sourcename: "(?:[^"]*:)?(\w+)" targetname: "([^"]*)"'
    for match in re.finditer(node, graph):
        frames[match[1]] = int(match[2])
    for match in re.finditer(edge, graph):
        calls.setdefault(match[1], set()).add(match[2].split(":")[-1])
    tables = re.findall(r"static const \w+_fp_solver \w+ = \{([^}]*)\}", source)
    indirect = {word for table in tables for word in re.findall(r"\w+", table) if word in frames}
    assert indirect or "__indirect_call" not in graph

    @functools.cache
    def depth(name: str) -> int:
        callees = set(calls.get(name, ()))
        if "__indirect_call" in callees:
            callees |= indirect
        return frames[name] + max((depth(c) for c in callees if c in frames), default=0)

    return {name: depth(name) for name in frames}


def test_embedded_target_flash_and_stack_are_the_stated_ones(tmp_path: Path) -> None:
    """Each build of the guide's table, compiled with the flags it names: text within 3% of
    (and not above) the stated bytes, no data or bss, and the deepest stack of a public call
    (its frame and its callees' frames, from gcc's call graph) not above the stated bytes."""
    require("arm-none-eabi-gcc", "arm-none-eabi-size")
    stated = stated_sizes()
    assert {build for build, _ in stated} == set(BUILDS)
    for build, (arm, solvers) in BUILDS.items():
        folder = embedded_folder(tmp_path, arm, solvers)
        assert not (folder / f"{arm}_solver_batch.c").exists()
        for (row, obj), (text, stack) in stated.items():
            if row != build:
                continue
            unit = folder / obj.replace(".o", ".c")
            target = tmp_path / f"{build}-{obj}"
            subprocess.run(
                ["arm-none-eabi-gcc", *M4_FLAGS, str(unit), "-o", str(target)], check=True
            )
            size = (
                subprocess.run(
                    ["arm-none-eabi-size", str(target)], capture_output=True, text=True, check=True
                )
                .stdout.splitlines()[1]
                .split()
            )
            measured, data, bss = (int(v) for v in size[:3])
            assert (data, bss) == (0, 0), (build, obj)
            assert text * 0.97 <= measured <= text, (build, obj, measured, text)
            graph = target.with_suffix(".ci").read_text()
            public = {
                line.split()[-1]
                for line in subprocess.run(
                    ["arm-none-eabi-nm", str(target)], capture_output=True, text=True, check=True
                ).stdout.splitlines()
                if " T " in line
            }
            depths = deepest_stack(graph, unit.read_text())
            deepest = max(depths[name] for name in public)
            assert deepest <= stack, (build, obj, deepest, stack)
            assert deepest >= stack * 0.9, (build, obj, deepest, stack)


def test_the_ur5_pose_tracker_fits_12_kb() -> None:
    """The guide's figure for the UR5 pose tracker alone meets the 12 KB flash budget."""
    assert stated_sizes()[("ur5+pose", "ur5_solver.o")][0] <= 12 * 1024


def test_the_embedded_drop_in_tracks_as_the_host_build(tmp_path: Path) -> None:
    """load_solver on --target embedded output (no batch file: the solver source compiled
    alone) gives what the host output gives, bit for bit, for track and track_batch."""
    require("cc")
    spec = load_arm(EXAMPLES_DIR / "paper_arm.yaml")
    out = tmp_path / "paper_arm"
    write_output(generate(spec, Options(target=Target.EMBEDDED), emitters=("c", "c_solver")), out)
    assert not (out / "paper_arm_solver_batch.c").exists()
    kin = fpik_codegen.load(GENERATED / "paper_arm")
    _, q_nominal = scan_joints(1000.0, 0.3)
    x = np.concatenate([kin.position(q_nominal, p) for p in ("tool", "elbow")], axis=-1)
    for name in ("extended", "newton"):
        host = fpik_codegen.load_solver(GENERATED / "paper_arm", name)
        embedded = fpik_codegen.load_solver(out, name)
        a, b = host.track(x, q_nominal[0]), embedded.track(x, q_nominal[0])
        assert np.array_equal(a.q, b.q) and np.array_equal(a.error, b.error)
        batch = embedded.track_batch(np.stack([x, x[::-1]]), np.stack([q_nominal[0]] * 2))
        assert np.array_equal(batch.q[0], a.q)
        assert np.array_equal(batch.q[1], host.track(x[::-1], q_nominal[0]).q)


def test_an_unknown_target_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    from fpik_codegen.codegen.cli import main  # noqa: PLC0415

    with pytest.raises(SystemExit) as exc:
        main([str(EXAMPLES_DIR / "paper_arm.yaml"), "--target", "mcu"])
    assert exc.value.code == 2
    assert "--target: invalid choice: 'mcu' (choose from" in capsys.readouterr().err
