"""Benchmark of the paper arm's ``position_jacobian_tool``: generated C against hand-written C and
CasADi's generated C, and batched throughput from Python.

Part 1 (C, ns per call): generates examples/paper_arm.yaml into a temporary folder, then for each
compiler and optimisation level builds, in one run and with the same flags, the generated
``paper_arm_kinematics.c``, ``benchmarks/handwritten/paper_arm_handwritten.c`` (eqs. 2-3 by
hand), ``paper_arm_casadi.c`` (CasADi's ``Function.generate`` of the same functions) and CasADi's
C of the tool position with its Jacobian by CasADi's own AD (how a CasADi user would derive it),
each in its own translation unit, linked with ``benchmarks/handwritten/bench_harness.c``. It
reports ns per call over repeated sweeps of 65536 random configurations (min: the fastest
repetition of each chunk of 1024, summed, robust against other load; median: of whole sweeps),
the ratios of the generated C to the others, the time of the six sin/cos calls alone (a floor all
of them share) and what each spends beyond it; and checks that all results agree to 1e-12.

Part 2 (Python, configurations per second, 1e6 configurations in one batch): the generated NumPy
module, a hand-written vectorised NumPy version, the C backend through ``load(OUT, "c")`` (one C
call per batch; the library is built with ``-O2``) and CasADi's ``Function.map``.

    python benchmarks/bench_kinematics.py [--cc gcc clang] [--opt -O2 -O3] [--reps 60]
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi
import numpy as np

import fpik_codegen
from fpik_codegen.codegen.emitters.casadi_functions import function_outputs, symbolic_inputs
from fpik_codegen.codegen.output import write_output
from fpik_codegen.codegen.pipeline import arm_context, generate
from fpik_codegen.spec.loader import load_arm

ROOT = Path(__file__).resolve().parent.parent
HANDWRITTEN = ROOT / "benchmarks" / "handwritten"
SOURCES = ("paper_arm_kinematics.c", "paper_arm_handwritten.c", "paper_arm_casadi.c")
AD = "paper_arm_casadi_ad"


def write_casadi_ad(out: Path) -> None:
    """CasADi C of the tool position and its Jacobian by CasADi's AD (``casadi.jacobian``), the
    way a CasADi user would derive it, for comparison with the sympy-derived functions."""
    context = arm_context(load_arm(ROOT / "examples" / "paper_arm.yaml"))
    q, p, binding = symbolic_inputs(context)
    (pos,) = function_outputs(
        next(f for f in context.functions if f.name == "position_tool"), binding
    )
    function = casadi.Function(
        f"{AD}_position_jacobian_tool",
        [q, p],
        [pos, casadi.densify(casadi.jacobian(pos, q))],
        ["q", "p"],
        ["pos", "jac"],
    )
    generator = casadi.CodeGenerator(AD, {"with_header": True, "prefix": AD})
    generator.add(function)
    generator.generate(str(out) + "/")


def build_and_time(cc: str, opt: str, out: Path, work: Path, reps: int) -> dict[str, Any]:
    flags = ["-std=c99", opt]
    objects = []
    for source in (*SOURCES, f"{AD}.c", "bench_harness.c"):
        folder = HANDWRITTEN if (HANDWRITTEN / source).is_file() else out
        obj = work / f"{Path(source).stem}-{cc}{opt}.o"
        subprocess.run(
            [
                cc,
                *flags,
                f"-I{out}",
                f"-I{HANDWRITTEN}",
                "-c",
                str(folder / source),
                "-o",
                str(obj),
            ],
            check=True,
        )
        objects.append(str(obj))
    exe = work / f"bench-{cc}{opt}"
    subprocess.run([cc, *flags, *objects, "-o", str(exe), "-lm"], check=True)
    result = subprocess.run([str(exe), str(reps)], check=True, capture_output=True, text=True)
    data: dict[str, Any] = json.loads(result.stdout)
    return data


def handwritten_numpy(q: np.ndarray, L1: float = 1.5, L2: float = 0.8, L3: float = 0.5) -> Any:  # noqa: N803
    """Eqs. 2-3 vectorised by hand: q (m, 3) -> pos (m, 3), jac (m, 3, 3)."""
    q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
    c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
    c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
    l3c, l3s = L3 * c23, L3 * s23
    r = L2 * c2 + l3c
    h = L2 * s2 + l3s
    pos = np.stack([c1 * r, s1 * r, L1 - h], axis=-1)
    jac = np.empty((len(q), 3, 3))
    jac[:, 0, 0], jac[:, 0, 1], jac[:, 0, 2] = -s1 * r, -c1 * h, -c1 * l3s
    jac[:, 1, 0], jac[:, 1, 1], jac[:, 1, 2] = c1 * r, -s1 * h, -s1 * l3s
    jac[:, 2, 0], jac[:, 2, 1], jac[:, 2, 2] = 0.0, -r, -l3c
    return pos, jac


def best_of(fn: Callable[[], Any], runs: int) -> tuple[float, Any]:
    best, value = float("inf"), None
    for _ in range(runs):
        start = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - start)
    return best, value


def python_throughput(out: Path, count: int, runs: int) -> list[tuple[str, float, float]]:
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, size=(count, 3))
    numpy_kin = fpik_codegen.load(out, backend="numpy")
    c_kin = fpik_codegen.load(out, backend="c")
    functions = casadi.FileDeserializer(str(out / "paper_arm.casadi")).unpack()
    f = next(g for g in functions if g.name() == "position_jacobian_tool")
    start = time.perf_counter()
    mapped = f.map(count)
    map_setup = time.perf_counter() - start
    p = np.array(list(numpy_kin.parameters.values()))
    q_t = np.ascontiguousarray(q.T)

    def casadi_map() -> Any:
        pos, jac = mapped(q_t, p)
        return np.asarray(pos).T, np.asarray(jac).reshape(3, count, 3).transpose(1, 0, 2)

    cases: list[tuple[str, Callable[[], Any]]] = [
        ("generated NumPy module", lambda: numpy_kin.position_jacobian(q)),
        ("hand-written vectorised NumPy", lambda: handwritten_numpy(q)),
        ("C backend via load(backend='c')", lambda: c_kin.position_jacobian(q)),
        ("CasADi Function.map (serial)", casadi_map),
    ]
    reference = None
    rows = []
    for label, fn in cases:
        seconds, (pos, jac) = best_of(fn, runs)
        if reference is None:
            reference = (pos, jac)
        error = max(np.max(np.abs(pos - reference[0])), np.max(np.abs(jac - reference[1])))
        rows.append((label, count / seconds, error))
    print(f"(CasADi map({count}) construction: {map_setup * 1e3:.1f} ms, not timed)")
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cc", nargs="+", default=["gcc", "clang"], help="compilers to try")
    parser.add_argument("--opt", nargs="+", default=["-O2", "-O3"], help="optimisation flags")
    parser.add_argument("--reps", type=int, default=60, help="timed sweeps per implementation")
    parser.add_argument("--count", type=int, default=1_000_000, help="batch size for part 2")
    parser.add_argument("--runs", type=int, default=5, help="best-of runs for part 2")
    args = parser.parse_args(argv)

    print(f"# paper_arm position_jacobian_tool ({platform.machine()}, {platform.python_version()})")
    with tempfile.TemporaryDirectory(prefix="fpik-bench-") as tmp:
        out = Path(tmp) / "paper_arm"
        write_output(generate(load_arm(ROOT / "examples" / "paper_arm.yaml")), out)
        sweeps = f"{args.reps} sweeps over 65536 configurations"
        print(f"\n## C, ns per call (min / median, {sweeps}; see bench_harness.c)\n")
        write_casadi_ad(out)
        print(
            "| compiler | flags | generated | hand-written | CasADi C | CasADi C (own AD) "
            "| gen/hand | gen/CasADi | gen/CasADi AD | 3 x sin+cos alone "
            "| beyond trig (min): gen / hand / CasADi / AD |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for cc in args.cc:
            if shutil.which(cc) is None:
                print(f"| {cc} | (not installed) |" + " |" * 9)
                continue
            version = subprocess.run([cc, "--version"], capture_output=True, text=True)
            for opt in args.opt:
                r = build_and_time(cc, opt, out, Path(tmp), args.reps)
                gen, hand, cas, ad, trig = (
                    r[k] for k in ("generated", "handwritten", "casadi", "casadi_ad", "trig_only")
                )
                cells = [version.stdout.splitlines()[0], f"-std=c99 {opt}"]
                cells += [f"{t['min']:.1f} / {t['median']:.1f}" for t in (gen, hand, cas, ad)]
                cells += [
                    f"{gen['min'] / t['min']:.3f} / {gen['median'] / t['median']:.3f}"
                    for t in (hand, cas, ad)
                ]
                cells.append(f"{trig['min']:.1f}")
                beyond = [t["min"] - trig["min"] for t in (gen, hand, cas, ad)]
                cells.append(" / ".join(f"{b:.1f}" for b in beyond))
                print("| " + " | ".join(cells) + " |")
                diffs = ("max_diff_handwritten", "max_diff_casadi", "max_diff_casadi_ad")
                if max(r[k] for k in diffs) > 1e-12:
                    print(f"  results differ: {r}", file=sys.stderr)
                    return 1

        print(f"\n## Python, one batch of {args.count:g} configurations (best of {args.runs})\n")
        rows = python_throughput(out, args.count, args.runs)
        base = rows[0][1]
        print("| implementation | configurations/s | vs generated NumPy | max diff |")
        print("|---|---|---|---|")
        for label, rate, error in rows:
            print(f"| {label} | {rate / 1e6:.2f} M | {rate / base:.1f}x | {error:.1e} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
