"""End-to-end generation time per example arm: `fpik-gen ARM.yaml -o TMP`, as a user runs it
(interpreter start-up and imports included), best of a few runs, side by side in one run.

    python benchmarks/bench_generate.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def time_command(args: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    baseline = time_command([sys.executable, "-c", "import fpik_codegen.codegen.cli"], args.repeat)
    print(f"{'arm':<14} {'joints':>6} {'end-to-end [s]':>15} {'minus imports [s]':>18}")
    with tempfile.TemporaryDirectory() as tmp:
        for arm in sorted((ROOT / "examples").glob("*.yaml")):
            command = [sys.executable, "-m", "fpik_codegen", str(arm), "-q"]
            command += ["-o", str(Path(tmp) / arm.stem)]
            seconds = time_command(command, args.repeat)
            joints = sum(1 for line in arm.read_text().splitlines() if "type:" in line)
            print(f"{arm.stem:<14} {joints:>6} {seconds:>15.2f} {seconds - baseline:>18.2f}")
    print(f"(interpreter start-up + imports alone: {baseline:.2f} s)")


if __name__ == "__main__":
    main()
