"""``track_batch`` throughput against a loop of ``track`` calls, side by side in one run.

    python benchmarks/bench_batch.py [--count 64] [--steps 1000] [--repeat 9]

For each arm and solver (the paper arm's tool and extended trackers, the UR5, Panda and iiwa7
pose trackers): B trajectories of N steps (sums of sines at 1 kHz), tracked by

- a loop of ``load_solver(...).track`` calls (one trajectory per call, one thread),
- ``track_batch`` on one thread and on two (one chunk of trajectories per core), as
  ``load_solver`` builds it: for this machine's CPU (``-march=native -ffp-contract=off``), so
  with AVX it runs ``<NAME>_FP_PACKS`` = 2 packs of 4 trajectories (doubles in 32-byte vectors),
- the same on the scalar lanes (``build_options={"SIMD": False}``: 4 trajectories interleaved,
  the previous round's ``track_batch``).

Wall time, best of ``--repeat`` rounds (each round runs every variant once, in turn, so a slow
spell of a shared machine falls on all of them), reported as ns per trajectory step and as the
ratio of the loop's time to each. Every batch result is checked to equal the loop's
(``track_batch`` gives each trajectory exactly what ``track`` gives it). Needs a C compiler.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

import fpik_codegen
from fpik_codegen.runtime.c_tracker import CTracker
from fpik_codegen.runtime.cbuild import find_compiler, native_target

ROOT = Path(__file__).resolve().parent.parent
FloatArray = NDArray[np.float64]

HOME = {
    "paper_arm": [0.0, 0.3, 0.4],
    "ur5": [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    "panda": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785],
    "iiwa7": [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0],
}
CASES: tuple[tuple[str, str], ...] = (
    ("paper_arm", "tool"),
    ("paper_arm", "extended"),
    ("ur5", "pose"),
    ("panda", "pose"),
    ("iiwa7", "pose"),
)


def trajectory(home: Sequence[float], steps: int, seed: int) -> FloatArray:
    rng = np.random.default_rng(seed)
    t = np.arange(steps) / 1000.0
    freqs = rng.uniform(0.1, 0.3, len(home))
    phase = rng.uniform(0.0, 2 * np.pi, len(home))
    return np.asarray(np.array(home) + 0.3 * np.sin(2 * np.pi * freqs * t[:, None] + phase))


def interleaved_best(repeat: int, runs: dict[str, Callable[[], object]]) -> dict[str, float]:
    """The best wall time of each run over ``repeat`` rounds, every round running each once in
    turn (so a slow spell of a shared machine spreads over all of them, not over one)."""
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(repeat):
        for label, run in runs.items():
            start = time.perf_counter()
            run()
            best[label] = min(best[label], time.perf_counter() - start)
    return best


def targets(
    kin: fpik_codegen.Kinematics, tracker: CTracker, q: FloatArray, points: Sequence[str]
) -> FloatArray:
    if tracker.task == "pose":
        return np.asarray(tracker.target(kin.pose(q)))
    return np.concatenate([kin.position(q, p) for p in points], axis=-1)


def measure(arm: str, name: str, args: argparse.Namespace) -> list[str]:
    """The figures of one arm's solver: the loop of track, then track_batch on vectors and on
    scalar lanes, one thread and two."""
    folder = ROOT / "generated" / arm
    kin = fpik_codegen.load(folder)
    default = fpik_codegen.load_solver(folder, name)
    scalar = fpik_codegen.load_solver(folder, name, build_options={"SIMD": False})
    trajectories = [trajectory(HOME[arm], args.steps, seed) for seed in range(args.count)]
    x = np.stack([targets(kin, default, q, default.points) for q in trajectories])
    q0 = np.stack([q[0] for q in trajectories])
    per = args.count * args.steps

    def loop_of_track() -> list[object]:
        return [default.track(x[b], q0[b]) for b in range(args.count)]

    reference = np.stack([default.track(x[b], q0[b]).q for b in range(args.count)])
    runs: dict[str, Callable[[], object]] = {"loop": loop_of_track}
    for label, tracker in (("vectors", default), ("scalar lanes", scalar)):
        for threads in (1, 2):
            if not np.array_equal(tracker.track_batch(x, q0, threads=threads).q, reference):
                raise SystemExit(f"{arm}/{name}: track_batch ({label}, {threads} threads) != track")
            runs[f"{label} {threads}T"] = partial(tracker.track_batch, x, q0, threads=threads)
    best = interleaved_best(args.repeat, runs)
    loop = best["loop"]
    cells = [f"loop {loop / per * 1e9:.0f}"]
    for label, seconds in list(best.items())[1:]:
        cells.append(f"{label} {seconds / per * 1e9:.0f} ({loop / seconds:.2f}x)")
    return cells


def machine() -> str:
    """What load_solver compiles for here: -march=native's target, whether it has AVX."""
    command = tuple(find_compiler())
    target = native_target(command) or "(no -march=native: portable build)"
    avx = any(word in ("-mavx", "+avx") for word in target.split())
    cpu = target.split()[0] if target else "?"
    return f"{' '.join(command)} {cpu}, AVX {'yes: vectors' if avx else 'no: scalar lanes'}"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=64, help="trajectories B")
    parser.add_argument("--steps", type=int, default=1000, help="steps N per trajectory")
    parser.add_argument("--repeat", type=int, default=9)
    args = parser.parse_args(argv)
    print(
        f"{args.count} trajectories x {args.steps} steps, 10 iterations per step (the solvers'"
        f" defaults), wall time, best of {args.repeat}; {os.cpu_count()} CPUs; {machine()}; ns per"
        " step (ratio: loop of track / this; 1T, 2T: threads)"
    )
    for arm, name in CASES:
        print(f"{arm}/{name}: " + ", ".join(measure(arm, name, args)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
