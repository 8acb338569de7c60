"""Local stability of the fixed-point iteration: the effective gain against its bound.

For small errors eq. 1's step is ``-gain * d`` with ``gain = -A F'(xi*)``. Linearised at a solution,
the transposed variant iterates ``I - gain J_w^T J_w`` and converges iff ``0 < gain < 2 /
sigma_max^2`` (``|A| < 4 / sigma_max^2`` for F(xi) = xi/2 + D); the plain variant iterates
``I - gain J_w`` and converges iff ``|1 - gain lambda| < 1`` for every eigenvalue lambda of J_w,
i.e. ``gain < 2 Re(lambda) / |lambda|^2``. Directions with sigma = 0 or lambda = 0 (singularities)
neither converge nor diverge; they are left out of the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fpik_codegen.settings import SolverVariant

FloatArray = NDArray[np.float64]


class GainWarning(UserWarning):
    """The effective gain -A F'(xi*) is outside the local convergence bound at the start q."""


@dataclass(frozen=True)
class GainCheck:
    """Local stability of a fixed-point variant at one q.

    ``gain`` = -A F'(xi*); ``gain_limit``: converges locally iff 0 < gain < gain_limit (transposed:
    2 / sigma_max^2 [rad^2/m^2]; plain: min over eigenvalues lambda of J_w of 2 Re(lambda) /
    |lambda|^2); ``a_limit`` = gain_limit / |F'(xi*)|, the bound on |A| (4 / sigma_max^2 for the
    linear F); ``contraction``: spectral radius of the linearised iteration matrix (I - gain J_w^T
    J_w or I - gain J_w); ``sigma_max`` of J_w [m/rad].
    """

    gain: float
    gain_limit: float
    a_limit: float
    sigma_max: float
    contraction: float
    ok: bool


def gain_checks(
    jacobian_w: FloatArray, gain: float, slope: float, variant: SolverVariant
) -> list[GainCheck]:
    """One GainCheck per weighted task Jacobian (B, m, n) [m/rad] of a fixed-point variant."""
    sigma = np.linalg.svd(jacobian_w, compute_uv=False)
    sigma_max = sigma[:, 0]
    checks = []
    for b in range(len(jacobian_w)):
        if variant is SolverVariant.TRANSPOSED:
            curvatures = sigma[b] ** 2
            limit = 2.0 / float(curvatures[0]) if curvatures[0] > 0 else math.inf
            contraction = float(np.max(np.abs(1.0 - gain * curvatures)))
        else:
            lam = np.linalg.eigvals(jacobian_w[b])
            size = np.abs(lam)
            live = size > 1e-12 * max(float(sigma_max[b]), 1e-300)
            bounds = 2.0 * lam.real[live] / size[live] ** 2
            limit = max(float(np.min(bounds, initial=math.inf)), 0.0)
            contraction = float(np.max(np.abs(1.0 - gain * lam)))
        ok = 0.0 < gain < limit
        checks.append(
            GainCheck(gain, limit, limit / abs(slope), float(sigma_max[b]), contraction, ok)
        )
    return checks


def gain_message(check: GainCheck, variant: SolverVariant) -> str:
    if check.gain_limit == 0.0:
        return (
            f"{variant.value} variant may not converge at the start q: an eigenvalue of the task "
            f"Jacobian has a real part <= 0, so no gain -A F'(xi*) > 0 contracts (effective gain "
            f"{check.gain:g}, contraction {check.contraction:g})"
        )
    if variant is SolverVariant.TRANSPOSED:
        bound = "2 / sigma_max^2 of the weighted task Jacobian"
    else:
        bound = "min 2 Re(lambda)/|lambda|^2 over the eigenvalues of the task Jacobian"
    return (
        f"{variant.value} variant may not converge at the start q: effective gain -A F'(xi*) = "
        f"{check.gain:g} is not in (0, {check.gain_limit:g}) ({bound}; |A| < {check.a_limit:g} "
        f"for this F; sigma_max = {check.sigma_max:g} m/rad, contraction {check.contraction:g})"
    )
