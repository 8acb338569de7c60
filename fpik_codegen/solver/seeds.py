"""Deterministic restart seeds of a cold solve: a Halton sequence over the joint box.

Seed i (i = 1, 2, ...) is the i-th point of the Halton sequence in bases 2, 3, 5, ... (one prime
per joint), scaled to the joint limits; an unlimited joint ranges over [-pi, pi] (rad, or m for a
prismatic joint). The same seeds every run, spread evenly over the box, so a solve that needs
restarts is reproducible, in Python and through the C trackers alike.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def primes(count: int) -> list[int]:
    """The first ``count`` primes: the Halton bases, one per joint."""
    found: list[int] = []
    candidate = 2
    while len(found) < count:
        if all(candidate % p for p in found if p * p <= candidate):
            found.append(candidate)
        candidate += 1
    return found


def _radical_inverse(index: int, base: int) -> float:
    value, scale = 0.0, 1.0 / base
    while index > 0:
        index, digit = divmod(index, base)
        value += digit * scale
        scale /= base
    return value


def joint_box(
    lower: FloatArray | None, upper: FloatArray | None, n: int
) -> tuple[FloatArray, FloatArray]:
    """The limits (n,) each, [-pi, pi] where a joint has none (or no limits are given)."""
    lo = np.full(n, -math.pi) if lower is None else np.where(np.isfinite(lower), lower, -math.pi)
    hi = np.full(n, math.pi) if upper is None else np.where(np.isfinite(upper), upper, math.pi)
    return lo, hi


def restart_seeds(
    lower: FloatArray | None, upper: FloatArray | None, n: int, first: int, count: int
) -> FloatArray:
    """Seeds ``first .. first + count - 1`` (count, n) of the box [lower, upper] (module
    docstring); ``first`` >= 1."""
    lo, hi = joint_box(lower, upper, n)
    bases = primes(n)
    unit = np.array(
        [[_radical_inverse(i, b) for b in bases] for i in range(first, first + count)]
    ).reshape(count, n)
    seeds: FloatArray = lo + (hi - lo) * unit
    return seeds
