"""Which machine the generated C tracker is for (``fpik-gen --target``)."""

from __future__ import annotations

from enum import Enum


class Target(Enum):
    """``host``: the tracker for a PC (its iteration's helpers forced inline, ``track_batch`` on
    vectors and interleaved lanes in ``<name>_solver_batch.c``); ``embedded``: the two-file
    drop-in for a microcontroller (``<name>_kinematics.c`` + ``<name>_solver.c``, inlining left
    to the compiler, no batch file)."""

    HOST = "host"
    EMBEDDED = "embedded"
