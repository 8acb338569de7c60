"""Timing of ``fpik-gen``'s stages, for ``fpik-gen -v``.

:class:`Stages` is handed to :func:`~fpik_codegen.codegen.pipeline.generate`, which runs each
stage inside ``with stages("name"):``; a :class:`Stages` made with a ``report`` callback calls it
with each stage's name and wall time as the stage ends, so a long generation shows where it is.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field


@dataclass
class Stages:
    """The stages run so far, ``(name, seconds)`` in order; ``report`` is told of each."""

    report: Callable[[str, float], None] | None = None
    done: list[tuple[str, float]] = field(default_factory=list)

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        start = time.perf_counter()
        yield
        seconds = time.perf_counter() - start
        self.done.append((name, seconds))
        if self.report is not None:
            self.report(name, seconds)
