"""The worker threads the C backends split large calls across (ctypes releases the GIL, so the
chunks of one call run on the cores at once)."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from functools import cache


def worker_count() -> int:
    """Threads to use: ``FPIK_THREADS`` if set to a positive integer, else the CPUs this process
    may run on."""
    env = os.environ.get("FPIK_THREADS", "").strip()
    if env.isdigit() and int(env) > 0:
        return int(env)
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


@cache
def thread_pool() -> ThreadPoolExecutor:
    """One pool for the process, of :func:`worker_count` threads (made on first use)."""
    return ThreadPoolExecutor(max_workers=worker_count(), thread_name_prefix="fpik-c")
