"""Hard IK cases on real arms: singular crossings, long 7-joint runs near the limits, cold starts.

Deterministic (seeded NumPy generators, no network); the arms are the checked-in generated folders
under ``generated/`` (UR5, Puma 560, Panda, KUKA iiwa7), their kinematics the generated NumPy
module. Every case is a nominal joint trajectory at 1 kHz strictly inside the joint limits; the
targets are its poses, so an exact solution always exists.

* :func:`crossings`: a singular configuration q_s of the arm (found here by a shrinking grid
  search of sigma_min, the smallest singular value of the 6 x n pose Jacobian, over the joints
  that define the singularity, from a seed next to it), then
  q(t) = q_s + a sin(w (t - t0)) + b sin(2 w (t - t0)) with seeded direction vectors a, b: the
  path goes through q_s at t0, t0 + pi/w, ... (each time in a different direction), so every
  crossing is exact and falls on a sample. Kinds: ``wrist`` (wrist axes aligned), ``elbow``
  (arm stretched), ``shoulder`` (on the 6-joint arms the wrist centre over the base axis, at the
  shoulder's offset from it; on the 7-joint arms, whose spherical shoulder is redundant there,
  axes 1 and 3 in line with axis 2 in the arm's plane).
* :func:`long_runs`: 10 s sums of sines whose joints come to 0.15-0.3 rad of a limit (some of
  them each run) and never closer.
* :func:`cold_problems`: random joints inside the limits (their poses are the targets) and
  random starts inside the limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import fpik_codegen

FloatArray = NDArray[np.float64]
ROOT = Path(__file__).resolve().parent.parent
RATE = 1000.0  #: samples per second
ARMS = ("ur5", "puma560", "panda", "iiwa7")
#: Margin [rad] every nominal joint keeps from its limits.
MARGIN = 0.15


@dataclass(frozen=True)
class Singularity:
    """A singular configuration: ``seed`` next to it, ``free`` the joints searched (0-based)."""

    kind: str
    description: str
    seed: tuple[float, ...]
    free: tuple[int, ...]
    span: float = 0.3  #: half width of the first search grid [rad]


#: Per arm, the singularities it crosses (seeds: elbow bent, wrist away from the others).
SINGULARITIES: dict[str, tuple[Singularity, ...]] = {
    "ur5": (
        Singularity(
            "wrist", "q5 = 0: wrist axes 4 and 6 parallel", (0, -1.57, 1.57, -1.57, 0.1, 0), (4,)
        ),
        Singularity(
            "elbow", "q3 = 0: upper arm and forearm in line", (0, -0.5, 0.1, -1.57, -1.57, 0), (2,)
        ),
        Singularity(
            "shoulder",
            "wrist (frame 5) over the base axis, at offset d4 (q2)",
            (0, -0.25, 2.8, -1.57, -1.57, 0),
            (1,),
        ),
    ),
    "puma560": (
        Singularity(
            "wrist", "q5 = 0: wrist axes 4 and 6 in line", (0, 0.785, -3.14, 0, 0.1, 0), (4,)
        ),
        Singularity("elbow", "arm stretched (q3)", (0, 0.785, -1.45, 0, 0.785, 0), (2,)),
        Singularity(
            "shoulder",
            "wrist centre over the base axis, at offset d3 (q2)",
            (0, 2.0, -2.5, 0, 0.785, 0),
            (1,),
        ),
    ),
    "panda": (
        Singularity(
            "wrist",
            "q5 = -pi/2, q6 next to 3.35 (where the search finds it)",
            (0, -0.3, 0, -2.2, -1.5, 3.3, 0.785),
            (4, 5),
        ),
        Singularity("elbow", "arm stretched (q4)", (0, -0.3, 0, -0.5, 0, 2.0, 0.785), (3,)),
        Singularity(
            "shoulder",
            "q2 = 0 (axes 1, 3 in line), q3 = -pi/2 (axis 2 in the arm plane)",
            (0, 0.1, -1.5, -2.2, 0, 2.0, 0.785),
            (1, 2),
        ),
    ),
    "iiwa7": (
        Singularity(
            "wrist",
            "q6 = 0 (axes 5 and 7 in line), q5 = -pi/2",
            (0, 0.6, 0, -1.2, -1.5, 0.1, 0),
            (4, 5),
        ),
        Singularity("elbow", "q4 = 0: arm stretched", (0, 0.6, 0, 0.1, 0, 0.8, 0), (3,)),
        Singularity(
            "shoulder",
            "q2 = 0 (axes 1, 3 in line), q3 = pi/2 (axis 2 in the arm plane)",
            (0, 0.1, 1.5, -1.2, 0, 0.8, 0),
            (1, 2),
        ),
    ),
}


@dataclass(frozen=True)
class Case:
    """A nominal trajectory ``q`` (N, n) at 1 kHz; ``crossings``: sample indices of exact
    singular crossings (empty for runs that cross none)."""

    arm: str
    name: str
    description: str
    q: FloatArray
    crossings: tuple[int, ...] = ()


def kinematics(arm: str) -> Any:
    """The arm's generated NumPy kinematics (``generated/<arm>``)."""
    return fpik_codegen.load(ROOT / "generated" / arm)


def sigma_min(kin: Any, q: FloatArray) -> FloatArray:
    """Smallest singular value of the 6 x n tool Jacobian (linear over angular) at each q."""
    jac = kin.geometric_jacobian(np.atleast_2d(q))
    return np.asarray(np.linalg.svd(jac, compute_uv=False)[:, -1])


def singular_configuration(kin: Any, s: Singularity, levels: int = 16, m: int = 21) -> FloatArray:
    """The configuration of ``s``: sigma_min minimised over the free joints by a grid of ``m``
    points per joint around the best point so far, shrunk 4x per level."""
    seed = np.array(s.seed, dtype=float)
    free = list(s.free)
    centre, width = seed[free].copy(), s.span
    for _ in range(levels):
        axis = np.linspace(-width, width, m)
        grid = np.stack(np.meshgrid(*[axis] * len(free), indexing="ij"), -1).reshape(-1, len(free))
        q = np.tile(seed, (len(grid), 1))
        q[:, free] = grid + centre
        centre = q[int(np.argmin(sigma_min(kin, q))), free]
        width *= 0.25
    seed[free] = centre
    return seed


def _inside(kin: Any, q: FloatArray, margin: float) -> bool:
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    return bool(np.all((q >= lower + margin) & (q <= upper - margin)))


def crossing_case(
    arm: str, s: Singularity, seconds: float = 6.0, period: float = 4.0, seed: int = 0
) -> Case:
    """``s`` crossed at t0 = 1 s and every period / 2 after (see the module docstring); joint
    amplitudes 0.15-0.3 rad (a) and 0.1-0.25 times that (b), scaled down on a joint whose limit is
    nearer than that plus MARGIN."""
    kin = kinematics(arm)
    q_s = singular_configuration(kin, s)
    n = len(q_s)
    t = np.arange(int(round(seconds * RATE))) / RATE
    t0, w = 1.0, 2 * np.pi / period
    kinds = [x.kind for x in SINGULARITIES[arm]]
    rng = np.random.default_rng([seed, ARMS.index(arm), kinds.index(s.kind)])
    a = rng.uniform(0.15, 0.3, n) * rng.choice([-1.0, 1.0], n)
    # |b| <= |a| / 4: every joint's velocity a w +- 2 b w keeps its sign and half its size at
    # the crossings, so the path crosses the singular set, never just touches it
    b = a * rng.uniform(0.1, 0.25, n) * rng.choice([-1.0, 1.0], n)
    # a joint close to a limit moves less, so that the path keeps MARGIN
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    room = np.minimum(q_s - lower, upper - q_s) - MARGIN - 1e-3
    if np.any(room <= 0.0):
        raise RuntimeError(f"{arm} {s.kind}: q_s = {q_s} is within {MARGIN} rad of a limit")
    scale = np.minimum(1.0, room / (np.abs(a) + np.abs(b)))
    a, b = a * scale, b * scale
    q = q_s + np.outer(np.sin(w * (t - t0)), a) + np.outer(np.sin(2 * w * (t - t0)), b)
    assert _inside(kin, q, MARGIN)
    half = int(round(period / 2 * RATE))
    crossings = tuple(range(int(round(t0 * RATE)), len(t), half))
    return Case(arm, f"{s.kind} crossing", s.description, q, crossings)


def crossings(arm: str, seconds: float = 6.0) -> list[Case]:
    """One crossing case per singularity of the arm (SINGULARITIES)."""
    return [crossing_case(arm, s, seconds) for s in SINGULARITIES[arm]]


def long_run(arm: str, seed: int, seconds: float = 10.0) -> Case:
    """Sums of three sines (0.03-0.25 Hz) per joint around a random centre; 2-4 joints (seeded)
    reach to between MARGIN and MARGIN + 0.15 rad of one of their limits, the others keep
    >= 0.4 rad. Every joint moves by 0.3-1.2 rad peak to peak."""
    kin = kinematics(arm)
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    n = len(lower)
    rng = np.random.default_rng([seed, 100 + ARMS.index(arm)])
    t = np.arange(int(round(seconds * RATE))) / RATE
    freqs = rng.uniform(0.03, 0.25, (3, n))
    phase = rng.uniform(0, 2 * np.pi, (3, n))
    weight = rng.uniform(0.3, 1.0, (3, n))
    wave = np.sum(
        weight[:, None, :]
        * np.sin(2 * np.pi * freqs[:, None, :] * t[None, :, None] + phase[:, None, :]),
        axis=0,
    )
    wave = (wave - wave.min(0)) / (wave.max(0) - wave.min(0))  # each joint in [0, 1]
    span = rng.uniform(0.3, 1.2, n)
    near = rng.choice(n, size=int(rng.integers(2, 5)), replace=False)
    q = np.empty_like(wave)
    for j in range(n):
        room = upper[j] - lower[j]
        width = min(span[j], room - 2 * MARGIN - 0.1)
        if j in near:
            gap = MARGIN + rng.uniform(0.0, 0.15)
            if rng.random() < 0.5:
                q[:, j] = lower[j] + gap + width * wave[:, j]
            else:
                q[:, j] = upper[j] - gap - width * (1 - wave[:, j])
        else:
            width = min(width, room - 0.8)
            start = rng.uniform(lower[j] + 0.4, upper[j] - 0.4 - width)
            q[:, j] = start + width * wave[:, j]
    assert _inside(kin, q, MARGIN)
    names = ", ".join(f"q{j + 1}" for j in sorted(near))
    return Case(
        arm, f"long run {seed}", f"{names} within {MARGIN}-{MARGIN + 0.15} rad of a limit", q
    )


def long_runs(arm: str, count: int = 10, seconds: float = 10.0) -> list[Case]:
    return [long_run(arm, seed, seconds) for seed in range(count)]


@dataclass(frozen=True)
class ColdProblems:
    """``count`` targets: poses ``targets`` (B, 4, 4) of joints ``q_target`` (B, n), and starts
    ``q0`` (B, n), all inside the limits."""

    arm: str
    q_target: FloatArray
    targets: FloatArray
    q0: FloatArray


def cold_problems(arm: str, count: int = 200, seed: int = 7) -> ColdProblems:
    """Uniform joints inside the limits (targets), uniform starts inside the limits."""
    kin = kinematics(arm)
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    rng = np.random.default_rng([seed, ARMS.index(arm)])
    q_target = lower + (upper - lower) * rng.random((count, len(lower)))
    q0 = lower + (upper - lower) * rng.random((count, len(lower)))
    return ColdProblems(arm, q_target, kin.pose(q_target), q0)
