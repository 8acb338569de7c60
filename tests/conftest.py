"""Shared fixtures. Test support code (oracles, harnesses, paths) lives in ``tests/support``,
importable as ``support.*`` through pytest's ``pythonpath`` setting."""

from __future__ import annotations

import pytest
from support import generated_outputs
from support.paths import GENERATED

import fpik_codegen


@pytest.fixture(scope="session", autouse=True)
def generated_outputs_folder(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Where the session's extra generated folders (float builds, the edge-case arm) go."""
    generated_outputs.use_scratch(tmp_path_factory.mktemp("generated-outputs"))


@pytest.fixture(scope="session")
def kin() -> fpik_codegen.Kinematics:
    """The paper arm's generated NumPy kinematics (generated/paper_arm), shared by the tests that
    check the method on the paper's own arm."""
    return fpik_codegen.load(GENERATED / "paper_arm", backend="numpy")


@pytest.fixture(scope="session")
def panda() -> fpik_codegen.Kinematics:
    """The Panda's generated NumPy kinematics (generated/panda): the 7-joint arm with limits."""
    return fpik_codegen.load(GENERATED / "panda", backend="numpy")
