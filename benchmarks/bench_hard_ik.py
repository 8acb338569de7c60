"""Hard IK cases on real arms: this project's C pose tracker against roboticstoolbox and
pinocchio, side by side in one run.

    python benchmarks/bench_hard_ik.py [--quick] [--out REPORT.md] [--plots DIR]
        [--arms ur5 puma560 panda iiwa7] [--repeat 2]

Cases (benchmarks/hard_cases.py, seeded, targets = poses of nominal joints inside the limits):
(a) wrist, elbow and shoulder singular crossings of UR5, Puma 560, Panda and iiwa7, 6 s at
1 kHz, three exact crossings each (sigma_min of the pose Jacobian reported along the path);
(b) ten 10 s runs per 7-joint arm whose nominal comes to 0.15-0.3 rad of some limits;
(c) cold start: 200 random reachable poses per arm from random starts inside the limits.

Methods, every configuration printed with its figures: our C pose trackers (OURS below: one
generated solver per entry, via ``load_solver``), warm-started ``ik_LM``, ``ik_NR``, ``ik_GN``
(roboticstoolbox-python ETS, C++) and a damped-least-squares CLIK in pinocchio's canonical form.
Time per step is CPU time, best of ``--repeat`` runs of the whole case; ratios are to the first
OURS entry. Errors are taken after the first 0.2 s; near a crossing: within 50 ms of it.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hard_cases
import numpy as np
import our_solvers
import peers
from bench_real_arms import pose_error, rtb_chain
from numpy.typing import NDArray

from fpik_codegen.spec.loader import load_arm

FloatArray = NDArray[np.float64]
ROOT = Path(__file__).resolve().parent.parent

#: Our solver configurations: label and the arm file's solver entry (one line each).
OURS: list[tuple[str, dict[str, Any]]] = [
    ("ours gauss_newton", {"pose": "tool", "length": 0.3}),
    (
        "ours gauss_newton 2 it",
        {"pose": "tool", "length": 0.3, "iterations": 2, "method": "gauss_newton"},
    ),
    ("ours fixed_point+linear", {"pose": "tool", "length": 0.3, "predictor": "linear"}),
    ("ours fixed_point", {"pose": "tool", "length": 0.3, "method": "fixed_point"}),
]
#: The configuration the targets are for: a solver declared with only its task.
TARGET_CONFIG = "ours gauss_newton"
#: Cold start of our solvers: solve_pose with its defaults (its own budget and restarts).
OURS_COLD: dict[str, Any] = {}

SETTLE = 0.2  #: errors are taken after this many seconds
WINDOW = 0.05  #: half width of the window around a crossing [s]
AT_LIMIT = 1e-9  #: a joint this close to a limit is at it [rad]
#: Cold-start success: position [m], orientation [rad], inside the limits.
COLD_POSITION, COLD_ORIENTATION = 1e-5, np.radians(0.005)

_RTB_WARM = {"ilimit": 30, "slimit": 1, "tol": 1e-14, "joint_limits": True}
_RTB_COLD = {"ilimit": 30, "slimit": 100, "tol": 1e-14, "joint_limits": True}
#: Peers for tracking: label, configuration (printed), runner(context, targets, q0) -> (q, number
#: of failed steps, each holding the previous solution).
PEER_TRACKERS: list[tuple[str, str, Callable[..., tuple[FloatArray, int]]]] = [
    (
        "ik_LM",
        "rtb ETS ik_LM, method chan, k 1.0, ilimit 30, slimit 1, tol 1e-14, joint_limits, warm",
        lambda c, t, q0: peers.rtb_track(c.ets, "ik_LM", t, q0, {**_RTB_WARM, "k": 1.0}),
    ),
    (
        "ik_NR",
        "rtb ETS ik_NR, pinv, pinv_damping 0, ilimit 30, slimit 1, tol 1e-14, joint_limits, warm",
        lambda c, t, q0: peers.rtb_track(c.ets, "ik_NR", t, q0, {**_RTB_WARM, "pinv": True}),
    ),
    (
        "ik_GN",
        "rtb ETS ik_GN, pinv, pinv_damping 0, ilimit 30, slimit 1, tol 1e-14, joint_limits, warm",
        lambda c, t, q0: peers.rtb_track(c.ets, "ik_GN", t, q0, {**_RTB_WARM, "pinv": True}),
    ),
    (
        "ik_LM no limits",
        "rtb ETS ik_LM as above but joint_limits=False (solutions past a limit accepted)",
        lambda c, t, q0: peers.rtb_track(
            c.ets, "ik_LM", t, q0, {**_RTB_WARM, "k": 1.0, "joint_limits": False}
        ),
    ),
    (
        "CLIK 1 it",
        "pinocchio DLS CLIK, damp 1e-12, DT 1, 1 iteration per step, clipped to the limits, warm",
        lambda c, t, q0: peers.clik_track(c.pin, t, q0, 1, 1.0, 1e-12),
    ),
    (
        "CLIK 1 it d1e-6",
        "pinocchio DLS CLIK, damp 1e-6, DT 1, 1 iteration per step, clipped to the limits, warm",
        lambda c, t, q0: peers.clik_track(c.pin, t, q0, 1, 1.0, 1e-6),
    ),
    (
        "CLIK 3 it d1e-6",
        "pinocchio DLS CLIK, damp 1e-6, DT 1, 3 iterations per step, clipped to the limits, warm",
        lambda c, t, q0: peers.clik_track(c.pin, t, q0, 3, 1.0, 1e-6),
    ),
]
#: Peers for the cold start: label, configuration, solver(context, T, q0) -> q.
PEER_SOLVERS: list[tuple[str, str, Callable[..., FloatArray]]] = [
    (
        "ik_LM",
        "rtb ETS ik_LM, method chan, k 1.0, ilimit 30, slimit 100 (random restarts), tol 1e-14",
        lambda c, t, q0: peers.rtb_solve(c.ets, "ik_LM", t, q0, {**_RTB_COLD, "k": 1.0}),
    ),
    (
        "ik_NR",
        "rtb ETS ik_NR, pinv, ilimit 30, slimit 100 (random restarts), tol 1e-14",
        lambda c, t, q0: peers.rtb_solve(c.ets, "ik_NR", t, q0, {**_RTB_COLD, "pinv": True}),
    ),
    (
        "ik_GN",
        "rtb ETS ik_GN, pinv, ilimit 30, slimit 100 (random restarts), tol 1e-14",
        lambda c, t, q0: peers.rtb_solve(c.ets, "ik_GN", t, q0, {**_RTB_COLD, "pinv": True}),
    ),
    (
        "CLIK",
        "pinocchio canonical CLIK: DT 0.1, damp 1e-12, IT_MAX 1000, eps 1e-7, no restarts",
        lambda c, t, q0: peers.clik_solve(c.pin, t, q0, 1e-7, 1000, 0.1, 1e-12),
    ),
]


@dataclass(frozen=True)
class ArmContext:
    name: str
    kin: Any
    ets: Any
    pin: peers.PinocchioArm
    ours: dict[str, Any]  #: label -> CTracker


@dataclass(frozen=True)
class Row:
    """One method on one case (or on a group of runs, aggregated)."""

    case: str
    method: str
    seconds_per_step: float
    pos_max: float  #: [m]
    pos_rms: float
    ori_max: float  #: [rad]
    ori_rms: float
    cross_pos: float  #: max near the crossings [m] (nan: no crossing)
    cross_ori: float
    qd_max: float  #: [rad/s]
    qdd_max: float  #: [rad/s^2]
    at_limit: int  #: steps with a joint within AT_LIMIT of a limit
    outside: int  #: steps with a joint beyond a limit by more than AT_LIMIT
    failed: int = 0  #: steps the peer failed (the previous solution held)
    runs_at_limit: int = 0  #: runs with a step at or past a limit


@dataclass
class Trace:
    """What a plot needs of one method on one case."""

    position: dict[str, FloatArray] = field(default_factory=dict)
    accel: dict[str, FloatArray] = field(default_factory=dict)


def best_of(repeat: int, run: Callable[[], Any]) -> tuple[float, Any]:
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.process_time()
        result = run()
        best = min(best, time.process_time() - start)
    return best, result


def context(name: str) -> ArmContext:
    spec = load_arm(ROOT / "examples" / f"{name}.yaml")
    kin = hard_cases.kinematics(name)
    ours = {label: our_solvers.solver_for(name, entry) for label, entry in OURS}
    return ArmContext(name, kin, rtb_chain(spec), peers.pinocchio_model(spec), ours)


def self_check(ctx: ArmContext) -> str:
    """The peers' models against the generated pose at random joints inside the limits."""
    rng = np.random.default_rng(3)
    lower, upper = ctx.kin.joint_limits[:, 0], ctx.kin.joint_limits[:, 1]
    q = lower + (upper - lower) * rng.random((50, len(lower)))
    reference = ctx.kin.pose(q)
    rtb = max(float(np.max(np.abs(ctx.ets.fkine(qk).A - reference[k]))) for k, qk in enumerate(q))
    pin = float(np.max(np.abs(ctx.pin.pose(q) - reference)))
    if max(rtb, pin) > 1e-9:
        raise SystemExit(f"{ctx.name}: a peer's model differs from the generated pose")
    return f"{ctx.name}: |ETS fkine - pose| {rtb:.1e}, |pinocchio - pose| {pin:.1e} (<= 1e-9)"


def metrics(
    ctx: ArmContext, case: hard_cases.Case, method: str, seconds: float, q: FloatArray, failed: int
) -> tuple[Row, FloatArray, FloatArray]:
    targets = ctx.kin.pose(case.q)
    position, angle = pose_error(ctx.kin.pose(q), targets)
    late = int(SETTLE * hard_cases.RATE)
    window = int(WINDOW * hard_cases.RATE)
    near = [i for c in case.crossings if c >= late for i in range(c - window, c + window + 1)]
    near = [i for i in near if i < len(q)]
    rate = hard_cases.RATE
    qd = np.diff(q[late:], axis=0) * rate
    qdd = np.diff(q[late:], 2, axis=0) * rate**2
    accel = np.zeros(len(q))
    accel[1:-1] = np.max(np.abs(np.diff(q, 2, axis=0)), axis=1) * rate**2
    lower, upper = ctx.kin.joint_limits[:, 0], ctx.kin.joint_limits[:, 1]
    outside = np.any((q < lower - AT_LIMIT) | (q > upper + AT_LIMIT), axis=1)
    at = np.any((np.abs(q - lower) <= AT_LIMIT) | (np.abs(q - upper) <= AT_LIMIT), axis=1)
    p, a = position[late:], angle[late:]
    row = Row(
        case.name,
        method,
        seconds / len(q),
        float(p.max()),
        float(np.sqrt(np.mean(p**2))),
        float(a.max()),
        float(np.sqrt(np.mean(a**2))),
        float(position[near].max()) if near else float("nan"),
        float(angle[near].max()) if near else float("nan"),
        float(np.abs(qd).max()),
        float(np.abs(qdd).max()),
        int(np.sum(at & ~outside)),
        int(np.sum(outside)),
        failed,
        int(np.any(at | outside)),
    )
    return row, position, accel


def run_case(
    ctx: ArmContext, case: hard_cases.Case, repeat: int, trace: Trace | None = None
) -> list[Row]:
    targets = ctx.kin.pose(case.q)
    q0 = case.q[0]
    rows = []
    for label, tracker in ctx.ours.items():
        x = tracker.target(targets)
        seconds, result = best_of(repeat, lambda t=tracker, x=x: t.track(x, q0))
        rows.append(metrics(ctx, case, label, seconds, result.q, 0))
    for label, _, runner in PEER_TRACKERS:
        seconds, (q, failed) = best_of(repeat, lambda r=runner: r(ctx, targets, q0))
        rows.append(metrics(ctx, case, label, seconds, q, failed))
    if trace is not None:
        for row, position, accel in rows:
            trace.position[row.method], trace.accel[row.method] = position, accel
    return [r for r, _, _ in rows]


def aggregate(name: str, rows: list[Row]) -> Row:
    """Rows of the same method over several runs: maxima, RMS over all steps, sums."""
    return Row(  # the runs have the same length: the mean of their mean squares is the total's
        name,
        rows[0].method,
        float(np.mean([r.seconds_per_step for r in rows])),
        max(r.pos_max for r in rows),
        float(np.sqrt(np.mean([r.pos_rms**2 for r in rows]))),
        max(r.ori_max for r in rows),
        float(np.sqrt(np.mean([r.ori_rms**2 for r in rows]))),
        float("nan"),
        float("nan"),
        max(r.qd_max for r in rows),
        max(r.qdd_max for r in rows),
        sum(r.at_limit for r in rows),
        sum(r.outside for r in rows),
        sum(r.failed for r in rows),
        sum(r.runs_at_limit for r in rows),
    )


@dataclass(frozen=True)
class ColdRow:
    method: str
    successes: int
    count: int
    seconds: float  #: total CPU time
    pos_median: float


def cold(ctx: ArmContext, count: int) -> list[ColdRow]:
    problems = hard_cases.cold_problems(ctx.name, count)
    lower, upper = ctx.kin.joint_limits[:, 0], ctx.kin.joint_limits[:, 1]

    def judge(label: str, seconds: float, q: FloatArray) -> ColdRow:
        position, angle = pose_error(ctx.kin.pose(q), problems.targets)
        inside = np.all((q >= lower) & (q <= upper), axis=1)
        ok = (position <= COLD_POSITION) & (angle <= COLD_ORIENTATION) & inside
        return ColdRow(label, int(ok.sum()), count, seconds, float(np.median(position)))

    rows = []
    for label, tracker in ctx.ours.items():

        def solve_all(t: Any = tracker) -> FloatArray:
            return np.array(
                [
                    t.solve(t.target(T), q0, **OURS_COLD).q
                    for T, q0 in zip(problems.targets, problems.q0, strict=True)
                ]
            )

        seconds, q = best_of(1, solve_all)
        rows.append(judge(label, seconds, q))
    for label, _, solver in PEER_SOLVERS:

        def peer_all(s: Callable[..., FloatArray] = solver) -> FloatArray:
            return np.array(
                [s(ctx, T, q0) for T, q0 in zip(problems.targets, problems.q0, strict=True)]
            )

        seconds, q = best_of(1, peer_all)
        rows.append(judge(label, seconds, q))
    return rows


# -- report --------------------------------------------------------------------------------------
def _g(value: float, scale: float = 1.0) -> str:
    return "-" if not np.isfinite(value) else f"{value * scale:.3g}"


def table(rows: list[Row], reference: dict[str, float], long: bool = False) -> list[str]:
    head = (
        "| case | method | us/step | x ours | pos max [mm] | pos RMS [mm] | ori max [deg] "
        "| ori RMS [deg] | near crossing [mm / deg] | qd max [rad/s] | qdd max [rad/s^2] "
        f"| {'runs at limit' if long else 'steps at limit'} | steps outside | failed steps held |"
    )
    lines = [head, "|" + "---|" * 14]
    deg = float(np.degrees(1.0))
    for r in rows:
        ref = reference.get(r.case, float("nan"))
        limit = f"{r.runs_at_limit} ({r.at_limit} steps)" if long else str(r.at_limit)
        lines.append(
            f"| {r.case} | {r.method} | {r.seconds_per_step * 1e6:.2f} | "
            f"{r.seconds_per_step / ref:.1f} | {_g(r.pos_max, 1e3)} | {_g(r.pos_rms, 1e3)} | "
            f"{_g(r.ori_max, deg)} | {_g(r.ori_rms, deg)} | "
            f"{_g(r.cross_pos, 1e3)} / {_g(r.cross_ori, deg)} | {r.qd_max:.3g} | "
            f"{r.qdd_max:.4g} | {limit} | {r.outside} | {r.failed or ''} |"
        )
    return lines


def cold_table(rows: list[ColdRow]) -> list[str]:
    lines = [
        "| method | success | total [s] | per problem [us] | per success [us] "
        "| median pos error [mm] |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        per_success = r.seconds / r.successes * 1e6 if r.successes else float("inf")
        lines.append(
            f"| {r.method} | {r.successes}/{r.count} | {r.seconds:.3f} | "
            f"{r.seconds / r.count * 1e6:.0f} | {per_success:.0f} | {r.pos_median * 1e3:.3g} |"
        )
    return lines


def checks(
    crossing_rows: dict[str, list[Row]],
    long_rows: dict[str, list[Row]],
    cold_rows: dict[str, list[ColdRow]],
) -> list[str]:
    lines = []
    ok = "PASS", "FAIL"
    for label, _ in OURS:
        tag = f"{label}{' (target configuration)' if label == TARGET_CONFIG else ''}"

        def accurate(r: Row) -> bool:
            return r.pos_max <= 1e-5 and np.degrees(r.ori_max) <= 0.005

        for arm, rows in crossing_rows.items():
            mine = [r for r in rows if r.method == label]
            good = all(accurate(r) and r.outside == 0 and r.qdd_max <= 100 for r in mine)
            worst = max(mine, key=lambda r: r.pos_max)
            lines.append(
                f"{ok[not good]} {tag} {arm} crossings: <= 0.01 mm / 0.005 deg, inside the "
                f"limits, qdd <= 100 rad/s^2 (worst {worst.case}: {worst.pos_max * 1e3:.3g} mm, "
                f"{np.degrees(max(r.ori_max for r in mine)):.3g} deg, "
                f"qdd {max(r.qdd_max for r in mine):.4g}, outside {sum(r.outside for r in mine)})"
            )
        for arm, rows in long_rows.items():
            r = next(r for r in rows if r.method == label)
            good = accurate(r) and r.at_limit + r.outside == 0
            lines.append(
                f"{ok[not good]} {tag} {arm} long runs: <= 0.01 mm / 0.005 deg, no step at a "
                f"limit ({r.pos_max * 1e3:.3g} mm, {np.degrees(r.ori_max):.3g} deg, "
                f"{r.runs_at_limit} runs / {r.at_limit + r.outside} steps at or past a limit)"
            )
        for arm in ("ur5", "panda"):
            if arm not in cold_rows:
                continue
            rows_c = {r.method: r for r in cold_rows[arm]}
            mine_c, lm = rows_c[label], rows_c["ik_LM"]
            good = mine_c.successes >= 0.975 * mine_c.count and mine_c.seconds <= lm.seconds
            lines.append(
                f"{ok[not good]} {tag} {arm} cold start: >= 97.5% success in <= ik_LM's total "
                f"time ({mine_c.successes}/{mine_c.count} in {mine_c.seconds:.3f} s; ik_LM "
                f"{lm.successes}/{lm.count} in {lm.seconds:.3f} s)"
            )
        for arm, rows in crossing_rows.items():
            mine_t = np.mean([r.seconds_per_step for r in rows if r.method == label])
            lm_t = np.mean([r.seconds_per_step for r in rows if r.method == "ik_LM"])
            lines.append(
                f"{ok[not lm_t >= 5 * mine_t]} {tag} {arm} tracking step >= 5x faster than warm "
                f"ik_LM ({mine_t * 1e6:.2f} us vs {lm_t * 1e6:.2f} us: {lm_t / mine_t:.1f}x)"
            )
    for label, _ in OURS[:1]:
        mine = [r for rows in crossing_rows.values() for r in rows if r.method == label]
        worst = max(r.pos_max for r in mine)
        lines.append(
            f"{ok[not worst <= 1e-7]} moonshot {label}: crossings <= 1e-4 mm "
            f"(worst {worst * 1e3:.3g} mm)"
        )
        for arm in ("ur5", "panda"):
            if arm in cold_rows:
                rows_c = {r.method: r for r in cold_rows[arm]}
                good = rows_c[label].seconds <= rows_c["ik_LM"].seconds / 3
                lines.append(
                    f"{ok[not good]} moonshot {label} {arm}: cold start in <= 1/3 of ik_LM's "
                    f"total time ({rows_c[label].seconds:.3f} s vs {rows_c['ik_LM'].seconds:.3f} s)"
                )
        for arm, rows in crossing_rows.items():
            if arm in ("ur5", "puma560"):
                step = float(np.mean([r.seconds_per_step for r in rows if r.method == label]))
                lines.append(
                    f"{ok[not step <= 1e-6]} moonshot {label} {arm}: 6-joint pose step <= 1 us "
                    f"({step * 1e6:.2f} us)"
                )
    return lines


def best_peers(rows: list[Row]) -> list[str]:
    """Per case: the peer with the smallest max position error among those that stay inside
    the limits, and the one with the smallest max joint acceleration among those within
    0.01 mm."""
    peer_labels = {label for label, _, _ in PEER_TRACKERS}
    lines = []
    for case in dict.fromkeys(r.case for r in rows):
        mine = [r for r in rows if r.case == case and r.method in peer_labels]
        inside = [r for r in mine if r.outside == 0] or mine
        accurate = min(inside, key=lambda r: r.pos_max)
        good = [r for r in inside if r.pos_max <= 1e-5]
        smooth = min(good, key=lambda r: r.qdd_max) if good else None
        lines.append(
            f"- {case}: most accurate peer inside the limits {accurate.method} "
            f"({accurate.pos_max * 1e3:.3g} mm, qdd {accurate.qdd_max:.4g}); smoothest within "
            + (f"0.01 mm {smooth.method} (qdd {smooth.qdd_max:.4g})" if smooth else "0.01 mm: none")
        )
    return lines


def plot(directory: Path, arm: str, case: hard_cases.Case, trace: Trace) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    centre = next(c for c in case.crossings if c >= SETTLE * hard_cases.RATE)
    span = slice(max(0, centre - 300), min(len(case.q), centre + 300))
    t = np.arange(len(case.q))[span] / hard_cases.RATE
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    styles = ("-", "--", "-.", ":")
    for k, method in enumerate(trace.position):
        style = {"label": method, "linestyle": styles[k % len(styles)], "linewidth": 1.2}
        top.semilogy(t, np.maximum(trace.position[method][span], 1e-12) * 1e3, **style)
        bottom.semilogy(t, np.maximum(trace.accel[method][span], 1e-3), **style)
    top.set_ylabel("position error [mm]")
    bottom.set_ylabel("max |joint acceleration| [rad/s$^2$]")
    bottom.set_xlabel("time [s]")
    for axes in (top, bottom):
        axes.axvline(centre / hard_cases.RATE, color="grey", linewidth=0.8, linestyle=":")
    top.legend(fontsize=7, ncol=2, loc="upper right")
    top.set_title(f"{arm}: {case.name} ({case.description}), 1 kHz")
    figure.tight_layout()
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"hard_{arm}_{case.name.replace(' ', '_')}.png"
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--arms", nargs="*", default=list(hard_cases.ARMS))
    parser.add_argument("--repeat", type=int, default=2, help="time: best of this many runs")
    parser.add_argument("--quick", action="store_true", help="short cases, a smoke run")
    parser.add_argument("--out", type=Path, help="also write the report (markdown) here")
    parser.add_argument("--plots", type=Path, help="write one crossing plot per arm here")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.arms) - set(hard_cases.ARMS))
    if unknown:
        parser.error(f"unknown arms {unknown} (available: {', '.join(hard_cases.ARMS)})")
    try:
        import pinocchio  # noqa: F401
        import roboticstoolbox  # noqa: F401
    except ImportError as exc:
        print(f"roboticstoolbox-python and pin are needed ({exc})", file=sys.stderr)
        return 2
    quick = args.quick
    seconds = 1.5 if quick else 6.0  # one crossing (at 1 s) in a quick run, else three
    long_count, long_seconds = (1, 2.0) if quick else (10, 10.0)
    cold_count = 10 if quick else 200
    repeat = 1 if quick else args.repeat
    report = [
        "# Hard IK cases: singular crossings, 7-joint arms near their limits, cold start",
        "",
        f"{'Quick run (short cases). ' if quick else ''}1 kHz; errors after {SETTLE} s; "
        f"'near crossing': within {WINDOW * 1e3:.0f} ms of each exact crossing; time per step: "
        f"CPU time, best of {repeat}; 'x ours': time per step / that of '{OURS[0][0]}'; "
        f"'at limit': within {AT_LIMIT:g} rad of a limit.",
        "",
        "Configurations:",
        "",
    ]
    report += [
        f"- {label}: C tracker (`load_solver`), arm file solver `{entry}`" for label, entry in OURS
    ]
    report += [f"- {label}: {text}" for label, text, _ in PEER_TRACKERS]
    report += [
        "- cold start, ours: the C solver's `solve(target(T), q0)` with its defaults (each "
        "attempt 50 iterations for gauss_newton, 1000 for fixed_point; up to 16 deterministic "
        "restarts for gauss_newton, none for fixed_point; tol 1e-9 m on the stacked error)"
        + (f", options {OURS_COLD}" if OURS_COLD else "")
    ]
    report += [f"- cold start, {label}: {text}" for label, text, _ in PEER_SOLVERS]
    report += ["", "## Self-check", ""]
    crossing_rows: dict[str, list[Row]] = {}
    long_rows: dict[str, list[Row]] = {}
    cold_rows: dict[str, list[ColdRow]] = {}
    sections: list[str] = []
    plots: list[Path] = []
    for arm in args.arms:
        ctx = context(arm)
        report.append(f"- {self_check(ctx)}")
        sections += [f"\n## {arm}", "", "### Singular crossings", ""]
        rows: list[Row] = []
        for k, case in enumerate(hard_cases.crossings(arm, seconds)):
            sigma = hard_cases.sigma_min(ctx.kin, case.q)
            sections.append(
                f"- {case.name}: {case.description}; sigma_min along the path: min "
                f"{sigma.min():.1e}, at the {len(case.crossings)} crossings <= "
                f"{sigma[list(case.crossings)].max():.1e}, median {np.median(sigma):.2g}; "
                f"q at the crossing {np.round(case.q[case.crossings[0]], 4).tolist()}"
            )
            trace = Trace() if (args.plots is not None and k == 0) else None
            rows += run_case(ctx, case, repeat, trace)
            if trace is not None:
                plots.append(plot(args.plots, arm, case, trace))
        crossing_rows[arm] = rows
        reference = {r.case: r.seconds_per_step for r in rows if r.method == OURS[0][0]}
        sections += [""] + table(rows, reference) + [""] + best_peers(rows)
        if len(ctx.kin.joint_limits) > 6:
            runs = hard_cases.long_runs(arm, long_count, long_seconds)
            per_run = [run_case(ctx, case, repeat) for case in runs]
            sigma_low = min(float(hard_cases.sigma_min(ctx.kin, c.q[::10]).min()) for c in runs)
            group = f"{len(runs)} long runs"
            methods = [r.method for r in per_run[0]]
            grouped = [aggregate(group, [rs[i] for rs in per_run]) for i in range(len(methods))]
            long_rows[arm] = grouped
            margin = min(
                float(
                    np.min(
                        np.minimum(
                            c.q - ctx.kin.joint_limits[:, 0], ctx.kin.joint_limits[:, 1] - c.q
                        )
                    )
                )
                for c in runs
            )
            sections += [
                "",
                f"### Long runs near the limits ({len(runs)} x {long_seconds:g} s)",
                "",
                f"Nominal: closest approach to a limit {margin:.3f} rad; sigma_min >= "
                f"{sigma_low:.1e} (every 10th sample). Per run: "
                + "; ".join(f"{c.name}: {c.description}" for c in runs),
                "",
            ]
            ref = {group: grouped[0].seconds_per_step}
            sections += table(grouped, ref, long=True) + [""] + best_peers(grouped)
        cold_rows[arm] = cold(ctx, cold_count)
        sections += ["", f"### Cold start ({cold_count} random reachable poses)", ""]
        sections += cold_table(cold_rows[arm])
        print(f"[{arm} done]", file=sys.stderr, flush=True)
    report += sections
    report += ["", "## Targets", ""] + checks(crossing_rows, long_rows, cold_rows)
    if plots:
        report += ["", "Plots: " + ", ".join(str(p) for p in plots)]
    text = "\n".join(report) + "\n"
    print(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
