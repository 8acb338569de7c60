"""Property tests over random arms: 1-8 joints, both conventions, mixed joint types, random base,
tool and point offsets. Each generated module must match the independent DH product and finite
differences."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support.dh_reference import (
    FloatArray,
    Points,
    RefArm,
    RefJoint,
    angular_velocity_jacobian,
    central_difference,
    xyz_rpy,
)

import fpik_codegen
from fpik_codegen.codegen.output import write_output
from fpik_codegen.codegen.pipeline import generate
from fpik_codegen.spec.loader import parse_arm_text

lengths = st.floats(-1.0, 1.0, allow_nan=False).map(lambda v: round(v, 3))
angles: st.SearchStrategy[float | str] = st.sampled_from([0.0, "pi/2", "-pi/2", "pi", 0.3, -1.2])


#: the arm file's document, the reference arm and its points
RandomArm = tuple[dict[str, object], RefArm, Points]


pytestmark = [pytest.mark.slow]


def angle_value(a: float | str) -> float:
    return {"pi/2": np.pi / 2, "-pi/2": -np.pi / 2, "pi": np.pi}[a] if isinstance(a, str) else a


@st.composite
def arms(draw: st.DrawFn) -> RandomArm:
    n = draw(st.integers(1, 8))
    convention = draw(st.sampled_from(["standard", "modified"]))
    rows: list[dict[str, object]] = []
    ref_joints: list[RefJoint] = []
    for i in range(n):
        kind = draw(st.sampled_from(["revolute", "revolute", "prismatic"]))
        a, alpha, offset = draw(lengths), draw(angles), draw(lengths)
        row: dict[str, object] = {
            "name": f"j{i}",
            "type": kind,
            "a": a,
            "alpha": alpha,
            "offset": offset,
        }
        if kind == "revolute":
            row["d"] = d = draw(lengths)
            ref_joints.append(RefJoint(kind, d=d, a=a, alpha=angle_value(alpha), offset=offset))
        else:
            row["theta"] = theta = draw(angles)
            ref_joints.append(
                RefJoint(
                    kind,
                    theta=angle_value(theta),
                    a=a,
                    alpha=angle_value(alpha),
                    offset=offset,
                )
            )
        rows.append(row)
    base_xyz = [draw(lengths) for _ in range(3)]
    base_rpy = [draw(lengths) for _ in range(3)]
    tool_xyz = [draw(lengths) for _ in range(3)]
    tool_rpy = [draw(lengths) for _ in range(3)]
    frame = draw(st.integers(0, n))
    probe_offset = [draw(lengths) for _ in range(3)]
    doc: dict[str, object] = {
        "name": "random_arm",
        "convention": convention,
        "base": {"xyz": base_xyz, "rpy": base_rpy},
        "joints": rows,
        "tool": {"xyz": tool_xyz, "rpy": tool_rpy},
        "points": {"tool": {"frame": "tool"}, "probe": {"frame": frame, "offset": probe_offset}},
    }
    ref = RefArm(
        convention,
        ref_joints,
        base=xyz_rpy(tuple(base_xyz), tuple(base_rpy)),
        tool=xyz_rpy(tuple(tool_xyz), tuple(tool_rpy)),
    )
    return doc, ref, {"tool": ("tool", (0, 0, 0)), "probe": (frame, tuple(probe_offset))}


@settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(arm=arms(), seed=st.integers(0, 2**32 - 1))
def test_random_arm_matches_dh_product_and_finite_differences(
    tmp_path: Path, arm: RandomArm, seed: int
) -> None:
    doc, ref, points = arm
    out = tmp_path / f"arm_{seed}"
    write_output(generate(parse_arm_text(yaml.safe_dump(doc)), emitters=("numpy",)), out)
    kin = fpik_codegen.load(out)
    q = np.random.default_rng(seed).uniform(-np.pi, np.pi, size=(3, len(ref.joints)))
    np.testing.assert_allclose(kin.pose(q), [ref.tool_pose(x) for x in q], atol=1e-12)
    for name, (frame, offset) in points.items():
        np.testing.assert_allclose(
            kin.position(q, name), [ref.point(x, frame, offset) for x in q], atol=1e-12
        )

        def position(
            v: FloatArray, f: int | str = frame, o: tuple[float, ...] = offset
        ) -> FloatArray:
            return ref.point(v, f, o)

        for x in q:
            numeric = central_difference(position, x)
            np.testing.assert_allclose(kin.jacobian(x, name), numeric, atol=1e-7)
    for x in q:
        geometric = kin.geometric_jacobian(x)
        linear = central_difference(lambda v: ref.tool_pose(v)[:3, 3], x)
        np.testing.assert_allclose(geometric[:3], linear, atol=1e-7)
        np.testing.assert_allclose(
            geometric[3:], angular_velocity_jacobian(ref.tool_pose, x), atol=1e-7
        )
