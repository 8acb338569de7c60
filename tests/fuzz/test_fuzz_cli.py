"""The fuzzer in CI: hostile arm files and URDFs of every class of the hostile-input issue through
the real ``fpik-gen`` entry point, in bounded time (derandomized, a fixed number of examples per
class; ``tests/fuzz/run_long.py`` runs thousands). Each case must end in exit 0 with a complete
folder that loads and evaluates finite numbers (some also compile as gnu17, C99 -Werror and C++),
or in exit 2 with one line naming the file, within its time limit; see support/fuzz.py."""

from __future__ import annotations

import random
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support import fuzz

#: examples per class: the slow classes (that generate code) get fewer
EXAMPLES = {kind: 25 for kind in fuzz.CLASSES} | {"valid": 6, "urdf": 10, "overflow": 10}
EXAMPLES |= {"odd-names": 2, "encoding": 8, "underflow": 8, "fixed-chain": 1, "oversized": 6}
EXAMPLES |= {"folder": 8}
#: classes whose every case must be refused
ALWAYS_REJECTED: tuple[str, ...] = ("complex", "newline-name", "control", "deep-huge")
ALWAYS_REJECTED += ("bomb-tower", "collision", "oversized", "folder")


pytestmark = [pytest.mark.slow]


def _check(kind: str, rng: random.Random, compile_c: bool) -> None:
    case = fuzz.make_case(kind, rng)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        outcome = fuzz.judge(fuzz.run_cli(case, folder, limit=60), folder, compile_c=compile_c)
    assert outcome.clean, f"{kind}: {outcome.detail}\n--- note: {case.note}\n{case.text[:2000]}"
    if kind in ALWAYS_REJECTED:
        assert outcome.status == "rejected", f"{kind} accepted: {case.note}\n{case.text[:2000]}"
    if kind in ("valid", "odd-names", "fixed-chain"):
        assert outcome.status == "generated", f"{kind}: {outcome.detail} ({case.note})"


@pytest.mark.parametrize("kind", fuzz.CLASSES)
def test_fpik_gen_keeps_its_promise_on_hostile_files(kind: str) -> None:
    compiled: list[bool] = []

    @settings(
        max_examples=EXAMPLES[kind],
        derandomize=True,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(rng=st.randoms(use_true_random=False))
    def run(rng: random.Random) -> None:
        compile_c = kind == "valid" and len(compiled) < 2
        compiled.append(compile_c)
        _check(kind, rng, compile_c)

    run()


def test_the_memory_of_the_whole_run_stays_bounded() -> None:
    """Alias bombs, deep nesting and huge numbers are refused before they are expanded: the
    process never grew beyond a few hundred MB (the bombs of the issue took 12 GiB)."""
    assert fuzz.peak_rss_mb() < 2048
