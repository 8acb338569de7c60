"""The fuzzer's inputs and its oracle: structure-aware hostile arm files, URDFs and API calls.

Every generator takes a :class:`random.Random` (hypothesis supplies one with ``st.randoms``, the
long run a seeded one), starts from a *valid* arm file or URDF and mutates it in the way of one
class of the hostile-input issue:

===============  ===================================================================================
class            what the case does
===============  ===================================================================================
valid            a random valid arm (1-4 joints, both conventions, parameters, base/tool, points,
                 solvers): must generate, import, evaluate finite
field            one field of a valid arm replaced by a value of the wrong kind or an extreme one
complex          a numeric field complex or undefined at the defaults (``(-1)**(1/3)``, sqrt(-L))
newline-name     a name with a trailing newline (or other whitespace)
control          keys or names with control characters, NUL, newlines; raw control bytes in YAML
deep-huge        10,000-deep nesting; integers and floats of thousands of digits
bomb-tower       a YAML alias bomb in a string field; power towers in expressions
overflow         constants that overflow after folding (two d: 1e308), 1e39 with --precision float
collision        names that collide with generated C (<arm>_real, <ARM>_N_JOINTS), gnu macros,
                 C++ keywords
textual          random byte-level damage of a valid file (flips, cuts, insertions)
urdf             a small valid URDF mutated attribute by attribute, structurally or textually
odd-names        names the rule accepts but that are odd (one letter, 64 characters, digits and
                 underscores, URDF robot names the reader maps): must generate code that every
                 backend accepts and that compiles strict
encoding         URDFs with XML encoding declarations (unknown, multi-byte, UTF-7, UTF-16,
                 Latin-1, a BOM), directly and through an arm file's ``urdf: {file: ...}``
underflow        numbers that round to 0 or a subnormal in double (``1e-400``, ``5e-324``) in
                 every reader, and tiny ones that do not (axis ``1 1e-300 0``)
fixed-chain      URDFs with up to 12 fixed joints, each translated and rotated, between and after
                 2-3 movable ones: must generate in time, with poses equal to a numeric product
                 of the URDF's transforms (support/urdf_reference.py)
oversized        every input dimension beyond its bound (joints, movable URDF joints, solvers,
                 points, parameters, file size, names): refused within 2 s
folder           a generated folder with a file replaced by a FIFO, a symbolic link (to
                 /dev/zero, outside the folder), a directory or a huge file, or a manifest naming
                 files outside the folder: ``load``/``load_solver`` refuse it
                 (GeneratedOutputError) without hanging or reading without bound
===============  ===================================================================================

:func:`run_cli` runs the real entry point (:func:`fpik_codegen.codegen.cli.main`) in-process and
:func:`judge` decides: exit 0 with a complete folder whose NumPy module imports and evaluates
finite numbers (and, when asked, whose C compiles as gnu17, C99 -Werror and its headers as C++),
or exit 2 with exactly one line naming the file and no traceback, within a time limit.
"""

from __future__ import annotations

import contextlib
import io
import json
import random
import resource
import shutil
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

CLASSES = (
    "valid",
    "field",
    "complex",
    "newline-name",
    "control",
    "deep-huge",
    "bomb-tower",
    "overflow",
    "collision",
    "textual",
    "urdf",
    "odd-names",
    "encoding",
    "underflow",
    "fixed-chain",
    "oversized",
    "folder",
)


@dataclass
class Case:
    """One input: the file's text, its suffix, extra command-line flags and the class."""

    kind: str
    text: str
    suffix: str = ".yaml"
    flags: list[str] = field(default_factory=list)
    note: str = ""
    #: other files beside the input (name -> bytes), e.g. the URDF an arm file names
    extra: dict[str, bytes] = field(default_factory=dict)
    #: raw bytes of the input instead of ``text`` (a URDF in another encoding)
    raw: bytes | None = None
    #: fixed-chain: compare the generated pose with the numeric URDF product
    oracle: bool = False


# -- valid arms ------------------------------------------------------------------------------------

LENGTHS = [0.0, 0.1, 0.25, -0.3, 0.5, 1.0, 0.05]
ANGLES = [0, "pi/2", "-pi/2", "pi", 0.3, "-pi/4", "1/7"]


def valid_arm(rng: random.Random, joints: int | None = None) -> dict[str, Any]:
    """A random valid arm description (as the YAML document's Python value)."""
    n = joints if joints is not None else rng.randint(1, 4)
    params = {f"L{i + 1}": rng.choice([0.4, 0.8, 1.5, 0.3]) for i in range(rng.randint(0, 3))}
    names = list(params)

    def length() -> object:
        if names and rng.random() < 0.3:
            return rng.choice([rng.choice(names), f"{rng.choice(names)} + 0.05"])
        return rng.choice(LENGTHS)

    rows = []
    for i in range(n):
        kind = rng.choice(["revolute", "revolute", "prismatic"])
        row: dict[str, Any] = {"name": f"j{i + 1}", "type": kind, "a": length()}
        row["alpha"] = rng.choice(ANGLES)
        if kind == "revolute":
            row["d"] = length()
        else:
            row["theta"] = rng.choice(ANGLES)
        if rng.random() < 0.3:
            row["offset"] = rng.choice(LENGTHS)
        if kind == "prismatic" or rng.random() < 0.3:  # solvers need a bounded box
            row["limits"] = [-1.5, 1.5] if kind == "revolute" else [-0.5, 0.5]
        rows.append(row)
    arm: dict[str, Any] = {
        "name": rng.choice(["arm", "robot_a", "fuzz", "r2d2"]),
        "convention": rng.choice(["standard", "modified"]),
    }
    if params:
        arm["parameters"] = params
    if rng.random() < 0.3:
        arm["base"] = {"xyz": [rng.choice(LENGTHS) for _ in range(3)], "rpy": [0, 0, 0.2]}
    arm["joints"] = rows
    if rng.random() < 0.3:
        arm["tool"] = {"xyz": [0, 0, 0.1], "rpy": [rng.choice(ANGLES), 0, 0]}
    points: dict[str, Any] = {"tool": {"frame": "tool"}}
    if n > 1 and rng.random() < 0.5:
        points["mid"] = {"frame": rng.randint(1, n - 1), "offset": [0.0, 0.1, 0.0]}
    arm["points"] = points
    if rng.random() < 0.5:
        arm["solvers"] = {"tool": {"points": ["tool"]}}
    return arm


def dump(arm: object) -> str:
    return yaml.safe_dump(arm, sort_keys=False, allow_unicode=True, width=1000)


# -- hostile values ------------------------------------------------------------------------------

NUMERIC_FIELDS = ("a", "d", "alpha", "offset", "theta")
COMPLEX = [
    "(-1)**(1/3)",
    "2**sqrt(-1)",
    "sqrt(-1.5)",
    "sqrt(-L)",
    "1/(L - M)",
    "(L - M)**(-1)",
    "(L - M)**(-1/2)",
    "sqrt(M - L - 1)",
    "0**-1",
    "(-8)**(1/3)",
    "(-2)**0.5",
    "sin(1)/(cos(pi/2))",
]
TOWERS = [
    "(((9**16)**16)**16)**16",
    "((((((9**16)**16)**16)**16)**16)**16)**16",
    "9**16**16",
    "2**2**2**2**2",
    "(L**16)**16",
    "((1e300)**16)**16",
    "10**(10**10)",
    "sqrt(sqrt(sqrt(10**4000)))",
    "(2**16)**(2**16)",
    "9" * 400 + "**16",
]
HOSTILE_VALUES: list[object] = [
    None,
    True,
    [],
    [1, 2],
    {},
    {"a": 1},
    "",
    " ",
    "nan",
    "inf",
    float("inf"),
    float("nan"),
    -float("inf"),
    10**400,
    -(10**320),
    1e308,
    -1e308,
    5e-324,
    "1e308*10",
    "x" * 600,
    "L" * 70,
    "__import__('os')",
    "(1).__class__",
    "lambda: 1",
    "1 if 1 else 2",
    "1 +",
    "1/0",
    "q1",
    "pi**pi**pi",
    "\u00e9",
    "sin(1, 2)",
    "sqrt(x=1)",
    "'a'",
    "[1]",
    "-" * 499 + "1",
    "+".join(["1"] * 240),
    "(" * 150 + "1" + ")" * 150,
    *COMPLEX,
    *TOWERS,
]
CONTROL = ["\n", "\r", "\t", "\x00", "\x1b[31m", "\u2028", "\u202e", "\x7f", "\ufeff", "\x85"]
TRAILING = ["\n", "\n\n", " ", "\t", "\r\n", "\u2028"]


def collisions(arm: str) -> list[str]:
    """Names that are (or may be) identifiers of the generated C of arm ``arm``, macros or
    keywords of the dialects the headers compile in."""
    up = arm.upper()
    return [
        f"{arm}_real",
        f"{up}_N_JOINTS",
        f"{up}_PARAMS_DEFAULT",
        f"{arm}_params",
        f"{arm}_params_default",
        f"{arm}_pose",
        f"{arm}_position_tool",
        f"{arm}_fp_config",
        f"{up}_KINEMATICS_H",
        f"{up}_FP_CONVERGED",
        "linux",
        "unix",
        "i386",
        "new",
        "class",
        "this",
        "delete",
        "template",
        "namespace",
        "operator",
        "bool",
        "true",
        "nullptr",
        "signgam",
        "NAN",
        "M_PI",
        "FP_NAN",
        "isnan",
        "HUGE_VAL",
        "EDOM",
        "x0",
        "x12",
        "q",
        "p",
        "params",
        "pos",
        "jac",
        "count",
        "np",
        "batch",
        "N_JOINTS",
        "PARAMETERS",
        "for",
        "lambda",
        "sin",
        "sqrtf",
        "size_t",
        "NULL",
        "alloca",
        "errno",
    ]


def _paths(node: object, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Every path (keys and indices) to a value of the document."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield (*prefix, key)
            yield from _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield (*prefix, index)
            yield from _paths(value, (*prefix, index))


def _set(doc: Any, path: tuple[Any, ...], value: object) -> None:
    for step in path[:-1]:
        doc = doc[step]
    doc[path[-1]] = value


def _rename_key(doc: Any, path: tuple[Any, ...], new: str) -> None:
    for step in path[:-1]:
        doc = doc[step]
    if isinstance(doc, dict) and path[-1] in doc:
        items = [(new if k == path[-1] else k, v) for k, v in doc.items()]
        doc.clear()
        doc.update(items)


def _numeric_paths(arm: dict[str, Any]) -> list[tuple[Any, ...]]:
    found: list[tuple[Any, ...]] = []
    for i, row in enumerate(arm["joints"]):
        for key in NUMERIC_FIELDS:
            if key in row:
                found.append(("joints", i, key))
    for key in ("base", "tool"):
        if key in arm:
            found += [(key, "xyz", i) for i in range(3)]
    return found


def _name_paths(arm: dict[str, Any]) -> list[tuple[str, tuple[Any, ...]]]:
    """("value" | "key", path) of every name in the arm."""
    found: list[tuple[str, tuple[Any, ...]]] = [("value", ("name",))]
    found += [("value", ("joints", i, "name")) for i in range(len(arm["joints"]))]
    found += [("key", ("parameters", k)) for k in arm.get("parameters", {})]
    found += [("key", ("points", k)) for k in arm.get("points", {})]
    found += [("key", ("solvers", k)) for k in arm.get("solvers", {})]
    return found


def _rename(arm: dict[str, Any], where: tuple[str, tuple[Any, ...]], new: str) -> None:
    kind, path = where
    if kind == "value":
        _set(arm, path, new)
    else:
        _rename_key(arm, path, new)


# -- the classes -----------------------------------------------------------------------------------


def case_valid(rng: random.Random) -> Case:
    flags = ["--precision", "float"] if rng.random() < 0.2 else []
    return Case("valid", dump(valid_arm(rng)), flags=flags)


def case_field(rng: random.Random) -> Case:
    arm = valid_arm(rng)
    paths = list(_paths(arm))
    path = rng.choice(paths)
    value = rng.choice(HOSTILE_VALUES)
    _set(arm, path, value)
    return Case("field", dump(arm), note=f"{path} = {value!r:.60}")


def case_complex(rng: random.Random) -> Case:
    arm = valid_arm(rng)
    arm["parameters"] = {"L": 1.5, "M": 1.5, **arm.get("parameters", {})}
    target = rng.choice(
        [*_numeric_paths(arm), ("parameters", "L1"), ("joints", 0, "limits"), ("tool", "rpy", 0)]
    )
    value: object = rng.choice(COMPLEX)
    if target == ("parameters", "L1"):
        value = rng.choice(["(-1)**(1/3)", "2**sqrt(-1)", "sqrt(-2)", "1/0", "(-8)**(1/3)"])
    elif target == ("joints", 0, "limits"):
        value = [rng.choice(["sqrt(-2)", "(-1)**(1/3)"]), 1]
    elif target[0] == "tool":
        arm.setdefault("tool", {"xyz": [0, 0, 0]})["rpy"] = [0, 0, 0]
    _set(arm, target, value)
    return Case("complex", dump(arm), note=f"{target} = {value!r}")


def case_newline_name(rng: random.Random) -> Case:
    arm = valid_arm(rng)
    where = rng.choice(_name_paths(arm))
    old = where[1][-1] if where[0] == "key" else _get(arm, where[1])
    _rename(arm, where, f"{old}{rng.choice(TRAILING)}")
    return Case("newline-name", dump(arm), note=f"{where}")


def _get(doc: Any, path: tuple[Any, ...]) -> Any:
    for step in path:
        doc = doc[step]
    return doc


def case_control(rng: random.Random) -> Case:
    arm = valid_arm(rng)
    char = rng.choice(CONTROL)
    how = rng.randrange(4)
    if how == 0:  # a name
        where = rng.choice(_name_paths(arm))
        old = str(where[1][-1] if where[0] == "key" else _get(arm, where[1]))
        cut = rng.randint(0, len(old))
        _rename(arm, where, old[:cut] + char + old[cut:])
        return Case("control", dump(arm), note=f"name {where}")
    if how == 1:  # a key anywhere
        path = rng.choice([p for p in _paths(arm) if isinstance(p[-1], str)])
        _rename_key(arm, path, f"{path[-1]}{char}x")
        return Case("control", dump(arm), note=f"key {path}")
    if how == 2:  # a string value
        path = rng.choice(_numeric_paths(arm) + [("convention",), ("joints", 0, "type")])
        _set(arm, path, f"1{char}2" if rng.random() < 0.5 else f"standard{char}")
        return Case("control", dump(arm), note=f"value {path}")
    text = dump(arm)  # raw bytes the YAML reader refuses or misreads
    at = rng.randint(0, len(text))
    raw = rng.choice(["\x00", "\x01", "\x1b", "\x7f", "\ud7ff", "\x08", "\x0c", "\ufffe"])
    return Case("control", text[:at] + raw + text[at:], note="raw character")


def case_deep_huge(rng: random.Random) -> Case:
    arm = valid_arm(rng)
    text = dump(arm)
    how = rng.randrange(5)
    if how == 0:
        depth = rng.choice([100, 1000, 10000])
        nested = "[" * depth + "]" * depth
        key = rng.choice(["convention", "parameters", "joints", "tool", "points"])
        return Case("deep-huge", text + f"{key}x: {nested}\n", note=f"deep {depth}")
    if how == 1:
        depth = rng.choice([100, 1000, 10000])
        nested = "{a: " * depth + "1" + "}" * depth
        return Case("deep-huge", text.replace("joints:", f"extra: {nested}\njoints:", 1))
    if how == 2:
        digits = rng.choice([400, 401, 5000, 50000])
        number = "9" * digits
        path = rng.choice(_numeric_paths(arm))
        _set(arm, path, "PLACEHOLDER")
        return Case("deep-huge", dump(arm).replace("PLACEHOLDER", number), note=f"{digits}")
    if how == 3:
        digits = rng.choice([500, 5000])
        path = rng.choice(_numeric_paths(arm))
        _set(arm, path, "1." + "1" * digits + "e5")
        return Case("deep-huge", dump(arm), note=f"{digits}-digit float string")
    block = "- " * rng.choice([50, 500, 5000]) + "1"
    return Case("deep-huge", text + f"junk:\n  {block}\n", note="block nesting")


def _bomb(levels: int, width: int) -> str:
    lines = ['a0: &a0 ["lol"]']
    for i in range(1, levels):
        refs = ", ".join([f"*a{i - 1}"] * width)
        lines.append(f"a{i}: &a{i} [{refs}]")
    return "\n".join(lines)


def case_bomb_tower(rng: random.Random) -> Case:
    arm = valid_arm(rng)
    if rng.random() < 0.5:
        path = rng.choice(_numeric_paths(arm))
        tower = rng.choice(TOWERS)
        _set(arm, path, tower)
        return Case("bomb-tower", dump(arm), note=f"tower {tower}")
    levels, width = rng.choice([(9, 9), (12, 10), (6, 9), (20, 4)])
    targets = ["convention", "joints[0].type", "solvers.tool.variant", "points.tool.frame", "name"]
    target = rng.choice(targets)
    arm.setdefault("solvers", {"tool": {"points": ["tool"]}})
    placeholder = "BOMBHERE"
    if target == "convention":
        arm["convention"] = placeholder
    elif target == "joints[0].type":
        arm["joints"][0]["type"] = placeholder
    elif target == "solvers.tool.variant":
        arm["solvers"]["tool"]["variant"] = placeholder
    elif target == "points.tool.frame":
        arm["points"]["tool"]["frame"] = placeholder
    else:
        arm["name"] = placeholder
    body = dump(arm).replace(placeholder, f"*a{levels - 1}")
    return Case("bomb-tower", "x-bomb:\n" + _indent(_bomb(levels, width)) + "\n" + body)


def _indent(text: str) -> str:
    return "\n".join("  " + line for line in text.splitlines())


def case_overflow(rng: random.Random) -> Case:
    arm = valid_arm(rng, joints=rng.randint(2, 4))
    how = rng.randrange(5)
    flags: list[str] = []
    if how == 0:
        arm["joints"][0]["a"] = 1.0e308
        arm["joints"][1]["a"] = 1.0e308
    elif how == 1:
        arm["parameters"] = {"L": 1.0}
        arm["joints"][0]["a"] = "L*1e308*1e308"
    elif how == 2:
        arm["parameters"] = {"L": rng.choice([1.0e39, 3.5e38, -1e39])}
        arm["joints"][0]["a"] = "L"
        flags = ["--precision", "float"]
    elif how == 3:
        arm["joints"][0]["a"] = rng.choice([1.0e39, 3.0e38, 1e300])
        arm["joints"][1]["a"] = rng.choice([1.0e39, 3.0e38])
        flags = ["--precision", "float"]
    else:
        arm["base"] = {"xyz": [1e308, 1e308, 0], "rpy": [0, 0, 0]}
        arm["joints"][0]["a"] = 1e308
    return Case("overflow", dump(arm), flags=flags, note=f"how {how}")


def case_collision(rng: random.Random) -> Case:
    arm = valid_arm(rng)
    names = collisions(arm["name"])
    new = rng.choice(names)
    if rng.random() < 0.5 or not arm.get("parameters"):
        index = rng.randrange(len(arm["joints"]))
        arm["joints"][index]["name"] = new
        where = f"joints[{index}].name"
    else:
        key = rng.choice(list(arm["parameters"]))
        value = arm["parameters"].pop(key)
        arm["parameters"][new] = value
        arm = json.loads(json.dumps(arm).replace(f'"{key}"', f'"{new}"').replace(key, new))
        where = "parameters"
    return Case("collision", dump(arm), note=f"{where} = {new}")


def case_textual(rng: random.Random) -> Case:
    text = dump(valid_arm(rng))
    data = bytearray(text.encode("utf-8"))
    for _ in range(rng.randint(1, 4)):
        how = rng.randrange(4)
        at = rng.randrange(max(1, len(data)))
        if how == 0 and data:
            data[at] = rng.randrange(256)
        elif how == 1:
            del data[at : at + rng.randint(1, 20)]
        elif how == 2:
            data[at:at] = rng.choice([b":", b"- ", b"&x ", b"*x", b"{", b"[", b"!!", b"\t", b"'"])
        else:
            data = data[: rng.randrange(max(1, len(data)))]
    return Case("textual", data.decode("utf-8", errors="replace"))


# -- URDF ------------------------------------------------------------------------------------------


def valid_urdf(rng: random.Random) -> str:
    n = rng.randint(1, 3)
    links = [f'  <link name="link{i}"/>' for i in range(n + 1)]
    joints = []
    for i in range(n):
        kind = rng.choice(["revolute", "continuous", "prismatic", "revolute"])
        xyz = " ".join(str(rng.choice([0, 0.1, 0.3, -0.2])) for _ in range(3))
        rpy = " ".join(str(rng.choice([0, 1.5707963267949, -0.5, 0.25])) for _ in range(3))
        axis = rng.choice(["0 0 1", "0 1 0", "1 0 0", "0 0.6 0.8"])
        limit = "" if kind == "continuous" else '    <limit lower="-1" upper="1"/>\n'
        joints.append(
            f'  <joint name="joint{i}" type="{kind}">\n'
            f'    <parent link="link{i}"/>\n    <child link="link{i + 1}"/>\n'
            f'    <origin xyz="{xyz}" rpy="{rpy}"/>\n    <axis xyz="{axis}"/>\n{limit}'
            "  </joint>"
        )
    body = "\n".join(links + joints)
    return f'<?xml version="1.0"?>\n<robot name="fuzzbot">\n{body}\n</robot>\n'


URDF_VALUES = [
    "",
    "nan",
    "inf",
    "1e400",
    "-1e308 1e308 0",
    "1 2",
    "1 2 3 4",
    "0 0 0",
    "a b c",
    "9" * 5000,
    "1e-400 0 0",
    "0x10 0 0",
    "\u00e9",
    "1,2,3",
    "1\n2\n3",
    "  1   2   3  ",
    "&amp;",
    "link0",
    "joint\nname",
    "new",
    "linux",
    "fuzzbot_real",
    "FUZZBOT_N_JOINTS",
]


def case_urdf(rng: random.Random) -> Case:
    text = valid_urdf(rng)
    how = rng.randrange(6)
    flags: list[str] = []
    if how == 0:  # an attribute's value
        spots = [i for i in range(len(text)) if text.startswith('="', i)]
        at = rng.choice(spots) + 2
        end = text.index('"', at)
        value = rng.choice(URDF_VALUES).replace('"', "&quot;")
        text = text[:at] + value + text[end:]
    elif how == 1:  # an element removed or duplicated
        lines = text.splitlines()
        index = rng.randrange(2, len(lines) - 1)
        if rng.random() < 0.5:
            del lines[index]
        else:
            lines.insert(index, lines[index])
        text = "\n".join(lines)
    elif how == 2:  # an entity bomb or external entity
        text = text.replace(
            "<robot",
            '<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;">'
            '<!ENTITY c "&b;&b;&b;&b;&b;&b;&b;">]>\n<robot',
            1,
        ).replace('name="link0"', 'name="&c;"', 1)
    elif how == 3:  # deep nesting
        depth = rng.choice([100, 5000, 50000])
        text = text.replace("</robot>", "<x>" * depth + "</x>" * depth + "</robot>")
    elif how == 4:  # cut short or damaged bytes
        data = bytearray(text.encode())
        data = data[: rng.randrange(len(data))] if rng.random() < 0.5 else data
        for _ in range(rng.randint(0, 3)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        text = data.decode("utf-8", errors="replace")
    else:  # a command-line chain choice
        flags = rng.choice(
            [["--base", "link1"], ["--tip", "link0"], ["--name", "Bad-Name"], ["--base", "nope"]]
        )
        flags += ["--name", rng.choice(["ok_bot", "new", "a\nb", "x" * 100])]
    return Case("urdf", text, suffix=".urdf", flags=flags)


# -- odd names, encodings, underflow, fixed-joint chains, bounds, folders --------------------------

ODD_ARM_NAMES = ["a", "z9", "a1_b2_c3", "x" + "y" * 63, "r2_d2", "arm_6dof", "q"]
ODD_BARE_NAMES = ["Q", "z", "L_", "j__k", "A1_", "zz9", "Lq", "X_Y_Z", "w" * 64, "k9_"]
ODD_WORDS = ["p2", "a_b", "z" * 30, "tip_2", "m1_x", "v"]
ODD_ROBOT_NAMES = ["KUKA  LBR", "\u00e9\u00e9", "bot_", "a__b", "6dof", "__x__", "R2-D2 (v2)", ""]


def case_odd_names(rng: random.Random) -> Case:
    if rng.random() < 0.3:  # a URDF whose robot name the reader maps, or --name
        text = valid_urdf(rng).replace('name="fuzzbot"', f'name="{rng.choice(ODD_ROBOT_NAMES)}"')
        flags = ["--name", rng.choice(ODD_ARM_NAMES)] if rng.random() < 0.3 else []
        return Case("odd-names", text, suffix=".urdf", flags=flags, note="robot name")
    arm = valid_arm(rng, joints=rng.randint(2, 3))
    arm["name"] = rng.choice(ODD_ARM_NAMES)
    bare = rng.sample(ODD_BARE_NAMES, len(arm["joints"]) + 1)
    for row, name in zip(arm["joints"], bare, strict=False):
        row["name"] = name
    if arm.get("parameters"):
        old = next(iter(arm["parameters"]))
        arm = json.loads(json.dumps(arm).replace(f'"{old}"', f'"{bare[-1]}"'))
        arm = json.loads(json.dumps(arm).replace(old, bare[-1]))
    point = rng.choice(ODD_WORDS)
    arm["points"] = {"tool": {"frame": "tool"}, point: {"frame": 1, "offset": [0.1, 0.1, 0]}}
    solver = rng.choice([w for w in ODD_WORDS if w != point])
    task: dict[str, Any] = (
        {"pose": "tool", "length": 0.2} if rng.random() < 0.5 else {"points": ["tool", point]}
    )
    arm["solvers"] = {solver: task}
    return Case("odd-names", dump(arm), note=f"{arm['name']} {bare} {point} {solver}")


ENCODINGS = [
    "UTF-8",
    "utf-8",
    "utf8",
    "x-nonsense",
    "shift_jis",
    "utf-7",
    "UTF-16",
    "ISO-8859-1",
    "latin-1",
    "ascii",
    "",
    "EBCDIC",
]


def case_encoding(rng: random.Random) -> Case:
    encoding = rng.choice(ENCODINGS)
    text = valid_urdf(rng)
    declaration = f' encoding="{encoding}"' if encoding else ""
    text = text.replace('<?xml version="1.0"?>', f'<?xml version="1.0"{declaration}?>', 1)
    if rng.random() < 0.3:
        text = text.replace("fuzzbot", "fuzzbot\u00e9", 1)  # a non-ASCII character
    how = rng.randrange(3)
    if how == 0:
        raw = text.encode("utf-8")
    elif how == 1:
        raw = b"\xef\xbb\xbf" + text.encode("utf-8")  # a BOM
    else:
        codec = rng.choice(["utf-16", "latin-1", "utf-8"])
        raw = text.encode(codec)
    if rng.random() < 0.4:  # through an arm file's urdf: section
        arm = "name: via_file\nurdf: {file: robot.urdf}\nsolvers:\n  tool: {points: [tool]}\n"
        return Case("encoding", arm, extra={"robot.urdf": raw}, note=f"{encoding} via urdf:")
    return Case("encoding", "", suffix=".urdf", raw=raw, note=f"{encoding} how {how}")


TINY_TEXT = ["1e-400", "1.0e-400", "5e-324", "-2e-310", "1E-999", "4.9e-324", "1e-308"]
TINY_EXPRESSIONS = ["0.1 + 1e-400", "1e-200*1e-200", "1e-400*L", "sqrt(1e-700)", "1e-300"]


def case_underflow(rng: random.Random) -> Case:
    how = rng.randrange(3)
    if how == 0:  # an arm file: a plain YAML number or an expression
        arm = valid_arm(rng)
        arm["parameters"] = {"L": 0.5, **arm.get("parameters", {})}
        path = rng.choice([*_numeric_paths(arm), ("parameters", "L")])
        value = rng.choice(TINY_TEXT + TINY_EXPRESSIONS)
        _set(arm, path, "PLACEHOLDER")
        text = dump(arm).replace("PLACEHOLDER", value if rng.random() < 0.5 else f"'{value}'")
        return Case("underflow", text, note=f"{path} = {value}")
    if how == 1:  # a pose length
        arm = valid_arm(rng, joints=2)
        length = rng.choice([*TINY_TEXT, "1e-9", "1e-6", "3e-4", "1e-3"])
        arm["solvers"] = {"hand": {"pose": "tool", "length": "PLACEHOLDER"}}
        flags = ["--precision", "float"] if rng.random() < 0.5 else []
        text = dump(arm).replace("PLACEHOLDER", length)
        return Case("underflow", text, flags=flags, note=f"length {length} {flags}")
    text = valid_urdf(rng)  # a URDF number: xyz, rpy, axis or a limit
    tiny = rng.choice([*TINY_TEXT, "1e-300", "1e-200"])
    target = rng.choice(
        [
            (' xyz="', f"{tiny} 0 0.1"),
            (' rpy="', f"0 {tiny} 0"),
            ('<axis xyz="', f"1 {tiny} 0"),
            (' lower="', f"-{tiny}"),
        ]
    )
    at = text.find(target[0])
    if at < 0:
        return Case("underflow", text, suffix=".urdf", note="no such attribute")
    start = at + len(target[0])
    end = text.index('"', start)
    return Case("underflow", text[:start] + target[1] + text[end:], suffix=".urdf", note=tiny)


def fixed_chain_urdf(rng: random.Random) -> tuple[str, str]:
    """2-3 movable joints with up to 12 rotated fixed joints between and after them; returns the
    URDF and a note."""
    movable = rng.randint(2, 3)
    links = ['  <link name="l0"/>']
    joints = []
    counts = []
    count = 0
    for m in range(movable):
        kind = rng.choice(["revolute", "continuous", "prismatic"])
        limit = "" if kind == "continuous" else '<limit lower="-1" upper="1"/>'
        axis = rng.choice(["0 0 1", "0 1 0", "1 0 0", "0 0.6 0.8"])
        count += 1
        links.append(f'  <link name="l{count}"/>')
        joints.append(
            f'  <joint name="j{m}" type="{kind}"><parent link="l{count - 1}"/>'
            f'<child link="l{count}"/><origin xyz="0.1 0 0.05" rpy="0.1 0.2 0.3"/>'
            f'<axis xyz="{axis}"/>{limit}</joint>'
        )
        fixed = rng.randint(0, 12 if m == 0 else 4)
        counts.append(fixed)
        for f in range(fixed):
            count += 1
            links.append(f'  <link name="l{count}"/>')
            rpy = " ".join(f"{rng.uniform(-3.1, 3.1):.6f}" for _ in range(3))
            xyz = " ".join(f"{rng.uniform(-0.2, 0.2):.4f}" for _ in range(3))
            joints.append(
                f'  <joint name="f{m}_{f}" type="fixed"><parent link="l{count - 1}"/>'
                f'<child link="l{count}"/><origin xyz="{xyz}" rpy="{rpy}"/></joint>'
            )
    body = "\n".join(links + joints)
    return f'<?xml version="1.0"?>\n<robot name="fixed_chain">\n{body}\n</robot>\n', f"{counts}"


def case_fixed_chain(rng: random.Random) -> Case:
    text, note = fixed_chain_urdf(rng)
    return Case("fixed-chain", text, suffix=".urdf", note=f"fixed joints {note}", oracle=True)


def case_oversized(rng: random.Random) -> Case:
    how = rng.randrange(7)
    if how == 0:  # movable URDF joints
        count = rng.choice([33, 200, 8000])
        links = "".join(f'<link name="l{i}"/>' for i in range(count + 1))
        joints = "".join(
            f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
            '<origin xyz="0.1 0 0" rpy="0.1 0 0"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1"/></joint>'
            for i in range(count)
        )
        return Case("oversized", f'<robot name="big">{links}{joints}</robot>', suffix=".urdf")
    arm = valid_arm(rng, joints=2)
    if how == 1:
        arm["joints"] = [{"name": f"j{i}", "a": 0.1} for i in range(rng.choice([33, 5000]))]
    elif how == 2:
        arm["solvers"] = {f"s{i}": {"points": ["tool"]} for i in range(rng.choice([17, 200]))}
    elif how == 3:
        arm["points"] = {f"p{i}": {"frame": 1} for i in range(rng.choice([65, 1000]))}
    elif how == 4:
        arm["parameters"] = {f"L{i}": 0.1 for i in range(rng.choice([65, 2000]))}
    elif how == 5:  # beyond the file's cap, or a name beyond 64 characters
        if rng.random() < 0.5:
            return Case("oversized", dump(arm) + "#" + "x" * (1 << 20) + "\n", note="file cap")
        arm["joints"][0]["name"] = "j" * rng.choice([65, 9000])
    else:  # an unknown link among many (the did-you-mean lookup)
        count = rng.choice([3000, 20000])
        links = "".join(f'<link name="link_number_{i:06d}"/>' for i in range(count))
        joint = (
            '<joint name="j" type="revolute"><parent link="link_number_000000"/>'
            '<child link="link_number_00001x"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1"/></joint>'
        )
        return Case("oversized", f'<robot name="big">{links}{joint}</robot>', suffix=".urdf")
    return Case("oversized", dump(arm), note=f"how {how}")


FOLDER_DAMAGE = ["fifo", "dev-zero", "outside", "directory", "huge", "manifest-name", "file-name"]
FOLDER_TARGETS = ["numpy", "c", "casadi", "solver"]


def case_folder(rng: random.Random) -> Case:
    damage = rng.choice(FOLDER_DAMAGE)
    target = rng.choice(FOLDER_TARGETS)
    return Case("folder", json.dumps({"damage": damage, "target": target, "pick": rng.random()}))


GENERATORS: dict[str, Callable[[random.Random], Case]] = {
    "valid": case_valid,
    "field": case_field,
    "complex": case_complex,
    "newline-name": case_newline_name,
    "control": case_control,
    "deep-huge": case_deep_huge,
    "bomb-tower": case_bomb_tower,
    "overflow": case_overflow,
    "collision": case_collision,
    "textual": case_textual,
    "urdf": case_urdf,
    "odd-names": case_odd_names,
    "encoding": case_encoding,
    "underflow": case_underflow,
    "fixed-chain": case_fixed_chain,
    "oversized": case_oversized,
    "folder": case_folder,
}


def make_case(kind: str, rng: random.Random) -> Case:
    return GENERATORS[kind](rng)


# -- the oracle ------------------------------------------------------------------------------------


class Timeout(Exception):
    """A case ran longer than its time limit."""


@contextlib.contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    def expire(signum: int, frame: object) -> None:
        raise Timeout(f"more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@dataclass
class Outcome:
    """What a case did: ``clean`` (a valid output or a proper rejection) or a failure reason."""

    case: Case
    status: str  # "generated" | "rejected" | "FAIL"
    detail: str = ""
    seconds: float = 0.0
    code: int | None = None
    stderr: str = ""

    @property
    def clean(self) -> bool:
        return self.status != "FAIL"


def run_cli(case: Case, folder: Path, limit: float = 60.0) -> Outcome:
    """Write the case to ``folder`` and run ``fpik-gen`` on it in-process (no interpreter start)."""
    from fpik_codegen.codegen.cli import main

    if case.kind == "folder":
        return run_folder(case, folder, limit)
    path = folder / f"input{case.suffix}"
    raw = case.raw if case.raw is not None else case.text.encode("utf-8", errors="surrogatepass")
    path.write_bytes(raw)
    for name, content in case.extra.items():
        (folder / name).write_bytes(content)
    out = folder / "out"
    args = [str(path), "-o", str(out), "-q", *case.flags]
    stdout, stderr = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    try:
        with (
            time_limit(limit),
            contextlib.redirect_stdout(stdout),
            contextlib.redirect_stderr(stderr),
        ):
            code = main(args)
    except SystemExit as exc:  # argparse
        code = exc.code if isinstance(exc.code, int) else 2
    except Timeout as exc:
        return Outcome(case, "FAIL", f"hang: {exc}", time.perf_counter() - start)
    except MemoryError:
        return Outcome(case, "FAIL", "memory", time.perf_counter() - start)
    except BaseException as exc:  # noqa: BLE001 - a traceback is exactly what the fuzzer hunts
        detail = f"traceback: {type(exc).__name__}: {str(exc)[:300]}"
        return Outcome(case, "FAIL", detail, time.perf_counter() - start)
    seconds = time.perf_counter() - start
    return Outcome(case, "pending", "", seconds, code, stderr.getvalue() + stdout.getvalue())


def judge(
    outcome: Outcome,
    folder: Path,
    *,
    compile_c: bool = False,
    reject_seconds: float = 2.0,
    evaluate: bool = True,
) -> Outcome:
    """Decide whether a finished run kept the promise (module docstring)."""
    if outcome.status in ("FAIL", "rejected"):  # a folder case decides itself
        return outcome
    text, path = outcome.stderr, folder / f"input{outcome.case.suffix}"
    if outcome.code == 2:
        lines = text.splitlines()
        if len(lines) != 1 or not text.endswith("\n"):
            return _fail(outcome, f"{len(lines)} lines on stderr: {text[:300]!r}")
        if "Traceback" in text:
            return _fail(outcome, "a traceback")
        if not (lines[0].startswith(f"{path}: ") or lines[0].startswith("fpik-gen: ")):
            return _fail(outcome, f"does not name the file: {lines[0][:200]!r}")
        if outcome.seconds > reject_seconds:
            return _fail(outcome, f"rejected after {outcome.seconds:.1f} s")
        outcome.status, outcome.detail = "rejected", lines[0]
        return outcome
    if outcome.code != 0:
        return _fail(outcome, f"exit {outcome.code}: {text[:300]!r}")
    if text:
        return _fail(outcome, f"output on success with -q: {text[:200]!r}")
    if outcome.case.kind == "folder":
        return _fail(outcome, f"damaged folder loaded: {text[:200]}")
    odd = outcome.case.kind == "odd-names"
    problem = check_folder(folder / "out", compile_c=compile_c or odd, evaluate=evaluate)
    if problem is None and odd:
        problem = check_casadi(folder / "out")
    if problem is None and outcome.case.oracle:
        problem = check_urdf_poses(folder / "out", folder / f"input{outcome.case.suffix}")
    if problem:
        return _fail(outcome, problem)
    outcome.status = "generated"
    return outcome


def _fail(outcome: Outcome, detail: str) -> Outcome:
    outcome.status, outcome.detail = "FAIL", detail
    return outcome


def check_folder(out: Path, *, compile_c: bool, evaluate: bool = True) -> str | None:
    """None if ``out`` is a complete, working output folder, else what is wrong."""
    import fpik_codegen
    from fpik_codegen.manifest import read_manifest, read_verified

    try:
        manifest = read_manifest(out)
        for entry in manifest.files:
            read_verified(out, manifest, entry.name)
        present = {p.name for p in out.iterdir()}
        listed = {e.name for e in manifest.files} | {"manifest.json"}
        if present != listed:
            return f"files {sorted(present ^ listed)} not as listed"
        if evaluate:
            kin = fpik_codegen.load(out)
            q = np.zeros(kin.n_joints)
            for point in kin.points:
                pos, jac = kin.position_jacobian(q, point)
                if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(jac))):
                    return f"non-finite kinematics of {point} at q = 0"
            if not np.all(np.isfinite(kin.pose(q))):
                return "non-finite pose at q = 0"
    except Exception as exc:  # noqa: BLE001
        return f"output does not load: {type(exc).__name__}: {str(exc)[:300]}"
    if compile_c:
        return compile_folder(out, manifest.name)
    return None


def check_casadi(out: Path) -> str | None:
    """The CasADi backend loads the folder and agrees with NumPy at a random-ish q."""
    import fpik_codegen

    try:
        numpy_kin = fpik_codegen.load(out)
        casadi_kin = fpik_codegen.load(out, backend="casadi")
        q = np.linspace(0.1, 0.4, numpy_kin.n_joints)
        if not np.allclose(numpy_kin.pose(q), casadi_kin.pose(q), atol=1e-12):
            return "CasADi and NumPy poses differ"
    except Exception as exc:  # noqa: BLE001
        return f"CasADi backend: {type(exc).__name__}: {str(exc)[:300]}"
    return None


def check_urdf_poses(out: Path, urdf: Path) -> str | None:
    """The generated tool pose equals the numeric product of the URDF's transforms."""
    import fpik_codegen
    from support.urdf_reference import RefUrdfChain

    kin = fpik_codegen.load(out)
    reference = RefUrdfChain(urdf, "l0", _leaf(urdf))
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = rng.uniform(-1, 1, kin.n_joints)
        got, want = kin.pose(q), reference.pose(q)
        if not np.allclose(got, want, atol=1e-12):
            return f"pose differs from the URDF product by {np.max(np.abs(got - want)):.3g}"
    return None


def _leaf(urdf: Path) -> str:
    import xml.etree.ElementTree as ET

    joints = ET.parse(urdf).getroot().findall("joint")
    parents = {p.get("link") for j in joints if (p := j.find("parent")) is not None}
    children = [c.get("link") for j in joints if (c := j.find("child")) is not None]
    return str(next(c for c in children if c not in parents))


#: A pristine generated folder per process (generated once, copied per case).
_PRISTINE: dict[int, Path] = {}
_FOLDER_ARM = """\
name: tamper
convention: standard
parameters: {L1: 0.5}
joints:
  - {name: q1, d: L1, alpha: -pi/2, limits: [-2, 2]}
  - {name: q2, a: 0.4, limits: [-2, 2]}
solvers:
  tool: {points: [tool]}
"""


def _pristine() -> Path:
    import os
    import tempfile

    from fpik_codegen.codegen.cli import main

    folder = _PRISTINE.get(os.getpid())
    if folder is None or not folder.is_dir():
        work = Path(tempfile.mkdtemp(prefix="fpik-fuzz-pristine-"))
        (work / "arm.yaml").write_text(_FOLDER_ARM)
        with contextlib.redirect_stderr(io.StringIO()):
            code = main([str(work / "arm.yaml"), "-o", str(work / "out"), "-q"])
        assert code == 0
        folder = _PRISTINE[os.getpid()] = work / "out"
    return folder


#: The files each target opens (one of them is damaged).
FOLDER_FILES = {
    "numpy": "manifest.json {arm}_kinematics.py",
    "c": "manifest.json {arm}_kinematics.c {arm}_kinematics.h",
    "casadi": "manifest.json {arm}.casadi {arm}_casadi.h",
    "solver": (
        "manifest.json {arm}_kinematics.h {arm}_solver.c {arm}_solver.h {arm}_solver_batch.c"
    ),
}


def damage_folder(out: Path, damage: str, pick: float, target: str) -> str:
    """Damage a file ``target`` opens in the generated folder ``out`` in the way ``damage`` names;
    returns what was done."""
    import os

    files = sorted(FOLDER_FILES[target].format(arm="tamper").split())
    victim = out / files[int(pick * len(files)) % len(files)]
    if damage in ("fifo", "dev-zero", "outside", "directory", "huge"):
        content = victim.read_bytes()
        victim.unlink()
        if damage == "fifo":
            os.mkfifo(victim)
        elif damage == "dev-zero":
            victim.symlink_to("/dev/zero")
        elif damage == "outside":  # the same bytes, outside the folder
            outside = out.parent / f"outside-{victim.name}"
            outside.write_bytes(content)
            victim.symlink_to(outside)
        elif damage == "directory":
            victim.mkdir()
        else:  # sparse: 1 GiB without writing it
            with open(victim, "wb") as handle:
                handle.truncate(1 << 30)
        return f"{damage}: {victim.name}"
    manifest = json.loads((out / "manifest.json").read_text())
    outside = out.parent / "elsewhere"
    shutil.copytree(out, outside, dirs_exist_ok=True)
    if damage == "manifest-name":
        manifest["name"] = "../elsewhere/tamper"
    else:
        entry = manifest["files"][int(pick * len(manifest["files"])) % len(manifest["files"])]
        entry["name"] = "../elsewhere/" + entry["name"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    return damage


def run_folder(case: Case, folder: Path, limit: float) -> Outcome:
    """Damage a copy of a pristine folder, then load it with the case's target: it must be
    refused with a GeneratedOutputError (a ValueError) in time."""
    import fpik_codegen
    from fpik_codegen.errors import GeneratedOutputError

    spec = json.loads(case.text)
    out = folder / "out"
    shutil.copytree(_pristine(), out)
    done = damage_folder(out, spec["damage"], spec["pick"], spec["target"])
    case.note = f"{done} -> {spec['target']}"
    start = time.perf_counter()
    try:
        with time_limit(limit):
            if spec["target"] == "solver":
                fpik_codegen.load_solver(out, "tool")
            else:
                kin = fpik_codegen.load(out, backend=spec["target"])
                kin.position(np.zeros(kin.n_joints))
    except GeneratedOutputError as exc:
        seconds = time.perf_counter() - start
        return Outcome(case, "rejected", str(exc)[:300], seconds, 2)
    except Timeout as exc:
        return Outcome(case, "FAIL", f"hang: {exc}", time.perf_counter() - start)
    except BaseException as exc:  # noqa: BLE001
        detail = f"{type(exc).__name__}: {str(exc)[:300]}"
        return Outcome(case, "FAIL", detail, time.perf_counter() - start)
    return Outcome(case, "FAIL", "loaded a damaged folder", time.perf_counter() - start)


def compile_folder(out: Path, arm: str) -> str | None:
    """Compile the folder's C as gnu17 and strict C99, and its headers as C++ (syntax only)."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        return None
    sources = sorted(p for p in out.glob(f"{arm}_*.c") if "casadi" not in p.name)
    headers = sorted(p for p in out.glob(f"{arm}_*.h") if "casadi" not in p.name)
    commands = [
        [cc, "-std=gnu17", "-fsyntax-only", f"-I{out}", *map(str, sources)],
        [cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", f"-I{out}"]
        + list(map(str, sources)),
    ]
    cxx = shutil.which("g++")
    if cxx is not None:
        for header in headers:
            commands.append(
                [cxx, "-x", "c++", "-std=c++17", "-fsyntax-only", f"-I{out}", str(header)]
            )
    for command in commands:
        result = subprocess.run(command, capture_output=True, text=True, check=False, timeout=120)
        if result.returncode != 0:
            return f"{' '.join(command[:3])}: {result.stderr.strip()[:400]}"
    return None


def limit_memory(megabytes: int) -> None:
    """Bound this process's address space (for the forked workers of the long run)."""
    size = megabytes * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (size, size))


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
