"""Readers of single fields of a parsed arm document, shared by :mod:`.loader`, :mod:`.solvers`
and :mod:`.urdf`: each checks one value's kind (mapping, list, enum member, constant) or a
mapping's keys and raises :class:`~fpik_codegen.errors.SpecError` with the field path."""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from enum import Enum
from typing import Any, TypeVar

from fpik_codegen.errors import SpecError, quote, type_name
from fpik_codegen.spec.expr import parse_value

E = TypeVar("E", bound=Enum)


def as_mapping(value: object, path: str, what: str) -> Mapping[str, Any]:
    """``value`` as a mapping with string keys, or a SpecError naming ``what`` was expected."""
    if not isinstance(value, Mapping):
        raise SpecError(path, f"expected {what} as a mapping, got {type_name(value)}")
    for key in value:
        if not isinstance(key, str):
            raise SpecError(path, f"keys must be strings, got {quote(key)}")
    return value


def as_sequence(value: object, path: str, what: str) -> Sequence[Any]:
    """``value`` as a list, or a SpecError naming ``what`` was expected."""
    if not isinstance(value, list):
        raise SpecError(path, f"expected {what} as a list, got {type_name(value)}")
    return value


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def check_keys(
    data: Mapping[str, Any], path: str, allowed: Sequence[str], required: Sequence[str] = ()
) -> None:
    """Refuse a key of ``data`` not in ``allowed`` (with a did-you-mean hint) or a missing
    ``required`` one."""
    for key in data:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1) if len(key) <= 100 else []
            hint = (
                f" (did you mean {close[0]!r}?)" if close else f" (allowed: {', '.join(allowed)})"
            )
            raise SpecError(_join(path, key), f"unknown key{hint}")
    for key in required:
        if key not in data:
            raise SpecError(_join(path, key), "missing required key")


def as_enum(value: object, path: str, enum: type[E]) -> E:
    """The member of ``enum`` whose value is the string ``value``."""
    choices = [member.value for member in enum]
    if not isinstance(value, str) or value not in choices:
        short = isinstance(value, str) and len(value) <= 100
        close = difflib.get_close_matches(value, choices, n=1) if short else []
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SpecError(path, f"expected one of {', '.join(choices)}, got {quote(value)}{hint}")
    return enum(value)


def as_constant(value: object, path: str) -> float:
    """A number or expression without parameters, as a finite float (parse_value has checked that
    it is a finite real number)."""
    expr = parse_value(value, path)
    number = float(expr)
    if not math.isfinite(number):
        raise SpecError(path, f"value must be finite, got {quote(value)}")
    return number
