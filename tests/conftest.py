"""Shared fixtures. Test support code (oracles, harnesses, paths) lives in ``tests/support``,
importable as ``support.*`` through pytest's ``pythonpath`` setting."""

from __future__ import annotations

import pytest
from support import generated_outputs


@pytest.fixture(scope="session", autouse=True)
def generated_outputs_folder(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Where the session's extra generated folders (float builds, the edge-case arm) go."""
    generated_outputs.use_scratch(tmp_path_factory.mktemp("generated-outputs"))
