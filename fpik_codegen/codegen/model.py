"""Symbolic kinematics of an arm, derived with sympy from an :class:`~fpik_codegen.spec.ArmSpec`.

The arm is a chain (:class:`~fpik_codegen.spec.arm.Joint`): frame 0 is the world-to-base
transform; frame i is frame i-1 times ``before_i * M_i(q_i) * after_i``, with ``M_i`` the motion
about or along joint i's unit axis; ``tool`` is frame n times the tool transform. Both readers
(DH tables of either convention, URDF) produce this chain, so nothing here knows where it came
from. All positions are in the world frame [m].

Position Jacobians are ``d position / d q``, built column by column with the screw formula. The
geometric Jacobian of the tool (6 x n) stacks linear velocity of the tool origin over angular
velocity, both in the world frame, as roboticstoolbox's ``jacob0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from fpik_codegen.spec.arm import TOOL_FRAME, ArmSpec, Joint, JointType, Point
from fpik_codegen.spec.transforms import (
    Matrix,
    apply,
    axis_rotation,
    axis_translation,
    compose,
    is_identity,
    multiply,
)


@dataclass(frozen=True)
class SymbolicModel:
    """Exact sympy expressions of the arm's kinematics, in file order."""

    spec: ArmSpec
    q: tuple[sympy.Symbol, ...]
    parameters: tuple[sympy.Symbol, ...]
    frames: tuple[Matrix, ...]  #: world transforms of frames 0..n (4 x 4)
    tool_pose: Matrix  #: world transform of the tool frame (4 x 4)
    positions: tuple[tuple[str, sympy.Matrix], ...]  #: point name -> 3 x 1
    jacobians: tuple[tuple[str, sympy.Matrix], ...]  #: point name -> 3 x n
    geometric_jacobian: sympy.Matrix  #: 6 x n, tool origin, world frame


def motion(joint: Joint, q: sympy.Symbol) -> Matrix:
    """The joint's own motion M(q): about or along its axis by ``q + offset``."""
    amount = q + joint.offset
    if joint.type is JointType.REVOLUTE:
        return axis_rotation(joint.axis, amount)
    return axis_translation(joint.axis, amount)


def link_transform(joint: Joint, q: sympy.Symbol) -> Matrix:
    """Frame i-1 -> frame i: ``before * M(q) * after``, exact, without identity products."""
    return compose(joint.before, motion(joint, q), joint.after)


def build_model(spec: ArmSpec) -> SymbolicModel:
    """Derive frames, point positions, their Jacobians and the tool's geometric Jacobian."""
    q = tuple(sympy.Symbol(j.identifier) for j in spec.joints)
    params = tuple(sympy.Symbol(p.name) for p in spec.parameters)

    frames = [spec.base]
    links = []
    for joint, qi in zip(spec.joints, q, strict=True):
        link = link_transform(joint, qi)
        links.append(link)
        frames.append(multiply(frames[-1], link))
    tool_pose = multiply(frames[-1], spec.tool)

    positions = []
    jacobians = []
    for point in spec.points:
        p, jac = _point_kinematics(spec, point, links)
        positions.append((point.name, p))
        jacobians.append((point.name, jac))

    axes = [_world_axis(spec, i, frames) for i in range(len(q))]
    tool_jacobian = _position_jacobian(spec, tool_pose[:3, 3], axes)
    angular = sympy.zeros(3, len(q))
    for i, joint in enumerate(spec.joints):
        if joint.type is JointType.REVOLUTE:
            angular[:, i] = axes[i][0]
    geometric = tool_jacobian.col_join(angular)

    return SymbolicModel(
        spec=spec,
        q=q,
        parameters=params,
        frames=tuple(frames),
        tool_pose=tool_pose,
        positions=tuple(positions),
        jacobians=tuple(jacobians),
        geometric_jacobian=geometric,
    )


def axis_frame(joint: Joint, index: int) -> int:
    """The frame (0..n) in which joint ``index`` (0-based) has a fixed axis through its origin:
    frame ``index`` if ``before`` is the identity (standard DH), else frame ``index + 1``
    (modified DH, URDF: ``after`` is the identity)."""
    if joint.axis_frame_is_parent:
        return index
    if not is_identity(joint.after):
        raise ValueError(f"joint {joint.name!r}: before or after must be the identity")
    return index + 1


def _world_axis(
    spec: ArmSpec, index: int, frames: list[Matrix]
) -> tuple[sympy.Matrix, sympy.Matrix]:
    """World axis and origin of the frame joint ``index`` (0-based) moves about or along."""
    joint = spec.joints[index]
    frame = frames[axis_frame(joint, index)]
    axis = apply(frame, sympy.Matrix(joint.axis), translate=False)
    return axis, frame[:3, 3]


def _position_jacobian(
    spec: ArmSpec, p: sympy.Matrix, axes: list[tuple[sympy.Matrix, sympy.Matrix]]
) -> sympy.Matrix:
    """d p / d q by the screw formula: column i is z_i x (p - o_i) for a revolute joint and z_i
    for a prismatic one.

    This is the exact derivative of the symbolic position (tests check it against sympy's
    differentiation, finite differences and CasADi's AD); it needs about half the operations of
    differentiating the nested product, because it reuses the frames already computed.
    """
    jac = sympy.zeros(3, len(axes))
    for i, (z, o) in enumerate(axes):
        if spec.joints[i].type is JointType.REVOLUTE:
            jac[:, i] = z.cross(p - o)
        else:
            jac[:, i] = z
    return jac


def _point_kinematics(
    spec: ArmSpec, point: Point, links: list[Matrix]
) -> tuple[sympy.Matrix, sympy.Matrix]:
    """World position (3 x 1) and position Jacobian (3 x n) of ``point``, derived tip to base.

    ``v[k]`` is the point in frame k's coordinates, relative to frame k's origin:
    ``v[j-1] = A_j v[j]`` down to the world ``p = base v[0]``. This nested form keeps the factors a
    hand derivation has (``x = c1 (L2 c2 + L3 c23)`` for the paper arm), which CSE then shares.
    Column i of the Jacobian is the screw formula ``u_i x (p - o_i)`` evaluated in the frame in
    which the joint's axis ``u_i`` is fixed (:func:`axis_frame`), ``u_i x v[a]``, then rotated back
    to the world (``u_i`` for a prismatic joint); columns of joints after the point's frame are
    zero. Tests check it against finite differences, sympy's and CasADi's differentiation. For
    Panda's ``position_jacobian_tool`` this is 79 mul, 41 add after CSE, against 118 mul, 65 add
    for the world-frame screw formula.
    """
    n = spec.n_joints
    frame = n if point.frame == TOOL_FRAME else int(point.frame)
    v = sympy.Matrix(point.offset)
    if point.frame == TOOL_FRAME and not is_identity(spec.tool):
        v = apply(spec.tool, v)
    local = {frame: v}
    for j in range(frame, 0, -1):
        v = apply(links[j - 1], v)
        local[j - 1] = v
    jac = sympy.zeros(3, n)
    for i in range(frame):
        joint = spec.joints[i]
        about = axis_frame(joint, i)
        axis = sympy.Matrix(joint.axis)
        w = axis.cross(local[about]) if joint.type is JointType.REVOLUTE else axis
        for j in range(about, 0, -1):
            w = apply(links[j - 1], w, translate=False)
        jac[:, i] = apply(spec.base, w, translate=False)
    return apply(spec.base, v), jac
