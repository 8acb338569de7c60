"""The URDF examples against two independent oracles, and the reader's rules.

Oracles: pinocchio (``pin``, its own URDF parser, urdfdom) and the plain numeric product of the
URDF transforms in ``support/urdf_reference.py``; poses, point positions and Jacobians agree to
1e-12 (absolute; the arms are about 1 m, so this is about 1e-12 relative). Jacobians are also
checked against central finite differences (1e-8). The checked-in ``generated/<name>`` is what is
tested (``test_generated_files.py`` keeps it equal to what the generator writes).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import cast

import numpy as np
import pinocchio as pin
import pytest
import sympy
from support.dh_reference import FloatArray, angular_velocity_jacobian, central_difference, tr
from support.paths import EXAMPLES_DIR, GENERATED, ROOT, URDF_EXAMPLE_NAMES
from support.urdf_reference import RefUrdfChain, joint, robot

import fpik_codegen
from fpik_codegen.codegen.cli import main
from fpik_codegen.runtime.kinematics import NumpyBackend
from fpik_codegen.spec.loader import load_arm
from fpik_codegen.spec.urdf import arm_name, exact_decimal, joint_identifier, load_urdf

URDF_DIR = EXAMPLES_DIR / "urdf"

#: point name -> (link, offset in the link's frame)
UrdfPoints = dict[str, tuple[str, tuple[float, float, float]]]

#: example -> (URDF file, base link, tip link, {point: (link, offset)}), typed in again here so a
#: loader bug cannot hide in the oracle. No example has a base or tool transform of its own.
URDF_EXAMPLES: dict[str, tuple[str, str, str, UrdfPoints]] = {
    "iiwa7": (
        "kuka_iiwa.urdf",
        "lbr_iiwa_link_0",
        "lbr_iiwa_link_7",
        {
            "tool": ("lbr_iiwa_link_7", (0.0, 0.0, 0.0)),
            "elbow": ("lbr_iiwa_link_4", (0.0, 0.0, 0.0)),
            "wrist": ("lbr_iiwa_link_6", (0.0, 0.0, 0.0)),
            "pose_x": ("lbr_iiwa_link_7", (0.3, 0.0, 0.0)),  # the pose solver's axis points
            "pose_y": ("lbr_iiwa_link_7", (0.0, 0.3, 0.0)),
            "ik_x": ("lbr_iiwa_link_7", (0.3, 0.0, 0.0)),  # the ik solver's
            "ik_y": ("lbr_iiwa_link_7", (0.0, 0.3, 0.0)),
        },
    ),
    "panda_urdf": (
        "panda.urdf",
        "panda_link0",
        "panda_hand_tcp",
        {
            "tool": ("panda_hand_tcp", (0.0, 0.0, 0.0)),
            "elbow": ("panda_link4", (0.0, 0.0, 0.0)),
            "hand": ("panda_hand", (0.0, 0.0, 0.0)),
            "pose_x": ("panda_hand_tcp", (0.3, 0.0, 0.0)),  # the pose solver's axis points
            "pose_y": ("panda_hand_tcp", (0.0, 0.3, 0.0)),
        },
    ),
    "pr2_right_arm": (
        "pr2.urdf",
        "base_footprint",
        "r_gripper_tool_frame",
        {
            "tool": ("r_gripper_tool_frame", (0.0, 0.0, 0.0)),
            "elbow": ("r_elbow_flex_link", (0.0, 0.0, 0.0)),
            "forearm": ("r_forearm_link", (0.321, 0.0, 0.0)),
        },
    ),
}


def test_every_urdf_example_has_an_oracle_entry() -> None:
    assert sorted(URDF_EXAMPLES) == URDF_EXAMPLE_NAMES
    assert len(URDF_EXAMPLE_NAMES) >= 3


class Pinocchio:
    """A pinocchio model of the whole URDF; the chain's joints set from q, the others neutral."""

    def __init__(self, path: Path, joint_names: list[str]) -> None:
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()
        self.chain = [self.model.joints[self.model.getJointId(n)] for n in joint_names]
        assert all(self.model.existJointName(n) for n in joint_names)

    def configuration(self, q: FloatArray) -> FloatArray:
        full = cast(FloatArray, pin.neutral(self.model))
        for model_joint, value in zip(self.chain, q, strict=True):
            start = model_joint.idx_q
            if model_joint.nq == 2:  # continuous: pinocchio stores (cos, sin)
                full[start : start + 2] = (np.cos(value), np.sin(value))
            else:
                full[start] = value
        return full

    def frames(self, q: FloatArray) -> FloatArray:
        full = self.configuration(q)
        pin.forwardKinematics(self.model, self.data, full)
        pin.updateFramePlacements(self.model, self.data)
        return full

    def placement(self, link: str) -> FloatArray:
        return cast(FloatArray, self.data.oMf[self.model.getFrameId(link)].homogeneous)

    def jacobian(self, full: FloatArray, link: str) -> FloatArray:
        """6 x n (linear over angular) of the link frame's origin, world-aligned: jacob0's."""
        frame = self.model.getFrameId(link)
        jac = pin.computeFrameJacobian(self.model, self.data, full, frame, pin.LOCAL_WORLD_ALIGNED)
        return cast(FloatArray, jac[:, [j.idx_v for j in self.chain]])


def _skew(v: FloatArray) -> FloatArray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


#: name, loaded module, numeric reference, pinocchio oracle, points, 25 random configurations
Example = tuple[str, fpik_codegen.Kinematics, RefUrdfChain, Pinocchio, UrdfPoints, FloatArray]


@pytest.fixture(scope="module", params=URDF_EXAMPLE_NAMES)
def example(request: pytest.FixtureRequest) -> Example:
    name: str = request.param
    file, base, tip, points = URDF_EXAMPLES[name]
    kin = fpik_codegen.load(GENERATED / name)
    ref = RefUrdfChain(URDF_DIR / file, base, tip)
    oracle = Pinocchio(URDF_DIR / file, [j.name for j in ref.movable])
    rng = np.random.default_rng(100 + URDF_EXAMPLE_NAMES.index(name))
    lower = np.array([max(j.limits[0], -np.pi) for j in ref.movable])
    upper = np.array([min(j.limits[1], np.pi) for j in ref.movable])
    configs = rng.uniform(lower, upper, size=(25, kin.n_joints))
    return name, kin, ref, oracle, points, configs


def test_joints_names_types_and_limits_are_the_urdfs(example: Example) -> None:
    name, kin, ref, _, _, _ = example
    manifest = json.loads((GENERATED / name / "manifest.json").read_text())
    assert manifest["source"] == "urdf"
    assert [j["name"] for j in manifest["joints"]] == [j.name for j in ref.movable]
    kinds = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
    assert [j["type"] for j in manifest["joints"]] == [kinds[j.kind] for j in ref.movable]
    np.testing.assert_array_equal(kin.joint_limits, np.array([j.limits for j in ref.movable]))


def test_pose_equals_pinocchio_and_the_numeric_product(example: Example) -> None:
    _, kin, ref, oracle, _, configs = example
    tip = ref.tip
    for q in configs:
        oracle.frames(q)
        np.testing.assert_allclose(kin.pose(q), oracle.placement(tip), rtol=0, atol=1e-12)
        np.testing.assert_allclose(kin.pose(q), ref.pose(q), rtol=0, atol=1e-12)


def test_point_positions_equal_pinocchio_and_the_numeric_product(example: Example) -> None:
    _, kin, ref, oracle, points, configs = example
    assert set(kin.points) == set(points)
    for q in configs:
        oracle.frames(q)
        for point, (link, offset) in points.items():
            expected = (oracle.placement(link) @ np.array([*offset, 1.0]))[:3]
            got = kin.position(q, point)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=point)
            np.testing.assert_allclose(got, ref.position(q, link, offset), rtol=0, atol=1e-12)


def test_geometric_jacobian_equals_pinocchio(example: Example) -> None:
    _, kin, ref, oracle, _, configs = example
    for q in configs:
        full = oracle.frames(q)
        expected = oracle.jacobian(full, ref.tip)
        np.testing.assert_allclose(kin.geometric_jacobian(q), expected, rtol=0, atol=1e-12)


def test_point_jacobians_equal_pinocchio(example: Example) -> None:
    _, kin, _, oracle, points, configs = example
    for q in configs:
        full = oracle.frames(q)
        for point, (link, offset) in points.items():
            jac = oracle.jacobian(full, link)
            arm = oracle.placement(link)[:3, :3] @ np.array(offset)
            expected = jac[:3] - _skew(arm) @ jac[3:]  # velocity of the point at ``arm``
            got = kin.jacobian(q, point)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=point)


def test_jacobians_equal_central_differences(example: Example) -> None:
    _, kin, _, _, points, configs = example
    for q in configs[:8]:
        for point in points:

            def position(x: FloatArray, p: str = point) -> FloatArray:
                return kin.position(x, p)

            numeric = central_difference(position, q)
            np.testing.assert_allclose(kin.jacobian(q, point), numeric, rtol=0, atol=1e-8)
        geometric = kin.geometric_jacobian(q)
        linear = central_difference(lambda x: kin.pose(x)[:3, 3], q)
        np.testing.assert_allclose(geometric[:3], linear, rtol=0, atol=1e-8)
        angular = angular_velocity_jacobian(kin.pose, q)
        np.testing.assert_allclose(geometric[3:], angular, rtol=0, atol=1e-8)


def test_the_urdf_panda_is_the_dh_panda() -> None:
    """Two readers, one arm: examples/panda.yaml (modified DH) and the URDF of the same Panda.
    The DH tool is the hand (flange turned by -pi/4); the URDF's tool is 0.1034 m further."""
    dh = fpik_codegen.load(GENERATED / "panda")
    urdf = fpik_codegen.load(GENERATED / "panda_urdf")
    rng = np.random.default_rng(7)
    q = rng.uniform(-2.5, 2.5, size=(30, 7))
    np.testing.assert_allclose(urdf.position(q, "elbow"), dh.position(q, "elbow"), atol=1e-13)
    np.testing.assert_allclose(urdf.pose(q), dh.pose(q) @ tr(0, 0, 0.1034), rtol=0, atol=1e-13)
    np.testing.assert_allclose(urdf.position(q, "hand"), dh.position(q, "tool"), atol=1e-13)


# -- exactness -------------------------------------------------------------------------------------


def test_decimals_stay_exactly_as_written() -> None:
    assert exact_decimal("1.57079632679", "", "") == sympy.Rational(157079632679, 10**11)
    assert exact_decimal("1.57079632679", "", "") != sympy.pi / 2
    assert exact_decimal("0.10000000000000000001", "", "") == sympy.Rational(10**19 + 1, 10**20)
    assert exact_decimal(".649262481663582", "", "") == sympy.Rational(649262481663582, 10**15)
    assert exact_decimal("-2e-3", "", "") == sympy.Rational(-1, 500)
    assert exact_decimal("+0.0000", "", "") == 0


def test_the_iiwa_rotations_keep_1_57079632679(tmp_path: Path) -> None:
    spec = load_arm(EXAMPLES_DIR / "iiwa7.yaml")
    roll = sympy.Rational(157079632679, 10**11)
    yaw = sympy.Rational(314159265359, 10**11)
    before = spec.joints[1].before  # joint 2: xyz 0 0 0.2025, rpy 1.57079632679 0 3.14159265359
    assert before[2, 1] == sympy.sin(roll) and before[0, 0] == sympy.cos(yaw)
    assert before[2, 3] == sympy.Rational(81, 400)
    # numerically: the generated pose is the URDF as written, not the one with pi/2 and pi
    text = (URDF_DIR / "kuka_iiwa.urdf").read_text()
    snapped = text.replace("1.57079632679", repr(np.pi / 2)).replace("3.14159265359", repr(np.pi))
    assert snapped != text
    (tmp_path / "snapped.urdf").write_text(snapped)
    base, tip = "lbr_iiwa_link_0", "lbr_iiwa_link_7"
    as_written = RefUrdfChain(URDF_DIR / "kuka_iiwa.urdf", base, tip)
    rounded = RefUrdfChain(tmp_path / "snapped.urdf", base, tip)
    kin = fpik_codegen.load(GENERATED / "iiwa7")
    q = np.random.default_rng(5).uniform(-2, 2, size=(20, 7))
    got = kin.pose(q)
    assert np.max(np.abs(got - [as_written.pose(x) for x in q])) < 1e-15
    assert np.max(np.abs(got - [rounded.pose(x) for x in q])) > 1e-12


# -- names -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "identifier"),
    [
        ("lbr_iiwa_joint_1", "lbr_iiwa_joint_1"),
        ("arm-1.joint", "arm_1_joint"),
        ("r shoulder", "r_shoulder"),
        ("Gelenk\u00e4", "Gelenk_"),
        ("1", "q_1"),
        ("_j", "q__j"),
        ("for", "q_for"),
        ("x0", "q_x0"),
        ("q", "q_q"),
        ("sin", "q_sin"),
        ("M_PI", "q_M_PI"),
    ],
)
def test_identifier_rule(name: str, identifier: str) -> None:
    assert joint_identifier(name) == identifier


@pytest.mark.parametrize(
    ("robot", "expected"),
    [
        ("lbr_iiwa", "lbr_iiwa"),
        ("UF_ROBOT", "uf_robot"),
        ("KUKA LBR-iiwa", "kuka_lbr_iiwa"),
        ("6dof", "arm_6dof"),
        ("", "arm"),
        ("x" * 80, "x" * 64),
    ],
)
def test_arm_name_rule(robot: str, expected: str) -> None:
    assert arm_name(robot) == expected


def test_arm_name_falls_back_to_the_file_stem() -> None:
    assert arm_name("", "My-Robot") == "my_robot"


# -- small URDFs -----------------------------------------------------------------------------------


FOLDED = robot(
    joint("fix_a", "l0", "l1", "fixed", '<origin xyz="0.1 0 0.2" rpy="0.3 0 0"/>'),
    joint(
        "j1",
        "l1",
        "l2",
        inner='<origin xyz="0 0 0.3" rpy="0 0.2 0.1"/><axis xyz="0 1 1"/>'
        '<limit lower="-1" upper="1"/>',
    ),
    joint("fix_b", "l2", "l3", "fixed", '<origin xyz="0.25 0 0" rpy="0.5 -0.4 1.2"/>'),
    joint("fix_c", "l3", "l4", "fixed", '<origin xyz="0 0.05 0" rpy="0 0 -0.7"/>'),
    joint("slide", "l4", "l5", "prismatic", '<axis xyz="1 0 0"/><limit lower="0" upper="0.4"/>'),
    joint("spin", "l5", "l6", "continuous", '<origin xyz="0 0 0.1"/>'),  # default axis 1 0 0
    joint("fix_tip", "l6", "l7", "fixed", '<origin xyz="0 0 0.15" rpy="0.1 0.2 0.3"/>'),
)


@pytest.mark.slow
def test_fixed_joints_fold_into_the_neighbours(tmp_path: Path) -> None:
    """Fixed joints before the first, between and after the movable ones; a point on a link
    after fixed joints; an oblique axis; the URDF defaults (no origin, no axis)."""
    (tmp_path / "folded.urdf").write_text(FOLDED)
    (tmp_path / "arm.yaml").write_text(
        "name: folded\n"
        "urdf: {file: folded.urdf}\n"
        "tool: {xyz: [0.01, 0.02, 0.03], rpy: [0, 0.1, 0]}\n"
        "points:\n"
        "  tool: {frame: tool}\n"
        "  mid: {frame: l4, offset: [0.1, -0.2, 0.05]}\n"
        "  first: {frame: l1, offset: [0, 0, 0.1]}\n"
        "  numbered: {frame: 1, offset: [0.2, 0, 0]}\n"
        "  tip: {frame: l7}\n"
    )
    out = tmp_path / "out"
    assert main([str(tmp_path / "arm.yaml"), "-o", str(out), "-q"]) == 0
    kin = fpik_codegen.load(out, backend="numpy")
    spec = load_arm(tmp_path / "arm.yaml")
    assert [j.name for j in spec.joints] == ["j1", "slide", "spin"]
    assert spec.frame_names == ("l0", "l2", "l5", "l6")
    assert [p.frame for p in spec.points] == ["tool", 1, 0, 1, 3]

    ref = RefUrdfChain(tmp_path / "folded.urdf", "l0", "l7")
    from support.dh_reference import xyz_rpy

    user_tool = xyz_rpy((0.01, 0.02, 0.03), (0, 0.1, 0))
    rng = np.random.default_rng(3)
    for q in rng.uniform(-1, 1, size=(20, 3)):
        poses = ref.link_poses(q)
        np.testing.assert_allclose(kin.pose(q), poses["l7"] @ user_tool, rtol=0, atol=1e-14)
        expected = {
            "mid": (poses["l4"] @ np.array([0.1, -0.2, 0.05, 1]))[:3],
            "first": (poses["l1"] @ np.array([0, 0, 0.1, 1]))[:3],
            "numbered": (poses["l2"] @ np.array([0.2, 0, 0, 1]))[:3],
            "tip": poses["l7"][:3, 3],
        }
        for point, value in expected.items():
            np.testing.assert_allclose(kin.position(q, point), value, rtol=0, atol=1e-14)

            def position(x: FloatArray, p: str = point) -> FloatArray:
                return kin.position(x, p)

            numeric = central_difference(position, q)
            np.testing.assert_allclose(kin.jacobian(q, point), numeric, rtol=0, atol=1e-8)
        geometric = kin.geometric_jacobian(q)
        np.testing.assert_allclose(geometric[3:], angular_velocity_jacobian(kin.pose, q), atol=1e-8)
    assert kin.joint_limits.tolist() == [[-1.0, 1.0], [0.0, 0.4], [-np.inf, np.inf]]


def test_direct_urdf_run_writes_names_as_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``fpik-gen ROBOT.urdf``: default name from the robot, JOINT_NAMES exactly as written
    (quotes and all: they are data in the generated code, never code), identifiers by the rule,
    a tool solver; default output folder generated/<name>/."""
    odd = "elbow &quot;quoted&quot; \\ &amp; &lt;/x&gt;"
    text = robot(
        joint("Shoulder-Pan.joint", "l0", "l1"),
        joint(odd, "l1", "l2", "prismatic", '<axis xyz="0 0 2"/><limit lower="0" upper="1"/>'),
        name="My Robot 2",
    )
    (tmp_path / "two.urdf").write_text(text)
    monkeypatch.chdir(tmp_path)
    assert main(["two.urdf", "-q"]) == 0
    out = tmp_path / "generated" / "my_robot_2"
    manifest = json.loads((out / "manifest.json").read_text())
    written = ["Shoulder-Pan.joint", 'elbow "quoted" \\ & </x>']
    assert [j["name"] for j in manifest["joints"]] == written
    assert [j["identifier"] for j in manifest["joints"]] == [
        "Shoulder_Pan_joint",
        "elbow__quoted________x_",
    ]
    assert [s["name"] for s in manifest["solvers"]] == ["tool"]
    kin = fpik_codegen.load(out, backend="numpy")
    assert list(kin.joint_names) == written
    backend = kin.implementation
    assert isinstance(backend, NumpyBackend)
    module = backend.module
    assert list(module.JOINT_NAMES) == written
    q = np.array([0.4, 0.3])
    expected = np.array([0.0, 0.0, 0.3])  # prismatic along the (normalised) z axis
    np.testing.assert_allclose(kin.position(q), expected, rtol=0, atol=1e-15)


def test_base_tip_and_name_flags(tmp_path: Path) -> None:
    text = robot(
        joint("a", "l0", "l1"),
        joint("b", "l1", "l2"),
        joint("c", "l2", "l3"),
        joint("d", "l1", "l4"),
    )
    (tmp_path / "tree.urdf").write_text(text)
    out = tmp_path / "out"
    args = [str(tmp_path / "tree.urdf"), "--base", "l1", "--tip", "l3", "--name", "mid", "-o"]
    assert main([*args, str(out), "-q"]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["name"] == "mid"
    assert [j["name"] for j in manifest["joints"]] == ["b", "c"]
    assert main([*args, str(out), "-q", "--check"]) == 0
    assert main([*args[:-3], "--name", "other", "-o", str(out), "-q", "--check"]) == 1


@pytest.mark.slow
def test_output_is_byte_identical_across_hash_seeds(tmp_path: Path) -> None:
    outputs = []
    for seed in ("0", "777"):
        out = tmp_path / f"seed{seed}"
        result = subprocess.run(
            [sys.executable, "-m", "fpik_codegen", "examples/pr2_right_arm.yaml", "-o", str(out)],
            capture_output=True,
            text=True,
            env=dict(os.environ, PYTHONHASHSEED=seed),
            cwd=ROOT,
            check=False,
        )
        assert result.returncode == 0, result.stderr
        outputs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())})
    assert outputs[0] == outputs[1]
    assert outputs[0] == {
        p.name: p.read_bytes() for p in sorted((GENERATED / "pr2_right_arm").iterdir())
    }


def test_load_urdf_is_the_python_entry(tmp_path: Path) -> None:
    spec = load_urdf(URDF_DIR / "kuka_iiwa.urdf")
    assert spec.name == "lbr_iiwa" and spec.n_joints == 7 and spec.source == "urdf"
    assert spec.frame_names[0] == "lbr_iiwa_link_0" and spec.frame_names[-1] == "lbr_iiwa_link_7"
