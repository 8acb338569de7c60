"""Read and validate an arm file (YAML) into an :class:`~fpik_codegen.spec.ArmSpec`.

This is the only module that reads arm files. YAML is read by :mod:`.yaml_reader` (safe tags only,
duplicate keys refused, size, nesting and alias expansion bounded before anything is built); names
are checked by :mod:`.names` (full-match shapes, reserved tables); every numeric field goes through
the whitelist parser of :mod:`.expr`, which also checks its value at the parameters' defaults.
Every problem raises :class:`~fpik_codegen.errors.SpecError` with the field path, e.g.
``joints[2].alhpa: unknown key (did you mean 'alpha'?)``, as one line (values from the file are
quoted with :func:`~fpik_codegen.errors.quote`, bounded and escaped).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import sympy

from fpik_codegen.catalogue import ARM_SOLVER_NAMES, SOLVER_FUNCTION_PARTS
from fpik_codegen.errors import SpecError, quote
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
from fpik_codegen.spec.expr import Scope, parse_value
from fpik_codegen.spec.fields import as_constant, as_enum, as_mapping, as_sequence, check_keys
from fpik_codegen.spec.names import (
    ARM_NAME,
    ARM_NAME_SHAPE,
    IDENTIFIER,
    IDENTIFIER_SHAPE,
    LOWER_IDENTIFIER,
    LOWER_IDENTIFIER_SHAPE,
    check_identifier,
    check_name,
)
from fpik_codegen.spec.solvers import parse_solvers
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
from fpik_codegen.spec.yaml_reader import MAX_CHARS, read_yaml

if TYPE_CHECKING:
    from fpik_codegen.spec.urdf import UrdfChain

ZERO3 = (sympy.Integer(0), sympy.Integer(0), sympy.Integer(0))

MAX_JOINTS = 32
#: Most parameters, task points (with the points pose tasks add) and solvers: every one costs
#: generation time (a solver about 0.1-0.5 s, a point its kinematics), so each is bounded, and
#: counted before anything is derived.
MAX_PARAMETERS = 64
MAX_POINTS = 64
MAX_SOLVERS = 16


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


def load_arm(path: str | Path) -> ArmSpec:
    """Read, parse and validate the arm file at ``path``; raise SpecError naming the problem."""
    path = Path(path)
    source = str(path)
    try:
        text = _read_text(path)
    except SpecError as exc:
        raise exc.with_source(source) from None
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


def _read_text(path: Path) -> str:
    """The text of the regular file ``path``, at most MAX_CHARS characters (never reads more
    than it may keep: ``/dev/zero`` or a FIFO is not an arm file)."""
    mode = os.stat(path).st_mode  # before opening: opening a FIFO would wait for a writer
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(path)
    if not stat.S_ISREG(mode):
        raise SpecError("", "not a regular file, expected an arm file (YAML)")
    with open(path, "rb") as handle:
        raw = handle.read(4 * MAX_CHARS + 1)
    if len(raw) > 4 * MAX_CHARS:
        raise SpecError("", f"larger than {4 * MAX_CHARS >> 20} MiB, not an arm file")
    return raw.decode("utf-8")


def parse_arm_text(text: str, directory: Path | None = None) -> ArmSpec:
    """Parse YAML text of an arm file (``directory``: where a ``urdf.file`` is looked up)."""
    if not text.strip():
        raise SpecError("", "empty file, expected an arm description (YAML mapping)")
    return parse_arm(read_yaml(text), directory)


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
    top = as_mapping(data, "", "the arm description")
    if chain is not None or "urdf" in top:
        check_keys(top, "", TOP_KEYS, required=("name",) if chain else ("name", "urdf"))
        for key in ("convention", "joints"):
            if key in top:
                raise SpecError(key, "not allowed together with urdf: the URDF gives the chain")
    else:
        check_keys(top, "", TOP_KEYS, required=("name", "convention", "joints"))

    name = check_name(top["name"], "name", ARM_NAME, ARM_NAME_SHAPE)
    _check_counts(top)
    if chain is None and "urdf" in top:
        from fpik_codegen.spec.urdf import section_chain  # noqa: PLC0415 - urdf builds on this

        chain = section_chain(top["urdf"], directory)
    if chain is None:
        convention = as_enum(top["convention"], "convention", Convention)
        source = f"dh {convention.value}"
    else:
        source = "urdf"
    parameters = _parameters(top.get("parameters"))
    symbols = Scope({p.name: p.default for p in parameters})  # values are checked at defaults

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
    solvers, points = parse_solvers(top.get("solvers"), points, joints, frames)
    if len(points) > MAX_POINTS:
        raise SpecError(
            "solvers",
            f"at most {MAX_POINTS} task points are supported, got {len(points)} with the points "
            "the pose tasks add (3 each)",
        )
    produced = _check_generated_names(points, solvers)
    _check_generated_symbols(name, produced, parameters, joints)
    return ArmSpec(name, source, parameters, base, joints, tool, points, solvers, frames)


def _check_counts(top: Mapping[str, Any]) -> None:
    """Refuse more parameters, points or solvers than supported, before any is read."""
    for key, most, what in (
        ("parameters", MAX_PARAMETERS, "parameters"),
        ("points", MAX_POINTS, "task points"),
        ("solvers", MAX_SOLVERS, "solvers"),
    ):
        value = top.get(key)
        if isinstance(value, (Mapping, list)) and len(value) > most:
            raise SpecError(key, f"at most {most} {what} are supported, got {len(value)}")


def _check_generated_names(points: Sequence[Point], solvers: Sequence[SolverSpec]) -> set[str]:
    """Two points (or a point and a solver) must not produce the same generated name, e.g.
    points ``x`` and ``jacobian_x`` both give ``position_jacobian_x``. Returns the names (each
    becomes the C symbol ``<arm>_<name>``)."""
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
    return set(taken)


def _check_generated_symbols(
    arm: str, produced: Iterable[str], parameters: Sequence[Parameter], joints: Sequence[Joint]
) -> None:
    """A joint or parameter name becomes a C identifier next to the generated symbols
    ``<arm>_<name>`` (functions, ``<arm>_real``, ``<arm>_params``, the solvers' ``<arm>_<s>_*``
    and ``<arm>_fp_*``) and macros ``<ARM>_*`` (``<ARM>_N_JOINTS``, ``<ARM>_PARAMS_DEFAULT``):
    refuse one that equals or may equal such a symbol."""
    symbols = {f"{arm}_{name}" for name in produced}
    prefixes = (f"{arm.upper()}_", f"{arm}_fp_")
    named = [(f"parameters.{p.name}", p.name) for p in parameters]
    named += [(f"joints[{i}].name", j.identifier) for i, j in enumerate(joints)]
    for path, identifier in named:
        if identifier in symbols or identifier.startswith(prefixes):
            raise SpecError(
                path,
                f"name {quote(identifier)} collides with the generated C symbols and macros of "
                f"arm {arm!r} ({arm}_real, {arm.upper()}_N_JOINTS, {arm}_<function>, ...)",
            )


# -- helpers ---------------------------------------------------------------------------------------


def _parameters(value: object) -> tuple[Parameter, ...]:
    if value is None:
        return ()
    data = as_mapping(value, "parameters", "parameters")
    result = []
    for key, raw in data.items():
        path = f"parameters.{key}"
        name = check_identifier(key, path, IDENTIFIER, IDENTIFIER_SHAPE)
        result.append(Parameter(name, as_constant(raw, path)))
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
    rows = as_sequence(value, "joints", "joints")
    if not rows:
        raise SpecError("joints", "at least one joint is required")
    if len(rows) > MAX_JOINTS:
        raise SpecError("joints", f"at most {MAX_JOINTS} joints are supported, got {len(rows)}")
    joints = []
    seen: dict[str, int] = {}
    for index, raw in enumerate(rows):
        path = f"joints[{index}]"
        row = as_mapping(raw, path, "a joint")
        check_keys(row, path, JOINT_KEYS)
        name = check_identifier(
            row.get("name", f"q{index + 1}"), f"{path}.name", IDENTIFIER, IDENTIFIER_SHAPE
        )
        if name in seen:
            raise SpecError(
                f"{path}.name", f"duplicate joint name {name!r} (also joints[{seen[name]}])"
            )
        seen[name] = index
        joint_type = as_enum(row.get("type", "revolute"), f"{path}.type", JointType)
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
    pair = as_sequence(value, path, "[lower, upper]")
    if len(pair) != 2:
        raise SpecError(path, f"expected [lower, upper], got {len(pair)} values")
    lower = as_constant(pair[0], f"{path}[0]")
    upper = as_constant(pair[1], f"{path}[1]")
    if not lower < upper:
        raise SpecError(path, f"lower limit {lower:g} must be below upper limit {upper:g}")
    return (lower, upper)


def _vector3(
    value: object, path: str, symbols: Mapping[str, sympy.Symbol]
) -> tuple[sympy.Expr, sympy.Expr, sympy.Expr]:
    items = as_sequence(value, path, "[x, y, z]")
    if len(items) != 3:
        raise SpecError(path, f"expected 3 values, got {len(items)}")
    x, y, z = (parse_value(v, f"{path}[{i}]", symbols) for i, v in enumerate(items))
    return (x, y, z)


def _transform(value: object, path: str, symbols: Mapping[str, sympy.Symbol]) -> Matrix:
    if value is None:
        return IDENTITY
    data = as_mapping(value, path, "a transform {xyz: [x, y, z], rpy: [roll, pitch, yaw]}")
    check_keys(data, path, TRANSFORM_KEYS)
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
    data = as_mapping(value, "points", "task points")
    points = []
    for key, raw in data.items():
        path = f"points.{key}"
        name = check_identifier(key, path, LOWER_IDENTIFIER, LOWER_IDENTIFIER_SHAPE)
        row = as_mapping(raw, path, "a point {frame: ..., offset: [x, y, z]}")
        check_keys(row, path, POINT_KEYS, required=("frame",))
        frame = row["frame"]
        if chain is not None and isinstance(frame, str) and frame != TOOL_FRAME:  # a URDF link
            offset = _vector3(row["offset"], f"{path}.offset", symbols) if "offset" in row else zero
            points.append(chain.point(name, frame, offset, f"{path}.frame"))
            continue
        valid = f"0..{n_joints} or 'tool'"
        if isinstance(frame, bool) or not (isinstance(frame, int) or frame == TOOL_FRAME):
            raise SpecError(f"{path}.frame", f"expected a frame {valid}, got {quote(frame)}")
        if isinstance(frame, int) and not 0 <= frame <= n_joints:
            raise SpecError(f"{path}.frame", f"frame {frame} does not exist (frames: {valid})")
        offset = _vector3(row["offset"], f"{path}.offset", symbols) if "offset" in row else zero
        points.append(Point(name, frame, offset))
    if all(p.name != TOOL_FRAME for p in points):
        points.insert(0, Point(TOOL_FRAME, TOOL_FRAME, zero))
    return tuple(points)
