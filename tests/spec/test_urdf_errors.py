"""Bad URDFs and bad ``urdf:`` sections: exit status 2, one line on stderr naming the file, the
element (line) and the problem, no traceback, an existing output folder left byte for byte; an
entity bomb fails in well under a second; ``.xacro`` is refused with a hint."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from support.generated_outputs import generate_good
from support.urdf_reference import joint, robot

from fpik_codegen.codegen.cli import main
from fpik_codegen.spec.urdf import MAX_URDF_BYTES

GOOD = robot(joint("a", "l0", "l1"), joint("b", "l1", "l2"))
HEAD = '<?xml version="1.0"?>\n'
LINKS = '<link name="l0"/><link name="l1"/><link name="l2"/>'


def _bomb(levels: int = 10) -> str:
    lines = ['<!ENTITY lol0 "lol">']
    for i in range(1, levels):
        lines.append(f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">')
    subset = "\n  ".join(lines)
    root = f'<robot name="&lol{levels - 1};">{LINKS}</robot>'
    return f"{HEAD}<!DOCTYPE robot [\n  {subset}\n]>\n{root}\n"


def _many_leaves(n: int) -> str:
    return robot(*(joint(f"j{i}", "l0", f"l{i}") for i in range(1, n + 1)))


# (case id, URDF text, extra CLI arguments, expected text in the one line)
CASES = [
    ("entity bomb", _bomb(), [], "line 2: DOCTYPE declarations are not allowed"),
    (
        "external entity",
        HEAD + '<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;"/>',
        [],
        "DOCTYPE declarations are not allowed",
    ),
    (
        "parameter entity",
        HEAD + '<!DOCTYPE r [<!ENTITY % p SYSTEM "http://example.invalid/x.dtd"> %p;]><robot/>',
        [],
        "DOCTYPE declarations are not allowed",
    ),
    ("undefined entity", HEAD + '<robot name="&x;"/>', [], "undefined entity"),
    ("not xml", "robot: {}\n", [], "line 1: not well-formed XML: syntax error"),
    ("empty", "", [], "not well-formed XML: no element found"),
    ("truncated", GOOD[:-12], [], "not well-formed XML"),
    ("not a robot", HEAD + "<sdf/>", [], "line 2: root element is <sdf>, expected <robot>"),
    (
        "xacro inside",
        robot(joint("a", "l0", "l1"), extra='<xacro:macro name="m"/>\n'),
        [],
        "unexpanded xacro element <xacro:macro>; expand it first",
    ),
    ("no links", HEAD + '<robot name="r"/>', [], "the robot has no <link>"),
    (
        "duplicate link",
        robot(joint("a", "l0", "l1"), extra='<link name="l1"/>\n'),
        [],
        "line 6: link 'l1': duplicate link name (also line 4)",
    ),
    (
        "duplicate joint",
        robot(joint("a", "l0", "l1"), joint("a", "l1", "l2")),
        [],
        "joint 'a': duplicate joint name (also line 6)",
    ),
    ("link without name", robot(extra="<link/>\n", links=1), [], "<link>: missing attribute name"),
    (
        "unknown child link",
        robot(joint("a", "l0", "l9")),
        [],
        "line 5: joint 'a' <child>: unknown link 'l9'",
    ),
    (
        "unknown type",
        robot(joint("a", "l0", "l1", kind="rotary")),
        [],
        "joint 'a': unknown type 'rotary'",
    ),
    (
        "no type",
        robot('  <joint name="a"><parent link="l0"/><child link="l1"/></joint>\n'),
        [],
        "joint 'a': missing attribute type",
    ),
    (
        "no parent",
        robot('  <joint name="a" type="fixed"><child link="l1"/></joint>\n'),
        [],
        "joint 'a': expected one <parent link=...>, found 0",
    ),
    (
        "two parents",
        robot(joint("a", "l0", "l2"), joint("b", "l1", "l2")),
        [],
        "link 'l2' has two parents: joint 'a' (line 6) and this one",
    ),
    (
        "cycle",
        robot(joint("a", "l1", "l2"), joint("b", "l2", "l1"), links=3),
        ["--base", "l0"],
        "the joints form a cycle",
    ),
    ("self loop", robot(joint("a", "l1", "l1")), [], "joint connects link 'l1' to itself"),
    (
        "several leaves",
        robot(joint("a", "l0", "l1"), joint("b", "l0", "l2")),
        [],
        "--tip: 2 leaf links below 'l0': 'l1', 'l2'; choose one with --tip",
    ),
    ("many leaves", _many_leaves(15), [], "'l12' and 3 more; choose one with --tip"),
    (
        "several roots",
        robot(joint("a", "l0", "l1"), links=3),
        [],
        "--base: the URDF has 2 root links: 'l0', 'l2'; choose one with --base",
    ),
    ("unknown tip", GOOD, ["--tip", "l7"], "--tip: unknown link 'l7'"),
    ("unknown base", GOOD, ["--base", "link0"], "--base: unknown link 'link0'"),
    (
        "tip above base",
        GOOD,
        ["--base", "l2", "--tip", "l0"],
        "--tip: link 'l0' is not below the base link 'l2' (it is above it",
    ),
    (
        "tip on another branch",
        robot(joint("a", "l0", "l1"), joint("b", "l0", "l2")),
        ["--base", "l1", "--tip", "l2"],
        "--tip: link 'l2' is not below the base link 'l1'",
    ),
    ("tip is base", GOOD, ["--base", "l1", "--tip", "l1"], "--tip: the tip is the base link"),
    ("base is a leaf", GOOD, ["--base", "l2"], "--base: link 'l2' has no link below it"),
    (
        "mimic in chain",
        robot(
            joint("a", "l0", "l1"),
            joint(
                "b",
                "l1",
                "l2",
                inner='<axis xyz="0 0 1"/><limit lower="-1" upper="1"/><mimic joint="a"/>',
            ),
        ),
        [],
        "joint 'b': <mimic> joint in the chain 'l0' -> 'l2' is not supported",
    ),
    (
        "floating in chain",
        robot(joint("a", "l0", "l1", kind="floating", inner=""), joint("b", "l1", "l2")),
        [],
        "joint 'a': a floating joint in the chain 'l0' -> 'l2' is not supported",
    ),
    (
        "planar in chain",
        robot(joint("a", "l0", "l1"), joint("b", "l1", "l2", kind="planar", inner="")),
        [],
        "joint 'b': a planar joint in the chain",
    ),
    (
        "zero axis",
        robot(joint("a", "l0", "l1", inner='<axis xyz="0 0 0"/><limit lower="-1" upper="1"/>')),
        [],
        "line 5: joint 'a' <axis xyz>: zero axis on a revolute joint",
    ),
    (
        "malformed number",
        robot(joint("a", "l0", "l1", kind="continuous", inner='<origin xyz="0 0 abc"/>')),
        [],
        "joint 'a' <origin xyz>: malformed number 'abc'",
    ),
    (
        "decimal comma",
        robot(joint("a", "l0", "l1", kind="continuous", inner='<origin rpy="0 0 1,5"/>')),
        [],
        "joint 'a' <origin rpy>: malformed number '1,5'",
    ),
    (
        "nan",
        robot(joint("a", "l0", "l1", kind="continuous", inner='<axis xyz="nan 0 1"/>')),
        [],
        "<axis xyz>: malformed number 'nan'",
    ),
    (
        "huge number",
        robot(joint("a", "l0", "l1", kind="continuous", inner='<origin xyz="1e999 0 0"/>')),
        [],
        "<origin xyz>: number '1e999' is too large",
    ),
    (
        "two numbers",
        robot(joint("a", "l0", "l1", kind="continuous", inner='<origin xyz="0 0"/>')),
        [],
        "<origin xyz>: expected 3 numbers, got '0 0'",
    ),
    (
        "two origins",
        robot(joint("a", "l0", "l1", kind="continuous", inner="<origin/><origin/>")),
        [],
        "joint 'a': more than one <origin>",
    ),
    (
        "no limit",
        robot(joint("a", "l0", "l1", inner='<axis xyz="0 0 1"/>')),
        [],
        "joint 'a': a revolute joint needs <limit lower=... upper=...>",
    ),
    (
        "limits reversed",
        robot(joint("a", "l0", "l1", inner='<limit lower="2" upper="-2"/>')),
        [],
        "joint 'a' <limit>: lower limit 2 must be below upper limit -2",
    ),
    (
        "limits missing attributes",
        robot(joint("a", "l0", "l1", kind="prismatic", inner='<limit effort="1"/>')),
        [],
        "lower limit 0 must be below upper limit 0 (a missing attribute is 0)",
    ),
    (
        "malformed limit",
        robot(joint("a", "l0", "l1", inner='<limit lower="-1" upper="one"/>')),
        [],
        "joint 'a' <limit upper>: malformed number 'one'",
    ),
    (
        "only fixed joints",
        robot(joint("a", "l0", "l1", kind="fixed"), joint("b", "l1", "l2", kind="fixed")),
        [],
        "--tip: no movable joint between 'l0' and 'l2'",
    ),
    (
        "identifier collision",
        robot(joint("a-b", "l0", "l1"), joint("a.b", "l1", "l2")),
        [],
        "joints 'a-b' (line 6) and 'a.b' both become the identifier 'a_b'",
    ),
    (
        "identifier too long",
        robot(joint("j" * 70, "l0", "l1")),
        [],
        "cannot be an identifier in generated code: invalid name 'jjjj",
    ),
    ("name too long", robot(joint("j" * 300, "l0", "l1")), [], "name longer than 256 characters"),
    ("bad --name", GOOD, ["--name", "My-Arm"], "--name: invalid name 'My-Arm'"),
]


@pytest.fixture(scope="module")
def good_output(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return generate_good(tmp_path_factory, "good.urdf", GOOD)


def _fails_cleanly(
    argv: list[str],
    source: Path,
    expected: str,
    out: Path,
    capsys: pytest.CaptureFixture[str],
) -> str:
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capsys.readouterr()
    assert main([*argv, "-o", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"{source}: "), lines[0]
    assert expected in lines[0], lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    return lines[0]


@pytest.mark.parametrize(
    ("text", "args", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_urdf_exits_2_with_one_line_and_leaves_output_alone(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    good_output: Path,
    text: str,
    args: list[str],
    expected: str,
) -> None:
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(text)
    out = tmp_path / "out"
    shutil.copytree(good_output, out)
    _fails_cleanly([str(urdf), *args], urdf, expected, out, capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "robot.urdf"]


def test_entity_bomb_is_rejected_before_expansion(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = tmp_path / "bomb.urdf"
    urdf.write_text(_bomb(12))  # 10^11 "lol"s if it were expanded
    assert main([str(urdf), "-o", str(tmp_path / "out")]) == 2
    assert "DOCTYPE declarations are not allowed" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_off_chain_mimic_floating_and_planar_joints_are_fine(tmp_path: Path) -> None:
    text = robot(
        joint("a", "l0", "l1"),
        joint("b", "l1", "l2"),
        joint("m", "l1", "l3", inner='<limit lower="-1" upper="1"/><mimic joint="a"/>'),
        joint("f", "l0", "l4", kind="floating", inner=""),
        joint("p", "l0", "l5", kind="planar", inner=""),
        extra='<link name="l3"/><link name="l4"/><link name="l5"/>\n',
        links=3,
    )
    (tmp_path / "robot.urdf").write_text(text)
    assert main([str(tmp_path / "robot.urdf"), "--tip", "l2", "-o", str(tmp_path / "o"), "-q"]) == 0


def test_meshes_are_never_opened(tmp_path: Path) -> None:
    """Geometry may name any file or URI; the reader never looks at it."""
    visual = (
        '<link name="l0"><visual><geometry><mesh filename="/nonexistent/arm.stl"/></geometry>'
        '</visual><collision><geometry><mesh filename="package://nowhere/x.dae"/></geometry>'
        "</collision></link>\n"
    )
    text = robot(joint("a", "l0", "l1"), extra="").replace('  <link name="l0"/>\n', visual)
    (tmp_path / "robot.urdf").write_text(text)
    assert main([str(tmp_path / "robot.urdf"), "-o", str(tmp_path / "o"), "-q"]) == 0


def test_xacro_files_are_refused_with_a_hint(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    xacro = tmp_path / "robot.urdf.xacro"
    xacro.write_text(GOOD)
    assert main([str(xacro), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"{xacro}: xacro files are not read (xacro evaluates code); expand it first, e.g. "
        "`xacro robot.urdf.xacro > robot.urdf`\n"
    )
    assert not (tmp_path / "out").exists()


def test_too_large_and_missing_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    big = tmp_path / "big.urdf"
    big.write_bytes(GOOD.encode()[:-10] + b" " * MAX_URDF_BYTES + b"</robot>\n")
    assert main([str(big)]) == 2
    assert capsys.readouterr().err == f"{big}: larger than 8 MiB\n"
    assert main([str(tmp_path / "nope.urdf")]) == 2
    assert capsys.readouterr().err == f"{tmp_path / 'nope.urdf'}: file not found\n"
    assert main([str(tmp_path)]) == 2  # a directory is read as an arm file, and refused
    assert "is a directory" in capsys.readouterr().err


ARM = "name: bot\nurdf: {file: robot.urdf}\n"

# (case id, arm file text, URDF text, expected text in the one line)
ARM_CASES = [
    ("urdf and convention", ARM + "convention: standard\n", GOOD, "convention: not allowed"),
    ("urdf and joints", ARM + "joints: []\n", GOOD, "joints: not allowed together with urdf"),
    ("no file", "name: bot\nurdf: {tip: l2}\n", GOOD, "urdf.file: missing required key"),
    ("file not text", "name: bot\nurdf: {file: 3}\n", GOOD, "urdf.file: expected a file name"),
    (
        "unknown key",
        "name: bot\nurdf: {file: robot.urdf, tipp: l2}\n",
        GOOD,
        "urdf.tipp: unknown key (did you mean 'tip'?)",
    ),
    ("not a mapping", "name: bot\nurdf: robot.urdf\n", GOOD, "urdf: expected urdf"),
    ("missing urdf", "name: bot\nurdf: {file: other.urdf}\n", GOOD, "other.urdf: file not found"),
    (
        "xacro",
        "name: bot\nurdf: {file: robot.urdf.xacro}\n",
        GOOD,
        "urdf.file: ",
    ),
    ("bad tip", "name: bot\nurdf: {file: robot.urdf, tip: l9}\n", GOOD, "urdf.tip: unknown link"),
    ("tip not text", "name: bot\nurdf: {file: robot.urdf, tip: 2}\n", GOOD, "urdf.tip: expected"),
    (
        "several leaves",
        ARM,
        robot(joint("a", "l0", "l1"), joint("b", "l0", "l2")),
        "urdf.tip: 2 leaf links below 'l0': 'l1', 'l2'; choose one with urdf.tip",
    ),
    (
        "error inside the urdf",
        ARM,
        robot(joint("a", "l0", "l1", inner='<axis xyz="0 0 0"/><limit lower="-1" upper="1"/>')),
        "urdf.file: {dir}/robot.urdf: line 5: joint 'a' <axis xyz>: zero axis",
    ),
    (
        "point off the chain",
        "name: bot\nurdf: {file: robot.urdf, tip: l1}\npoints: {x: {frame: l2}}\n",
        robot(joint("a", "l0", "l1"), joint("b", "l0", "l2")),
        "points.x.frame: link 'l2' is not on the chain 'l0' -> 'l1'",
    ),
    (
        "point on an unknown link",
        ARM + "points: {x: {frame: l11}}\n",
        GOOD,
        "points.x.frame: expected a frame 0..2, 'tool' or a link of the chain, got 'l11'",
    ),
    (
        "point frame out of range",
        ARM + "points: {x: {frame: 3}}\n",
        GOOD,
        "points.x.frame: frame 3 does not exist",
    ),
    (
        "parameter named like a joint identifier",
        ARM + "parameters: {a_b: 1}\n",
        robot(joint("a-b", "l0", "l1")),
        "parameters.a_b: parameter has the same name as joint 'a_b'",
    ),
]


@pytest.mark.parametrize(
    ("arm_text", "urdf_text", "expected"),
    [c[1:] for c in ARM_CASES],
    ids=[c[0] for c in ARM_CASES],
)
def test_bad_urdf_section_exits_2_with_one_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    good_output: Path,
    arm_text: str,
    urdf_text: str,
    expected: str,
) -> None:
    arm = tmp_path / "arm.yaml"
    arm.write_text(arm_text)
    (tmp_path / "robot.urdf").write_text(urdf_text)
    (tmp_path / "robot.urdf.xacro").write_text(urdf_text)
    out = tmp_path / "out"
    shutil.copytree(good_output, out)
    _fails_cleanly([str(arm)], arm, expected.format(dir=tmp_path), out, capsys)


@pytest.mark.parametrize("flag", ["--base", "--tip", "--name"])
def test_urdf_flags_with_an_arm_file_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], good_output: Path, flag: str
) -> None:
    arm = tmp_path / "arm.yaml"
    arm.write_text(ARM)
    (tmp_path / "robot.urdf").write_text(GOOD)
    out = tmp_path / "out"
    shutil.copytree(good_output, out)
    _fails_cleanly([str(arm), flag, "l1"], arm, f"{flag}: only for a URDF input", out, capsys)
