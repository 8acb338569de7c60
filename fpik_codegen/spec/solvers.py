"""The ``solvers:`` section of an arm file: tasks and settings of the generated fixed-point solvers.

Each entry names one task, either stacked points or a frame's pose::

    solvers:
      pose: {pose: tool, length: 0.3}          # origin + points at L along the frame's x, y axes
      tool: {points: [tool]}
      arm:  {points: [tool, wrist], weights: [1, 0.5]}

and optionally ``method`` (gauss_newton | fixed_point), ``iterations``, ``predictor`` (none |
linear) and ``limits`` (clamp | ignore; default clamp when the arm has a finite limit).

The method's own settings: ``fixed_point`` (eq. 1 of the paper) takes ``variant`` (transposed |
plain), ``A`` (< 0; default: the certified ``-2 / S``) and ``D`` (0.3), and defaults to 10
iterations per step and no predictor; ``gauss_newton`` takes ``damping`` (lambda_0 [m/rad], 0.01),
``max_step`` ([rad], 0.5), ``cg_steps`` (default: the number of joints) and ``limit_avoidance``
(0.01; acts where the task leaves a null space), and defaults to 1 iteration per step and the
linear predictor. A solver that names no method is ``gauss_newton``, unless it names a setting
that only eq. 1 has (``variant``, ``A``, ``D``) or ``iterations`` or ``predictor`` (the files
written before the Gauss-Newton method existed), which make it ``fixed_point``. A setting of the
other method is an error. A pose task adds its points to the arm's points
(``<solver>_origin`` unless a point already sits at the frame's origin, ``<solver>_x``,
``<solver>_y``), so every backend generates their kinematics like any other point's.

Validation uses the arm reader's field helpers (:mod:`.fields`); every problem is a SpecError
naming the field.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from enum import Enum
from typing import Any

import sympy

from fpik_codegen.errors import SpecError, type_name
from fpik_codegen.settings import (
    DEFAULT_ITERATIONS,
    DEFAULT_POSE_LENGTH,
    GN_DAMPING,
    GN_ITERATIONS,
    GN_LIMIT_AVOIDANCE,
    GN_MAX_STEP,
    PAPER_D,
    Limits,
    Method,
    Predictor,
    SolverVariant,
    Task,
)
from fpik_codegen.spec.arm import TOOL_FRAME, Joint, JointType, Point, SolverSpec
from fpik_codegen.spec.fields import (
    as_constant,
    as_enum,
    as_mapping,
    as_sequence,
    check_keys,
)
from fpik_codegen.spec.names import LOWER_IDENTIFIER, LOWER_IDENTIFIER_SHAPE, check_identifier

SOLVER_KEYS = (
    "points",
    "pose",
    "length",
    "method",
    "variant",
    "weights",
    "A",
    "D",
    "damping",
    "max_step",
    "cg_steps",
    "limit_avoidance",
    "iterations",
    "predictor",
    "limits",
)
MAX_ITERATIONS = 2**31 - 1
#: Settings that belong to one method only.
FIXED_POINT_KEYS = ("variant", "A", "D")
GAUSS_NEWTON_KEYS = ("damping", "max_step", "cg_steps", "limit_avoidance")
#: Keys that, without ``method``, make a solver ``fixed_point`` (files written for eq. 1).
LEGACY_KEYS = (*FIXED_POINT_KEYS, "iterations", "predictor")
MAX_CG_STEPS = 1000


class FileVariant(Enum):
    """The variants an arm file may name: eq. 1's (the baselines are Python-only)."""

    TRANSPOSED = SolverVariant.TRANSPOSED.value
    PLAIN = SolverVariant.PLAIN.value


def parse_solvers(
    value: object,
    points: Sequence[Point],
    joints: Sequence[Joint],
    frame_names: Sequence[str] = (),
) -> tuple[tuple[SolverSpec, ...], tuple[Point, ...]]:
    """The solvers of the section ``value`` and the arm's points extended by the pose tasks'.

    ``frame_names`` names frames 0..n (URDF links); a pose frame may be given by such a name.
    """
    all_points = list(points)
    if value is None:
        return (), tuple(all_points)
    data = as_mapping(value, "solvers", "solvers")
    limited = any(j.limits is not None for j in joints)
    solvers = []
    for key, raw in data.items():
        path = f"solvers.{key}"
        name = check_identifier(key, path, LOWER_IDENTIFIER, LOWER_IDENTIFIER_SHAPE)
        row = as_mapping(raw, path, "a solver {points: [...]} or {pose: FRAME, length: L}")
        check_keys(row, path, SOLVER_KEYS)
        if ("points" in row) == ("pose" in row):
            raise SpecError(path, "give exactly one task: points: [...] or pose: FRAME")
        if "pose" in row:
            task, length, names = _pose_task(row, path, name, all_points, len(joints), frame_names)
            frame = row["pose"]  # as written: tool, an index or a link name
        else:
            if "length" in row:
                raise SpecError(f"{path}.length", "length belongs to a pose task (pose: FRAME)")
            task, frame, length = Task.POINTS, None, None
            names = _point_names(row["points"], f"{path}.points", all_points)
        method = _method(row, path)
        variant = SolverVariant(
            as_enum(row.get("variant", "transposed"), f"{path}.variant", FileVariant).value
        )
        if variant is SolverVariant.PLAIN and 3 * len(names) != len(joints):
            raise SpecError(
                f"{path}.variant",
                f"the plain variant needs a square task (3 x {len(names)} point(s) = "
                f"{3 * len(names)} rows for {len(joints)} joints); use transposed",
            )
        a_value = _gain(row, path)
        newton = method is Method.GAUSS_NEWTON
        if a_value is None and variant is SolverVariant.TRANSPOSED and not newton:
            _check_bounded(joints, names, all_points, path)
        default_limits = Limits.CLAMP if limited else Limits.IGNORE
        default_iterations = GN_ITERATIONS if newton else DEFAULT_ITERATIONS
        default_predictor = Predictor.LINEAR if newton else Predictor.NONE
        solvers.append(
            SolverSpec(
                name=name,
                points=names,
                variant=variant,
                weights=_weights(row, path, len(names)),
                task=task,
                frame=frame,
                length=length,
                A=a_value,
                D=as_constant(row["D"], f"{path}.D") if "D" in row else PAPER_D,
                iterations=_iterations(row.get("iterations", default_iterations), path),
                predictor=as_enum(
                    row.get("predictor", default_predictor.value), f"{path}.predictor", Predictor
                ),
                limits=as_enum(row.get("limits", default_limits.value), f"{path}.limits", Limits),
                method=method,
                damping=_number(row, path, "damping", GN_DAMPING, 0.0, True),
                max_step=_number(row, path, "max_step", GN_MAX_STEP, 0.0, False),
                cg_steps=_cg_steps(row, path),
                limit_avoidance=_number(
                    row, path, "limit_avoidance", GN_LIMIT_AVOIDANCE, 0.0, True
                ),
            )
        )
    return tuple(solvers), tuple(all_points)


def _method(row: Mapping[str, Any], path: str) -> Method:
    """The solver's method: as written, else inferred (module docstring); a setting of the other
    method is an error naming it."""
    if "method" in row:
        method = as_enum(row["method"], f"{path}.method", Method)
    elif any(key in row for key in LEGACY_KEYS):
        method = Method.FIXED_POINT
    else:
        method = Method.GAUSS_NEWTON
    wrong = GAUSS_NEWTON_KEYS if method is Method.FIXED_POINT else FIXED_POINT_KEYS
    other = Method.GAUSS_NEWTON if method is Method.FIXED_POINT else Method.FIXED_POINT
    for key in wrong:
        if key in row:
            raise SpecError(
                f"{path}.{key}",
                f"{key} is a setting of method {other.value}, and this solver's method is "
                f"{method.value}; remove {key} or set method: {other.value}",
            )
    return method


def _number(
    row: Mapping[str, Any], path: str, key: str, default: float, least: float, inclusive: bool
) -> float:
    """A finite number setting, > least (or >= least when ``inclusive``)."""
    if key not in row:
        return default
    value = as_constant(row[key], f"{path}.{key}")
    if not (value >= least if inclusive else value > least):
        relation = ">=" if inclusive else ">"
        raise SpecError(f"{path}.{key}", f"{key} must be {relation} {least:g}, got {value:g}")
    return value


def _cg_steps(row: Mapping[str, Any], path: str) -> int | None:
    if "cg_steps" not in row:
        return None
    value = row["cg_steps"]
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_CG_STEPS:
        raise SpecError(
            f"{path}.cg_steps", f"expected an integer in 1..{MAX_CG_STEPS}, got {value!r}"
        )
    return value


def _point_names(value: object, path: str, points: Sequence[Point]) -> tuple[str, ...]:
    names = as_sequence(value, path, "point names")
    if not names:
        raise SpecError(path, "at least one point is required")
    known = [p.name for p in points]
    for i, point in enumerate(names):
        if point not in known:
            close = difflib.get_close_matches(str(point), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (points: {', '.join(known)})"
            raise SpecError(f"{path}[{i}]", f"unknown point {point!r}{hint}")
    if len(set(names)) != len(names):
        raise SpecError(path, "a point is listed twice")
    return tuple(str(n) for n in names)


def _resolve_frame(
    value: object, path: str, n_joints: int, frame_names: Sequence[str]
) -> int | str:
    """A frame as written (``tool``, 0..n, or a link name of ``frame_names``) -> tool or 0..n."""
    valid = f"0..{n_joints}, 'tool'" + (" or a link of the chain" if frame_names else "")
    if value == TOOL_FRAME:
        return TOOL_FRAME
    if isinstance(value, int) and not isinstance(value, bool):
        if not 0 <= value <= n_joints:
            raise SpecError(path, f"frame {value} does not exist (frames: {valid})")
        return value
    if isinstance(value, str) and value in frame_names and not value.isdigit():
        return list(frame_names).index(value)
    raise SpecError(path, f"expected a frame {valid}, got {value!r} ({type_name(value)})")


def _pose_task(
    row: Mapping[str, Any],
    path: str,
    name: str,
    points: list[Point],
    n_joints: int,
    frame_names: Sequence[str],
) -> tuple[Task, float, tuple[str, ...]]:
    """Resolve ``pose: FRAME, length: L`` and add its three points to ``points`` (in place)."""
    frame = _resolve_frame(row["pose"], f"{path}.pose", n_joints, frame_names)
    length = (
        as_constant(row["length"], f"{path}.length") if "length" in row else DEFAULT_POSE_LENGTH
    )
    if not length > 0.0:
        raise SpecError(f"{path}.length", f"length must be > 0 (metres), got {length:g}")
    zero, size = sympy.Integer(0), sympy.Float(length, 17)
    origin = next((p for p in points if p.frame == frame and all(v == 0 for v in p.offset)), None)
    wanted = [] if origin is not None else [Point(f"{name}_origin", frame, (zero, zero, zero))]
    wanted.append(Point(f"{name}_x", frame, (size, zero, zero)))
    wanted.append(Point(f"{name}_y", frame, (zero, size, zero)))
    taken = {p.name for p in points}
    for point in wanted:
        if point.name in taken:
            raise SpecError(
                f"{path}.pose",
                f"the pose task adds point {point.name!r}, which the arm already has; "
                "rename the point or the solver",
            )
    points.extend(wanted)
    names = (origin.name if origin is not None else wanted[0].name, *(p.name for p in wanted[-2:]))
    return Task.POSE, length, names


def _gain(row: Mapping[str, Any], path: str) -> float | None:
    if "A" not in row:
        return None
    a_value = as_constant(row["A"], f"{path}.A")
    if not a_value < 0.0:
        raise SpecError(
            f"{path}.A", f"A must be negative (eq. 1 contracts only for A < 0), got {a_value:g}"
        )
    return a_value


def _iterations(value: object, path: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(f"{path}.iterations", f"expected an integer >= 1, got {value!r}")
    if not 1 <= value <= MAX_ITERATIONS:
        raise SpecError(
            f"{path}.iterations", f"expected an integer in 1..{MAX_ITERATIONS}, got {value}"
        )
    return value


def _weights(row: Mapping[str, Any], path: str, count: int) -> tuple[float, ...] | None:
    if "weights" not in row:
        return None
    raw = as_sequence(row["weights"], f"{path}.weights", "weights")
    if len(raw) != count:
        raise SpecError(
            f"{path}.weights", f"expected one weight per point ({count}), got {len(raw)}"
        )
    weights = tuple(as_constant(w, f"{path}.weights[{i}]") for i, w in enumerate(raw))
    for i, w in enumerate(weights):
        if not w > 0:
            raise SpecError(f"{path}.weights[{i}]", f"weight must be positive, got {w:g}")
    return weights


def _check_bounded(
    joints: Sequence[Joint], names: Sequence[str], points: Sequence[Point], path: str
) -> None:
    """The certified gain needs a bounded box: no unlimited prismatic joint that moves the task."""
    n = len(joints)
    frames = [next(p.frame for p in points if p.name == name) for name in names]
    reach = max(n if f == TOOL_FRAME else int(f) for f in frames)
    for joint in joints[:reach]:
        if joint.type is JointType.PRISMATIC and joint.limits is None:
            raise SpecError(
                f"{path}.A",
                f"joint {joint.name!r} is prismatic without limits, so sigma_max(J)^2 has no bound "
                "over the joint box and the default A cannot be certified; give the joint "
                "limits or set A",
            )
