"""The Python solver's time per tracking step against the kinematics calls it makes, per arm.

    python benchmarks/bench_python_solver.py [--steps 1000] [--repeat 5] [--profile CASE]

For each case (an arm's solver from its generated folder, ``FixedPointSolver.from_solver``):
``track`` over ``--steps`` 1 kHz samples of a smooth trajectory inside the joint limits (the
paper arm: its scan through singularities; the real arms: sums of sines around a working
configuration), the targets from the generated kinematics. Three times per step, each the best
of ``--repeat`` rounds in which all three run once in turn (CPU time of the process: the machine
is shared):

- ``step``: ``solver.track(x, q0)`` divided by the number of steps;
- ``user calls``: what the step's kinematics costs when a user makes the calls, 1-D:
  ``kin.position_jacobian(q, point)`` through :func:`fpik_codegen.load` once per task point per
  iteration (``iterations`` per step, the solver's own), at the joint values the solver visited;
- ``module calls``: the same calls straight to the generated module's
  ``position_jacobian_<point>(q)``, without the checks of the loaded object.

``ratio`` is step / user calls: the share of a step that is not the kinematics a user would call
anyway. The SO-101 (a 5-joint URDF robot) is generated first into a temporary folder with
``fpik-gen examples/urdf/so101_new_calib.urdf --tip gripper_frame_link --solver pose
--snap-angles 1e-4``, as the README does. ``--profile CASE`` (e.g. ``ur5/ik``) prints the
cProfile of that case's track instead.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import fpik_codegen
from fpik_codegen.solver.loop import FixedPointSolver, GainWarning

FloatArray = NDArray[np.float64]
ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
#: Working configurations (elbow bent, wrist away from its singularity), as bench_real_arms.
HOME = {
    "ur5": [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    "panda": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785],
    "iiwa7": [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0],
    "so101": [0.0, -0.5, 0.8, 0.5, 0.0],
}
#: (arm, solver) in the order of the table.
CASES = (
    ("paper_arm", "tool"),
    ("paper_arm", "newton"),
    ("ur5", "ik"),
    ("ur5", "pose"),
    ("panda", "ik"),
    ("panda", "pose"),
    ("iiwa7", "ik"),
    ("iiwa7", "pose"),
    ("so101", "pose"),
)
SO101_COMMAND = (
    "examples/urdf/so101_new_calib.urdf",
    "--tip",
    "gripper_frame_link",
    "--solver",
    "pose",
    "--snap-angles",
    "1e-4",
)


@dataclass(frozen=True)
class Timing:
    label: str
    method: str
    n: int
    m: int
    iterations: int
    step: float  #: [s] per track step
    user_calls: float  #: [s] per step, kin.position_jacobian 1-D
    module_calls: float  #: [s] per step, the generated module's functions 1-D

    @property
    def ratio(self) -> float:
        return self.step / self.user_calls


def paper_scan(steps: int) -> FloatArray:
    """The paper arm's scan (docs/theory.md), 1 kHz."""
    t = np.arange(steps) / 1000.0
    return np.stack(
        [
            0.9 * np.sin(2 * np.pi * 0.1 * t),
            0.3 + 0.4 * np.sin(2 * np.pi * 0.15 * t),
            0.8 * np.sin(2 * np.pi * 0.25 * t),
        ],
        axis=-1,
    )


def sines(home: Sequence[float], steps: int, seed: int = 1) -> FloatArray:
    """1 kHz sums of sines of amplitude 0.3 rad around ``home`` (bench_real_arms.trajectory)."""
    rng = np.random.default_rng(seed)
    t = np.arange(steps) / 1000.0
    freqs = rng.uniform(0.1, 0.3, (2, len(home)))
    phase = rng.uniform(0.0, 2 * np.pi, (2, len(home)))
    wave = 0.6 * np.sin(2 * np.pi * freqs[0] * t[:, None] + phase[0])
    wave += 0.4 * np.sin(2 * np.pi * freqs[1] * t[:, None] + phase[1])
    return np.asarray(np.array(home) + 0.3 * wave)


def so101_folder(where: Path) -> Path:
    out = where / "so101"
    command = [sys.executable, "-m", "fpik_codegen", *SO101_COMMAND, "-o", str(out)]
    subprocess.run(command, cwd=ROOT, check=True, capture_output=True, text=True)
    return out


def folder_of(arm: str, scratch: Path) -> Path:
    return so101_folder(scratch) if arm == "so101" else GENERATED / arm


def problem(arm: str, kin: Any, solver: FixedPointSolver, steps: int) -> tuple[FloatArray, Any]:
    """Targets (N, m) and q0 (n,) of the case."""
    q_nominal = paper_scan(steps) if arm == "paper_arm" else sines(HOME[arm], steps)
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    q_nominal = np.clip(q_nominal, lower, upper)
    return solver.task_position(q_nominal), q_nominal[0]


def best(repeat: int, runs: Sequence[Callable[[], object]]) -> list[float]:
    """The shortest CPU time of each run over ``repeat`` rounds, the runs in turn each round."""
    out = [float("inf")] * len(runs)
    for _ in range(repeat):
        for index, run in enumerate(runs):
            start = time.process_time()
            run()
            out[index] = min(out[index], time.process_time() - start)
    return out


def measure(arm: str, name: str, folder: Path, steps: int, repeat: int) -> Timing:
    kin = fpik_codegen.load(folder)
    solver = FixedPointSolver.from_solver(kin, name)
    x, q0 = problem(arm, kin, solver, steps)
    iterations = solver.iterations if solver.iterations is not None else 1
    result = solver.track(x, q0)
    visited = [np.array(q) for q in result.q]  # 1-D joint vectors, as a user holds them
    module = kin.implementation.module
    points = solver.points
    functions = [getattr(module, f"position_jacobian_{p}") for p in points]

    def user() -> None:
        for q in visited:
            for _ in range(iterations):
                for point in points:
                    kin.position_jacobian(q, point)

    def raw() -> None:
        for q in visited:
            for _ in range(iterations):
                for function in functions:
                    function(q)

    step, user_calls, module_calls = best(repeat, [lambda: solver.track(x, q0), user, raw])
    return Timing(
        f"{arm}/{name}",
        solver.method.value,
        kin.n_joints,
        solver.m,
        iterations,
        step / steps,
        user_calls / steps,
        module_calls / steps,
    )


def profile(case: str, steps: int, scratch: Path) -> None:
    arm, name = case.split("/")
    kin = fpik_codegen.load(folder_of(arm, scratch))
    solver = FixedPointSolver.from_solver(kin, name)
    x, q0 = problem(arm, kin, solver, steps)
    solver.track(x, q0)
    profiler = cProfile.Profile()
    profiler.runcall(solver.track, x, q0)
    pstats.Stats(profiler).sort_stats("tottime").print_stats(20)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--profile", metavar="CASE", help="e.g. ur5/ik: print its profile")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore", GainWarning)
    with tempfile.TemporaryDirectory() as scratch:
        if args.profile:
            profile(args.profile, args.steps, Path(scratch))
            return 0
        so101 = so101_folder(Path(scratch))
        rows = []
        for arm, name in CASES:
            folder = so101 if arm == "so101" else GENERATED / arm
            rows.append(measure(arm, name, folder, args.steps, args.repeat))
    print(
        f"Python track, {args.steps} steps at 1 kHz, NumPy kinematics, best of {args.repeat} "
        "(CPU time)"
    )
    print(
        f"  {'case':<18}{'method':<14}{'n':>3}{'m':>3}{'it':>4}{'us/step':>10}"
        f"{'user calls':>12}{'ratio':>7}{'module calls':>14}{'ratio':>7}"
    )
    for r in rows:
        print(
            f"  {r.label:<18}{r.method:<14}{r.n:>3}{r.m:>3}{r.iterations:>4}"
            f"{r.step * 1e6:>10.1f}{r.user_calls * 1e6:>12.1f}{r.ratio:>7.2f}"
            f"{r.module_calls * 1e6:>14.1f}{r.step / r.module_calls:>7.2f}"
        )
    print(
        "  user calls: kin.position_jacobian(q, point), 1-D, once per point per iteration; "
        "module calls: the generated functions themselves"
    )
    by_label = {r.label: r for r in rows}
    paper = by_label["paper_arm/tool"]
    ur5 = by_label["ur5/ik"]
    print("\ntargets:")
    verdict = "PASS" if paper.ratio <= 2.0 else "FAIL"
    print(f"  paper_arm/tool step <= 2x its user calls: {paper.ratio:.2f}x  {verdict}")
    verdict = "PASS" if ur5.step <= 200e-6 else "FAIL"
    print(f"  6-joint pose step (ur5/ik) <= 200 us: {ur5.step * 1e6:.0f} us  {verdict}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
