"""The arm files' JSON Schema (fpik_codegen/spec/schema.py) against the loader: every file the
loader accepts validates, and the structural errors the loader rejects are rejected by the
schema too; the shipped file and ``fpik-gen --schema`` are the schema the code builds."""

from __future__ import annotations

import copy
import json
import random
from typing import Any

import jsonschema
import pytest
import yaml
from support.bad_arm_files import CASES
from support.fuzz import HOSTILE_VALUES, _paths, _rename_key, _set, valid_arm
from support.paths import EXAMPLES_DIR

from fpik_codegen.codegen.cli import main
from fpik_codegen.errors import SpecError
from fpik_codegen.spec.loader import (
    JOINT_KEYS,
    POINT_KEYS,
    TOP_KEYS,
    TRANSFORM_KEYS,
    parse_arm,
    parse_arm_text,
)
from fpik_codegen.spec.schema import SCHEMA_FILE, arm_schema, schema_text
from fpik_codegen.spec.solvers import SOLVER_KEYS
from fpik_codegen.spec.urdf import URDF_SECTION_KEYS

VALIDATOR = jsonschema.Draft202012Validator(arm_schema())


def valid(document: object) -> bool:
    return bool(VALIDATOR.is_valid(document))


def loads(document: dict[str, Any]) -> bool:
    try:
        parse_arm(copy.deepcopy(document), EXAMPLES_DIR)
    except SpecError:
        return False
    return True


def test_the_schema_is_a_valid_draft_2020_12_schema() -> None:
    jsonschema.Draft202012Validator.check_schema(arm_schema())


def test_the_shipped_file_and_the_command_print_the_schema_the_code_builds(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Fails when fpik_codegen/spec/arm.schema.json is stale: rewrite it with
    `fpik-gen --schema > fpik_codegen/spec/arm.schema.json`."""
    assert SCHEMA_FILE.read_text() == schema_text()
    assert main(["--schema"]) == 0
    assert json.loads(capsys.readouterr().out) == arm_schema()


def test_every_key_the_readers_know_is_in_the_schema() -> None:
    schema = arm_schema()
    defs = schema["$defs"]
    assert list(schema["properties"]) == list(TOP_KEYS)
    assert list(defs["joint"]["properties"]) == list(JOINT_KEYS)
    assert list(defs["transform"]["properties"]) == list(TRANSFORM_KEYS)
    assert list(defs["point"]["properties"]) == list(POINT_KEYS)
    assert list(defs["solver"]["properties"]) == list(SOLVER_KEYS)
    assert list(defs["urdf"]["properties"]) == list(URDF_SECTION_KEYS)


@pytest.mark.parametrize("path", sorted(EXAMPLES_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_example_validates_and_names_the_schema(path: Any) -> None:
    text = path.read_text()
    assert text.startswith("# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json")
    assert not list(VALIDATOR.iter_errors(yaml.safe_load(text)))


def test_every_random_file_the_loader_accepts_validates() -> None:
    rng = random.Random(20)
    accepted = 0
    for _ in range(160):
        arm = valid_arm(rng)
        if rng.random() < 0.5:  # a hostile value somewhere: accepted or not, never contradicted
            _set(arm, rng.choice(list(_paths(arm))), rng.choice(HOSTILE_VALUES))
        if loads(arm):
            accepted += 1
            assert valid(arm), arm
    assert accepted >= 60


#: a file in which every optional field may be absent
MINIMAL: dict[str, Any] = {
    "name": "arm",
    "convention": "standard",
    "joints": [{"name": "q1", "a": 0.5, "limits": [-1, 1]}, {"name": "q2", "a": 0.5}],
    "solvers": {"s": {"pose": "tool"}},
}


def _sections() -> list[tuple[str, tuple[Any, ...], str]]:
    """(section, path of a mapping in MINIMAL or a variant, key) for every key of every section."""
    out: list[tuple[str, tuple[Any, ...], str]] = [
        ("arm", (), k) for k in TOP_KEYS if k not in ("name", "convention", "joints", "urdf")
    ]
    out += [("joint", ("joints", 0), k) for k in JOINT_KEYS]
    out += [("transform", ("tool",), k) for k in TRANSFORM_KEYS]
    out += [("point", ("points", "mid"), k) for k in POINT_KEYS]
    out += [("solver", ("solvers", "s"), k) for k in SOLVER_KEYS]
    return out


@pytest.mark.parametrize(("section", "where", "key"), _sections())
def test_null_is_accepted_by_the_schema_exactly_where_the_loader_accepts_it(
    section: str, where: tuple[Any, ...], key: str
) -> None:
    arm = copy.deepcopy(MINIMAL)
    arm["tool"] = {"xyz": [0, 0, 0.1]}
    arm["points"] = {"mid": {"frame": 1}}
    assert loads(arm) and valid(arm)
    node: Any = arm
    for step in where:
        node = node[step]
    node[key] = None
    assert loads(arm) == valid(arm)


def test_null_urdf_links_are_accepted_by_both() -> None:
    arm = yaml.safe_load((EXAMPLES_DIR / "iiwa7.yaml").read_text())
    arm["urdf"]["base"] = None
    assert loads(arm) and valid(arm)
    arm["urdf"]["file"] = None
    assert not loads(arm) and not valid(arm)


def _structural_errors(arm: dict[str, Any], rng: random.Random) -> list[dict[str, Any]]:
    """Copies of ``arm`` with one structural error each: a misspelt key, a required key
    dropped, a value of the wrong JSON type, an unknown choice."""
    out = []
    named = ("parameters", "points", "solvers")  # their keys are names, not fields
    paths = [
        p for p in _paths(arm) if isinstance(p[-1], str) and not (len(p) == 2 and p[0] in named)
    ]
    for path in rng.sample(paths, min(4, len(paths))):
        bad = copy.deepcopy(arm)
        _rename_key(bad, path, f"{path[-1]}x")
        out.append(bad)
    for key in ("name", "convention", "joints"):
        bad = copy.deepcopy(arm)
        del bad[key]
        out.append(bad)
    wrong = {"joints": {"a": 1}, "points": [1], "base": [0, 0, 0], "convention": "standart"}
    for key, value in wrong.items():
        bad = copy.deepcopy(arm)
        bad[key] = value
        out.append(bad)
    bad = copy.deepcopy(arm)
    bad["joints"][0]["a"] = [0.5]
    out.append(bad)
    bad = copy.deepcopy(arm)
    bad["joints"][0]["type"] = "revolut"
    out.append(bad)
    bad = copy.deepcopy(arm)
    bad["solvers"] = {"s": {"points": ["tool"], "predictor": "quadratic"}}
    out.append(bad)
    bad = copy.deepcopy(arm)
    bad["solvers"] = {"s": {"points": ["tool"], "pose": "tool"}}
    out.append(bad)
    return out


def test_structural_errors_are_rejected_by_the_loader_and_the_schema() -> None:
    rng = random.Random(21)
    for _ in range(20):
        for bad in _structural_errors(valid_arm(rng), rng):
            assert not loads(bad), bad
            assert not valid(bad), bad


#: the cases of the bad-input table that are structural (a key, a type, a choice, a count)
STRUCTURAL = {
    "not a mapping",
    "missing name",
    "missing convention",
    "missing joints",
    "bad name",
    "unknown convention",
    "unknown top key",
    "unknown joint key",
    "empty joints",
    "joints not a list",
    "wrong type",
    "boolean",
}


@pytest.mark.parametrize(
    ("text", "expected"),
    [c[1:] for c in CASES if c[0] in STRUCTURAL],
    ids=[c[0] for c in CASES if c[0] in STRUCTURAL],
)
def test_structural_cases_of_the_bad_input_table_fail_the_schema(text: str, expected: str) -> None:
    with pytest.raises(SpecError, match=None):
        parse_arm_text(text)
    assert not valid(yaml.safe_load(text)), expected
