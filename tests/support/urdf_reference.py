"""An independent numeric reading of a URDF chain, written for the tests only.

It shares no code with the generator: the standard library's ElementTree (the test URDFs are
trusted files), float numbers, and plain numpy 4 x 4 products of ``origin * motion`` per joint,
with the axis rotation by Rodrigues' formula. Chain, limits and names are found here again.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from support.dh_reference import FloatArray, xyz_rpy

MOVABLE = ("revolute", "continuous", "prismatic")


def _floats(text: str | None, default: tuple[float, float, float]) -> tuple[float, float, float]:
    if text is None:
        return default
    x, y, z = (float(v) for v in text.split())
    return (x, y, z)


def _link(joint: ET.Element, tag: str) -> str:
    """The ``link`` attribute of the joint's ``<parent>`` or ``<child>``."""
    element = joint.find(tag)
    link = None if element is None else element.get("link")
    if link is None:
        raise ValueError(f"joint {joint.get('name')!r} has no <{tag} link=...>")
    return link


def rotation_about(axis: FloatArray, angle: float) -> FloatArray:
    """4 x 4 rotation by ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    k = np.array(
        [[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]], dtype=np.float64
    )
    t = np.eye(4)
    t[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
    return t


@dataclass
class RefUrdfJoint:
    name: str
    kind: str
    child: str
    origin: FloatArray
    axis: FloatArray
    limits: tuple[float, float]


class RefUrdfChain:
    """The chain ``base`` -> ``tip`` of a URDF file, evaluated numerically."""

    def __init__(self, path: Path, base: str, tip: str) -> None:
        root = ET.parse(path).getroot()
        by_child = {_link(j, "child"): j for j in root.findall("joint")}
        chain = []
        link = tip
        while link != base:
            element = by_child[link]
            chain.append(element)
            link = _link(element, "parent")
        self.base, self.tip = base, tip
        self.joints: list[RefUrdfJoint] = []
        for element in reversed(chain):
            origin = element.find("origin")
            xyz = _floats(None if origin is None else origin.get("xyz"), (0.0, 0.0, 0.0))
            rpy = _floats(None if origin is None else origin.get("rpy"), (0.0, 0.0, 0.0))
            axis_element = element.find("axis")
            axis = np.array(
                _floats(None if axis_element is None else axis_element.get("xyz"), (1.0, 0, 0))
            )
            kind = element.get("type", "")
            limit = element.find("limit")
            if kind == "continuous" or limit is None:
                limits = (-np.inf, np.inf)
            else:
                limits = (float(limit.get("lower", "0")), float(limit.get("upper", "0")))
            self.joints.append(
                RefUrdfJoint(
                    name=element.get("name", ""),
                    kind=kind,
                    child=_link(element, "child"),
                    origin=xyz_rpy(xyz, rpy),
                    axis=axis / np.linalg.norm(axis) if kind in MOVABLE else axis,
                    limits=limits,
                )
            )

    @property
    def movable(self) -> list[RefUrdfJoint]:
        return [j for j in self.joints if j.kind in MOVABLE]

    def link_poses(self, q: FloatArray) -> dict[str, FloatArray]:
        """Every chain link's transform in the base link's frame."""
        values = iter(np.asarray(q, dtype=float))
        poses = {self.base: np.eye(4)}
        current = np.eye(4)
        for joint in self.joints:
            current = current @ joint.origin
            if joint.kind in ("revolute", "continuous"):
                current = current @ rotation_about(joint.axis, next(values))
            elif joint.kind == "prismatic":
                step = np.eye(4)
                step[:3, 3] = joint.axis * next(values)
                current = current @ step
            poses[joint.child] = current
        return poses

    def pose(self, q: FloatArray, link: str | None = None) -> FloatArray:
        return self.link_poses(q)[link or self.tip]

    def position(
        self, q: FloatArray, link: str, offset: Sequence[float] = (0.0, 0.0, 0.0)
    ) -> FloatArray:
        return (self.pose(q, link) @ np.array([*offset, 1.0], dtype=np.float64))[:3]


# -- small URDFs for the tests ---------------------------------------------------------------------


def robot(*joints: str, name: str = "bot", links: int | None = None, extra: str = "") -> str:
    """A URDF with links l0..lN and the given <joint> elements."""
    count = links if links is not None else len(joints) + 1
    body = "".join(f'  <link name="l{i}"/>\n' for i in range(count))
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n{body}{"".join(joints)}{extra}</robot>\n'


def joint(
    name: str, parent: str, child: str, kind: str = "revolute", inner: str | None = None
) -> str:
    if inner is None:
        inner = '<axis xyz="0 0 1"/><limit lower="-2" upper="2"/>' if kind != "fixed" else ""
    return (
        f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/>'
        f'<child link="{child}"/>{inner}</joint>\n'
    )
