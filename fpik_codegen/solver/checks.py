"""Argument checks shared by the Python API: each raises ValueError saying what was expected.

One place decides what a number is, for every entry point (``Kinematics`` on all backends, the
solver, the C trackers, the deformations): a real number is an ``int``, a ``float``, a NumPy real
scalar or a 0-d real array -- not a bool, a string, ``None``, a list or a complex number -- and it
must fit a float (``10**400`` does not). Arrays must hold real numbers: a complex array is
refused instead of losing its imaginary part, a string array instead of being parsed.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpik_codegen.errors import quote

FloatArray = NDArray[np.float64]

#: dtype kinds converted to float64 as they are (signed, unsigned integers, floats)
_REAL_KINDS = "iuf"
#: The largest float32: the bound of numbers passed to a float C build.
FLOAT_MAX = 3.4028234663852886e38


def _describe(value: object) -> str:
    if isinstance(value, (bool, np.bool_)):
        return f"a boolean ({value!r})"
    if value is None:
        return "None"
    if isinstance(value, (complex, np.complexfloating)):
        return f"a complex number ({quote(value)})"
    if isinstance(value, (str, bytes)):
        return f"a string ({quote(value)})"
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    if isinstance(value, (list, tuple, dict, set)):
        return f"a {type(value).__name__} ({quote(value)})"
    return quote(value)


def real_number(value: object, name: str) -> float:
    """``value`` as a float if it is a real number (module docstring), else ValueError."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in _REAL_KINDS:
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {_describe(value)}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{name} is too large for a float, got {_describe(value)}") from None
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {_describe(value)}") from None


def finite_number(value: object, name: str, largest: float | None = None) -> float:
    """``value`` as a finite float (at most ``largest`` in magnitude), else ValueError."""
    number = real_number(value, name)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {quote(value)}")
    if largest is not None and abs(number) > largest:
        raise ValueError(f"{name} must be at most {largest:.4g} in magnitude, got {number:g}")
    return number


def count(value: object, name: str, minimum: int) -> int:
    """An integer (not a bool) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {quote(value)}")
    return int(value)


def real_array(value: object, name: str) -> FloatArray:
    """``value`` (anything) as a float64 array if it holds real numbers only (NaN and inf
    allowed)."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(
            f"{name} must be an array of numbers, got {type(value).__name__}"
        ) from None
    kind = raw.dtype.kind
    if kind == "c":
        raise ValueError(f"{name} must be real, got complex values ({raw.dtype})")
    if kind == "O":
        for item in raw.flat:
            real_number(item, f"every entry of {name}")
    elif kind not in _REAL_KINDS:
        what = "booleans" if kind == "b" else f"{raw.dtype} values"
        raise ValueError(f"{name} must be an array of numbers, got {what}")
    try:
        return np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(
            f"{name} must be an array of numbers, got {type(value).__name__}"
        ) from None


def finite_array(
    value: ArrayLike,
    name: str,
    shape: tuple[int | None, ...],
    meaning: str,
    copy: bool = True,
) -> FloatArray:
    """A finite float64 array of ``shape`` (None = any length), else ValueError naming it.
    ``copy=False`` may return ``value`` itself (for callers that only read it)."""
    array = real_array(value, name)
    if copy:
        array = np.array(array, dtype=np.float64)
    if array.ndim != len(shape) or any(
        s is not None and a != s for a, s in zip(array.shape, shape, strict=True)
    ):
        wanted = (
            "("
            + ", ".join("N" if s is None else str(s) for s in shape)
            + ("," if len(shape) == 1 else "")
            + ")"
        )
        raise ValueError(f"{name} must have shape {wanted} ({meaning}), got {array.shape}")
    if not np.isfinite(array).all():
        bad = np.argwhere(~np.isfinite(array))[0]
        raise ValueError(f"{name} must be finite, got {array[tuple(bad)]} at index {tuple(bad)}")
    return array


def parameter_values(
    params: object, defaults: Mapping[str, float], owner: str, largest: float | None = None
) -> dict[str, float]:
    """The full parameter mapping: ``defaults`` overridden by ``params`` (None or a mapping of
    known names to finite real numbers, at most ``largest`` in magnitude), else ValueError naming
    the parameter. ``owner`` names what the parameters belong to (``arm 'paper_arm'``)."""
    values = dict(defaults)
    if params is None:
        return values
    if not isinstance(params, Mapping):
        raise ValueError(
            f"params must be None or a mapping of parameter name -> value, got {_describe(params)}"
        )
    if params and not values:
        raise ValueError(f"{owner} has no parameters, got {quote(sorted(map(str, params)))}")
    for key, value in params.items():
        if not isinstance(key, str) or key not in values:
            known = ", ".join(defaults) or "none"
            raise ValueError(f"unknown parameter {quote(key)} for {owner} (known: {known})")
        values[key] = finite_number(value, f"parameter {key!r}", largest)
    return values


#: The largest double: the bound of numbers in double precision.
DOUBLE_MAX = float(np.finfo(np.float64).max)


def reference_bound(dim: int, ratio: float, largest: float = DOUBLE_MAX) -> float:
    """The largest divergence reference e_ref [m] a solver of ``dim`` task rows accepts.

    Every error the iteration reports is at most the divergence limit ``ratio * e_ref``, and the
    error of a step's start at most that plus a target jump (<= e_ref). With e_ref at most
    ``sqrt(largest / dim) / (4 ratio)`` none of their squares overflows ``largest``, so every
    reported error is finite. Beyond it (targets, start joints or parameters around 1e151 in
    double, 1e16 in float) the input is refused: ValueError in Python, BAD_INPUT in C.
    """
    factor = 4.0 * ratio if math.isfinite(ratio) else 4.0
    return math.sqrt(largest / max(dim, 1)) / factor


def check_reference(
    e_ref: ArrayLike, dim: int, ratio: float, largest: float = DOUBLE_MAX, what: str = "double"
) -> None:
    """ValueError unless every divergence reference is at most :func:`reference_bound`."""
    bound = reference_bound(dim, ratio, largest)
    worst = np.asarray(e_ref, dtype=np.float64)
    if worst.size and not np.all(worst <= bound):  # also NaN
        value = float(np.max(np.where(np.isnan(worst), np.inf, worst)))
        raise ValueError(
            f"the error at the start q or the largest jump between targets is {value:g} m, "
            f"beyond {bound:.3g} m where the iteration's squared errors could overflow a "
            f"{what}: targets, start joints or parameters are too large"
        )
