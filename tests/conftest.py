"""Shared fixtures. Test support code (oracles, harnesses, paths) lives in ``tests/support``,
importable as ``support.*`` through pytest's ``pythonpath`` setting."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from support import generated_outputs
from support.paths import GENERATED

import fpik_codegen
from fpik_codegen.codegen import gain_bound, pipeline
from fpik_codegen.codegen.gain_bound import GainBound
from fpik_codegen.spec.arm import ArmSpec


@pytest.fixture(scope="session", autouse=True)
def generated_outputs_folder(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Where the session's extra generated folders (float builds, the edge-case arm) go."""
    generated_outputs.use_scratch(tmp_path_factory.mktemp("generated-outputs"))


@pytest.fixture(scope="session", autouse=True)
def gain_bounds_once_per_arm() -> Iterator[None]:
    """The gain bounds S depend on the arm alone (not on the precision, the backends or the
    output folder), and the suite generates several examples more than once (double, float,
    ``--check``): within the session each arm's bounds are computed once. ``fpik-gen`` itself
    computes them once per run (``pipeline.generate`` carries them in the arm's context)."""
    memo: dict[str, dict[str, GainBound | None]] = {}

    def bounds(spec: ArmSpec) -> dict[str, GainBound | None]:
        key = spec.sha256()
        if key not in memo:
            memo[key] = gain_bound.solver_bounds(spec)
        return dict(memo[key])

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(pipeline, "solver_bounds", bounds)
        yield


@pytest.fixture(scope="session")
def kin() -> fpik_codegen.Kinematics:
    """The paper arm's generated NumPy kinematics (generated/paper_arm), shared by the tests that
    check the method on the paper's own arm."""
    return fpik_codegen.load(GENERATED / "paper_arm", backend="numpy")


@pytest.fixture(scope="session")
def panda() -> fpik_codegen.Kinematics:
    """The Panda's generated NumPy kinematics (generated/panda): the 7-joint arm with limits."""
    return fpik_codegen.load(GENERATED / "panda", backend="numpy")
