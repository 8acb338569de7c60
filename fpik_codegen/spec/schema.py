"""The JSON Schema of arm files, built from the loader's own field definitions.

The keys of every section come from the readers' key tuples (:data:`.loader.TOP_KEYS`,
:data:`.loader.JOINT_KEYS`, :data:`.loader.TRANSFORM_KEYS`, :data:`.loader.POINT_KEYS`,
:data:`.solvers.SOLVER_KEYS`, :data:`.urdf.URDF_SECTION_KEYS`), the choices of every enumerated
field from its enum, the name shapes from :mod:`.names`: a key the readers learn appears in the
schema without an edit here. :data:`FIELDS` adds each key's type and description; a key it does
not know yet is still listed, with :data:`ANY_SCALAR` as its type.

The schema is structural: it says which keys exist, which are required, and the JSON type, shape
and choices of each value. What needs the arm itself (an expression's value, a point naming an
existing frame, a reserved name) is left to the loader, so every file the loader accepts
validates, and the structural errors it rejects (an unknown or missing key, a wrong type, an
unknown choice) are rejected by the schema too (``tests/spec/test_schema.py``).

``fpik-gen --schema`` prints it, and the package ships it as ``fpik_codegen/spec/arm.schema.json``
(:data:`SCHEMA_FILE`, kept equal to :func:`schema_text` by a test). Editors that speak the YAML
language server read it from the first line of an arm file::

    # yaml-language-server: $schema=arm.schema.json
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from enum import Enum
from pathlib import Path
from typing import Any

from fpik_codegen.catalogue import WORDS_PATTERN
from fpik_codegen.settings import Limits, Method, Predictor
from fpik_codegen.spec.arm import Convention, JointType
from fpik_codegen.spec.expr import MAX_LENGTH
from fpik_codegen.spec.loader import (
    JOINT_KEYS,
    MAX_JOINTS,
    POINT_KEYS,
    TOP_KEYS,
    TRANSFORM_KEYS,
)
from fpik_codegen.spec.names import IDENTIFIER_SHAPE, MAX_NAME
from fpik_codegen.spec.solvers import MAX_CG_STEPS, MAX_ITERATIONS, SOLVER_KEYS, FileVariant
from fpik_codegen.spec.urdf import URDF_SECTION_KEYS

Schema = dict[str, Any]
#: The schema as shipped in the package.
SCHEMA_FILE = Path(__file__).with_name("arm.schema.json")

#: A number, or an expression over the parameters as a string (checked by the loader).
NUMBER: Schema = {
    "anyOf": [
        {"type": "number"},
        {"type": "string", "minLength": 1, "maxLength": MAX_LENGTH},
    ]
}
#: The type of a key the readers know and FIELDS does not (yet).
ANY_SCALAR: Schema = {"type": ["number", "string", "boolean"]}


def _name(shape: str) -> Schema:
    return {"type": "string", "pattern": f"^{shape}$", "maxLength": MAX_NAME}


def _choice(enum: type[Enum]) -> Schema:
    return {"enum": [member.value for member in enum]}


def _vector(items: Schema, count: int) -> Schema:
    return {"type": "array", "items": items, "minItems": count, "maxItems": count}


FRAME: Schema = {
    "anyOf": [{"type": "integer", "minimum": 0}, {"type": "string", "minLength": 1}],
    "description": "a frame 0..n, 'tool', or (URDF chains) a link of the chain",
}
VECTOR3 = _vector(NUMBER, 3)

#: (section, key) -> schema of the value, with its description.
FIELDS: Mapping[tuple[str, str], Schema] = {
    ("arm", "name"): {
        **_name(WORDS_PATTERN),
        "description": "the arm's name; prefixes file names and C symbols",
    },
    ("arm", "convention"): {
        **_choice(Convention),
        "description": "standard (distal) or modified (proximal, Craig) DH",
    },
    ("arm", "parameters"): {
        "type": "object",
        "propertyNames": _name(IDENTIFIER_SHAPE),
        "additionalProperties": NUMBER,
        "description": "named constants [m, rad], run-time inputs with these defaults",
    },
    ("arm", "base"): {"$ref": "#/$defs/transform", "description": "world -> frame 0"},
    ("arm", "joints"): {
        "type": "array",
        "items": {"$ref": "#/$defs/joint"},
        "minItems": 1,
        "maxItems": MAX_JOINTS,
        "description": "the DH table, base to tip",
    },
    ("arm", "tool"): {"$ref": "#/$defs/transform", "description": "frame n -> tool frame"},
    ("arm", "points"): {
        "type": "object",
        "propertyNames": _name(WORDS_PATTERN),
        "additionalProperties": {"$ref": "#/$defs/point"},
        "description": "named task points",
    },
    ("arm", "solvers"): {
        "type": "object",
        "propertyNames": _name(WORDS_PATTERN),
        "additionalProperties": {"$ref": "#/$defs/solver"},
        "description": "fixed-point IK solvers, generated as C trackers",
    },
    ("arm", "urdf"): {
        "$ref": "#/$defs/urdf",
        "description": "the chain from a URDF instead of convention and joints",
    },
    ("joint", "name"): {**_name(IDENTIFIER_SHAPE), "description": "default q1..qn"},
    ("joint", "type"): {**_choice(JointType), "description": "default revolute"},
    ("joint", "theta"): {**NUMBER, "description": "joint angle [rad] (prismatic joints only)"},
    ("joint", "d"): {**NUMBER, "description": "offset along z [m] (revolute joints only)"},
    ("joint", "a"): {**NUMBER, "description": "length along x [m]"},
    ("joint", "alpha"): {**NUMBER, "description": "twist about x [rad]"},
    ("joint", "offset"): {**NUMBER, "description": "added to the joint value [rad or m]"},
    ("joint", "limits"): {**_vector(NUMBER, 2), "description": "[lower, upper], lower < upper"},
    ("transform", "xyz"): {**VECTOR3, "description": "translation [m]"},
    ("transform", "rpy"): {**VECTOR3, "description": "roll, pitch, yaw [rad]: Rz Ry Rx"},
    ("point", "frame"): FRAME,
    ("point", "offset"): {**VECTOR3, "description": "in the frame [m]"},
    ("solver", "points"): {
        "type": "array",
        "items": {"type": "string"},
        "minItems": 1,
        "uniqueItems": True,
        "description": "stacked task points",
    },
    ("solver", "pose"): {**FRAME, "description": "the frame whose pose is tracked"},
    ("solver", "length"): {**NUMBER, "description": "pose task: L > 0 [m], default 0.3"},
    ("solver", "method"): {
        **_choice(Method),
        "description": "gauss_newton unless variant, A, D, iterations or predictor is given",
    },
    ("solver", "variant"): {
        **_choice(FileVariant),
        "description": "fixed_point: default transposed",
    },
    ("solver", "damping"): {**NUMBER, "description": "gauss_newton: lambda_0 >= 0 [m/rad], 0.01"},
    ("solver", "max_step"): {**NUMBER, "description": "gauss_newton: largest step > 0 [rad], 0.5"},
    ("solver", "cg_steps"): {
        "type": "integer",
        "minimum": 1,
        "maximum": MAX_CG_STEPS,
        "description": "gauss_newton: CGLS steps per iteration; default the number of joints",
    },
    ("solver", "limit_avoidance"): {
        **NUMBER,
        "description": "gauss_newton: joint-limit avoidance weight >= 0, 0.01 (null space)",
    },
    ("solver", "weights"): {
        "type": "array",
        "items": NUMBER,
        "minItems": 1,
        "description": "one positive weight per point",
    },
    ("solver", "A"): {**NUMBER, "description": "fixed_point: gain < 0; default -2/S"},
    ("solver", "D"): {**NUMBER, "description": "fixed_point: F's constant (no effect)"},
    ("solver", "iterations"): {
        "type": "integer",
        "minimum": 1,
        "maximum": MAX_ITERATIONS,
        "description": "per step of track; default 10 (fixed_point), 1 (gauss_newton)",
    },
    ("solver", "predictor"): {
        **_choice(Predictor),
        "description": "default none (fixed_point), linear (gauss_newton)",
    },
    ("solver", "limits"): {
        **_choice(Limits),
        "description": "default clamp when the arm has a finite limit",
    },
    ("urdf", "file"): {
        "type": "string",
        "minLength": 1,
        "description": "the URDF, relative to the arm file",
    },
    ("urdf", "base"): {"type": "string", "description": "base link (default: the root)"},
    ("urdf", "tip"): {"type": "string", "description": "tip link (default: the single leaf)"},
}


#: The optional fields for which the loader reads ``null`` as "not given".
NULLABLE = frozenset(
    {
        ("arm", "parameters"),
        ("arm", "base"),
        ("arm", "tool"),
        ("arm", "points"),
        ("arm", "solvers"),
        ("joint", "limits"),
        ("urdf", "base"),
        ("urdf", "tip"),
    }
)


def _field(section: str, key: str) -> Schema:
    field = dict(FIELDS.get((section, key), ANY_SCALAR))
    if (section, key) not in NULLABLE:
        return field
    description = field.pop("description", None)
    out: Schema = {"anyOf": [field, {"type": "null"}]}
    if description is not None:
        out["description"] = f"{description} (null: not given)"
    return out


def _section(
    section: str, keys: Sequence[str], required: Sequence[str] = (), extra: Schema | None = None
) -> Schema:
    properties = {key: _field(section, key) for key in keys}
    out: Schema = {"type": "object", "properties": properties, "additionalProperties": False}
    if required:
        out["required"] = list(required)
    out.update(extra or {})
    return out


def _absent(*keys: str) -> Schema:
    return {"not": {"anyOf": [{"required": [key]} for key in keys]}}


def arm_schema() -> Schema:
    """The JSON Schema (draft 2020-12) of an arm file, as a JSON-ready dictionary."""
    prismatic = {"properties": {"type": {"const": JointType.PRISMATIC.value}}, "required": ["type"]}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "fpik-codegen arm file",
        "description": (
            "An arm for fpik-gen: a DH table (convention, joints) or a URDF chain (urdf), "
            "with optional parameters, base and tool transforms, task points and solvers."
        ),
        **_section(
            "arm",
            TOP_KEYS,
            ("name",),
            {
                "if": {"required": ["urdf"]},
                "then": _absent("convention", "joints"),
                "else": {"required": ["convention", "joints"]},
            },
        ),
        "$defs": {
            "transform": _section("transform", TRANSFORM_KEYS),
            "joint": _section(
                "joint",
                JOINT_KEYS,
                extra={"if": prismatic, "then": _absent("d"), "else": _absent("theta")},
            ),
            "point": _section("point", POINT_KEYS, required=("frame",)),
            "solver": _section(
                "solver",
                SOLVER_KEYS,
                extra={
                    "oneOf": [{"required": ["points"]}, {"required": ["pose"]}],
                    "dependentRequired": {"length": ["pose"]},
                },
            ),
            "urdf": _section("urdf", URDF_SECTION_KEYS, required=("file",)),
        },
    }


def schema_text() -> str:
    """The schema as ``fpik-gen --schema`` prints it (deterministic, indented JSON)."""
    return json.dumps(arm_schema(), indent=2) + "\n"
