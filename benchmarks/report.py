"""Run the benchmarks and write the performance page, ``docs/performance.md``, with its figures.

    .venv/bin/python benchmarks/report.py [--only [NAME ...]] [--out docs/performance.md]

Each entry of :data:`SECTIONS` is one benchmark script with its arguments, what it measures and
how every peer in it is configured; the page gets, per section, that text and the script's
output of its last run, dated, with the machine it ran on. Adding a benchmark to the page is one
entry in the list. ``--only`` reruns some sections and keeps the others' last output (read back
from the page, with its date), so one benchmark can be refreshed without rerunning all of them;
``--only`` alone reruns none and rewrites the page around the outputs it has.

The benchmarks measure every contender side by side in one run and report ratios; timings on a
shared machine vary by tens of percent between runs, the ratios much less.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "performance.md"
FIGURES = ROOT / "docs" / "figures"


@dataclass(frozen=True)
class Section:
    """One benchmark on the page."""

    name: str  #: the section's anchor and --only name
    title: str
    script: str  #: under benchmarks/
    args: tuple[str, ...]
    measures: str  #: what is measured, and how
    peers: tuple[str, ...]  #: each contender and its configuration
    figures: tuple[str, ...] = field(default=())  #: written by the script under docs/figures
    timeout: float = 3600.0


SECTIONS: list[Section] = [
    Section(
        name="generate",
        title="Generation time",
        script="bench_generate.py",
        args=("--repeat", "2", "--chains", "16", "24"),
        measures=(
            "`fpik-gen ARM.yaml -o TMP` end to end as a user runs it (interpreter start-up and "
            "imports included), best of 2, for every example arm; then synthetic standard-DH "
            "chains (d 0.1, a 0.2, a tool and a mid-chain point) of 16 and 24 joints in two "
            "families of twists: `cycle` (alpha 0, pi/2, 0.3 in turn: runs of parallel joints) "
            "and `generic` (alpha_i = i/7 rad: no parallel joints, the worst case)."
        ),
        peers=("fpik-gen alone (no peer generates this code)",),
    ),
    Section(
        name="kinematics",
        title="Kinematics: one `position_jacobian_tool` call",
        script="bench_kinematics.py",
        args=("--before", "", "--arms", "--reps", "20"),
        measures=(
            "The paper arm's `position_jacobian_tool` in C, ns per call, each implementation in "
            "its own translation unit with the same flags (`-std=c99` plus those shown), for "
            "three workloads: `random` configurations, `smooth` (a trajectory moving each joint "
            "about 1e-3 rad per call, as a tracking loop calls the kinematics) and `dependent` "
            "(that trajectory with each call waiting for the previous call's Jacobian: the "
            "latency inside an iteration). Then one batch of 1e6 configurations from Python."
        ),
        peers=(
            "eqs. 2-3 written by hand in C (`benchmarks/handwritten/paper_arm_handwritten.c`), "
            "the same flags",
            "CasADi's generated C of the same functions (`Function.generate`), and of the tool "
            "position with its Jacobian by CasADi's own algorithmic differentiation",
            "`sin`/`cos` of the same angles alone: the floor every implementation shares",
            "Python: hand-written vectorised NumPy, the C backend through `load()` (batch split "
            "across the cores), CasADi's `Function.map` over the batch",
        ),
    ),
    Section(
        name="tracking",
        title="Tracking the paper's scan",
        script="bench_tracking.py",
        args=("--duration", "10", "--repeat", "3"),
        measures=(
            "The paper's 10 s scan through singularities at 1 kHz, 10 iterations per step: time "
            "per trajectory step and the largest tool error, for every solver variant in Python "
            "and for the generated C trackers (the whole trajectory in one C call through "
            "`load_solver`, and inside one C program against the bare iteration's floor)."
        ),
        peers=(
            "roboticstoolbox-python's `ik_LM` (C++ Levenberg-Marquardt, Chan's damping) through "
            "the ETS object (the DHRobot method adds a Python layer per call), warm-started from "
            "the previous step, `ilimit=30`, `slimit=1` (no random restarts), position mask "
            "`[1,1,1,0,0,0]`, `joint_limits=False` (the paper arm has none), and `tol=1e-12` or "
            "the tolerance of the same accuracy as the C extended tracker (0.5 e^2, e its RMS "
            "error): as its authors recommend for tracking",
            "the Python baselines: pseudoinverse (Newton) and damped least squares steps in the "
            "same loop",
        ),
    ),
    Section(
        name="real-arms",
        title="Real arms: pose and position tracking",
        script="bench_real_arms.py",
        args=("--quick", "--plot", "docs/figures/pose_tracking_panda.png"),
        measures=(
            "5 s at 1 kHz of sums of sines (0.3 rad, 0.1-0.3 Hz) around a working configuration "
            "of the UR5, Panda, Puma 560 and KUKA iiwa 7, inside the limits; errors after the "
            "first 0.2 s; the C trackers with the arm file's defaults (A = -2/S, 10 iterations, "
            "linear predictor, clamp). CPU time per step, best of 3. Also: the gain bound S "
            "against independent samples of the Jacobians, `track_batch` throughput and the "
            "Python solver's time per step."
        ),
        peers=(
            "roboticstoolbox-python's `ik_LM` on the same targets through the ETS object built "
            "from the same chain (checked against the generated pose), warm-started from the "
            "previous step, `ilimit=30`, `slimit=1`, `joint_limits=True` (the ETS carries the "
            "file's limits), `mask=[1,1,1,0,0,0]` for the position task, and `tol` = 0.5 e^2 "
            "with e the C tracker's largest error (the same accuracy)",
        ),
        figures=("pose_tracking_panda.png",),
    ),
    Section(
        name="python-solver",
        title="The Python solver: a tracking step against its kinematics calls",
        script="bench_python_solver.py",
        args=("--steps", "1000", "--repeat", "5"),
        measures=(
            "`FixedPointSolver.from_solver(kin, name).track` on the NumPy kinematics, 1000 "
            "steps at 1 kHz (the paper arm: its scan; the real arms: sums of sines around a "
            "working configuration; the SO-101 generated from its URDF with `--solver pose "
            "--snap-angles 1e-4`), with each solver's own settings: CPU time per step, best "
            "of 5 rounds in which the track and the two kinds of kinematics calls run in turn. "
            "The ratio is the step over the kinematics calls its iterations need when a user "
            "makes them: the share of a step that is the solver's own work."
        ),
        peers=(
            "a user's calls for the same iterations: `kin.position_jacobian(q, point)` with a "
            "1-D `q` through `fpik_codegen.load`, once per task point per iteration, at the "
            "joints the solver visited",
            "the generated module's `position_jacobian_<point>(q)` called directly (no "
            "argument checks)",
        ),
    ),
    Section(
        name="hard-ik",
        title="Hard cases: singular crossings, 7-joint arms near their limits, cold starts",
        script="bench_hard_ik.py",
        args=("--plots", "docs/figures"),
        measures=(
            "Exact singular crossings (sigma_min <= 6e-12 at each) of the wrist, elbow and "
            "shoulder of the UR5, Puma 560, Panda and KUKA iiwa 7, 6 s at 1 kHz; ten 10 s runs "
            "per 7-joint arm whose nominal comes within 0.15-0.3 rad of its limits; 200 random "
            "reachable poses per arm from random starts. Errors after the first 0.2 s; joint "
            "speed and acceleration by finite differences of the solution; CPU time per step, "
            "best of 2, every method in the same run. The targets of a solver declared with "
            "only its task (the Gauss-Newton method) are checked at the end, PASS or FAIL."
        ),
        peers=(
            "our C pose trackers (`load_solver`): the Gauss-Newton default (1 iteration per "
            "step), the same with 2, and eq. 1 (10 iterations, certified A = -2/S) with and "
            "without the linear predictor",
            "roboticstoolbox-python's ETS `ik_LM` (method chan, k 1.0, ilimit 30, slimit 1, "
            "tol 1e-14, joint_limits), warm from the previous step, which it keeps when a step "
            "fails; `ik_NR` and `ik_GN` with pinv; for the cold start slimit 100 (its random "
            "restarts)",
            "pinocchio's damped-least-squares CLIK loop (log6 error, frame Jacobian, damp 1e-12 "
            "or 1e-6, DT 1, 1 or 3 iterations per step, clipped to the limits); cold: the "
            "documented loop (DT 0.1, IT_MAX 1000, eps 1e-7)",
        ),
        figures=(
            "hard_ur5_wrist_crossing.png",
            "hard_puma560_wrist_crossing.png",
            "hard_panda_wrist_crossing.png",
            "hard_iiwa7_wrist_crossing.png",
        ),
    ),
    Section(
        name="batch",
        title="`track_batch` throughput",
        script="bench_batch.py",
        args=("--count", "64", "--steps", "1000", "--repeat", "5"),
        measures=(
            "64 trajectories of 1000 steps, 10 iterations per step: wall time per trajectory "
            "step, best of 5 rounds in which every variant runs once in turn; every batch "
            "result is checked equal to the loop's."
        ),
        peers=(
            "a loop of `load_solver(...).track` calls from Python (one trajectory per call)",
            "`track_batch` on vectors (2 packs of 4 doubles, `load_solver`'s build for this "
            "CPU) on one and two threads, and on the scalar lanes (`build_options={'SIMD': "
            "False}`)",
        ),
    ),
]

BEGIN = "<!-- output: {name} -->"
END = "<!-- end output: {name} -->"


def machine() -> str:
    def first(command: list[str]) -> str:
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=20, check=False)
        except (OSError, subprocess.TimeoutExpired):
            return "not installed"
        return (done.stdout or done.stderr).splitlines()[0] if done.returncode == 0 else "n/a"

    cpu = "unknown CPU"
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        found = re.search(r"model name\s*:\s*(.+)", cpuinfo.read_text())
        cpu = found.group(1).strip() if found else cpu
    return (
        f"{platform.machine()}, {cpu}, {os.cpu_count()} cores; Python "
        f"{platform.python_version()}; gcc: {first(['gcc', '--version'])}; "
        f"clang: {first(['clang', '--version'])}"
    )


def now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def run(section: Section) -> str:
    command = [sys.executable, str(ROOT / "benchmarks" / section.script), *section.args]
    print(f"running {' '.join(command[1:])}", file=sys.stderr, flush=True)
    try:
        done = subprocess.run(
            command,
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=section.timeout,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return f"(timed out after {section.timeout:g} s)"
    text = done.stdout.rstrip()
    if done.returncode != 0:
        text += f"\n(exit status {done.returncode})\n{done.stderr.strip()[-2000:]}"
    return text


def previous_outputs(page: Path) -> dict[str, str]:
    """Each section's last output block on ``page``, with the machine it ran on in its date
    line (a page that named the machine once, above the sections, gets it moved there)."""
    if not page.is_file():
        return {}
    text = page.read_text()
    header = re.search(r"^Machine: (.+)\.$", text, flags=re.MULTILINE)
    out = {}
    for section in SECTIONS:
        begin, end = BEGIN.format(name=section.name), END.format(name=section.name)
        if begin in text and end in text:
            block = text.split(begin, 1)[1].split(end, 1)[0]
            if header is not None:
                block = re.sub(r"_Run on ([^_;]+?)\._", rf"_Run on \1; {header.group(1)}._", block)
            out[section.name] = block
    return out


def render(section: Section, block: str) -> str:
    lines = [f"## {section.title}", "", section.measures, "", "Peers and their configuration:", ""]
    lines += [f"- {peer}" for peer in section.peers]
    command = " ".join(
        (".venv/bin/python benchmarks/" + section.script, *(a or "''" for a in section.args))
    )
    lines += ["", f"Run as `{command}`:", ""]
    lines += [BEGIN.format(name=section.name) + block + END.format(name=section.name), ""]
    lines += [f"![{section.title}](figures/{figure})" for figure in section.figures]
    return "\n".join(lines).rstrip() + "\n"


def output_block(text: str, date: str, where: str) -> str:
    return f"\n\n_Run on {date}; {where}._\n\n```text\n{text}\n```\n\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    names = [s.name for s in SECTIONS]
    parser.add_argument(
        "--only",
        nargs="*",
        choices=names,
        help="rerun only these sections (none: rewrite the page from its last outputs)",
    )
    parser.add_argument("--out", type=Path, default=PAGE)
    args = parser.parse_args(argv)
    kept = previous_outputs(args.out)
    today = now()
    parts = [
        "# Performance",
        "",
        "Written by `benchmarks/report.py`, which runs every benchmark below and writes this "
        "page and its figures; each section says when it last ran. Every benchmark measures "
        "its contenders side by side in one run and reports ratios; timings on a shared "
        "machine vary by tens of percent between runs, the ratios much less. The peers come "
        'with the `bench` extra: `.venv/bin/pip install ".[bench]"`.',
        "",
    ]
    for section in SECTIONS:
        if args.only is None or section.name in args.only:
            started, where = now(), machine()
            load = (
                f"; load average {os.getloadavg()[0]:.1f} at the start"
                if os.name == "posix"
                else ""
            )
            block = output_block(run(section), started, where + load)
        else:
            block = kept.get(section.name, output_block("(not run yet)", today, machine()))
        parts.append(render(section, block))
    args.out.write_text("\n".join(parts))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
