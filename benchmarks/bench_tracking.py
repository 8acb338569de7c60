"""Tracking the paper's scan: time per trajectory step and max error of every solver variant,
against roboticstoolbox-python's ``ik_LM`` (C++ Levenberg-Marquardt) warm-started per step.

    python benchmarks/bench_tracking.py [--rate 1000] [--duration 10] [--iterations 10]
        [--arm-dir generated/paper_arm] [--no-c]

Python variants run ``FixedPointSolver.track`` on the generated NumPy kinematics (one Python
loop iteration per solver iteration). If the arm folder has compiled solvers
(``fpik_codegen.load_solver``), the generated C trackers are timed too (the whole trajectory in one
C call). ``ik_LM`` is roboticstoolbox's C++ Levenberg-Marquardt through the ETS object
(``robot.ets().ik_LM``: the DHRobot method adds a Python layer per call), called once per sample
from the previous sample's solution, ``ilimit=30``, ``slimit=1`` (no random restarts),
``mask=[1,1,1,0,0,0]`` (position task), ``joint_limits=False`` (the paper arm has none), and two
tolerances on its residual 0.5 ||e||^2: ``tol=1e-12`` (||e|| ~ 1.4 um) and a tolerance for the
same accuracy as the C extended tracker (0.5 e^2 with e its RMS error). It is skipped with a
message if roboticstoolbox is not importable (``pip install .[bench]``).
Errors are ||f(q) - x|| of the tool [m] for every row, so the extended variant is comparable.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

import fpik_codegen
from fpik_codegen.solver.loop import FixedPointSolver, GainWarning

FloatArray = NDArray[np.float64]
T = TypeVar("T")
L1, L2, L3 = 1.5, 0.8, 0.5  # Table 1 [m], for the roboticstoolbox model
C_REPEAT = 5  # the C trackers take milliseconds per scan: always the best of at least this many


@dataclass(frozen=True)
class Row:
    label: str
    seconds_per_step: float
    max_error: float  # tool position error [m]
    rms_error: float
    note: str


def scan(rate: float, duration: float) -> FloatArray:
    """Nominal joints (N, 3) [rad] of the scan in docs/theory.md."""
    t = np.arange(round(rate * duration) + 1) / rate
    return np.stack(
        [
            0.9 * np.sin(2 * np.pi * 0.1 * t),
            0.3 + 0.4 * np.sin(2 * np.pi * 0.15 * t),
            0.8 * np.sin(2 * np.pi * 0.25 * t),
        ],
        axis=-1,
    )


def best_of(repeat: int, run: Callable[[], T]) -> tuple[float, T]:
    """The shortest wall time of ``repeat`` calls [s], and the last call's result."""
    best = float("inf")
    for _ in range(max(repeat, 1)):
        start = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - start)
    return best, result


def tool_errors(kin: fpik_codegen.Kinematics, q: FloatArray, q_nominal: FloatArray) -> FloatArray:
    return np.linalg.norm(kin.position(q) - kin.position(q_nominal), axis=1)


def row(
    label: str,
    seconds: float,
    kin: fpik_codegen.Kinematics,
    q: FloatArray,
    q_nominal: FloatArray,
    note: str = "",
) -> Row:
    e = tool_errors(kin, q, q_nominal)
    return Row(label, seconds / len(q), float(e.max()), float(np.sqrt(np.mean(e**2))), note)


PYTHON_VARIANTS = (
    ("plain", "plain", ("tool",)),
    ("transposed", "transposed", ("tool",)),
    ("extended", "transposed", ("tool", "elbow")),
    ("pseudoinverse", "pseudoinverse", ("tool",)),
    ("dls (lambda=0.05 m)", "dls", ("tool",)),
)


def python_rows(
    kin: fpik_codegen.Kinematics, q_nominal: FloatArray, iterations: int, repeat: int
) -> list[Row]:
    rows = []
    for label, variant, points in PYTHON_VARIANTS:
        solver = FixedPointSolver(kin, points, variant, A=-1.0)
        x = solver.task_position(q_nominal)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GainWarning)
            track = partial(solver.track, x, q_nominal[0], iterations=iterations)
            seconds, result = best_of(repeat, track)
        note = f"diverged at step {result.first_divergence}" if result.diverged else ""
        rows.append(row(f"python {label}", seconds, kin, result.q, q_nominal, note))
    return rows


def c_rows(
    arm_dir: Path, kin: fpik_codegen.Kinematics, q_nominal: FloatArray, iterations: int, repeat: int
) -> list[Row]:
    rows = []
    for name in ("tool", "extended"):
        try:
            tracker = fpik_codegen.load_solver(arm_dir, name)
        except Exception as exc:  # noqa: BLE001 - optional: no compiler, no solver section, ...
            print(f"C tracker {name!r} skipped: {exc}")
            continue
        solver = FixedPointSolver(kin, tracker.points)
        x = solver.task_position(q_nominal)
        track = partial(tracker.track, x, q_nominal[0], iterations=iterations)
        seconds, result = best_of(max(repeat, C_REPEAT), track)
        rows.append(row(f"C {name} tracker", seconds, kin, result.q, q_nominal))
    return rows


def rtb_rows(
    kin: fpik_codegen.Kinematics, q_nominal: FloatArray, repeat: int, matched: float | None
) -> list[Row]:
    """ik_LM rows at tol 1e-12 and, if ``matched`` [m] is given, at 0.5 matched^2."""
    try:
        from roboticstoolbox import DHRobot, RevoluteDH
    except ImportError as exc:
        print(f"roboticstoolbox-python not importable ({exc}): ik_LM comparison skipped")
        return []
    ets = DHRobot(
        [RevoluteDH(d=L1, a=0.0, alpha=-np.pi / 2), RevoluteDH(a=L2), RevoluteDH(a=L3)],
        name="paper_arm",
    ).ets()
    targets = np.tile(np.eye(4), (len(q_nominal), 1, 1))
    targets[:, :3, 3] = kin.position(q_nominal)
    mask = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    failures = [0]

    def run(tol: float) -> FloatArray:
        q = np.empty_like(q_nominal)
        previous = q_nominal[0]
        failures[0] = 0
        for k in range(len(targets)):
            solution = ets.ik_LM(
                targets[k], q0=previous, ilimit=30, slimit=1, tol=tol, mask=mask,
                joint_limits=False,
            )  # fmt: skip
            failures[0] += not solution.success
            previous = q[k] = solution.q
        return q

    rows = []
    tolerances = [1e-12] + ([0.5 * matched**2] if matched else [])
    for tol in tolerances:
        seconds, q = best_of(repeat, partial(run, tol))
        note = f"ETS ik_LM, slimit=1, ilimit=30, tol={tol:.2g}"
        note += f", {failures[0]} steps not converged" if failures[0] else ""
        rows.append(row(f"roboticstoolbox ik_LM tol={tol:.1g}", seconds, kin, q, q_nominal, note))
    return rows


def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rate", type=float, default=1000.0, help="samples per second [Hz]")
    parser.add_argument("--duration", type=float, default=10.0, help="scan length [s]")
    parser.add_argument("--iterations", type=int, default=10, help="iterations per sample")
    parser.add_argument("--repeat", type=int, default=1, help="best of this many runs")
    parser.add_argument("--arm-dir", type=Path, default=Path("generated/paper_arm"))
    parser.add_argument("--no-c", action="store_true", help="skip the generated C trackers")
    parser.add_argument("--floor-rounds", type=int, default=3, help="rounds of the C floor runs")
    return parser.parse_args(argv)


def _build_harness(
    compiler: str, arm_dir: Path, tmp: Path, tag: str, solver_flags: list[str]
) -> Path:
    """benchmarks/c/bench_tracker.c linked with the arm's kinematics and solver (gcc -O2, one
    translation unit each; ``solver_flags`` for the solver's only)."""
    harness = Path(__file__).resolve().parent / "c" / "bench_tracker.c"
    objects = []
    for source in (arm_dir / "paper_arm_kinematics.c", arm_dir / "paper_arm_solver.c", harness):
        obj = tmp / f"{source.stem}_{tag}.o"
        flags = ["-std=c99", "-O2", f"-I{arm_dir}"]
        if source.name == "paper_arm_solver.c":
            flags += solver_flags
        subprocess.run([compiler, *flags, "-c", str(source), "-o", str(obj)], check=True)
        objects.append(str(obj))
    exe = tmp / f"bench_tracker_{tag}"
    subprocess.run([compiler, *objects, "-o", str(exe), "-lm"], check=True)
    return exe


def c_floor(arm_dir: Path, rounds: int) -> dict[str, float] | None:
    """Time the C tracker per step, as generated (sin/cos turned) and compiled with
    PAPER_ARM_FP_TURN_MAX=0 (evaluated at every iterate), against the bare eq. 1 iteration both
    ways and 10 generated position_jacobian_tool calls, in one C program
    (benchmarks/c/bench_tracker.c); the two builds alternate ``rounds`` times, best of each.
    Prints the ratios and returns the best figures [ns]."""
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None or not (arm_dir / "paper_arm_solver.c").is_file():
        print("C floor comparison skipped: needs gcc and the paper arm's generated solver")
        return None
    best: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        builds = {
            "turned": _build_harness(compiler, arm_dir, Path(tmp), "turned", []),
            "evaluated": _build_harness(
                compiler, arm_dir, Path(tmp), "evaluated", ["-DPAPER_ARM_FP_TURN_MAX=0"]
            ),
        }
        for _ in range(rounds):
            for tag, exe in builds.items():
                out = subprocess.run([str(exe), "10"], capture_output=True, text=True, check=True)
                t = json.loads(out.stdout)
                seen = best.setdefault(tag, t)
                for key, value in t.items():
                    if key.endswith("_ns"):
                        seen[key] = min(seen[key], value)
    turned, evaluated = best["turned"], best["evaluated"]
    pj = min(turned["position_jacobian_tool_ns"], evaluated["position_jacobian_tool_ns"])
    bare = min(turned["bare_step_ns"], evaluated["bare_step_ns"])
    bare_turned = min(turned["bare_turned_step_ns"], evaluated["bare_turned_step_ns"])
    chain = min(turned["chain_10_tool_ns"], evaluated["chain_10_tool_ns"])
    step, step_evaluated = turned["tool_step_ns"], evaluated["tool_step_ns"]
    print()
    print(
        f"C tracker per step of the 10 s scan, 10 iterations (gcc -O2, ns, best of {rounds} x 10"
        " runs):"
    )
    print(f"  position_jacobian_tool: {pj:.1f} ns/call (independent calls)")
    print(f"  10 dependent position_jacobian_tool calls: {chain:.0f} ns")
    print(f"  bare eq. 1 iteration x 10, sin/cos evaluated (generated kinematics): {bare:.0f} ns")
    print(f"  bare eq. 1 iteration x 10, sin/cos turned (eqs. 2-3 by hand): {bare_turned:.0f} ns")
    print(
        f"  tool tracker, sin/cos evaluated (TURN_MAX=0): {step_evaluated:.0f} ns/step ="
        f" {step_evaluated / bare:.2f}x the bare iteration evaluated"
    )
    print(
        f"  tool tracker, sin/cos turned (default): {step:.0f} ns/step = {step / bare_turned:.2f}x"
        f" the bare iteration turned, {step / bare:.2f}x the bare iteration evaluated,"
        f" {step / step_evaluated:.2f}x the tracker evaluated"
    )
    ext, ext_evaluated = turned["extended_step_ns"], evaluated["extended_step_ns"]
    print(
        f"  extended tracker: {ext:.0f} ns/step turned, {ext_evaluated:.0f} evaluated"
        f" ({ext / ext_evaluated:.2f}x)"
    )
    return {"tool_step_ns": step, "tool_step_evaluated_ns": step_evaluated, "bare_ns": bare}


def main(argv: Sequence[str] | None = None) -> int:
    args = parse(argv)
    if not (args.arm_dir / "manifest.json").is_file():
        sys.exit(f"bench_tracking: no generated arm in {args.arm_dir}; run fpik-gen first")
    kin = fpik_codegen.load(args.arm_dir)
    q_nominal = scan(args.rate, args.duration)
    print(
        f"scan: {len(q_nominal)} samples at {args.rate:g} Hz, {args.iterations} iterations per "
        f"sample for the fixed-point variants, A = -1, F(xi) = xi/2 + 0.3"
    )
    rows = python_rows(kin, q_nominal, args.iterations, args.repeat)
    floor = None
    if not args.no_c:
        rows += c_rows(args.arm_dir, kin, q_nominal, args.iterations, args.repeat)
        floor = c_floor(args.arm_dir, args.floor_rounds)
    extended = next((r for r in rows if r.label == "C extended tracker"), None)
    rows += rtb_rows(kin, q_nominal, args.repeat, extended.rms_error if extended else None)
    reference = next((r for r in rows if r.label.startswith("roboticstoolbox")), None)
    print()
    print("ratios against ik_LM at tol=1e-12 (the first ik_LM row); the peer is more accurate")
    print("where its error columns are smaller.")
    print(
        f"{'solver':<34}{'us/step':>11}{'vs ik_LM':>10}{'max err [mm]':>14}{'RMS [mm]':>11}  note"
    )
    for r in rows:
        ratio = f"{r.seconds_per_step / reference.seconds_per_step:.3g}x" if reference else "-"
        print(
            f"{r.label:<34}{r.seconds_per_step * 1e6:>11.3g}{ratio:>10}"
            f"{r.max_error * 1e3:>14.4g}{r.rms_error * 1e3:>11.4g}  {r.note}"
        )
    if reference is not None and floor is not None:
        per_step = reference.seconds_per_step * 1e9
        print(
            f"ik_LM per step / C tool tracker per step inside one C program: "
            f"{per_step / floor['tool_step_ns']:.1f}x (turned), "
            f"{per_step / floor['tool_step_evaluated_ns']:.1f}x (evaluated)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
