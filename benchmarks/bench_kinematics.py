"""Benchmark of the generated ``position_jacobian_tool``: the current generator's C against the
generator's C before the angle sums, hand-written eqs. 2-3 and CasADi's C, and batched throughput
from Python.

Part 1 (C, paper arm, ns per call): generates examples/paper_arm.yaml into a temporary folder;
takes the generator's output before the angle sums from git (``--before``, default the commit
before them; symbols renamed ``before_*``); and for each compiler and flag set builds, with the
same flags and each in its own translation unit, the generated ``paper_arm_kinematics.c``, the
one before, ``benchmarks/handwritten/paper_arm_handwritten.c`` (eqs. 2-3 by hand),
``paper_arm_casadi.c`` (CasADi's ``Function.generate`` of the same functions) and CasADi's C of
the tool position with its Jacobian by CasADi's own AD, linked with
``benchmarks/handwritten/bench_harness.c``. Three workloads (see bench_harness.c): ``random``
configurations (independent calls), ``smooth`` (a trajectory moving each joint about 1e-3 rad
per call, as a tracking loop evaluates the kinematics) and ``dependent`` (that trajectory with
each call waiting for the previous one's result: the latency inside an iteration). Flag sets
include fused multiply-add (``-mfma -ffp-contract=fast``: gcc contracts nothing in ISO C mode
unless told; clang contracts within a statement once FMA is available). It reports ns per call
(min over repetitions of each chunk, summed: robust against other load; and the median of whole
sweeps), the ratios, the sin/cos calls alone (the floor all share), and checks that all results
agree to 1e-12.

Part 2 (C, before/after for more arms): the same before/after comparison for the other example
arms' ``position_jacobian_tool`` (``benchmarks/handwritten/bench_arm.c``).

Part 3 (Python, configurations per second, 1e6 configurations in one batch): the generated NumPy
module, a hand-written vectorised NumPy version, the C backend through ``load(OUT, "c")`` and
CasADi's ``Function.map``.

    python benchmarks/bench_kinematics.py [--cc gcc clang] [--flags "-O2" "-O3 -march=native"]
        [--modes random smooth dependent] [--reps 40] [--arms ur5 puma560 panda]
"""

from __future__ import annotations

import argparse
import json
import platform
import re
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
AD = "paper_arm_casadi_ad"
#: The last commit whose generator had no angle sums (its generated/ is the "before").
BEFORE = "6139533"
FLAGS = ["-O2", "-O2 -mfma -ffp-contract=fast", "-O3 -march=native"]
MODES = ["random", "smooth", "dependent"]
IMPLS = ["generated", "before", "handwritten", "casadi", "casadi_ad"]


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


def write_before(arm: str, revision: str, out: Path) -> bool:
    """``before_<arm>_kinematics.c/.h``: the checked-in C of ``revision``, every symbol of the arm
    prefixed with ``before_``. False if git or the revision is not available, or no revision
    is given (``--before ''``: no 'before' column)."""
    if not revision:
        return False
    texts = {}
    for suffix in ("c", "h"):
        path = f"generated/{arm}/{arm}_kinematics.{suffix}"
        result = subprocess.run(
            ["git", "-C", str(ROOT), "show", f"{revision}:{path}"],
            capture_output=True,
            text=True,
            check=False,
        )
        if result.returncode != 0:
            return False
        text = re.sub(rf"\b{arm}_", f"before_{arm}_", result.stdout)
        texts[suffix] = re.sub(rf"\b{arm.upper()}_", f"BEFORE_{arm.upper()}_", text)
    for suffix, text in texts.items():
        (out / f"before_{arm}_kinematics.{suffix}").write_text(text)
    return True


def _tag(flags: list[str]) -> str:
    return re.sub(r"\W+", "_", "_".join(flags))


def compile_objects(
    cc: str, flags: list[str], sources: list[Path], work: Path, extra: list[str]
) -> list[str]:
    objects = []
    for source in sources:
        obj = work / f"{source.stem}-{cc}-{_tag(flags)}.o"
        command = [cc, "-std=c99", *flags, *extra, "-c", str(source), "-o", str(obj)]
        subprocess.run(command, check=True)
        objects.append(str(obj))
    return objects


def run_paper_arm(
    cc: str, flags: list[str], out: Path, work: Path, reps: int, modes: list[str], before: bool
) -> list[dict[str, Any]]:
    sources = [out / "paper_arm_kinematics.c", HANDWRITTEN / "paper_arm_handwritten.c"]
    sources += [out / "paper_arm_casadi.c", out / f"{AD}.c", HANDWRITTEN / "bench_harness.c"]
    if before:
        sources.append(out / "before_paper_arm_kinematics.c")
    extra = [f"-I{out}", f"-I{HANDWRITTEN}", *(["-DHAVE_BEFORE"] if before else [])]
    objects = compile_objects(cc, flags, sources, work, extra)
    exe = work / f"bench-{cc}-{_tag(flags)}"
    subprocess.run([cc, *flags, *objects, "-o", str(exe), "-lm"], check=True)
    results = []
    for mode in modes:
        run = subprocess.run([str(exe), str(reps), mode], check=True, capture_output=True)
        results.append(json.loads(run.stdout))
    return results


def run_arm(
    arm: str, cc: str, flags: list[str], out: Path, work: Path, reps: int, mode: str
) -> dict[str, Any]:
    spec = load_arm(ROOT / "examples" / f"{arm}.yaml")
    defines = [f"-DARM={arm}", f"-DN_JOINTS={spec.n_joints}"]
    defines += [f'-DHEADER="{arm}_kinematics.h"', f'-DBEFORE_HEADER="before_{arm}_kinematics.h"']
    defines += ["-DHAS_PARAMS"] if spec.parameters else []
    sources = [out / f"{arm}_kinematics.c", out / f"before_{arm}_kinematics.c"]
    objects = compile_objects(cc, flags, sources, work, [f"-I{out}"])
    objects += compile_objects(
        cc, flags, [HANDWRITTEN / "bench_arm.c"], work, [f"-I{out}", *defines]
    )
    exe = work / f"bench-{arm}-{cc}-{_tag(flags)}"
    subprocess.run([cc, *flags, *objects, "-o", str(exe), "-lm"], check=True)
    run = subprocess.run([str(exe), str(reps), mode], check=True, capture_output=True)
    result: dict[str, Any] = json.loads(run.stdout)
    return result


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


def _ratio(a: dict[str, Any] | None, b: dict[str, Any] | None) -> str:
    if a is None or b is None:
        return "n/a"
    return f"{a['min'] / b['min']:.2f} / {a['median'] / b['median']:.2f}"


def part1(args: argparse.Namespace, out: Path, work: Path, before: bool) -> bool:
    print(f"\n## 1. C, paper arm, ns per call (min / median, {args.reps} sweeps of 65536)\n")
    header = "| workload | compiler | flags | generated | before | hand-written | CasADi C "
    header += "| CasADi AD | sin/cos alone | gen/before | gen/hand | gen/CasADi | gen/AD |"
    print(header)
    print("|" + "---|" * 13)
    ok = True
    rows: dict[str, list[str]] = {mode: [] for mode in args.modes}
    for cc in args.cc:
        if shutil.which(cc) is None:
            print(f"| | {cc} | (not installed) |" + " |" * 11)
            continue
        version = subprocess.run([cc, "--version"], capture_output=True, text=True)
        name = version.stdout.splitlines()[0]
        for flags in args.flags:
            results = run_paper_arm(cc, flags.split(), out, work, args.reps, args.modes, before)
            for r in results:
                got = {k: r.get(k) for k in IMPLS}
                cells = [r["mode"], name, f"-std=c99 {flags}"]
                cells += [
                    f"{got[k]['min']:.1f} / {got[k]['median']:.1f}" if got[k] else "n/a"
                    for k in IMPLS
                ]
                cells.append(f"{r['trig_only']['min']:.1f}")
                cells += [_ratio(got["generated"], got[k]) for k in IMPLS[1:]]
                rows[r["mode"]].append("| " + " | ".join(cells) + " |")
                worst = max(got[k]["max_diff"] for k in IMPLS[1:] if got[k])
                if worst > 1e-12:
                    print(f"  results differ by {worst:.3g}: {r}", file=sys.stderr)
                    ok = False
    for mode in args.modes:
        print("\n".join(rows[mode]))
    return ok


def part2(args: argparse.Namespace, out: Path, work: Path) -> bool:
    print("\n## 2. C, other arms, position_jacobian_tool ns per call (min), generated vs before\n")
    print("| arm | workload | compiler | flags | generated | before | gen/before |")
    print("|---|---|---|---|---|---|---|")
    ok = True
    for arm in args.arms:
        write_output(generate(load_arm(ROOT / "examples" / f"{arm}.yaml")), out / "arms")
        for path in (out / "arms").glob(f"{arm}_kinematics.*"):
            shutil.copy(path, out / path.name)
        if not write_before(arm, args.before, out):
            print(f"| {arm} | (no generated/{arm} at {args.before}) |" + " |" * 5)
            continue
        for cc in args.cc:
            if shutil.which(cc) is None:
                continue
            for flags in args.flags:
                for mode in args.modes:
                    r = run_arm(arm, cc, flags.split(), out, work, args.reps, mode)
                    ratio = r["generated"] / r["before"]
                    cells = [arm, mode, cc, f"-std=c99 {flags}", f"{r['generated']:.1f}"]
                    cells += [f"{r['before']:.1f}", f"{ratio:.2f}"]
                    print("| " + " | ".join(cells) + " |")
                    ok = ok and r["max_diff"] <= 1e-12
    return ok


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cc", nargs="+", default=["gcc", "clang"], help="compilers to try")
    parser.add_argument("--flags", nargs="+", default=FLAGS, help="flag sets (quoted)")
    parser.add_argument("--modes", nargs="+", default=MODES, choices=MODES)
    parser.add_argument("--reps", type=int, default=40, help="timed sweeps per implementation")
    parser.add_argument("--arms", nargs="*", default=["ur5", "puma560", "panda"])
    parser.add_argument("--before", default=BEFORE, help="git revision of the 'before' C")
    parser.add_argument("--count", type=int, default=1_000_000, help="batch size for part 3")
    parser.add_argument("--runs", type=int, default=5, help="best-of runs for part 3")
    args = parser.parse_args(argv)

    print(f"# position_jacobian_tool ({platform.machine()}, {platform.python_version()})")
    with tempfile.TemporaryDirectory(prefix="fpik-bench-") as tmp:
        out = Path(tmp) / "paper_arm"
        work = Path(tmp) / "work"
        work.mkdir()
        write_output(generate(load_arm(ROOT / "examples" / "paper_arm.yaml")), out)
        write_casadi_ad(out)
        before = write_before("paper_arm", args.before, out)
        if not before and args.before:
            print(f"(no generated/paper_arm at {args.before}: the 'before' column is n/a)")
        ok = part1(args, out, work, before)
        ok = (part2(args, out, work) if args.arms else True) and ok

        print(f"\n## 3. Python, one batch of {args.count:g} configurations (best of {args.runs})\n")
        rows = python_throughput(out, args.count, args.runs)
        base = rows[0][1]
        print("| implementation | configurations/s | vs generated NumPy | max diff |")
        print("|---|---|---|---|")
        for label, rate, error in rows:
            print(f"| {label} | {rate / 1e6:.2f} M | {rate / base:.1f}x | {error:.1e} |")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
