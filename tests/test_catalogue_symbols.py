"""The function catalogue (fpik_codegen/catalogue.py) against what every checked-in folder under
generated/ actually holds: each catalogued function is emitted by every backend, and each public
function a backend emits is catalogued -- the NumPy module's functions, the C headers'
declarations (kinematics and solvers) and the CasADi functions, serialized and in CasADi's C."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import casadi
import pytest
from support.paths import EXAMPLE_NAMES, GENERATED

from fpik_codegen.catalogue import (
    ARM_SOLVER_NAMES,
    SOLVER_PUBLIC_PARTS,
    batch_name,
    c_header_file,
    casadi_codegen_base,
    casadi_serialized_file,
    catalogue,
    numpy_module_file,
    solver_header_file,
)
from fpik_codegen.errors import SpecError
from fpik_codegen.manifest import Manifest, read_manifest
from fpik_codegen.settings import Task
from fpik_codegen.spec.loader import parse_arm_text


def _catalogued(manifest: Manifest) -> list[str]:
    return [f.name for f in catalogue(tuple(p.name for p in manifest.points), manifest.n_joints)]


def _declared(header: Path, prefix: str) -> list[str]:
    """The names (without ``prefix``) of the functions a C header declares: a declaration starts
    a line with its return type (comments and macros start otherwise)."""
    text = header.read_text()
    found = re.findall(rf"^[A-Za-z][\w \t*]*?\b{prefix}(\w+)\(", text, re.MULTILINE)
    return sorted(set(found))


@pytest.mark.parametrize("arm", EXAMPLE_NAMES)
def test_the_manifest_lists_the_catalogue(arm: str) -> None:
    manifest = read_manifest(GENERATED / arm)
    assert list(manifest.functions) == _catalogued(manifest)


@pytest.mark.parametrize("arm", EXAMPLE_NAMES)
def test_the_numpy_module_defines_exactly_the_catalogued_functions(arm: str) -> None:
    manifest = read_manifest(GENERATED / arm)
    tree = ast.parse((GENERATED / arm / numpy_module_file(arm)).read_text())
    public = [
        node.name
        for node in tree.body
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_")
    ]
    assert public == _catalogued(manifest)


@pytest.mark.parametrize("arm", EXAMPLE_NAMES)
def test_the_kinematics_header_declares_exactly_the_catalogued_functions(arm: str) -> None:
    manifest = read_manifest(GENERATED / arm)
    names = _catalogued(manifest)
    expected = sorted([*names, *(batch_name(n) for n in names)])
    assert _declared(GENERATED / arm / c_header_file(arm), f"{arm}_") == expected


@pytest.mark.parametrize("arm", EXAMPLE_NAMES)
def test_the_solver_header_declares_exactly_the_catalogued_solver_functions(arm: str) -> None:
    manifest = read_manifest(GENERATED / arm)
    expected = []
    for solver in manifest.solvers:
        for part in SOLVER_PUBLIC_PARTS:
            if part != "target" or solver.task is Task.POSE:
                expected.append(f"{solver.name}_{part}")
    declared = _declared(GENERATED / arm / solver_header_file(arm), f"{arm}_")
    assert declared == sorted(expected)
    # the arm-level names of the header (types, the default config macro's struct) are catalogued
    text = (GENERATED / arm / solver_header_file(arm)).read_text()
    arm_level = set(re.findall(rf"\b{arm}_(fp_\w+)\b", text))
    assert arm_level and arm_level <= set(ARM_SOLVER_NAMES), arm_level - set(ARM_SOLVER_NAMES)


@pytest.mark.parametrize("arm", EXAMPLE_NAMES)
def test_the_casadi_functions_are_exactly_the_catalogued_ones(arm: str) -> None:
    manifest = read_manifest(GENERATED / arm)
    names = _catalogued(manifest)
    functions = casadi.FileDeserializer(str(GENERATED / arm / casadi_serialized_file(arm))).unpack()
    assert [f.name() for f in functions] == names
    base = casadi_codegen_base(arm)
    header = (GENERATED / arm / f"{base}.h").read_text()
    entry_points = re.findall(
        rf"^int {base}_(\w+)\(const casadi_real\*\* arg, casadi_real\*\* res", header, re.M
    )
    assert entry_points == names


def test_a_point_named_after_a_solver_function_is_refused() -> None:
    """Every public solver function takes part in the arm file's name-collision check: a solver
    ``position`` and a point ``solve_restarts`` would both define
    ``<arm>_position_solve_restarts``."""
    text = (
        "name: arm\nconvention: standard\njoints:\n  - {name: q1, a: 1}\n  - {name: q2, a: 1}\n"
        "points:\n  solve_restarts: {frame: 1}\nsolvers:\n  position: {points: [tool]}\n"
    )
    with pytest.raises(SpecError, match="'position_solve_restarts' collides with points"):
        parse_arm_text(text)
