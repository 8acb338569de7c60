"""Lines of generated C: a function as comment, signature and body lines (laid out by
:mod:`fpik_codegen.codegen.wrap`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CFunctionText:
    """One C function: comment lines, signature lines and body lines (indented relative to it),
    and lines printed as they are before and after it (preprocessor guards, a type)."""

    comment: tuple[str, ...]
    signature: tuple[str, ...]
    body: tuple[str, ...]
    before: tuple[str, ...] = ()
    after: tuple[str, ...] = ()
