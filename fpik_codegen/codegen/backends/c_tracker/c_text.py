"""Lines of generated C: a function as comment, signature and body lines, and the wrapping rules
that keep every line of the solver source within 100 columns."""

from __future__ import annotations

from dataclasses import dataclass

WIDTH = 100  #: at most this many columns in generated C
BODY = WIDTH - 4  #: ... for a line of a function body (the template indents it by 4)


@dataclass(frozen=True)
class CFunctionText:
    """One C function: comment lines, signature lines and body lines (indented relative to it),
    and lines printed as they are before and after it (preprocessor guards, a type)."""

    comment: tuple[str, ...]
    signature: tuple[str, ...]
    body: tuple[str, ...]
    before: tuple[str, ...] = ()
    after: tuple[str, ...] = ()


def signature(head: str, args: list[str], end: str = "") -> list[str]:
    """``head(args)end`` on one line, or one argument per line when it exceeds WIDTH."""
    one = f"{head}({', '.join(args)}){end}"
    if len(one) <= WIDTH:
        return [one]
    lines = [f"{head}("]
    for i, arg in enumerate(args):
        lines.append(f"    {arg}{',' if i < len(args) - 1 else ')' + end}")
    return lines


def wrap_sum(lhs: str, terms: list[str], indent: str) -> list[str]:
    """``lhs terms[0] + terms[1] ...;`` wrapped at WIDTH (continuation lines indented 4 more)."""
    lines: list[str] = []
    current = f"{indent}{lhs} {terms[0]}"
    for term in terms[1:]:
        if len(current) + len(term) + 4 > BODY:
            lines.append(current)
            current = f"{indent}    + {term}"
        else:
            current += f" + {term}"
    lines.append(current + ";")
    return lines


def wrap_words(
    words: list[str], first: str, rest: str, joiner: str, end: str, width: int = WIDTH
) -> list[str]:
    """``first w0 joiner w1 ... end`` wrapped at WIDTH; a continuation line starts with ``rest``
    (which carries the joiner's operator, if any) instead of the joiner."""
    lines: list[str] = []
    current = first + words[0]
    for word in words[1:]:
        piece = f"{joiner}{word}"
        if len(current) + len(piece) + len(end) > width:
            lines.append(current)
            current = rest + word
        else:
            current += piece
    lines.append(current + end)
    return lines


def comment_lines(texts: tuple[str, ...]) -> list[str]:
    """Each text as a ``/* ... */`` comment of at most WIDTH columns (wrapped at spaces)."""
    lines: list[str] = []
    for text in texts:
        if len(text) + 6 <= WIDTH:
            lines.append(f"/* {text} */")
            continue
        lines += wrap_words(text.split(), "/* ", " * ", " ", " */")
    return lines


def wrap_expression(lhs: str, rhs: str) -> list[str]:
    """``lhs rhs;`` broken at spaces (always between tokens) to fit a function body."""
    words = f"{lhs} {rhs};".split(" ")
    return wrap_words(words, "", "        ", " ", "", BODY)
