"""Read and validate an arm file (YAML) into an :class:`~fpik_codegen.spec.ArmSpec`.

This is the only module that reads arm files. YAML is read with a safe loader (no tags that build
Python objects) that also rejects duplicate keys; every numeric field goes through the whitelist
parser of :mod:`.expr`. Every problem raises :class:`~fpik_codegen.errors.SpecError` with the
field path, e.g. ``joints[2].alhpa: unknown key (did you mean 'alpha'?)``.
"""

from __future__ import annotations

import difflib
import keyword
import math
import re
from collections.abc import Mapping, Sequence
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import sympy
import yaml

from fpik_codegen.catalogue import ARM_SOLVER_NAMES, SOLVER_FUNCTION_PARTS
from fpik_codegen.errors import SpecError
from fpik_codegen.spec.arm import (
    TOOL_FRAME,
    ArmSpec,
    Convention,
    Joint,
    JointType,
    Parameter,
    Point,
    SolverSpec,
)
from fpik_codegen.spec.expr import parse_value
from fpik_codegen.spec.transforms import (
    IDENTITY,
    Matrix,
    compose,
    multiply,
    rot_x,
    rot_z,
    translation,
    xyz_rpy,
)

if TYPE_CHECKING:
    from fpik_codegen.spec.urdf import UrdfChain

ZERO3 = (sympy.Integer(0), sympy.Integer(0), sympy.Integer(0))

ARM_NAME = re.compile(r"^[a-z][a-z0-9_]{0,63}$")
IDENTIFIER = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,63}$")
LOWER_IDENTIFIER = re.compile(r"^[a-z][a-z0-9_]{0,63}$")
#: Names the generated Python and C code uses itself (CSE temporaries are x0, x1, ...).
RESERVED_NAMES = frozenset(
    {"np", "q", "p", "pos", "jac", "out", "T", "J", "count", "i", "j", "k", "params", "shape"}
    | {"batch", "pi", "math", "self", "real", "size_t", "ptrdiff_t", "wchar_t", "NULL"}
    | {"NAN", "INFINITY", "HUGE_VAL", "HUGE_VALF", "HUGE_VALL", "errno", "EDOM", "ERANGE"}
    | {"EILSEQ", "offsetof", "isfinite", "isnan", "isinf", "isnormal", "fpclassify", "signbit"}
    | {"math_errhandling", "MATH_ERRNO", "MATH_ERREXCEPT", "assert"}
)
#: <math.h> functions: a local of that name shadows them (and -Wshadow -Werror rejects it).
_MATH_FUNCTIONS = (
    "acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 frexp "
    "ilogb ldexp log log10 log1p log2 logb modf scalbn scalbln cbrt fabs hypot pow sqrt erf "
    "erfc lgamma tgamma ceil floor nearbyint rint lrint llrint round lround llround trunc fmod "
    "remainder remquo copysign nan nextafter nexttoward fdim fmax fmin fma isgreater "
    "isgreaterequal isless islessequal islessgreater isunordered"
).split()
C_LIBRARY_NAMES = frozenset(name + suffix for name in _MATH_FUNCTIONS for suffix in ("", "f", "l"))
C_MACRO_PREFIX = re.compile(r"^(M_|FP_|E[A-Z0-9])")
TEMPORARY = re.compile(r"^x[0-9]+$")
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if "
    "inline int long register restrict return short signed sizeof static struct switch typedef "
    "union unsigned void volatile while _Bool _Complex _Imaginary".split()
)
MAX_JOINTS = 32


TOP_KEYS = (
    "name",
    "convention",
    "parameters",
    "base",
    "joints",
    "tool",
    "points",
    "solvers",
    "urdf",  # the chain from a URDF instead of convention/joints (see .urdf)
)
JOINT_KEYS = ("name", "type", "theta", "d", "a", "alpha", "offset", "limits")
TRANSFORM_KEYS = ("xyz", "rpy")
POINT_KEYS = ("frame", "offset")


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe loader that refuses duplicate mapping keys instead of keeping the last one."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> Any:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            duplicate = key in seen
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "mapping key must be a plain value", key_node.start_mark
            ) from None
        if duplicate:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
    _construct_mapping,
)


def load_arm(path: str | Path) -> ArmSpec:
    """Read, parse and validate the arm file at ``path``; raise SpecError naming the problem."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError("", "file not found", source) from None
    except IsADirectoryError:
        raise SpecError("", "is a directory, expected an arm file (YAML)", source) from None
    except UnicodeDecodeError:
        raise SpecError("", "not a UTF-8 text file", source) from None
    except OSError as exc:
        raise SpecError("", f"cannot read file ({exc.strerror})", source) from None
    try:
        return parse_arm_text(text, path.parent)
    except SpecError as exc:
        raise exc.with_source(source) from None


def parse_arm_text(text: str, directory: Path | None = None) -> ArmSpec:
    """Parse YAML text of an arm file (``directory``: where a ``urdf.file`` is looked up)."""
    if not text.strip():
        raise SpecError("", "empty file, expected an arm description (YAML mapping)")
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = exc.problem or exc.context or "invalid YAML"
        raise SpecError("", f"not valid YAML{where}: {problem}") from None
    except yaml.YAMLError as exc:
        raise SpecError("", f"not valid YAML: {exc}") from None
    return parse_arm(data, directory)


def parse_arm(
    data: object, directory: Path | None = None, chain: UrdfChain | None = None
) -> ArmSpec:
    """Validate a decoded arm description (nested dicts/lists) into an ArmSpec.

    The chain is a DH table (``convention``, ``joints``) or a URDF (``urdf: {file, base, tip}``,
    the file relative to ``directory``); ``chain`` is a URDF chain already read, for
    ``fpik-gen ROBOT.urdf`` (:func:`fpik_codegen.spec.urdf.load_urdf`).
    """
    if data is None:
        raise SpecError("", "empty file, expected an arm description (YAML mapping)")
    top = _mapping(data, "", "the arm description")
    if chain is not None or "urdf" in top:
        _check_keys(top, "", TOP_KEYS, required=("name",) if chain else ("name", "urdf"))
        for key in ("convention", "joints"):
            if key in top:
                raise SpecError(key, "not allowed together with urdf: the URDF gives the chain")
    else:
        _check_keys(top, "", TOP_KEYS, required=("name", "convention", "joints"))

    name = _name(top["name"], "name", ARM_NAME, "[a-z][a-z0-9_]*")
    if chain is None and "urdf" in top:
        from fpik_codegen.spec.urdf import section_chain  # noqa: PLC0415 - urdf builds on this

        chain = section_chain(top["urdf"], directory)
    if chain is None:
        convention = _enum(top["convention"], "convention", Convention)
        source = f"dh {convention.value}"
    else:
        source = "urdf"
    parameters = _parameters(top.get("parameters"))
    symbols = {p.name: sympy.Symbol(p.name) for p in parameters}

    joints = chain.joints if chain else _joints(top["joints"], symbols, convention)
    joint_names = {j.identifier for j in joints}
    for index, parameter in enumerate(parameters):
        if parameter.name in joint_names:
            raise SpecError(
                f"parameters.{parameter.name}",
                f"parameter has the same name as joint {parameter.name!r} (parameter #{index + 1})",
            )

    base = _transform(top.get("base"), "base", symbols)
    tool = _transform(top.get("tool"), "tool", symbols)
    if chain:  # tip link -> tool, after the fixed joints that end the chain
        tool = multiply(chain.tip_transform, tool)
    points = _points(top.get("points"), len(joints), symbols, chain)
    frames = chain.frame_names if chain else tuple(str(i) for i in range(len(joints) + 1))
    # the solvers section reuses this module's helpers, so it is imported here, not at the top
    from fpik_codegen.spec.solvers import parse_solvers  # noqa: PLC0415

    solvers, points = parse_solvers(top.get("solvers"), points, joints, frames)
    _check_generated_names(points, solvers)
    return ArmSpec(name, source, parameters, base, joints, tool, points, solvers, frames)


def _check_generated_names(points: Sequence[Point], solvers: Sequence[SolverSpec]) -> None:
    """Two points (or a point and a solver) must not produce the same generated name, e.g.
    points ``x`` and ``jacobian_x`` both give ``position_jacobian_x``."""
    fixed = ["pose", "geometric_jacobian", "params", "params_default", "real", *ARM_SOLVER_NAMES]
    taken = dict.fromkeys(fixed, "a name of the generated code")
    produced: list[tuple[str, str]] = []
    for point in points:
        for kind in ("position", "jacobian", "position_jacobian"):
            for suffix in ("", "_batch"):
                produced.append((f"{kind}_{point.name}{suffix}", f"points.{point.name}"))
    for solver in solvers:
        for part in SOLVER_FUNCTION_PARTS:
            produced.append((f"{solver.name}_{part}", f"solvers.{solver.name}"))
    for name, owner in produced:
        other = taken.get(name)
        if other is not None and other != owner:
            raise SpecError(
                owner,
                f"generated function name '{name}' collides with {other}; rename one of them",
            )
        taken[name] = owner


# -- helpers ---------------------------------------------------------------------------------------


def _type_name(value: object) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return type(value).__name__


def _mapping(value: object, path: str, what: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise SpecError(path, f"expected {what} as a mapping, got {_type_name(value)}")
    for key in value:
        if not isinstance(key, str):
            raise SpecError(path, f"keys must be strings, got {key!r}")
    return value


def _sequence(value: object, path: str, what: str) -> Sequence[Any]:
    if not isinstance(value, list):
        raise SpecError(path, f"expected {what} as a list, got {_type_name(value)}")
    return value


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _check_keys(
    data: Mapping[str, Any], path: str, allowed: Sequence[str], required: Sequence[str] = ()
) -> None:
    for key in data:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = (
                f" (did you mean {close[0]!r}?)" if close else f" (allowed: {', '.join(allowed)})"
            )
            raise SpecError(_join(path, key), f"unknown key{hint}")
    for key in required:
        if key not in data:
            raise SpecError(_join(path, key), "missing required key")


def _name(value: object, path: str, pattern: re.Pattern[str], shape: str) -> str:
    if not isinstance(value, str):
        raise SpecError(path, f"expected a name matching {shape}, got {_type_name(value)}")
    if not pattern.match(value):
        raise SpecError(path, f"invalid name {value!r}: must match {shape} (at most 64 characters)")
    return value


def _identifier(value: object, path: str, pattern: re.Pattern[str], shape: str) -> str:
    name = _name(value, path, pattern, shape)
    if keyword.iskeyword(name) or name in C_KEYWORDS:
        raise SpecError(path, f"name {name!r} is a Python or C keyword")
    if name in RESERVED_NAMES or TEMPORARY.match(name):
        raise SpecError(path, f"name {name!r} is reserved by the generated code")
    if name in C_LIBRARY_NAMES or C_MACRO_PREFIX.match(name):
        raise SpecError(path, f"name {name!r} is reserved by the C library (<math.h>, <stddef.h>)")
    return name


def _enum(value: object, path: str, enum: type[Enum]) -> Any:
    choices = [member.value for member in enum]
    if not isinstance(value, str) or value not in choices:
        close = difflib.get_close_matches(str(value), choices, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SpecError(path, f"expected one of {', '.join(choices)}, got {value!r}{hint}")
    return enum(value)


def _constant(value: object, path: str) -> float:
    """A number or expression without parameters, as a finite float."""
    expr = parse_value(value, path)
    number = float(expr)
    if not math.isfinite(number):
        raise SpecError(path, f"value must be finite, got {value!r}")
    return number


def _parameters(value: object) -> tuple[Parameter, ...]:
    if value is None:
        return ()
    data = _mapping(value, "parameters", "parameters")
    result = []
    for key, raw in data.items():
        path = f"parameters.{key}"
        name = _identifier(key, path, IDENTIFIER, "[A-Za-z][A-Za-z0-9_]*")
        result.append(Parameter(name, _constant(raw, path)))
    return tuple(result)


Z_AXIS = (sympy.Integer(0), sympy.Integer(0), sympy.Integer(1))


def dh_transforms(
    convention: Convention,
    joint_type: JointType,
    theta: sympy.Expr,
    d: sympy.Expr,
    a: sympy.Expr,
    alpha: sympy.Expr,
) -> tuple[Matrix, Matrix]:
    """A DH row as the chain model's (before, after) around the joint's motion along/about z.

    Standard: ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``, the motion first (before = I). Modified:
    ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``, the motion last (after = I). The variable of the row
    (theta of a revolute joint, d of a prismatic one) is 0 here; Rz and Tz commute, so the
    remaining constant of the same axis moves to the other side of the motion.
    """
    if convention is Convention.STANDARD:
        if joint_type is JointType.REVOLUTE:
            return IDENTITY, compose(translation(a, 0, d), rot_x(alpha))
        return IDENTITY, compose(rot_z(theta), translation(a, 0, 0), rot_x(alpha))
    if joint_type is JointType.REVOLUTE:
        return compose(rot_x(alpha), translation(a, 0, d)), IDENTITY
    return compose(rot_x(alpha), translation(a, 0, 0), rot_z(theta)), IDENTITY


def _joints(
    value: object, symbols: Mapping[str, sympy.Symbol], convention: Convention
) -> tuple[Joint, ...]:
    rows = _sequence(value, "joints", "joints")
    if not rows:
        raise SpecError("joints", "at least one joint is required")
    if len(rows) > MAX_JOINTS:
        raise SpecError("joints", f"at most {MAX_JOINTS} joints are supported, got {len(rows)}")
    joints = []
    seen: dict[str, int] = {}
    for index, raw in enumerate(rows):
        path = f"joints[{index}]"
        row = _mapping(raw, path, "a joint")
        _check_keys(row, path, JOINT_KEYS)
        name = _identifier(
            row.get("name", f"q{index + 1}"), f"{path}.name", IDENTIFIER, "[A-Za-z][A-Za-z0-9_]*"
        )
        if name in seen:
            raise SpecError(
                f"{path}.name", f"duplicate joint name {name!r} (also joints[{seen[name]}])"
            )
        seen[name] = index
        joint_type = _enum(row.get("type", "revolute"), f"{path}.type", JointType)
        if joint_type is JointType.REVOLUTE and "theta" in row:
            raise SpecError(
                f"{path}.theta",
                "a revolute joint's theta is its variable: use offset for a constant angle",
            )
        if joint_type is JointType.PRISMATIC and "d" in row:
            raise SpecError(
                f"{path}.d",
                "a prismatic joint's d is its variable: use offset for a constant length",
            )

        def field(key: str, _path: str = path, _row: Mapping[str, Any] = row) -> sympy.Expr:
            return parse_value(_row.get(key, 0), f"{_path}.{key}", symbols)

        before, after = dh_transforms(
            convention, joint_type, field("theta"), field("d"), field("a"), field("alpha")
        )
        joints.append(
            Joint(
                name=name,
                identifier=name,
                type=joint_type,
                axis=Z_AXIS,
                before=before,
                after=after,
                offset=field("offset"),
                limits=_limits(row.get("limits"), f"{path}.limits"),
            )
        )
    return tuple(joints)


def _limits(value: object, path: str) -> tuple[float, float] | None:
    if value is None:
        return None
    pair = _sequence(value, path, "[lower, upper]")
    if len(pair) != 2:
        raise SpecError(path, f"expected [lower, upper], got {len(pair)} values")
    lower = _constant(pair[0], f"{path}[0]")
    upper = _constant(pair[1], f"{path}[1]")
    if not lower < upper:
        raise SpecError(path, f"lower limit {lower:g} must be below upper limit {upper:g}")
    return (lower, upper)


def _vector3(
    value: object, path: str, symbols: Mapping[str, sympy.Symbol]
) -> tuple[sympy.Expr, sympy.Expr, sympy.Expr]:
    items = _sequence(value, path, "[x, y, z]")
    if len(items) != 3:
        raise SpecError(path, f"expected 3 values, got {len(items)}")
    x, y, z = (parse_value(v, f"{path}[{i}]", symbols) for i, v in enumerate(items))
    return (x, y, z)


def _transform(value: object, path: str, symbols: Mapping[str, sympy.Symbol]) -> Matrix:
    if value is None:
        return IDENTITY
    data = _mapping(value, path, "a transform {xyz: [x, y, z], rpy: [roll, pitch, yaw]}")
    _check_keys(data, path, TRANSFORM_KEYS)
    xyz = _vector3(data["xyz"], f"{path}.xyz", symbols) if "xyz" in data else ZERO3
    rpy = _vector3(data["rpy"], f"{path}.rpy", symbols) if "rpy" in data else ZERO3
    return xyz_rpy(xyz, rpy)


def _points(
    value: object,
    n_joints: int,
    symbols: Mapping[str, sympy.Symbol],
    chain: UrdfChain | None = None,
) -> tuple[Point, ...]:
    zero = ZERO3
    if value is None:
        return (Point(TOOL_FRAME, TOOL_FRAME, zero),)
    data = _mapping(value, "points", "task points")
    points = []
    for key, raw in data.items():
        path = f"points.{key}"
        name = _identifier(key, path, LOWER_IDENTIFIER, "[a-z][a-z0-9_]*")
        row = _mapping(raw, path, "a point {frame: ..., offset: [x, y, z]}")
        _check_keys(row, path, POINT_KEYS, required=("frame",))
        frame = row["frame"]
        if chain is not None and isinstance(frame, str) and frame != TOOL_FRAME:  # a URDF link
            offset = _vector3(row["offset"], f"{path}.offset", symbols) if "offset" in row else zero
            points.append(chain.point(name, frame, offset, f"{path}.frame"))
            continue
        valid = f"0..{n_joints} or 'tool'"
        if isinstance(frame, bool) or not (isinstance(frame, int) or frame == TOOL_FRAME):
            raise SpecError(f"{path}.frame", f"expected a frame {valid}, got {frame!r}")
        if isinstance(frame, int) and not 0 <= frame <= n_joints:
            raise SpecError(f"{path}.frame", f"frame {frame} does not exist (frames: {valid})")
        offset = _vector3(row["offset"], f"{path}.offset", symbols) if "offset" in row else zero
        points.append(Point(name, frame, offset))
    if all(p.name != TOOL_FRAME for p in points):
        points.insert(0, Point(TOOL_FRAME, TOOL_FRAME, zero))
    return tuple(points)
