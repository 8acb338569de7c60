"""End-to-end generation time per example arm: `fpik-gen ARM.yaml -o TMP`, as a user runs it
(interpreter start-up and imports included), best of a few runs, side by side in one run; then
the same for long synthetic chains, which show how generation scales: standard DH, d 0.1, a 0.2,
a tool point and a mid-chain point, in two families of twists:

* ``cycle``: alpha 0, pi/2 and 0.3 in turn, so runs of parallel joints and tilted links alternate;
* ``generic``: alpha_i = i/7 rad, no two axes parallel (no angle sums), the worst case.

    python benchmarks/bench_generate.py [--repeat 3] [--chains 16 24 32]
        [--twists cycle generic] [--timeout 600] [--skip-examples]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from fpik_codegen.spec.loader import load_arm

ROOT = Path(__file__).resolve().parent.parent


def time_command(args: list[str], repeat: int, timeout: float | None = None) -> float:
    """Best wall time of ``repeat`` runs; inf if a run exceeds ``timeout`` seconds."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        try:
            subprocess.run(args, check=True, capture_output=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return float("inf")
        best = min(best, time.perf_counter() - start)
    return best


TWISTS: dict[str, Callable[[int], str]] = {
    "cycle": lambda i: ("0", "pi/2", "0.3")[i % 3],
    "generic": lambda i: f"{i}/7",
}


def chain_arm(n: int, twists: str = "cycle") -> str:
    """A standard-DH chain of ``n`` revolute joints (twists from :data:`TWISTS`), tool and
    mid-chain points."""
    alpha = TWISTS[twists]
    rows = [
        f"  - {{name: r{i}, type: revolute, d: 0.1, a: 0.2, alpha: {alpha(i)}}}" for i in range(n)
    ]
    points = f"points:\n  tool: {{frame: tool}}\n  middle: {{frame: {n // 2}}}\n"
    name = f"chain{n}" if twists == "cycle" else f"{twists}{n}"
    return f"name: {name}\nconvention: standard\njoints:\n" + "\n".join(rows) + "\n" + points


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--chains", type=int, nargs="*", default=[16, 24, 32])
    parser.add_argument("--twists", nargs="*", choices=sorted(TWISTS), default=["cycle", "generic"])
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per chain run")
    parser.add_argument("--skip-examples", action="store_true")
    args = parser.parse_args()
    baseline = time_command([sys.executable, "-c", "import fpik_codegen.codegen.cli"], args.repeat)
    print(f"{'arm':<14} {'joints':>6} {'end-to-end [s]':>15} {'minus imports [s]':>18}")
    with tempfile.TemporaryDirectory() as tmp:
        for arm in [] if args.skip_examples else sorted((ROOT / "examples").glob("*.yaml")):
            command = [sys.executable, "-m", "fpik_codegen", str(arm), "-q"]
            command += ["-o", str(Path(tmp) / arm.stem)]
            seconds = time_command(command, args.repeat)
            joints = load_arm(arm).n_joints
            print(f"{arm.stem:<14} {joints:>6} {seconds:>15.2f} {seconds - baseline:>18.2f}")
        for twists in args.twists:
            for n in args.chains:
                stem = f"chain{n}" if twists == "cycle" else f"{twists}{n}"
                arm = Path(tmp) / f"{stem}.yaml"
                arm.write_text(chain_arm(n, twists))
                command = [sys.executable, "-m", "fpik_codegen", str(arm), "-q"]
                command += ["-o", str(Path(tmp) / arm.stem)]
                seconds = time_command(command, 1, args.timeout)
                if seconds == float("inf"):
                    print(f"{stem:<14} {n:>6} {'> ' + str(args.timeout):>15} {'timeout':>18}")
                else:
                    print(f"{stem:<14} {n:>6} {seconds:>15.2f} {seconds - baseline:>18.2f}")
                sys.stdout.flush()
    print(
        f"(interpreter start-up + imports alone: {baseline:.2f} s; chains: one run each, "
        f"chainN: alpha 0, pi/2, 0.3 in turn; genericN: alpha_i = i/7)"
    )


if __name__ == "__main__":
    main()
