"""The bounds on hostile input, measured end to end (`fpik-gen` as a user runs it, interpreter
start-up and imports included, best of a few runs), side by side in one run:

* refusals at the caps: a URDF entity bomb (10^11 characters if it were expanded), an 8 MiB URDF
  (beyond the element bound), a URDF at the element bound naming an unknown link among ~25,000
  (parsed, then the "did you mean" lookup skipped), a URDF of 8,000 movable joints, an arm file
  at the character cap and one at the token bound (parsed, then too many joints), an arm file of
  200 solvers; each must be refused within 2 s;
* the fixed joints between two movable joints (every one rotated by rpy): generation time against
  their number, which must stay flat or linear (folding is bounded per joint);
* generation time against the number of solvers on one arm (1 to the cap, 16), which must grow
  linearly;
* long regular DH chains up to the joint cap (32), the families whose nested rotations share
  subexpressions everywhere: every twist pi/2, twists alternating +pi/2 / -pi/2, twists 0 and
  pi/2 alternating, every third joint prismatic, standard and modified DH (d 0.1, a 0.2, a tool
  and a mid-chain point); generation time (wall and CPU) must stay polynomial in the number of
  joints;
* the "did you mean" lookup over the most names it compares with (in-process).

    python benchmarks/bench_hostile.py [--repeat 3] [--fixed 0 3 6 12 24] [--solvers 1 4 16]
                                       [--joints 8 16 24 32]
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fpik_codegen.spec.loader import MAX_SOLVERS
from fpik_codegen.spec.urdf import MAX_ELEMENTS, MAX_SUGGEST, MAX_URDF_BYTES, _did_you_mean
from fpik_codegen.spec.yaml_reader import MAX_CHARS, MAX_TOKENS


def run(args: list[str], repeat: int, timeout: float = 600.0) -> tuple[float, int]:
    """Best wall time of ``repeat`` runs and the exit status."""
    best, code = float("inf"), -1
    for _ in range(repeat):
        start = time.perf_counter()
        try:
            done = subprocess.run(args, capture_output=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            return float("inf"), -1
        best = min(best, time.perf_counter() - start)
        code = done.returncode
    return best, code


def run_cpu(args: list[str], repeat: int, timeout: float = 600.0) -> tuple[float, float, int]:
    """Best wall time and best CPU time (user + system of the child) of ``repeat`` runs, and the
    exit status: on a shared machine the CPU time varies much less than the wall time."""
    best, best_cpu, code = float("inf"), float("inf"), -1
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        try:
            done = subprocess.run(args, capture_output=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            return float("inf"), float("inf"), -1
        best = min(best, time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
        best_cpu = min(best_cpu, cpu)
        code = done.returncode
    return best, best_cpu, code


def fixed_chain_urdf(fixed: int) -> str:
    """Two revolute joints with ``fixed`` fixed joints between them, each translated and rotated
    about all three axes (rpy), as real URDFs' sensor and adapter frames are."""
    links = [f'<link name="l{i}"/>' for i in range(fixed + 3)]
    joints = [
        '<joint name="j0" type="revolute"><parent link="l0"/><child link="l1"/>'
        '<origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>'
        '<limit lower="-2" upper="2"/></joint>'
    ]
    for f in range(fixed):
        joints.append(
            f'<joint name="f{f}" type="fixed"><parent link="l{f + 1}"/><child link="l{f + 2}"/>'
            f'<origin xyz="0.01 0.02 0.03" rpy="0.1{f} 0.2{f} 0.3{f}"/></joint>'
        )
    joints.append(
        f'<joint name="j1" type="revolute"><parent link="l{fixed + 1}"/>'
        f'<child link="l{fixed + 2}"/><origin xyz="0.1 0 0" rpy="0.1 0.2 0.3"/>'
        '<axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>'
    )
    return '<robot name="fixed_chain">\n' + "\n".join(links + joints) + "\n</robot>\n"


def unknown_link_urdf(size_cap: int = MAX_URDF_BYTES, tag_cap: int = 1 << 62) -> str:
    """A chain of long link names up to ``size_cap`` bytes or ``tag_cap`` tags, the last
    joint's child unknown."""
    name = "link_with_a_rather_long_descriptive_name_number_{:06d}"
    parts = ['<robot name="big">']
    size, i = 0, 0
    while size < size_cap - 600 and 4 * (i + 1) < tag_cap - 10:
        link = f'<link name="{name.format(i)}"/>\n'
        joint = (
            f'<joint name="j{i}" type="fixed"><parent link="{name.format(i)}"/>'
            f'<child link="{name.format(i + 1)}"/></joint>\n'
        )
        parts += [link, joint]
        size += len(link) + len(joint)
        i += 1
    parts[-1] = parts[-1].replace(name.format(i), name.format(i) + "_typo")
    parts.append("</robot>\n")
    return "".join(parts)


def entity_bomb_urdf(levels: int = 12) -> str:
    """Nested XML entities: ``levels`` of ten-fold references (refused at the DOCTYPE)."""
    lines = ['<!ENTITY lol0 "lol">']
    lines += [f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, levels)]
    subset = "\n  ".join(lines)
    return (
        f'<?xml version="1.0"?>\n<!DOCTYPE robot [\n  {subset}\n]>\n'
        f'<robot name="&lol{levels - 1};"><link name="l0"/></robot>\n'
    )


def many_joints_urdf(count: int) -> str:
    links = [f'<link name="l{i}"/>' for i in range(count + 1)]
    joints = [
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0.1 0 0" rpy="0.1 0 0"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1"/></joint>'
        for i in range(count)
    ]
    return '<robot name="many">\n' + "\n".join(links + joints) + "\n</robot>\n"


def huge_arm_file(size_cap: int = MAX_CHARS, line_cap: int = 1 << 62) -> str:
    """An arm file of joint rows up to ``size_cap`` characters or ``line_cap`` lines."""
    rows = []
    size = 0
    i = 0
    while size < size_cap - 200 and i < line_cap - 10:
        row = f"  - {{name: j{i}, a: 0.1}}\n"
        rows.append(row)
        size += len(row)
        i += 1
    return "name: huge\nconvention: standard\njoints:\n" + "".join(rows)


def solvers_arm(count: int) -> str:
    solvers = "".join(f"  s{i}: {{points: [tool]}}\n" for i in range(count))
    return (
        "name: many\nconvention: standard\njoints:\n"
        "  - {name: j1, d: 0.3, alpha: pi/2, limits: [-2, 2]}\n"
        "  - {name: j2, a: 0.4, limits: [-2, 2]}\n"
        "  - {name: j3, a: 0.3, limits: [-2, 2]}\n"
        f"solvers:\n{solvers}"
    )


#: The long-chain families: label -> (convention, twist of joint i, prismatic every third joint).
CHAIN_FAMILIES: dict[str, tuple[str, tuple[str, str], bool]] = {
    "pi/2": ("standard", ("pi/2", "pi/2"), False),
    "+-pi/2": ("standard", ("pi/2", "-pi/2"), False),
    "0, pi/2": ("standard", ("0", "pi/2"), False),
    "pi/2, prismatic": ("standard", ("pi/2", "pi/2"), True),
    "pi/2, modified": ("modified", ("pi/2", "pi/2"), False),
    "+-pi/2, modified, prismatic": ("modified", ("pi/2", "-pi/2"), True),
}


def chain_arm(joints: int, family: str) -> str:
    """A regular DH chain of ``joints`` joints of one of :data:`CHAIN_FAMILIES`."""
    convention, twists, prismatic = CHAIN_FAMILIES[family]
    rows = []
    for i in range(joints):
        alpha = twists[i % 2]
        if prismatic and i % 3 == 1:
            rows.append(
                f"  - {{name: j{i}, type: prismatic, theta: 0.3, a: 0.2, alpha: {alpha},"
                " limits: [0, 1]}"
            )
        else:
            rows.append(f"  - {{name: j{i}, type: revolute, d: 0.1, a: 0.2, alpha: {alpha}}}")
    return (
        f"name: chain\nconvention: {convention}\njoints:\n"
        + "\n".join(rows)
        + f"\npoints:\n  tool: {{frame: tool}}\n  middle: {{frame: {joints // 2}}}\n"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--fixed", type=int, nargs="*", default=[0, 3, 6, 12, 24])
    parser.add_argument("--solvers", type=int, nargs="*", default=[1, 2, 4, 8, MAX_SOLVERS])
    parser.add_argument("--joints", type=int, nargs="*", default=[8, 16, 24, 32])
    args = parser.parse_args()
    gen = [sys.executable, "-m", "fpik_codegen"]
    imports, _ = run([sys.executable, "-c", "import fpik_codegen.codegen.cli"], args.repeat)
    print(f"interpreter start-up and imports: {imports:.2f} s (included below)\n")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        print(f"{'refused input':<48} {'size':>9} {'exit':>5} {'time [s]':>9}")
        refused = [
            ("URDF entity bomb (12 levels)", "bomb.urdf", entity_bomb_urdf()),
            ("8 MiB URDF (over the element bound)", "big.urdf", unknown_link_urdf()),
            (
                "URDF at the element bound, unknown link",
                "unknown.urdf",
                unknown_link_urdf(tag_cap=MAX_ELEMENTS),
            ),
            ("URDF of 8,000 movable joints", "many.urdf", many_joints_urdf(8000)),
            ("arm file at the character cap (over tokens)", "huge.yaml", huge_arm_file()),
            (
                "arm file at the token bound (too many joints)",
                "rows.yaml",
                huge_arm_file(line_cap=MAX_TOKENS),
            ),
            ("arm file of 200 solvers", "solvers.yaml", solvers_arm(200)),
        ]
        for label, file_name, text in refused:
            path = work / file_name
            path.write_text(text)
            seconds, code = run([*gen, str(path), "-q", "-o", str(work / "out")], args.repeat)
            size = f"{len(text.encode()) / (1 << 20):.2f} MiB"
            print(f"{label:<48} {size:>9} {code:>5} {seconds:>9.2f}")

        print(f"\n{'fixed rotated joints between 2 movable':<48} {'exit':>5} {'time [s]':>9}")
        for fixed in args.fixed:
            path = work / f"fixed{fixed}.urdf"
            path.write_text(fixed_chain_urdf(fixed))
            seconds, code = run([*gen, str(path), "-q", "-o", str(work / "out")], args.repeat)
            print(f"{fixed:<48} {code:>5} {seconds:>9.2f}")

        print(f"\n{'solvers on a 3-joint arm':<48} {'exit':>5} {'time [s]':>9} {'per solver':>11}")
        base = None
        for count in args.solvers:
            path = work / f"solvers{count}.yaml"
            path.write_text(solvers_arm(count))
            seconds, code = run([*gen, str(path), "-q", "-o", str(work / "out")], args.repeat)
            base = seconds if base is None else base
            extra = (seconds - base) / (count - args.solvers[0]) if count > args.solvers[0] else 0
            print(f"{count:<48} {code:>5} {seconds:>9.2f} {extra:>11.3f}")

        print(f"\n{'long DH chains, joints:':<30}", end="")
        print("".join(f"{n:>14}" for n in args.joints))
        print(f"{'wall / CPU time [s]':<30}")
        for family in CHAIN_FAMILIES:
            print(f"{family:<30}", end="", flush=True)
            for joints in args.joints:
                path = work / f"chain_{joints}.yaml"
                path.write_text(chain_arm(joints, family))
                out = ["-q", "-o", str(work / "out")]
                seconds, cpu, code = run_cpu([*gen, str(path), *out], args.repeat)
                cell = f"{seconds:.1f} / {cpu:.1f}" if code == 0 else f"exit {code}"
                print(f"{cell:>14}", end="", flush=True)
            print()

    names = tuple(f"link_with_a_rather_long_descriptive_name_{i:06d}" for i in range(MAX_SUGGEST))
    start = time.perf_counter()
    hint = _did_you_mean("link_with_a_rather_long_descriptive_name_00017x", names)
    lookup = time.perf_counter() - start
    print(f"\n'did you mean' over {MAX_SUGGEST} names (the most it compares): {lookup:.3f} s")
    print(f"  hint: {hint}")


if __name__ == "__main__":
    main()
