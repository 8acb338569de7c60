"""One step of each solver variant, on a batch: the "step" half of the loop/step split.

Every function takes the weighted task residual ``e_w`` (B, m) [m] and, where needed, the weighted
task Jacobian ``J_w`` (B, m, n) [m/rad], and returns the joint increment ``dq`` (B, n) [rad] to
*add* to q. ``m = 3 * len(points)``; the rows of point p are scaled by its weight ``w_p``.

- PLAIN (eq. 1 as printed, needs m == n): ``d = e_w``.
- TRANSPOSED (eq. 1 with the paper's ``x~ = J^T(q) x``, J at the current iterate):
  ``d = J_w^T e_w``.
- Both then take the literal fixed-point step through F::

      n = ||d||                         (Euclidean norm over the n or m entries)
      dq = [F(A n + xi*) - xi*] / n * d    if n > 0
      dq = 0                               if n == 0   (exactly; never a division by zero)

  For the linear F this is exactly ``dq = (A/2) d`` up to rounding.
- PSEUDOINVERSE (Newton baseline): ``dq = -pinv(J_w) e_w`` (NumPy's SVD pseudoinverse, singular
  values below 1e-15 sigma_max dropped). A and F are not used.
- DLS (damped least squares / Levenberg-Marquardt baseline, damping lambda [m]):
  ``dq = -(J_w^T J_w + lambda^2 I)^-1 J_w^T e_w``. A and F are not used.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fpik_codegen.settings import SolverVariant
from fpik_codegen.solver.deform import Deformation

FloatArray = NDArray[np.float64]


def fixed_point_step(direction: FloatArray, A: float, deform: Deformation) -> FloatArray:  # noqa: N803
    """Eq. 1's increment ``[F(A ||d|| + xi*) - xi*] d / ||d||`` per row d of (B, k); 0 if d = 0."""
    norms = np.sqrt((direction * direction).sum(-1))
    lengths = deform.step_lengths(A, norms)
    scale: FloatArray = np.divide(lengths, norms, out=np.zeros(norms.shape), where=norms > 0.0)
    return scale[..., None] * direction


def transposed_direction(jacobian_w: FloatArray, residual_w: FloatArray) -> FloatArray:
    """``J_w^T e_w``: (B, m, n), (B, m) -> (B, n)."""
    return (residual_w[:, None, :] @ jacobian_w)[:, 0, :]


def pseudoinverse_step(jacobian_w: FloatArray, residual_w: FloatArray) -> FloatArray:
    """Newton step ``-pinv(J_w) e_w``: (B, m, n), (B, m) -> (B, n)."""
    newton: FloatArray = np.einsum("bnm,bm->bn", np.linalg.pinv(jacobian_w), residual_w)
    return -newton


def dls_step(jacobian_w: FloatArray, residual_w: FloatArray, damping: float) -> FloatArray:
    """Damped least squares ``-(J^T J + lambda^2 I)^-1 J^T e``: (B, m, n), (B, m) -> (B, n)."""
    n = jacobian_w.shape[-1]
    normal = np.einsum("bmi,bmj->bij", jacobian_w, jacobian_w) + damping**2 * np.eye(n)
    rhs = transposed_direction(jacobian_w, residual_w)
    return -np.linalg.solve(normal, rhs[..., None])[..., 0]


def step(
    variant: SolverVariant,
    residual_w: FloatArray,
    jacobian_w: FloatArray | None,
    A: float,  # noqa: N803
    deform: Deformation,
    damping: float,
) -> FloatArray:
    """The joint increment (B, n) [rad] of ``variant``; ``jacobian_w`` is None only for PLAIN."""
    if variant is SolverVariant.PLAIN:
        return fixed_point_step(residual_w, A, deform)
    if jacobian_w is None:
        raise ValueError(f"variant {variant.value!r} needs the task Jacobian")
    if variant is SolverVariant.TRANSPOSED:
        return fixed_point_step(transposed_direction(jacobian_w, residual_w), A, deform)
    if variant is SolverVariant.PSEUDOINVERSE:
        return pseudoinverse_step(jacobian_w, residual_w)
    return dls_step(jacobian_w, residual_w, damping)
