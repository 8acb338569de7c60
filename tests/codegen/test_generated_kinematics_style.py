"""The generated kinematics as an embedded team and a Python reviewer read it: C and headers
within 100 columns, one statement per line, temporaries declared in order, no stored negations,
cppcheck clean with ``--enable=warning,style,performance,portability``, headers that compile as
strict C++, and a NumPy module that ``ruff format`` leaves unchanged (the emitter writes that
style itself; ruff is only the judge here).

Checked on the checked-in ``generated/`` of every example (double), on the float builds, and on
arms made to need every kind of line break (long names, many parameters, long sums)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from support.generated_outputs import float_output
from support.paths import EXAMPLE_NAMES, GENERATED
from support.tools import require

from fpik_codegen.codegen.output import write_output
from fpik_codegen.codegen.pipeline import generate
from fpik_codegen.spec.loader import parse_arm_text

WIDTH = 100
CPPCHECK = ["cppcheck", "--enable=warning,style,performance,portability", "--std=c99"]
CPPCHECK += ["--error-exitcode=1", "--quiet", "--inline-suppr"]

#: Long joint, parameter and arm names, a dozen parameters and 9 joints: prototypes, the
#: parameter macro, docstrings, signatures and sums all have to break.
WIDE_ARM = """
name: a_rather_long_arm_name_for_line_breaks
convention: standard
parameters: {{{params}}}
base: {{xyz: [0.1, -0.2, base_height_of_the_pedestal], rpy: [0.1, 0.2, 0.3]}}
joints:
{joints}
points:
  tool: {{frame: tool}}
  middle_of_the_forearm_link: {{frame: 5, offset: [0.1, 0.2, 0.3]}}
"""


def _wide_arm() -> str:
    names = [f"link_length_number_{i}" for i in range(11)] + ["base_height_of_the_pedestal"]
    params = ", ".join(f"{n}: {0.1 * (i + 1):.1f}" for i, n in enumerate(names))
    rows = []
    for i in range(9):
        alpha = ("0.3", "pi/2", "0", "-pi/2")[i % 4]
        rows.append(
            f"  - {{name: the_joint_called_number_{i}, type: revolute, d: link_length_number_"
            f"{i % 11}, a: link_length_number_{(i + 3) % 11}, alpha: {alpha}}}"
        )
    return WIDE_ARM.format(params=params, joints="\n".join(rows))


@pytest.fixture(scope="module")
def wide(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wide") / "wide"
    write_output(generate(parse_arm_text(_wide_arm())), out)
    return out


def _folders(wide: Path) -> list[Path]:
    return [*(GENERATED / name for name in EXAMPLE_NAMES), wide]


def _kinematics_c(folder: Path) -> list[Path]:
    return sorted(folder.glob("*_kinematics.[ch]"))


def _code(text: str) -> str:
    """C text without comments and string literals."""
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return re.sub(r'"[^"\n]*"', '""', text)


@pytest.mark.slow
def test_every_line_fits_100_columns(wide: Path) -> None:
    for folder in _folders(wide):
        for path in [*_kinematics_c(folder), *folder.glob("*_kinematics.py")]:
            long = [
                i + 1 for i, line in enumerate(path.read_text().splitlines()) if len(line) > WIDTH
            ]
            assert not long, f"{path.name}: lines {long[:5]} are longer than {WIDTH}"


def test_one_statement_per_line_and_no_assignment_inside_an_expression(wide: Path) -> None:
    for folder in _folders(wide):
        for path in _kinematics_c(folder):
            for number, line in enumerate(_code(path.read_text()).splitlines(), 1):
                if line.lstrip().startswith("for ("):
                    continue
                assert line.count(";") <= 1, f"{path.name}:{number}: {line}"
                assert not re.search(r"\((?:[^()]*[^=!<>])?=[^=]", line), f"{path.name}:{number}"


def test_temporaries_are_declared_in_order_and_none_is_a_negation(wide: Path) -> None:
    """In each function ``x0, x1, ...`` in order (no ``x18`` before ``x0``), and no temporary
    that only negates another (``x22 = -x21``)."""
    for folder in _folders(wide):
        for path in folder.glob("*_kinematics.c"):
            for body in re.findall(r"\n\{\n(.*?)\n\}", path.read_text(), flags=re.S):
                declared = [int(n) for n in re.findall(r"const \w+ x(\d+) =", body)]
                assert declared == list(range(len(declared))), (path.name, declared[:8])
                assert not re.search(r"const \w+ x\d+ = -?x\d+;", body), path.name
        for path in folder.glob("*_kinematics.py"):
            text = path.read_text()
            for function in text.split("\ndef ")[1:]:
                declared = [int(n) for n in re.findall(r"\n    x(\d+) = ", function)]
                assert declared == list(range(len(declared))), (path.name, declared[:8])
                assert not re.search(r"\n    x\d+ = -?x\d+\n", function), path.name


def _cppcheck(paths: list[Path]) -> None:
    result = subprocess.run([*CPPCHECK, *map(str, paths)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr or result.stdout
    assert not result.stderr.strip(), result.stderr


@pytest.mark.compiler
@pytest.mark.slow
def test_cppcheck_finds_nothing_in_the_kinematics_c(wide: Path) -> None:
    require("cppcheck")
    _cppcheck([path for folder in _folders(wide) for path in folder.glob("*_kinematics.c")])


@pytest.mark.compiler
@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_arm", "ur5", "pr2_right_arm"])
def test_cppcheck_finds_nothing_in_the_float_kinematics_c(name: str) -> None:
    require("cppcheck")
    _cppcheck(list(float_output(name).glob("*_kinematics.c")))


@pytest.mark.compiler
def test_headers_compile_as_strict_cplusplus(wide: Path, tmp_path: Path) -> None:
    """Each kinematics header included by C++ (g++ -std=c++11, warnings as errors, including
    old-style casts and zero-as-null), so a C++ firmware can include it as is."""
    require("g++")
    folders = [*_folders(wide), float_output("paper_arm")]
    for folder in folders:
        header = next(folder.glob("*_kinematics.h"))
        source = tmp_path / f"{folder.name}.cpp"
        source.write_text(f'#include "{header.name}"\nint main() {{ return 0; }}\n')
        flags = ["-std=c++11", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wold-style-cast"]
        flags += ["-Wzero-as-null-pointer-constant", "-Wuseless-cast", "-fsyntax-only"]
        result = subprocess.run(
            ["g++", *flags, f"-I{folder}", str(source)], capture_output=True, text=True
        )
        assert result.returncode == 0, result.stderr


def _ruff() -> list[str]:
    local = Path(sys.executable).with_name("ruff")
    if local.exists():
        return [str(local)]
    if shutil.which("ruff"):
        return ["ruff"]
    pytest.skip("ruff is not installed (pip install .[test])")


def test_numpy_modules_are_already_ruff_formatted(wide: Path) -> None:
    modules = [str(next(folder.glob("*_kinematics.py"))) for folder in _folders(wide)]
    command = [*_ruff(), "format", "--isolated", "--line-length", str(WIDTH), "--check", "--diff"]
    result = subprocess.run([*command, *modules], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
