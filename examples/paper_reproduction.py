"""Reproduce the experiment of Faitli & Tar (Figs. 2-6) with the generated paper arm.

A sinusoidal "scan" through the singularities (docs/theory.md, "The paper's experiment")
gives nominal joints q(t) and the targets x(t) = f(q(t)); each variant tracks x from the known
start q(0), warm-starting every sample from the previous result, with the parameters of Table 1
(A = -1, F(xi) = xi/2 + D, D = 0.3).

    python examples/paper_reproduction.py --out figures/ [--rate 1000] [--duration 10]
        [--iterations 10] [-A -1.0] [-D 0.3] [--arm-dir generated/paper_arm]

Writes PNGs for the tool-only ("transposed") and the tool + elbow ("extended") variants:
fig2 3D nominal vs calculated tool path, fig3 tracking error, fig4/fig5 nominal vs calculated q2/q3,
fig6 real parts of the eigenvalues of the tool Jacobian along the calculated motion, the joints
against their limits and the singular values of the tool Jacobian (fpik_codegen.plotting); and
fig_errors_all_variants.png. Prints max/RMS error for plain, transposed, extended, pseudoinverse and
DLS. Exit status 2 when the arm folder is missing or is not the paper arm.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

import fpik_codegen  # noqa: E402
from fpik_codegen import plotting  # noqa: E402
from fpik_codegen.solver.deform import linear  # noqa: E402
from fpik_codegen.solver.loop import FixedPointSolver, GainWarning, KinematicsLike, TrackResult  # noqa: E402

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Variant:
    """One row of the comparison: a label, the solver's variant and its task points."""

    label: str
    variant: str
    points: tuple[str, ...]


VARIANTS = (
    Variant("plain", "plain", ("tool",)),
    Variant("transposed", "transposed", ("tool",)),
    Variant("extended", "transposed", ("tool", "elbow")),
    Variant("pseudoinverse", "pseudoinverse", ("tool",)),
    Variant("dls", "dls", ("tool",)),
)
FIGURE_VARIANTS = ("transposed", "extended")


def scan(rate: float, duration: float) -> tuple[FloatArray, FloatArray]:
    """Times (N,) [s] and nominal joints (N, 3) [rad] of the scan (docs/theory.md)."""
    t = np.arange(round(rate * duration) + 1) / rate
    q = np.stack(
        [
            0.9 * np.sin(2 * np.pi * 0.1 * t),
            0.3 + 0.4 * np.sin(2 * np.pi * 0.15 * t),
            0.8 * np.sin(2 * np.pi * 0.25 * t),
        ],
        axis=-1,
    )
    return t, q


def load_arm(arm_dir: Path) -> KinematicsLike:
    if not (arm_dir / "manifest.json").is_file():
        sys.exit(
            f"paper_reproduction: {arm_dir} is not a generated arm folder (no manifest.json); "
            f"generate it first: fpik-gen examples/paper_arm.yaml -o {arm_dir}"
        )
    kin = fpik_codegen.load(arm_dir)
    if kin.n_joints != 3 or not {"tool", "elbow"} <= set(kin.points):
        sys.exit(
            f"paper_reproduction: {arm_dir} holds arm {kin.name!r} with {kin.n_joints} joints and "
            f"points {kin.points}; expected the paper arm (3 joints, points tool and elbow)"
        )
    return kin


def run(
    kin: KinematicsLike, spec: Variant, q_nominal: FloatArray, args: argparse.Namespace
) -> tuple[TrackResult, float]:
    solver = FixedPointSolver(kin, spec.points, spec.variant, linear(D=args.D), A=args.A)
    x = solver.task_position(q_nominal)
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", GainWarning)
        result = solver.track(x, q_nominal[0], iterations=args.iterations)
    for warning in caught:
        print(f"  {spec.label}: {warning.message}")
    return result, time.perf_counter() - start


def q3_crossings(t: FloatArray, q_nominal: FloatArray) -> FloatArray:
    """Times where the nominal q3 passes through 0 (stretched arm: a true singularity)."""
    q3 = q_nominal[:, 2]
    index = np.flatnonzero(np.signbit(q3[:-1]) != np.signbit(q3[1:]))
    return np.concatenate([t[:1][q3[:1] == 0.0], t[index + 1]])


def mark(ax: plt.Axes, crossings: FloatArray) -> None:
    for tc in crossings:
        ax.axvline(tc, color="0.6", linestyle=":", linewidth=0.8)


def figures(
    out: Path,
    label: str,
    t: FloatArray,
    q_nominal: FloatArray,
    result: TrackResult,
    kin: KinematicsLike,
) -> list[Path]:
    crossings = q3_crossings(t, q_nominal)
    title = f"{label} variant"
    written = []

    nominal_xyz = np.asarray(kin.position(q_nominal, "tool"))
    calculated_xyz = np.asarray(kin.position(result.q, "tool"))
    fig = plt.figure(figsize=(6.4, 5.4))
    ax3 = fig.add_subplot(projection="3d")
    ax3.plot(*nominal_xyz.T, label="nominal", linewidth=2.5, color="tab:blue")
    ax3.plot(*calculated_xyz.T, "--", label="calculated", linewidth=1.2, color="tab:red")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title(f"Fig. 2: nominal and calculated tool path ({title})")
    ax3.legend()
    written.append(_save(fig, out / f"fig2_path_{label}.png"))

    fig, ax = plt.subplots(figsize=(7, 3.6))
    plotting.tracking_error(t, result.error, ax=ax, log=False)
    mark(ax, crossings)
    ax.set_title(f"Fig. 3: tracking error ({title}; dotted: nominal q3 = 0)")
    written.append(_save(fig, out / f"fig3_error_{label}.png"))

    for number, joint in ((4, 1), (5, 2)):
        fig, ax = plt.subplots(figsize=(7, 3.6))
        ax.plot(t, q_nominal[:, joint], label="nominal", linewidth=2.5, color="tab:blue")
        ax.plot(t, result.q[:, joint], "--", label="calculated", linewidth=1.2, color="tab:red")
        mark(ax, crossings)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"q{joint + 1} [rad]")
        ax.set_title(f"Fig. {number}: nominal and calculated q{joint + 1} ({title})")
        ax.legend(loc="upper right")
        written.append(_save(fig, out / f"fig{number}_q{joint + 1}_{label}.png"))

    eigenvalues = np.linalg.eigvals(np.asarray(kin.jacobian(result.q, "tool")))
    real = np.sort(eigenvalues.real, axis=1)  # sorted, so each line is continuous
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for k, name in enumerate(("smallest", "middle", "largest")):
        ax.plot(t, real[:, k], linewidth=1.2, label=f"{name} Re(lambda)")
    ax.axhline(0.0, color="k", linewidth=0.6)
    mark(ax, crossings)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("Re(lambda) [m/rad]")
    ax.set_title(f"Fig. 6: Re of the eigenvalues of J(q), calculated motion ({title})", fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    written.append(_save(fig, out / f"fig6_eigenvalues_{label}.png"))
    return written


def comparison_figure(out: Path, t: FloatArray, results: dict[str, TrackResult]) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    plotting.tracking_error(t, {label: r.error for label, r in results.items()}, ax=ax)
    ax.set_title(
        "Tracking error of every variant (errors below 1e-9 mm drawn at 1e-9)", fontsize=10
    )
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    return _save(fig, out / "fig_errors_all_variants.png")


def limits_and_singular_values(
    out: Path, label: str, t: FloatArray, result: TrackResult, kin: KinematicsLike
) -> list[Path]:
    """The calculated joints against the arm's limits, and the singular values of the tool
    Jacobian along the calculated motion (0 at a singularity)."""
    limits = np.array([[-np.pi, np.pi]] * 3)
    fig = plotting.joint_limits(t, result.q, limits, names=["q1", "q2", "q3"])
    fig.suptitle(f"Joints against their limits ({label} variant)", fontsize=10)
    written = [_save(fig, out / f"fig_joints_{label}.png")]
    fig = plotting.singular_values_along(kin, t, result.q)  # type: ignore[arg-type]
    fig.suptitle(f"Singular values of the tool Jacobian ({label} variant)", fontsize=10)
    written.append(_save(fig, out / f"fig_singular_values_{label}.png"))
    return written


def _save(fig: Figure, path: Path) -> Path:
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def table(results: dict[str, TrackResult], q_nominal: FloatArray, seconds: dict[str, float]) -> str:
    header = (
        f"{'variant':<14}{'max err [mm]':>14}{'RMS err [mm]':>14}"
        f"{'max |q-q_nom| [rad]':>21}{'us/step':>10}  status"
    )
    lines = [header, "-" * len(header)]
    for label, r in results.items():
        status = f"diverged at step {r.first_divergence}" if r.diverged else "tracked"
        deviation = float(np.max(np.abs(r.q - q_nominal)))
        per_step = seconds[label] / len(r.error) * 1e6
        lines.append(
            f"{label:<14}{r.max_error * 1e3:>14.4g}{r.rms_error * 1e3:>14.4g}"
            f"{deviation:>21.4g}{per_step:>10.1f}  {status}"
        )
    return "\n".join(lines)


def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for the PNG figures")
    parser.add_argument("--rate", type=float, default=1000.0, help="samples per second [Hz]")
    parser.add_argument("--duration", type=float, default=10.0, help="length of the scan [s]")
    parser.add_argument("--iterations", type=int, default=10, help="iterations per sample")
    parser.add_argument("-A", type=float, default=-1.0, help="the constant A of eq. 1")
    parser.add_argument("-D", type=float, default=0.3, help="F(xi) = xi/2 + D")
    parser.add_argument("--arm-dir", type=Path, default=Path("generated/paper_arm"))
    args = parser.parse_args(argv)
    if args.rate <= 0 or args.duration <= 0 or args.iterations < 0:
        parser.error("--rate and --duration must be > 0 and --iterations >= 0")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse(argv)
    kin = load_arm(args.arm_dir)
    args.out.mkdir(parents=True, exist_ok=True)
    t, q_nominal = scan(args.rate, args.duration)
    print(
        f"scan: {len(t)} samples at {args.rate:g} Hz over {args.duration:g} s, "
        f"{args.iterations} iterations per sample, A = {args.A:g}, F(xi) = xi/2 + {args.D:g}"
    )
    results: dict[str, TrackResult] = {}
    seconds: dict[str, float] = {}
    for spec in VARIANTS:
        results[spec.label], seconds[spec.label] = run(kin, spec, q_nominal, args)
        print(f"  {spec.label}: done in {seconds[spec.label]:.1f} s")
    written = []
    for label in FIGURE_VARIANTS:
        written += figures(args.out, label, t, q_nominal, results[label], kin)
        written += limits_and_singular_values(args.out, label, t, results[label], kin)
    written.append(comparison_figure(args.out, t, results))
    print()
    print(table(results, q_nominal, seconds))
    print()
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
