"""The Python API: fpik_codegen.load() and the Kinematics object."""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from support.paths import GENERATED

import fpik_codegen


def test_describes_the_arm(kin: fpik_codegen.Kinematics) -> None:
    assert kin.name == "paper_arm"
    assert kin.n_joints == 3
    assert kin.joint_names == ("q1", "q2", "q3")
    assert kin.points == ("tool", "elbow")
    assert kin.parameters == {"L1": 1.5, "L2": 0.8, "L3": 0.5}
    np.testing.assert_array_equal(kin.joint_limits, [[-math.pi, math.pi]] * 3)
    assert kin.backend == "numpy"


def test_missing_limits_are_infinite() -> None:
    panda = fpik_codegen.load(GENERATED / "panda")
    assert panda.joint_limits.shape == (7, 2)
    assert panda.parameters == {}
    stanford = fpik_codegen.load(GENERATED / "stanford_arm")
    assert stanford.joint_limits[2].tolist() == [0.3048, 1.27]


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda k: k.position([0.0, 0.0]), r"q must have shape \(3,\) or \(\.\.\., 3\)"),
        (lambda k: k.jacobian(np.zeros((4, 2))), r"got \(4, 2\)"),
        (lambda k: k.pose(1.0), r"q must have shape"),
        (lambda k: k.position([0, 0, 0], "wrist"), "unknown point 'wrist'.*points: tool, elbow"),
        (lambda k: k.position([0, 0, 0], params={"L4": 1.0}), "unknown parameter 'L4'"),
        (lambda k: k.position([0, 0, 0], params={"L1": float("nan")}), "must be finite"),
        (lambda k: k.position(["a", "b", "c"]), "q must be an array of numbers"),
    ],
)
def test_bad_arguments_raise_value_error(
    kin: fpik_codegen.Kinematics, call: Callable[[fpik_codegen.Kinematics], object], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        call(kin)


def test_partial_parameter_override(kin: fpik_codegen.Kinematics) -> None:
    q = np.array([0.0, 0.0, 0.0])
    np.testing.assert_allclose(kin.position(q, params={"L3": 1.0}), [1.8, 0.0, 1.5])
    np.testing.assert_allclose(kin.position(q), [1.3, 0.0, 1.5])


def test_load_of_a_folder_without_manifest_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no manifest.json"):
        fpik_codegen.load(tmp_path)


def test_load_of_a_foreign_manifest_is_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "manifest.json").write_text(json.dumps({"generator": "other"}))
    with pytest.raises(ValueError, match="not an fpik-codegen manifest"):
        fpik_codegen.load(tmp_path)


def test_load_with_module_missing(tmp_path: Path) -> None:
    shutil.copy(GENERATED / "paper_arm" / "manifest.json", tmp_path)
    with pytest.raises(ValueError, match="paper_arm_kinematics.py: missing"):
        fpik_codegen.load(tmp_path)


def test_unknown_backend(kin: fpik_codegen.Kinematics) -> None:
    with pytest.raises(ValueError, match="unknown backend 'fortran'"):
        fpik_codegen.load(GENERATED / "paper_arm", backend="fortran")
