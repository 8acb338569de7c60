"""The command line's user-facing flags: --version (the package's one version), --schema (in
test_schema.py), --inspect, the default-tip gripper warning, --solver pose, --snap-angles and -v."""

from __future__ import annotations

import importlib.metadata
import json
import math
from pathlib import Path

import pytest
import sympy
from support.paths import EXAMPLES_DIR

import fpik_codegen
from fpik_codegen.codegen.cli import _urdf_section_warning, build_parser, main
from fpik_codegen.codegen.opcount import operation_count
from fpik_codegen.codegen.pipeline import arm_context
from fpik_codegen.spec.loader import parse_arm
from fpik_codegen.spec.urdf import arm_data, read_chain
from fpik_codegen.spec.urdf_inspect import default_tip_warning
from fpik_codegen.spec.urdf_snap import snap_chain

URDF_DIR = EXAMPLES_DIR / "urdf"
DELTA = 1.5708 - math.pi / 2  # how far an exporter's "1.5708" is from pi/2


pytestmark = [pytest.mark.slow]


def small_urdf(tmp_path: Path, jaw: bool = False, rpy: str = "1.5708 0 0") -> Path:
    """Two revolute joints (the first with origin rpy ``rpy``) and a fixed tool 1 m along z; with
    ``jaw`` a third joint named like a gripper's after them, its child the only leaf."""
    tool = (
        '<joint name="gripper_joint" type="revolute"><parent link="l2"/><child link="jaw"/>'
        '<axis xyz="0 0 1"/><limit lower="0" upper="0.5"/></joint>'
        if jaw
        else '<joint name="tool_joint" type="fixed"><parent link="l2"/><child link="tool"/>'
        '<origin xyz="0 0 1"/></joint>'
    )
    text = f"""<?xml version="1.0"?>
<robot name="Small-Arm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="{"jaw" if jaw else "tool"}"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="{rpy}"/><axis xyz="0 0 1"/><limit lower="-2" upper="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>
  {tool}
</robot>
"""
    path = tmp_path / ("jaw.urdf" if jaw else "small.urdf")
    path.write_text(text)
    return path


def test_version_is_the_packages_one_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert importlib.metadata.version("fpik-codegen") == fpik_codegen.__version__
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"fpik-gen {fpik_codegen.__version__}"


def test_inspect_prints_the_tree_the_leaves_and_each_leafs_chain(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["--inspect", str(URDF_DIR / "panda.urdf")]) == 0
    out = capsys.readouterr().out
    assert "panda_joint1 (revolute, axis 0 0 1, limits [-2.8973, 2.8973]) -> panda_link1" in out
    assert "panda_finger_joint2 (prismatic, axis 0 -1 0, limits [0.0, 0.04], mimic)" in out
    assert "leaves below panda_link0: panda_hand_tcp, panda_leftfinger, panda_rightfinger" in out
    joints = ", ".join(f"panda_joint{i}" for i in range(1, 8))
    assert f"panda_link0 -> panda_hand_tcp: 7 joint(s) {joints}; fixed, folded: " in out
    assert "[through gripper/finger joint(s) panda_finger_joint1]" in out


def test_inspect_with_base_and_tip_prints_that_chain(capsys: pytest.CaptureFixture[str]) -> None:
    urdf = str(URDF_DIR / "pr2.urdf")
    assert main(["--inspect", urdf, "--base", "torso_lift_link", "--tip", "r_wrist_roll_link"]) == 0
    out = capsys.readouterr().out
    (line,) = [x for x in out.splitlines() if x.startswith("  torso_lift_link -> r_wrist_roll")]
    assert "7 joint(s) r_shoulder_pan_joint, r_shoulder_lift_joint" in line


def test_inspect_refuses_an_arm_file_and_an_unknown_link(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["--inspect", str(EXAMPLES_DIR / "ur5.yaml")]) == 2
    assert "--inspect: only for a URDF input" in capsys.readouterr().err
    assert main(["--inspect", str(URDF_DIR / "panda.urdf"), "--tip", "nope"]) == 2
    assert "--tip: unknown link 'nope'" in capsys.readouterr().err


def test_a_default_tip_through_a_gripper_joint_is_warned_about(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = str(small_urdf(tmp_path, jaw=True))
    assert main([urdf, "-o", str(tmp_path / "out"), "-q"]) == 0
    err = capsys.readouterr().err
    assert (
        "warning: the default tip 'jaw' is reached through 'gripper_joint' (IK joint 3 of 3)" in err
    )
    # the warning is for the default tip only; a chain without such a joint gets none
    assert default_tip_warning(urdf, base=None) is not None
    assert default_tip_warning(str(small_urdf(tmp_path)), base=None) is None


def test_an_arm_files_urdf_section_without_a_tip_is_warned_about_too(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    small_urdf(tmp_path, jaw=True)
    arm = tmp_path / "arm.yaml"
    arm.write_text("name: jaw_arm\nurdf: {file: jaw.urdf}\n")
    _urdf_section_warning(arm)
    err = capsys.readouterr().err
    assert err.startswith(f"{arm}: urdf.tip: ") and "reached through 'gripper_joint'" in err
    arm.write_text("name: jaw_arm\nurdf: {file: jaw.urdf, tip: l2}\n")
    _urdf_section_warning(arm)
    assert capsys.readouterr().err == ""


def test_solver_pose_snap_angles_and_verbose_in_one_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--solver pose adds a pose solver on the tool frame, --snap-angles prints its report, -v
    prints every stage with its time (the README's URDF quick start tracks with such a pose
    solver, compiled)."""
    out = tmp_path / "out"
    urdf = str(small_urdf(tmp_path))
    assert main([urdf, "--solver", "pose", "--snap-angles", "1e-4", "-v", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert "snap: 1 angle(s) within 0.0001 rad of a multiple of pi/2 snapped" in captured.out
    manifest = json.loads((out / "manifest.json").read_text())
    solvers = {s["name"]: s for s in manifest["solvers"]}
    assert list(solvers) == ["tool", "pose"]
    pose = solvers["pose"]
    assert pose["task"] == "pose" and pose["frame"] == "tool" and pose["length"] == 0.3
    # the defaults of a solver that names only its task: the Gauss-Newton method
    assert pose["method"] == "gauss_newton"
    assert pose["predictor"] == "linear" and pose["iterations"] == 1
    err = captured.err.splitlines()
    stages = [line.split()[1] for line in err]
    assert " ".join(stages) == "parse check gain derive CSE check emit emit emit emit write total"
    assert "fpik-gen: emit c_solver" in captured.err
    seconds = [float(line.split()[-2]) for line in err]
    assert all(s >= 0 for s in seconds)
    assert seconds[-1] == pytest.approx(sum(seconds[:-1]), abs=0.01)


def test_solver_and_snap_are_refused_for_an_arm_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(EXAMPLES_DIR / "paper_arm.yaml"), "--solver", "pose", "--check"]) == 2
    assert "--solver: only for a URDF input; an arm file gives it as solvers:" in (
        capsys.readouterr().err
    )
    assert main([str(EXAMPLES_DIR / "paper_arm.yaml"), "--snap-angles", "1e-4", "--check"]) == 2
    with pytest.raises(SystemExit) as stop:
        main([str(URDF_DIR / "panda.urdf"), "--snap-angles", "1"])  # >= pi/4
    assert stop.value.code == 2
    assert "--snap-angles: expected 0 <= TOL < pi/4 rad, got '1'" in capsys.readouterr().err


def test_snapping_makes_right_angles_exact_and_reports_the_deviation(tmp_path: Path) -> None:
    chain = read_chain(small_urdf(tmp_path))
    snapped, report = snap_chain(chain, 1e-4)
    assert report.angles == 1
    assert report.largest_change == pytest.approx(DELTA, rel=1e-9)
    # A point at r from the snapped frame's x axis moves by the chord 2 r sin(delta / 2); the
    # tool is at most 1.5 m from it (j2 at pi/2: 0.5 m along x, then 1 m), and the samples come
    # within a few percent of that configuration.
    chord = 2 * math.sin(DELTA / 2)
    assert 1.3 * chord < report.position_deviation <= 1.5 * chord * (1 + 1e-9)
    assert report.orientation_deviation == pytest.approx(DELTA, rel=1e-6)
    entries = set(snapped.joints[0].before[:3, :3])
    assert entries <= {sympy.Integer(0), sympy.Integer(1), sympy.Integer(-1)}
    assert snap_chain(chain, 1e-7)[1].angles == 0  # 3.7e-6 rad away: not within 1e-7

    def cost(c: object) -> int:
        spec = parse_arm(arm_data(read_chain(small_urdf(tmp_path)), None), chain=c)  # type: ignore[arg-type]
        (f,) = [f for f in arm_context(spec).functions if f.name == "position_jacobian_tool"]
        return operation_count(f).mul

    assert cost(snapped) < cost(chain)


def test_the_cli_guide_lists_every_flag() -> None:
    """docs/guide/cli.md's synopsis and flag table name every option of the parser."""
    text = (EXAMPLES_DIR.parent / "docs" / "guide" / "cli.md").read_text()
    table = [line for line in text.splitlines() if line.startswith("| `")]
    synopsis = text.split("```")[1]
    for action in build_parser()._actions:
        options = [o for o in action.option_strings if o not in ("-h", "--help")]
        if options:
            assert any(f"`{o}" in row for o in options for row in table), options
            assert any(o in synopsis for o in options), options
