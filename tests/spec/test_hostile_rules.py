"""The rules behind the hostile-input bounds, each at the layer that owns it: names every backend
accepts, UTF-8 URDFs, tiny numbers, usable output, precision-aware ranges, bounded dimensions,
fixed-joint folding, YAML 1.2 numbers and merge keys. Refusals are exit 2 with one line naming
the field; what is accepted generates code that loads, compiles strict and runs."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import casadi
import numpy as np
import pytest
import sympy
from support.c_harness import have
from support.urdf_reference import RefUrdfChain, joint, robot

import fpik_codegen
from fpik_codegen.codegen.cli import main
from fpik_codegen.codegen.functions import fold_constants
from fpik_codegen.spec.names import WORDS, reserved
from fpik_codegen.spec.urdf import MAX_SUGGEST, _did_you_mean, arm_name

ARM = """\
name: {name}
convention: standard
parameters: {{L1: 0.5}}
joints:
  - {{name: q1, d: L1, alpha: -pi/2, limits: [-2, 2]}}
  - {{name: q2, a: 0.4, limits: [-2, 2]}}
points:
  {point}: {{frame: 1, offset: [0.1, 0, 0]}}
solvers:
  {solver}: {{points: [tool]}}
"""


def _run(tmp_path: Path, text: str | bytes, suffix: str = ".yaml", *flags: str) -> tuple[int, str]:
    source = tmp_path / f"input{suffix}"
    source.write_bytes(text if isinstance(text, bytes) else text.encode())
    return main([str(source), "-o", str(tmp_path / "out"), "-q", *flags]), str(source)


def _refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str | bytes, *flags: str
) -> str:
    suffix = ".urdf" if (text[:5] in ("<?xml", b"<?xml") or "--urdf" in flags) else ".yaml"
    code, source = _run(tmp_path, text, suffix, *(f for f in flags if f != "--urdf"))
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith(f"{source}: ") and "Traceback" not in err
    assert not (tmp_path / "out").exists()
    return err


# -- names -----------------------------------------------------------------------------------------


def _casadi_accepts(name: str) -> bool:
    x = casadi.SX.sym("x")
    try:
        function = casadi.Function(name, [x], [x])
        generator = casadi.CodeGenerator(name, {"with_header": True, "prefix": name})
        generator.add(function)
        generator.dump()
    except RuntimeError:
        return False
    return True


WORD_NAMES = ["a", "z9", "a1_b2_c3", "r2_d2", "tool", "x" * 64, "ab_0_9"]
NOT_WORDS = ["bot_", "a__b", "_a", "\u00e9\u00e9", "A", "kuka__lbr", "1a", "a-b"]


@pytest.mark.parametrize("name", WORD_NAMES)
def test_every_name_of_the_rule_is_accepted_by_every_backend_in_every_composition(
    name: str,
) -> None:
    """Arm, point and solver names are composed: <arm>_casadi_position_<point>, <arm>_<solver>_
    track, position_<point>_batch. Every composition of names of the rule is a C identifier, a
    Python identifier and a CasADi function name."""
    assert WORDS.fullmatch(name)
    for composed in (
        f"{name}_casadi_position_jacobian_{name}",
        f"{name}_{name}_track_batch",
        f"position_{name}_batch",
        f"{name}_casadi",
    ):
        assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", composed) and composed.isidentifier()
        assert _casadi_accepts(composed), composed


@pytest.mark.parametrize("name", NOT_WORDS)
def test_names_outside_the_rule_break_a_backend_or_a_composition(name: str) -> None:
    """The near misses the rule refuses are refused by CasADi in some composition (or are no
    identifier at all): the rule is no stricter than the backends need."""
    assert WORDS.fullmatch(name) is None
    if name[:1].isupper():  # upper case: the C macros <ARM>_* are the arm's upper-cased name
        return
    compositions = [f"{name}_casadi_pose", f"position_{name}_batch", f"{name}_pose"]
    assert not all(_casadi_accepts(c) for c in compositions)


@pytest.mark.parametrize(
    ("robot_name", "expected"),
    [
        ("KUKA  LBR", "kuka_lbr"),
        ("\u00e9\u00e9", "arm"),
        ("bot_", "bot"),
        ("a__b", "a_b"),
        ("6dof", "arm_6dof"),
        ("__x__", "x"),
        ("R2-D2 (v2)", "r2_d2_v2"),
    ],
)
def test_a_urdf_robot_name_maps_to_a_name_of_the_rule(robot_name: str, expected: str) -> None:
    assert arm_name(robot_name) == expected
    assert WORDS.fullmatch(arm_name(robot_name))


@pytest.mark.parametrize(
    ("name", "point", "solver", "where"),
    [
        ("bot_", "elbow", "tool", "name"),
        ("a__b", "elbow", "tool", "name"),
        ("bot", "my__pt", "tool", "points.my__pt"),
        ("bot", "elbow", "p_", "solvers.p_"),
    ],
)
def test_names_outside_the_rule_are_refused_naming_the_field(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    name: str,
    point: str,
    solver: str,
    where: str,
) -> None:
    err = _refused(tmp_path, capsys, ARM.format(name=name, point=point, solver=solver))
    assert f": {where}: invalid name" in err and "single underscores" in err


def test_dash_dash_name_outside_the_rule_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = robot(joint("a", "l0", "l1"), joint("b", "l1", "l2"))
    err = _refused(tmp_path, capsys, urdf, "--name", "bot_")
    assert "--name: invalid name 'bot_'" in err


@pytest.mark.slow
def test_every_identifier_of_the_generated_code_is_reserved_for_joints_and_parameters() -> None:
    """The table the rule refuses is the generated code's own identifiers, derived from
    generated output and probes (tests/support/identifiers.py): it is up to date, and every one
    of them is refused as a joint or parameter name (a parameter ``sc`` redeclared the solver's
    turned sin/cos)."""
    from support import identifiers

    from fpik_codegen.spec import generated_identifiers

    names, numbered = identifiers.derive_all()
    assert names == generated_identifiers.IDENTIFIERS, (
        "stale: python tests/support/identifiers.py --write "
        f"(new {sorted(names - generated_identifiers.IDENTIFIERS)}, "
        f"gone {sorted(generated_identifiers.IDENTIFIERS - names)})"
    )
    assert numbered == frozenset(generated_identifiers.NUMBERED)
    for name in names:
        if re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
            assert reserved(name) is not None, name
    for prefix in numbered:
        assert reserved(f"{prefix}123") is not None


def test_a_parameter_named_like_a_solver_local_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = ARM.format(name="bot", point="elbow", solver="tool").replace("L1", "sc")
    err = _refused(tmp_path, capsys, text)
    assert "parameters.sc: name 'sc' is an identifier of the generated code" in err


@pytest.fixture(scope="module")
def odd_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An arm of odd but valid names, with a weighted points solver and a pose solver."""
    folder = tmp_path_factory.mktemp("odd")
    text = """\
name: z9
convention: standard
parameters: {Lq: 0.5}
joints:
  - {name: Q, d: Lq, alpha: -pi/2, limits: [-2, 2]}
  - {name: j__k, a: 0.4, limits: [-2, 2]}
  - {name: L_, a: 0.3, limits: [-2, 2]}
points:
  p2: {frame: 1, offset: [0.1, 0, 0]}
solvers:
  a_b: {points: [tool, p2], weights: [1, 0.5]}
  v: {pose: tool, length: 0.2}
"""
    (folder / "arm.yaml").write_text(text)
    assert main([str(folder / "arm.yaml"), "-o", str(folder / "out"), "-q"]) == 0
    return folder / "out"


@pytest.mark.compiler
def test_odd_valid_names_give_code_every_backend_loads(odd_folder: Path) -> None:
    q = np.array([0.1, -0.2, 0.3])
    reference = fpik_codegen.load(odd_folder).pose(q)
    np.testing.assert_allclose(fpik_codegen.load(odd_folder, "casadi").pose(q), reference)
    if have("cc") or have("gcc"):
        np.testing.assert_allclose(fpik_codegen.load(odd_folder, "c").pose(q), reference)


@pytest.mark.compiler
@pytest.mark.skipif(not have("gcc"), reason="no gcc")
def test_odd_valid_names_give_c_that_compiles_strict(odd_folder: Path) -> None:
    sources = sorted(str(p) for p in odd_folder.glob("z9_*.c") if "casadi" not in p.name)
    command = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Wshadow", "-Werror", "-fsyntax-only"]
    result = subprocess.run(
        [*command, f"-I{odd_folder}", *sources], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr


# -- URDF encodings, whitespace, names -------------------------------------------------------------

GOOD = robot(joint("a", "l0", "l1"), joint("b", "l1", "l2"))


@pytest.mark.parametrize("encoding", ["x-nonsense", "shift_jis", "utf-7", "UTF-16", "ISO-8859-1"])
def test_a_urdf_declaring_another_encoding_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], encoding: str
) -> None:
    text = GOOD.replace('<?xml version="1.0"?>', f'<?xml version="1.0" encoding="{encoding}"?>')
    err = _refused(tmp_path, capsys, text)
    assert f"names the encoding '{encoding}'; a URDF is read as UTF-8 only" in err


def test_a_urdf_section_naming_a_urdf_of_another_encoding_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "robot.urdf").write_text(GOOD.replace('"1.0"?>', '"1.0" encoding="utf-7"?>'))
    err = _refused(tmp_path, capsys, "name: bot\nurdf: {file: robot.urdf}\n")
    assert "urdf.file: " in err and "encoding 'utf-7'" in err


def test_a_urdf_that_is_not_utf8_is_refused_and_utf8_with_a_bom_is_read(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    latin = GOOD.replace('name="bot"', 'name="b\u00e9t"').encode("latin-1")
    assert "not UTF-8 text" in _refused(tmp_path, capsys, latin, "--urdf")
    declared = GOOD.replace('"1.0"?>', '"1.0" encoding="UTF-8"?>')
    code, _ = _run(tmp_path, b"\xef\xbb\xbf" + declared.encode(), ".urdf")
    assert code == 0


@pytest.mark.parametrize("space", ["\u00a0", "\u2003", "\u2028", "\u0085"])
def test_urdf_numbers_are_split_on_xml_whitespace_only(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], space: str
) -> None:
    inner = f'<origin xyz="0.1{space}0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/>'
    text = robot(joint("a", "l0", "l1", inner=inner))
    assert "<origin xyz>: expected 3 numbers" in _refused(tmp_path, capsys, text)


@pytest.mark.parametrize("char", ["\n", "\u2028", "\u0085", "\u202e"])
def test_urdf_names_with_line_breaks_or_controls_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], char: str
) -> None:
    text = robot(joint(f"j{char}1", "l0", "l1"), joint("b", "l1", "l2"))
    escaped = "&#10;" if char == "\n" else char  # XML makes a raw newline a space
    text = text.replace(f"j{char}1", f"j{escaped}1")
    err = _refused(tmp_path, capsys, text)
    assert "contains a control character or a line break" in err


# -- tiny numbers ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value", ["1e-400", "1.0e-400", "5e-324", "'0.1 + 1e-400'", "'1e-200*1e-200'", "1E-999"]
)
def test_tiny_numbers_in_an_arm_file_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], value: str
) -> None:
    text = ARM.format(name="bot", point="elbow", solver="tool").replace("a: 0.4", f"a: {value}")
    assert "not zero but smaller than the smallest double" in _refused(tmp_path, capsys, text)


@pytest.mark.parametrize(
    "inner",
    [
        '<origin xyz="1e-400 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/>',
        '<axis xyz="1 1e-999 0"/><limit lower="-1" upper="1"/>',
        '<axis xyz="0 0 1"/><limit lower="-1e-400" upper="1"/>',
    ],
)
def test_tiny_numbers_in_a_urdf_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], inner: str
) -> None:
    text = robot(joint("a", "l0", "l1", inner=inner))
    assert "not zero but smaller than the smallest double" in _refused(tmp_path, capsys, text)


def test_constant_folding_of_an_underflowing_factor_is_what_double_computes() -> None:
    """``1e-600 * cos(q)`` is 0 in double: folding gives the sum's other term, not a crash."""
    q = sympy.Symbol("q")
    tiny = sympy.Rational(1, 10**300) ** 2
    assert fold_constants(sympy.Rational(1, 10) + tiny * sympy.cos(q)) == sympy.Float(0.1, 17)


def test_a_tiny_but_normal_axis_component_generates(tmp_path: Path) -> None:
    inner = '<axis xyz="1 1e-300 0"/><limit lower="-1" upper="1"/>'
    code, _ = _run(tmp_path, robot(joint("a", "l0", "l1", inner=inner)), ".urdf")
    assert code == 0
    assert np.all(np.isfinite(fpik_codegen.load(tmp_path / "out").pose(np.array([0.3]))))


# -- output the project can use; ranges against the precision ---------------------------------


def test_a_task_fixed_in_the_base_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = ARM.format(name="bot", point="elbow", solver="tool") + "  base: {pose: 0}\n"
    assert "solvers.base: the task" in _refused(tmp_path, capsys, text)


@pytest.mark.parametrize(
    ("length", "flags", "message"),
    [
        ("1e-320", [], "smaller than the smallest double"),
        ("1e-9", [], "too short for double precision"),
        ("1e-46", ["--precision", "float"], "too short for float precision"),
        ("1e-4", ["--precision", "float"], "too short for float precision"),
    ],
)
def test_a_pose_length_the_precision_cannot_resolve_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], length: str, flags: list[str], message: str
) -> None:
    text = ARM.format(name="bot", point="elbow", solver="tool")
    text += f"  hand: {{pose: tool, length: {length}}}\n"
    assert message in _refused(tmp_path, capsys, text, *flags)


# -- bounded dimensions --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("section", "count", "message"),
    [
        ("solvers", 200, "at most 16 solvers are supported, got 200"),
        ("points", 65, "at most 64 task points are supported, got 65"),
        ("parameters", 65, "at most 64 parameters are supported, got 65"),
    ],
)
def test_every_dimension_is_bounded(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], section: str, count: int, message: str
) -> None:
    entry = {
        "solvers": "  s{i}: {{points: [tool]}}\n",
        "points": "  p{i}: {{frame: 1}}\n",
        "parameters": "  P{i}: 0.1\n",
    }[section]
    body = "".join(entry.format(i=i) for i in range(count))
    text = f"name: bot\nconvention: standard\njoints: [{{a: 0.3}}]\n{section}:\n{body}"
    assert f"{section}: {message}" in _refused(tmp_path, capsys, text)


def test_pose_tasks_count_their_points(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    points = "".join(f"  p{i}: {{frame: 1}}\n" for i in range(60))
    solvers = "".join(f"  s{i}: {{pose: tool}}\n" for i in range(2))
    text = f"name: bot\nconvention: standard\njoints: [{{a: 0.3}}]\npoints:\n{points}"
    text += f"solvers:\n{solvers}"
    # the tool point sits at the tool frame's origin: each pose task adds its two axis points
    assert "at most 64 task points are supported, got 65" in _refused(tmp_path, capsys, text)


def test_a_urdf_with_too_many_movable_joints_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = robot(*(joint(f"j{i}", f"l{i}", f"l{i + 1}") for i in range(400)))
    assert "at most 32 movable joints are supported, got 400" in _refused(tmp_path, capsys, text)


def test_the_did_you_mean_lookup_is_bounded() -> None:
    few = tuple(f"link_{i}" for i in range(10))
    assert _did_you_mean("link_1x", few) == " (did you mean 'link_1'?)"
    many = tuple(f"link_{i}" for i in range(MAX_SUGGEST + 1))
    assert _did_you_mean("link_1x", many) == ""


def test_an_arm_file_of_too_many_yaml_tokens_is_refused_before_it_is_parsed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = "name: x\nconvention: standard\njoints: [" + ",".join(["1"] * 9000) + "]\n"
    assert "more than 8192 lines and flow items" in _refused(tmp_path, capsys, text)


# -- fixed joints ------------------------------------------------------------------------------


def _fixed_chain(fixed: int) -> str:
    inner = '<axis xyz="0 0 1"/><limit lower="-2" upper="2"/>'
    joints = [joint("j0", "l0", "l1", inner='<origin xyz="0 0 0.1"/>' + inner)]
    for f in range(fixed):
        origin = f'<origin xyz="0.01 0.02 0.03" rpy="0.1{f} -0.2{f} 0.3{f}"/>'
        joints.append(joint(f"f{f}", f"l{f + 1}", f"l{f + 2}", "fixed", inner=origin))
    last = (
        '<origin xyz="0.1 0 0" rpy="0.1 0.2 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/>'
    )
    joints.append(joint("j1", f"l{fixed + 1}", f"l{fixed + 2}", inner=last))
    return robot(*joints)


def test_twelve_rotated_fixed_joints_fold_into_the_exact_pose(tmp_path: Path) -> None:
    """Folding keeps entries of bounded size (40 significant digits beyond a size): the pose
    equals a numeric product of the URDF's transforms written in the tests."""
    code, source = _run(tmp_path, _fixed_chain(12), ".urdf")
    assert code == 0
    kin = fpik_codegen.load(tmp_path / "out")
    reference = RefUrdfChain(Path(source), "l0", "l14")
    for q in np.random.default_rng(1).uniform(-2, 2, (5, 2)):
        np.testing.assert_allclose(kin.pose(q), reference.pose(q), atol=1e-13)


# -- YAML ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("value", ["1:30", "017", "1:30:00"])
def test_yaml_11_numbers_are_not_converted_silently(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], value: str
) -> None:
    text = ARM.format(name="bot", point="elbow", solver="tool").replace("a: 0.4", f"a: {value}")
    assert f"cannot parse expression '{value}'" in _refused(tmp_path, capsys, text)


def test_yaml_merge_keys_merge_and_explicit_keys_win(tmp_path: Path) -> None:
    merged = """\
name: merged
convention: standard
joints:
  - &row {name: q1, a: 0.5, alpha: 0.3}
  - {<<: *row, name: q2, a: 0.2}
"""
    explicit = """\
name: merged
convention: standard
joints:
  - {name: q1, a: 0.5, alpha: 0.3}
  - {name: q2, a: 0.2, alpha: 0.3}
"""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    assert _run(tmp_path / "a", merged)[0] == 0
    assert _run(tmp_path / "b", explicit)[0] == 0
    for name in ("merged_kinematics.py", "manifest.json"):
        assert (tmp_path / "a/out" / name).read_bytes() == (tmp_path / "b/out" / name).read_bytes()
