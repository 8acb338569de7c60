"""Repository paths and the example arms, for tests and their support modules."""

from __future__ import annotations

from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent
ROOT = TESTS.parent
EXAMPLES_DIR = ROOT / "examples"
GENERATED = ROOT / "generated"

EXAMPLE_NAMES = sorted(p.stem for p in EXAMPLES_DIR.glob("*.yaml"))
