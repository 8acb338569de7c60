"""Symbolic kinematics of an arm, derived with sympy from an :class:`~fpik_codegen.spec.ArmSpec`.

Frames: frame 0 is the world-to-base transform; frame i is frame i-1 times the DH transform of
joint i; ``tool`` is frame n times the tool transform. All positions are in the world frame [m].

* Standard (distal) DH: ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``; joint i moves about or
  along the z axis of frame i-1.
* Modified (proximal, Craig) DH: ``A_i = Rx(alpha_i) Tx(a_i) Rz(theta_i) Tz(d_i)``, row i holding
  Craig's ``alpha_{i-1}, a_{i-1}, theta_i, d_i``; joint i moves about or along the z axis of
  frame i.

Position Jacobians are ``d position / d q``, built column by column with the screw formula. The
geometric Jacobian of the tool (6 x n) stacks linear velocity of the tool origin over angular
velocity, both in the world frame, as roboticstoolbox's ``jacob0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from .spec import TOOL_FRAME, ArmSpec, Convention, JointType, Point, Transform


@dataclass(frozen=True)
class SymbolicModel:
    """Exact sympy expressions of the arm's kinematics, in file order."""

    spec: ArmSpec
    q: tuple[sympy.Symbol, ...]
    parameters: tuple[sympy.Symbol, ...]
    frames: tuple[sympy.Matrix, ...]  #: world transforms of frames 0..n (4 x 4)
    tool_pose: sympy.Matrix  #: world transform of the tool frame (4 x 4)
    positions: tuple[tuple[str, sympy.Matrix], ...]  #: point name -> 3 x 1
    jacobians: tuple[tuple[str, sympy.Matrix], ...]  #: point name -> 3 x n
    geometric_jacobian: sympy.Matrix  #: 6 x n, tool origin, world frame

    def position(self, point: str) -> sympy.Matrix:
        return dict(self.positions)[point]

    def jacobian(self, point: str) -> sympy.Matrix:
        return dict(self.jacobians)[point]


def rot_x(angle: sympy.Expr) -> sympy.Matrix:
    c, s = sympy.cos(angle), sympy.sin(angle)
    return sympy.Matrix([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def rot_y(angle: sympy.Expr) -> sympy.Matrix:
    c, s = sympy.cos(angle), sympy.sin(angle)
    return sympy.Matrix([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])


def rot_z(angle: sympy.Expr) -> sympy.Matrix:
    c, s = sympy.cos(angle), sympy.sin(angle)
    return sympy.Matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def translation(x: sympy.Expr, y: sympy.Expr, z: sympy.Expr) -> sympy.Matrix:
    return sympy.Matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def transform_matrix(t: Transform) -> sympy.Matrix:
    """Homogeneous matrix of ``t``: translate by xyz, rotate by Rz(yaw) Ry(pitch) Rx(roll)."""
    roll, pitch, yaw = t.rpy
    return translation(*t.xyz) * rot_z(yaw) * rot_y(pitch) * rot_x(roll)


def dh_matrix(
    convention: Convention, theta: sympy.Expr, d: sympy.Expr, a: sympy.Expr, alpha: sympy.Expr
) -> sympy.Matrix:
    """The DH link transform, written out entry by entry (fewer operations than the product)."""
    ct, st = sympy.cos(theta), sympy.sin(theta)
    ca, sa = sympy.cos(alpha), sympy.sin(alpha)
    if convention is Convention.STANDARD:
        return sympy.Matrix(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0, sa, ca, d],
                [0, 0, 0, 1],
            ]
        )
    return sympy.Matrix(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0, 0, 0, 1],
        ]
    )


def _matmul(left: sympy.Matrix, right: sympy.Matrix) -> sympy.Matrix:
    """Rigid-transform product without the trivial last row's arithmetic."""
    out = sympy.zeros(4, 4)
    for i in range(3):
        for j in range(4):
            total = sum((left[i, k] * right[k, j] for k in range(3)), sympy.Integer(0))
            if j == 3:
                total += left[i, 3]
            out[i, j] = total
    out[3, 3] = sympy.Integer(1)
    return out


def build_model(spec: ArmSpec) -> SymbolicModel:
    """Derive frames, point positions, their Jacobians and the tool's geometric Jacobian."""
    q = tuple(sympy.Symbol(j.name) for j in spec.joints)
    params = tuple(sympy.Symbol(p.name) for p in spec.parameters)

    frames = [transform_matrix(spec.base)]
    links = []
    for joint, qi in zip(spec.joints, q, strict=True):
        if joint.type is JointType.REVOLUTE:
            theta, d = qi + joint.offset, joint.d
        else:
            theta, d = joint.theta, qi + joint.offset
        link = dh_matrix(spec.convention, theta, d, joint.a, joint.alpha)
        links.append(link)
        frames.append(_matmul(frames[-1], link))
    tool_pose = (
        frames[-1] if spec.tool.is_identity else _matmul(frames[-1], transform_matrix(spec.tool))
    )

    axes = [_joint_axis(spec, i, frames) for i in range(len(q))]
    positions = []
    jacobians = []
    for point in spec.points:
        p, jac = _point_kinematics(spec, point, links)
        positions.append((point.name, p))
        jacobians.append((point.name, jac))

    tool_jacobian = _position_jacobian(spec, tool_pose[:3, 3], axes, spec.n_joints)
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


def _joint_axis(
    spec: ArmSpec, index: int, frames: list[sympy.Matrix]
) -> tuple[sympy.Matrix, sympy.Matrix]:
    """World z axis and origin of the frame joint ``index`` (0-based) moves about or along."""
    frame = frames[index] if spec.convention is Convention.STANDARD else frames[index + 1]
    return frame[:3, 2], frame[:3, 3]


def _position_jacobian(
    spec: ArmSpec,
    p: sympy.Matrix,
    axes: list[tuple[sympy.Matrix, sympy.Matrix]],
    moved_by: int,
) -> sympy.Matrix:
    """d p / d q by the screw formula: column i is z_i x (p - o_i) for a revolute joint and z_i
    for a prismatic one, zero for joints after the point's frame.

    This is the exact derivative of the symbolic position (tests check it against sympy's
    differentiation, finite differences and CasADi's AD); it needs about half the operations of
    differentiating the nested product, because it reuses the frames already computed.
    """
    jac = sympy.zeros(3, len(axes))
    for i, (z, o) in enumerate(axes[:moved_by]):
        if spec.joints[i].type is JointType.REVOLUTE:
            jac[:, i] = z.cross(p - o)
        else:
            jac[:, i] = z
    return jac


def _apply(t: sympy.Matrix, v: sympy.Matrix, translate: bool = True) -> sympy.Matrix:
    """``t`` (4 x 4) applied to the 3-vector ``v``: rotation, plus translation if ``translate``."""
    return sympy.Matrix(
        [
            sum((t[i, k] * v[k] for k in range(3)), sympy.Integer(0))
            + (t[i, 3] if translate else sympy.Integer(0))
            for i in range(3)
        ]
    )


def _point_kinematics(
    spec: ArmSpec, point: Point, links: list[sympy.Matrix]
) -> tuple[sympy.Matrix, sympy.Matrix]:
    """World position (3 x 1) and position Jacobian (3 x n) of ``point``, derived tip to base.

    ``v[k]`` is the point in frame k's coordinates, relative to frame k's origin:
    ``v[j-1] = A_j v[j]`` down to the world ``p = base v[0]``. This nested form keeps the factors a
    hand derivation has (``x = c1 (L2 c2 + L3 c23)`` for the paper arm), which CSE then shares.
    Column i of the Jacobian is the screw formula ``z_i x (p - o_i)`` evaluated in the frame the
    joint moves about, ``e_z x v[a] = (-v_y, v_x, 0)``, then rotated back to the world (``e_z``
    for a prismatic joint); columns of joints after the point's frame are zero. Tests check it
    against finite differences, sympy's and CasADi's differentiation. For Panda's
    ``position_jacobian_tool`` this is 79 mul, 41 add after CSE, against 118 mul, 65 add for the
    world-frame screw formula.
    """
    n = spec.n_joints
    frame = n if point.frame == TOOL_FRAME else int(point.frame)
    v = sympy.Matrix(point.offset)
    if point.frame == TOOL_FRAME and not spec.tool.is_identity:
        v = _apply(transform_matrix(spec.tool), v)
    local = {frame: v}
    for j in range(frame, 0, -1):
        v = _apply(links[j - 1], v)
        local[j - 1] = v
    base = transform_matrix(spec.base)
    jac = sympy.zeros(3, n)
    for i in range(frame):
        about = i if spec.convention is Convention.STANDARD else i + 1
        if spec.joints[i].type is JointType.REVOLUTE:
            w = sympy.Matrix([-local[about][1], local[about][0], 0])
        else:
            w = sympy.Matrix([0, 0, 1])
        for j in range(about, 0, -1):
            w = _apply(links[j - 1], w, translate=False)
        jac[:, i] = _apply(base, w, translate=False)
    return _apply(base, v), jac
