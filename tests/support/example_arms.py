"""The example arms' DH tables typed in again as plain numbers, for the independent DH product.

Deliberately not read from examples/*.yaml: a parser bug must not be able to hide in the oracle.
"""

from __future__ import annotations

from math import pi

from support.dh_reference import Points, RefArm, RefJoint, xyz_rpy

R, P = "revolute", "prismatic"

PAPER_ARM = RefArm(
    "standard",
    [RefJoint(R, d=1.5, alpha=-pi / 2), RefJoint(R, a=0.8), RefJoint(R, a=0.5)],
)
PAPER_POINTS: Points = {"tool": ("tool", (0, 0, 0)), "elbow": (2, (0, 0, 0))}

UR5 = RefArm(
    "standard",
    [
        RefJoint(R, d=0.089159, alpha=pi / 2),
        RefJoint(R, a=-0.425),
        RefJoint(R, a=-0.39225),
        RefJoint(R, d=0.10915, alpha=pi / 2),
        RefJoint(R, d=0.09465, alpha=-pi / 2),
        RefJoint(R, d=0.0823),
    ],
)
UR5_POINTS: Points = {
    "tool": ("tool", (0, 0, 0)),
    "wrist": (3, (0, 0, 0)),
    "pose_x": ("tool", (0.3, 0, 0)),
    "pose_y": ("tool", (0, 0.3, 0)),
    "ik_x": ("tool", (0.3, 0, 0)),
    "ik_y": ("tool", (0, 0.3, 0)),
}

PANDA = RefArm(
    "modified",
    [
        RefJoint(R, d=0.333),
        RefJoint(R, alpha=-pi / 2),
        RefJoint(R, d=0.316, alpha=pi / 2),
        RefJoint(R, a=0.0825, alpha=pi / 2),
        RefJoint(R, a=-0.0825, d=0.384, alpha=-pi / 2),
        RefJoint(R, alpha=pi / 2),
        RefJoint(R, a=0.088, alpha=pi / 2),
    ],
    tool=xyz_rpy((0, 0, 0.107), (0, 0, -pi / 4)),
)
PANDA_POINTS: Points = {
    "tool": ("tool", (0, 0, 0)),
    "elbow": (4, (0, 0, 0)),
    "wrist": (5, (0, 0, 0)),
    "pose_x": ("tool", (0.3, 0, 0)),
    "pose_y": ("tool", (0, 0.3, 0)),
    "ik_x": ("tool", (0.3, 0, 0)),
    "ik_y": ("tool", (0, 0.3, 0)),
}

STANFORD = RefArm(
    "standard",
    [
        RefJoint(R, d=0.412, alpha=-pi / 2),
        RefJoint(R, d=0.154, alpha=pi / 2),
        RefJoint(P, theta=-pi / 2, a=0.0203),
        RefJoint(R, alpha=-pi / 2),
        RefJoint(R, alpha=pi / 2),
        RefJoint(R, d=0.263),
    ],
    base=xyz_rpy((0, 0, 0.5), (0, 0, pi / 2)),
)
STANFORD_POINTS: Points = {
    "tool": ("tool", (0, 0, 0)),
    "wrist": (3, (0, 0, 0)),
    "pose_x": ("tool", (0.3, 0, 0)),
    "pose_y": ("tool", (0, 0.3, 0)),
}

PUMA560 = RefArm(
    "standard",
    [
        RefJoint(R, d=0.67183, alpha=pi / 2),
        RefJoint(R, a=0.4318),
        RefJoint(R, d=0.15005, a=0.0203, alpha=-pi / 2),
        RefJoint(R, d=0.4318, alpha=pi / 2),
        RefJoint(R, alpha=-pi / 2),
        RefJoint(R),
    ],
)
PUMA560_POINTS: Points = {
    "tool": ("tool", (0, 0, 0)),
    "elbow": (2, (0, 0, 0)),
    "pose_x": ("tool", (0.3, 0, 0)),
    "pose_y": ("tool", (0, 0.3, 0)),
    "ik_x": ("tool", (0.3, 0, 0)),
    "ik_y": ("tool", (0, 0.3, 0)),
}

#: example name -> (reference arm, points)
EXAMPLES: dict[str, tuple[RefArm, Points]] = {
    "paper_arm": (PAPER_ARM, PAPER_POINTS),
    "ur5": (UR5, UR5_POINTS),
    "panda": (PANDA, PANDA_POINTS),
    "stanford_arm": (STANFORD, STANFORD_POINTS),
    "puma560": (PUMA560, PUMA560_POINTS),
}
