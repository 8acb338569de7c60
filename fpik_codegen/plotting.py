"""Plots of a tracking run: the error over time, the joints against their limits, and the
singular values of the task Jacobian along a trajectory.

Each function draws on a matplotlib ``Axes`` (or a new ``Figure`` it returns) and uses the object
API only, never ``pyplot``'s global state, so it works in scripts, notebooks and servers alike
(save with ``figure.savefig(path)``). Inputs are plain arrays, e.g. the fields of a
:class:`~fpik_codegen.solver.results.TrackResult` and ``Kinematics.joint_limits``::

    from fpik_codegen import plotting
    figure = plotting.tracking_error(t, {"C tracker": result.error})
    figure.savefig("error.png")
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]


class JacobianSource(Protocol):
    """Anything with ``jacobian(q, point)`` batched over q, such as a loaded ``Kinematics``."""

    def jacobian(self, q: ArrayLike, point: str = ...) -> FloatArray: ...


def _axes(ax: Axes | None, size: tuple[float, float] = (7.0, 3.6)) -> tuple[Figure, Axes]:
    if ax is not None:
        figure = ax.get_figure()
        assert isinstance(figure, Figure)
        return figure, ax
    figure = Figure(figsize=size, layout="constrained")
    return figure, figure.add_subplot()


def _times(t: ArrayLike, count: int, what: str) -> FloatArray:
    times = np.asarray(t, dtype=np.float64)
    if times.shape != (count,):
        raise ValueError(f"t must have shape ({count},) like {what}, got {times.shape}")
    return times


def tracking_error(
    t: ArrayLike,
    errors: Mapping[str, ArrayLike] | ArrayLike,
    ax: Axes | None = None,
    scale: float = 1e3,
    unit: str = "mm",
    log: bool = True,
    floor: float = 1e-12,
) -> Figure:
    """The tracking error over time, one line per run.

    ``errors`` is one array ``(N,)`` [m] or a mapping label -> such an array; ``t`` ``(N,)``
    [s]. Errors are drawn times ``scale`` in ``unit`` (default mm), on a log axis unless ``log``
    is False, where an error below ``floor`` [m] is drawn at ``floor``.
    """
    runs = dict(errors) if isinstance(errors, Mapping) else {"error": errors}
    figure, ax = _axes(ax)
    for label, values in runs.items():
        e = np.asarray(values, dtype=np.float64)
        times = _times(t, len(e), f"the errors of {label!r}")
        shown = np.maximum(e, floor) * scale if log else e * scale
        ax.plot(times, shown, linewidth=0.8, label=label)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"||f(q) - x|| [{unit}]")
    if isinstance(errors, Mapping):
        ax.legend(fontsize=8)
    return figure


def joint_limits(
    t: ArrayLike,
    q: ArrayLike,
    limits: ArrayLike,
    names: Sequence[str] | None = None,
    figure: Figure | None = None,
) -> Figure:
    """Each joint's trajectory against its limits, one panel per joint.

    ``q`` ``(N, n)`` [rad or m], ``limits`` ``(n, 2)`` (lower, upper; +-inf where a joint has
    none, as ``Kinematics.joint_limits``), ``names`` one per joint (default q1..qn). Samples at
    or beyond a limit are marked.
    """
    joints = np.asarray(q, dtype=np.float64)
    if joints.ndim != 2:
        raise ValueError(f"q must have shape (N, n), got {joints.shape}")
    count, n = joints.shape
    times = _times(t, count, "q")
    box = np.asarray(limits, dtype=np.float64)
    if box.shape != (n, 2):
        raise ValueError(f"limits must have shape ({n}, 2), got {box.shape}")
    labels = list(names) if names is not None else [f"q{i + 1}" for i in range(n)]
    if len(labels) != n:
        raise ValueError(f"expected {n} names, got {len(labels)}")
    if figure is None:
        figure = Figure(figsize=(7.0, 1.3 * n + 0.6), layout="constrained")
    axes = figure.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for i, ax in enumerate(axes):
        ax.plot(times, joints[:, i], linewidth=0.9)
        lower, upper = box[i]
        for bound in (lower, upper):
            if np.isfinite(bound):
                ax.axhline(bound, color="tab:red", linestyle="--", linewidth=0.8)
        at = (joints[:, i] <= lower) | (joints[:, i] >= upper)
        if np.any(at):
            ax.plot(times[at], joints[at, i], ".", color="tab:red", markersize=2)
        ax.set_ylabel(labels[i], fontsize=8)
    axes[-1].set_xlabel("t [s]")
    return figure


def singular_values(
    t: ArrayLike,
    jacobians: ArrayLike,
    ax: Axes | None = None,
    log: bool = True,
) -> Figure:
    """The singular values of ``jacobians`` ``(N, m, n)`` over time ``t`` ``(N,)``, largest
    first, one line each: a value falling towards 0 marks a singularity."""
    j = np.asarray(jacobians, dtype=np.float64)
    if j.ndim != 3:
        raise ValueError(f"jacobians must have shape (N, m, n), got {j.shape}")
    times = _times(t, j.shape[0], "the Jacobians")
    sigma = np.linalg.svd(j, compute_uv=False)
    figure, ax = _axes(ax)
    for k in range(sigma.shape[1]):
        ax.plot(times, sigma[:, k], linewidth=0.9, label=f"sigma_{k + 1}")
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("singular value")
    ax.legend(fontsize=8)
    return figure


def singular_values_along(
    kinematics: JacobianSource,
    t: ArrayLike,
    q: ArrayLike,
    point: str = "tool",
    ax: Axes | None = None,
    log: bool = True,
) -> Figure:
    """:func:`singular_values` of ``point``'s position Jacobian along the joints ``q`` ``(N, n)``
    (``kinematics``: a loaded ``Kinematics`` or anything with a batched ``jacobian(q, point)``)."""
    return singular_values(t, kinematics.jacobian(q, point), ax=ax, log=log)
