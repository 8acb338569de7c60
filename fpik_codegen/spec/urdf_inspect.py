"""What a URDF holds, for choosing a chain: ``fpik-gen --inspect ROBOT.urdf``.

:func:`inspect_text` prints the robot's tree (each joint with its type, axis and limits as
written, and the link below it), its leaf links and the chain each ``--base``/``--tip`` pair
gives (the movable joints in order, the fixed ones folded away). :func:`gripper_joints` names the
movable joints of a chain that look like a gripper's or a finger's (by their joint or child link
name), so that ``fpik-gen`` can warn when the default tip makes a jaw an IK joint.
"""

from __future__ import annotations

import re
from pathlib import Path

from fpik_codegen.errors import SpecError
from fpik_codegen.spec.urdf import Robot, UrdfJoint, read_robot

#: A joint or link name that marks an end effector's moving part, not the arm.
GRIPPER_NAME = re.compile(r"grip|finger|jaw|claw|thumb|knuckle", re.IGNORECASE)
MOVABLE = ("revolute", "continuous", "prismatic")


def _attr(joint: UrdfJoint, tag: str, attr: str) -> str | None:
    found = joint.element.all(tag)
    return found[0].attrs.get(attr) if found else None


def describe_joint(joint: UrdfJoint) -> str:
    """``name (type, axis x y z, limits [lower, upper])`` as written in the file."""
    parts = [joint.type]
    if joint.type in MOVABLE:
        axis = _attr(joint, "axis", "xyz")
        parts.append(f"axis {' '.join((axis or '1 0 0').split())}")
        if joint.type != "continuous":
            lower = _attr(joint, "limit", "lower") or "0"
            upper = _attr(joint, "limit", "upper") or "0"
            parts.append(f"limits [{lower}, {upper}]")
    if joint.element.all("mimic"):
        parts.append("mimic")
    return f"{joint.name} ({', '.join(parts)})"


def roots(robot: Robot) -> list[str]:
    return [link for link in robot.links if link not in robot.parent]


def leaves(robot: Robot, base: str) -> list[str]:
    """The leaf links below ``base``, depth first in document order (as the reader finds them)."""
    out = []
    todo = [base]
    while todo:
        link = todo.pop()
        below = robot.children[link]
        if not below and link != base:
            out.append(link)
        todo.extend(j.child for j in reversed(below))
    return out


def path(robot: Robot, base: str, tip: str) -> list[UrdfJoint] | None:
    """The joints from ``base`` down to ``tip``, or None if ``tip`` is not below ``base``."""
    out: list[UrdfJoint] = []
    link = tip
    while link != base:
        joint = robot.parent.get(link)
        if joint is None:
            return None
        out.append(joint)
        link = joint.parent
    out.reverse()
    return out


def gripper_joints(robot: Robot, joints: list[UrdfJoint]) -> list[UrdfJoint]:
    """The movable joints among ``joints`` whose name looks like a gripper's or a finger's, or
    whose child is such a leaf link (a wrist joint carrying ``gripper_link`` is not one)."""

    def looks(j: UrdfJoint) -> bool:
        leaf = not robot.children[j.child]
        return bool(GRIPPER_NAME.search(j.name) or (leaf and GRIPPER_NAME.search(j.child)))

    return [j for j in joints if j.type in MOVABLE and looks(j)]


def default_tip_warning(urdf: str | Path, base: str | None) -> str | None:
    """A warning when the tip ``fpik-gen`` picks by default (the single leaf below the base)
    is reached through a gripper or finger joint, else None."""
    robot = read_robot(urdf)
    start = base if base is not None else (roots(robot) or [""])[0]
    if start not in robot.children:
        return None
    found = leaves(robot, start)
    if len(found) != 1:
        return None
    joints = path(robot, start, found[0]) or []
    suspects = gripper_joints(robot, joints)
    if not suspects:
        return None
    movable = [j for j in joints if j.type in MOVABLE]
    names = ", ".join(
        f"{j.name!r} (IK joint {movable.index(j) + 1} of {len(movable)})" for j in suspects
    )
    return (
        f"{urdf}: warning: the default tip {found[0]!r} is reached through {names}, which looks "
        "like a gripper or finger joint; choose the arm's last link with --tip "
        f"(fpik-gen --inspect {urdf} lists the links)"
    )


def _tree_lines(robot: Robot, link: str, indent: str) -> list[str]:
    lines = []
    below = robot.children[link]
    for i, joint in enumerate(below):
        last = i == len(below) - 1
        branch, more = ("`-- ", "    ") if last else ("|-- ", "|   ")
        lines.append(f"{indent}{branch}{describe_joint(joint)} -> {joint.child}")
        lines += _tree_lines(robot, joint.child, indent + more)
    return lines


def chain_line(robot: Robot, base: str, tip: str) -> str:
    """One line: the chain ``base`` -> ``tip`` as the reader builds it."""
    joints = path(robot, base, tip)
    if joints is None:
        return f"{base} -> {tip}: {tip!r} is not below {base!r}"
    movable = [j.name for j in joints if j.type in MOVABLE]
    fixed = [j.name for j in joints if j.type == "fixed"]
    other = [f"{j.name} ({j.type})" for j in joints if j.type not in (*MOVABLE, "fixed")]
    mimic = [j.name for j in joints if j.type in MOVABLE and j.element.all("mimic")]
    text = f"{base} -> {tip}: {len(movable)} joint(s) {', '.join(movable) or '-'}"
    if fixed:
        text += f"; fixed, folded: {', '.join(fixed)}"
    problems = [f"unsupported {', '.join(other)}"] if other else []
    problems += [f"<mimic> {', '.join(mimic)}"] if mimic else []
    suspects = gripper_joints(robot, joints)
    if suspects:
        problems.append(f"through gripper/finger joint(s) {', '.join(j.name for j in suspects)}")
    if problems:
        text += f"  [{'; '.join(problems)}]"
    return text


def inspect_text(urdf: str | Path, base: str | None = None, tip: str | None = None) -> str:
    """The report of ``fpik-gen --inspect ROBOT.urdf [--base LINK] [--tip LINK]``."""
    robot = read_robot(urdf)
    movable = sum(1 for j in robot.joints if j.type in MOVABLE)
    lines = [
        f"robot {robot.name!r} ({urdf}): {len(robot.links)} links, {len(robot.joints)} joints "
        f"({movable} movable)",
        "",
        "tree (joint (type, axis, limits as written) -> child link):",
    ]
    for root in roots(robot):
        lines.append(root)
        lines += _tree_lines(robot, root, "")
    for link, label in ((base, "--base"), (tip, "--tip")):
        if link is not None and link not in robot.children:
            raise SpecError(label, f"unknown link {link!r}", str(urdf))
    starts = [base] if base is not None else roots(robot)
    for start in starts:
        found = leaves(robot, start)
        lines += ["", f"leaves below {start}: {', '.join(found) or '-'}"]
        tips = [tip] if tip is not None else found
        default = "" if tip is not None or len(found) != 1 else " (the default tip)"
        lines.append(f"chains from {start}{default}:")
        lines += [f"  {chain_line(robot, start, t)}" for t in tips]
    return "\n".join(lines) + "\n"
