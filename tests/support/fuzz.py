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
)


@dataclass
class Case:
    """One input: the file's text, its suffix, extra command-line flags and the class."""

    kind: str
    text: str
    suffix: str = ".yaml"
    flags: list[str] = field(default_factory=list)
    note: str = ""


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

    path = folder / f"input{case.suffix}"
    path.write_bytes(case.text.encode("utf-8", errors="surrogatepass"))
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
    if outcome.status == "FAIL":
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
    problem = check_folder(folder / "out", compile_c=compile_c, evaluate=evaluate)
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
