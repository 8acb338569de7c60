"""A generated solver as ``manifest.json`` records it: :class:`SolverEntry`, typed once.

The generator builds the entries from the arm file's solvers
(:meth:`~fpik_codegen.spec.arm.SolverSpec.manifest_entry`) with every default resolved; the
loaders read them back with :func:`parse_solver`, which checks every key's type and value, turns
the names into the enums of :mod:`fpik_codegen.settings` and refuses anything else. Past that
point no solver setting is a string or a default. A manifest written before the Gauss-Newton
method has no ``method`` key: its solvers are ``fixed_point``. Standard library only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any, TypeVar

from .settings import GainSource, Limits, Method, Predictor, SolverVariant, Task

if TYPE_CHECKING:
    from .errors import GeneratedOutputError


@dataclass(frozen=True)
class FixedPointEntry:
    """Eq. 1's settings: the gain ``A`` and where it came from, ``D``, and the bound S of
    sigma_max(J_w)^2 over the joint box with 4/S (both None for the plain variant)."""

    A: float  # noqa: N815 - the paper's name
    A_source: GainSource  # noqa: N815
    D: float  # noqa: N815
    sigma2_bound: float | None
    a_max: float | None


@dataclass(frozen=True)
class GaussNewtonEntry:
    """The Gauss-Newton settings: damping lambda_0 [m/rad], the largest ||dq|| of one iteration
    [rad], CGLS steps per solve, the limit avoidance's weight, and whether the task leaves a
    null space (more joints than task rank)."""

    damping: float
    max_step: float
    cg_steps: int
    limit_avoidance: float
    null_space: bool


@dataclass(frozen=True)
class SolverEntry:
    """A generated solver: its task (stacked ``points``, or a ``pose`` of ``frame`` with axis
    points at ``length`` [m]), iterations per track step, predictor, limits, and the settings of
    its method (:attr:`method_settings`; :attr:`fixed_point` / :attr:`gauss_newton` give them
    typed, None for the other method)."""

    name: str
    points: tuple[str, ...]
    variant: SolverVariant
    weights: tuple[float, ...] | None
    task: Task
    frame: int | str | None
    length: float | None
    iterations: int
    predictor: Predictor
    limits: Limits
    method_settings: FixedPointEntry | GaussNewtonEntry

    @property
    def method(self) -> Method:
        if isinstance(self.method_settings, GaussNewtonEntry):
            return Method.GAUSS_NEWTON
        return Method.FIXED_POINT

    @property
    def fixed_point(self) -> FixedPointEntry | None:
        settings = self.method_settings
        return settings if isinstance(settings, FixedPointEntry) else None

    @property
    def gauss_newton(self) -> GaussNewtonEntry | None:
        settings = self.method_settings
        return settings if isinstance(settings, GaussNewtonEntry) else None

    @property
    def sigma2_bound(self) -> float | None:
        """S (None: the plain variant, or a Gauss-Newton solver, which certifies no gain)."""
        return self.fixed_point.sigma2_bound if self.fixed_point is not None else None

    @property
    def a_max(self) -> float | None:
        """4 / S: every 0 < -A < a_max is locally stable in the whole box (None as S)."""
        return self.fixed_point.a_max if self.fixed_point is not None else None

    def as_dict(self) -> dict[str, Any]:
        """The JSON form, in the manifest's key order."""
        head: dict[str, Any] = {
            "name": self.name,
            "points": list(self.points),
            "variant": self.variant.value,
            "weights": list(self.weights) if self.weights is not None else None,
            "method": self.method.value,
            "task": self.task.value,
            "frame": self.frame,
            "length": self.length,
        }
        tail = {
            "iterations": self.iterations,
            "predictor": self.predictor.value,
            "limits": self.limits.value,
        }
        s = self.method_settings
        if isinstance(s, GaussNewtonEntry):
            own: dict[str, Any] = {
                "damping": s.damping,
                "max_step": s.max_step,
                "cg_steps": s.cg_steps,
                "limit_avoidance": s.limit_avoidance,
                "null_space": s.null_space,
            }
            return {**head, **own, **tail}
        fixed = {"A": s.A, "A_source": s.A_source.value, "D": s.D}
        bound = {"sigma2_bound": s.sigma2_bound, "a_max": s.a_max}
        return {**head, **fixed, **tail, **bound}


# -- reading ---------------------------------------------------------------------------------------

Fail = Callable[[str, str], "GeneratedOutputError"]
E = TypeVar("E", bound=Enum)

_NUMBER = (int, float)
_OPTIONAL_NUMBER = (int, float, type(None))
#: Keys of every solver entry besides name, points, variant, weights: JSON types (None allowed
#: where listed), then those of each method.
_COMMON: dict[str, tuple[type, ...]] = {
    "method": (str,),
    "task": (str,),
    "frame": (int, str, type(None)),
    "length": _OPTIONAL_NUMBER,
    "iterations": (int,),
    "predictor": (str,),
    "limits": (str,),
}
_FIXED_POINT: dict[str, tuple[type, ...]] = {
    "A": _NUMBER,
    "A_source": (str,),
    "D": _NUMBER,
    "sigma2_bound": _OPTIONAL_NUMBER,
    "a_max": _OPTIONAL_NUMBER,
}
_GAUSS_NEWTON: dict[str, tuple[type, ...]] = {
    "damping": _NUMBER,
    "max_step": _NUMBER,
    "cg_steps": (int,),
    "limit_avoidance": _NUMBER,
    "null_space": (bool,),
}
_TASK_KEYS = ("name", "points", "variant", "weights")


def parse_solver(
    fail: Fail,
    data: Mapping[str, Any],
    where: str,
    name: str,
    points: tuple[str, ...],
    weights: tuple[float, ...] | None,
) -> SolverEntry:
    """The entry ``data`` (its name, points and weights already read), every other key checked:
    ``fail(field, problem)`` makes the error of a missing, mistyped or unknown one."""
    values = {k: v for k, v in data.items() if k not in _TASK_KEYS}
    method = (
        _choice(fail, values["method"], Method, f"{where}.method")
        if "method" in values  # folders written before the Gauss-Newton method: eq. 1
        else Method.FIXED_POINT
    )
    own = _GAUSS_NEWTON if method is Method.GAUSS_NEWTON else _FIXED_POINT
    expected = {**_COMMON, **own}
    for key, kinds in expected.items():
        if key == "method":
            continue
        if key not in values:
            raise fail(f"{where}.{key}", "missing")
        value = values[key]
        if isinstance(value, bool) is not (kinds == (bool,)) or not isinstance(value, kinds):
            raise fail(f"{where}.{key}", f"unexpected value {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise fail(f"{where}.{key}", "not finite")
    unknown = sorted(set(values) - set(expected))
    if unknown:
        raise fail(f"{where}.{unknown[0]}", "unknown key")
    if "variant" not in data:
        raise fail(f"{where}.variant", "missing")
    variant = _choice(fail, data["variant"], SolverVariant, f"{where}.variant")
    if not variant.is_fixed_point:
        raise fail(f"{where}.variant", f"unknown value {variant.value!r}")
    iterations: int = values["iterations"]
    if iterations < 1:
        raise fail(f"{where}.iterations", "expected >= 1")
    settings: FixedPointEntry | GaussNewtonEntry
    if method is Method.GAUSS_NEWTON:
        settings = GaussNewtonEntry(
            float(values["damping"]),
            float(values["max_step"]),
            values["cg_steps"],
            float(values["limit_avoidance"]),
            values["null_space"],
        )
        if not (settings.damping >= 0 and settings.max_step > 0 and settings.cg_steps >= 1):
            raise fail(f"{where}.damping", "expected damping >= 0, max_step > 0, cg_steps >= 1")
    else:
        settings = FixedPointEntry(
            float(values["A"]),
            _choice(fail, values["A_source"], GainSource, f"{where}.A_source"),
            float(values["D"]),
            _optional_float(values["sigma2_bound"]),
            _optional_float(values["a_max"]),
        )
    return SolverEntry(
        name=name,
        points=points,
        variant=variant,
        weights=weights,
        task=_choice(fail, values["task"], Task, f"{where}.task"),
        frame=values["frame"],
        length=_optional_float(values["length"]),
        iterations=iterations,
        predictor=_choice(fail, values["predictor"], Predictor, f"{where}.predictor"),
        limits=_choice(fail, values["limits"], Limits, f"{where}.limits"),
        method_settings=settings,
    )


def _choice(fail: Fail, value: object, kind: type[E], where: str) -> E:
    for member in kind:
        if value == member.value:
            return member
    if not isinstance(value, str):
        raise fail(where, f"unexpected value {value!r}")
    raise fail(where, f"unknown value {value!r}")


def _optional_float(value: Any) -> float | None:
    return None if value is None else float(value)
