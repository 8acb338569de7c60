"""Shared fixtures: repository paths and the example arms."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
EXAMPLES_DIR = ROOT / "examples"
GENERATED = ROOT / "generated"
sys.path.insert(0, str(TESTS))

EXAMPLE_NAMES = sorted(p.stem for p in EXAMPLES_DIR.glob("*.yaml"))


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT
