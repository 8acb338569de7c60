"""Pose and position tracking on real arms: the generated C trackers against roboticstoolbox's
``ik_LM``, in one run.

    python benchmarks/bench_real_arms.py [--duration 5] [--arms ur5 panda puma560 iiwa7]
        [--repeat 3] [--plot docs/figures/pose_tracking_panda.png] [--quick]

Per arm (its generated folder under generated/): 1 kHz sums of sines around a working
configuration (inside the joint limits, away from singularities), the targets taken from the
generated kinematics. Two tasks: ``pose`` (the arm file's pose solver: tool origin and points at
L = 0.3 m along its x and y axes) and ``tool`` (position). The C tracker runs at 1, 3, 10 and 30
iterations per step, with and without the linear predictor, otherwise the file's defaults
(certified A = -2/S, clamp); time per step (best of ``--repeat`` whole-trajectory C calls, CPU
time of the process, as for ik_LM: the machine is shared),
max and RMS position error of the tool origin and orientation error after the first 0.2 s,
and whether a joint left its limits.

``ik_LM`` (roboticstoolbox-python's C++ Levenberg-Marquardt, Chan's damping, its defaults
otherwise) runs on the same targets through the ETS object built from the same chain (checked
against the generated pose to 1e-9), warm-started from the previous step's solution, ``ilimit=30``,
``slimit=1`` (no random restarts), ``joint_limits=True``, ``mask=[1,1,1,0,0,0]`` for the
position task, and ``tol`` set for the same accuracy: 0.5 e^2 with e the C tracker's max error
at 10 iterations with the predictor (so ik_LM stops as soon as it is as accurate; its residual
is 0.5 ||e||^2 of the 6-vector error). Its time per step is the Python loop over steps, one C++
call each.

Also: the bound S of every solver against 200k random configurations (never exceeded, at most
1.5x the sampled maximum) and the time it takes to compute; ``track_batch`` throughput against a
loop of ``track`` calls on 2 threads; the Python solver's time per iteration against its
kinematics calls. Then the issue's targets, PASS or FAIL each.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

import fpik_codegen
from fpik_codegen.codegen.gain_bound import NumericChain, _compute
from fpik_codegen.spec.loader import load_arm

FloatArray = NDArray[np.float64]
T = TypeVar("T")
ROOT = Path(__file__).resolve().parent.parent
#: Working configurations: elbow bent, wrist away from its singularity.
HOME = {
    "ur5": [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    "panda": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785],
    "puma560": [0.0, 0.785, -3.14, 0.0, 0.785, 0.0],
    "stanford_arm": [0.3, 0.8, 0.6, 0.2, 0.9, 0.1],
    "iiwa7": [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0],
}
SETTLE = 0.2  #: errors are taken after this many seconds [s]


@dataclass(frozen=True)
class Run:
    label: str
    seconds_per_step: float
    pos_max: float  # [m]
    pos_rms: float
    ori_max: float  # [rad]
    ori_rms: float
    in_limits: bool
    note: str = ""


def best_of(
    repeat: int, run: Callable[[], T], clock: Callable[[], float] = time.process_time
) -> tuple[float, T]:
    """The shortest time of ``repeat`` runs [s] (CPU time of this process by default: the
    machine is shared, and CPU time does not count the time other jobs hold the core; wall time
    for the multi-threaded runs) and the last run's result."""
    best, result = float("inf"), None
    for _ in range(repeat):
        start = clock()
        result = run()
        best = min(best, clock() - start)
    assert result is not None
    return best, result


def trajectory(home: Sequence[float], seconds: float, seed: int = 1) -> FloatArray:
    """1 kHz sums of sines of amplitude 0.3 rad around ``home`` (0.1-0.3 Hz)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * 1000)) / 1000.0
    freqs = rng.uniform(0.1, 0.3, (2, len(home)))
    phase = rng.uniform(0.0, 2 * np.pi, (2, len(home)))
    wave = 0.6 * np.sin(2 * np.pi * freqs[0] * t[:, None] + phase[0])
    wave += 0.4 * np.sin(2 * np.pi * freqs[1] * t[:, None] + phase[1])
    return np.asarray(np.array(home) + 0.3 * wave)


def pose_error(reached: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Origin distance [m] and rotation angle [rad] between poses (N, 4, 4)."""
    position = np.linalg.norm(reached[:, :3, 3] - target[:, :3, 3], axis=1)
    m = np.swapaxes(target[:, :3, :3], 1, 2) @ reached[:, :3, :3]
    vee = np.stack([m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]], 1)
    angle = np.arctan2(np.linalg.norm(vee, axis=1), np.trace(m, axis1=1, axis2=2) - 1.0)
    return position, angle


def summary(
    label: str, seconds: float, kin: Any, q: FloatArray, targets: FloatArray, note: str = ""
) -> Run:
    late = slice(int(SETTLE * 1000), None)
    position, angle = pose_error(kin.pose(q), targets)
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    inside = bool(np.all((q >= lower) & (q <= upper)))
    p, a = position[late], angle[late]
    rms = float(np.sqrt(np.mean(p**2))), float(np.sqrt(np.mean(a**2)))
    return Run(label, seconds, float(p.max()), rms[0], float(a.max()), rms[1], inside, note)


def z_joint(chain: NumericChain, i: int) -> tuple[FloatArray, FloatArray]:
    """Joint ``i`` of ``chain`` as a motion along z: a rotation C (4 x 4) taking z to its axis u,
    so that its motion about u is C Rz(q) C^T (identity for u = z), and its offset as a constant
    motion along z (4 x 4), to be applied before the joint variable's."""
    u = chain.axis[i]
    z = np.array([0.0, 0.0, 1.0])
    c = np.eye(4)
    if not np.allclose(u, z):
        v = np.cross(z, u)
        s, cos = np.linalg.norm(v), float(z @ u)
        if s < 1e-12:  # u = -z: half turn about x
            c[:3, :3] = np.diag([1.0, -1.0, -1.0])
        else:
            k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
            c[:3, :3] = np.eye(3) + k + k @ k * ((1 - cos) / s**2)
    offset = np.eye(4)
    if chain.revolute[i]:
        co, so = np.cos(chain.offset[i]), np.sin(chain.offset[i])
        offset[:2, :2] = [[co, -so], [so, co]]
    else:
        offset[2, 3] = chain.offset[i]
    return c, offset


def rtb_chain(spec: Any) -> Any:
    """The arm's chain as a roboticstoolbox ETS (constant SE3 links, variable Rz / tz)."""
    from roboticstoolbox import ET, ETS

    chain = NumericChain(spec)
    elements = [ET.SE3(chain.base)]
    for i in range(chain.n):
        c, offset = z_joint(chain, i)
        elements += [ET.SE3(chain.before[i] @ c @ offset)]
        lower, upper = spec.joints[i].limits or (-100.0, 100.0)
        qlim = np.array([lower, upper])
        elements += [ET.Rz(qlim=qlim) if chain.revolute[i] else ET.tz(qlim=qlim)]
        elements += [ET.SE3(c.T @ chain.after[i])]
    elements.append(ET.SE3(chain.tool))
    return ETS(elements)


def ik_lm_run(
    ets: Any, kin: Any, targets: FloatArray, q0: FloatArray, mask: FloatArray, tol: float
) -> tuple[FloatArray, int]:
    q = np.empty((len(targets), len(q0)))
    previous = np.array(q0, dtype=float)
    failures = 0
    for k in range(len(targets)):
        solution = ets.ik_LM(
            targets[k], q0=previous, ilimit=30, slimit=1, tol=tol, mask=mask, joint_limits=True
        )
        failures += not solution.success
        previous = q[k] = solution.q
    return q, failures


def bench_arm(name: str, duration: float, repeat: int, quick: bool) -> tuple[list[Run], dict]:
    folder = ROOT / "generated" / name
    kin = fpik_codegen.load(folder)
    spec = load_arm(ROOT / "examples" / f"{name}.yaml")
    q_nominal = trajectory(HOME[name], duration)
    targets = kin.pose(q_nominal)
    runs: list[Run] = []
    facts: dict[str, Any] = {}
    ets = rtb_chain(spec)
    check = max(float(np.max(np.abs(ets.fkine(q).A - kin.pose(q)))) for q in q_nominal[::500])
    if check > 1e-9:
        raise SystemExit(f"{name}: the roboticstoolbox chain differs from the generated pose")
    iteration_counts = (10,) if quick else (1, 3, 10, 30)
    for task in ("pose", "tool"):
        tracker = fpik_codegen.load_solver(folder, task)
        x = np.concatenate([kin.position(q_nominal, p) for p in tracker.points], axis=1)
        facts[f"{task}_A"] = tracker.config.A
        for iterations in iteration_counts:
            for predictor in ("none", "linear"):
                seconds, result = best_of(
                    repeat,
                    lambda x=x, i=iterations, p=predictor, t=tracker: t.track(
                        x, q_nominal[0], iterations=i, predictor=p
                    ),
                )
                label = f"C {task} it={iterations} pred={predictor}"
                run = summary(label, seconds / len(x), kin, result.q, targets)
                if task == "tool":  # position task: the position error is the task error
                    run = Run(label, run.seconds_per_step, *_tool(result, kin), run.in_limits)
                runs.append(run)
        default = next(r for r in runs if r.label == f"C {task} it=10 pred=linear")
        accuracy = np.hypot(default.pos_max, default.ori_max if task == "pose" else 0.0)
        tol = 0.5 * accuracy**2
        mask = np.ones(6) if task == "pose" else np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
        seconds, (q, failures) = best_of(
            max(1, repeat - 1),
            lambda m=mask, t=tol: ik_lm_run(ets, kin, targets, q_nominal[0], m, t),
        )
        note = f"tol={tol:.2g}" + (f", {failures} steps not converged" if failures else "")
        run = summary(f"ik_LM {task}", seconds / len(targets), kin, q, targets, note)
        if task == "tool":
            position = np.linalg.norm(kin.position(q) - targets[:, :3, 3], axis=1)
            late = position[int(SETTLE * 1000) :]
            run = Run(run.label, run.seconds_per_step, float(late.max()),
                      float(np.sqrt(np.mean(late**2))), 0.0, 0.0, run.in_limits, note)  # fmt: skip
        runs.append(run)
    return runs, facts


def _tool(result: Any, kin: Any) -> tuple[float, float, float, float]:
    late = result.error[int(SETTLE * 1000) :]
    return float(late.max()), float(np.sqrt(np.mean(late**2))), 0.0, 0.0


def bound_check(name: str, samples: int) -> list[str]:
    folder = ROOT / "generated" / name
    kin = fpik_codegen.load(folder)
    spec = load_arm(ROOT / "examples" / f"{name}.yaml")
    limits = np.array(kin.joint_limits)
    limits[~np.isfinite(limits)] = np.sign(limits[~np.isfinite(limits)]) * np.pi
    rng = np.random.default_rng(99)
    q = limits[:, 0] + (limits[:, 1] - limits[:, 0]) * rng.random((samples, kin.n_joints))
    lines = []
    for solver in spec.solvers:
        start = time.perf_counter()
        bound = _compute(spec, solver)
        seconds = time.perf_counter() - start
        if bound is None:
            continue
        weights = solver.weights or (1.0,) * len(solver.points)
        jac = np.concatenate(
            [w * kin.jacobian(q, p) for p, w in zip(solver.points, weights, strict=True)], axis=1
        )
        sampled = float(np.max(np.linalg.svd(jac, compute_uv=False)[:, 0] ** 2))
        ok = sampled <= bound.value <= 1.5 * sampled
        lines.append(
            f"  {name}/{solver.name}: S = {bound.value:.4g}, max of {samples} samples "
            f"{sampled:.4g}, S / sampled = {bound.value / sampled:.3f} "
            f"[{'PASS' if ok else 'FAIL'}], found in {seconds:.2f} s"
        )
    return lines


def batch_throughput(name: str, count: int = 64, steps: int = 1000) -> str:
    folder = ROOT / "generated" / name
    kin = fpik_codegen.load(folder)
    tracker = fpik_codegen.load_solver(folder, "pose")
    trajectories = [trajectory(HOME[name], steps / 1000.0, seed=s) for s in range(count)]
    x = np.stack([tracker.target(kin.pose(q)) for q in trajectories])
    q0 = np.stack([q[0] for q in trajectories])
    wall = time.perf_counter
    loop, _ = best_of(3, lambda: [tracker.track(x[b], q0[b]) for b in range(count)], wall)
    one, _ = best_of(3, lambda: tracker.track_batch(x, q0, threads=1), wall)
    two, _ = best_of(3, lambda: tracker.track_batch(x, q0, threads=2), wall)
    cpu_loop, _ = best_of(3, lambda: [tracker.track(x[b], q0[b]) for b in range(count)])
    cpu_one, _ = best_of(3, lambda: tracker.track_batch(x, q0, threads=1))
    per = count * steps
    return (
        f"  {name}/pose, {count} trajectories x {steps} steps: loop of track {loop / per * 1e9:.0f}"
        f" ns/step, track_batch 1 thread {one / per * 1e9:.0f} ns/step ({loop / one:.2f}x), "
        f"2 threads {two / per * 1e9:.0f} ns/step ({loop / two:.2f}x); CPU time, one thread: "
        f"loop {cpu_loop / per * 1e9:.0f}, track_batch {cpu_one / per * 1e9:.0f} ns/step "
        f"({cpu_loop / cpu_one:.2f}x)"
    )


def python_overhead(name: str, steps: int = 200) -> str:
    kin = fpik_codegen.load(ROOT / "generated" / name)
    solver = fpik_codegen.FixedPointSolver.from_solver(kin, "tool")
    q_nominal = trajectory(HOME[name], steps / 1000.0)
    x = kin.position(q_nominal)
    seconds, result = best_of(3, lambda: solver.track(x, q_nominal[0]))
    q1 = q_nominal[:1]
    calls, _ = best_of(3, lambda: [kin.position_jacobian(q1, "tool") for _ in range(1000)])
    per_iteration = seconds / result.total_iterations
    return (
        f"  {name}/tool, NumPy kinematics: {per_iteration * 1e6:.1f} us per iteration, "
        f"position_jacobian call {calls / 1000 * 1e6:.1f} us: {per_iteration / (calls / 1000):.2f}x"
    )


def print_runs(name: str, runs: list[Run]) -> None:
    print(f"\n{name}")
    print(
        f"  {'run':<28}{'us/step':>9}{'pos max':>10}{'pos RMS':>10}{'ori max':>10}{'ori RMS':>10}"
        f"  limits  note"
    )
    print(f"  {'':<28}{'':>9}{'[mm]':>10}{'[mm]':>10}{'[deg]':>10}{'[deg]':>10}")
    for r in runs:
        print(
            f"  {r.label:<28}{r.seconds_per_step * 1e6:>9.2f}{r.pos_max * 1e3:>10.4g}"
            f"{r.pos_rms * 1e3:>10.4g}{np.degrees(r.ori_max):>10.4g}{np.degrees(r.ori_rms):>10.4g}"
            f"  {'in' if r.in_limits else 'OUT':<6}  {r.note}"
        )


def targets_check(name: str, runs: list[Run]) -> list[str]:
    by = {r.label: r for r in runs}
    pose, tool = by["C pose it=10 pred=linear"], by["C tool it=10 pred=linear"]
    checks = [
        ("pose: position <= 0.15 mm", pose.pos_max <= 0.15e-3),
        ("pose: orientation <= 0.06 deg", np.degrees(pose.ori_max) <= 0.06),
        ("position task <= 0.005 mm", tool.pos_max <= 0.005e-3),
        ("joints within limits", pose.in_limits and tool.in_limits),
        (
            "pose step <= 1/3 of ik_LM",
            pose.seconds_per_step <= by["ik_LM pose"].seconds_per_step / 3,
        ),
        (
            "position step <= 1/3 of ik_LM",
            tool.seconds_per_step <= by["ik_LM tool"].seconds_per_step / 3,
        ),
    ]
    ratio_pose = by["ik_LM pose"].seconds_per_step / pose.seconds_per_step
    ratio_tool = by["ik_LM tool"].seconds_per_step / tool.seconds_per_step
    lines = [f"  {name}: " + ", ".join(f"{t} {'PASS' if ok else 'FAIL'}" for t, ok in checks)]
    lines.append(
        f"  {name}: the default C step is {ratio_pose:.1f}x (pose) and {ratio_tool:.1f}x "
        "(position) faster than ik_LM"
    )
    return lines


def plot(path: Path, name: str, duration: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = ROOT / "generated" / name
    kin = fpik_codegen.load(folder)
    spec = load_arm(ROOT / "examples" / f"{name}.yaml")
    q_nominal = trajectory(HOME[name], duration)
    targets = kin.pose(q_nominal)
    tracker = fpik_codegen.load_solver(folder, "pose")
    result = tracker.track_pose(targets, q_nominal[0])
    accuracy = np.hypot(
        result.position_error[int(SETTLE * 1000) :].max(),
        result.orientation_error[int(SETTLE * 1000) :].max(),
    )
    q_lm, _ = ik_lm_run(rtb_chain(spec), kin, targets, q_nominal[0], np.ones(6), 0.5 * accuracy**2)
    lm_pos, lm_ori = pose_error(kin.pose(q_lm), targets)
    t = np.arange(len(targets)) / 1000.0
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    top.semilogy(t, result.position_error * 1e3, label="fpik C tracker (pose, defaults)")
    top.semilogy(t, np.maximum(lm_pos, 1e-12) * 1e3, label="roboticstoolbox ik_LM", alpha=0.7)
    top.set_ylabel("position error [mm]")
    top.set_ylim(bottom=1e-6)
    bottom.set_ylim(bottom=1e-8)
    for axes in (top, bottom):
        axes.axvline(SETTLE, color="grey", linewidth=0.8, linestyle=":")
    top.legend(loc="upper right")
    bottom.semilogy(t, np.degrees(result.orientation_error), label="fpik C tracker")
    bottom.semilogy(t, np.degrees(np.maximum(lm_ori, 1e-12)), label="ik_LM", alpha=0.7)
    bottom.set_ylabel("orientation error [deg]")
    bottom.set_xlabel("time [s]")
    top.set_title(
        f"{name}: pose tracking at 1 kHz, A = -2/S = {tracker.config.A:.3f}, 10 iterations, "
        "linear predictor"
    )
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    print(f"\nplot written to {path}")


def _has_pose(name: str) -> bool:
    manifest = fpik_codegen.load(ROOT / "generated" / name).manifest
    return any(s.name == "pose" for s in manifest.solvers)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=5.0, help="trajectory length [s]")
    parser.add_argument("--arms", nargs="*", default=["ur5", "panda", "puma560", "iiwa7"])
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    parser.add_argument("--plot", type=Path, help="write the pose-tracking plot (PNG) here")
    parser.add_argument("--plot-arm", default="panda")
    parser.add_argument("--quick", action="store_true", help="10 iterations only, fewer samples")
    parser.add_argument("--plot-only", action="store_true", help="only write the plot")
    args = parser.parse_args(argv)
    try:
        import roboticstoolbox  # noqa: F401
    except ImportError as exc:
        print(f"roboticstoolbox-python is needed for the comparison ({exc})", file=sys.stderr)
        return 2
    arms = [a for a in args.arms if (ROOT / "generated" / a / "manifest.json").is_file()]
    arms = [a for a in arms if a in HOME and _has_pose(a)]
    print(
        f"{args.duration:g} s at 1 kHz per arm; errors after {SETTLE:g} s; C trackers with the "
        "file's defaults (A = -2/S, clamp) unless stated"
    )
    if args.plot_only:
        arms = []
    verdicts: list[str] = []
    for name in arms:
        runs, facts = bench_arm(name, args.duration, args.repeat, args.quick)
        print_runs(f"{name} (pose A = {facts['pose_A']:.4g}, tool A = {facts['tool_A']:.4g})", runs)
        if not args.quick:
            verdicts += targets_check(name, runs)
    if arms:
        print("\nbound S of sigma_max(J_w)^2 over the joint box:")
    for name in arms:
        for line in bound_check(name, 20000 if args.quick else 200000):
            print(line)
    if arms:
        print("\ntrack_batch throughput (pose task):")
        for name in arms[:2]:
            print(batch_throughput(name))
        print("\nPython solver (FixedPointSolver.from_solver, 10 iterations per step):")
        for name in arms[:2]:
            print(python_overhead(name))
    if verdicts:
        print("\nthe issue's targets (10 iterations, linear predictor, file defaults):")
        for line in verdicts:
            print(line)
    if args.plot is not None:
        plot(args.plot, args.plot_arm, args.duration)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
