"""Errors raised for bad user input, and the one place that makes their messages safe to print.

Every problem in an arm file is reported as a :class:`SpecError` that names the file, the field path
(``joints[2].alpha``) and the problem in one line. ``SpecError`` is a ``ValueError`` so Python
callers can catch bad input the usual way; the CLI turns it into one line on stderr and exit
status 2.

Whatever a message echoes from the input (a key, a name, PyYAML's reader text) is escaped here:
:func:`one_line` turns control characters, NUL bytes, line and paragraph separators into escapes
and bounds the length, so a message is always exactly one printable line. :func:`quote` is the
bounded ``repr`` to use for any value from the input inside a message: it never formats more
than a few dozen characters of it, whatever its size (a YAML alias bomb expands to gigabytes).
"""

from __future__ import annotations

import reprlib
from collections.abc import Mapping

#: Longest message :meth:`SpecError.format` prints (longer ones are cut with "...").
MAX_MESSAGE = 600
#: Longest rendering of one value from the input inside a message.
MAX_QUOTED = 60

_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t", "\0": "\\0"}


def one_line(text: str, limit: int = MAX_MESSAGE) -> str:
    """``text`` with every non-printable character escaped (``\\n``, ``\\x00``, ``\\u2028``) and
    cut to ``limit`` characters: always a single line."""
    out = []
    size = 0
    for char in text:
        if char.isprintable() or char == " ":
            piece = char
        elif char in _ESCAPES:
            piece = _ESCAPES[char]
        else:
            code = ord(char)
            if code < 0x100:
                piece = f"\\x{code:02x}"
            elif code < 0x10000:
                piece = f"\\u{code:04x}"
            else:
                piece = f"\\U{code:08x}"
        out.append(piece)
        size += len(piece)
        if size > limit:
            return "".join(out)[: limit - 3] + "..."
    return "".join(out)


class _BoundedRepr(reprlib.Repr):
    """reprlib with small limits: containers show a few items, strings a few dozen characters."""

    def __init__(self) -> None:
        super().__init__()
        self.maxlevel = 2
        self.maxlist = self.maxtuple = self.maxdict = self.maxset = self.maxfrozenset = 4
        self.maxstring = MAX_QUOTED
        self.maxlong = 40
        self.maxother = MAX_QUOTED


_REPR = _BoundedRepr()


def quote(value: object) -> str:
    """A bounded, one-line ``repr`` of a value from the input, for use inside messages."""
    try:
        text = _REPR.repr(value)
    except Exception:  # noqa: BLE001 - a message must never fail to format
        text = f"<{type(value).__name__}>"
    return one_line(text, MAX_QUOTED + 20)


class SpecError(ValueError):
    """A problem with an arm description, located by field path."""

    def __init__(self, path: str, message: str, source: str | None = None) -> None:
        self.path = path
        self.message = message
        self.source = source
        super().__init__(self.format())

    def format(self) -> str:
        """``source: path: message`` as one printable line (escaped, bounded)."""
        where = f"{one_line(self.path, 200)}: " if self.path else ""
        prefix = f"{one_line(self.source, 300)}: " if self.source else ""
        return f"{prefix}{where}{one_line(self.message)}"

    def with_source(self, source: str) -> SpecError:
        return type(self)(self.path, self.message, source)


class GeneratedOutputError(ValueError):
    """A generated output folder is missing, incomplete or not produced by this generator."""


def type_name(value: object) -> str:
    """What ``value`` is, in the words of an error message (``a mapping``, ``a number``, ...)."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return type(value).__name__
