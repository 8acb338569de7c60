"""Line wrapping of generated code (C and Python): the one utility every emitter and the C
tracker backend lay out their lines with, so that every generated line fits :data:`WIDTH`.

One signature style: the items to lay out come first, then ``first`` (what the first line starts
with), ``rest`` (what a continuation line starts with), ``end`` (what follows the last item) and
``width``. :func:`wrap_words` is the rule the others are built on."""

from __future__ import annotations

import textwrap

#: Column limit of every generated line (C and Python).
WIDTH = 100
#: ... for a line of a C function body (the templates indent it by 4)
BODY = WIDTH - 4


def wrap_words(
    words: list[str], first: str, rest: str, joiner: str = " ", end: str = "", width: int = WIDTH
) -> list[str]:
    """``first w0 joiner w1 ... end`` wrapped at ``width``: a word that does not fit starts a
    continuation line with ``rest`` (which carries the joiner's operator, if any) instead of the
    joiner. A single word longer than a line stays whole."""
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


def wrap_terms(terms: list[str], head: str, rest: str, end: str, width: int = WIDTH) -> list[str]:
    """``head term0 term1 ... end`` broken between terms (``terms[1:]`` carry their operator:
    ``"+ a*b"``); continuation lines start with ``rest``. Where the first term does not fit
    after ``head``, ``head`` stands on a line of its own."""
    if head and len(f"{head} {terms[0]}") + (len(end) if len(terms) == 1 else 0) > width:
        return [head, *wrap_words(terms, rest, rest, " ", end, width)]
    return wrap_words(terms, f"{head} " if head else "", rest, " ", end, width)


def fill_items(items: list[str], first: str, rest: str, end: str, width: int = WIDTH) -> list[str]:
    """``items`` separated by commas, as many on a line as fit; the first line starts with
    ``first``, the others with ``rest``; ``end`` follows the last item."""
    pieces = [item + ("," if i < len(items) - 1 else end) for i, item in enumerate(items)]
    return wrap_words(pieces, first, rest, " ", "", width)


def wrap_call(args: list[str], head: str, end: str, width: int = WIDTH) -> list[str]:
    """``head(arg0, arg1, ...)end``: on one line if it fits, else the arguments aligned after
    the parenthesis, else four spaces in, as clang-format does."""
    one = f"{head}({', '.join(args)}){end}"
    if len(one) <= width or not args:
        return [one]
    aligned = fill_items(args, f"{head}(", " " * (len(head) + 1), f"){end}", width)
    if all(len(line) <= width for line in aligned):
        return aligned
    return [f"{head}(", *fill_items(args, "    ", "    ", f"){end}", width)]


def signature(args: list[str], head: str, end: str = "", width: int = WIDTH) -> list[str]:
    """``head(args)end`` on one line, or one argument per line where it is wider than ``width``
    (a C function's signature or call in the tracker's style)."""
    one = f"{head}({', '.join(args)}){end}"
    if len(one) <= width:
        return [one]
    lines = [f"{head}("]
    for i, arg in enumerate(args):
        lines.append(f"    {arg}{',' if i < len(args) - 1 else ')' + end}")
    return lines


def wrap_expression(lhs: str, rhs: str) -> list[str]:
    """``lhs rhs;`` broken at spaces (always between tokens) to fit a C function body."""
    return wrap_words(f"{lhs} {rhs};".split(" "), "", "        ", " ", "", BODY)


def comment_lines(texts: tuple[str, ...]) -> list[str]:
    """Each text as a ``/* ... */`` comment of at most WIDTH columns (wrapped at spaces)."""
    lines: list[str] = []
    for text in texts:
        if len(text) + 6 <= WIDTH:
            lines.append(f"/* {text} */")
            continue
        lines += wrap_words(text.split(), "/* ", " * ", " ", " */")
    return lines


def wrap_text(text: str, width: int = WIDTH) -> list[str]:
    """``text`` wrapped at spaces to ``width`` columns, keeping its leading indentation for the
    continuation lines (prose: comments and docstrings)."""
    stripped = text.lstrip(" ")
    indent = " " * (len(text) - len(stripped))
    if len(text) <= width:
        return [text]
    return textwrap.wrap(
        stripped,
        width,
        initial_indent=indent,
        subsequent_indent=indent,
        break_long_words=False,
        break_on_hyphens=False,
    )
