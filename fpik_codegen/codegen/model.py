"""Symbolic kinematics of an arm, derived with sympy from an :class:`~fpik_codegen.spec.ArmSpec`.

The arm is a chain (:class:`~fpik_codegen.spec.arm.Joint`): frame 0 is the world-to-base
transform; frame i is frame i-1 times ``before_i * M_i(q_i) * after_i``, with ``M_i`` the motion
about or along joint i's unit axis; ``tool`` is frame n times the tool transform. Both readers
(DH tables of either convention, URDF) produce this chain, so nothing here knows where it came
from. All positions are in the world frame [m].

The chain is first cut into :class:`Block` s: a prismatic joint, or a run of consecutive revolute
joints whose axes are parallel (the paper arm's joints 2-3, UR5's 2-3-4). Within a run every frame
is a rotation about the one axis by a *summed* angle (``q2 + q3``) followed by a constant, so the
expressions hold ``cos(q2 + q3)`` where a product of the link transforms would hold
``c2 c3 - s2 s3``: the same number of sin/cos, and the products a hand derivation saves.

Position Jacobians are ``d position / d q``, built column by column with the screw formula. The
geometric Jacobian of the tool (6 x n) stacks linear velocity of the tool origin over angular
velocity, both in the world frame, as roboticstoolbox's ``jacob0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from fpik_codegen.spec.arm import TOOL_FRAME, ArmSpec, JointType, Point
from fpik_codegen.spec.transforms import (
    IDENTITY,
    Matrix,
    apply,
    axis_rotation,
    compose,
    is_identity,
    multiply,
    translation,
)

#: Up to this many blocks below a point, its Jacobian columns are rotated to the world through
#: the blocks one by one (tip to base, cheapest for the example arms); beyond it, through the
#: world rotations of the blocks, multiplied base to tip once (``n`` products instead of
#: ``n^2 / 2``: a 20-joint chain's tool Jacobian drops from 1046 to 577 multiplications).
NESTED_BLOCKS = 8


@dataclass(frozen=True)
class Member:
    """One joint of a :class:`Block`: the transform from the block's entry frame to the frame
    right after this joint's motion is ``R(axis, angle) * turn`` plus the offsets of the members
    before it (revolute), or ``translation(axis * angle) * turn`` (prismatic, a block of one)."""

    joint: int  #: 0-based index into the arm's joints
    sign: int  #: the joint turns about ``sign * axis`` (+1 for the first member)
    angle: sympy.Expr  #: signed sum of ``q + offset`` of the block's members up to this one
    turn: Matrix  #: constant rotation (4 x 4, no translation)


@dataclass(frozen=True)
class Block:
    """Consecutive joints whose motions combine about or along one ``axis`` of the block's entry
    frame: one prismatic joint, or a run of revolute joints with parallel axes."""

    kind: JointType
    axis: sympy.Matrix  #: unit 3-vector in the entry frame
    entry: Matrix  #: constant transform: entry frame -> the previous block's exit (or the world)
    members: tuple[Member, ...]


@dataclass(frozen=True)
class SymbolicModel:
    """Exact sympy expressions of the arm's kinematics, in file order."""

    spec: ArmSpec
    q: tuple[sympy.Symbol, ...]
    parameters: tuple[sympy.Symbol, ...]
    blocks: tuple[Block, ...]
    tool_pose: Matrix  #: world transform of the tool frame (4 x 4), translation tip to base
    tool_pose_forward: Matrix  #: the same, translation base to tip (see :func:`_orientation`)
    positions: tuple[tuple[str, sympy.Matrix], ...]  #: point name -> 3 x 1
    jacobians: tuple[tuple[str, sympy.Matrix], ...]  #: point name -> 3 x n
    geometric_jacobian: sympy.Matrix  #: 6 x n, tool origin, world frame


def build_model(spec: ArmSpec) -> SymbolicModel:
    """Derive the point positions, their Jacobians, the tool pose and its geometric Jacobian."""
    q = tuple(sympy.Symbol(j.identifier) for j in spec.joints)
    params = tuple(sympy.Symbol(p.name) for p in spec.parameters)
    links = link_constants(spec)
    blocks = chain_blocks(spec, q, links)

    rotation, axes, entries, forward = _orientation(blocks, links)
    # Derived once per (frame, local point, form): the tool point is often the tool origin of
    # the geometric Jacobian. Deriving it again gives equal but distinct expression trees, and
    # sympy compares such trees node by node (its cache, the memo of constant folding), which
    # took most of the generation time of long chains without parallel joints.
    derived: dict[tuple[int, tuple[sympy.Expr, ...], bool], tuple[sympy.Matrix, sympy.Matrix]] = {}

    def kinematics(
        frame: int, local: sympy.Matrix, deep: bool
    ) -> tuple[sympy.Matrix, sympy.Matrix]:
        key = (frame, tuple(local), deep)
        if key not in derived:
            world = entries if deep else None
            derived[key] = point_kinematics(spec, blocks, links, frame, local, world)
        return derived[key]

    positions = []
    jacobians = []
    for point in spec.points:
        frame = spec.n_joints if point.frame == TOOL_FRAME else int(point.frame)
        deep = len(_truncated(blocks, frame)) > NESTED_BLOCKS
        p, jac = kinematics(frame, _local_point(spec, links, point), deep)
        positions.append((point.name, p))
        jacobians.append((point.name, jac))

    origin = sympy.Matrix(links[-1][:3, 3])  # the tool origin in the last joint's frame
    position, linear = kinematics(spec.n_joints, origin, True)
    angular = sympy.zeros(3, spec.n_joints)
    for block, axis in zip(blocks, axes, strict=True):
        if block.kind is JointType.REVOLUTE:
            for member in block.members:
                angular[:, member.joint] = member.sign * axis
    pose = sympy.zeros(4, 4)
    pose[:3, :3] = rotation[:3, :3]
    pose[:3, 3] = position
    pose[3, 3] = 1
    pose_forward = sympy.Matrix(pose)
    pose_forward[:3, 3] = forward

    return SymbolicModel(
        spec=spec,
        q=q,
        parameters=params,
        blocks=blocks,
        tool_pose=Matrix(pose),
        tool_pose_forward=Matrix(pose_forward),
        positions=tuple(positions),
        jacobians=tuple(jacobians),
        geometric_jacobian=linear.col_join(angular),
    )


def link_constants(spec: ArmSpec) -> tuple[Matrix, ...]:
    """The constant transforms around the joint motions, ``K_0 .. K_n``: the chain is
    ``K_0 M_1 K_1 ... M_n K_n`` with ``K_0 = base * before_1``, ``K_i = after_i * before_i+1`` and
    ``K_n = after_n * tool``, each multiplied out exactly here, never at run time."""
    joints = spec.joints
    links = [compose(spec.base, joints[0].before)]
    for previous, joint in zip(joints[:-1], joints[1:], strict=True):
        links.append(compose(previous.after, joint.before))
    links.append(compose(joints[-1].after, spec.tool))
    return tuple(links)


def chain_blocks(
    spec: ArmSpec, q: tuple[sympy.Symbol, ...], links: tuple[Matrix, ...]
) -> tuple[Block, ...]:
    """Cut the chain into blocks: a revolute joint joins the block before it if that block is
    revolute and the joint's axis is exactly parallel or antiparallel to the block's axis (decided
    on the exact constants; anything undecidable, such as a parameter in a rotation, keeps the
    joints apart, which is always correct)."""
    blocks: list[Block] = []
    for index, joint in enumerate(spec.joints):
        amount = q[index] + joint.offset
        axis = sympy.Matrix(joint.axis)
        if joint.type is JointType.REVOLUTE and blocks and blocks[-1].kind is JointType.REVOLUTE:
            block = blocks[-1]
            last = block.members[-1]
            turn = multiply(last.turn, _rotation(links[index]))
            sign = _direction(apply(turn, axis, translate=False), block.axis)
            if sign:
                member = Member(index, sign, last.angle + sign * amount, turn)
                blocks[-1] = Block(block.kind, block.axis, block.entry, (*block.members, member))
                continue
        first = Member(index, 1, amount, IDENTITY)
        blocks.append(_new_block(joint.type, axis, links[index], first))
    return tuple(blocks)


def _new_block(kind: JointType, axis: sympy.Matrix, entry: Matrix, member: Member) -> Block:
    """A block starting at ``member``. If the entry's rotation maps the axis onto a coordinate
    axis, the rotation moves behind the joint's motion (``E R(u, q) = T(t) R(E u, q) E_rot``) and
    from there into the next constant, so it is multiplied out at generation time instead of being
    applied to every Jacobian column at run time (a base mounted with a yaw, say)."""
    rotation = _rotation(entry)
    if _is_signed_permutation(rotation):
        return Block(kind, axis, entry, (member,))
    moved = apply(rotation, axis, translate=False)
    if not _is_coordinate_axis(moved):
        return Block(kind, axis, entry, (member,))
    turned = Member(member.joint, member.sign, member.angle, rotation)
    return Block(kind, moved, translation(*entry[:3, 3]), (turned,))


def _rotation(t: Matrix) -> Matrix:
    r = sympy.Matrix(t)
    r[:3, 3] = sympy.zeros(3, 1)
    return Matrix(r)


def _is_zero(expr: sympy.Expr) -> bool:
    """Exactly zero. Cheap structural and numeric tests first; ``simplify`` only for a constant
    that is numerically zero but not literally 0."""
    if expr == 0:
        return True
    if expr.free_symbols:
        return False
    if abs(complex(sympy.N(expr, 30))) > 1e-20:
        return False
    return bool(sympy.simplify(expr) == 0)


def _direction(vector: sympy.Matrix, axis: sympy.Matrix) -> int:
    """+1 if ``vector`` equals ``axis``, -1 if it equals ``-axis``, else 0 (exact)."""
    for sign in (1, -1):
        if all(_is_zero(v - sign * a) for v, a in zip(vector, axis, strict=True)):
            return sign
    return 0


def _is_coordinate_axis(vector: sympy.Matrix) -> bool:
    values = list(vector)
    return values.count(0) == 2 and any(v in (1, -1) for v in values)


def _is_signed_permutation(rotation: Matrix) -> bool:
    """Every entry 0 or +-1: applying it costs no multiplication."""
    return all(rotation[i, j] in (0, 1, -1) for i in range(3) for j in range(3))


def _local_point(spec: ArmSpec, links: tuple[Matrix, ...], point: Point) -> sympy.Matrix:
    """The point in the coordinates of the frame right after its frame's joint motion."""
    offset = sympy.Matrix(point.offset)
    if point.frame == TOOL_FRAME:
        return apply(links[-1], offset)
    frame = int(point.frame)
    if frame == 0:
        return apply(spec.base, offset)
    return apply(spec.joints[frame - 1].after, offset)


def _step(member: Member, links: tuple[Matrix, ...]) -> sympy.Matrix:
    """Offset from ``member``'s axis to the next member's, in the block's entry frame before the
    rotation by ``member.angle``: ``turn * t(K)``."""
    return apply(member.turn, sympy.Matrix(links[member.joint + 1][:3, 3]), translate=False)


def _motion(block: Block, member: Member) -> Matrix:
    if block.kind is JointType.REVOLUTE:
        return axis_rotation(tuple(block.axis), member.angle)
    return translation(*(u * member.angle for u in block.axis))


def _truncated(blocks: tuple[Block, ...], frame: int) -> list[Block]:
    """The blocks of joints 1..frame, the last one cut after joint ``frame``."""
    kept = []
    for block in blocks:
        members = tuple(m for m in block.members if m.joint < frame)
        if members:
            kept.append(Block(block.kind, block.axis, block.entry, members))
    return kept


def point_kinematics(
    spec: ArmSpec,
    blocks: tuple[Block, ...],
    links: tuple[Matrix, ...],
    frame: int,
    local: sympy.Matrix,
    world: list[Matrix] | None = None,
) -> tuple[sympy.Matrix, sympy.Matrix]:
    """World position (3 x 1) and position Jacobian (3 x n) of the point ``local`` given in the
    coordinates right after joint ``frame``'s motion (the world if ``frame`` is 0), derived tip to
    base.

    ``v`` is the point relative to the current frame's origin, carried down block by block. In a
    run of parallel joints, ``s_i`` (the point relative to joint i's axis, in the run's entry frame)
    is ``R(u, angle_i) step_i + s_i+1``: ``x = c1 (L2 c2 + L3 c23)`` for the paper arm, the nested
    form of a hand derivation, which CSE then shares. Column i is the screw formula
    ``sign_i u x s_i`` (``u`` for a prismatic joint), carried down to the world by the rotations of
    the blocks below; columns of joints after the point's frame are zero. Tests check it against
    an independent numeric DH product, finite differences and CasADi's differentiation.
    """
    if frame == 0:
        return local, sympy.zeros(3, spec.n_joints)
    v = local
    columns: dict[int, sympy.Matrix] = {}
    kept = _truncated(blocks, frame)
    for index in reversed(range(len(kept))):
        block = kept[index]
        last = block.members[-1]
        inner = multiply(_motion(block, last), last.turn)
        lower = multiply(block.entry, inner)  # the block as one transform, multiplied out once
        if world is None:
            rotation = _rotation(lower)
            for joint in columns:
                columns[joint] = apply(rotation, columns[joint], translate=False)
        if block.kind is JointType.PRISMATIC:
            found = {last.joint: block.axis}
            v = apply(lower, v)
        elif len(block.members) == 1:  # the point and the column through the block as one
            # product (``u x R v = R (u x v)``), shared by CSE with the columns above
            turned = apply(last.turn, v, translate=False)
            swing = multiply(block.entry, _motion(block, last)) if world is None else None
            if swing is not None:
                found = {}
                columns[last.joint] = apply(swing, block.axis.cross(turned), translate=False)
            else:
                found = {last.joint: block.axis.cross(apply(inner, v))}
            v = apply(lower, v)
        else:
            s = apply(inner, v)
            found = {last.joint: last.sign * block.axis.cross(s)}
            for member in reversed(block.members[:-1]):
                s = s + apply(_motion(block, member), _step(member, links), translate=False)
                found[member.joint] = member.sign * block.axis.cross(s)
            v = apply(block.entry, s)
        into = block.entry if world is None else world[index]
        for joint, column in found.items():
            columns[joint] = apply(into, column, translate=False)
    jac = sympy.zeros(3, spec.n_joints)
    for joint, column in columns.items():
        jac[:, joint] = column
    return v, jac


def _orientation(
    blocks: tuple[Block, ...], links: tuple[Matrix, ...]
) -> tuple[Matrix, list[sympy.Matrix], list[Matrix], sympy.Matrix]:
    """Multiplied base to tip: the world rotation of the tool frame (4 x 4, no translation), each
    block's axis in the world, the world rotation of each block's entry frame, and the tool
    origin in the world (each block's offset rotated by the rotation reached so far).

    The last block's exit constant, if it is a rotation about the block's axis (Panda's hand
    turned by -pi/4 about joint 7), is added to the last angle instead of being multiplied in."""
    tool_link = links[-1]
    rotation = _rotation(blocks[0].entry)
    position = sympy.Matrix(blocks[0].entry[:3, 3])
    axes = []
    entries = []
    for index, block in enumerate(blocks):
        entries.append(rotation)
        axes.append(apply(rotation, block.axis, translate=False))
        last = block.members[-1]
        is_last = index + 1 == len(blocks)
        following = tool_link if is_last else blocks[index + 1].entry
        offset = apply(last.turn, sympy.Matrix(following[:3, 3]), translate=False)
        offset = apply(_motion(block, last), offset)  # + axis * angle for a prismatic joint
        for member in block.members[:-1]:
            offset += apply(_motion(block, member), _step(member, links), translate=False)
        position = position + apply(rotation, offset, translate=False)
        constant = multiply(last.turn, _rotation(following))
        angle = last.angle
        if is_last and block.kind is JointType.REVOLUTE:
            extra = _angle_about(constant, block.axis)
            if extra is not None:
                angle, constant = angle + extra, IDENTITY
        if block.kind is JointType.REVOLUTE:
            rotation = multiply(rotation, axis_rotation(tuple(block.axis), angle))
        rotation = multiply(rotation, constant)
    return rotation, axes, entries, position


def _angle_about(rotation: Matrix, axis: sympy.Matrix) -> sympy.Expr | None:
    """The exact angle of ``rotation`` if it is a rotation about the coordinate ``axis``."""
    if not _is_coordinate_axis(axis) or is_identity(rotation):
        return None
    i = next(k for k in range(3) if axis[k] != 0)
    j, k = (i + 1) % 3, (i + 2) % 3
    if not all(_is_zero(rotation[i, m] - (1 if m == i else 0)) for m in range(3)):
        return None
    angle = sympy.atan2(rotation[k, j], rotation[j, j]) * axis[i]
    if not all(
        _is_zero(e - g) for e, g in zip(axis_rotation(tuple(axis), angle), rotation, strict=True)
    ):
        return None
    return angle
