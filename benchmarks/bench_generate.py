"""End-to-end generation time per example arm: `fpik-gen ARM.yaml -o TMP`, as a user runs it
(interpreter start-up and imports included), best of a few runs, side by side in one run; then
the same for long synthetic chains (standard DH, joints with alpha 0, pi/2 and 0.3 in turn, so
runs of parallel joints and tilted links alternate), which show how generation scales.

    python benchmarks/bench_generate.py [--repeat 3] [--chains 16 24 32]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fpik_codegen.spec.loader import load_arm

ROOT = Path(__file__).resolve().parent.parent


def time_command(args: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True)
        best = min(best, time.perf_counter() - start)
    return best


def chain_arm(n: int) -> str:
    """A standard-DH chain of ``n`` revolute joints, tool and mid-chain points."""
    rows = [
        f"  - {{name: r{i}, type: revolute, d: 0.1, a: 0.2, alpha: {('0', 'pi/2', '0.3')[i % 3]}}}"
        for i in range(n)
    ]
    points = f"points:\n  tool: {{frame: tool}}\n  middle: {{frame: {n // 2}}}\n"
    return f"name: chain{n}\nconvention: standard\njoints:\n" + "\n".join(rows) + "\n" + points


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--chains", type=int, nargs="*", default=[16, 24, 32])
    args = parser.parse_args()
    baseline = time_command([sys.executable, "-c", "import fpik_codegen.codegen.cli"], args.repeat)
    print(f"{'arm':<14} {'joints':>6} {'end-to-end [s]':>15} {'minus imports [s]':>18}")
    with tempfile.TemporaryDirectory() as tmp:
        for arm in sorted((ROOT / "examples").glob("*.yaml")):
            command = [sys.executable, "-m", "fpik_codegen", str(arm), "-q"]
            command += ["-o", str(Path(tmp) / arm.stem)]
            seconds = time_command(command, args.repeat)
            joints = load_arm(arm).n_joints
            print(f"{arm.stem:<14} {joints:>6} {seconds:>15.2f} {seconds - baseline:>18.2f}")
        for n in args.chains:
            arm = Path(tmp) / f"chain{n}.yaml"
            arm.write_text(chain_arm(n))
            command = [sys.executable, "-m", "fpik_codegen", str(arm), "-q"]
            command += ["-o", str(Path(tmp) / arm.stem)]
            seconds = time_command(command, 1)
            print(f"{arm.stem:<14} {n:>6} {seconds:>15.2f} {seconds - baseline:>18.2f}")
    print(f"(interpreter start-up + imports alone: {baseline:.2f} s; chains: one run each)")


if __name__ == "__main__":
    main()
