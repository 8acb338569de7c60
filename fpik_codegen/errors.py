"""Errors raised for bad user input.

Every problem in an arm file is reported as a :class:`SpecError` that names the file, the field path
(``joints[2].alpha``) and the problem in one line. ``SpecError`` is a ``ValueError`` so Python
callers can catch bad input the usual way; the CLI turns it into one line on stderr and exit
status 2.
"""

from __future__ import annotations


class SpecError(ValueError):
    """A problem with an arm description, located by field path."""

    def __init__(self, path: str, message: str, source: str | None = None) -> None:
        self.path = path
        self.message = message
        self.source = source
        super().__init__(self.format())

    def format(self) -> str:
        where = f"{self.path}: " if self.path else ""
        prefix = f"{self.source}: " if self.source else ""
        return f"{prefix}{where}{self.message}"

    def with_source(self, source: str) -> SpecError:
        return SpecError(self.path, self.message, source)


class GeneratedOutputError(ValueError):
    """A generated output folder is missing, incomplete or not produced by this generator."""
