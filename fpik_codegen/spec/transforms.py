"""Exact homogeneous transforms (4 x 4 sympy matrices) for the chain model.

Both readers (DH tables and URDF) describe every constant part of a chain with these; the symbolic
model multiplies them. Products skip the trivial last row, and a product with the identity is the
other factor itself, so exact zeros and ones never turn into arithmetic.
"""

from __future__ import annotations

from typing import TypeAlias

import sympy

Matrix: TypeAlias = sympy.ImmutableMatrix

Vector3 = tuple[sympy.Expr, sympy.Expr, sympy.Expr]

IDENTITY = sympy.ImmutableMatrix(sympy.eye(4))


def rot_x(angle: sympy.Expr) -> Matrix:
    c, s = sympy.cos(angle), sympy.sin(angle)
    return Matrix([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def rot_y(angle: sympy.Expr) -> Matrix:
    c, s = sympy.cos(angle), sympy.sin(angle)
    return Matrix([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])


def rot_z(angle: sympy.Expr) -> Matrix:
    c, s = sympy.cos(angle), sympy.sin(angle)
    return Matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def translation(x: sympy.Expr, y: sympy.Expr, z: sympy.Expr) -> Matrix:
    return Matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def is_identity(t: Matrix) -> bool:
    return bool(t == IDENTITY)


def compose(*factors: Matrix) -> Matrix:
    """The product of rigid transforms, left to right."""
    result = IDENTITY
    for factor in factors:
        result = multiply(result, factor)
    return result


def multiply(left: Matrix, right: Matrix) -> Matrix:
    """Rigid-transform product without the trivial last row's arithmetic."""
    if is_identity(left):
        return right
    if is_identity(right):
        return left
    out = sympy.zeros(4, 4)
    for i in range(3):
        for j in range(4):
            total = sum((left[i, k] * right[k, j] for k in range(3)), sympy.Integer(0))
            if j == 3:
                total += left[i, 3]
            out[i, j] = total
    out[3, 3] = sympy.Integer(1)
    return Matrix(out)


#: An entry of a folded transform with more sympy operations is evaluated (:func:`compact`).
MAX_EXACT_OPS = 60
#: Significant digits of an evaluated entry: far beyond a double's 17.
COMPACT_DIGITS = 40


def compact(t: Matrix) -> Matrix:
    """``t`` with entries of bounded size, for products of many constant transforms.

    A product of k rotated transforms, kept exact, has entries with ~4^k terms (each product
    entry sums three products of sums of sines and cosines), and everything after it (hashing,
    the gain bound, constant folding) walks them as trees. When an entry of a constant ``t`` has
    more than :data:`MAX_EXACT_OPS` operations, every entry that is not an exact rational becomes
    a :data:`COMPACT_DIGITS`-digit number: its value to far more digits than the generated code
    holds, and a size that no longer grows with the chain. Small entries and entries with
    symbols (parameters) stay as they are, so short chains stay exact.
    """
    entries = [t[i, j] for i in range(3) for j in range(4)]
    if any(e.free_symbols for e in entries):
        return t
    if all(sympy.count_ops(e) <= MAX_EXACT_OPS for e in entries):
        return t
    out = sympy.Matrix(t)
    for i in range(3):
        for j in range(4):
            entry = t[i, j]
            if not entry.is_Rational:
                out[i, j] = sympy.Float(sympy.N(entry, COMPACT_DIGITS), COMPACT_DIGITS)
    return Matrix(out)


def xyz_rpy(xyz: Vector3, rpy: Vector3) -> Matrix:
    """Translate by ``xyz``, then rotate by ``Rz(yaw) Ry(pitch) Rx(roll)`` (URDF's ``<origin>``)."""
    roll, pitch, yaw = rpy
    return compose(translation(*xyz), rot_z(yaw), rot_y(pitch), rot_x(roll))


def axis_rotation(axis: Vector3, angle: sympy.Expr) -> Matrix:
    """Rotation by ``angle`` about the unit vector ``axis`` (Rodrigues), exact.

    For a coordinate axis this is exactly ``rot_x``/``rot_y``/``rot_z`` (or their inverse for a
    negative axis): the terms with zero factors vanish symbolically.
    """
    ux, uy, uz = axis
    c, s = sympy.cos(angle), sympy.sin(angle)
    v = 1 - c
    for i, u in enumerate(axis):  # a coordinate axis: the plain rotation, no (1 - c) terms
        others = [axis[k] for k in range(3) if k != i]
        if others == [0, 0] and u in (1, -1):
            rot = (rot_x, rot_y, rot_z)[i]
            return rot(angle if u == 1 else -angle)
    return Matrix(
        [
            [c + ux * ux * v, ux * uy * v - uz * s, ux * uz * v + uy * s, 0],
            [uy * ux * v + uz * s, c + uy * uy * v, uy * uz * v - ux * s, 0],
            [uz * ux * v - uy * s, uz * uy * v + ux * s, c + uz * uz * v, 0],
            [0, 0, 0, 1],
        ]
    )


def axis_translation(axis: Vector3, distance: sympy.Expr) -> Matrix:
    return translation(*(u * distance for u in axis))


def apply(t: Matrix, v: sympy.Matrix, translate: bool = True) -> sympy.Matrix:
    """``t`` applied to the 3-vector ``v``: rotation, plus translation if ``translate``."""
    return sympy.Matrix(
        [
            sum((t[i, k] * v[k] for k in range(3)), sympy.Integer(0))
            + (t[i, 3] if translate else sympy.Integer(0))
            for i in range(3)
        ]
    )
